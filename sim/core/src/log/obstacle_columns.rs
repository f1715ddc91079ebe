//! Log columns of the dynamic obstacles: ten per obstacle, `obs_<name>_x[m]`, `_y`, `_z`,
//! `_qw`, `_qx`, `_qy`, `_qz`, `_vx[m/s]`, `_vy`, `_vz` (see [`crate::plant::ObstaclePose`]).
//!
//! `<name>` is the obstacle's display name made numpy-safe: every character that is not an
//! ASCII letter or digit becomes `_` (`Crate #2` -> `Crate__2`); a name already taken by an
//! earlier dynamic obstacle gets `_2`, `_3`, ... appended. Fixed obstacles get no columns.
//! The suffixes have no `_`, so a column splits back into its obstacle and quantity at its
//! last `_`.

use crate::world::Obstacle;

/// The quantity suffixes of one obstacle's columns, with their units (empty: unitless).
pub const POSE_SUFFIXES: [(&str, &str); 10] = [
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    ("qw", ""),
    ("qx", ""),
    ("qy", ""),
    ("qz", ""),
    ("vx", "m/s"),
    ("vy", "m/s"),
    ("vz", "m/s"),
];

/// Column prefix of every column of the log's dynamic obstacles.
pub const PREFIX: &str = "obs_";

/// The sanitised, unique name of each dynamic obstacle of `obstacles`, in their order (fixed
/// ones skipped): what follows [`PREFIX`] in its columns.
pub fn dynamic_obstacle_names(obstacles: &[Obstacle]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (i, o) in obstacles.iter().enumerate().filter(|(_, o)| o.dynamic) {
        let base: String = o
            .display_name(i)
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let base = if base.is_empty() { format!("obstacle{i}") } else { base };
        let mut name = base.clone();
        let mut k = 2;
        while names.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        names.push(name);
    }
    names
}

/// The ten column names (with units) of the obstacle named `name` (a name of
/// [`dynamic_obstacle_names`]), in the order of [`POSE_SUFFIXES`].
pub fn pose_columns(name: &str) -> [String; 10] {
    POSE_SUFFIXES.map(|(q, u)| {
        if u.is_empty() {
            format!("{PREFIX}{name}_{q}")
        } else {
            format!("{PREFIX}{name}_{q}[{u}]")
        }
    })
}

/// What an obstacle column (without its unit) holds, if `name` is one.
pub fn describe(name: &str) -> Option<String> {
    let (obstacle, q) = name.strip_prefix(PREFIX)?.rsplit_once('_')?;
    let what = match q {
        "x" | "y" | "z" => "world-frame position of its frame (Z up)",
        "qw" | "qx" | "qy" | "qz" => "attitude quaternion, obstacle frame to world",
        "vx" | "vy" | "vz" => "world-frame velocity of its centre of mass",
        _ => return None,
    };
    Some(format!("dynamic obstacle `{obstacle}`: {what}: {q}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::ObstacleShape;

    fn obstacle(name: Option<&str>, dynamic: bool) -> Obstacle {
        Obstacle {
            name: name.map(String::from),
            shape: ObstacleShape::Sphere { radius_m: 1.0 },
            position_m: [0.0; 3],
            rpy_rad: [0.0; 3],
            dynamic,
            density_kg_m3: 500.0,
            friction: 0.7,
            restitution: 0.2,
            color_rgb: None,
        }
    }

    #[test]
    fn names_are_numpy_safe_unique_and_only_for_dynamic_obstacles() {
        let obs = [
            obstacle(Some("Crate #2"), true),
            obstacle(Some("wall"), false),
            obstacle(Some("Crate_#2"), true),
            obstacle(None, true),
            obstacle(Some("Crate__2"), true),
            obstacle(Some(""), true),
        ];
        let names = dynamic_obstacle_names(&obs);
        assert_eq!(
            names,
            ["Crate__2", "Crate__2_2", "obstacle3", "Crate__2_3", "obstacle5"]
        );
        let cols: Vec<String> = names.iter().flat_map(|n| pose_columns(n)).collect();
        for c in &cols {
            let bare = crate::log::base_name(c);
            assert!(bare.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'), "{c}");
            assert!(describe(bare).is_some(), "{c} is not described");
        }
        let mut unique = cols.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), cols.len(), "columns repeat: {cols:?}");
        assert_eq!(pose_columns("a")[0], "obs_a_x[m]");
        assert_eq!(pose_columns("a")[3], "obs_a_qw");
        assert_eq!(
            describe("obs_a_b_vz").unwrap(),
            "dynamic obstacle `a_b`: world-frame velocity of its centre of mass: vz"
        );
        assert_eq!(describe("obs_a_w"), None);
        // `log.columns.json` describes them through the log's `describe`.
        let info = crate::log::describe("obs_x_rate_vx[m/s]");
        assert_eq!((info.name.as_str(), info.unit.as_str()), ("obs_x_rate_vx", "m/s"));
        assert!(info.description.starts_with("dynamic obstacle `x_rate`"), "{info:?}");
    }
}
