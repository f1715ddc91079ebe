//! Several vehicles in one world: how the cost grows with the number of vehicles. Run on one
//! core with `taskset -c 0 cargo bench --bench fleet`.
//!
//! N cf2x (PID, 400 Hz control, 800 Hz physics, 30 s) hover on a line 0.6 m apart at 1.5 m;
//! from 5 s each pair (2k, 2k + 1) swaps places head on at the same height, so they collide
//! (contacts, crash judging, vehicles that fall while the others fly on). Each vehicle writes its
//! CSV log, as `quadsim run` does. Timed: building the world and the controllers, and the run,
//! for N = 1, 2, 5, 10, 20, 50 (with `QUADSIM_FLEET_DOWNWASH=1`: downwash on). Then the whole
//! process `quadsim run` of the 10-vehicle scenario.

use std::time::Instant;

use quadsim::controllers::registry::Registry;
use quadsim::runner::{AirframeCache, RunOptions, build_controller_for, build_fleet, run_fleet};
use quadsim::scenario::Scenario;

/// The scenario text of `n` vehicles.
fn scenario_text(n: usize, duration_s: f64, downwash: bool) -> String {
    let mut s = format!(
        "name = \"fleet_{n}\"\nduration = {duration_s}\nairframe = \"../../urdf/cf2x.urdf\"\n\
         [plant]\nkind = \"rigid\"\n[plant.rigid]\nstart_at_hover_speed = true\n\
         [controller]\nkind = \"pid\"\n"
    );
    if downwash {
        s.push_str("[world.downwash]\nenabled = true\n");
    }
    for i in 0..n {
        let x = 0.6 * i as f64;
        // Pairs swap places: 2k goes to 2k + 1's place and back is left to the collision.
        let target = if i % 2 == 0 && i + 1 < n {
            x + 0.6
        } else if i % 2 == 1 {
            x - 0.6
        } else {
            x
        };
        s.push_str(&format!(
            "[[vehicles]]\nname = \"v{i}\"\ninitial = {{ position_m = [{x}, 0.0, 1.5] }}\n\
             reference.initial = {{ position_m = [{x}, 0.0, 1.5], yaw_rad = 0.0 }}\n\
             reference.waypoints = [{{ time_s = 5.0, position_m = [{x}, 0.0, 1.5], yaw_rad = 0.0 }}, \
             {{ time_s = 7.0, position_m = [{target}, 0.0, 1.5], yaw_rad = 0.0 }}]\n"
        ));
    }
    s
}

fn load(n: usize, duration_s: f64, downwash: bool) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/fleet_bench.toml");
    quadsim::scenario::load_str(&scenario_text(n, duration_s, downwash), &path, &[]).expect("bench scenario")
}

/// Builds and flies the fleet of `sc` once, logs in `dir`; seconds and the vehicles that
/// collided.
fn fly(sc: &Scenario, dir: &std::path::Path, registry: &Registry) -> (f64, usize) {
    let t0 = Instant::now();
    let views = sc.vehicle_views().expect("views");
    let built = build_fleet(sc, &views, &mut AirframeCache::new()).expect("fleet builds");
    let mut controllers: Vec<_> = views
        .iter()
        .zip(&built.infos)
        .map(|(v, info)| build_controller_for(v, info, registry).expect("controller"))
        .collect();
    let csv: Vec<Option<std::path::PathBuf>> = (0..views.len()).map(|i| Some(dir.join(format!("v{i}.csv")))).collect();
    let reports = run_fleet(&views, built, &mut controllers, &csv, RunOptions::default()).expect("fleet flies");
    let elapsed = t0.elapsed().as_secs_f64();
    (elapsed, reports.iter().filter(|r| !r.contacts.is_empty()).count())
}

fn main() {
    // `cargo test --benches` runs this without `--bench`: keep that quick.
    let quick = !std::env::args().any(|a| a == "--bench");
    let downwash = std::env::var_os("QUADSIM_FLEET_DOWNWASH").is_some_and(|v| v == "1");
    let (sizes, duration_s, repeats): (&[usize], f64, usize) = if quick {
        (&[1, 2], 1.0, 1)
    } else {
        (&[1, 2, 5, 10, 20, 50], 30.0, 3)
    };
    let registry = Registry::default();
    let dir = std::env::temp_dir().join(format!("quadsim-fleet-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    println!(
        "{:>4} {:>10} {:>12} {:>16} {:>10}",
        "N", "median s", "x real time", "us/vehicle-tick", "collided"
    );
    for &n in sizes {
        let sc = load(n, duration_s, downwash);
        let mut times = Vec::new();
        let mut collided = 0;
        for _ in 0..repeats {
            let (t, c) = fly(&sc, &dir, &registry);
            times.push(t);
            collided = c;
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        let ticks = duration_s * sc.rates.rigid_physics_hz() * n as f64;
        println!(
            "{n:>4} {median:>10.3} {:>12.1} {:>16.2} {collided:>10}",
            duration_s / median,
            median / ticks * 1e6
        );
    }
    if !quick {
        // The whole process a user runs: `quadsim run` of the 10-vehicle scenario (plots off).
        let file = dir.join("fleet_10.toml");
        let text = scenario_text(10, duration_s, downwash).replace(
            "../../urdf/cf2x.urdf",
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("urdf/cf2x.urdf")
                .display()
                .to_string(),
        );
        std::fs::write(&file, text).expect("writes the scenario");
        let mut times = Vec::new();
        for _ in 0..repeats {
            let t0 = Instant::now();
            let status = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
                .args(["run", file.to_str().expect("utf-8"), "--no-plots", "--out"])
                .arg(dir.join("run"))
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .status()
                .expect("quadsim runs");
            times.push(t0.elapsed().as_secs_f64());
            // Exit 3: a vehicle crashed in the collisions, which the bench expects.
            assert!(matches!(status.code(), Some(0 | 3)), "quadsim run: {status}");
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!(
            "whole process `quadsim run` of 10 vehicles: median {median:.3} s, {:.1}x real time",
            duration_s / median
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
