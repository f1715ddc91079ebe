//! Property tests (issue 9): valid scenarios and URDFs, mutated at random (one value replaced by
//! an extreme number, a wrong type, an array for a table, ...), either load and run a short
//! flight to its end, or are rejected with an error naming the file. Never a panic or a hang.
//!
//! Library calls for most cases (fast), a few `quadsim check` processes for the exit codes.
//! Case counts keep the whole file well under two minutes in CI; the seed is fixed
//! (`PROPTEST_RNG_SEED` is not read) so that a failure reproduces.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::Command;

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use toml::Value;

use quadsim::runner::{RunOptions, build_plant, run_on};
use quadsim::scenario::{Scenario, builtin, load_str};

use crate::common::temp_dir;

const BASES: [&str; 6] = [
    "hover",
    "obstacle_gusts",
    "rotor_failure",
    "gust_rejection",
    "paper_sensor_fault",
    "collision",
];

fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

/// Replacement values: extremes, signs, wrong types and wrong shapes.
fn hostile() -> impl Strategy<Value = Value> {
    prop_oneof![
        prop::sample::select(vec![
            0.0, -0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 1e20, 1e12, 1e9, 3e5, 0.5, 2.0, 1e80
        ])
        .prop_map(Value::Float),
        prop::sample::select(vec![0i64, -1, 1, 3, 1000, i64::MAX, i64::MIN]).prop_map(Value::Integer),
        "[a-z_]{0,6}".prop_map(Value::String),
        any::<bool>().prop_map(Value::Boolean),
        Just(Value::Array(vec![])),
        Just(Value::Array(vec![Value::Float(1000.0), Value::Float(2000.0)])),
        Just(Value::Array(vec![Value::Float(1e300); 3])),
        Just(Value::Table(toml::Table::new())),
    ]
}

/// Every path to a leaf (or to a table or array, which can be replaced whole).
fn paths(v: &Value, here: &mut Vec<PathSeg>, out: &mut Vec<Vec<PathSeg>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                here.push(PathSeg::Key(k.clone()));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                here.push(PathSeg::Index(i));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

#[derive(Debug, Clone)]
enum PathSeg {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut Value, path: &[PathSeg]) -> &'a mut Value {
    path.iter().fold(v, |v, seg| match (seg, v) {
        (PathSeg::Key(k), Value::Table(t)) => t.get_mut(k).expect("key"),
        (PathSeg::Index(i), Value::Array(a)) => &mut a[*i],
        _ => unreachable!("paths come from the value"),
    })
}

/// The mutation: replace one value, turn one table into an array of its values, or drop a key.
#[derive(Debug, Clone)]
enum Mutation {
    Replace(Index, Value),
    TableToArray(Index),
    Remove(Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        6 => (any::<Index>(), hostile()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        1 => any::<Index>().prop_map(Mutation::TableToArray),
        1 => any::<Index>().prop_map(Mutation::Remove),
    ]
}

fn mutate(text: &str, m: &Mutation) -> String {
    let mut v = Value::Table(toml::from_str(text).expect("built-in scenario parses"));
    let mut all = Vec::new();
    paths(&v, &mut Vec::new(), &mut all);
    let pick = |i: &Index| all[i.index(all.len())].clone();
    match m {
        Mutation::Replace(i, new) => *at(&mut v, &pick(i)) = new.clone(),
        Mutation::TableToArray(i) => {
            let p = pick(i);
            let target = at(&mut v, &p);
            if let Value::Table(t) = target {
                *target = Value::Array(t.values().cloned().collect());
            }
        }
        Mutation::Remove(i) => {
            let p = pick(i);
            if let Some((PathSeg::Key(k), parent)) = p.split_last()
                && let Value::Table(t) = at(&mut v, parent)
            {
                t.remove(k);
            }
        }
    }
    toml::to_string(&v).unwrap_or_else(|_| text.to_string())
}

/// Runs a loaded scenario for at most 0.2 s (whatever its duration): it must end with a report
/// (any status), or an input error, and never panic.
fn fly(sc: &Scenario) -> Result<(), String> {
    let mut sc = sc.clone();
    sc.duration = sc.duration.min(0.2);
    let plant = build_plant(&sc).map_err(|e| e.to_string())?;
    let registry = quadsim::controllers::registry::Registry::default();
    let mut c = quadsim::runner::build_controller_for(&sc, &plant.info, &registry).map_err(|e| e.to_string())?;
    run_on(
        &sc,
        plant,
        c.as_mut(),
        RunOptions {
            csv: None,
            record: false,
            cancel: None,
        },
        &mut [],
    )
    .map(|_| ())
    .map_err(|e| e.to_string())
}

fn scenario_path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios")
        .join(file)
}

#[test]
fn mutated_scenarios_load_and_fly_or_name_the_file() {
    let strategy = (prop::sample::select(BASES.to_vec()), mutation());
    let (flown, rejected) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner(256)
        .run(&strategy, |(base, m)| {
            let (file, text) = builtin(base).expect("built-in");
            let mutated = mutate(text, &m);
            let path = scenario_path(file);
            let loaded = catch_unwind(|| load_str(&mutated, &path, &[]));
            let loaded = loaded.map_err(|_| TestCaseError::fail(format!("load panicked on {m:?}\n{mutated}")))?;
            match loaded {
                Err(e) => {
                    let msg = e.to_string();
                    prop_assert!(msg.contains(file), "no file in `{msg}` for {m:?}");
                    rejected.set(rejected.get() + 1);
                }
                Ok(sc) => {
                    let outcome = catch_unwind(AssertUnwindSafe(|| fly(&sc)));
                    let outcome =
                        outcome.map_err(|_| TestCaseError::fail(format!("run panicked on {m:?}\n{mutated}")))?;
                    match outcome {
                        Err(msg) => prop_assert!(msg.contains(".urdf") || msg.contains(".toml"), "`{msg}` for {m:?}"),
                        Ok(()) => flown.set(flown.get() + 1),
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    // Both outcomes occur: the mutations neither all pass nor all fail (which would mean a
    // broken loader or a toothless mutator).
    eprintln!(
        "mutated scenarios: {} flown, {} rejected of 256",
        flown.get(),
        rejected.get()
    );
    assert!(
        flown.get() >= 25 && rejected.get() >= 25,
        "{} flown, {} rejected",
        flown.get(),
        rejected.get()
    );
}

/// Attribute values of a URDF text: (start, end) byte ranges inside the quotes.
fn attribute_values(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find("=\"") {
        let start = from + i + 2;
        let Some(len) = text[start..].find('"') else { break };
        out.push((start, start + len));
        from = start + len + 1;
    }
    out
}

fn urdfs() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["urdf", "../shared/anchors/urdf"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        if !dir.is_dir() {
            eprintln!(
                "skipped: {} is not present (the public anchors are an extra check)",
                dir.display()
            );
            continue;
        }
        for e in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "urdf") {
                out.push(p);
            }
        }
    }
    out.sort();
    assert!(out.len() >= 5, "{out:?}");
    out
}

#[test]
fn mutated_urdfs_fly_or_name_the_file() {
    let files = urdfs();
    let dir = temp_dir("prop-urdf");
    // The mesh files the anchors refer to, beside the mutated copy (when the anchors are here).
    for f in ["cf2.dae", "quad.obj"] {
        let src = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/anchors/urdf")
            .join(f);
        if src.is_file() {
            std::fs::copy(&src, dir.join(f)).unwrap();
        }
    }
    let values = prop::sample::select(vec![
        "-1",
        "0",
        "-0.1",
        "1e308",
        "1e-300",
        "nan",
        "inf",
        "",
        "abc",
        "1 2",
        "0 0 -1",
        "-0.1 0.1 0.1",
        "1e6 1e6 1e6",
        "0 0 0",
        "cw",
        "2",
    ]);
    let strategy = (any::<Index>(), any::<Index>(), values);
    let (file, text) = builtin("hover").unwrap();
    let scenario = scenario_path(file);
    let (flown, rejected) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner(128)
        .run(&strategy, |(which, attr, value)| {
            let original = &files[which.index(files.len())];
            let text_u = std::fs::read_to_string(original).unwrap();
            let spans = attribute_values(&text_u);
            let (a, b) = spans[attr.index(spans.len())];
            let mutated = format!("{}{value}{}", &text_u[..a], &text_u[b..]);
            let urdf = dir.join(original.file_name().unwrap());
            std::fs::write(&urdf, &mutated).unwrap();
            let set = [format!("airframe={}", urdf.display()).parse().unwrap()];
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                let sc = load_str(text, &scenario, &set).map_err(|e| e.to_string())?;
                fly(&sc)
            }));
            let outcome =
                outcome.map_err(|_| TestCaseError::fail(format!("panic: {value:?} at {a} in {original:?}")))?;
            match outcome {
                Err(msg) => {
                    let name = urdf.file_name().unwrap().to_str().unwrap();
                    prop_assert!(msg.contains(name) || msg.contains("hover.toml"), "`{msg}`");
                    rejected.set(rejected.get() + 1);
                }
                Ok(()) => flown.set(flown.get() + 1),
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "mutated URDFs: {} flown, {} rejected of 128",
        flown.get(),
        rejected.get()
    );
    assert!(
        flown.get() >= 10 && rejected.get() >= 10,
        "{} flown, {} rejected",
        flown.get(),
        rejected.get()
    );
}

#[test]
fn mutated_scenario_files_exit_0_or_2_naming_the_file() {
    let dir = temp_dir("prop-cli");
    let strategy = (prop::sample::select(BASES.to_vec()), mutation());
    runner(12)
        .run(&strategy, |(base, m)| {
            let (file, text) = builtin(base).unwrap();
            // Relative paths of the built-in file resolve from its own folder: make them absolute.
            let text = text.replace("\"../../urdf/", &format!("\"{}/urdf/", env!("CARGO_MANIFEST_DIR")));
            let text = text.replace(
                "\"../meshes/",
                &format!("\"{}/assets/meshes/", env!("CARGO_MANIFEST_DIR")),
            );
            let path = dir.join(file);
            std::fs::write(&path, mutate(&text, &m)).unwrap();
            let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
                .args(["check", path.to_str().unwrap()])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(!err.contains("panicked"), "{err}");
            let code = out.status.code();
            prop_assert!(code == Some(0) || code == Some(2), "{code:?}: {err}");
            if code == Some(2) {
                prop_assert!(err.contains(file), "{err}");
            }
            Ok(())
        })
        .unwrap();
}
