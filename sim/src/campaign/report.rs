//! `report.md` of a merged campaign: outcome per controller, success rate against every
//! numeric axis (figure and table), the RMSE distributions, and the worst runs, each with the
//! exact `quadsim run ... --set ...` command that reproduces it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::figures::{box_metric, metric_by_controller, quantile, success_by_axis};
use super::merge::{Table, number};
use super::results::RunResult;

/// Worst runs listed.
const WORST: usize = 12;

/// A shell word: quoted with single quotes unless it is plainly safe.
pub(crate) fn shell_word(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-./=+,:@%".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command that reproduces run `r` on its own (with a full log and plots).
pub fn command(t: &Table, r: &RunResult) -> String {
    let mut words = vec!["quadsim".to_string(), "run".to_string(), shell_word(&t.info.base)];
    let mut set: Vec<String> = t.info.set.clone();
    set.push(format!("controller.kind={}", r.controller));
    set.push(format!("seed={}", r.seed));
    for (a, v) in t.info.axes.iter().zip(&r.values) {
        set.push(format!("{}={v}", a.key));
    }
    for s in set {
        words.push("--set".into());
        words.push(shell_word(&s));
    }
    words.join(" ")
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn percent(ok: u64, n: u64) -> String {
    if n == 0 {
        "-".into()
    } else {
        format!("{:.0} %", 100.0 * ok as f64 / n as f64)
    }
}

/// The worst runs: errors, then crashes, then the completed runs with the highest RMSE.
pub fn worst(t: &Table) -> Vec<&RunResult> {
    let m = box_metric(t).and_then(|m| t.metric_index(m));
    let rank = |r: &RunResult| match r.status.as_str() {
        "error" => 0,
        "crashed" => 1,
        _ => 2,
    };
    let value = |r: &RunResult| {
        m.and_then(|m| r.metrics.get(m).copied().flatten())
            .unwrap_or(f64::INFINITY)
    };
    let mut rows: Vec<&RunResult> = t.rows.iter().collect();
    rows.sort_by(|a, b| {
        rank(a)
            .cmp(&rank(b))
            .then(value(b).total_cmp(&value(a)))
            .then(a.run.cmp(&b.run))
    });
    rows.truncate(WORST);
    rows
}

/// The report text; figure links are relative to `dir` (where `report.md` goes).
pub fn markdown(t: &Table, figures: &[PathBuf], dir: &Path) -> String {
    let i = &t.info;
    let mut s = String::new();
    let _ = writeln!(s, "# Campaign `{}`\n", i.name);
    if !i.description.is_empty() {
        let _ = writeln!(s, "{}\n", i.description);
    }
    let _ = writeln!(
        s,
        "- campaign file: `{}` (fingerprint `{}`), seed {}",
        i.file, i.fingerprint, i.seed
    );
    let _ = writeln!(s, "- base scenario: `{}`", i.base);
    if !i.set.is_empty() {
        let fixed: Vec<String> = i.set.iter().map(|o| format!("`{o}`")).collect();
        let _ = writeln!(s, "- fixed overrides: {}", fixed.join(", "));
    }
    for a in &i.axes {
        let _ = writeln!(s, "- axis `{}`: {}", a.key, a.kind);
    }
    let _ = writeln!(
        s,
        "- runs: {} of {} finished{}",
        t.rows.len(),
        i.runs,
        if t.missing() > 0 {
            format!(
                " (**{} missing**: run the missing shards, or the campaign with `--resume`)",
                t.missing()
            )
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        s,
        "- success: the run completed (no crash, no error). Every controller flies the same cases (same draws, same seeds).\n"
    );
    let metric = box_metric(t);
    let by_controller = metric.map(|m| metric_by_controller(t, m));
    let _ = writeln!(s, "## Outcome per controller\n");
    let mname = metric.unwrap_or("-");
    let _ = writeln!(
        s,
        "| controller | runs | completed | crashed | error | success | median {mname} | 90th percentile |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (c, name) in i.controllers.iter().enumerate() {
        let rows: Vec<&RunResult> = t.rows.iter().filter(|r| r.controller == *name).collect();
        let count = |st: &str| rows.iter().filter(|r| r.status == st).count() as u64;
        let (ok, crashed, error) = (count("completed"), count("crashed"), count("error"));
        let (median, p90) = match by_controller.as_ref().map(|v| &v[c]) {
            Some(v) if !v.is_empty() => (number_short(quantile(v, 0.5)), number_short(quantile(v, 0.9))),
            _ => ("-".into(), "-".into()),
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {ok} | {crashed} | {error} | {} | {median} | {p90} |",
            rows.len(),
            percent(ok, rows.len() as u64)
        );
    }
    let link = |f: &PathBuf| f.strip_prefix(dir).unwrap_or(f).to_string_lossy().replace('\\', "/");
    for (a, axis) in i.axes.iter().enumerate().filter(|(_, x)| x.numeric) {
        let _ = writeln!(s, "\n## Success rate against `{}`\n", axis.key);
        if let Some(f) = figures.iter().find(|f| {
            f.file_name()
                .is_some_and(|n| n.to_string_lossy() == format!("success_{}.png", super::figures::slug(&axis.key)))
        }) {
            let _ = writeln!(s, "![success rate against {}]({})\n", axis.key, link(f));
        }
        let _ = writeln!(s, "| `{}` | {} |", axis.key, i.controllers.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(i.controllers.len()));
        for b in success_by_axis(t, a) {
            let range = if b.lo == b.hi {
                number(b.lo)
            } else {
                format!("{} to {}", number_short(b.lo), number_short(b.hi))
            };
            let cells: Vec<String> = b
                .counts
                .iter()
                .map(|&(n, ok)| format!("{} ({ok}/{n})", percent(ok, n)))
                .collect();
            let _ = writeln!(s, "| {range} | {} |", cells.join(" | "));
        }
    }
    // Axes of strings or booleans (a model switched on and off): one row per value.
    for (a, axis) in i.axes.iter().enumerate().filter(|(_, x)| !x.numeric) {
        let _ = writeln!(s, "\n## Success rate against `{}`\n", axis.key);
        let _ = writeln!(s, "| `{}` | {} |", axis.key, i.controllers.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(i.controllers.len()));
        for (value, counts) in success_by_value(t, a) {
            let cells: Vec<String> = counts
                .iter()
                .map(|&(n, ok)| format!("{} ({ok}/{n})", percent(ok, n)))
                .collect();
            let _ = writeln!(s, "| {} | {} |", cell(&value), cells.join(" | "));
        }
    }
    if let Some(m) = metric {
        let _ = writeln!(s, "\n## Distribution of `{m}` (completed runs)\n");
        if let Some(f) = figures.iter().find(|f| {
            f.file_name()
                .is_some_and(|n| n.to_string_lossy() == format!("box_{m}.png"))
        }) {
            let _ = writeln!(
                s,
                "![{m} per controller]({})\n\nBoxes: quartiles and median; whiskers: the furthest runs within 1.5 times the interquartile range; circles: runs beyond.\n",
                link(f)
            );
        }
    }
    let _ = writeln!(s, "\n## Worst runs\n");
    let _ = writeln!(
        s,
        "Errors first, then crashes, then the completed runs with the highest `{mname}`. Each command reproduces the run on its own, with a full log and plots.\n"
    );
    let _ = writeln!(s, "| run | controller | status | {mname} | reason | command |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let m = metric.and_then(|m| t.metric_index(m));
    for r in worst(t) {
        let v = m
            .and_then(|m| r.metrics.get(m).copied().flatten())
            .map_or("-".into(), number_short);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {v} | {} | `{}` |",
            r.run,
            r.controller,
            r.status,
            cell(r.reason.as_deref().unwrap_or("")),
            command(t, r)
        );
    }
    let _ = writeln!(
        s,
        "\nThe whole table: `results.csv` and `results.parquet` (one row per run: run, case, controller, seed, status, reason, the axis values, the metrics)."
    );
    s
}

/// Four significant digits.
fn number_short(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.3e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Runs and successes (completed) per controller for each value of axis `a`, values in the
/// order they first appear.
fn success_by_value(t: &Table, a: usize) -> Vec<(String, Vec<(u64, u64)>)> {
    let n = t.info.controllers.len();
    let mut out: Vec<(String, Vec<(u64, u64)>)> = Vec::new();
    for r in &t.rows {
        let (Some(c), Some(v)) = (
            t.info.controllers.iter().position(|c| *c == r.controller),
            r.values.get(a),
        ) else {
            continue;
        };
        let k = match out.iter().position(|(x, _)| x == v) {
            Some(k) => k,
            None => {
                out.push((v.clone(), vec![(0, 0); n]));
                out.len() - 1
            }
        };
        out[k].1[c].0 += 1;
        if r.status == "completed" {
            out[k].1[c].1 += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(shell_word("seed=5"), "seed=5");
        assert_eq!(shell_word("faults.rotor[0].start_s=6"), "'faults.rotor[0].start_s=6'");
        assert_eq!(shell_word("a'b"), "'a'\\''b'");
        assert_eq!(number_short(0.123456), "0.1235");
        assert_eq!(number_short(2.0), "2");
        assert_eq!(number_short(1.5e-5), "1.500e-5");
    }
}
