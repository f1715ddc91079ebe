//! The downwash between vehicles against momentum theory, its own flux budget, a fine
//! numerical integral, gym-pybullet-drones' numbers, and the symmetries it must keep.

use std::f64::consts::PI;
use std::path::Path;

use super::downwash::{
    Disk, Downwash, DownwashError, GymCoefficients, VehicleParams, VehicleWake, Wrench, disks_world, to_world, up_world,
};
use super::force_model::{AirState, ForceModel, RotorDiskBody};
use crate::airframe::{self, Airframe};
use crate::scenario::RigidPlantConfig;
use crate::world::downwash::{DownwashConfig, DownwashModel};

const RHO: f64 = 1.225;
const G: f64 = 9.81;
/// cf2x: gym-pybullet-drones' `prop_radius`, m.
const R: f64 = 0.023_134_8;
/// cf2x: mass, kg.
const MASS: f64 = 0.027;
/// cf2x: hover thrust per rotor, N.
const T: f64 = MASS * G / 4.0;
/// cf2x: rotor hubs, body frame, m.
const HUBS: [[f64; 3]; 4] = [
    [0.028, -0.028, 0.0],
    [-0.028, -0.028, 0.0],
    [-0.028, 0.028, 0.0],
    [0.028, 0.028, 0.0],
];

fn cf2x() -> Airframe {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/cf2x.urdf");
    airframe::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn config(model: DownwashModel) -> DownwashConfig {
    DownwashConfig {
        enabled: true,
        model,
        ..DownwashConfig::default()
    }
}

fn momentum(cfg: &DownwashConfig) -> Downwash {
    let p = VehicleParams {
        rotor_radius_m: Some(R),
        ..VehicleParams::default()
    };
    Downwash::new(cfg, RHO, &[p; 2]).unwrap()
}

fn disk(hub_m: [f64; 3], axis: [f64; 3]) -> Disk {
    Disk {
        hub_m,
        axis,
        thrust_n: T,
        radius_m: R,
    }
}

const UP: [f64; 3] = [0.0, 0.0, 1.0];

/// A hovering cf2x whose centre of mass (the base link origin) is at `at`, tilted by `q`.
fn cf2x_disks(at: [f64; 3], q: [f64; 4]) -> Vec<Disk> {
    let body: Vec<RotorDiskBody> = HUBS
        .iter()
        .map(|h| RotorDiskBody {
            hub_m: *h,
            axis: UP,
            thrust_n: T,
            radius_m: R,
        })
        .collect();
    let mut out = Vec::new();
    disks_world(&body, at, q, &mut out);
    out
}

fn vehicle<'a>(at: [f64; 3], q: [f64; 4], disks: &'a [Disk]) -> VehicleWake<'a> {
    let af = cf2x();
    VehicleWake {
        com_m: at,
        up: up_world(q),
        disks,
        gym: Some(GymCoefficients {
            dw_coeff: af.aero.gym_downwash.unwrap(),
            prop_radius_m: af.rotors[0].radius_m.unwrap(),
        }),
    }
}

const LEVEL: [f64; 4] = [1.0, 0.0, 0.0, 0.0];

/// The force on a hovering cf2x `dz` below another, coaxial (both level).
fn stacked(dw: &mut Downwash, dz: f64, dx: f64) -> Wrench {
    let (a, b) = (cf2x_disks([0.0, 0.0, dz], LEVEL), cf2x_disks([dx, 0.0, 0.0], LEVEL));
    let v = [vehicle([0.0, 0.0, dz], LEVEL, &a), vehicle([dx, 0.0, 0.0], LEVEL, &b)];
    let mut out = Vec::new();
    dw.wrenches(&v, &mut out);
    assert_eq!(out[0], Wrench::default(), "the upper vehicle feels nothing");
    out[1]
}

/// At the disk the centreline speed is momentum theory's `v = sqrt(T / (2 rho A))` (4.0 m/s on
/// cf2x) and the width `sqrt(2) R`; without spreading it tends to `2 v` with the width `R /
/// sqrt(2)` far down (the fully contracted actuator-disk wake); nothing above the disk.
#[test]
fn the_jet_starts_at_the_induced_velocity_and_contracts_to_twice_it() {
    let dw = momentum(&config(DownwashModel::Momentum));
    let d = disk([0.0; 3], UP);
    let v = (T / (2.0 * RHO * PI * R * R)).sqrt();
    assert!((v - 4.0).abs() < 0.02, "{v}");
    assert_eq!(dw.induced_velocity_m_s(&d), v);
    let at = dw.jet(&d, 0.0).unwrap();
    assert!((at.centre_m_s - v).abs() < 1e-12 * v);
    assert!((at.sigma_m - 2f64.sqrt() * R).abs() < 1e-15);
    assert!((dw.wake_velocity_m_s(&d, [0.0, 0.0, -1e-12]) - v).abs() < 1e-9);
    assert_eq!(dw.wake_velocity_m_s(&d, [0.0, 0.0, 1e-6]), 0.0, "above the disk");
    assert!(dw.jet(&d, -0.1).is_none());
    let still = momentum(&DownwashConfig {
        spreading_rate: 0.0,
        ..config(DownwashModel::Momentum)
    });
    let far = still.jet(&d, 1000.0 * R).unwrap();
    assert!((far.centre_m_s / (2.0 * v) - 1.0).abs() < 1e-6, "{}", far.centre_m_s);
    assert!((far.sigma_m * 2f64.sqrt() / R - 1.0).abs() < 1e-6);
    // The axial speed of the actuator disk, v (1 + s / sqrt(s^2 + R^2)), at one radius below.
    let one = still.jet(&d, R).unwrap();
    assert!((one.centre_m_s / (v * (1.0 + 0.5f64.sqrt())) - 1.0).abs() < 1e-12);
    // With spreading the jet slows like a round jet, as 1 / sigma, its width growing by k per m
    // far down: between 1 m and 2 m by 0.08 m.
    let (w1, w2) = (dw.jet(&d, 1.0).unwrap(), dw.jet(&d, 2.0).unwrap());
    assert!((w1.centre_m_s / w2.centre_m_s - w2.sigma_m / w1.sigma_m).abs() < 1e-12);
    assert!((w2.sigma_m - w1.sigma_m - 0.08).abs() < 1e-4, "{w1:?} {w2:?}");
    // No thrust, no wake.
    let idle = Disk { thrust_n: 0.0, ..d };
    assert!(dw.jet(&idle, 0.1).is_none());
}

/// The momentum flux `rho integral w^2 dA` through a plane normal to the wake, integrated
/// numerically over the whole jet, is the thrust within 1e-3, at every distance (the axis
/// tilted to exercise the geometry).
#[test]
fn the_momentum_flux_below_the_disk_is_the_thrust() {
    let dw = momentum(&config(DownwashModel::Momentum));
    let axis = {
        let a: [f64; 3] = [0.3, -0.2, 1.0];
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        a.map(|x| x / n)
    };
    let d = disk([1.0, 2.0, 3.0], axis);
    // A unit vector normal to the axis.
    let e = {
        let c = [axis[1], -axis[0], 0.0];
        let n = c[0].hypot(c[1]);
        c.map(|x| x / n)
    };
    // Just below the disk (in its plane, rounding may put a point above it).
    for s in [1e-9, R, 2.0 * R, 0.1, 0.5, 1.0, 2.0] {
        let sigma = dw.jet(&d, s).unwrap().sigma_m;
        let centre: [f64; 3] = std::array::from_fn(|k| d.hub_m[k] - s * axis[k]);
        // Simpson in r over [0, 8 sigma]; the profile is axisymmetric (checked at one angle
        // more below).
        let n = 2000;
        let h = 8.0 * sigma / n as f64;
        let mut sum = 0.0;
        for i in 0..=n {
            let r = i as f64 * h;
            let p = std::array::from_fn(|k| centre[k] + r * e[k]);
            let w = dw.wake_velocity_m_s(&d, p);
            let c = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += c * 2.0 * PI * r * w * w;
        }
        let flux = RHO * sum * h / 3.0;
        assert!((flux / T - 1.0).abs() < 1e-3, "s {s}: flux {flux} vs thrust {T}");
    }
}

/// A fine Cartesian integral of `rho integral w^2 dA` over the disk `lower` (axis z), N.
fn fine_flux(dw: &Downwash, upper: &Disk, lower: &Disk) -> f64 {
    let n = 600;
    let h = 2.0 * lower.radius_m / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let x = -lower.radius_m + (i as f64 + 0.5) * h;
            let y = -lower.radius_m + (j as f64 + 0.5) * h;
            if x * x + y * y <= lower.radius_m * lower.radius_m {
                let p = [lower.hub_m[0] + x, lower.hub_m[1] + y, lower.hub_m[2]];
                let w = dw.wake_velocity_m_s(upper, p);
                sum += w * w;
            }
        }
    }
    RHO * sum * h * h
}

/// The 60-point rule on a lower disk matches a fine integral of `rho w^2` within 1 % (coaxial,
/// offset to the disk's edge and beyond, near and far), and the force is along the wake;
/// nothing with `absorption = 0`, nothing on a disk above.
#[test]
fn the_force_on_a_lower_disk_is_the_momentum_flux_through_it() {
    let dw = momentum(&config(DownwashModel::Momentum));
    let upper = disk([0.0; 3], UP);
    for dz in [2.0 * R, 0.1, 0.5, 1.0] {
        for dx in [0.0, 0.5 * R, R, 2.0 * R, 3.0 * R] {
            let lower = disk([dx, 0.0, -dz], UP);
            let f = dw.disk_force_n(&upper, &lower);
            let fine = fine_flux(&dw, &upper, &lower);
            assert!(f[2] < 0.0 && f[0] == 0.0 && f[1] == 0.0, "{f:?}");
            assert!(
                (-f[2] / fine - 1.0).abs() < 0.01,
                "dz {dz} dx {dx}: {} vs {fine}",
                -f[2]
            );
        }
    }
    // Coaxial at one diameter: the share of the jet's flux inside R, 1 - exp(-R^2 / sigma^2).
    let lower = disk([0.0, 0.0, -2.0 * R], UP);
    let sigma = dw.jet(&upper, 2.0 * R).unwrap().sigma_m;
    let expected = T * (1.0 - (-R * R / (sigma * sigma)).exp());
    let f = -dw.disk_force_n(&upper, &lower)[2];
    assert!((f / expected - 1.0).abs() < 2e-3, "{f} vs {expected}");
    let half = DownwashConfig {
        absorption: 0.5,
        ..config(DownwashModel::Momentum)
    };
    let f_half = -momentum(&half).disk_force_n(&upper, &lower)[2];
    assert!((f_half / f - 0.5).abs() < 1e-12);
    let none = DownwashConfig {
        absorption: 0.0,
        ..config(DownwashModel::Momentum)
    };
    assert_eq!(momentum(&none).disk_force_n(&upper, &lower), [0.0; 3]);
    let above = disk([0.0, 0.0, 2.0 * R], UP);
    assert_eq!(dw.disk_force_n(&upper, &above), [0.0; 3]);
    // A tilted wake pushes along itself.
    let tilted = disk([0.0; 3], [0.0, 0.6, 0.8]);
    let f = dw.disk_force_n(&tilted, &disk([0.0, -0.06, -0.08], UP));
    assert!(f[1] < 0.0 && f[2] < 0.0 && (f[1] / f[2] - 0.75).abs() < 1e-12, "{f:?}");
}

/// The force on a lower vehicle falls with the lateral offset, and the torque tilts it towards
/// the wake: offset along +x, its near (-x) rotors are pushed down more, so the torque about y
/// is negative (body z towards -x); offset along +y, the torque about x is positive (body z
/// towards -y).
#[test]
fn the_force_falls_with_the_offset_and_the_torque_tilts_the_vehicle_into_the_wake() {
    let mut dw = momentum(&config(DownwashModel::Momentum));
    let mut last = f64::INFINITY;
    for dx in [0.0, 0.02, 0.04, 0.08, 0.12, 0.2, 0.4] {
        let w = stacked(&mut dw, 0.3, dx);
        let f = -w.force_n[2];
        assert!(f < last, "dx {dx}: {f} !< {last}");
        last = f;
        if dx > 0.0 && dx < 0.2 {
            assert!(w.torque_nm[1] < 0.0, "dx {dx}: {:?}", w.torque_nm);
        }
    }
    assert!(stacked(&mut dw, 0.3, 0.0).torque_nm[1].abs() < 1e-15);
    let (a, b) = (cf2x_disks([0.0, 0.0, 0.3], LEVEL), cf2x_disks([0.0, 0.05, 0.0], LEVEL));
    let v = [
        vehicle([0.0, 0.0, 0.3], LEVEL, &a),
        vehicle([0.0, 0.05, 0.0], LEVEL, &b),
    ];
    let mut out = Vec::new();
    dw.wrenches(&v, &mut out);
    assert!(out[1].torque_nm[0] > 0.0, "{:?}", out[1]);
}

/// A vehicle never feels its own wake, a vehicle above another feels nothing from it, and a
/// disabled downwash gives zeros.
#[test]
fn own_and_lower_wakes_do_nothing() {
    let mut dw = momentum(&config(DownwashModel::Momentum));
    let a = cf2x_disks([0.0; 3], LEVEL);
    let mut out = vec![Wrench::default(); 5];
    dw.wrenches(&[vehicle([0.0; 3], LEVEL, &a)], &mut out);
    assert_eq!(out, vec![Wrench::default()]);
    assert!(stacked(&mut dw, 0.3, 0.0).force_n[2] < 0.0);
    let mut off = momentum(&DownwashConfig::default());
    assert_eq!(stacked(&mut off, 0.3, 0.0), Wrench::default());
}

/// The forces on a coaxial lower cf2x (both hovering, level, rotors above rotors), momentum
/// and gym-pybullet-drones models, against the table of `docs/downwash.md` (0.5 %).
#[test]
fn the_documented_table_holds() {
    let mut dw = momentum(&config(DownwashModel::Momentum));
    let af = cf2x();
    let fm = ForceModel::new(&af, &RigidPlantConfig::default(), G).unwrap();
    let p = VehicleParams::of(&af, &fm);
    let mut gym = Downwash::new(&config(DownwashModel::GymPybulletDrones), RHO, &[p; 2]).unwrap();
    let weight = MASS * G;
    // (distance m, momentum N, gym N)
    let table = [
        (2.0 * R, 0.19048, 35.425),
        (0.1, 0.16440, 7.5840),
        (0.25, 0.11478, 1.2134),
        (0.5, 0.080885, 0.30336),
        (1.0, 0.043875, 0.075840),
        (2.0, 0.016430, 0.018960),
    ];
    for (dz, m, g) in table {
        let fm = -stacked(&mut dw, dz, 0.0).force_n[2];
        let fg = -stacked(&mut gym, dz, 0.0).force_n[2];
        println!(
            "| {dz:.4} | {fm:.5} | {:.3} | {fg:.5} | {:.2} |",
            fm / weight,
            fg / weight
        );
        assert!((fm / m - 1.0).abs() < 5e-3, "momentum at {dz} m: {fm} vs {m}");
        assert!((fg / g - 1.0).abs() < 5e-3, "gym at {dz} m: {fg} vs {g}");
    }
}

/// gym-pybullet-drones' fit on cf2x's coefficients: `alpha` 35.4 N one rotor diameter below and
/// 0.30 N at 0.5 m; `beta = 0.16 dz - 0.11` is negative below 0.6875 m and enters squared (its
/// magnitude is the width, as in gym), `beta = 0` gives no force rather than NaN; nothing
/// above, level or 10 m aside; the force acts along the lower vehicle's body -z at its centre
/// of mass (no torque).
#[test]
fn gym_pybullet_drones_numbers_and_domain() {
    let af = cf2x();
    let c = GymCoefficients {
        dw_coeff: af.aero.gym_downwash.unwrap(),
        prop_radius_m: af.rotors[0].radius_m.unwrap(),
    };
    assert!((Downwash::gym_force_n(&c, 2.0 * R, 0.0) - 35.42).abs() < 0.01);
    assert!((Downwash::gym_force_n(&c, 0.5, 0.0) - 0.3034).abs() < 1e-4);
    // At 0.5 m, beta = -0.03 m: the width is 0.03 m.
    let at = Downwash::gym_force_n(&c, 0.5, 0.03) / Downwash::gym_force_n(&c, 0.5, 0.0);
    assert!((at - (-0.5f64).exp()).abs() < 1e-9, "{at}");
    // The width passes through 0 at dz = -c3 / c2 = 0.6875 m.
    let zero = GymCoefficients {
        dw_coeff: [1.0, 0.25, -0.125],
        prop_radius_m: R,
    };
    assert_eq!(Downwash::gym_force_n(&zero, 0.5, 0.0), 0.0);
    assert_eq!(Downwash::gym_force_n(&zero, 0.5, 0.1), 0.0);
    assert!(Downwash::gym_force_n(&zero, 0.5 + 1e-6, 0.0) > 0.0);
    for dz in [0.0, -0.1] {
        assert_eq!(Downwash::gym_force_n(&c, dz, 0.0), 0.0);
    }
    assert_eq!(Downwash::gym_force_n(&c, 1.0, 10.0), 0.0);
    assert!(Downwash::gym_force_n(&c, 1.0, 9.9) >= 0.0);
    // Tilted lower vehicle: along its body -z, at its centre of mass.
    let fm = ForceModel::new(&af, &RigidPlantConfig::default(), G).unwrap();
    let mut gym = Downwash::new(
        &config(DownwashModel::GymPybulletDrones),
        RHO,
        &[VehicleParams::of(&af, &fm); 2],
    )
    .unwrap();
    let q = [0.2f64.cos(), 0.2f64.sin(), 0.0, 0.0]; // 0.4 rad of roll
    let (a, b) = (cf2x_disks([0.0, 0.0, 1.0], LEVEL), cf2x_disks([0.0; 3], q));
    let v = [vehicle([0.0, 0.0, 1.0], LEVEL, &a), vehicle([0.0; 3], q, &b)];
    let mut out = Vec::new();
    gym.wrenches(&v, &mut out);
    let f = out[1].force_n;
    let up = up_world(q);
    let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    assert!((n - Downwash::gym_force_n(&v[0].gym.unwrap(), 1.0, 0.0)).abs() < 1e-12);
    for k in 0..3 {
        assert!((f[k] + n * up[k]).abs() < 1e-12, "{f:?} vs {up:?}");
    }
    assert_eq!(out[1].torque_nm, [0.0; 3]);
    assert_eq!(out[0], Wrench::default());
}

/// Permuting the vehicles permutes the wrenches bit for bit (five vehicles, tilted, in
/// overlapping wakes).
#[test]
fn the_result_does_not_depend_on_the_vehicles_order() {
    let places: [([f64; 3], [f64; 4]); 5] = [
        ([0.0, 0.0, 1.0], LEVEL),
        ([0.03, -0.01, 0.7], [0.995, 0.05, -0.08, 0.02]),
        ([-0.02, 0.04, 0.4], [0.99, -0.1, 0.05, 0.3]),
        ([0.01, 0.0, 0.1], [0.998, 0.0, 0.06, 0.0]),
        ([0.05, 0.05, 0.4], LEVEL),
    ];
    for model in [DownwashModel::Momentum, DownwashModel::GymPybulletDrones] {
        let p = VehicleParams {
            rotor_radius_m: Some(R),
            gym_dw_coeff: cf2x().aero.gym_downwash,
            gym_prop_radius_m: Some(R),
        };
        let mut dw = Downwash::new(&config(model), RHO, &[p; 5]).unwrap();
        let disks: Vec<Vec<Disk>> = places.iter().map(|(at, q)| cf2x_disks(*at, *q)).collect();
        let run = |dw: &mut Downwash, order: &[usize]| {
            let v: Vec<VehicleWake<'_>> = order
                .iter()
                .map(|&i| vehicle(places[i].0, places[i].1, &disks[i]))
                .collect();
            let mut out = Vec::new();
            dw.wrenches(&v, &mut out);
            out
        };
        let base = run(&mut dw, &[0, 1, 2, 3, 4]);
        assert!(base[1..].iter().all(|w| w.force_n[2] < 0.0), "{base:?}");
        let bits = |w: &Wrench| {
            w.force_n
                .iter()
                .chain(&w.torque_nm)
                .map(|x| x.to_bits())
                .collect::<Vec<u64>>()
        };
        for order in [[4, 3, 2, 1, 0], [2, 0, 4, 1, 3], [1, 4, 0, 3, 2]] {
            let got = run(&mut dw, &order);
            for (slot, &i) in order.iter().enumerate() {
                assert_eq!(bits(&got[slot]), bits(&base[i]), "{model:?} {order:?}: vehicle {i}");
            }
        }
    }
}

/// [`Downwash::new`] names the vehicle and what its airframe lacks; a disabled downwash needs
/// nothing; a bad configuration or air density is an error.
#[test]
fn building_checks_what_each_model_needs() {
    let ok = VehicleParams {
        rotor_radius_m: Some(R),
        gym_dw_coeff: Some([1.0, 0.1, 0.0]),
        gym_prop_radius_m: Some(R),
    };
    let bare = VehicleParams::default();
    let e = Downwash::new(&config(DownwashModel::Momentum), RHO, &[ok, bare]).unwrap_err();
    assert_eq!(e, DownwashError::NoRotorRadius { vehicle: 1 });
    assert!(
        e.to_string().contains("vehicle 1") && e.to_string().contains("rotor_radius_m"),
        "{e}"
    );
    let gym = config(DownwashModel::GymPybulletDrones);
    let no_coeff = VehicleParams {
        gym_dw_coeff: None,
        ..ok
    };
    let e = Downwash::new(&gym, RHO, &[ok, ok, no_coeff]).unwrap_err();
    assert!(matches!(e, DownwashError::NoGymCoefficient { vehicle: 2, missing } if missing.contains("dw_coeff_1")));
    assert!(
        e.to_string().contains("vehicle 2") && e.to_string().contains("dw_coeff_3"),
        "{e}"
    );
    let no_prop = VehicleParams {
        gym_prop_radius_m: None,
        ..ok
    };
    let e = Downwash::new(&gym, RHO, &[no_prop]).unwrap_err();
    assert_eq!(
        e,
        DownwashError::NoGymCoefficient {
            vehicle: 0,
            missing: "prop_radius"
        }
    );
    // The momentum model needs no gym coefficients, and the gym model no rotor radius.
    Downwash::new(&config(DownwashModel::Momentum), RHO, &[no_coeff]).unwrap();
    let radiusless = VehicleParams {
        rotor_radius_m: None,
        ..ok
    };
    Downwash::new(&gym, RHO, &[radiusless]).unwrap();
    Downwash::new(&DownwashConfig::default(), RHO, &[bare, bare]).unwrap();
    for rho in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Downwash::new(&config(DownwashModel::Momentum), rho, &[ok]),
            Err(DownwashError::AirDensity(_))
        ));
    }
    let bad = DownwashConfig {
        absorption: 2.0,
        ..config(DownwashModel::Momentum)
    };
    let e = Downwash::new(&bad, RHO, &[ok]).unwrap_err();
    assert!(
        matches!(&e, DownwashError::Config(i) if i.key == "world.downwash.absorption"),
        "{e}"
    );
    // cf2x as shipped gives all of both models' needs.
    let af = cf2x();
    let p = VehicleParams::of(&af, &ForceModel::new(&af, &RigidPlantConfig::default(), G).unwrap());
    assert_eq!(p.rotor_radius_m, Some(R));
    assert_eq!(p.gym_prop_radius_m, Some(R));
    assert_eq!(p.gym_dw_coeff, Some([2267.18, 0.16, -0.11]));
}

/// The force model reports each rotor's hub, axis, radius and the thrust it applied in the last
/// tick (a rotor at half effectiveness: half the thrust), and [`disks_world`] places them
/// with the pose.
#[test]
fn the_force_model_reports_its_rotor_disks() {
    let af = cf2x();
    let mut fm = ForceModel::new(&af, &RigidPlantConfig::default(), G).unwrap();
    let mut disks = Vec::new();
    fm.rotor_disks_body(&mut disks);
    assert_eq!(disks.len(), 4);
    assert!(
        disks
            .iter()
            .all(|d| d.thrust_n == 0.0 && d.radius_m == R && d.axis == UP)
    );
    assert_eq!(fm.rotor_radius_m(), Some(R));
    fm.start_at_hover_speed(G);
    let rotors = [
        crate::faults::RotorCondition {
            effectiveness: 0.5,
            ..Default::default()
        },
        Default::default(),
        Default::default(),
        Default::default(),
    ];
    let cmd = quadsim_controllers::Command::Wrench([MASS * G, 0.0, 0.0, 0.0]);
    fm.command(&cmd);
    let input = super::PlantInput {
        command: &cmd,
        actuator_fault: [0.0; 4],
        disturbance_rad_s2: [0.0; 3],
        wind_m_s: [0.0; 3],
        rotors: &rotors,
        push: Default::default(),
        battery_cells_lost: 0,
    };
    let air = AirState {
        up_body: UP,
        com_height_m: 100.0,
        ..AirState::default()
    };
    fm.body_wrench(&input, &air, 1e-3);
    fm.rotor_disks_body(&mut disks);
    for (k, d) in disks.iter().enumerate() {
        assert_eq!(d.hub_m, af.rotors[k].position_m);
        let expected = if k == 0 { 0.5 * T } else { T };
        // Ground effect at 100 m adds 11.4 (R / 400 m)^2 = 4e-8.
        assert!(
            (d.thrust_n / expected - 1.0).abs() < 1e-7,
            "rotor {k}: {} vs {expected}",
            d.thrust_n
        );
    }
    // Placed: yawed by 90 degrees about z, at (1, 2, 3).
    let h = std::f64::consts::FRAC_PI_4;
    let q = [h.cos(), 0.0, 0.0, h.sin()];
    let mut world = Vec::new();
    disks_world(&disks, [1.0, 2.0, 3.0], q, &mut world);
    let hub = af.rotors[0].position_m;
    let expected = [1.0 - hub[1], 2.0 + hub[0], 3.0 + hub[2]];
    for k in 0..3 {
        assert!((world[0].hub_m[k] - expected[k]).abs() < 1e-12);
        assert!((to_world([1.0, 2.0, 3.0], q, hub)[k] - expected[k]).abs() < 1e-12);
        assert!((world[0].axis[k] - UP[k]).abs() < 1e-12);
    }
    assert_eq!(world[0].thrust_n, disks[0].thrust_n);
}
