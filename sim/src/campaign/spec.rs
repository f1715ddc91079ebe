//! The campaign file (TOML, unknown keys rejected):
//!
//! ```toml
//! name = "rotor_loss"             # default: the file stem; names the output folder
//! seed = 2026                     # campaign seed: every draw and run seed derives from it
//! scenario = "../scenarios/hover.toml"  # base scenario: a file (relative to this file) or a built-in name
//! set = ["duration=20"]           # fixed overrides of every run (`--set` syntax)
//! samples = 100                   # random draws per grid point
//! controllers = ["proposed", "baseline", "pid"]   # every case is flown by each
//! metrics = ["rmse_position_m"]   # columns kept (default: all of `results::METRICS`)
//! shards = 4                      # shard count when only an index is given (JOB_COMPLETION_INDEX)
//! latin_hypercube = false         # stratify the random axes over the samples
//!
//! [[axes]]
//! key = "faults.rotor[0].effect.fraction"   # any scenario key, as for `--set`
//! uniform = [0.0, 0.5]            # or: grid = [..], choice = [..], log_uniform = [lo, hi],
//!                                 #     normal = [mean, std]; optional clamp = [lo, hi]
//! ```
//!
//! A grid axis multiplies the cases (the grids' Cartesian product, in file order); the random
//! axes are drawn anew for every sample of every grid point.

use std::path::{Component, Path, PathBuf};

use quadsim_controllers::registry::Registry;
use quadsim_core::scenario::Resolver;
use serde::Deserialize;
use toml::Value;

use super::CampaignError;
use crate::scenario::{self, Override, Scenario};

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Name (default: the file stem).
    #[serde(default)]
    pub name: String,
    /// One line on what the campaign shows.
    #[serde(default)]
    pub description: String,
    /// Campaign seed.
    pub seed: u64,
    /// Base scenario: a file relative to the campaign file, or a built-in scenario name.
    pub scenario: String,
    /// Fixed overrides of every run.
    #[serde(default)]
    pub set: Vec<String>,
    /// Random draws per grid point (at least 1).
    #[serde(default = "one")]
    pub samples: u64,
    /// Controllers compared (`controller.kind` values).
    pub controllers: Vec<String>,
    /// Metrics kept (default: all).
    #[serde(default)]
    pub metrics: Vec<String>,
    /// Shard count used when only a shard index is known.
    #[serde(default)]
    pub shards: Option<u64>,
    /// Latin hypercube sampling of the random axes.
    #[serde(default)]
    pub latin_hypercube: bool,
    /// Swept and drawn keys.
    #[serde(default)]
    pub axes: Vec<AxisSpec>,
}

fn one() -> u64 {
    1
}

/// One `[[axes]]` entry as written (exactly one of the distributions).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted scenario key.
    pub key: String,
    /// Values swept in every case.
    #[serde(default)]
    pub grid: Option<Vec<Value>>,
    /// Values drawn with equal probability.
    #[serde(default)]
    pub choice: Option<Vec<Value>>,
    /// Uniform on [lo, hi).
    #[serde(default)]
    pub uniform: Option<[f64; 2]>,
    /// Log-uniform on [lo, hi), 0 < lo < hi.
    #[serde(default)]
    pub log_uniform: Option<[f64; 2]>,
    /// Normal with [mean, standard deviation].
    #[serde(default)]
    pub normal: Option<[f64; 2]>,
    /// Draws are clamped to [lo, hi].
    #[serde(default)]
    pub clamp: Option<[f64; 2]>,
}

/// How an axis takes its values.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisKind {
    /// Every value, in every case.
    Grid(Vec<Value>),
    /// One value per case, with equal probability.
    Choice(Vec<Value>),
    /// Uniform on [lo, hi).
    Uniform(f64, f64),
    /// Log-uniform on [lo, hi).
    LogUniform(f64, f64),
    /// Normal (mean, standard deviation).
    Normal(f64, f64),
}

/// A checked axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario key.
    pub key: String,
    /// Distribution.
    pub kind: AxisKind,
    /// Clamp of draws.
    pub clamp: Option<[f64; 2]>,
}

impl Axis {
    /// True when the values are numbers (a grid or choice of numbers, or a distribution).
    pub fn is_numeric(&self) -> bool {
        match &self.kind {
            AxisKind::Grid(v) | AxisKind::Choice(v) => v.iter().all(|x| x.is_integer() || x.is_float()),
            _ => true,
        }
    }

    /// True when every value is an integer (a grid or choice of integers).
    pub fn is_integer(&self) -> bool {
        match &self.kind {
            AxisKind::Grid(v) | AxisKind::Choice(v) => v.iter().all(Value::is_integer),
            _ => false,
        }
    }

    /// A value the axis can take (to check the key against the base scenario).
    /// The values this axis is known to take before any draw, each with the key of the
    /// campaign file that gives it (relative to the axis): every grid and choice value, the
    /// ends of a uniform or log-uniform range (clamped), a normal's mean (clamped) and the
    /// clamp's bounds where draws can reach them.
    fn probes(&self) -> Vec<(String, Value)> {
        let clamp = |v: f64| self.clamp.map_or(v, |[lo, hi]| v.clamp(lo, hi));
        let end = |name: &str, v: f64| {
            let c = clamp(v);
            let field = if c == v { name.to_string() } else { "clamp".to_string() };
            (field, Value::Float(c))
        };
        match &self.kind {
            AxisKind::Grid(v) => v
                .iter()
                .enumerate()
                .map(|(j, x)| (format!("grid[{j}]"), x.clone()))
                .collect(),
            AxisKind::Choice(v) => v
                .iter()
                .enumerate()
                .map(|(j, x)| (format!("choice[{j}]"), x.clone()))
                .collect(),
            AxisKind::Uniform(lo, hi) => vec![end("uniform", *lo), end("uniform", *hi)],
            AxisKind::LogUniform(lo, hi) => vec![end("log_uniform", *lo), end("log_uniform", *hi)],
            AxisKind::Normal(mean, _) => {
                let mut p = vec![end("normal", *mean)];
                if let Some([lo, hi]) = self.clamp {
                    p.extend([
                        ("clamp".to_string(), Value::Float(lo)),
                        ("clamp".to_string(), Value::Float(hi)),
                    ]);
                }
                p
            }
        }
    }
}

/// Keys a campaign sets itself, so that neither `set` nor an axis may: the controller of a run
/// comes from `controllers`, its seed from the campaign's seed and the case (common random
/// numbers across controllers).
fn reserved(key: &str) -> Option<&'static str> {
    match key {
        "controller.kind" => Some("the controllers are swept with `controllers`, not with `controller.kind`"),
        "seed" => {
            Some("each run's seed derives from the campaign's `seed` and its case (draw more `samples` for more seeds)")
        }
        _ => None,
    }
}

/// The base scenario of a campaign.
#[derive(Debug, Clone)]
pub struct Base {
    /// How to name it on a `quadsim run` command line (a path, or a built-in name).
    pub arg: String,
    /// The path it loads as (names it in errors, resolves its relative paths).
    pub path: PathBuf,
    /// Its TOML text.
    pub text: String,
}

/// A checked campaign, ready to expand.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The campaign file.
    pub path: PathBuf,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Campaign seed.
    pub seed: u64,
    /// Base scenario.
    pub base: Base,
    /// Fixed overrides.
    pub set: Vec<Override>,
    /// Samples per grid point.
    pub samples: u64,
    /// Controllers.
    pub controllers: Vec<String>,
    /// Metric columns kept, in catalog order.
    pub metrics: Vec<String>,
    /// Default shard count.
    pub shards: Option<u64>,
    /// Latin hypercube sampling.
    pub latin_hypercube: bool,
    /// Axes, in file order.
    pub axes: Vec<Axis>,
    /// FNV-1a 64 of the campaign text and the base scenario text: results of another campaign
    /// are never mixed in.
    pub fingerprint: u64,
}

/// Most runs a campaign may expand to.
pub const MAX_RUNS: u64 = 100_000_000;

/// FNV-1a, 64 bit.
pub fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in p.iter().chain(&[0u8]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// Removes `.` and `a/..` from a path without touching the file system.
pub(crate) fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// Reads and checks a campaign file; its controllers must be in `registry`.
pub fn load(path: &Path, registry: &Registry) -> Result<Campaign, CampaignError> {
    // A regular file of a scenario's size at most (a FIFO must not block, /dev/zero must
    // not be read into memory).
    let text =
        crate::files::read_text(path, crate::limits::MAX_SCENARIO_BYTES).map_err(|source| CampaignError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    load_str(&text, path, registry)
}

/// Parses and checks campaign text; `path` names it in errors and anchors relative paths; its
/// controllers must be in `registry`.
pub fn load_str(text: &str, path: &Path, registry: &Registry) -> Result<Campaign, CampaignError> {
    let key_error = |key: String, reason: String| CampaignError::Key {
        path: path.to_path_buf(),
        key,
        reason,
    };
    let table: toml::Table = toml::from_str(text).map_err(|e| CampaignError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let spec: CampaignSpec = serde_path_to_error::deserialize(Value::Table(table)).map_err(|e| {
        let key = e.path().to_string();
        key_error(
            if key == "." { "(top level)".into() } else { key },
            e.into_inner().to_string(),
        )
    })?;
    let base = base(&spec.scenario, path).ok_or_else(|| {
        key_error(
            "scenario".into(),
            format!(
                "`{}` is neither a file (relative to the campaign file) nor a built-in scenario",
                spec.scenario
            ),
        )
    })?;
    let set = spec
        .set
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let o = s
                .parse::<Override>()
                .map_err(|e| key_error(format!("set[{i}]"), e.to_string()))?;
            match reserved(&o.key.join(".")) {
                Some(why) => Err(key_error(format!("set[{i}]"), why.to_string())),
                None => Ok(o),
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let scenario_error = |source| CampaignError::Scenario {
        campaign: path.to_path_buf(),
        source,
    };
    let probe = |extra: &[Override]| -> Result<Scenario, crate::ScenarioError> {
        let all: Vec<Override> = set.iter().chain(extra).cloned().collect();
        scenario::load_str(&base.text, &base.path, &all)
    };
    probe(&[]).map_err(scenario_error)?;
    if spec.controllers.is_empty() {
        return Err(key_error("controllers".into(), "name at least one controller".into()));
    }
    for (i, c) in spec.controllers.iter().enumerate() {
        let o = Override {
            arg: format!("controller.kind={c}"),
            key: vec!["controller".into(), "kind".into()],
            value: Value::String(c.clone()),
        };
        let sc = probe(&[o]).map_err(|e| key_error(format!("controllers[{i}]"), e.to_string()))?;
        // The controller must exist and accept its parameters on the base scenario's airframe.
        super::flight::check_builds(&sc, registry)
            .map_err(|e| key_error(format!("controllers[{i}]"), e.to_string()))?;
        if spec.controllers[..i].contains(c) {
            return Err(key_error(format!("controllers[{i}]"), format!("`{c}` is listed twice")));
        }
    }
    let mut axes = Vec::new();
    for (i, a) in spec.axes.iter().enumerate() {
        let axis = axis(a).map_err(|(k, reason)| key_error(format!("axes[{i}].{k}"), reason))?;
        if let Some(why) = reserved(&axis.key) {
            return Err(key_error(format!("axes[{i}].key"), why.to_string()));
        }
        // Every value known up front is tried on the base scenario before anything flies: a
        // bad one is an error naming its place in the campaign file, not a run that fails.
        for (field, v) in axis.probes() {
            let o = override_of(&axis.key, v.clone()).map_err(|e| key_error(format!("axes[{i}].key"), e))?;
            let bad_value = |e: String| key_error(format!("axes[{i}].{field}"), format!("{} = {v}: {e}", axis.key));
            let sc = probe(&[o]).map_err(|e| match e {
                // The key itself does not reach into the scenario.
                crate::ScenarioError::Override { .. } => key_error(format!("axes[{i}].key"), e.to_string()),
                e => bad_value(e.to_string()),
            })?;
            // What only the airframe can tell (a rotor it does not have, an airframe file).
            super::flight::check_builds(&sc, registry).map_err(|e| bad_value(e.to_string()))?;
        }
        if axes.iter().any(|b: &Axis| b.key == axis.key) {
            return Err(key_error(
                format!("axes[{i}].key"),
                format!("`{}` is swept twice", axis.key),
            ));
        }
        axes.push(axis);
    }
    let metrics = if spec.metrics.is_empty() {
        super::results::METRICS.iter().map(|m| m.name.to_string()).collect()
    } else {
        for (i, m) in spec.metrics.iter().enumerate() {
            if super::results::metric(m).is_none() {
                let known: Vec<&str> = super::results::METRICS.iter().map(|m| m.name).collect();
                return Err(key_error(
                    format!("metrics[{i}]"),
                    format!("unknown metric `{m}` (known: {})", known.join(", ")),
                ));
            }
        }
        super::results::METRICS
            .iter()
            .filter(|m| spec.metrics.iter().any(|n| n == m.name))
            .map(|m| m.name.to_string())
            .collect()
    };
    if spec.samples == 0 {
        return Err(key_error("samples".into(), "must be at least 1".into()));
    }
    if spec.shards == Some(0) {
        return Err(key_error("shards".into(), "must be at least 1".into()));
    }
    let grid: u128 = axes
        .iter()
        .map(|a| match &a.kind {
            AxisKind::Grid(v) => v.len() as u128,
            _ => 1,
        })
        .product();
    let runs = grid * u128::from(spec.samples) * spec.controllers.len() as u128;
    if runs > u128::from(MAX_RUNS) {
        return Err(key_error(
            "samples".into(),
            format!("the campaign expands to {runs} runs (at most {MAX_RUNS})"),
        ));
    }
    let name = if spec.name.is_empty() {
        path.file_stem()
            .map_or_else(|| "campaign".to_string(), |s| s.to_string_lossy().into_owned())
    } else {
        spec.name.clone()
    };
    Ok(Campaign {
        path: path.to_path_buf(),
        name,
        description: spec.description,
        seed: spec.seed,
        fingerprint: fnv1a(&[text.as_bytes(), base.text.as_bytes()]),
        base,
        set,
        samples: spec.samples,
        controllers: spec.controllers,
        metrics,
        shards: spec.shards,
        latin_hypercube: spec.latin_hypercube,
        axes,
    })
}

/// The override that sets `key` to `value`.
pub fn override_of(key: &str, value: Value) -> Result<Override, String> {
    let mut o: Override = format!("{key}=0")
        .parse()
        .map_err(|e: crate::ScenarioError| e.to_string())?;
    o.arg = format!("{key}={value}");
    o.value = value;
    Ok(o)
}

/// The scenario `name` names from the file `campaign`: a file relative to it, else a built-in.
pub(crate) fn base(name: &str, campaign: &Path) -> Option<Base> {
    let file = normalise(&campaign.parent().unwrap_or(Path::new("")).join(name));
    if file.is_file() {
        let text = crate::files::read_text(&file, crate::limits::MAX_SCENARIO_BYTES).ok()?;
        return Some(Base {
            arg: file.display().to_string(),
            path: file,
            text,
        });
    }
    let (text, path) = crate::builtin::Builtins.resolve(name)?;
    Some(Base {
        arg: name.to_string(),
        path,
        text: text.into_owned(),
    })
}

fn axis(a: &AxisSpec) -> Result<Axis, (String, String)> {
    let err = |k: &str, r: &str| Err((k.to_string(), r.to_string()));
    let given = [
        a.grid.is_some(),
        a.choice.is_some(),
        a.uniform.is_some(),
        a.log_uniform.is_some(),
        a.normal.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        return err("key", "give exactly one of grid, choice, uniform, log_uniform, normal");
    }
    let finite = |v: [f64; 2]| v.iter().all(|x| x.is_finite());
    let kind = if let Some(v) = &a.grid {
        if v.is_empty() {
            return err("grid", "must not be empty");
        }
        AxisKind::Grid(v.clone())
    } else if let Some(v) = &a.choice {
        if v.is_empty() {
            return err("choice", "must not be empty");
        }
        AxisKind::Choice(v.clone())
    } else if let Some([lo, hi]) = a.uniform {
        if !finite([lo, hi]) || lo >= hi {
            return err("uniform", "must be [lo, hi], finite, lo < hi");
        }
        AxisKind::Uniform(lo, hi)
    } else if let Some([lo, hi]) = a.log_uniform {
        if !finite([lo, hi]) || lo <= 0.0 || lo >= hi {
            return err("log_uniform", "must be [lo, hi], finite, 0 < lo < hi");
        }
        AxisKind::LogUniform(lo, hi)
    } else if let Some([mean, std]) = a.normal {
        if !finite([mean, std]) || std <= 0.0 {
            return err("normal", "must be [mean, std], finite, std > 0");
        }
        AxisKind::Normal(mean, std)
    } else {
        unreachable!("one distribution is given")
    };
    if let Some(c) = a.clamp {
        if matches!(kind, AxisKind::Grid(_) | AxisKind::Choice(_)) {
            return err("clamp", "applies to uniform, log_uniform and normal draws only");
        }
        if !finite(c) || c[0] > c[1] {
            return err("clamp", "must be [lo, hi], finite, lo <= hi");
        }
    }
    Ok(Axis {
        key: a.key.trim().to_string(),
        kind,
        clamp: a.clamp,
    })
}
