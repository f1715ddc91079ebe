//! Result folders (one per shard, or one shared folder) into one results table: one row per
//! run (run id, case, controller, seed, status, reason, the axis values, every kept metric),
//! sorted by run id, written as CSV and (feature `parquet`) Parquet, with `report.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::execute::read_results;
use super::results::{CampaignInfo, RunResult};
use super::{CampaignError, write_atomic, write_error};

/// The merged results of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The campaign.
    pub info: CampaignInfo,
    /// One result per finished run, by run id.
    pub rows: Vec<RunResult>,
}

impl Table {
    /// Runs of the campaign without a result.
    pub fn missing(&self) -> u64 {
        self.info.runs.saturating_sub(self.rows.len() as u64)
    }

    /// Column names, in order.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["run", "case", "controller", "seed", "status", "reason"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        c.extend(self.info.axes.iter().map(|a| a.key.clone()));
        c.extend(self.info.metrics.iter().cloned());
        c
    }

    /// The numeric value of axis `i` in `row` (None for a non-numeric axis).
    pub fn axis_value(&self, row: &RunResult, i: usize) -> Option<f64> {
        self.info.axes[i]
            .numeric
            .then(|| row.values.get(i).and_then(|v| v.parse::<f64>().ok()))
            .flatten()
    }

    /// The column index of metric `name`.
    pub fn metric_index(&self, name: &str) -> Option<usize> {
        self.info.metrics.iter().position(|m| m == name)
    }
}

/// Reads the results in `dirs` into one table; the folders must hold the same campaign.
pub fn collect(dirs: &[PathBuf]) -> Result<Table, CampaignError> {
    let mut info: Option<(CampaignInfo, &PathBuf)> = None;
    let mut rows: BTreeMap<u64, RunResult> = BTreeMap::new();
    for dir in dirs {
        let path = dir.join("campaign.json");
        let text = crate::files::read_text(&path, crate::limits::MAX_CAMPAIGN_JSON_BYTES).map_err(|source| {
            CampaignError::Io {
                path: path.clone(),
                source,
            }
        })?;
        let this: CampaignInfo = serde_json::from_str(&text).map_err(|e| CampaignError::Folder {
            path: path.clone(),
            reason: format!("not a campaign description: {e}"),
        })?;
        match &info {
            Some((first, from)) if first.fingerprint != this.fingerprint => {
                return Err(CampaignError::Folder {
                    path: dir.clone(),
                    reason: format!(
                        "holds campaign `{}` (fingerprint {}), but {} holds `{}` ({})",
                        this.name,
                        this.fingerprint,
                        from.display(),
                        first.name,
                        first.fingerprint
                    ),
                });
            }
            Some(_) => {}
            None => info = Some((this.clone(), dir)),
        }
        for r in read_results(dir)?
            .into_iter()
            .filter(|r| r.campaign == this.fingerprint && r.run < this.runs)
        {
            // A record of this campaign with another width (edited, or a campaign.json whose
            // axes or metrics were changed by hand) would make a ragged table.
            if r.values.len() != this.axes.len() || r.metrics.len() != this.metrics.len() {
                return Err(CampaignError::Folder {
                    path: dir.join("runs").join(super::results::file_name(r.run)),
                    reason: format!(
                        "holds {} axis values and {} metrics, but {} describes {} axes and {} metrics: \
                         the record and the campaign description disagree",
                        r.values.len(),
                        r.metrics.len(),
                        path.display(),
                        this.axes.len(),
                        this.metrics.len()
                    ),
                });
            }
            rows.entry(r.run).or_insert(r);
        }
    }
    let (info, _) = info.ok_or_else(|| CampaignError::Usage("campaign merge: name at least one folder".into()))?;
    Ok(Table {
        info,
        rows: rows.into_values().collect(),
    })
}

/// A float as the shortest text that reads back to the same value.
pub(crate) fn number(v: f64) -> String {
    ryu::Buffer::new().format(v).to_string()
}

/// The table as CSV text, written by the csv crate (a field with a comma, a quote or a line
/// break is quoted); numbers as the shortest text that reads back to the same double, and
/// metrics that do not apply as empty fields.
pub fn csv_text(t: &Table) -> String {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    // Writing into memory cannot fail: the results are ignored.
    let _ = w.write_record(t.columns());
    for r in &t.rows {
        let mut fields: Vec<String> = vec![
            r.run.to_string(),
            r.case.to_string(),
            r.controller.clone(),
            r.seed.to_string(),
            r.status.clone(),
            r.reason.clone().unwrap_or_default(),
        ];
        for (i, v) in r.values.iter().enumerate() {
            fields.push(match t.axis_value(r, i) {
                Some(x) if !t.info.axes[i].integer => number(x),
                _ => v.clone(),
            });
        }
        fields.extend(r.metrics.iter().map(|m| m.map(number).unwrap_or_default()));
        let _ = w.write_record(&fields);
    }
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// What a merge wrote.
#[derive(Debug, Clone)]
pub struct MergeOutput {
    /// The table.
    pub table: Table,
    /// `results.csv`.
    pub csv: PathBuf,
    /// `results.parquet` (None without the `parquet` feature).
    pub parquet: Option<PathBuf>,
    /// `report.md`.
    pub report: PathBuf,
    /// Its figures.
    pub figures: Vec<PathBuf>,
}

/// Merges `dirs` into `out`: `results.csv`, `results.parquet`, `report.md`, `figures/`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeOutput, CampaignError> {
    let table = collect(dirs)?;
    std::fs::create_dir_all(out).map_err(write_error(out))?;
    let csv = out.join("results.csv");
    write_atomic(&csv, csv_text(&table).as_bytes())?;
    #[cfg(feature = "parquet")]
    let parquet = {
        let p = out.join("results.parquet");
        super::parquet_table::write(&table, &p)?;
        Some(p)
    };
    #[cfg(not(feature = "parquet"))]
    let parquet = None;
    let figures = super::figures::draw(&table, &out.join("figures"))?;
    let report = out.join("report.md");
    let text = super::report::markdown(&table, &figures, out);
    write_atomic(&report, text.as_bytes())?;
    Ok(MergeOutput {
        table,
        csv,
        parquet,
        report,
        figures,
    })
}
