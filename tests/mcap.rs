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
    // A file cut while written (a killed run) reads up to its last whole chunk.
    let long = temp_dir("mcap-cut");
    fly(
        &scenario("obstacle_gusts", &["duration=20", "log.format=\"mcap\""]),
        &long,
    );
    let full = std::fs::read(long.join("log.mcap")).unwrap();
    let whole = read_mcap(&long.join("log.mcap")).unwrap()["vehicle"].len();
    std::fs::write(long.join("log.mcap"), &full[..full.len() * 2 / 3]).unwrap();
    let cut = read_mcap(&long.join("log.mcap")).unwrap()["vehicle"].len();
    assert!(cut > 0 && cut < whole, "{cut} of {whole} rows");
    // Garbage where the MCAP should be is an error naming the file, not a panic.
    std::fs::write(dir.join("log.mcap"), b"not an mcap file").unwrap();
    let e = quadsim::run_log::read_run_log(&dir).unwrap_err().to_string();
    assert!(e.contains("log.mcap"), "{e}");
}

#[cfg(feature = "render")]
#[test]
fn quadsim_render_of_a_run_logged_as_mcap_alone_gives_the_frames_of_its_csv_twin() {
    if !crate::video::adapter_available() {
        return;
    }
    let render = |dir: &Path| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .arg("render")
            .arg(dir)
            .args(["--width", "160", "--height", "96", "--fps", "10", "--quiet"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        quadsim::video::probe_mp4(&dir.join("video.mp4")).unwrap()
    };
    let mcap = temp_dir("mcap-render");
    let csv = temp_dir("mcap-render-csv");
    fly(&scenario("hover", &["duration=1.5", "log.format=\"mcap\""]), &mcap);
    fly(&scenario("hover", &["duration=1.5"]), &csv);
    assert!(!mcap.join("log.csv").exists());
    let (a, b) = (render(&mcap), render(&csv));
    assert_eq!((a.width, a.height, a.frames), (b.width, b.height, b.frames));
    assert_eq!(a.frames, 15);
}

#[test]
fn bad_log_formats_are_errors_naming_the_key() {
    for (set, key, reason) in [
        ("log.format=\"hdf5\"", "log.format", "hdf5"),
        ("log.format=[\"mcap\",\"mcap\"]", "log.format", "twice"),
        ("log.format=[]", "log.format", "at least one"),
        ("log.mcap.compression_level=40", "log.mcap.compression_level", "1 to 19"),
        ("log.mcap.transform_hz=nan", "log.mcap.transform_hz", "finite"),
        ("log.mcap.transform_hz=0", "log.mcap.transform_hz", "Hz"),
        ("log.mcap.precision=\"f16\"", "log.mcap.precision", "f16"),
    ] {
        let o: Vec<quadsim::scenario::Override> = vec![set.parse().unwrap()];
        let e = match quadsim::scenario::load("hover", &o) {
            Ok((sc, _)) => quadsim::runner::build_plant(&sc).map(|_| ()).unwrap_err().to_string(),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(&format!("`{key}`")) && e.contains(reason), "{set}: {e}");
    }
}

/// A Parquet log's columns and rows.
#[cfg(feature = "parquet")]
fn read_parquet(path: &Path) -> (Vec<String>, Vec<Vec<f64>>, String) {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let meta = reader.metadata().file_metadata();
    let names = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let docs = meta
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == quadsim::parquet_log::COLUMNS_KEY))
        .and_then(|k| k.value.clone())
        .unwrap_or_default();
    let rows = reader
        .get_row_iter(None)
        .unwrap()
        .map(|r| {
            r.unwrap()
                .get_column_iter()
                .map(|(_, f)| match f {
                    Field::Double(v) => *v,
                    other => panic!("not a double: {other:?}"),
                })
                .collect()
        })
        .collect();
    (names, rows, docs)
}

#[cfg(feature = "parquet")]
#[test]
fn the_parquet_log_is_the_csv_exactly_with_its_units_and_per_vehicle_in_a_fleet() {
    let dir = temp_dir("parquet");
    // 68,000 rows (85 s at 800 Hz physics): more than one row group.
    let sc = scenario(
        "hover",
        &["duration=85", "log.every_tick=true", "log.format=[\"csv\",\"parquet\"]"],
    );
    fly(&sc, &dir);
    let csv = quadsim::log::read_csv(&dir.join("log.csv")).unwrap();
    let (names, rows, docs) = read_parquet(&dir.join("log.parquet"));
    assert_eq!(names, csv.columns());
    assert_eq!(rows.len(), csv.len());
    assert!(rows.len() > quadsim::parquet_log::ROW_GROUP_ROWS, "{} rows", rows.len());
    for (k, row) in rows.iter().enumerate() {
        assert!(
            row.iter()
                .zip(csv.row(k))
                .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())),
            "row {k}"
        );
    }
    let units: Vec<quadsim::log::ColumnInfo> = serde_json::from_str(&docs).unwrap();
    let sidecar: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("log.columns.json")).unwrap()).unwrap();
    assert_eq!(serde_json::to_value(&units).unwrap(), sidecar["columns"]);

    let fleet = temp_dir("parquet-fleet");
    fly(
        &scenario("formation_figure_eight", &["duration=2", "log.format=\"parquet\""]),
        &fleet,
    );
    let sc = scenario("formation_figure_eight", &[]);
    for v in &sc.vehicles {
        let vdir = fleet.join("vehicles").join(&v.name);
        assert!(!vdir.join("log.csv").exists());
        let (_, rows, _) = read_parquet(&vdir.join("log.parquet"));
        assert_eq!(rows.len(), 800, "{}: 2 s at 400 Hz", v.name);
    }
}
