//! The topic plan of a vehicle's log: which column goes into which message.
//!
//! A logged row is split by meaning into up to five messages of one type each: `state` (the
//! true state, rotor speeds, applied inputs, wind, downwash, battery), `sensors` (`meas_*`),
//! `control` (`ref_*`, `cmd_*` and the controller's telemetry, where fault estimates are),
//! `faults` (the true injected faults `fault_*` and rotor health `health_w*`) and `obstacles`
//! (the dynamic obstacles' `obs_*` poses). Every message also carries the time `t` (s) as its
//! first field, so a plot against `t` reads exactly the CSV's time.

use quadsim_core::log::{ColumnInfo, base_name, describe};

/// The message kinds, in the order their topics are created.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// The true state and what acts on the vehicle.
    State,
    /// The measurements the controller saw.
    Sensors,
    /// References, commands and controller telemetry.
    Control,
    /// True injected faults and rotor health.
    Faults,
    /// The dynamic obstacles' poses and velocities.
    Obstacles,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 5] = [Kind::State, Kind::Sensors, Kind::Control, Kind::Faults, Kind::Obstacles];

    /// The topic's last segment (`/vehicle/state`).
    pub fn topic(self) -> &'static str {
        match self {
            Kind::State => "state",
            Kind::Sensors => "sensors",
            Kind::Control => "control",
            Kind::Faults => "faults",
            Kind::Obstacles => "obstacles",
        }
    }

    /// The protobuf message name (in package `quadsim`).
    pub fn message(self) -> &'static str {
        match self {
            Kind::State => "State",
            Kind::Sensors => "Sensors",
            Kind::Control => "Control",
            Kind::Faults => "Faults",
            Kind::Obstacles => "Obstacles",
        }
    }

    /// The kind of a column, by its name without unit. Telemetry (names the simulator does not
    /// write) is control.
    pub fn of(name: &str) -> Kind {
        if name.starts_with("meas_") {
            Kind::Sensors
        } else if name.starts_with("fault_") || name.starts_with("health_w") {
            Kind::Faults
        } else if name.starts_with(quadsim_core::log::obstacle_columns::PREFIX) {
            Kind::Obstacles
        } else if name.starts_with("ref_")
            || name.starts_with("cmd_")
            || describe(name).description == "controller telemetry"
        {
            Kind::Control
        } else {
            Kind::State
        }
    }
}

/// One message type of the plan: the columns it carries, after `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Topic {
    /// Its kind.
    pub kind: Kind,
    /// Indices of its columns in the row (without `t`).
    pub columns: Vec<usize>,
    /// Their documentation (name, unit, meaning), `t` first.
    pub fields: Vec<ColumnInfo>,
}

/// The columns of the vehicle's pose, when the log has them all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseColumns {
    /// x, y, z (m, world).
    pub position: [usize; 3],
    /// qw, qx, qy, qz (body to world).
    pub attitude: [usize; 4],
}

/// How a row of these columns is split into messages.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The time column.
    pub t: usize,
    /// The messages, in [`Kind::ALL`] order, those without columns left out.
    pub topics: Vec<Topic>,
    /// The pose, for the transforms.
    pub pose: Option<PoseColumns>,
}

impl Plan {
    /// The plan of a log with these columns (names with units, as the runner gives them).
    /// `None` when there is no `t` column.
    pub fn of(columns: &[String]) -> Option<Plan> {
        let index = |n: &str| columns.iter().position(|c| base_name(c) == n);
        let t = index("t")?;
        let topics = Kind::ALL
            .iter()
            .filter_map(|&kind| {
                let cols: Vec<usize> = (0..columns.len())
                    .filter(|&i| i != t && Kind::of(base_name(&columns[i])) == kind)
                    .collect();
                (!cols.is_empty()).then(|| Topic {
                    kind,
                    fields: std::iter::once(t)
                        .chain(cols.iter().copied())
                        .map(|i| describe(&columns[i]))
                        .collect(),
                    columns: cols,
                })
            })
            .collect();
        let pose = (|| {
            Some(PoseColumns {
                position: [index("x")?, index("y")?, index("z")?],
                attitude: [index("qw")?, index("qx")?, index("qy")?, index("qz")?],
            })
        })();
        Some(Plan { t, topics, pose })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_goes_to_exactly_one_topic_by_its_meaning() {
        let cols: Vec<String> = [
            "t[s]",
            "x[m]",
            "qw",
            "meas_p[rad/s]",
            "ref_z[m]",
            "cmd_U1[N]",
            "U1[N]",
            "w1[rad/s]",
            "fault_f_s_p[rad/s]",
            "health_w2",
            "obs_crate_x[m]",
            "f_a_hat_z",
            "wind_x[m/s]",
        ]
        .map(String::from)
        .to_vec();
        let plan = Plan::of(&cols).unwrap();
        let names = |k: Kind| -> Vec<&str> {
            let topic = plan.topics.iter().find(|t| t.kind == k).unwrap();
            assert_eq!(topic.fields[0].name, "t");
            topic.columns.iter().map(|&i| base_name(&cols[i])).collect()
        };
        assert_eq!(names(Kind::State), ["x", "qw", "U1", "w1", "wind_x"]);
        assert_eq!(names(Kind::Sensors), ["meas_p"]);
        assert_eq!(names(Kind::Control), ["ref_z", "cmd_U1", "f_a_hat_z"]);
        assert_eq!(names(Kind::Faults), ["fault_f_s_p", "health_w2"]);
        assert_eq!(names(Kind::Obstacles), ["obs_crate_x"]);
        let total: usize = plan.topics.iter().map(|t| t.columns.len()).sum();
        assert_eq!(total, cols.len() - 1);
        assert!(plan.pose.is_none(), "no y, z, qx... : no pose");
        assert!(Plan::of(&["x[m]".to_string()]).is_none());
    }
}
