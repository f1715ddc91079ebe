//! Contacts of the rigid plant with the shapes of the world at impact times known from the
//! geometry, ground friction and restitution, a struck dynamic crate, and the tilt and bounds
//! crash criteria. x_quad.urdf's collision box: 0.5 x 0.5 x 0.06 m, centred 0.01 m above the
//! base link (front face 0.25 m ahead of it, bottom 0.02 m below it).

use quadsim::runner::{RunReport, Status};

use crate::common::{FixedSpeeds, airframe_path, run_with, scenario, x_quad_hover_speed};

/// Flies x_quad at 10 m/s along +x from the origin at height `z_m` (hover thrust, no drag,
/// no ground) into one obstacle (a TOML inline table without its name).
fn fly_into(z_m: f64, obstacle: &str) -> RunReport {
    let init = format!("initial.position_m=[0.0, 0.0, {z_m}]");
    let world = format!("world.obstacles=[{{ name = \"target\", {obstacle} }}]");
    let sc = scenario(
        "hover",
        &[
            "plant.rigid.ground=false",
            "plant.rigid.drag_coefficient=0.0",
            "plant.rigid.start_at_hover_speed=true",
            &init,
            "initial.velocity_m_s=[10.0, 0.0, 0.0]",
            "duration=0.5",
            &world,
        ],
    );
    run_with(&sc, &mut FixedSpeeds(vec![x_quad_hover_speed(); 4]))
}

/// The first contact is with the target, at `x_contact / 10 m/s`. Contacts are stamped at
/// physics-tick resolution (1 ms = 1 cm of travel) and rapier reports them up to its contact
/// prediction distance early: 2 ms.
fn assert_hit_at(r: &RunReport, base_link_x_m: f64, what: &str) {
    let hit = r.contacts.first().unwrap_or_else(|| panic!("{what}: not hit"));
    assert_eq!(hit.other, "target", "{what}");
    let expect = base_link_x_m / 10.0;
    assert!(
        (hit.time_s - expect).abs() < 0.002,
        "{what}: {hit:?}, expected t = {expect} s"
    );
    assert!((hit.impact_speed_m_s - 10.0).abs() < 0.05, "{what}: {hit:?}");
}

#[test]
fn a_vertical_cylinder_is_hit_when_the_front_face_reaches_its_radius() {
    // Radius 0.3 m at x = 3: the box's front face meets it at x = 2.7, the base link at
    // 2.45 m. Flying at z = 2.5 m checks the axis is vertical: a cylinder lying along x or y
    // (0.3 m about z = 1) would not be touched at that height.
    let r = fly_into(
        2.5,
        "shape = { kind = \"cylinder\", radius_m = 0.3, length_m = 4.0 }, position_m = [3.0, 0.0, 1.0]",
    );
    assert_hit_at(&r, 2.45, "cylinder");
}

#[test]
fn a_sphere_is_hit_when_the_front_face_reaches_its_surface() {
    // Radius 0.5 m centred at the height of the box's centre: contact at x = 2.5, base link
    // at 2.25 m.
    let r = fly_into(
        1.0,
        "shape = { kind = \"sphere\", radius_m = 0.5 }, position_m = [3.0, 0.0, 1.01]",
    );
    assert_hit_at(&r, 2.25, "sphere");
}

#[test]
fn a_mesh_is_hit_where_its_slanted_face_meets_the_box() {
    // assets/meshes/pyramid.obj scaled by 2: base 2 x 2 m on z = 0, apex at 2 m; its -x face
    // is x = -1 + z / 2 about its origin (3, 0, 0). The box's bottom edge (z = 1.0 - 0.02)
    // touches it first, at x = 2 + 0.49: the base link at 2.24 m.
    let mesh = airframe_path("assets/meshes/pyramid.obj");
    let r = fly_into(
        1.0,
        &format!(
            "shape = {{ kind = \"mesh\", path = \"{}\", scale = [2.0, 2.0, 2.0] }}, position_m = [3.0, 0.0, 0.0]",
            mesh.display()
        ),
    );
    assert_hit_at(&r, 2.24, "mesh");
}

/// x_quad resting on the ground with the rotors off; returns the run.
fn on_ground(set: &[&str]) -> RunReport {
    let mut all = vec!["plant.rigid.drag_coefficient=0.0", "world.crash.enabled=false"];
    all.extend_from_slice(set);
    run_with(&scenario("hover", &all), &mut FixedSpeeds(vec![0.0; 4]))
}

#[test]
fn a_vehicle_sliding_on_the_ground_decelerates_at_mu_g() {
    // rapier combines friction coefficients by their mean: the vehicle's colliders have 0.8,
    // the ground 0.4, so mu = 0.6 and the deceleration is mu g = 5.886 m/s^2 until it stops at
    // t = 3 / 5.886 = 0.51 s.
    let r = on_ground(&[
        "plant.rigid.ground_friction=0.4",
        "initial.position_m=[0.0, 0.0, 0.02]",
        "initial.velocity_m_s=[3.0, 0.0, 0.0]",
        "duration=1.0",
    ]);
    let (t, vx) = (r.recording.column("t").unwrap(), r.recording.column("vx").unwrap());
    let at = |time: f64| vx[t.iter().position(|x| *x >= time).unwrap()];
    let decel = (at(0.1) - at(0.4)) / 0.3;
    let mu_g = 0.6 * 9.81;
    assert!(
        (decel - mu_g).abs() < 0.03 * mu_g,
        "deceleration {decel} m/s^2, mu g = {mu_g}"
    );
    assert!(
        at(0.7).abs() < 0.01,
        "still sliding at {} m/s after it should stop",
        at(0.7)
    );
}

#[test]
#[ignore = "rapier 0.36.1 under-restitutes face contacts: its end-of-step restitution pass is one sequential sweep over a manifold's (here four) points, so a plate landing flat leaves at 0.4 to 0.65 of e v (this vehicle: 0.16 of v for e = 0.5), while a ball (one point) leaves at e v; no IntegrationParameters setting, smaller dt or CCD changes it (see the obstacles branch report; dimforge/rapier#919, and box3d#83 for the same mechanism). The ball case is tested below."]
fn a_vehicle_dropped_on_the_ground_rebounds_at_the_restitution_times_its_impact_speed() {
    // Restitution combines by the mean too: vehicle 0.1, ground 0.9, e = 0.5. Dropped with its
    // bottom 1.23 m above the ground, it hits at 4.913 m/s and leaves at e times that.
    let r = on_ground(&[
        "plant.rigid.ground_restitution=0.9",
        "initial.position_m=[0.0, 0.0, 1.25]",
        "duration=1.0",
    ]);
    let hit = r.contacts.first().expect("a contact with the ground");
    let (t, vz) = (r.recording.column("t").unwrap(), r.recording.column("vz").unwrap());
    let rebound = t
        .iter()
        .zip(&vz)
        .filter(|(t, _)| **t > hit.time_s && **t < hit.time_s + 0.1)
        .map(|(_, v)| *v)
        .fold(f64::MIN, f64::max);
    let expect = 0.5 * hit.impact_speed_m_s;
    // The rebound is read at the control rate (2.5 ms): up to g 2.5 ms = 0.025 m/s lost.
    assert!(
        (rebound - expect).abs() < 0.05 * expect,
        "rebound {rebound} m/s, e v = {expect} (impact {hit:?})"
    );
}

#[test]
fn a_dynamic_ball_dropped_on_the_ground_rebounds_at_the_restitution_times_its_impact_speed() {
    // A single contact point, which rapier's restitution pass handles exactly. Restitution
    // combines by the mean: ball 0.5, ground 0.9, e = 0.7. Dropped from 1.25 m (bottom 1.15 m
    // up) it hits at sqrt(2 g 1.15) = 4.75 m/s. Logged every physics tick (1.25 ms), the speeds
    // around the impact tick each include at most one tick of gravity: g dt each way.
    let r = on_ground(&[
        "plant.rigid.ground_restitution=0.9",
        "log.every_tick=true",
        "duration=0.8",
        "world.obstacles=[{ name = \"ball\", shape = { kind = \"sphere\", radius_m = 0.1 }, position_m = [2.0, 0.0, 1.25], dynamic = true, restitution = 0.5 }]",
    ]);
    let vz = r
        .recording
        .column("obs_ball_vz")
        .expect("the ball's velocity is logged");
    let k = (1..vz.len())
        .find(|&k| vz[k] > vz[k - 1] + 1.0)
        .expect("the ball bounces");
    let (v_in, v_out) = (-vz[k - 1], vz[k]);
    let expect_in = (2.0 * 9.81 * 1.15f64).sqrt();
    let g_dt = 9.81 / 800.0;
    assert!(
        (v_in - expect_in).abs() < 2.0 * g_dt,
        "impact at {v_in} m/s, expected {expect_in}"
    );
    assert!(
        (v_out - 0.7 * v_in).abs() < 2.0 * g_dt,
        "rebound {v_out} m/s, e v = {} m/s",
        0.7 * v_in
    );
}

/// The crate's side, m, and density, kg/m^3: 2 kg.
const CRATE_SIDE_M: f64 = 0.5;
const CRATE_DENSITY: f64 = 16.0;
/// Friction coefficients of the crates (the ground's is the scenario default).
const CRATE_FRICTION: f64 = 0.7;
const IMPACT_SPEED_M_S: f64 = 10.0;

/// x_quad at 10 m/s into a 0.5 m crate of 2 kg standing in its way, its collision box's centre
/// (0.01 m above the base link) at the height of the crate's centre so that the push does not
/// tip the crate (a tipping crate presses its front edge into the ground: more friction),
/// logged every physics tick; a second, dynamic crate `spare #1` (yawed 0.3 rad) rests out of
/// the way. Returns the run and the scenario.
fn into_crate(dynamic: bool, set: &[&str]) -> (RunReport, quadsim::scenario::Scenario) {
    let crate_ = |name: &str, at: [f64; 2], yaw: f64, dynamic: bool| {
        format!(
            "{{ name = \"{name}\", shape = {{ kind = \"box\", size_m = [{CRATE_SIDE_M}, {CRATE_SIDE_M}, {CRATE_SIDE_M}] }}, position_m = [{}, {}, {}], rpy_rad = [0.0, 0.0, {yaw}], dynamic = {dynamic}, density_kg_m3 = {CRATE_DENSITY}, friction = {CRATE_FRICTION} }}",
            at[0],
            at[1],
            CRATE_SIDE_M / 2.0
        )
    };
    let world = format!(
        "world.obstacles=[{}, {}]",
        crate_("crate", [3.0, 0.0], 0.0, dynamic),
        crate_("spare #1", [3.0, 3.0], 0.3, true)
    );
    let v0 = format!("initial.velocity_m_s=[{IMPACT_SPEED_M_S}, 0.0, 0.0]");
    let mut all = vec![
        "plant.rigid.drag_coefficient=0.0",
        "plant.rigid.start_at_hover_speed=true",
        "initial.position_m=[0.0, 0.0, 0.24]",
        &v0,
        "duration=0.4",
        "world.crash.enabled=false",
        "log.every_tick=true",
        &world,
    ];
    all.extend_from_slice(set);
    let sc = scenario("hover", &all);
    let r = run_with(&sc, &mut FixedSpeeds(vec![x_quad_hover_speed(); 4]));
    assert_eq!(r.status, Status::Completed, "{:?}", r.reason);
    assert_eq!(r.contacts.first().expect("the crate is hit").other, "crate");
    (r, sc)
}

/// The momentum the crate gave the vehicle along x and z over `[t0, t1]`: the change of its
/// momentum minus the impulse of its thrust (U1 along the body z axis) and weight, kg m/s; drag
/// is off. Also returns `t0` and `t1`, the logged rows from 5 ms before the first contact
/// (rapier reports it up to 2 ms early) to 20 ms after it.
fn contact_impulse_on_vehicle(r: &RunReport, mass_kg: f64) -> ([f64; 2], f64, f64) {
    let rec = &r.recording;
    let hit = r.contacts[0].time_s;
    let col = |n: &str| rec.column(n).unwrap();
    let (t, vx, vz, u1) = (col("t"), col("vx"), col("vz"), col("U1"));
    let (qw, qx, qy, qz) = (col("qw"), col("qx"), col("qy"), col("qz"));
    let k0 = t.iter().rposition(|x| *x <= hit - 0.005).unwrap();
    let k1 = t.iter().position(|x| *x >= hit + 0.02).unwrap();
    // Row k holds the state at t[k] and the thrust applied over [t[k], t[k + 1]]; the body z
    // axis in the world is the third column of the rotation matrix.
    let (mut fx, mut fz) = (0.0, 0.0);
    for k in k0..k1 {
        let dt = t[k + 1] - t[k];
        fx += u1[k] * 2.0 * (qx[k] * qz[k] + qw[k] * qy[k]) * dt;
        fz += (u1[k] * (1.0 - 2.0 * (qx[k] * qx[k] + qy[k] * qy[k])) - mass_kg * 9.81) * dt;
    }
    let j = [mass_kg * (vx[k1] - vx[k0]) - fx, mass_kg * (vz[k1] - vz[k0]) - fz];
    (j, t[k0], t[k1])
}

fn at(r: &RunReport, column: &str, time_s: f64) -> f64 {
    let t = r.recording.column("t").unwrap();
    let k = t.iter().position(|x| *x >= time_s - 1e-12).unwrap();
    r.recording
        .column(column)
        .unwrap_or_else(|| panic!("no column {column}"))[k]
}

/// The vehicle's mass and the crate's (density times volume), kg.
fn masses(sc: &quadsim::scenario::Scenario) -> (f64, f64) {
    let m1 = quadsim::runner::build_plant(sc).expect("plant").info.mass_kg;
    (m1, CRATE_DENSITY * CRATE_SIDE_M.powi(3))
}

/// Restitution of the vehicle against a crate (the mean of the vehicle's 0.1 and the crate's
/// default 0.2), the most the impact can return.
const E_CRATE: f64 = 0.15;

#[test]
fn a_struck_dynamic_crate_moves_by_the_momentum_the_vehicle_lost() {
    let (r, sc) = into_crate(true, &[]);
    let (m1, m2) = masses(&sc);
    let ([j, jz], t0, t1) = contact_impulse_on_vehicle(&r, m1);
    // Between t0 and t1 the crate (at rest at t0) gets -j from the vehicle and the ground's
    // friction, which opposes its sliding and is at most mu times the ground's normal impulse
    // (Coulomb; mu the mean of the crate's 0.7 and the ground's 0.8, rapier's rule). The normal
    // impulse follows from the crate's vertical momentum: its change, plus its weight over the
    // window, plus what the vehicle took upward. The solver's momentum residual is below 0.5 %
    // of the impulse (0.24 % measured with friction off).
    let d = |c: &str| at(&r, c, t1) - at(&r, c, t0);
    let p_crate = m2 * d("obs_crate_vx");
    let normal = m2 * d("obs_crate_vz") + m2 * 9.81 * (t1 - t0) + jz;
    let mu = 0.5 * (CRATE_FRICTION + sc.plant.rigid.ground_friction);
    let friction_max = mu * normal;
    let lost_to_ground = -j - p_crate;
    let residual = 0.005 * j.abs();
    assert!(
        lost_to_ground > -residual && lost_to_ground < friction_max + residual,
        "vehicle got {j} kg m/s, crate {p_crate} kg m/s: {lost_to_ground} kg m/s went elsewhere, friction can take {friction_max} (normal impulse {normal})"
    );
    // A two-body impact at v0 with restitution e in [0, E_CRATE]: the vehicle loses
    // (1 + e) m1 m2 / (m1 + m2) v0 (6.67 to 7.67 kg m/s for x_quad), the friction impulse
    // aside; a fixed crate would take (1 + e) m1 v0 (10 to 11.5).
    let reduced = m1 * m2 / (m1 + m2) * IMPACT_SPEED_M_S;
    assert!(
        -j > reduced - friction_max && -j < (1.0 + E_CRATE) * reduced + friction_max,
        "vehicle lost {} kg m/s; a free crate takes {reduced} to {}",
        -j,
        (1.0 + E_CRATE) * reduced
    );
    // And it keeps moving: pushed past where it stood.
    let moved = r.recording.column("obs_crate_x").unwrap().last().unwrap() - 3.0;
    assert!(moved > 0.1, "crate moved {moved} m");
}

#[test]
fn a_fixed_crate_stays_put_and_a_resting_dynamic_one_is_logged_at_rest() {
    let (fixed, sc) = into_crate(false, &[]);
    let (m1, _) = masses(&sc);
    let cols = fixed.recording.columns();
    assert!(
        !cols.iter().any(|c| c.starts_with("obs_crate_")),
        "a fixed crate has no pose columns: {cols:?}"
    );
    // The vehicle bounces off it as off a wall: it loses (1 + e) m1 v0, e in [0, E_CRATE].
    let ([j, _], t0, t1) = contact_impulse_on_vehicle(&fixed, m1);
    let p0 = m1 * IMPACT_SPEED_M_S;
    let slack = 0.005 * p0 + m1 * 9.81 * (t1 - t0) * 0.05;
    assert!(
        -j > p0 - slack && -j < (1.0 + E_CRATE) * p0 + slack,
        "vehicle lost {} kg m/s against a fixed crate; expected {p0} to {}",
        -j,
        (1.0 + E_CRATE) * p0
    );
    // The spare crate (dynamic, untouched) stays where it was placed: its logged pose is its
    // start pose (yaw 0.3 rad: q = (cos 0.15, 0, 0, sin 0.15)) within the solver's resting
    // penetration (1 mm) in position, and in attitude within the tilt that penetration allows
    // across its side (1 mm / 0.5 m; a quaternion component is half the angle); its speed
    // stays below 1 mm/s.
    let start = [3.0, 3.0, CRATE_SIDE_M / 2.0, 0.15f64.cos(), 0.0, 0.0, 0.15f64.sin()];
    for (suffix, expect) in ["x", "y", "z", "qw", "qx", "qy", "qz"].iter().zip(start) {
        let v = fixed
            .recording
            .column(&format!("obs_spare__1_{suffix}"))
            .expect("spare logged");
        let tol = if suffix.starts_with('q') {
            0.5 * 1e-3 / CRATE_SIDE_M
        } else {
            1e-3
        };
        let off = v.iter().map(|x| (x - expect).abs());
        let worst = off.clone().fold(0.0, f64::max);
        assert!(
            off.clone().all(|d| d < tol),
            "spare {suffix} off its start by {worst} (NaN: not logged)"
        );
    }
    for suffix in ["vx", "vy", "vz"] {
        let v = fixed.recording.column(&format!("obs_spare__1_{suffix}")).unwrap();
        assert!(v.iter().all(|x| x.abs() < 1e-3), "spare {suffix} moves: {v:?}");
    }
    // The same run with a free crate takes less momentum from the vehicle than the wall.
    let (free, _) = into_crate(true, &[]);
    let ([j_free, _], _, _) = contact_impulse_on_vehicle(&free, m1);
    assert!(
        -j_free < p0 - slack,
        "the free crate took {} kg m/s, a wall takes {p0}",
        -j_free
    );
}

#[test]
fn obstacle_columns_follow_the_log_mode_and_are_absent_without_dynamic_obstacles() {
    let (full, _) = into_crate(true, &[]);
    let (dec, _) = into_crate(
        true,
        &["log.mode=\"decimated\"", "log.every_s=0.1", "log.every_tick=false"],
    );
    assert_eq!(full.recording.columns(), dec.recording.columns());
    let t = dec.recording.column("t").unwrap();
    assert_eq!(t.len(), 4, "decimated every 0.1 s over 0.4 s: {t:?}");
    for (k, tk) in t.iter().enumerate() {
        for c in ["obs_crate_x", "obs_crate_vx", "obs_spare__1_qz"] {
            let v = dec.recording.column(c).unwrap()[k];
            assert_eq!(v, at(&full, c, *tk), "{c} at {tk} s");
        }
    }
    // Fixed obstacles add no columns: a run beside an untouched fixed box logs exactly what a
    // run without it logs.
    let hover = |set: &[&str]| {
        let mut all = vec!["duration=0.05", "log.every_tick=true"];
        all.extend_from_slice(set);
        run_with(
            &scenario("hover", &all),
            &mut FixedSpeeds(vec![x_quad_hover_speed(); 4]),
        )
    };
    let beside = hover(&[
        "world.obstacles=[{ shape = { kind = \"box\", size_m = [1.0, 1.0, 1.0] }, position_m = [5.0, 5.0, 0.5] }]",
    ]);
    let plain = hover(&[]);
    let (a, b) = (&beside.recording, &plain.recording);
    assert_eq!((a.columns(), a.len()), (b.columns(), b.len()));
    for k in 0..a.len() {
        let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a.row(k)), bits(b.row(k)), "row {k}");
    }
}

#[test]
fn the_replay_draws_a_dynamic_obstacle_at_its_logged_pose() {
    use quadsim::replay::ObstacleTrack;
    let (r, sc) = into_crate(true, &[]);
    let track = ObstacleTrack::new(&sc.world.obstacles, &r.recording);
    let last = r.recording.row(r.recording.len() - 1);
    let start = ([3.0, 0.0, 0.25], [1.0, 0.0, 0.0, 0.0]);
    let (p, q) = track.pose(0, last, start);
    let logged = |c: &str| last[r.recording.index(c).unwrap()];
    assert_eq!(p, [logged("obs_crate_x"), logged("obs_crate_y"), logged("obs_crate_z")]);
    assert_eq!(
        q,
        [
            logged("obs_crate_qw"),
            logged("obs_crate_qx"),
            logged("obs_crate_qy"),
            logged("obs_crate_qz")
        ]
    );
    assert!(p[0] - start.0[0] > 0.1, "drawn at x = {} m, it started at 3 m", p[0]);
    // At the start the logged pose is the scenario's (the renderer's start pose).
    let (p0, q0) = track.pose(0, r.recording.row(0), ([f64::NAN; 3], [f64::NAN; 4]));
    assert!(p0.iter().zip(start.0).all(|(a, b)| (a - b).abs() < 1e-3), "{p0:?}");
    assert!(q0.iter().zip(start.1).all(|(a, b)| (a - b).abs() < 1e-9), "{q0:?}");
    // A log without the pose columns (an older run) draws it at its start pose.
    let keep: Vec<usize> = (0..r.recording.columns().len())
        .filter(|&i| !r.recording.columns()[i].starts_with("obs_"))
        .collect();
    let mut old = quadsim::log::Recording::new(keep.iter().map(|&i| r.recording.columns()[i].clone()).collect());
    old.push(&keep.iter().map(|&i| last[i]).collect::<Vec<_>>());
    let old_track = ObstacleTrack::new(&sc.world.obstacles, &old);
    assert!(!old_track.is_logged(0) && track.is_logged(0) && track.is_logged(1));
    assert_eq!(old_track.pose(0, old.row(0), start), start);
}

fn crash_time(r: &RunReport) -> f64 {
    let reason = r.reason.as_deref().unwrap_or("");
    let t = reason
        .rsplit("t = ")
        .next()
        .and_then(|s| s.trim_end_matches(" s").parse().ok());
    t.unwrap_or_else(|| panic!("no time in {reason:?}"))
}

#[test]
fn a_tilt_past_the_limit_ends_the_run_as_a_crash_when_it_passes() {
    // Rotors off, no ground: the roll rate of 2 rad/s is kept (no torque acts), so the tilt
    // reaches 30 deg at t = (pi / 6) / 2 = 0.2618 s, within one physics tick.
    let sc = scenario(
        "hover",
        &[
            "plant.rigid.ground=false",
            "plant.rigid.drag_coefficient=0.0",
            "initial.position_m=[0.0, 0.0, 10.0]",
            "initial.euler_rate_rad_s=[2.0, 0.0, 0.0]",
            "world.crash.max_tilt_deg=30.0",
            "duration=1.0",
        ],
    );
    let r = run_with(&sc, &mut FixedSpeeds(vec![0.0; 4]));
    assert_eq!(r.status, Status::Crashed);
    assert!(r.reason.as_deref().unwrap().contains("tilted"), "{:?}", r.reason);
    let expect = std::f64::consts::FRAC_PI_6 / 2.0;
    assert!(
        (crash_time(&r) - expect).abs() <= 1.5e-3,
        "{:?} vs {expect} s",
        r.reason
    );
    // Below the limit it flies on.
    let mut sc = sc;
    sc.duration = 0.25;
    assert_eq!(run_with(&sc, &mut FixedSpeeds(vec![0.0; 4])).status, Status::Completed);
}

#[test]
fn leaving_the_world_bounds_ends_the_run_as_a_crash_when_it_leaves() {
    // Free fall from 10 m, no drag: the lower bound z = 5 m is crossed at sqrt(2 * 5 / g) =
    // 1.0096 s (rapier's symplectic Euler is ahead by g dt t / 2 = 5 mm: under a tick).
    let sc = scenario(
        "hover",
        &[
            "plant.rigid.ground=false",
            "plant.rigid.drag_coefficient=0.0",
            "initial.position_m=[0.0, 0.0, 10.0]",
            "world.bounds_min_m=[-10.0, -10.0, 5.0]",
            "duration=2.0",
        ],
    );
    let r = run_with(&sc, &mut FixedSpeeds(vec![0.0; 4]));
    assert_eq!(r.status, Status::Crashed);
    assert!(r.reason.as_deref().unwrap().contains("bounds"), "{:?}", r.reason);
    let expect = (2.0 * 5.0 / 9.81f64).sqrt();
    assert!(
        (crash_time(&r) - expect).abs() <= 1.5e-3,
        "{:?} vs {expect} s",
        r.reason
    );
    // The log stops there.
    let t = r.recording.column("t").unwrap();
    assert!((t.last().unwrap() - expect).abs() < 5e-3, "last row at {:?}", t.last());
    // With the crash criteria off it falls on to the end.
    let mut sc = sc;
    sc.world.crash.enabled = false;
    assert_eq!(run_with(&sc, &mut FixedSpeeds(vec![0.0; 4])).status, Status::Completed);
}
