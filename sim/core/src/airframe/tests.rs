//! Tests of the airframe loader on the gym-pybullet-drones anchors, the shipped URDFs and bad input.

use std::path::{Path, PathBuf};

use super::*;

fn anchor(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/anchors/urdf")).join(name)
}

fn shipped(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf")).join(name)
}

fn yaw_balance(a: &Airframe) -> f64 {
    a.rotors
        .iter()
        .map(|r| r.spin.reaction_sign() * r.torque_coeff_nm_s2)
        .sum()
}

/// Loads a gym-pybullet-drones-convention file and checks what the convention fixes: four
/// rotors, the mass, a hover speed below the maximum, yaw balance, the prop0/prop1 spins.
fn gym_file(path: &Path, mass: f64) -> Airframe {
    let file = path.display();
    let a = load(path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.rotors.len(), 4, "{file}");
    assert_eq!(a.mass_kg, mass, "{file}");
    assert!(a.hover_speed_rad_s() < a.rotors[0].max_speed_rad_s, "{file}");
    assert!(yaw_balance(&a).abs() < 1e-18, "{file}");
    assert_eq!(a.rotors[0].spin, Spin::Ccw);
    assert_eq!(a.rotors[1].spin, Spin::Cw);
    a
}

#[test]
fn anchors_load() {
    for (file, mass) in [
        ("cf2x.urdf", 0.027),
        ("cf2p.urdf", 0.027),
        ("racer.urdf", 0.830),
        ("hb.urdf", 0.5),
    ] {
        let path = anchor(file);
        if !path.is_file() {
            eprintln!(
                "skipped: {} is not present (the public anchors are an extra check)",
                path.display()
            );
            continue;
        }
        let a = gym_file(&path, mass);
        assert!(
            a.visuals.iter().any(|v| matches!(v.shape, Shape::Mesh { .. })),
            "{file}"
        );
    }
}

/// The project's own files in the gym-pybullet-drones convention load as the anchors do.
#[test]
fn shipped_gym_convention_files_load() {
    for (file, mass) in [("cf2x.urdf", 0.027), ("racer.urdf", 0.830)] {
        gym_file(&shipped(file), mass);
    }
}

#[test]
fn cf2x_values() {
    let a = load(&shipped("cf2x.urdf")).unwrap();
    // kf = 3.16e-10 N/RPM^2 * (60 / (2 pi))^2 = 3.16e-10 * 91.189 = 2.88157e-8 N/(rad/s)^2.
    assert!((a.rotors[0].thrust_coeff_n_s2 - 2.881_574_462_788_086_6e-8).abs() < 1e-20);
    assert_eq!(a.rotors[0].position_m, [0.028, -0.028, 0.0]);
    assert_eq!(a.inertia_kg_m2[2][2], 2.17e-5);
    // w_max = sqrt(2.25 * 0.027 * 9.8 / (4 kf)), thrust-to-weight 2.25 at full speed.
    let t2w: f64 = a.rotors.iter().map(Rotor::max_thrust_n).sum::<f64>() / (0.027 * 9.8);
    assert!((t2w - 2.25).abs() < 1e-12);
}

#[test]
fn shipped_load() {
    let p = load(&shipped("paper_quad.urdf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.mass_kg, 0.74);
    assert_eq!(p.rotors.len(), 4);
    for r in &p.rotors {
        assert!((r.max_thrust_n() - 3.625).abs() < 1e-9, "{}", r.max_thrust_n());
        assert_eq!(r.inertia_kg_m2, 6e-5);
    }
    // U2 = (F4 - F2) L about +x and U3 = (F1 - F3) L about +y: torque of rotor i is r_i x F e_z.
    let lever = |i: usize| {
        let [x, y, _] = p.rotors[i].position_m;
        (y, -x) // (roll, pitch) torque per newton of thrust
    };
    assert_eq!((lever(3).0, lever(1).0), (0.1, -0.1));
    assert_eq!((lever(0).1, lever(2).1), (0.1, -0.1));
    let signs: Vec<f64> = p.rotors.iter().map(|r| r.spin.reaction_sign()).collect();
    assert_eq!(signs, [-1.0, 1.0, -1.0, 1.0]); // U4 = -tau1 + tau2 - tau3 + tau4
    assert_eq!(yaw_balance(&p), 0.0);

    let x = load(&shipped("x_quad.urdf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(x.rotors.len(), 4);
    assert_eq!(yaw_balance(&x), 0.0);
    assert!(x.hover_speed_rad_s() < x.rotors[0].max_speed_rad_s);
}

const GOOD_LINK: &str = r#"<link name="base_link"><inertial><origin xyz="0 0 0" rpy="0 0 0"/>
<mass value="MASS"/><inertia ixx="IXX" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.008"/></inertial></link>"#;
const ROTOR: &str = r#"<quadsim_rotor name="r1" xyz="0.1 0 0" spin="ccw" thrust_coeff="3e-5" torque_coeff="3e-7" max_speed="300" inertia="6e-5" EXTRA/>"#;

fn urdf(mass: &str, ixx: &str, rotor: bool, extra: &str) -> String {
    let link = GOOD_LINK.replace("MASS", mass).replace("IXX", ixx);
    let rotor = if rotor {
        ROTOR.replace("EXTRA", extra)
    } else {
        String::new()
    };
    format!(r#"<?xml version="1.0"?><robot name="t">{rotor}{link}</robot>"#)
}

fn err(text: &str) -> (AirframeError, String) {
    let e = load_str(text, Path::new("/tmp/bad_case.urdf")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("bad_case.urdf"), "{msg}");
    (e, msg)
}

#[test]
fn good_string_loads() {
    let a = load_str(&urdf("1", "0.004", true, ""), Path::new("x.urdf")).unwrap();
    assert_eq!(a.rotors[0].time_constant_s, DEFAULT_TIME_CONSTANT_S);
}

#[test]
fn bad_inputs() {
    let (e, m) = err(&urdf("0", "0.004", true, ""));
    assert!(
        matches!(e, AirframeError::Mass { .. }) && m.contains("base_link") && m.contains("mass"),
        "{m}"
    );
    let (e, m) = err(&urdf("1", "-0.004", true, ""));
    assert!(
        matches!(e, AirframeError::Inertia { .. }) && m.contains("<inertia>"),
        "{m}"
    );
    let (e, m) = err(&urdf("1", "0.004", false, ""));
    assert!(
        matches!(e, AirframeError::NoRotors { .. }) && m.contains("quadsim_rotor"),
        "{m}"
    );
    let (e, m) = err(&urdf("1", "0.004", true, r#"colour="red""#));
    assert!(
        matches!(e, AirframeError::UnknownAttribute { .. }) && m.contains("r1") && m.contains("colour"),
        "{m}"
    );
    let (e, m) = err(&urdf("1", "0.004", true, "").replace("max_speed=\"300\"", "max_speed=\"inf\""));
    assert!(
        matches!(e, AirframeError::Value { .. }) && m.contains("max_speed"),
        "{m}"
    );
    let (e, m) = err(&urdf("1", "0.004", true, "").replace("</robot>", "</robo>"));
    assert!(matches!(e, AirframeError::Xml { .. }) && m.contains("robo"), "{m}");
    // A collision mesh shapes the physics: one that cannot be read is an error.
    let mesh = urdf("1", "0.004", true, "").replace(
        "</inertial>",
        r#"</inertial><collision><geometry><mesh filename="package://q/m.obj"/></geometry></collision>"#,
    );
    let (e, m) = err(&mesh);
    assert!(
        matches!(e, AirframeError::Mesh { .. }) && m.contains("package://"),
        "{m}"
    );
    let (e, m) = err(&mesh.replace("package://q/m.obj", "nope.obj"));
    assert!(matches!(e, AirframeError::Mesh { .. }) && m.contains("nope.obj"), "{m}");
    let missing = load(Path::new("/nonexistent/missing.urdf")).unwrap_err();
    assert!(matches!(missing, AirframeError::Io { .. }) && missing.to_string().contains("missing.urdf"));
}

/// A visual mesh only changes the picture: one that cannot be found (or a URL) loads with a
/// note naming the link and the file, and the visual stays a mesh the scene draws as a box.
#[test]
fn a_missing_visual_mesh_is_a_note_not_an_error() {
    for file in ["nope.obj", "package://q/m.obj"] {
        let text = urdf("1", "0.004", true, "").replace(
            "</inertial>",
            &format!(r#"</inertial><visual><geometry><mesh filename="{file}"/></geometry></visual>"#),
        );
        let a = load_str(&text, Path::new("/tmp/visual_case.urdf")).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(a.notes.len(), 1, "{:?}", a.notes);
        let n = &a.notes[0];
        assert!(
            n.contains("base_link") && n.contains(file) && n.contains("drawn as a box"),
            "{n}"
        );
        assert!(matches!(a.visuals[0].shape, Shape::Mesh { .. }));
    }
}

/// gym-pybullet-drones files: an `arm` that disagrees with the rotor positions is a note
/// naming both values (the positions are flown), the attributes read and not used
/// (`max_speed_kmh`) are listed once, the downwash coefficients are read and noted as flown only
/// by `world.downwash.model = "gym_pybullet_drones"`, and the aerodynamic ones are used (rotor
/// drag, inflow, ground effect with the propeller radius); a file whose `arm` agrees says
/// nothing about it.
#[test]
fn gym_arm_and_ignored_properties_are_noted() {
    let text = std::fs::read_to_string(shipped("cf2x.urdf")).unwrap();
    let a = load_str(&text, &shipped("cf2x.urdf")).unwrap();
    assert!(!a.notes.iter().any(|n| n.contains("arm=")), "{:?}", a.notes);
    let ignored: Vec<&String> = a.notes.iter().filter(|n| n.contains("read and not used")).collect();
    assert_eq!(ignored.len(), 1, "{:?}", a.notes);
    assert!(ignored[0].contains("max_speed_kmh"), "{}", ignored[0]);
    for used in [
        "kf=",
        "km=",
        "thrust2weight=",
        "gnd_eff_coeff",
        "prop_radius",
        "drag_coeff",
        "dw_coeff",
    ] {
        assert!(!ignored[0].contains(used), "{used}: {}", ignored[0]);
    }
    let dw: Vec<&String> = a.notes.iter().filter(|n| n.contains("dw_coeff")).collect();
    assert_eq!(dw.len(), 1, "{:?}", a.notes);
    assert!(
        dw[0].contains("world.downwash.model = \"gym_pybullet_drones\""),
        "{}",
        dw[0]
    );
    assert_eq!(a.aero.gym_downwash, Some([2267.18, 0.16, -0.11]));
    // All three or none: one alone is a typed error naming the absent ones.
    let partial = text.replace(r#"dw_coeff_2=".16" dw_coeff_3="-.11""#, "");
    assert_ne!(partial, text);
    let e = load_str(&partial, &shipped("cf2x.urdf")).unwrap_err();
    assert!(
        matches!(&e, crate::airframe::AirframeError::Value { attribute, .. } if attribute == "dw_coeff_2 dw_coeff_3"),
        "{e}"
    );
    let none = text.replace(r#"dw_coeff_1="2267.18" dw_coeff_2=".16" dw_coeff_3="-.11""#, "");
    let b = load_str(&none, &shipped("cf2x.urdf")).unwrap();
    assert_eq!(b.aero.gym_downwash, None);
    assert!(!b.notes.iter().any(|n| n.contains("dw_coeff")), "{:?}", b.notes);
    // The values of cf2x.urdf (gym-pybullet-drones' own).
    assert_eq!(a.aero.rotor_drag_kg_rad, Some(9.1785e-7));
    assert_eq!(a.aero.induced_inflow_kg_rad, Some(10.311e-7));
    assert_eq!(
        a.aero.ground_effect,
        Some(crate::airframe::GroundEffectSpec::Empirical { coeff: 11.36859 })
    );
    assert!(a.rotors.iter().all(|r| r.radius_m == Some(2.31348e-2)));
    let wrong = load_str(&text.replace(r#"arm="0.0397""#, r#"arm="0.1""#), &shipped("cf2x.urdf")).unwrap();
    let arm: Vec<&String> = wrong.notes.iter().filter(|n| n.contains("arm=")).collect();
    assert_eq!(arm.len(), 1, "{:?}", wrong.notes);
    assert!(
        arm[0].contains("arm=\"0.1\"") && arm[0].contains("0.0395"),
        "{}",
        arm[0]
    );
    // The positions are flown, whatever `arm` says.
    assert_eq!(wrong.rotors, a.rotors);
}
