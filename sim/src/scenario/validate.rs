//! Range checks of a parsed scenario. Errors are (dotted key, reason).

use super::Scenario;

type Check = Result<(), (String, String)>;

fn positive(key: &str, v: f64) -> Check {
    if v > 0.0 {
        Ok(())
    } else {
        Err((key.to_string(), format!("must be positive, got {v}")))
    }
}

fn non_negative(key: &str, v: f64) -> Check {
    if v >= 0.0 {
        Ok(())
    } else {
        Err((key.to_string(), format!("must not be negative, got {v}")))
    }
}

/// Checks what serde cannot: signs, orderings, and the controller's gain conditions.
pub fn validate(s: &Scenario) -> Check {
    positive("duration", s.duration)?;
    positive("rates.control_hz", s.rates.control_hz)?;
    super::acts::check(s)?;
    if s.plant.kind == super::PlantKind::Rigid {
        if s.airframe.is_none() {
            return Err((
                "airframe".into(),
                "required when plant.kind = \"rigid\" (a URDF file)".into(),
            ));
        }
        let r = &s.plant.rigid;
        non_negative("plant.rigid.ground_friction", r.ground_friction)?;
        non_negative("plant.rigid.ground_restitution", r.ground_restitution)?;
        non_negative("plant.rigid.drag_coefficient", r.drag_coefficient)?;
        non_negative("plant.rigid.air_density_kg_m3", r.air_density_kg_m3)?;
        if let Some(a) = r.drag_area_m2 {
            for (i, v) in a.iter().enumerate() {
                non_negative(&format!("plant.rigid.drag_area_m2[{i}]"), *v)?;
            }
        }
    }
    let v = &s.vehicle;
    positive("vehicle.mass_kg", v.mass_kg)?;
    for (i, x) in v.inertia_kg_m2.iter().enumerate() {
        positive(&format!("vehicle.inertia_kg_m2[{i}]"), *x)?;
    }
    positive("vehicle.arm_length_m", v.arm_length_m)?;
    positive("vehicle.thrust_coeff_n_s2", v.thrust_coeff_n_s2)?;
    positive("vehicle.drag_coeff_nm_s2", v.drag_coeff_nm_s2)?;
    non_negative("vehicle.rotor_inertia_kg_m2", v.rotor_inertia_kg_m2)?;
    positive("vehicle.gravity_m_s2", v.gravity_m_s2)?;
    let l = &v.limits;
    if l.u1_min_n > l.u1_max_n || l.u1_min_n < 0.0 {
        return Err((
            "vehicle.limits.u1_min_n".into(),
            format!("need 0 <= u1_min_n <= u1_max_n, got {} and {}", l.u1_min_n, l.u1_max_n),
        ));
    }
    positive("vehicle.limits.u2_max_nm", l.u2_max_nm)?;
    positive("vehicle.limits.u3_max_nm", l.u3_max_nm)?;
    positive("vehicle.limits.u4_max_nm", l.u4_max_nm)?;
    for (i, st) in s.reference.steps.iter().enumerate() {
        non_negative(&format!("reference.steps[{i}].time_s"), st.time_s)?;
    }
    for (i, w) in s.reference.waypoints.iter().enumerate() {
        non_negative(&format!("reference.waypoints[{i}].time_s"), w.time_s)?;
    }
    s.reference.validate_trajectory()?;
    // The rigid plant's rotor count is known once its airframe is loaded (checked again then).
    let rotors = (s.plant.kind == super::PlantKind::Rigid).then_some(usize::MAX);
    s.faults.validate(rotors)?;
    crate::wind::validate(&s.wind)?;
    if s.plant.kind == super::PlantKind::Paper && !s.wind.layers.is_empty() {
        return Err((
            "wind".into(),
            "wind acts through body drag: it needs the rigid plant (plant.kind = \"rigid\")".into(),
        ));
    }
    crate::sensors::validate(&s.sensors)?;
    crate::world::validate(&s.world)?;
    let v = &s.video;
    for (key, n) in [("video.width", v.width), ("video.height", v.height)] {
        if n < 2 || n % 2 == 1 || n > 3840 {
            return Err((key.into(), format!("must be even, from 2 to 3840, got {n}")));
        }
    }
    if v.fps == 0 || v.fps > 240 {
        return Err(("video.fps".into(), format!("must be from 1 to 240, got {}", v.fps)));
    }
    if s.plant.kind == super::PlantKind::Paper && !s.world.obstacles.is_empty() {
        return Err((
            "world.obstacles".into(),
            "obstacles need the rigid plant (plant.kind = \"rigid\")".into(),
        ));
    }
    non_negative("disturbance.start_s", s.disturbance.start_s)?;
    let [w0, w1] = s.metrics.window_s;
    if !(0.0..w1).contains(&w0) {
        return Err((
            "metrics.window_s".into(),
            format!("need 0 <= start < end, got [{w0}, {w1}]"),
        ));
    }
    if s.controller.kind.trim().is_empty() {
        return Err(("controller.kind".into(), "must name a controller".into()));
    }
    Ok(())
}
