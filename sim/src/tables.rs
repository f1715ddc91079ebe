//! `tables.md`: the reproduction's RMSE beside the paper's Tables 3 and 4.
//!
//! Each axis gets the ratio baseline / proposed and a verdict: a ratio within [`TIE_BAND`] of 1
//! is a tie (the difference is below what the runs resolve), otherwise the controller with the
//! smaller RMSE is named. A ratio that differs from the paper's by more than
//! [`PAPER_RATIO_FLAG`] either way is flagged.

use std::collections::BTreeMap;
use std::fmt::Write;

use serde::{Deserialize, Serialize};

use crate::metrics::{AxisErrors, FaultEstimationErrors};
use crate::repro::ReproRun;

/// The paper's printed RMSE values (`assets/paper_tables.toml`).
const PAPER_TABLES: &str = include_str!("../../assets/paper_tables.toml");

/// Relative band around a ratio of 1 called a tie: baseline / proposed in
/// [1 / (1 + band), 1 + band] (5 %).
pub const TIE_BAND: f64 = 0.05;

/// Factor by which our ratio may differ from the paper's, either way, before it is flagged.
pub const PAPER_RATIO_FLAG: f64 = 10.0;

/// Marker of a flagged ratio in the tables (explained in each table's footnote).
const FLAG: &str = "†";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PaperTable {
    source: String,
    proposed: AxisErrors,
    baseline: AxisErrors,
}

/// The paper's tables by scenario key.
fn paper_tables() -> BTreeMap<String, PaperTable> {
    toml::from_str(PAPER_TABLES).unwrap_or_default()
}

/// Which controller did better on one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The proposed controller's RMSE is smaller by more than the tie band.
    Proposed,
    /// The baseline's RMSE is smaller by more than the tie band.
    Baseline,
    /// The ratio is within [`TIE_BAND`] of 1.
    Tie,
    /// The ratio is not a finite positive number (a failed run, or a zero RMSE).
    NotAvailable,
}

impl Verdict {
    /// The verdict of a ratio baseline RMSE / proposed RMSE.
    pub fn of_ratio(baseline_over_proposed: f64) -> Self {
        let r = baseline_over_proposed;
        if !(r.is_finite() && r > 0.0) {
            Self::NotAvailable
        } else if r.max(1.0 / r) <= 1.0 + TIE_BAND {
            Self::Tie
        } else if r > 1.0 {
            Self::Proposed
        } else {
            Self::Baseline
        }
    }

    /// Table text.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Proposed => "proposed",
            Self::Baseline => "baseline",
            Self::Tie => "tie",
            Self::NotAvailable => "n/a",
        }
    }
}

/// True when `ours` and `paper` (both ratios baseline / proposed) differ by more than
/// [`PAPER_RATIO_FLAG`] either way; false when either is not a finite positive number.
pub fn off_paper(ours: f64, paper: f64) -> bool {
    let valid = |r: f64| r.is_finite() && r > 0.0;
    valid(ours) && valid(paper) && (ours / paper).max(paper / ours) > PAPER_RATIO_FLAG
}

/// One axis of the comparison written to `rmse.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisComparison {
    /// Baseline RMSE / proposed RMSE (null when not finite).
    pub ratio: Option<f64>,
    /// Who did better, with the [`TIE_BAND`].
    pub verdict: Verdict,
    /// The paper's ratio, where its tables have the scenario.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper_ratio: Option<f64>,
    /// The ratio differs from the paper's by more than [`PAPER_RATIO_FLAG`] either way.
    pub off_paper: bool,
}

/// The per-axis comparison of (proposed, baseline) RMSE for scenario `key`, against the
/// paper's ratios where its tables have the scenario.
pub fn comparison(key: &str, proposed: &AxisErrors, baseline: &AxisErrors) -> BTreeMap<&'static str, AxisComparison> {
    let paper = paper_tables().remove(key);
    let (p, b) = (proposed.entries(), baseline.entries());
    (0..6)
        .map(|i| {
            let r = b[i].1 / p[i].1;
            let paper_ratio = paper
                .as_ref()
                .map(|t| t.baseline.entries()[i].1 / t.proposed.entries()[i].1);
            let c = AxisComparison {
                ratio: r.is_finite().then_some(r),
                verdict: Verdict::of_ratio(r),
                paper_ratio,
                off_paper: paper_ratio.is_some_and(|pr| off_paper(r, pr)),
            };
            (p[i].0, c)
        })
        .collect()
}

/// A Markdown table: every row has exactly the header's number of cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these column headers.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row, padded with "-" or cut to the header's width.
    pub fn push<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        let mut row: Vec<String> = cells.into_iter().map(Into::into).collect();
        row.resize(self.header.len(), "-".to_string());
        self.rows.push(row);
    }

    /// The table as Markdown lines (header, separator, rows), each ending in a newline.
    pub fn markdown(&self) -> String {
        let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
        let mut out = line(&self.header);
        out.push_str(&format!("|{}\n", "---|".repeat(self.header.len())));
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "n/a".to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_string(), sci)
}

fn ratio(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "n/a".to_string()
    }
}

/// What the tables of one scenario show, taken from its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioResults<'a> {
    /// Scenario key (`sensor_fault`).
    pub key: &'a str,
    /// The paper's RMSE of the scenario (proposed, baseline) and the table it comes from.
    pub paper: Option<(&'a str, AxisErrors, AxisErrors)>,
    /// RMSE on the paper plant (proposed, baseline).
    pub paper_plant: (AxisErrors, AxisErrors),
    /// RMSE on the rigid-body plant (proposed, baseline), when flown.
    pub rigid_plant: Option<(AxisErrors, AxisErrors)>,
    /// The proposed observer's fault-estimation RMSE on the paper and the rigid plant.
    pub fault_estimation: (FaultEstimationErrors, Option<FaultEstimationErrors>),
    /// Runs that ended early: (controller, plant, reason).
    pub early: Vec<(&'a str, &'a str, &'a str)>,
}

/// Ratio, verdict and flag cells of (proposed, baseline) RMSE values; `paper` is the paper's
/// ratio for the flag (none: no flag column).
fn compared(p: f64, b: f64, paper: Option<f64>) -> Vec<String> {
    let r = b / p;
    let mut cells = vec![ratio(r), Verdict::of_ratio(r).as_str().to_string()];
    if let Some(pr) = paper {
        cells[0] = if off_paper(r, pr) {
            format!("{} {FLAG}", cells[0])
        } else {
            cells[0].clone()
        };
    }
    cells
}

/// The per-axis RMSE table of one scenario.
pub fn axis_table(s: &ScenarioResults<'_>) -> Table {
    let mut header = vec![
        "axis",
        "proposed",
        "baseline",
        "baseline/proposed",
        "verdict",
        "paper proposed",
        "paper baseline",
        "paper ratio",
        "paper verdict",
    ];
    if s.rigid_plant.is_some() {
        header.extend(["rigid proposed", "rigid baseline", "rigid ratio", "rigid verdict"]);
    }
    let mut t = Table::new(header);
    let (pr, br) = (s.paper_plant.0.entries(), s.paper_plant.1.entries());
    for i in 0..6 {
        let (axis, vp) = pr[i];
        let vb = br[i].1;
        let paper = s.paper.map(|(_, pp, pb)| (pp.entries()[i].1, pb.entries()[i].1));
        let mut row = vec![axis.to_string(), sci(vp), sci(vb)];
        row.extend(compared(vp, vb, paper.map(|(pp, pb)| pb / pp)));
        match paper {
            Some((pp, pb)) => {
                row.extend([sci(pp), sci(pb)]);
                row.extend(compared(pp, pb, None));
            }
            None => row.extend(["-", "-", "-", "-"].map(String::from)),
        }
        if let Some((rp, rb)) = s.rigid_plant {
            let (vp, vb) = (rp.entries()[i].1, rb.entries()[i].1);
            row.extend([sci(vp), sci(vb)]);
            row.extend(compared(vp, vb, paper.map(|(pp, pb)| pb / pp)));
        }
        t.push(row);
    }
    t
}

/// The proposed observer's fault-estimation table of one scenario, one row per plant.
pub fn fault_table(s: &ScenarioResults<'_>) -> Table {
    let mut t = Table::new([
        "plant",
        "f_s roll rate [rad/s]",
        "f_s yaw rate [rad/s]",
        "u_a z [m/s^2]",
        "u_a pitch [N m]",
    ]);
    let rows = std::iter::once(("paper", s.fault_estimation.0)).chain(s.fault_estimation.1.map(|fe| ("rigid", fe)));
    for (plant, fe) in rows {
        t.push([
            plant.to_string(),
            opt(fe.f_s_roll_rate),
            opt(fe.f_s_yaw_rate),
            opt(fe.u_a_z),
            opt(fe.u_a_pitch),
        ]);
    }
    t
}

/// The Markdown section of one scenario.
pub fn scenario_markdown(s: &ScenarioResults<'_>) -> String {
    let mut out = format!("## {}\n\n", s.key);
    if let Some((source, ..)) = s.paper {
        let _ = writeln!(out, "Paper: {source}.\n");
    }
    let _ = writeln!(
        out,
        "Paper plant (eq. (1)){}:\n",
        if s.rigid_plant.is_some() {
            ", beside the rigid-body plant (urdf/paper_quad.urdf)"
        } else {
            ""
        }
    );
    out.push_str(&axis_table(s).markdown());
    let _ = writeln!(
        out,
        "\nVerdict: the controller with the smaller RMSE, \"tie\" when baseline/proposed is within {:.0} % of 1.{}\n",
        TIE_BAND * 100.0,
        if s.paper.is_some() {
            format!(" {FLAG}: the ratio differs from the paper's by more than {PAPER_RATIO_FLAG}x either way.")
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "Fault estimation (proposed observer), RMSE of estimate - injected fault from each fault's onset to \
         the end (over the metric window when the channel is fault-free):\n"
    );
    out.push_str(&fault_table(s).markdown());
    out.push('\n');
    for (controller, plant, reason) in &s.early {
        let _ = writeln!(
            out,
            "Note: the {controller} run on the {plant} plant ended early: {reason}\n"
        );
    }
    out
}

/// Renders the tables of a reproduction as Markdown.
pub fn render(runs: &[ReproRun]) -> String {
    let paper = paper_tables();
    let mut out = String::new();
    let window = runs.first().map_or([40.0, 100.0], |r| r.report.metrics.window_s);
    let _ = writeln!(
        out,
        "# quadsim repro: RMSE against the paper\n\nError = reference - true state over t in [{}, {}] s \
         (m for x, y, z; rad for roll, pitch, yaw; the roll/pitch references are each controller's own eq. (39) \
         references). The paper does not define its RMSE and its printed magnitudes cannot be reproduced \
         (paper-notes); compare the verdict and the ratio baseline / proposed. A ratio within {:.0} % of 1 is a \
         tie; {FLAG} marks a ratio more than {PAPER_RATIO_FLAG}x off the paper's.\n",
        window[0],
        window[1],
        TIE_BAND * 100.0
    );
    let mut keys: Vec<&str> = runs.iter().map(|r| r.scenario.as_str()).collect();
    keys.dedup();
    for key in keys {
        let find = |c: &str, plant: &str| {
            runs.iter()
                .find(|r| r.scenario == key && r.controller == c && r.plant == plant)
        };
        let (Some(p), Some(b)) = (find("proposed", "paper"), find("baseline", "paper")) else {
            continue;
        };
        let rigid = find("proposed", "rigid").zip(find("baseline", "rigid"));
        let all = [Some(p), Some(b), rigid.map(|r| r.0), rigid.map(|r| r.1)];
        let results = ScenarioResults {
            key,
            paper: paper.get(key).map(|t| (t.source.as_str(), t.proposed, t.baseline)),
            paper_plant: (p.report.metrics.rmse, b.report.metrics.rmse),
            rigid_plant: rigid.map(|(rp, rb)| (rp.report.metrics.rmse, rb.report.metrics.rmse)),
            fault_estimation: (
                p.report.metrics.fault_estimation_rmse,
                rigid.map(|(rp, _)| rp.report.metrics.fault_estimation_rmse),
            ),
            early: all
                .into_iter()
                .flatten()
                .filter_map(|r| {
                    r.report
                        .reason
                        .as_deref()
                        .map(|why| (r.controller.as_str(), r.plant.as_str(), why))
                })
                .collect(),
        };
        out.push_str(&scenario_markdown(&results));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_tables_parse_with_both_tables() {
        let t = paper_tables();
        assert_eq!(t.len(), 2);
        assert_eq!(t["sensor_fault"].baseline.y, 0.0144);
        assert_eq!(t["actuator_sensor_fault"].proposed.roll, 0.00091);
    }

    #[test]
    fn ratios_within_the_band_are_ties() {
        // The fault-free x axis of the repro: 1.920e-6 / 1.924e-6 = 0.998.
        assert_eq!(Verdict::of_ratio(0.997), Verdict::Tie);
        assert_eq!(Verdict::of_ratio(1.0 + TIE_BAND), Verdict::Tie);
        assert_eq!(Verdict::of_ratio(1.0 / (1.0 + TIE_BAND)), Verdict::Tie);
        assert_eq!(Verdict::of_ratio(0.90), Verdict::Baseline);
        assert_eq!(Verdict::of_ratio(1.0 / 0.90), Verdict::Proposed);
        assert_eq!(Verdict::of_ratio(1.06), Verdict::Proposed);
        assert_eq!(Verdict::of_ratio(f64::NAN), Verdict::NotAvailable);
        assert_eq!(Verdict::of_ratio(f64::INFINITY), Verdict::NotAvailable);
    }

    #[test]
    fn rmse_json_comparison_uses_the_band_and_the_flag() {
        let p = AxisErrors {
            x: 1.0,
            y: 1.0,
            z: 1.0,
            roll: 1.0,
            pitch: 1.0,
            yaw: 1.0,
        };
        // Table 3's x ratio is 0.00027 / 2.029e-6 = 133.
        let b = AxisErrors {
            x: 0.997,
            y: 0.90,
            z: 133.0 * 11.0,
            ..p
        };
        let c = comparison("sensor_fault", &p, &b);
        assert_eq!(c["x"].verdict, Verdict::Tie);
        assert_eq!(c["y"].verdict, Verdict::Baseline);
        assert!((c["x"].paper_ratio.unwrap() - 0.00027 / 2.029e-6).abs() < 1e-9);
        // z: 11 x 133 against the paper's 4.3: flagged; x: 0.997 against 133: flagged too.
        assert!(c["z"].off_paper && c["x"].off_paper);
        let free = comparison("fault_free", &p, &b);
        assert!(free["x"].paper_ratio.is_none() && !free["z"].off_paper);
    }

    #[test]
    fn ratios_ten_times_off_the_paper_are_flagged() {
        let paper = 27.0;
        assert!(off_paper(11.0 * paper, paper));
        assert!(off_paper(paper / 11.0, paper));
        assert!(!off_paper(9.0 * paper, paper));
        assert!(!off_paper(paper / 9.0, paper));
        assert!(!off_paper(f64::NAN, paper));
        // Flagged in the table: our ratio 11x the paper's, the next axis 9x.
        let p = AxisErrors {
            x: 1.0,
            y: 1.0,
            ..AxisErrors::default()
        };
        let b = AxisErrors {
            x: 11.0 * 27.0,
            y: 9.0 * 27.0,
            ..AxisErrors::default()
        };
        let pp = AxisErrors {
            x: 1.0,
            y: 1.0,
            ..AxisErrors::default()
        };
        let pb = AxisErrors {
            x: 27.0,
            y: 27.0,
            ..AxisErrors::default()
        };
        let s = results(Some(("Table 3", pp, pb)), (p, b), None);
        let md = axis_table(&s).markdown();
        let row = |axis: &str| {
            md.lines()
                .find(|l| l.starts_with(&format!("| {axis} |")))
                .unwrap()
                .to_string()
        };
        assert!(row("x").contains(FLAG), "{md}");
        assert!(!row("y").contains(FLAG), "{md}");
    }

    fn results<'a>(
        paper: Option<(&'a str, AxisErrors, AxisErrors)>,
        paper_plant: (AxisErrors, AxisErrors),
        rigid_plant: Option<(AxisErrors, AxisErrors)>,
    ) -> ScenarioResults<'a> {
        let fe = FaultEstimationErrors {
            f_s_roll_rate: Some(4e-3),
            f_s_yaw_rate: Some(1.4e-3),
            u_a_z: None,
            u_a_pitch: Some(8e-4),
            ..Default::default()
        };
        ScenarioResults {
            key: "sensor_fault",
            paper,
            paper_plant,
            fault_estimation: (fe, rigid_plant.map(|_| fe)),
            rigid_plant,
            early: vec![],
        }
    }

    /// Cells of a Markdown table row (`| a | b |` gives `["a", "b"]`).
    fn cells(line: &str) -> Vec<&str> {
        let inner = line.trim().trim_start_matches('|').trim_end_matches('|');
        inner.split('|').map(str::trim).collect()
    }

    #[test]
    fn every_table_row_has_the_header_width() {
        let e = |s: f64| AxisErrors {
            x: s,
            y: 2.0 * s,
            z: 3.0 * s,
            roll: 4.0 * s,
            pitch: 5.0 * s,
            yaw: 6.0 * s,
        };
        let cases = [
            results(None, (e(1.0), e(1.0)), None),
            results(Some(("Table 3", e(1.0), e(2.0))), (e(1.0), e(0.99)), None),
            results(
                Some(("Table 4", e(1.0), e(2.0))),
                (e(1.0), e(30.0)),
                Some((e(1.0), e(0.5))),
            ),
        ];
        for s in &cases {
            let md = scenario_markdown(s);
            let mut tables = 0;
            let mut lines = md.lines().peekable();
            while let Some(line) = lines.next() {
                if !line.starts_with('|') {
                    // Every table row sits in a table block: no stray "| a | b |" after text.
                    assert!(!line.contains(" | "), "a row outside a table: {line}\n{md}");
                    continue;
                }
                tables += 1;
                let header = cells(line);
                assert!(header.iter().all(|c| !c.is_empty()), "{line}");
                let sep = lines.next().unwrap();
                assert_eq!(cells(sep).len(), header.len(), "{sep}");
                assert!(cells(sep).iter().all(|c| *c == "---"), "{sep}");
                let mut rows = 0;
                while let Some(row) = lines.next_if(|l| l.starts_with('|')) {
                    assert_eq!(cells(row).len(), header.len(), "{row}\nheader {line}");
                    rows += 1;
                }
                assert!(rows > 0, "{md}");
            }
            assert_eq!(tables, 2, "{md}");
            // The rigid plant's fault-estimation row is a row of the headed table.
            let rigid_row = md.lines().any(|l| l.starts_with("| rigid |"));
            assert_eq!(rigid_row, s.rigid_plant.is_some(), "{md}");
        }
        // The ties of the second case: every axis ratio is 0.99.
        let md = scenario_markdown(&cases[1]);
        assert_eq!(md.matches("| tie |").count(), 6, "{md}");
    }
}
