//! The log schema: what each column of a run log holds and in which unit.
//!
//! Inside the program, column names carry their unit in brackets (`x[m]`, `p[rad/s]`); the CSV
//! header has the plain names, and `<log>.columns.json` beside it documents each column with
//! [`describe`].

/// Column name without its `[unit]` suffix.
pub fn base_name(column: &str) -> &str {
    column.split_once('[').map_or(column, |(n, _)| n)
}

/// What a battery column (`[plant.rigid.battery]`) holds, if `name` is one.
fn battery(name: &str) -> Option<&'static str> {
    Some(match name {
        "battery_v" => "battery terminal voltage (open-circuit voltage minus the internal resistance's sag)",
        "battery_i" => "battery current drawn by the motors",
        "battery_soc" => "battery state of charge (1 full, 0 empty)",
        _ => return None,
    })
}

/// One column as documented in a log's `*.columns.json`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ColumnInfo {
    /// The CSV header name (letters, digits and `_`: what numpy, pandas and MATLAB use as is).
    pub name: String,
    /// SI unit (`1` for dimensionless, empty for the unitless quaternion components).
    pub unit: String,
    /// What the column holds.
    pub description: String,
}

/// What a column of the log holds, from its name (`x[m]`, `meas_p[rad/s]`, `w3[rad/s]`, ...).
/// Names the simulator does not write are described as controller telemetry.
pub fn describe(column: &str) -> ColumnInfo {
    let (name, unit) = match column.split_once('[') {
        Some((n, u)) => (n, u.trim_end_matches(']')),
        None => (column, ""),
    };
    let axis = |n: &str| -> Option<&'static str> {
        Some(match n {
            "x" | "y" | "z" => "world-frame position (Z up)",
            "vx" | "vy" | "vz" => "world-frame velocity",
            "roll" | "pitch" | "yaw" => "Z-Y-X Euler angle",
            "p" | "q" | "r" => "body angular rate (gyroscope axis)",
            "ax" | "ay" | "az" => "specific force in the body frame (accelerometer axis)",
            _ => return None,
        })
    };
    let description = if name == "t" {
        "simulation time".to_string()
    } else if let Some(d) = super::obstacle_columns::describe(name) {
        d
    } else if let Some(a) = axis(name) {
        format!("true {a}: {name}")
    } else if matches!(name, "qw" | "qx" | "qy" | "qz") {
        format!("true attitude quaternion, body to world: {name}")
    } else if let Some(base) = name.strip_suffix("_rate") {
        format!("true Z-Y-X Euler-angle rate of {base}")
    } else if let Some(m) = name.strip_prefix("meas_") {
        format!("measured {m} as the controller saw it (sensor models and faults applied)")
    } else if let Some(r) = name.strip_prefix("ref_") {
        format!("reference {r} (roll and pitch: the controller's attitude reference)")
    } else if let Some(u) = name.strip_prefix("cmd_") {
        format!("commanded {u} (NaN for rotor-speed commands)")
    } else if matches!(name, "U1" | "U2" | "U3" | "U4") {
        format!(
            "applied {name} (mean over the physics tick, without faults): thrust U1, torques U2 to U4 about body x, y, z"
        )
    } else if let Some(f) = name.strip_prefix("dw_f") {
        format!("downwash force of the other vehicles' wakes on this one, world frame: {f}")
    } else if let Some(w) = name.strip_prefix("wind_") {
        format!("wind velocity at the vehicle, world frame: {w}")
    } else if let Some(f) = name.strip_prefix("fault_") {
        format!("true injected fault on {f} (additive; 0 when inactive)")
    } else if let Some(d) = battery(name) {
        d.to_string()
    } else if let Some(k) = name.strip_prefix("health_w") {
        format!("effectiveness of rotor {k} (1 healthy, 0 lost)")
    } else if name.len() > 1 && name.starts_with('w') && name[1..].chars().all(|c| c.is_ascii_digit()) {
        format!("speed of rotor {}", &name[1..])
    } else {
        "controller telemetry".to_string()
    };
    ColumnInfo {
        name: name.to_string(),
        unit: unit.to_string(),
        description,
    }
}
