//! Range checks of a parsed scenario, in the vocabulary of [`crate::check`], with the bounds of
//! [`crate::limits`].

use super::{PlantKind, Scenario};
use crate::check::{
    Checked, Invalid, count_at_most, each, finite, finite3, magnitude_at_most, non_negative, non_negative_at_most,
    positive, positive_at_most,
};
use crate::limits as lim;

/// The rate at which a run ticks (physics on the rigid plant, control on the paper plant), Hz,
/// with its key.
fn tick_rate(s: &Scenario) -> (&'static str, f64) {
    match s.plant.kind {
        PlantKind::Rigid | PlantKind::Fast => ("rates.physics_hz", s.rates.rigid_physics_hz()),
        PlantKind::Paper => ("rates.control_hz", s.rates.control_hz),
    }
}

/// Duration and rates: positive, rates at most [`lim::MAX_RATE_HZ`], and at most
/// [`lim::MAX_TICKS`] ticks.
fn run_length(s: &Scenario) -> Checked {
    positive("duration", s.duration)?;
    if s.rates.control_hz.is_finite() && s.rates.control_hz > 0.0 && s.control_steps() == 0 {
        return Err(Invalid::new(
            "duration",
            format!(
                "{} s is shorter than one control step ({} s at rates.control_hz = {} Hz): a run needs at least one",
                s.duration,
                1.0 / s.rates.control_hz,
                s.rates.control_hz
            ),
        ));
    }
    for (key, hz) in [
        ("rates.control_hz", s.rates.control_hz),
        ("rates.physics_hz", s.rates.rigid_physics_hz()),
    ] {
        positive_at_most(key, hz, lim::MAX_RATE_HZ, "Hz")?;
        if hz < lim::MIN_RATE_HZ {
            return Err(Invalid::new(
                key,
                format!("must be at least {} Hz, got {hz}", lim::MIN_RATE_HZ),
            ));
        }
    }
    let (key, hz) = tick_rate(s);
    count_at_most(
        "duration",
        s.duration * hz,
        lim::MAX_TICKS,
        "ticks",
        &format!("duration = {} s x {key} = {hz} Hz", s.duration),
    )
}

fn rigid_plant(s: &Scenario) -> Checked {
    // With `[[vehicles]]` each vehicle's view checks the airframe it flies (its own or this one).
    if s.airframe.is_none() && s.vehicles.is_empty() {
        let kind = if s.plant.kind == PlantKind::Fast {
            "fast"
        } else {
            "rigid"
        };
        return Err(Invalid::new(
            "airframe",
            format!("required when plant.kind = \"{kind}\" (a URDF file)"),
        ));
    }
    let r = &s.plant.rigid;
    non_negative_at_most("plant.rigid.ground_friction", r.ground_friction, lim::MAX_FRICTION, "")?;
    non_negative_at_most(
        "plant.rigid.ground_restitution",
        r.ground_restitution,
        lim::MAX_RESTITUTION,
        "",
    )?;
    non_negative_at_most(
        "plant.rigid.drag_coefficient",
        r.drag_coefficient,
        lim::MAX_DRAG_COEFFICIENT,
        "",
    )?;
    non_negative_at_most(
        "plant.rigid.air_density_kg_m3",
        r.air_density_kg_m3,
        lim::MAX_AIR_DENSITY_KG_M3,
        "kg/m^3",
    )?;
    if let Some(a) = &r.drag_area_m2 {
        each("plant.rigid.drag_area_m2", a, |k, v| {
            non_negative_at_most(k, v, lim::MAX_DRAG_AREA_M2, "m^2")
        })?;
    }
    aero_and_motor(r)
}

/// `[plant.rigid.aero]` and `[plant.rigid.motor]`.
fn aero_and_motor(r: &super::RigidPlantConfig) -> Checked {
    let a = &r.aero;
    if let Some(c) = &a.body_drag_n_s2_m2 {
        each("plant.rigid.aero.body_drag_n_s2_m2", c, |k, v| {
            non_negative_at_most(k, v, lim::MAX_BODY_DRAG_N_S2_M2, "N/(m/s)^2")
        })?;
    }
    for (key, v, unit) in [
        ("plant.rigid.aero.rotor_drag_kg_rad", a.rotor_drag_kg_rad, "kg/rad"),
        (
            "plant.rigid.aero.induced_inflow_kg_rad",
            a.induced_inflow_kg_rad,
            "kg/rad",
        ),
        (
            "plant.rigid.aero.translational_lift_kg_m",
            a.translational_lift_kg_m,
            "kg/m",
        ),
        ("plant.rigid.aero.flapping_kg_m_rad", a.flapping_kg_m_rad, "kg m/rad"),
    ] {
        if let Some(v) = v {
            non_negative_at_most(key, v, lim::MAX_ROTOR_AERO_COEFF, unit)?;
        }
    }
    if let Some(v) = a.ground_effect_coeff {
        non_negative_at_most(
            "plant.rigid.aero.ground_effect_coeff",
            v,
            lim::MAX_GROUND_EFFECT_COEFF,
            "",
        )?;
    }
    if let Some(v) = a.rotor_radius_m {
        positive_at_most("plant.rigid.aero.rotor_radius_m", v, lim::MAX_SIZE_M, "m")?;
    }
    let m = &r.motor;
    for (key, v) in [
        ("plant.rigid.motor.time_constant_up_s", m.time_constant_up_s),
        ("plant.rigid.motor.time_constant_down_s", m.time_constant_down_s),
    ] {
        if let Some(v) = v {
            non_negative_at_most(key, v, lim::MAX_MOTOR_TIME_CONSTANT_S, "s")?;
        }
    }
    if let Some(v) = m.rotor_inertia_kg_m2 {
        non_negative_at_most(
            "plant.rigid.motor.rotor_inertia_kg_m2",
            v,
            lim::MAX_ROTOR_INERTIA_KG_M2,
            "kg m^2",
        )?;
    }
    Ok(())
}

/// `[vehicle]`: the paper plant's airframe (and the controller's model there).
fn vehicle(s: &Scenario) -> Checked {
    let v = &s.vehicle;
    positive_at_most("vehicle.mass_kg", v.mass_kg, lim::MAX_MASS_KG, "kg")?;
    each("vehicle.inertia_kg_m2", &v.inertia_kg_m2, positive)?;
    positive_at_most("vehicle.arm_length_m", v.arm_length_m, lim::MAX_SIZE_M, "m")?;
    positive("vehicle.thrust_coeff_n_s2", v.thrust_coeff_n_s2)?;
    positive("vehicle.drag_coeff_nm_s2", v.drag_coeff_nm_s2)?;
    non_negative("vehicle.rotor_inertia_kg_m2", v.rotor_inertia_kg_m2)?;
    positive_at_most("vehicle.gravity_m_s2", v.gravity_m_s2, lim::MAX_GRAVITY_M_S2, "m/s^2")?;
    let l = &v.limits;
    finite("vehicle.limits.u1_min_n", l.u1_min_n)?;
    finite("vehicle.limits.u1_max_n", l.u1_max_n)?;
    if l.u1_min_n > l.u1_max_n || l.u1_min_n < 0.0 {
        return Err(Invalid::new(
            "vehicle.limits.u1_min_n",
            format!("need 0 <= u1_min_n <= u1_max_n, got {} and {}", l.u1_min_n, l.u1_max_n),
        ));
    }
    positive("vehicle.limits.u2_max_nm", l.u2_max_nm)?;
    positive("vehicle.limits.u3_max_nm", l.u3_max_nm)?;
    positive("vehicle.limits.u4_max_nm", l.u4_max_nm)
}

fn coordinates(key: &str, v: &[f64; 3]) -> Checked {
    each(key, v, |k, x| magnitude_at_most(k, x, lim::MAX_COORDINATE_M, "m"))
}

/// `[initial]` and `[reference]`: finite, positions within [`lim::MAX_COORDINATE_M`], times
/// not negative.
fn initial_and_reference(s: &Scenario) -> Checked {
    let i = &s.initial;
    coordinates("initial.position_m", &i.position_m)?;
    each("initial.velocity_m_s", &i.velocity_m_s, |k, x| {
        magnitude_at_most(k, x, lim::MAX_SPEED_M_S, "m/s")
    })?;
    finite3("initial.euler_rad", &i.euler_rad)?;
    finite3("initial.euler_rate_rad_s", &i.euler_rate_rad_s)?;
    let r = &s.reference;
    coordinates("reference.initial.position_m", &r.initial.position_m)?;
    finite("reference.initial.yaw_rad", r.initial.yaw_rad)?;
    for (i, st) in r.steps.iter().enumerate() {
        non_negative(format!("reference.steps[{i}].time_s"), st.time_s)?;
        magnitude_at_most(
            format!("reference.steps[{i}].value"),
            st.value,
            lim::MAX_COORDINATE_M,
            "(m, or rad for yaw)",
        )?;
    }
    for (i, w) in r.waypoints.iter().enumerate() {
        non_negative(format!("reference.waypoints[{i}].time_s"), w.time_s)?;
        coordinates(&format!("reference.waypoints[{i}].position_m"), &w.position_m)?;
        finite(format!("reference.waypoints[{i}].yaw_rad"), w.yaw_rad)?;
    }
    if let Some(o) = &r.offset_m {
        coordinates("reference.offset_m", o)?;
    }
    r.validate_trajectory()
}

fn video(s: &Scenario) -> Checked {
    s.video.check()
}

/// The smallest frame width or height, px: the H.264 encoder's (one 16 x 16 macroblock).
pub const MIN_VIDEO_SIZE_PX: u32 = 16;
/// The largest frame width or height, px.
pub const MAX_VIDEO_SIZE_PX: u32 = 3840;

/// A frame width or height, px: even, from [`MIN_VIDEO_SIZE_PX`] to [`MAX_VIDEO_SIZE_PX`].
pub fn video_size(key: &str, n: u32) -> Checked {
    if !(MIN_VIDEO_SIZE_PX..=MAX_VIDEO_SIZE_PX).contains(&n) || n % 2 == 1 {
        return Err(Invalid::new(
            key,
            format!(
                "must be even, from {MIN_VIDEO_SIZE_PX} to {MAX_VIDEO_SIZE_PX} px (the H.264 encoder's \
                 smallest frame is 16 x 16), got {n}"
            ),
        ));
    }
    Ok(())
}

/// Frames per second: from 1 to 240.
pub fn video_fps(key: &str, fps: u32) -> Checked {
    if fps == 0 || fps > 240 {
        return Err(Invalid::new(key, format!("must be from 1 to 240, got {fps}")));
    }
    Ok(())
}

fn needs_rigid(s: &Scenario) -> Checked {
    if s.plant.kind == PlantKind::Fast && !s.world.obstacles.is_empty() {
        return Err(Invalid::new(
            "world.obstacles",
            "the fast plant (plant.kind = \"fast\") has no contacts: it would fly through obstacles; \
             remove them or set plant.kind = \"rigid\"",
        ));
    }
    if s.plant.kind != PlantKind::Paper {
        return Ok(());
    }
    if !s.wind.layers.is_empty() {
        return Err(Invalid::new(
            "wind",
            "wind acts through body drag: it needs the rigid plant (plant.kind = \"rigid\")",
        ));
    }
    if !s.world.obstacles.is_empty() {
        return Err(Invalid::new(
            "world.obstacles",
            "obstacles need the rigid plant (plant.kind = \"rigid\")",
        ));
    }
    Ok(())
}

/// `controller.kind` names something; the registry entry checks the rest when it builds.
fn controller(s: &Scenario) -> Checked {
    if s.controller.kind.trim().is_empty() {
        return Err(Invalid::new("controller.kind", "must name a controller"));
    }
    Ok(())
}

/// Checks what serde cannot: signs, orderings, the documented bounds of [`crate::limits`]
/// (ticks, rates, magnitudes), and that every key acts on the chosen plant. The controller's own
/// parameters are checked by its registry entry when it is built.
pub fn validate(s: &Scenario) -> Checked {
    run_length(s)?;
    super::acts::check(s)?;
    if matches!(s.plant.kind, PlantKind::Rigid | PlantKind::Fast) {
        rigid_plant(s)?;
    }
    vehicle(s)?;
    initial_and_reference(s)?;
    // The rigid plant's rotor count is known once its airframe is loaded (checked again then).
    let rotors = match s.plant.kind {
        PlantKind::Rigid | PlantKind::Fast => crate::faults::RotorCount::Unknown,
        PlantKind::Paper => crate::faults::RotorCount::PaperPlant,
    };
    s.faults.validate_for(rotors)?;
    super::battery::check(s)?;
    crate::wind::validate(&s.wind)?;
    needs_rigid(s)?;
    crate::sensors::validate_at(&s.sensors, s.rates.control_hz)?;
    crate::sensors::camera_fault::validate(&s.faults.camera, &s.sensors.camera)?;
    if !s.sensors.camera.is_empty() && s.log.mode == super::LogMode::Summary {
        return Err(Invalid::new(
            "sensors.camera",
            "needs logged rows (log.mode = \"full\" or \"decimated\"): frames are taken at the logged poses",
        ));
    }
    crate::latency::validate(&s.latency)?;
    crate::push::validate(&s.pushes)?;
    crate::payload::validate(&s.payloads)?;
    crate::mismatch::validate(&s.mismatch, s.plant.kind != PlantKind::Paper)?;
    crate::world::validate(&s.world)?;
    video(s)?;
    super::log_format::check(&s.log.format, &s.log.mcap)?;
    super::vehicles::check(s)?;
    non_negative("disturbance.start_s", s.disturbance.start_s)?;
    finite3("disturbance.angular_accel_rad_s2", &s.disturbance.angular_accel_rad_s2)?;
    let [w0, w1] = s.metrics.window_s;
    finite("metrics.window_s[0]", w0)?;
    finite("metrics.window_s[1]", w1)?;
    if !(0.0..w1).contains(&w0) {
        return Err(Invalid::new(
            "metrics.window_s",
            format!("need 0 <= start < end, got [{w0}, {w1}]"),
        ));
    }
    positive_at_most(
        "metrics.recovery_band_m",
        s.metrics.recovery_band_m,
        lim::MAX_SIZE_M,
        "m",
    )?;
    non_negative_at_most("metrics.pre_fault_s", s.metrics.pre_fault_s, lim::MAX_DURATION_S, "s")?;
    controller(s)
}
