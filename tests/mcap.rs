//! `log.format = "mcap"`: the MCAP log holds every row of the CSV of the same run (exactly in
//! f64, to f32 rounding by default), its channels and counts follow the topic plan, a rerun
//! writes the same bytes, a fleet's vehicles are topics of one file, and a run logged as MCAP
//! alone is read back (for `quadsim render`) from it.

use std::collections::BTreeMap;
use std::path::Path;

use quadsim::log::Recording;
use quadsim::mcap_log::read_mcap;

use crate::common::{fly, scenario, temp_dir};

/// The channels of an MCAP file: topic -> (schema name, message count).
fn channels(path: &Path) -> BTreeMap<String, (String, usize)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out: BTreeMap<String, (String, usize)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
        out.entry(m.channel.topic.clone()).or_insert((schema, 0)).1 += 1;
    }
    out
}

/// Asserts `mcap` has the columns and rows of `csv`, each value equal after `round`.
fn assert_same(csv: &Recording, mcap: &Recording, round: impl Fn(f64) -> f64, what: &str) {
    assert_eq!(csv.columns(), mcap.columns(), "{what}: columns");
    assert_eq!(csv.len(), mcap.len(), "{what}: rows");
    for k in 0..csv.len() {
        for (j, (a, b)) in csv.row(k).iter().zip(mcap.row(k)).enumerate() {
            let a = if j == 0 { *a } else { round(*a) };
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{what}: row {k} column {}: csv {a} mcap {b}",
                csv.columns()[j]
            );
        }
    }
}

#[test]
fn the_mcap_log_holds_every_row_of_the_csv_exactly_in_f64_and_to_f32_rounding_by_default() {
    // Dynamic obstacles, gusts, a controller with telemetry: every topic kind.
    for (precision, round) in [("f64", (|v| v) as fn(f64) -> f64), ("f32", |v: f64| (v as f32) as f64)] {
        let dir = temp_dir(&format!("mcap-{precision}"));
        let sc = scenario(
            "obstacle_gusts",
            &[
                "duration=6",
                "log.format=[\"csv\",\"mcap\"]",
                &format!("log.mcap.precision=\"{precision}\""),
            ],
        );
        fly(&sc, &dir);
        let csv = quadsim::log::read_csv(&dir.join("log.csv")).unwrap();
        let mut all = read_mcap(&dir.join("log.mcap")).unwrap();
        assert_eq!(all.keys().collect::<Vec<_>>(), ["vehicle"]);
        assert_same(&csv, &all.remove("vehicle").unwrap(), round, precision);

        let ch = channels(&dir.join("log.mcap"));
        let rows = csv.len();
        for (topic, schema) in [
            ("/vehicle/state", "quadsim.State"),
            ("/vehicle/sensors", "quadsim.Sensors"),
            ("/vehicle/control", "quadsim.Control"),
            ("/vehicle/faults", "quadsim.Faults"),
            ("/vehicle/obstacles", "quadsim.Obstacles"),
        ] {
            assert_eq!(ch[topic], (schema.to_string(), rows), "{topic}");
        }
        // Transforms at 100 Hz from t = 0 over a 6 s log at the control rate (every row when
        // the log is slower).
        let t = csv.column("t").unwrap();
        let span = t[t.len() - 1] - t[0];
        let expected = ((span * 100.0 + 1e-6).floor() as usize + 1).min(rows);
        assert_eq!(ch["/vehicle/tf"], ("foxglove.FrameTransforms".to_string(), expected));
        // The world at t = 0, the vehicle's entity, the reference path at the end.
        assert_eq!(ch["/scene"], ("foxglove.SceneUpdate".to_string(), 3));
        assert_eq!(ch.len(), 7, "{:?}", ch.keys());
    }
}

#[test]
fn a_rerun_writes_the_same_mcap_bytes_and_the_f32_file_is_at_most_a_third_of_the_csv() {
    let sc = scenario("rotor_failure", &["log.format=[\"csv\",\"mcap\"]"]);
    let a = temp_dir("mcap-rerun-a");
    let b = temp_dir("mcap-rerun-b");
    fly(&sc, &a);
    fly(&sc, &b);
    let bytes = std::fs::read(a.join("log.mcap")).unwrap();
    assert!(
        bytes == std::fs::read(b.join("log.mcap")).unwrap(),
        "MCAP differs between reruns"
    );
    let csv = std::fs::metadata(a.join("log.csv")).unwrap().len() as f64;
    let ratio = bytes.len() as f64 / csv;
    assert!(ratio <= 1.0 / 3.0, "log.mcap is {ratio:.3} of log.csv");
}

#[test]
fn a_fleet_is_one_file_with_a_topic_set_per_vehicle_equal_to_each_vehicles_csv() {
    let dir = temp_dir("mcap-fleet");
    let sc = scenario(
        "formation_figure_eight",
        &[
            "duration=4",
            "log.format=[\"csv\",\"mcap\"]",
            "log.mcap.precision=\"f64\"",
        ],
    );
    fly(&sc, &dir);
    let all = read_mcap(&dir.join("log.mcap")).unwrap();
    let names: Vec<&str> = sc.vehicles.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(all.keys().map(String::as_str).collect::<Vec<_>>().len(), names.len());
    let ch = channels(&dir.join("log.mcap"));
    for n in &names {
        let csv = quadsim::log::read_csv(&dir.join("vehicles").join(n).join("log.csv")).unwrap();
        assert_same(&csv, &all[*n], |v| v, n);
        assert_eq!(ch[&format!("/{n}/state")].1, csv.len(), "{n}");
        assert!(ch.contains_key(&format!("/{n}/tf")), "{n}");
    }
    assert!(!dir.join("vehicles").join(names[0]).join("log.mcap").exists());
    // A vehicle's folder reads its rows from the fleet's file when it has no CSV.
    let (rec, _, file) = quadsim::run_log::read_run_log(&dir.join("vehicles").join(names[1])).unwrap();
    assert!(file.ends_with("log.csv"));
    assert_eq!(rec.len(), all[names[1]].len());
}

#[test]
fn a_run_logged_as_mcap_alone_has_no_csv_and_is_read_back_from_its_mcap() {
    let dir = temp_dir("mcap-only");
    let sc = scenario("hover", &["duration=2", "log.format=\"mcap\""]);
    fly(&sc, &dir);
    assert!(!dir.join("log.csv").exists());
    let (rec, cut, file) = quadsim::run_log::read_run_log(&dir).unwrap();
    assert!(file.ends_with("log.mcap") && !cut);
    // A row per control step, the last one a step before the end.
    let t = rec.column("t").unwrap();
    let dt = 1.0 / sc.rates.control_hz;
    assert_eq!(t.len(), (2.0 / dt).round() as usize, "rows");
    assert!((t[t.len() - 1] - (2.0 - dt)).abs() < 1e-9, "{}", t[t.len() - 1]);
    // Garbage where the MCAP should be is an error naming the file, not a panic.
    std::fs::write(dir.join("log.mcap"), b"not an mcap file").unwrap();
    let e = quadsim::run_log::read_run_log(&dir).unwrap_err().to_string();
    assert!(e.contains("log.mcap"), "{e}");
}
