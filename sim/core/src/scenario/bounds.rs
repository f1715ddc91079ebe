//! The validator's ranges, key by key, for the schema (`minimum`, `maximum`,
//! `exclusiveMinimum`) and the reference's "allowed" column. Each entry restates a check of
//! [`super::validate`] (or the modules it calls) with the same constant of [`crate::limits`];
//! a test probes every entry against the loader (a value past the bound is rejected naming the
//! key, the bound itself is accepted), so the table cannot drift from the checks.

use serde_json::Value;

use crate::limits as lim;

/// A range that the loader enforces on one key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// Dotted key; `[]` stands for every element of an array (`initial.position_m[]`,
    /// `world.obstacles[].friction`).
    pub key: &'static str,
    /// Lower bound.
    pub min: Option<f64>,
    /// The lower bound itself is rejected (`> min`).
    pub min_exclusive: bool,
    /// Upper bound (inclusive).
    pub max: Option<f64>,
    /// The [`crate::limits`] constant (or other source) of the bounds, e.g. `MAX_RATE_HZ`.
    pub source: &'static str,
}

const fn b(key: &'static str, min: Option<f64>, min_exclusive: bool, max: Option<f64>, source: &'static str) -> Bound {
    Bound {
        key,
        min,
        min_exclusive,
        max,
        source,
    }
}
/// `> 0`.
const fn positive(key: &'static str) -> Bound {
    b(key, Some(0.0), true, None, "")
}
/// `>= 0`.
const fn non_negative(key: &'static str) -> Bound {
    b(key, Some(0.0), false, None, "")
}
/// `(0, max]`.
const fn positive_at_most(key: &'static str, max: f64, source: &'static str) -> Bound {
    b(key, Some(0.0), true, Some(max), source)
}
/// `[0, max]`.
const fn non_negative_at_most(key: &'static str, max: f64, source: &'static str) -> Bound {
    b(key, Some(0.0), false, Some(max), source)
}
/// `[1 / MAX_SCALE, MAX_SCALE]`: a `[mismatch]` scale factor.
const fn scale(key: &'static str) -> Bound {
    b(
        key,
        Some(1.0 / crate::mismatch::MAX_SCALE),
        false,
        Some(crate::mismatch::MAX_SCALE),
        "MAX_SCALE",
    )
}
/// `[-max, max]`.
const fn magnitude(key: &'static str, max: f64, source: &'static str) -> Bound {
    b(key, Some(-max), false, Some(max), source)
}

/// Every range the loader enforces on a single key (sections in file order).
pub const BOUNDS: &[Bound] = &[
    positive("duration"),
    b(
        "rates.control_hz",
        Some(lim::MIN_RATE_HZ),
        false,
        Some(lim::MAX_RATE_HZ),
        "MIN_RATE_HZ, MAX_RATE_HZ",
    ),
    b(
        "rates.physics_hz",
        Some(lim::MIN_RATE_HZ),
        false,
        Some(lim::MAX_RATE_HZ),
        "MIN_RATE_HZ, MAX_RATE_HZ",
    ),
    non_negative_at_most("plant.rigid.ground_friction", lim::MAX_FRICTION, "MAX_FRICTION"),
    non_negative_at_most(
        "plant.rigid.ground_restitution",
        lim::MAX_RESTITUTION,
        "MAX_RESTITUTION",
    ),
    non_negative_at_most(
        "plant.rigid.drag_coefficient",
        lim::MAX_DRAG_COEFFICIENT,
        "MAX_DRAG_COEFFICIENT",
    ),
    non_negative_at_most(
        "plant.rigid.air_density_kg_m3",
        lim::MAX_AIR_DENSITY_KG_M3,
        "MAX_AIR_DENSITY_KG_M3",
    ),
    non_negative_at_most("plant.rigid.drag_area_m2[]", lim::MAX_DRAG_AREA_M2, "MAX_DRAG_AREA_M2"),
    non_negative_at_most(
        "plant.rigid.aero.body_drag_n_s2_m2[]",
        lim::MAX_BODY_DRAG_N_S2_M2,
        "MAX_BODY_DRAG_N_S2_M2",
    ),
    non_negative_at_most(
        "plant.rigid.aero.rotor_drag_kg_rad",
        lim::MAX_ROTOR_AERO_COEFF,
        "MAX_ROTOR_AERO_COEFF",
    ),
    non_negative_at_most(
        "plant.rigid.aero.induced_inflow_kg_rad",
        lim::MAX_ROTOR_AERO_COEFF,
        "MAX_ROTOR_AERO_COEFF",
    ),
    non_negative_at_most(
        "plant.rigid.aero.translational_lift_kg_m",
        lim::MAX_ROTOR_AERO_COEFF,
        "MAX_ROTOR_AERO_COEFF",
    ),
    non_negative_at_most(
        "plant.rigid.aero.flapping_kg_m_rad",
        lim::MAX_ROTOR_AERO_COEFF,
        "MAX_ROTOR_AERO_COEFF",
    ),
    non_negative_at_most(
        "plant.rigid.aero.ground_effect_coeff",
        lim::MAX_GROUND_EFFECT_COEFF,
        "MAX_GROUND_EFFECT_COEFF",
    ),
    positive_at_most("plant.rigid.aero.rotor_radius_m", lim::MAX_SIZE_M, "MAX_SIZE_M"),
    non_negative_at_most(
        "plant.rigid.motor.time_constant_up_s",
        lim::MAX_MOTOR_TIME_CONSTANT_S,
        "MAX_MOTOR_TIME_CONSTANT_S",
    ),
    non_negative_at_most(
        "plant.rigid.motor.time_constant_down_s",
        lim::MAX_MOTOR_TIME_CONSTANT_S,
        "MAX_MOTOR_TIME_CONSTANT_S",
    ),
    non_negative_at_most(
        "plant.rigid.motor.rotor_inertia_kg_m2",
        lim::MAX_ROTOR_INERTIA_KG_M2,
        "MAX_ROTOR_INERTIA_KG_M2",
    ),
    b(
        "plant.rigid.battery.cells",
        Some(1.0),
        false,
        Some(lim::MAX_BATTERY_CELLS as f64),
        "MAX_BATTERY_CELLS",
    ),
    positive_at_most(
        "plant.rigid.battery.capacity_mah",
        lim::MAX_BATTERY_CAPACITY_MAH,
        "MAX_BATTERY_CAPACITY_MAH",
    ),
    non_negative_at_most(
        "plant.rigid.battery.internal_resistance_ohm",
        lim::MAX_BATTERY_RESISTANCE_OHM,
        "MAX_BATTERY_RESISTANCE_OHM",
    ),
    positive_at_most("plant.rigid.battery.cell_full_v", lim::MAX_CELL_V, "MAX_CELL_V"),
    positive_at_most("plant.rigid.battery.cell_empty_v", lim::MAX_CELL_V, "MAX_CELL_V"),
    positive_at_most("plant.rigid.battery.cutoff_cell_v", lim::MAX_CELL_V, "MAX_CELL_V"),
    positive_at_most("plant.rigid.battery.nominal_cell_v", lim::MAX_CELL_V, "MAX_CELL_V"),
    positive_at_most("plant.rigid.battery.initial_soc", 1.0, ""),
    positive_at_most("plant.rigid.battery.efficiency", 1.0, ""),
    positive_at_most("vehicle.mass_kg", lim::MAX_MASS_KG, "MAX_MASS_KG"),
    positive("vehicle.inertia_kg_m2[]"),
    positive_at_most("vehicle.arm_length_m", lim::MAX_SIZE_M, "MAX_SIZE_M"),
    positive("vehicle.thrust_coeff_n_s2"),
    positive("vehicle.drag_coeff_nm_s2"),
    non_negative("vehicle.rotor_inertia_kg_m2"),
    positive_at_most("vehicle.gravity_m_s2", lim::MAX_GRAVITY_M_S2, "MAX_GRAVITY_M_S2"),
    non_negative("vehicle.limits.u1_min_n"),
    positive("vehicle.limits.u2_max_nm"),
    positive("vehicle.limits.u3_max_nm"),
    positive("vehicle.limits.u4_max_nm"),
    magnitude("initial.position_m[]", lim::MAX_COORDINATE_M, "MAX_COORDINATE_M"),
    magnitude("initial.velocity_m_s[]", lim::MAX_SPEED_M_S, "MAX_SPEED_M_S"),
    magnitude(
        "reference.initial.position_m[]",
        lim::MAX_COORDINATE_M,
        "MAX_COORDINATE_M",
    ),
    non_negative("reference.steps[].time_s"),
    magnitude("reference.steps[].value", lim::MAX_COORDINATE_M, "MAX_COORDINATE_M"),
    non_negative("reference.waypoints[].time_s"),
    magnitude(
        "reference.waypoints[].position_m[]",
        lim::MAX_COORDINATE_M,
        "MAX_COORDINATE_M",
    ),
    non_negative("disturbance.start_s"),
    non_negative("metrics.window_s[]"),
    positive_at_most("metrics.recovery_band_m", lim::MAX_SIZE_M, "MAX_SIZE_M"),
    non_negative_at_most("metrics.pre_fault_s", lim::MAX_DURATION_S, "MAX_DURATION_S"),
    non_negative("faults.sensor[].start_s"),
    non_negative("faults.actuator[].start_s"),
    non_negative("faults.rotor[].start_s"),
    b(
        "faults.rotor[].rotor",
        Some(1.0),
        false,
        Some(lim::MAX_ROTORS as f64),
        "MAX_ROTORS",
    ),
    non_negative("faults.battery[].start_s"),
    b(
        "faults.battery[].cells_lost",
        Some(1.0),
        false,
        Some((lim::MAX_BATTERY_CELLS - 1) as f64),
        "MAX_BATTERY_CELLS",
    ),
    positive("faults.sensor[].signal.duration_s"),
    non_negative("faults.sensor[].signal.frequency_hz"),
    positive("faults.actuator[].signal.duration_s"),
    non_negative("faults.actuator[].signal.frequency_hz"),
    non_negative_at_most("faults.rotor[].effect.fraction", 1.0, ""),
    non_negative("faults.rotor[].effect.speed_rad_s"),
    positive("faults.rotor[].effect.time_constant_s"),
    non_negative("faults.camera[].start_s"),
    non_negative_at_most("faults.camera[].effect.sigma_rgb", 255.0, ""),
    non_negative_at_most(
        "faults.camera[].effect.sigma_depth_m",
        crate::sensors::camera::MAX_FAR_M,
        "MAX_FAR_M",
    ),
    positive("faults.camera[].effect.radius_px"),
    non_negative_at_most("faults.camera[].effect.strength", 1.0, ""),
    non_negative("wind.layers[].start_s"),
    positive("wind.layers[].duration_s"),
    non_negative_at_most(
        "wind.layers[].intensity_m_s[]",
        lim::MAX_WIND_SPEED_M_S,
        "MAX_WIND_SPEED_M_S",
    ),
    positive("wind.layers[].scale_length_m[]"),
    magnitude(
        "wind.layers[].wind_at_6m_m_s",
        lim::MAX_WIND_SPEED_M_S,
        "MAX_WIND_SPEED_M_S",
    ),
    positive_at_most(
        "wind.layers[].airspeed_m_s",
        lim::MAX_WIND_SPEED_M_S,
        "MAX_WIND_SPEED_M_S",
    ),
    non_negative("sensors.gyro.noise_density"),
    non_negative("sensors.gyro.bias_random_walk"),
    non_negative("sensors.accel.noise_density"),
    non_negative("sensors.accel.bias_random_walk"),
    non_negative("sensors.attitude.std[]"),
    non_negative("sensors.position.std[]"),
    non_negative("sensors.velocity.std[]"),
    positive("sensors.attitude.rate_hz"),
    positive("sensors.position.rate_hz"),
    positive("sensors.velocity.rate_hz"),
    non_negative_at_most(
        "latency.command_steps",
        lim::MAX_LATENCY_STEPS as f64,
        "MAX_LATENCY_STEPS",
    ),
    non_negative_at_most(
        "latency.measurement_steps",
        lim::MAX_LATENCY_STEPS as f64,
        "MAX_LATENCY_STEPS",
    ),
    non_negative_at_most(
        "latency.jitter_steps",
        lim::MAX_LATENCY_STEPS as f64,
        "MAX_LATENCY_STEPS",
    ),
    non_negative_at_most("pushes[].start_s", lim::MAX_DURATION_S, "MAX_DURATION_S"),
    positive_at_most("payloads[].mass_kg", lim::MAX_MASS_KG, "MAX_MASS_KG"),
    non_negative_at_most("payloads[].attach_s", lim::MAX_DURATION_S, "MAX_DURATION_S"),
    positive_at_most("pushes[].duration_s", lim::MAX_DURATION_S, "MAX_DURATION_S"),
    scale("mismatch.mass_scale"),
    scale("mismatch.inertia_scale[]"),
    scale("mismatch.thrust_coefficient_scale"),
    scale("mismatch.torque_coefficient_scale"),
    scale("mismatch.motor_time_constant_scale"),
    positive("world.crash.max_impact_speed_m_s"),
    positive("world.crash.max_tilt_deg"),
    magnitude("world.bounds_min_m[]", lim::MAX_COORDINATE_M, "MAX_COORDINATE_M"),
    magnitude("world.bounds_max_m[]", lim::MAX_COORDINATE_M, "MAX_COORDINATE_M"),
    positive_at_most("world.obstacles[].shape.size_m[]", lim::MAX_SIZE_M, "MAX_SIZE_M"),
    positive_at_most("world.obstacles[].shape.radius_m", lim::MAX_SIZE_M, "MAX_SIZE_M"),
    positive_at_most("world.obstacles[].shape.length_m", lim::MAX_SIZE_M, "MAX_SIZE_M"),
    positive_at_most("world.obstacles[].shape.scale[]", lim::MAX_MESH_SCALE, "MAX_MESH_SCALE"),
    magnitude(
        "world.obstacles[].position_m[]",
        lim::MAX_COORDINATE_M,
        "MAX_COORDINATE_M",
    ),
    positive_at_most(
        "world.obstacles[].density_kg_m3",
        lim::MAX_SOLID_DENSITY_KG_M3,
        "MAX_SOLID_DENSITY_KG_M3",
    ),
    non_negative_at_most("world.obstacles[].friction", lim::MAX_FRICTION, "MAX_FRICTION"),
    non_negative_at_most("world.obstacles[].restitution", lim::MAX_RESTITUTION, "MAX_RESTITUTION"),
    non_negative_at_most("world.obstacles[].color_rgb[]", 1.0, ""),
    non_negative_at_most("world.downwash.absorption", 1.0, ""),
    non_negative_at_most("world.downwash.spreading_rate", 1.0, ""),
    b("video.fov_deg", Some(1.0), false, Some(170.0), ""),
    b("video.width", Some(2.0), false, Some(3840.0), ""),
    b("video.height", Some(2.0), false, Some(3840.0), ""),
    b("video.fps", Some(1.0), false, Some(240.0), ""),
    positive_at_most("video.distance_m", 1e4, ""),
    magnitude("video.eye_m[]", 1e6, ""),
    magnitude("video.look_at_m[]", 1e6, ""),
];

/// Constraints that are not a range of one key, for the reference (key, rule).
pub const RULES: &[(&str, &str)] = &[
    (
        "duration",
        "duration x tick rate (rates.physics_hz on the rigid and fast plants, rates.control_hz on the paper plant) \
         at most MAX_TICKS = 1e8 ticks",
    ),
    (
        "rates.physics_hz",
        "an integer multiple of rates.control_hz; rigid and fast plants only",
    ),
    ("vehicle.limits.u1_min_n", "at most vehicle.limits.u1_max_n"),
    ("metrics.window_s", "start < end"),
    ("world.bounds_max_m", "greater than world.bounds_min_m on every axis"),
    (
        "wind.layers[].velocity_m_s",
        "vector magnitude at most MAX_WIND_SPEED_M_S = 150 m/s",
    ),
    (
        "wind.layers[].peak_m_s",
        "vector magnitude at most MAX_WIND_SPEED_M_S = 150 m/s",
    ),
    (
        "wind.layers[].altitude_m",
        "in (0, 304.8] m (1000 ft, dryden::MAX_ALTITUDE_M) when intensity_m_s or scale_length_m is not given",
    ),
    ("faults.rotor[].rotor", "at most the airframe's rotor count"),
    (
        "faults.battery[].cells_lost",
        "with the battery faults before it, fewer than plant.rigid.battery.cells; needs plant.rigid.battery.enabled",
    ),
    (
        "plant.rigid.battery.cell_empty_v",
        "below plant.rigid.battery.cell_full_v",
    ),
    (
        "plant.rigid.battery.cutoff_cell_v",
        "below plant.rigid.battery.cell_full_v",
    ),
    (
        "faults.camera[].camera",
        "a sensors.camera[].name of the vehicle; windows on one camera do not overlap",
    ),
    (
        "faults.camera[].effect.center_px",
        "inside the image: [0, width - 1] x [0, height - 1]",
    ),
    (
        "faults.camera[].effect.radius_px",
        "at most the camera's larger image side",
    ),
    ("sensors.attitude.rate_hz", "at most rates.control_hz"),
    ("sensors.position.rate_hz", "at most rates.control_hz"),
    ("sensors.velocity.rate_hz", "at most rates.control_hz"),
    (
        "sensors.camera",
        "at most MAX_CAMERAS = 8 cameras; needs log.mode = \"full\" or \"decimated\"",
    ),
    ("sensors.camera[].name", "letters, digits, `_`, `-`; unique"),
    ("sensors.camera[].xyz_m", "each within MAX_MOUNT_M = 10 m"),
    ("sensors.camera[].rpy_deg", "each within 360 degrees"),
    ("sensors.camera[].width", "even, from 16 to 1024"),
    ("sensors.camera[].height", "even, from 16 to 1024"),
    ("sensors.camera[].fov_deg", "in (0, 170]"),
    ("sensors.camera[].rate_hz", "in (0, rates.control_hz]"),
    ("sensors.camera[].near_m", "in [1e-3, 1e5], below far_m"),
    ("sensors.camera[].far_m", "above near_m, at most 1e5"),
    ("sensors.camera[].outputs", "not empty, no output twice"),
    ("sensors.camera[].video", "needs \"rgb\" in outputs"),
    ("video.width", "even"),
    ("video.height", "even"),
    ("video.distance_m", "not with camera = \"fixed\""),
    ("video.eye_m", "only with camera = \"fixed\""),
];

/// The bound of `key` (dotted, `[]` for elements), if the loader enforces one.
pub fn bound(key: &str) -> Option<&'static Bound> {
    BOUNDS.iter().find(|b| b.key == key)
}

/// The non-range rules of `key`.
pub fn rules(key: &str) -> impl Iterator<Item = &'static str> + '_ {
    RULES.iter().filter(move |(k, _)| *k == key).map(|(_, r)| *r)
}

/// The JSON pointer of `key`'s schema in `root`, following `$ref`, single `allOf`, nullable
/// `anyOf` and the variants of tagged enums.
pub fn locate(root: &Value, key: &str) -> Option<String> {
    let mut ptr = String::new();
    for seg in key.split('.') {
        let (name, elements) = match seg.strip_suffix("[]") {
            Some(n) => (n, true),
            None => (seg, false),
        };
        ptr = deref(root, ptr);
        ptr = property(root, &ptr, name)?;
        if elements {
            ptr = deref(root, ptr);
            root.pointer(&format!("{ptr}/items"))?;
            ptr.push_str("/items");
        }
    }
    Some(ptr)
}

/// Follows `$ref`, a single `allOf` and the non-null branch of an `anyOf` from `ptr`.
pub fn deref(root: &Value, mut ptr: String) -> String {
    for _ in 0..32 {
        let Some(node) = root.pointer(&ptr) else { break };
        if let Some(r) = node.get("$ref").and_then(Value::as_str) {
            ptr = r.trim_start_matches('#').to_string();
        } else if let Some([_]) = node.get("allOf").and_then(Value::as_array).map(Vec::as_slice) {
            ptr.push_str("/allOf/0");
        } else if let Some(branches) = node.get("anyOf").and_then(Value::as_array)
            && let [a, b] = branches.as_slice()
            && (is_null(a) || is_null(b))
        {
            ptr.push_str(if is_null(a) { "/anyOf/1" } else { "/anyOf/0" });
        } else {
            break;
        }
    }
    ptr
}

fn is_null(v: &Value) -> bool {
    v.get("type").and_then(Value::as_str) == Some("null")
}

/// The pointer of property `name` of the object at `ptr` (or of the first variant of a
/// `oneOf` / `anyOf` that has it).
fn property(root: &Value, ptr: &str, name: &str) -> Option<String> {
    let node = root.pointer(ptr)?;
    if node.get("properties").and_then(|p| p.get(name)).is_some() {
        return Some(format!("{ptr}/properties/{name}"));
    }
    for list in ["oneOf", "anyOf"] {
        let n = node.get(list).and_then(Value::as_array).map_or(0, Vec::len);
        for i in 0..n {
            let v = deref(root, format!("{ptr}/{list}/{i}"));
            if let Some(p) = property(root, &v, name) {
                return Some(p);
            }
        }
    }
    None
}

/// Adds every bound of [`BOUNDS`] to the schema as `minimum` / `exclusiveMinimum` /
/// `maximum` (draft 7) on the key's schema.
pub fn annotate(root: &mut Value) {
    for bound in BOUNDS {
        let Some(ptr) = locate(root, bound.key) else { continue };
        let ptr = deref(root, ptr);
        let Some(Value::Object(node)) = root.pointer_mut(&ptr) else {
            continue;
        };
        if let Some(min) = bound.min {
            let k = if bound.min_exclusive {
                "exclusiveMinimum"
            } else {
                "minimum"
            };
            node.insert(k.into(), number(min));
        }
        if let Some(max) = bound.max {
            node.insert("maximum".into(), number(max));
        }
    }
}

/// An integral bound as a JSON integer (so integer keys read `1`, not `1.0`).
fn number(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 9e15 {
        Value::from(x as i64)
    } else {
        Value::from(x)
    }
}
