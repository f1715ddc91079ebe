//! Campaigns: 1 shard and 4 shards (separate processes, Slurm and Kubernetes variables
//! included) give the same table; a killed campaign resumes to the same table without flying a
//! run twice; a run that panics or emits NaN is recorded as `error` and the others complete.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use quadsim::campaign::flight::from_registry;
use quadsim::campaign::{ExecOptions, Plan, Shard, execute, merge, spec};
use quadsim::controllers::{Command as Cmd, ControlInput, Controller, ControllerError};
use quadsim::scenario::Scenario;

use crate::common::temp_dir;

fn quadsim(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_quadsim"));
    c.args(args);
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(k);
    }
    c.envs(env.iter().copied());
    let out = c.output().expect("quadsim runs");
    assert!(
        out.status.success(),
        "quadsim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The paper plant with the observer-based controller and the baseline: 2 grid values x 4
/// draws x 2 controllers = 16 runs of 3 s.
const PAPER: &str = r#"
seed = 99
scenario = "paper_sensor_fault"
set = ["duration=3", "metrics.window_s=[0.0, 3.0]", "faults.sensor[0].start_s=1.0"]
samples = 4
controllers = ["proposed", "baseline"]
[[axes]]
key = "disturbance.start_s"
grid = [0.0, 1.5]
[[axes]]
key = "faults.sensor[0].signal.amplitude"
uniform = [0.1, 0.6]
"#;

/// The header and rows of a CSV file, read with a real CSV parser, as one list.
/// Flies the campaign `file` into `out` with two workers (it must succeed).
fn fly_campaign(file: &Path, out: &Path) -> Output {
    quadsim(
        &[
            "campaign",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
        ],
        &[],
    )
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let (header, mut rows) = crate::common::read_csv(path);
    rows.insert(0, header);
    rows
}

#[test]
fn one_shard_and_four_shard_processes_give_identical_tables() {
    let dir = temp_dir("campaign-shards");
    let file = write(&dir, "paper.toml", PAPER);
    let file = file.to_str().unwrap();
    let one = dir.join("one");
    quadsim(&["campaign", file, "--out", one.to_str().unwrap(), "--jobs", "2"], &[]);
    // Four shards as four concurrent processes: by --shard, by Slurm's and by Kubernetes'
    // variables.
    let shard_dirs: Vec<PathBuf> = (0..4).map(|i| dir.join(format!("shard{i}"))).collect();
    let o: Vec<String> = shard_dirs.iter().map(|d| d.to_str().unwrap().to_string()).collect();
    let handles: Vec<_> = [
        (
            vec!["campaign", file, "--out", &o[0], "--jobs", "1", "--shard", "0/4"],
            vec![],
        ),
        (
            vec!["campaign", file, "--out", &o[1], "--jobs", "1"],
            vec![
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
            ],
        ),
        (
            vec!["campaign", file, "--out", &o[2], "--jobs", "1", "--shards", "4"],
            vec![("JOB_COMPLETION_INDEX", "2")],
        ),
        (
            vec!["campaign", file, "--out", &o[3], "--jobs", "1", "--shard", "3/4"],
            vec![],
        ),
    ]
    .into_iter()
    .map(|(args, env)| {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        let env: Vec<(String, String)> = env.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        std::thread::spawn(move || {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let env: Vec<(&str, &str)> = env.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
            quadsim(&args, &env)
        })
    })
    .collect();
    for (i, h) in handles.into_iter().enumerate() {
        let out = h.join().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains(&format!("shard {i}/4: 4 runs flown")),
            "shard {i}: {text}"
        );
    }
    let merged = dir.join("merged");
    let mut args = vec!["campaign", "merge"];
    args.extend(o.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    quadsim(&args, &[]);
    let (a, b) = (
        std::fs::read_to_string(one.join("results.csv")).unwrap(),
        std::fs::read_to_string(merged.join("results.csv")).unwrap(),
    );
    assert_eq!(a, b, "1 shard and 4 shards differ");
    // Two shards into one shared folder (a cluster's common output directory), at the same
    // time: each flies its own runs and counts only those, and the folder merges to the same
    // table.
    let shared = dir.join("shared");
    let s = shared.to_str().unwrap().to_string();
    let handles: Vec<_> = (0..2)
        .map(|i| {
            let (file, s) = (file.to_string(), s.clone());
            std::thread::spawn(move || {
                let shard = format!("{i}/2");
                quadsim(&["campaign", &file, "--out", &s, "--jobs", "1", "--shard", &shard], &[])
            })
        })
        .collect();
    for (i, h) in handles.into_iter().enumerate() {
        let out = h.join().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains(&format!("shard {i}/2: 8 runs flown")),
            "shared folder, shard {i}: {text}"
        );
    }
    let merged_shared = dir.join("merged_shared");
    quadsim(
        &["campaign", "merge", &s, "--out", merged_shared.to_str().unwrap()],
        &[],
    );
    assert_eq!(
        a,
        std::fs::read_to_string(merged_shared.join("results.csv")).unwrap(),
        "two shards in one folder differ from one shard"
    );
    #[cfg(feature = "parquet")]
    assert_eq!(
        std::fs::read(one.join("results.parquet")).unwrap(),
        std::fs::read(merged.join("results.parquet")).unwrap()
    );
    // The table is not trivial: 16 completed runs, paired controllers on the same draws, and the
    // drawn amplitude changes the observer's result.
    let rows = csv_rows(&one.join("results.csv"));
    assert_eq!(rows.len(), 17);
    let col = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
    let (amp, rmse) = (col("faults.sensor[0].signal.amplitude"), col("rmse_position_m"));
    assert!(rows[1..].iter().all(|r| r[col("status")] == "completed"));
    for pair in rows[1..].chunks(2) {
        assert_eq!(
            (&pair[0][amp], &pair[0][col("seed")]),
            (&pair[1][amp], &pair[1][col("seed")])
        );
        assert_eq!(
            (&pair[0][col("controller")][..], &pair[1][col("controller")][..]),
            ("proposed", "baseline")
        );
    }
    let amps: std::collections::BTreeSet<&str> = rows[1..].iter().map(|r| r[amp].as_str()).collect();
    assert_eq!(amps.len(), 8, "8 cases, 8 draws");
    let rmses: std::collections::BTreeSet<&str> = rows[1..].iter().map(|r| r[rmse].as_str()).collect();
    assert_eq!(rmses.len(), 16, "every run has its own RMSE");
    #[cfg(feature = "parquet")]
    parquet_matches_csv(&one.join("results.parquet"), &rows);
    let report = std::fs::read_to_string(one.join("report.md")).unwrap();
    assert!(
        report.contains("quadsim run paper_sensor_fault --set duration=3"),
        "{report}"
    );
    for f in [
        "figures/success_disturbance_start_s.png",
        "figures/box_rmse_position_m.png",
    ] {
        assert!(report.contains(f) && one.join(f).is_file(), "{f}");
    }
}

/// Reads the Parquet file back and compares every cell with the CSV.
#[cfg(feature = "parquet")]
fn parquet_matches_csv(path: &Path, rows: &[Vec<String>]) {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(names, rows[0]);
    let mut n = 0;
    for (row, csv) in reader.get_row_iter(None).unwrap().zip(&rows[1..]) {
        for ((_, field), cell) in row.unwrap().get_column_iter().zip(csv) {
            let text = match field {
                Field::Null => String::new(),
                Field::Long(v) => v.to_string(),
                Field::Double(v) => ryu::Buffer::new().format(*v).to_string(),
                Field::Str(s) => s.clone(),
                other => panic!("unexpected field {other:?}"),
            };
            assert_eq!(&text, cell);
        }
        n += 1;
    }
    assert_eq!(n, rows.len() - 1);
}

/// Hover with the PID on every airframe file of the project and of the public anchors.
fn hover_campaign(samples: u64) -> String {
    format!(
        r#"
seed = 5
scenario = "hover"
set = ["metrics.window_s=[2.0, 3.0]"]
samples = {samples}
controllers = ["pid"]
[[axes]]
key = "airframe"
choice = ["urdf/paper_quad.urdf", "urdf/x_quad.urdf", "urdf/cf2x.urdf", "urdf/racer.urdf", "urdf/hex.urdf"]
[[axes]]
key = "duration"
uniform = [3.0, 4.0]
"#
    )
}

fn result_files(dir: &Path) -> Vec<(String, Vec<u8>, std::time::SystemTime)> {
    let mut v: Vec<_> = std::fs::read_dir(dir.join("runs"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    n.starts_with('r') && n.ends_with(".json")
                })
                .map(|e| {
                    (
                        e.file_name().to_string_lossy().into_owned(),
                        std::fs::read(e.path()).unwrap(),
                        e.metadata().unwrap().modified().unwrap(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_killed_campaign_resumes_to_the_same_table_without_repeating_a_run() {
    let total = 36;
    let dir = temp_dir("campaign-resume");
    let file = write(&dir, "hover.toml", &hover_campaign(total));
    let file = file.to_str().unwrap();
    let (killed, whole) = (dir.join("killed"), dir.join("whole"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["campaign", file, "--out", killed.to_str().unwrap(), "--jobs", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while result_files(&killed).len() < total as usize / 3 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the campaign finished before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(300), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = result_files(&killed);
    let k = before.len();
    assert!(
        k >= total as usize / 3 && k < total as usize,
        "{k} runs done when killed"
    );
    // Without --resume the finished runs are not overwritten: the folder is refused (exit 2).
    let refused = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["campaign", file, "--out", killed.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    // SIGINT stops it cleanly: exit 130, a line that says how to go on, and the runs in flight
    // are not recorded as results (every record is a finished run).
    let child = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "campaign",
            file,
            "--out",
            killed.to_str().unwrap(),
            "--jobs",
            "1",
            "--resume",
            "--quiet",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    while result_files(&killed).len() < k + 3 {
        assert!(start.elapsed() < Duration::from_secs(300), "no progress after the kill");
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
    let stopped = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&stopped.stderr);
    assert_eq!(stopped.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted by SIGINT") && err.contains("--resume"),
        "{err}"
    );
    assert!(
        err.contains(&format!("quadsim campaign {file} --out {}", killed.display())),
        "{err}"
    );
    let records = result_files(&killed);
    assert!(records.len() < total as usize, "the campaign finished before SIGINT");
    for (name, json, _) in &records {
        let r: serde_json::Value = serde_json::from_slice(json).unwrap();
        assert_ne!(r["status"], "interrupted", "{name} records a run cut short");
    }
    let k = records.len();
    let out = quadsim(
        &[
            "campaign",
            file,
            "--out",
            killed.to_str().unwrap(),
            "--jobs",
            "2",
            "--resume",
        ],
        &[],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("{} runs flown", total as usize - k)) && text.contains(&format!("{k} skipped")),
        "{text}"
    );
    // The runs finished before the kill were not flown again: their files are untouched.
    let after = result_files(&killed);
    assert_eq!(after.len(), total as usize);
    for b in &before {
        assert!(after.contains(b), "{} was rewritten", b.0);
    }
    quadsim(
        &["campaign", file, "--out", whole.to_str().unwrap(), "--jobs", "2"],
        &[],
    );
    let table = std::fs::read_to_string(whole.join("results.csv")).unwrap();
    assert_eq!(std::fs::read_to_string(killed.join("results.csv")).unwrap(), table);
    // Every airframe hovered.
    let rows = csv_rows(&whole.join("results.csv"));
    let status = rows[0].iter().position(|c| c == "status").unwrap();
    assert!(rows[1..].iter().all(|r| r[status] == "completed"), "{table}");
}

/// Hovers on the paper plant with U1 = m g; panics or emits NaN after 0.5 s when told to.
struct Misbehaving {
    mode: u8,
}

impl Controller for Misbehaving {
    fn name(&self) -> &str {
        "misbehaving"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Cmd, ControllerError> {
        if input.time_s >= 0.5 {
            match self.mode {
                1 => panic!("deliberate panic in update"),
                2 => return Ok(Cmd::Wrench([f64::NAN, 0.0, 0.0, 0.0])),
                _ => {}
            }
        }
        Ok(Cmd::Wrench([input.airframe.weight_n(), 0.0, 0.0, 0.0]))
    }
}

#[test]
fn runs_that_panic_or_emit_nan_are_errors_and_the_others_complete() {
    let dir = temp_dir("campaign-errors");
    let file = write(
        &dir,
        "errors.toml",
        r#"
seed = 1
scenario = "paper_fault_free"
set = ["duration=1", "disturbance.angular_accel_rad_s2=[0.0, 0.0, 0.0]", "metrics.window_s=[0.0, 1.0]"]
controllers = ["proposed", "baseline"]
[[axes]]
key = "disturbance.start_s"
grid = [0.0, 1.0, 2.0, 3.0, 4.0]
"#,
    );
    let plan = Plan::new(spec::load(&file, crate::common::registry()).unwrap());
    // start_s picks the behaviour: 0 the built-in controller, 1 a panic in update, 2 a NaN
    // command, 3 a panic while building the controller, 4 hovering with U1 = m g.
    let factory =
        |sc: &Scenario, info: &quadsim::controllers::AirframeInfo| -> Result<Box<dyn Controller>, quadsim::Error> {
            match sc.disturbance.start_s as u8 {
                0 => from_registry(crate::common::registry())(sc, info),
                3 => panic!("deliberate panic in the factory"),
                4 => Ok(Box::new(Misbehaving { mode: 0 })),
                m => Ok(Box::new(Misbehaving { mode: m })),
            }
        };
    let out = dir.join("out");
    let summary = execute(
        &plan,
        &ExecOptions {
            out: out.clone(),
            jobs: 2,
            shard: Shard::default(),
            resume: false,
            progress: false,
            factory: &factory,
            cancel: None,
        },
    )
    .unwrap();
    assert_eq!((summary.ran, summary.errors, summary.crashed), (10, 6, 0));
    assert!(summary.complete);
    let m = merge(std::slice::from_ref(&out), &out).unwrap();
    for r in &m.table.rows {
        let start = r.values[0].parse::<f64>().unwrap() as u8;
        let reason = r.reason.clone().unwrap_or_default();
        match start {
            0 | 4 => assert_eq!(
                (r.status.as_str(), r.metrics[0].is_some()),
                ("completed", true),
                "{r:?}"
            ),
            1 => assert!(
                r.status == "error" && reason.contains("panicked: deliberate panic in update"),
                "{r:?}"
            ),
            2 => assert!(r.status == "error" && reason.contains("non-finite command"), "{r:?}"),
            _ => assert!(
                r.status == "error" && reason.contains("panicked: deliberate panic in the factory"),
                "{r:?}"
            ),
        }
    }
    // The report lists the errors first among the worst runs.
    let report = std::fs::read_to_string(&m.report).unwrap();
    let worst = &report[report.find("## Worst runs").unwrap()..];
    let first = worst
        .lines()
        .find(|l| l.starts_with("| ") && !l.starts_with("| run"))
        .unwrap();
    assert!(first.contains("| error |"), "{first}");
}

#[test]
fn bad_campaign_files_exit_2_naming_file_and_key() {
    let dir = temp_dir("campaign-bad");
    for (text, key) in [
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"nope\"]\n",
            "controllers[0]",
        ),
        ("seed = 1\nscenario = \"nope\"\ncontrollers = [\"pid\"]\n", "scenario"),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"duration\"\nuniform = [2.0, 1.0]\n",
            "axes[0].uniform",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"faults.rotor[0].start_s\"\ngrid = [1.0]\n",
            "axes[0].key",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\nmetrics = [\"speed\"]\n",
            "metrics[0]",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\nsampels = 3\n",
            "sampels",
        ),
        // Every value known before flying is checked before flying, and named by its place.
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"duration\"\ngrid = [1.0, 2.0, -1.0]\n",
            "axes[0].grid[2]",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"duration\"\nuniform = [-5.0, 2.0]\n",
            "axes[0].uniform",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"duration\"\nnormal = [3.0, 0.5]\nclamp = [-1.0, 5.0]\n",
            "axes[0].clamp",
        ),
        (
            "seed = 1\nscenario = \"rotor_loss_flight\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"faults.rotor[0].rotor\"\nchoice = [1, 2, 3, 4, 5]\n",
            "axes[0].choice[4]",
        ),
        // The campaign sets the controller and the seed of each run itself.
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"controller.kind\"\nchoice = [\"proposed\", \"baseline\"]\n",
            "axes[0].key",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\nset = [\"controller.kind=\\\"px4\\\"\"]\n",
            "set[0]",
        ),
        (
            "seed = 1\nscenario = \"hover\"\ncontrollers = [\"pid\"]\n[[axes]]\nkey = \"seed\"\ngrid = [1, 2]\n",
            "axes[0].key",
        ),
    ] {
        let file = write(&dir, "bad.toml", text);
        let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["campaign", file.to_str().unwrap(), "--dry-run"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("bad.toml") && err.contains(&format!("`{key}`")),
            "{key}: {err}"
        );
    }
}

/// An axis of arrays (a start position) puts commas into its cells: the table quotes them,
/// so that a CSV reader sees every row as wide as the header, and the cell reads back as the
/// TOML value the run flew.
#[test]
fn array_valued_axes_are_quoted_in_the_table() {
    let dir = temp_dir("campaign-quoting");
    let file = write(
        &dir,
        "q.toml",
        "seed = 3\nscenario = \"paper_fault_free\"\nset = [\"duration=0.5\"]\nsamples = 4\ncontrollers = [\"proposed\"]\n\
         [[axes]]\nkey = \"initial.position_m\"\nchoice = [[0.0, 0.0, 0.0], [0.1, -0.2, 0.3]]\n",
    );
    let out = dir.join("out");
    fly_campaign(&file, &out);
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let (header, rows) = crate::common::parse_csv(&text, "results.csv");
    let col = header.iter().position(|h| h == "initial.position_m").unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let v: toml::Value = toml::from_str(&format!("v = {}", r[col])).unwrap();
        let v: Vec<f64> = v["v"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect();
        assert!(v == [0.0, 0.0, 0.0] || v == [0.1, -0.2, 0.3], "{v:?}");
    }
    assert!(
        text.contains("\"[0.1, -0.2, 0.3]\"") || text.contains("\"[0.0, 0.0, 0.0]\""),
        "{text}"
    );
}

/// Folders of two campaigns are never mixed: `merge` refuses them together, and `--resume`
/// refuses a folder that holds another campaign's results (both exit 2, naming the folder, and
/// change nothing).
#[test]
fn merge_and_resume_refuse_another_campaigns_folder() {
    let dir = temp_dir("campaign-mix");
    let text = |seed: u64| {
        format!(
            "seed = {seed}\nscenario = \"paper_fault_free\"\nset = [\"duration=0.5\"]\nsamples = 1\ncontrollers = [\"proposed\"]\n"
        )
    };
    let (a, b) = (write(&dir, "a.toml", &text(1)), write(&dir, "b.toml", &text(2)));
    let (out_a, out_b) = (dir.join("out_a"), dir.join("out_b"));
    quadsim(
        &["campaign", a.to_str().unwrap(), "--out", out_a.to_str().unwrap()],
        &[],
    );
    quadsim(
        &["campaign", b.to_str().unwrap(), "--out", out_b.to_str().unwrap()],
        &[],
    );
    let before = result_files(&out_b);
    let mixed = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "campaign",
            "merge",
            out_a.to_str().unwrap(),
            out_b.to_str().unwrap(),
            "--out",
        ])
        .arg(dir.join("merged"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&mixed.stderr);
    assert_eq!(mixed.status.code(), Some(2), "{err}");
    assert!(err.contains("out_b") && err.contains("holds campaign"), "{err}");
    assert!(!dir.join("merged/results.csv").exists());
    let resumed = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "campaign",
            a.to_str().unwrap(),
            "--resume",
            "--out",
            out_b.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert_eq!(resumed.status.code(), Some(2), "{err}");
    assert!(err.contains("out_b") && err.contains("another campaign"), "{err}");
    assert_eq!(result_files(&out_b), before, "the other campaign's folder changed");
}

/// A run record of the campaign whose width disagrees with `campaign.json` (edited by hand,
/// or a campaign.json whose metrics were changed) is refused by `merge`, naming the record,
/// instead of writing a ragged table (or panicking).
#[test]
fn merge_refuses_records_of_another_width() {
    let dir = temp_dir("campaign-ragged");
    let file = write(&dir, "h.toml", &hover_campaign(2));
    let out = dir.join("out");
    let run = quadsim(
        &[
            "campaign",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
        ],
        &[],
    );
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let merge = |what: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["campaign", "merge", out.to_str().unwrap(), "--out"])
            .arg(dir.join(format!("merged-{what}")))
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).to_string())
    };
    assert_eq!(merge("as-is").0, Some(0));
    let info_path = out.join("campaign.json");
    let original = std::fs::read_to_string(&info_path).unwrap();
    let mut info: serde_json::Value = serde_json::from_str(&original).unwrap();
    info["metrics"].as_array_mut().unwrap().pop();
    std::fs::write(&info_path, serde_json::to_string(&info).unwrap()).unwrap();
    let (code, err) = merge("fewer-metrics");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("r00000000.json") && err.contains("disagree"), "{err}");
    std::fs::write(&info_path, &original).unwrap();
    let record = out.join("runs/r00000001.json");
    let mut r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    r["values"].as_array_mut().unwrap().push("1.0".into());
    std::fs::write(&record, serde_json::to_string(&r).unwrap()).unwrap();
    let (code, err) = merge("wider-record");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("r00000001.json") && err.contains("3 axis values"), "{err}");
    assert!(!dir.join("merged-wider-record/results.csv").exists());
}

/// Splits a command line of plain and single-quoted words (what `report::command` writes).
fn shell_words(line: &str) -> Vec<String> {
    let (mut words, mut cur, mut quoted, mut any) = (Vec::new(), String::new(), false, false);
    for c in line.chars() {
        match c {
            '\'' => (quoted, any) = (!quoted, true),
            ' ' if !quoted => {
                if any || !cur.is_empty() {
                    words.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            c => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        words.push(cur);
    }
    words
}

#[test]
fn the_report_command_reproduces_a_run_exactly() {
    let dir = temp_dir("campaign-repro");
    let file = write(&dir, "paper.toml", PAPER);
    let out = dir.join("out");
    quadsim(
        &["campaign", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &[],
    );
    let table = quadsim::campaign::merge::collect(std::slice::from_ref(&out)).unwrap();
    let rmse = table.metric_index("rmse_x_m").unwrap();
    for row in [&table.rows[5], &table.rows[10]] {
        let words = shell_words(&quadsim::campaign::report::command(&table, row));
        assert_eq!(&words[..2], ["quadsim", "run"]);
        let run_dir = dir.join(format!("run{}", row.run));
        let mut args: Vec<&str> = words[1..].iter().map(String::as_str).collect();
        args.extend(["--no-plots", "--out", run_dir.to_str().unwrap()]);
        quadsim(&args, &[]);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap()).unwrap();
        // The same scenario, seed and controller: the same floating-point result, bit for bit.
        assert_eq!(
            summary["metrics"]["rmse"]["x"].as_f64(),
            row.metrics[rmse],
            "run {}",
            row.run
        );
        assert_eq!(summary["controller"].as_str(), Some(row.controller.as_str()));
    }
}

/// Every shipped campaign, and every scenario file in `assets/scenarios/`, loads and checks
/// (its controllers build on its airframe): a shipped file that the schema or the rules (e.g.
/// the physics rate as a multiple of the control rate) reject fails here, not in a user's hands.
#[test]
fn every_shipped_campaign_and_scenario_file_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut campaigns = 0;
    for e in std::fs::read_dir(root.join("assets/campaigns")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let plan =
                Plan::new(spec::load(&p, crate::common::registry()).unwrap_or_else(|e| panic!("{}: {e}", p.display())));
            assert!(!plan.is_empty(), "{}", p.display());
            campaigns += 1;
        }
    }
    assert!(campaigns >= 2);
    let registry = quadsim::controllers::registry::Registry::default();
    for e in std::fs::read_dir(root.join("assets/scenarios")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let (sc, _) = quadsim::scenario::load(p.to_str().unwrap(), &[]).unwrap_or_else(|e| panic!("{e}"));
            if !sc.vehicles.is_empty() {
                // Several vehicles: the world and each vehicle's controller.
                let views = sc.vehicle_views().unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                let built = quadsim::runner::build_fleet(&sc, &views, &mut quadsim::runner::AirframeCache::new())
                    .unwrap_or_else(|e| panic!("{e}"));
                for (view, info) in views.iter().zip(&built.infos) {
                    quadsim::runner::build_controller_for(view, info, &registry).unwrap_or_else(|e| panic!("{e}"));
                }
                continue;
            }
            let built = quadsim::runner::build_plant(&sc).unwrap_or_else(|e| panic!("{e}"));
            quadsim::runner::build_controller_for(&sc, &built.info, &registry).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}

/// A folder is never taken over: a damaged `campaign.json` is refused and left as it is, and
/// `--resume` into a folder that holds files but no `campaign.json` is refused and gets
/// nothing written into it (exit 2 both, naming the folder).
#[test]
fn resume_and_claim_refuse_folders_that_are_not_this_campaigns() {
    let dir = temp_dir("campaign_claim");
    let file = write(&dir, "c.toml", PAPER);
    let run = |out: &Path, resume: bool| {
        let mut args = vec![
            "campaign",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "1",
        ];
        if resume {
            args.push("--resume");
        }
        Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(&args)
            .output()
            .unwrap()
    };
    let damaged = dir.join("damaged");
    std::fs::create_dir_all(&damaged).unwrap();
    std::fs::write(damaged.join("campaign.json"), "{ not json").unwrap();
    for resume in [false, true] {
        let out = run(&damaged, resume);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("damaged") && err.contains("campaign.json"), "{err}");
        assert_eq!(
            std::fs::read_to_string(damaged.join("campaign.json")).unwrap(),
            "{ not json"
        );
        assert!(!damaged.join("runs").exists());
    }
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let out = run(&other, true);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("nothing of this campaign to resume"), "{err}");
    let entries: Vec<_> = std::fs::read_dir(&other)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(entries, ["notes.txt"]);
}

/// The recovery metrics follow the one definition of recovery (README): a 20 % rotor loss the
/// proposed controller rides out is recovered (recovery time, a peak deviation, no crash);
/// a rotor failure the PID cannot fly is not (recovered 0, null recovery time, the time from
/// the failure to the crash); a zero-magnitude loss is no fault at all (null recovery columns).
/// Every number of the merged table is bit-exact with the run records.
#[test]
fn recovery_metrics_and_the_table_match_the_records_exactly() {
    let dir = temp_dir("campaign-recovery");
    let file = write(
        &dir,
        "r.toml",
        r#"
seed = 11
scenario = "rotor_loss_flight"
set = ["duration=10", "metrics.window_s=[2.0, 10.0]", "faults.rotor[0].start_s=3.0"]
samples = 1
controllers = ["proposed", "pid"]
metrics = ["recovery_s", "recovered", "peak_deviation_m", "time_to_crash_s", "effort_torque_rms_n_m", "rmse_position_m", "flown_s"]
[[axes]]
key = "faults.rotor[0].effect"
grid = [{ kind = "loss_of_effectiveness", fraction = 0.2 }, { kind = "loss_of_effectiveness", fraction = 0.0 }, { kind = "failure" }]
"#,
    );
    let out = dir.join("out");
    fly_campaign(&file, &out);
    let rows = csv_rows(&out.join("results.csv"));
    let col = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
    let cell = |run: usize, name: &str| rows[run + 1][col(name)].clone();
    let num = |run: usize, name: &str| cell(run, name).parse::<f64>().ok();
    // Runs: (0.2 loss, proposed), (0.2 loss, pid), (no loss, proposed), (no loss, pid),
    // (failure, proposed), (failure, pid).
    assert_eq!(rows.len(), 7, "{rows:?}");
    assert_eq!(cell(0, "status"), "completed");
    assert_eq!(num(0, "recovered"), Some(1.0));
    assert!(
        num(0, "recovery_s").is_some_and(|v| (0.0..7.0).contains(&v)),
        "{:?}",
        rows[1]
    );
    assert!(num(0, "peak_deviation_m").is_some_and(|v| v > 0.0), "{:?}", rows[1]);
    assert_eq!(cell(0, "time_to_crash_s"), "");
    assert!(num(0, "effort_torque_rms_n_m").is_some_and(|v| v > 0.0));
    for run in [2, 3] {
        for m in ["recovery_s", "recovered", "peak_deviation_m"] {
            assert_eq!(
                cell(run, m),
                "",
                "run {run}, {m}: a zero loss is no fault: {:?}",
                rows[run + 1]
            );
        }
    }
    // The PID on three rotors: crashes some time after the failure at 3 s.
    assert_eq!(cell(5, "status"), "crashed", "{:?}", rows[6]);
    assert_eq!(num(5, "recovered"), Some(0.0));
    assert_eq!(cell(5, "recovery_s"), "");
    let crash = num(5, "time_to_crash_s").expect("time to crash");
    assert!(
        (crash - (num(5, "flown_s").unwrap() - 3.0)).abs() < 1e-9 && crash > 0.0,
        "{crash}"
    );
    // Without logged rows (`log.mode = "summary"`) there is nothing to time a recovery on:
    // the recovery columns are null, never "recovered at once".
    let summary_only = write(
        &dir,
        "s.toml",
        &std::fs::read_to_string(&file)
            .unwrap()
            .replace(r#"set = ["#, r#"set = ["log.mode=\"summary\"", "#),
    );
    let out_s = dir.join("out_summary");
    fly_campaign(&summary_only, &out_s);
    let srows = csv_rows(&out_s.join("results.csv"));
    let scol = |name: &str| srows[0].iter().position(|c| c == name).unwrap();
    for r in &srows[1..] {
        for m in ["recovery_s", "recovered", "peak_deviation_m"] {
            assert_eq!(r[scol(m)], "", "{m} without rows: {r:?}");
        }
    }
    // Bit-exact: every metric of the table is the double of its run record.
    for run in 0..6 {
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("runs/r{run:08}.json"))).unwrap()).unwrap();
        let names: Vec<&str> = record_metric_names(&out);
        for (i, name) in names.iter().enumerate() {
            let from_record = record["metrics"][i].as_f64();
            let from_table = num(run, name);
            assert_eq!(
                from_record.map(f64::to_bits),
                from_table.map(f64::to_bits),
                "run {run}, {name}: record {from_record:?}, table {from_table:?}"
            );
        }
    }
}

/// The metric names of a campaign folder, in record order (`campaign.json`).
fn record_metric_names(out: &Path) -> Vec<&'static str> {
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap()).unwrap();
    info["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| &*m.as_str().unwrap().to_string().leak())
        .collect()
}

/// A campaign over a scenario with several vehicles: each run flies the whole fleet; its status
/// is the fleet's (completed only when every vehicle completed) and each metric its worst
/// vehicle's (the largest RMSE, the shortest time flown).
#[test]
fn a_campaign_over_a_fleet_keeps_the_fleets_status_and_its_worst_vehicle() {
    let dir = temp_dir("campaign_fleet");
    let file = write(
        &dir,
        "fleet.toml",
        r#"
seed = 1
scenario = "formation_figure_eight"
set = ["duration=10", "metrics.window_s=[4.0, 10.0]"]
controllers = ["pid"]
metrics = ["rmse_position_m", "flown_s"]
[[axes]]
key = "vehicles[2].faults.rotor[0].start_s"
grid = [6.0, 30.0]
"#,
    );
    let out = dir.join("out");
    let o = fly_campaign(&file, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv_rows(&out.join("results.csv"));
    assert_eq!(rows.len(), 3, "{rows:?}");
    let col = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
    let (start, status, flown, rmse) = (
        col("vehicles[2].faults.rotor[0].start_s"),
        col("status"),
        col("flown_s"),
        col("rmse_position_m"),
    );
    let row = |v: &str| {
        rows[1..]
            .iter()
            .find(|r| r[start].parse::<f64>().unwrap() == v.parse::<f64>().unwrap())
            .unwrap()
    };
    // The same fleet flown by itself, with the fault at `start_s`.
    let fleet = |start_s: &str, folder: &str| {
        let set: Vec<quadsim::scenario::Override> = [
            "duration=10".to_string(),
            "metrics.window_s=[4.0, 10.0]".to_string(),
            format!("vehicles[2].faults.rotor[0].start_s={start_s}"),
        ]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
        let sc = quadsim::scenario::load("formation_figure_eight", &set).unwrap().0;
        let job = quadsim::session::Job {
            scenario: &sc,
            source: "test",
            overrides: &[],
            dir: &dir.join(folder),
            record: false,
        };
        quadsim::fleet_run::run_fleet_job(&crate::common::session(), &job).unwrap()
    };
    // The rotor lost at 6 s: `right` tumbles and its run ends early (a crash, or a divergence
    // once it spins past the rate bound), so the fleet did not complete and its shortest
    // flight is `right`'s.
    let lost = row("6.0");
    let alone = fleet("6.0", "lost");
    assert_eq!(lost[status], alone.status.as_str());
    assert_ne!(lost[status], "completed");
    let shortest = alone
        .reports
        .iter()
        .map(|r| r.simulated_s)
        .fold(f64::INFINITY, f64::min);
    assert!(shortest < 10.0 && shortest > 6.0);
    assert_eq!(lost[flown].parse::<f64>().unwrap(), shortest);
    // No fault within the run: every vehicle completed; the RMSE is the worst vehicle's.
    let calm = row("30.0");
    assert_eq!(calm[status], "completed");
    assert_eq!(calm[flown].parse::<f64>().unwrap(), 10.0);
    let done = fleet("30.0", "calm");
    let worst = done
        .reports
        .iter()
        .map(|r| (r.metrics.rmse.x.powi(2) + r.metrics.rmse.y.powi(2) + r.metrics.rmse.z.powi(2)).sqrt())
        .fold(0.0, f64::max);
    let kept: f64 = calm[rmse].parse().unwrap();
    assert!(
        (kept - worst).abs() <= 1e-9 * worst,
        "campaign {kept}, worst vehicle {worst}"
    );
}
