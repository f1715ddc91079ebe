//! A world of several vehicles: a head-on collision between two vehicles conserves momentum,
//! and each vehicle's contact names the other.

use std::path::Path;

use quadsim_controllers::Command;

use super::{RigidWorld, VehicleSpec};
use crate::plant::PlantInput;
use crate::scenario::{BodyDragModel, InitialState, RigidPlantConfig};
use crate::world::WorldConfig;

fn cf2x() -> crate::airframe::Airframe {
    crate::airframe::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/cf2x.urdf")).expect("cf2x loads")
}

/// Two cf2x in free space (no gravity, no ground, no drag, rotors stopped), closing head on.
fn head_on(speed_a_m_s: f64, speed_b_m_s: f64) -> (RigidWorld, f64) {
    let af = cf2x();
    let mut cfg = RigidPlantConfig {
        ground: false,
        ..Default::default()
    };
    cfg.aero.body_drag = BodyDragModel::None;
    let a = InitialState {
        position_m: [-0.3, 0.0, 1.0],
        velocity_m_s: [speed_a_m_s, 0.0, 0.0],
        ..Default::default()
    };
    let b = InitialState {
        position_m: [0.3, 0.01, 1.0],
        velocity_m_s: [-speed_b_m_s, 0.0, 0.0],
        ..Default::default()
    };
    let specs = [("a", &a), ("b", &b)].map(|(name, initial)| VehicleSpec {
        name,
        airframe: &af,
        plant: &cfg,
        initial,
    });
    let world = RigidWorld::new(&specs, &cfg, &WorldConfig::default(), 0.0, 1.0 / 800.0).expect("world builds");
    (world, af.mass_kg)
}

fn input(command: &Command) -> PlantInput<'_> {
    PlantInput {
        command,
        actuator_fault: [0.0; 4],
        disturbance_rad_s2: [0.0; 3],
        wind_m_s: [0.0; 3],
        rotors: &[],
        push: crate::push::PushNow::default(),
        battery_cells_lost: 0,
    }
}

#[test]
fn a_head_on_collision_between_two_vehicles_conserves_momentum() {
    let (mut world, m) = head_on(2.0, 1.0);
    let stopped = Command::RotorSpeeds(vec![0.0; 4]);
    let momentum = |w: &RigidWorld| -> [f64; 3] {
        let (a, b) = (w.state(0).velocity_m_s, w.state(1).velocity_m_s);
        std::array::from_fn(|k| m * (a[k] + b[k]))
    };
    let before = momentum(&world);
    let mut contacts = [Vec::new(), Vec::new()];
    for _ in 0..400 {
        for i in 0..2 {
            world.prepare(i, &input(&stopped), 1.0 / 800.0);
        }
        world.step();
        for (i, c) in contacts.iter_mut().enumerate() {
            c.extend(world.take_contacts(i));
        }
    }
    let after = momentum(&world);
    // They met (the closing speed reversed or vanished) and each saw the other.
    let (va, vb) = (world.state(0).velocity_m_s[0], world.state(1).velocity_m_s[0]);
    assert!(
        va < 2.0 - 0.5 && vb > -1.0 + 0.5,
        "a {va} m/s, b {vb} m/s: no collision"
    );
    assert_eq!(contacts[0].first().map(|c| c.other.as_str()), Some("b"));
    assert_eq!(contacts[1].first().map(|c| c.other.as_str()), Some("a"));
    // Each is judged by its own speed before the contact.
    assert!((contacts[0][0].impact_speed_m_s - 2.0).abs() < 1e-9);
    assert!((contacts[1][0].impact_speed_m_s - 1.0).abs() < 1e-9);
    // The contact impulses are equal and opposite: momentum is kept to rounding (the solver
    // applies each impulse to both bodies), far inside the 0.5 % the obstacle tests allow.
    let p0 = m * 1.0;
    for k in 0..3 {
        assert!(
            (after[k] - before[k]).abs() < 1e-9 * p0,
            "axis {k}: {} -> {} kg m/s",
            before[k],
            after[k]
        );
    }
    // Energy is not created (restitution <= 1).
    let ke = |v: [f64; 3]| 0.5 * m * v.iter().map(|x| x * x).sum::<f64>();
    let e0 = ke([2.0, 0.0, 0.0]) + ke([1.0, 0.0, 0.0]);
    let e1 = ke(world.state(0).velocity_m_s) + ke(world.state(1).velocity_m_s);
    assert!(e1 <= e0 * (1.0 + 1e-9), "kinetic energy {e0} -> {e1} J");
}

#[test]
fn a_cut_vehicle_falls_and_a_removed_one_stops() {
    let af = cf2x();
    let cfg = RigidPlantConfig::default();
    let inits = [[0.0, 0.0, 2.0], [5.0, 0.0, 2.0]].map(|p| InitialState {
        position_m: p,
        ..Default::default()
    });
    let specs = [("a", &inits[0]), ("b", &inits[1])].map(|(name, initial)| VehicleSpec {
        name,
        airframe: &af,
        plant: &cfg,
        initial,
    });
    let mut world = RigidWorld::new(&specs, &cfg, &WorldConfig::default(), 9.81, 1.0 / 800.0).unwrap();
    // Full thrust on both for one step, then both motors cut and b taken out.
    let full = Command::Wrench([10.0 * af.mass_kg * 9.81, 0.0, 0.0, 0.0]);
    for i in 0..2 {
        world.prepare(i, &input(&full), 1.0 / 800.0);
    }
    world.step();
    world.cut_motors(0);
    world.remove(1);
    let z_b = world.state(1).position_m[2];
    for _ in 0..400 {
        world.step();
    }
    // a falls freely for 0.5 s (its rotors no longer push: forces persist in rapier until
    // reset), b stays where it was taken out.
    let dz = world.state(0).position_m[2] - 2.0;
    let free_fall = -0.5 * 9.81 * 0.5f64.powi(2);
    assert!(dz < 0.8 * free_fall, "a moved {dz} m (free fall {free_fall} m)");
    assert_eq!(world.state(1).position_m[2], z_b);
}
