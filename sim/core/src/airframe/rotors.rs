//! Rotor data, read from the raw XML (a second pass: `urdf-rs` drops unknown elements). Two
//! conventions, described in `urdf/README.md`: the project's `<quadsim_rotor>` elements (SI), and
//! gym-pybullet-drones' `<properties>` element with links `prop0_link`..`prop3_link`.

use std::f64::consts::PI;
use std::path::Path;

use super::error::AirframeError;
use super::model::{Airframe, AirframeAero, GroundEffectSpec, Rotor, Spin};
use super::urdf::finite;

/// Motor time constant used when a gym-pybullet-drones file gives none (ours), s.
pub const DEFAULT_TIME_CONSTANT_S: f64 = 0.02;
/// Rotor inertia used when a gym-pybullet-drones file gives none: this fraction of the base
/// link's Izz (ours; the paper's airframe has 6e-5 / 0.0084 = 0.007).
pub const DEFAULT_ROTOR_INERTIA_FRACTION_OF_IZZ: f64 = 0.005;
/// Factor from per-RPM^2 to per-(rad/s)^2 coefficients: (60 / (2 pi))^2.
pub const PER_RPM2_TO_PER_RAD_S2: f64 = (60.0 / (2.0 * PI)) * (60.0 / (2.0 * PI));

const QUADSIM_ATTRS: [&str; 12] = [
    "name",
    "xyz",
    "axis",
    "spin",
    "thrust_coeff",
    "torque_coeff",
    "time_constant",
    "time_constant_down",
    "min_speed",
    "max_speed",
    "inertia",
    "radius",
];
const AERO_ATTRS: [&str; 7] = [
    "body_drag",
    "rotor_drag",
    "induced_inflow",
    "translational_lift",
    "flapping",
    "ground_effect",
    "ground_effect_coeff",
];
const GYM_ATTRS: [&str; 13] = [
    "arm",
    "kf",
    "km",
    "thrust2weight",
    "max_speed_kmh",
    "gnd_eff_coeff",
    "prop_radius",
    "drag_coeff_xy",
    "drag_coeff_z",
    "dw_coeff_1",
    "dw_coeff_2",
    "dw_coeff_3",
    "name",
];

/// The rotors of the file and its aerodynamic coefficients, from whichever convention it uses.
pub(super) fn read(
    doc: &roxmltree::Document,
    robot: &urdf_rs::Robot,
    path: &Path,
    mass_kg: f64,
    base_izz: f64,
    notes: &mut Vec<String>,
) -> Result<(Vec<Rotor>, AirframeAero), AirframeError> {
    let root = doc.root_element();
    let own: Vec<roxmltree::Node> = root.children().filter(|n| n.has_tag_name("quadsim_rotor")).collect();
    let gym = root.children().find(|n| n.has_tag_name("properties"));
    let aero_nodes: Vec<roxmltree::Node> = root.children().filter(|n| n.has_tag_name("quadsim_aero")).collect();
    if aero_nodes.len() > 1 {
        return Err(bad(
            path,
            "<robot>",
            "quadsim_aero",
            format!("{} <quadsim_aero> elements; give at most one", aero_nodes.len()),
        ));
    }
    if let (Some(_), Some(_)) = (aero_nodes.first(), gym) {
        return Err(bad(
            path,
            "<robot>",
            "quadsim_aero / properties",
            "<quadsim_aero> belongs to the <quadsim_rotor> convention; a gym-pybullet-drones file gives \
             its aerodynamics in <properties>"
                .to_string(),
        ));
    }
    let rotors = rotors_of(&own, gym, robot, path, mass_kg, base_izz, notes)?;
    let aero = match (aero_nodes.first(), gym) {
        (Some(n), _) => quadsim_aero(*n, &rotors, path)?,
        (None, Some(p)) => gym_aero(p, path)?,
        (None, None) => AirframeAero::default(),
    };
    Ok((rotors, aero))
}

fn rotors_of(
    own: &[roxmltree::Node],
    gym: Option<roxmltree::Node>,
    robot: &urdf_rs::Robot,
    path: &Path,
    mass_kg: f64,
    base_izz: f64,
    notes: &mut Vec<String>,
) -> Result<Vec<Rotor>, AirframeError> {
    match (own.is_empty(), gym) {
        (false, Some(_)) => Err(AirframeError::Value {
            path: path.to_path_buf(),
            element: "<robot>".to_string(),
            attribute: "quadsim_rotor / properties".to_string(),
            reason: "both rotor conventions are present: use one".to_string(),
        }),
        (false, None) if own.len() > crate::limits::MAX_ROTORS => Err(AirframeError::Value {
            path: path.to_path_buf(),
            element: "<robot>".to_string(),
            attribute: "quadsim_rotor".to_string(),
            reason: format!(
                "{} rotors; at most {} are supported",
                own.len(),
                crate::limits::MAX_ROTORS
            ),
        }),
        (false, None) => own.iter().map(|n| quadsim_rotor(*n, path)).collect(),
        (true, Some(p)) => {
            let rotors = gym_rotors(p, robot, path, mass_kg, base_izz)?;
            notes.extend(gym_notes(p, &rotors, path)?);
            Ok(rotors)
        }
        (true, None) => Err(AirframeError::NoRotors {
            path: path.to_path_buf(),
        }),
    }
}

fn check_attrs(node: roxmltree::Node, el: &str, known: &[&str], path: &Path) -> Result<(), AirframeError> {
    for a in node.attributes() {
        if !known.contains(&a.name()) {
            return Err(AirframeError::UnknownAttribute {
                path: path.to_path_buf(),
                element: el.to_string(),
                attribute: a.name().to_string(),
                known: known.join(" "),
            });
        }
    }
    Ok(())
}

fn missing(path: &Path, el: &str, attr: &str) -> AirframeError {
    AirframeError::Missing {
        path: path.to_path_buf(),
        element: el.to_string(),
        attribute: attr.to_string(),
    }
}

fn bad(path: &Path, el: &str, attr: &str, reason: String) -> AirframeError {
    AirframeError::Value {
        path: path.to_path_buf(),
        element: el.to_string(),
        attribute: attr.to_string(),
        reason,
    }
}

/// Parses whitespace-separated finite numbers; exactly `N` of them.
fn numbers<const N: usize>(
    node: roxmltree::Node,
    el: &str,
    attr: &str,
    path: &Path,
) -> Result<Option<[f64; N]>, AirframeError> {
    let Some(text) = node.attribute(attr) else {
        return Ok(None);
    };
    let mut out = [0.0; N];
    let parts: Vec<&str> = text.split_whitespace().collect();
    if parts.len() != N {
        return Err(bad(path, el, attr, format!("expected {N} number(s), got `{text}`")));
    }
    for (o, p) in out.iter_mut().zip(parts) {
        let v: f64 = p
            .parse()
            .map_err(|_| bad(path, el, attr, format!("`{p}` is not a number")))?;
        *o = finite(path, el, attr, v)?;
    }
    Ok(Some(out))
}

fn number(node: roxmltree::Node, el: &str, attr: &str, path: &Path) -> Result<Option<f64>, AirframeError> {
    Ok(numbers::<1>(node, el, attr, path)?.map(|[v]| v))
}

fn required(node: roxmltree::Node, el: &str, attr: &str, path: &Path) -> Result<f64, AirframeError> {
    number(node, el, attr, path)?.ok_or_else(|| missing(path, el, attr))
}

fn non_negative(v: f64, el: &str, attr: &str, path: &Path) -> Result<f64, AirframeError> {
    super::urdf::check(path, el, attr, v, |k, v| crate::check::non_negative(k, v))
}

fn positive(v: f64, el: &str, attr: &str, path: &Path) -> Result<f64, AirframeError> {
    super::urdf::check(path, el, attr, v, |k, v| crate::check::positive(k, v))
}

/// One `<quadsim_rotor>` element (attributes in SI units).
fn quadsim_rotor(node: roxmltree::Node, path: &Path) -> Result<Rotor, AirframeError> {
    let name = node.attribute("name");
    let el = match name {
        Some(n) => format!("<quadsim_rotor name=\"{n}\">"),
        None => "<quadsim_rotor>".to_string(),
    };
    check_attrs(node, &el, &QUADSIM_ATTRS, path)?;
    let name = name.ok_or_else(|| missing(path, &el, "name"))?.to_string();
    let position_m = numbers::<3>(node, &el, "xyz", path)?.ok_or_else(|| missing(path, &el, "xyz"))?;
    let axis = numbers::<3>(node, &el, "axis", path)?.unwrap_or([0.0, 0.0, 1.0]);
    let norm = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
    if norm < 1e-9 {
        return Err(bad(path, &el, "axis", "must not be the zero vector".to_string()));
    }
    let axis = axis.map(|a| a / norm);
    if axis[2] <= 1e-6 {
        return Err(bad(
            path,
            &el,
            "axis",
            format!(
                "the thrust axis must point up (a positive body-z component: rotors lift the \
                 vehicle), got {}",
                node.attribute("axis").unwrap_or_default()
            ),
        ));
    }
    let spin = match node.attribute("spin").map(str::to_ascii_lowercase).as_deref() {
        Some("ccw") => Spin::Ccw,
        Some("cw") => Spin::Cw,
        Some(other) => return Err(bad(path, &el, "spin", format!("`{other}`: expected `ccw` or `cw`"))),
        None => return Err(missing(path, &el, "spin")),
    };
    let thrust = positive(required(node, &el, "thrust_coeff", path)?, &el, "thrust_coeff", path)?;
    let torque = non_negative(required(node, &el, "torque_coeff", path)?, &el, "torque_coeff", path)?;
    let tc = number(node, &el, "time_constant", path)?.unwrap_or(DEFAULT_TIME_CONSTANT_S);
    let tc = non_negative(tc, &el, "time_constant", path)?;
    let tc_down = number(node, &el, "time_constant_down", path)?.unwrap_or(tc);
    let tc_down = non_negative(tc_down, &el, "time_constant_down", path)?;
    let radius = match number(node, &el, "radius", path)? {
        Some(r) => Some(super::urdf::check(path, &el, "radius", r, |k, v| {
            crate::check::positive_at_most(k, v, crate::limits::MAX_SIZE_M, "m")
        })?),
        None => None,
    };
    let min = non_negative(
        number(node, &el, "min_speed", path)?.unwrap_or(0.0),
        &el,
        "min_speed",
        path,
    )?;
    let max = positive(required(node, &el, "max_speed", path)?, &el, "max_speed", path)?;
    if max <= min {
        return Err(bad(
            path,
            &el,
            "max_speed",
            format!("{max} must exceed min_speed {min}"),
        ));
    }
    let inertia = non_negative(required(node, &el, "inertia", path)?, &el, "inertia", path)?;
    Ok(Rotor {
        name,
        position_m,
        axis,
        spin,
        thrust_coeff_n_s2: thrust,
        torque_coeff_nm_s2: torque,
        time_constant_s: tc,
        time_constant_down_s: tc_down,
        min_speed_rad_s: min,
        max_speed_rad_s: max,
        inertia_kg_m2: inertia,
        radius_m: radius,
    })
}

/// A non-negative coefficient attribute of `<quadsim_aero>` (or `<properties>`), if given.
fn coefficient(node: roxmltree::Node, el: &str, attr: &str, path: &Path) -> Result<Option<f64>, AirframeError> {
    number(node, el, attr, path)?
        .map(|v| non_negative(v, el, attr, path))
        .transpose()
}

/// `<quadsim_aero body_drag="cx cy cz" rotor_drag induced_inflow translational_lift flapping
/// ground_effect="none|cheeseman_bennett|empirical" ground_effect_coeff/>` (SI, RotorPy's
/// coefficients; `urdf/README.md`).
fn quadsim_aero(node: roxmltree::Node, rotors: &[Rotor], path: &Path) -> Result<AirframeAero, AirframeError> {
    let el = "<quadsim_aero>";
    check_attrs(node, el, &AERO_ATTRS, path)?;
    let body_drag = numbers::<3>(node, el, "body_drag", path)?;
    if let Some(c) = body_drag {
        for v in c {
            non_negative(v, el, "body_drag", path)?;
        }
    }
    let coeff = coefficient(node, el, "ground_effect_coeff", path)?;
    let ground_effect = match node.attribute("ground_effect") {
        None | Some("none") => {
            if coeff.is_some() {
                return Err(bad(
                    path,
                    el,
                    "ground_effect_coeff",
                    "given without ground_effect=\"empirical\"".to_string(),
                ));
            }
            None
        }
        Some("cheeseman_bennett") => Some(GroundEffectSpec::CheesemanBennett),
        Some("empirical") => Some(GroundEffectSpec::Empirical {
            coeff: coeff.ok_or_else(|| missing(path, el, "ground_effect_coeff"))?,
        }),
        Some(other) => {
            return Err(bad(
                path,
                el,
                "ground_effect",
                format!("`{other}`: expected `none`, `cheeseman_bennett` or `empirical`"),
            ));
        }
    };
    if ground_effect.is_some() && rotors.iter().any(|r| r.radius_m.is_none()) {
        return Err(bad(
            path,
            el,
            "ground_effect",
            "ground effect needs every <quadsim_rotor> to give its `radius` (m)".to_string(),
        ));
    }
    Ok(AirframeAero {
        body_drag_n_s2_m2: body_drag,
        rotor_drag_kg_rad: coefficient(node, el, "rotor_drag", path)?,
        induced_inflow_kg_rad: coefficient(node, el, "induced_inflow", path)?,
        translational_lift_kg_m: coefficient(node, el, "translational_lift", path)?,
        flapping_kg_m_rad: coefficient(node, el, "flapping", path)?,
        ground_effect,
        gym_downwash: None,
    })
}

/// gym-pybullet-drones' `prop_radius`, m: `None` when absent or 0 (its `hb.urdf` gives 0).
fn gym_prop_radius(props: roxmltree::Node, path: &Path) -> Result<Option<f64>, AirframeError> {
    let el = "<properties>";
    Ok(match number(props, el, "prop_radius", path)? {
        Some(r) => Some(super::urdf::check(path, el, "prop_radius", r, |k, v| {
            crate::check::non_negative_at_most(k, v, crate::limits::MAX_SIZE_M, "m")
        })?)
        .filter(|r| *r > 0.0),
        None => None,
    })
}

/// gym-pybullet-drones' aerodynamics: `drag_coeff_xy` and `drag_coeff_z` (per rad/s, as its
/// `_drag` uses them) are RotorPy's rotor drag `k_d` and inflow `k_z` (both after Forster 2015);
/// `gnd_eff_coeff` with `prop_radius` its empirical ground effect; `dw_coeff_1..3` its
/// downwash (all three or none). A 0 is a model left off.
fn gym_aero(props: roxmltree::Node, path: &Path) -> Result<AirframeAero, AirframeError> {
    let el = "<properties>";
    // gym-pybullet-drones' files write 0 for a model they leave off (`hb.urdf`).
    let given = |attr: &str| -> Result<Option<f64>, AirframeError> {
        Ok(coefficient(props, el, attr, path)?.filter(|v| *v > 0.0))
    };
    let ground_effect = match (given("gnd_eff_coeff")?, gym_prop_radius(props, path)?) {
        (Some(coeff), Some(_)) => Some(GroundEffectSpec::Empirical { coeff }),
        _ => None,
    };
    Ok(AirframeAero {
        rotor_drag_kg_rad: given("drag_coeff_xy")?,
        induced_inflow_kg_rad: given("drag_coeff_z")?,
        ground_effect,
        gym_downwash: gym_downwash(props, path)?,
        ..AirframeAero::default()
    })
}

/// gym-pybullet-drones' `dw_coeff_1..3` (finite numbers): all three, or none of them.
fn gym_downwash(props: roxmltree::Node, path: &Path) -> Result<Option<[f64; 3]>, AirframeError> {
    let el = "<properties>";
    let c = [
        number(props, el, "dw_coeff_1", path)?,
        number(props, el, "dw_coeff_2", path)?,
        number(props, el, "dw_coeff_3", path)?,
    ];
    match c {
        [Some(a), Some(b), Some(c)] => Ok(Some([a, b, c])),
        [None, None, None] => Ok(None),
        _ => {
            let absent = (1..=3)
                .filter(|k| c[k - 1].is_none())
                .map(|k| format!("dw_coeff_{k}"))
                .collect::<Vec<_>>()
                .join(" ");
            Err(bad(
                path,
                el,
                &absent,
                "the downwash coefficients dw_coeff_1..3 are given together or not at all".to_string(),
            ))
        }
    }
}

/// The `<properties>` attributes quadsim reads (`arm` only to check it; `dw_coeff_*` flown by
/// `world.downwash.model = "gym_pybullet_drones"` only).
const GYM_USED: [&str; 12] = [
    "arm",
    "kf",
    "km",
    "thrust2weight",
    "name",
    "gnd_eff_coeff",
    "prop_radius",
    "drag_coeff_xy",
    "drag_coeff_z",
    "dw_coeff_1",
    "dw_coeff_2",
    "dw_coeff_3",
];
/// How far `arm` may be from the rotors' mean distance to the body axis, relative.
pub const ARM_TOLERANCE: f64 = 0.05;

/// What a gym-pybullet-drones file says that quadsim does not use: an `arm` that disagrees with
/// the rotor positions by more than [`ARM_TOLERANCE`] (the positions are flown), that the
/// downwash coefficients are flown only by `world.downwash.model = "gym_pybullet_drones"`, and
/// the attributes read but not used (`max_speed_kmh`), listed once.
fn gym_notes(props: roxmltree::Node, rotors: &[Rotor], path: &Path) -> Result<Vec<String>, AirframeError> {
    let el = "<properties>";
    let mut notes = Vec::new();
    if let Some(arm) = number(props, el, "arm", path)? {
        let mean = rotors
            .iter()
            .map(|r| r.position_m[0].hypot(r.position_m[1]))
            .sum::<f64>()
            / rotors.len() as f64;
        if (arm - mean).abs() > ARM_TOLERANCE * arm.abs().max(mean) {
            notes.push(format!(
                "{el} arm=\"{arm}\" m disagrees with the rotor positions of prop0_link..prop3_link \
                 ({mean:.6} m from the body axis on average): the positions are flown, `arm` is not used"
            ));
        }
    }
    let coeff = number(props, el, "gnd_eff_coeff", path)?.unwrap_or(0.0);
    if coeff > 0.0 && gym_prop_radius(props, path)?.is_none() {
        notes.push(format!(
            "{el} gnd_eff_coeff is read and not used: without a positive prop_radius there is no \
             ground effect"
        ));
    }
    if props.attribute("dw_coeff_1").is_some() {
        notes.push(format!(
            "{el} dw_coeff_1..3 (downwash, between vehicles) are flown only by \
             world.downwash.model = \"gym_pybullet_drones\" (quadsim's default model is momentum)"
        ));
    }
    let ignored: Vec<String> = props
        .attributes()
        .filter(|a| !GYM_USED.contains(&a.name()))
        .map(|a| format!("{}=\"{}\"", a.name(), a.value()))
        .collect();
    if !ignored.is_empty() {
        notes.push(format!(
            "{el} attributes read and not used: {} (quadsim does not cap the flight speed)",
            ignored.join(" ")
        ));
    }
    Ok(notes)
}

/// gym-pybullet-drones: `<properties kf km thrust2weight ...>` (kf, km per RPM^2) and the
/// zero-mass links `prop0_link`..`prop3_link`, whose `<inertial><origin xyz>` is the rotor position.
/// Spins: the simulator applies the yaw torque `-t0 + t1 - t2 + t3`, so prop0 and prop2 are
/// [`Spin::Ccw`] (reaction torque along -z) and prop1 and prop3 [`Spin::Cw`].
fn gym_rotors(
    props: roxmltree::Node,
    robot: &urdf_rs::Robot,
    path: &Path,
    mass_kg: f64,
    base_izz: f64,
) -> Result<Vec<Rotor>, AirframeError> {
    let el = "<properties>";
    check_attrs(props, el, &GYM_ATTRS, path)?;
    let kf = positive(required(props, el, "kf", path)?, el, "kf", path)? * PER_RPM2_TO_PER_RAD_S2;
    let km = non_negative(required(props, el, "km", path)?, el, "km", path)? * PER_RPM2_TO_PER_RAD_S2;
    let t2w = positive(required(props, el, "thrust2weight", path)?, el, "thrust2weight", path)?;
    let max_speed = (t2w * mass_kg * Airframe::GRAVITY_M_S2 / (4.0 * kf)).sqrt();
    let prop_radius = gym_prop_radius(props, path)?;
    (0..4)
        .map(|i| {
            let link_name = format!("prop{i}_link");
            let link = robot.links.iter().find(|l| l.name == link_name).ok_or_else(|| {
                missing(
                    path,
                    "<robot> (gym-pybullet-drones <properties>)",
                    &format!("<link name=\"{link_name}\">"),
                )
            })?;
            let lel = format!("link `{link_name}`");
            let mut position_m = link.inertial.origin.xyz.0;
            for x in &mut position_m {
                *x = finite(path, &lel, "<inertial><origin xyz>", *x)?;
            }
            Ok(Rotor {
                name: link_name,
                position_m,
                axis: [0.0, 0.0, 1.0],
                spin: if i % 2 == 0 { Spin::Ccw } else { Spin::Cw },
                thrust_coeff_n_s2: kf,
                torque_coeff_nm_s2: km,
                time_constant_s: DEFAULT_TIME_CONSTANT_S,
                time_constant_down_s: DEFAULT_TIME_CONSTANT_S,
                min_speed_rad_s: 0.0,
                max_speed_rad_s: max_speed,
                inertia_kg_m2: DEFAULT_ROTOR_INERTIA_FRACTION_OF_IZZ * base_izz,
                radius_m: prop_radius,
            })
        })
        .collect()
}
