//! `tables.md`: the reproduction's RMSE beside the paper's Tables 3 and 4.

use std::collections::BTreeMap;
use std::fmt::Write;

use serde::Deserialize;

use crate::metrics::AxisErrors;
use crate::repro::ReproRun;

/// The paper's printed RMSE values (`assets/paper_tables.toml`).
const PAPER_TABLES: &str = include_str!("../../assets/paper_tables.toml");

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

fn winner(proposed: f64, baseline: f64) -> &'static str {
    if proposed < baseline {
        "proposed"
    } else if baseline < proposed {
        "baseline"
    } else {
        "tie"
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
         (paper-notes); compare the winner and the ratio baseline / proposed.\n",
        window[0], window[1]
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
        let pt = paper.get(key);
        let _ = writeln!(out, "## {key}\n");
        if let Some(t) = pt {
            let _ = writeln!(out, "Paper: {}.\n", t.source);
        }
        let _ = writeln!(
            out,
            "Paper plant (eq. (1)){}:\n\n| axis | proposed | baseline | baseline/proposed | winner | paper proposed | paper baseline | paper ratio | paper winner |{}\n|---|---|---|---|---|---|---|---|---|{}",
            if rigid.is_some() {
                ", beside the rigid-body plant (urdf/paper_quad.urdf)"
            } else {
                ""
            },
            if rigid.is_some() {
                " rigid proposed | rigid baseline | rigid ratio | rigid winner |"
            } else {
                ""
            },
            if rigid.is_some() { "---|---|---|---|" } else { "" },
        );
        let (pr, br) = (p.report.metrics.rmse.entries(), b.report.metrics.rmse.entries());
        for i in 0..6 {
            let (axis, vp) = pr[i];
            let vb = br[i].1;
            let paper_cols = pt.map_or_else(
                || "- | - | - | -".to_string(),
                |t| {
                    let (pp, pb) = (t.proposed.entries()[i].1, t.baseline.entries()[i].1);
                    format!("{} | {} | {:.3} | {}", sci(pp), sci(pb), pb / pp, winner(pp, pb))
                },
            );
            let rigid_cols = rigid.map_or_else(String::new, |(rp, rb)| {
                let (vp, vb) = (
                    rp.report.metrics.rmse.entries()[i].1,
                    rb.report.metrics.rmse.entries()[i].1,
                );
                format!(" {} | {} | {:.3} | {} |", sci(vp), sci(vb), vb / vp, winner(vp, vb))
            });
            let _ = writeln!(
                out,
                "| {axis} | {} | {} | {:.3} | {} | {paper_cols} |{rigid_cols}",
                sci(vp),
                sci(vb),
                vb / vp,
                winner(vp, vb)
            );
        }
        let fe = &p.report.metrics.fault_estimation_rmse;
        let _ = writeln!(
            out,
            "\nFault estimation (proposed observer), RMSE of estimate - injected fault from each fault's onset to \
             the end (over the metric window when the channel is fault-free):\n\n\
             | f_s roll rate [rad/s] | f_s yaw rate [rad/s] | u_a z [m/s^2] | u_a pitch [N m] |\n|---|---|---|---|\n\
             | {} | {} | {} | {} |\n",
            opt(fe.f_s_roll_rate),
            opt(fe.f_s_yaw_rate),
            opt(fe.u_a_z),
            opt(fe.u_a_pitch)
        );
        if let Some((rp, _)) = rigid {
            let fe = &rp.report.metrics.fault_estimation_rmse;
            let _ = writeln!(
                out,
                "Fault estimation on the rigid plant: | {} | {} | {} | {} |\n",
                opt(fe.f_s_roll_rate),
                opt(fe.f_s_yaw_rate),
                opt(fe.u_a_z),
                opt(fe.u_a_pitch)
            );
        }
        let all = [Some(p), Some(b), rigid.map(|r| r.0), rigid.map(|r| r.1)];
        for r in all.into_iter().flatten() {
            if let Some(reason) = &r.report.reason {
                let _ = writeln!(
                    out,
                    "Note: the {} run on the {} plant ended early: {reason}\n",
                    r.controller, r.plant
                );
            }
        }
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
}
