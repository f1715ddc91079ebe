//! Run logs: an in-memory table of every logged row, and a CSV file written as the run goes,
//! so that a run that fails midway leaves a readable log up to that point.
//!
//! Inside the program, column names carry their unit in brackets: `x[m]`, `p[rad/s]`, `U2[N m]`;
//! look columns up with or without the unit ([`Recording::index`]). The CSV header has the plain
//! names (`x`, `p`, `U2`: letters, digits and `_`, which numpy's `genfromtxt(names=True)`,
//! pandas and MATLAB keep as they are), and `<log>.columns.json` beside it gives each column's
//! unit and meaning.

use std::path::{Path, PathBuf};

use crate::error::SimError;

mod columns;
mod csv_log;
pub mod obstacle_columns;

pub use columns::{ColumnInfo, base_name, describe};
pub use csv_log::CsvLog;

/// Logged rows, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    columns: Vec<String>,
    data: Vec<f64>,
}

impl Recording {
    /// An empty recording with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            data: Vec::new(),
        }
    }

    /// Column names, with units.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Reserves room for `rows` more rows.
    pub fn reserve(&mut self, rows: usize) {
        self.data.reserve(rows * self.columns.len());
    }

    /// Appends a row (must have one value per column).
    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.data.extend_from_slice(row);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.columns.len()).unwrap_or(0)
    }

    /// True when no row was logged.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Index of a column, by full name (`x[m]`) or by name without unit (`x`).
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name || base_name(c) == name)
    }

    /// The values of a column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        let w = self.columns.len();
        Some(self.data.iter().skip(i).step_by(w).copied().collect())
    }

    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.columns.len();
        &self.data[k * w..(k + 1) * w]
    }
}

/// One data line of a log into `row`; returns its time when the log has a `t` column (finite,
/// not before `last_t`).
fn parse_row(
    record: &csv::StringRecord,
    width: usize,
    t_col: Option<usize>,
    last_t: f64,
    row: &mut Vec<f64>,
) -> Result<Option<f64>, String> {
    row.clear();
    for v in record {
        row.push(v.parse::<f64>().map_err(|e| format!("`{v}`: {e}"))?);
    }
    if row.len() != width {
        return Err(format!("{} values for {width} columns", row.len()));
    }
    let Some(t) = t_col.map(|c| row[c]) else {
        return Ok(None);
    };
    if !t.is_finite() || t < last_t {
        return Err(format!(
            "time t = {t} is not finite or goes backwards (previous {last_t})"
        ));
    }
    Ok(Some(t))
}

/// Reads a log written by [`CsvLog`] (a header row, then numbers) for re-rendering. The file
/// must be a regular file of at most [`crate::limits::MAX_LOG_BYTES`]; a log without rows is an
/// error (the run ended before its first logged step: there is nothing to show), and so is a
/// `t` column that is not finite and non-decreasing. A malformed last line without a newline
/// (a run killed while writing) is dropped.
pub fn read_csv(path: &Path) -> Result<Recording, SimError> {
    read_csv_partial(path).map(|(rec, _)| rec)
}

/// [`read_csv`], and whether a partial last line was dropped (the log was cut while written),
/// so that a caller can say so.
pub fn read_csv_partial(path: &Path) -> Result<(Recording, bool), SimError> {
    let bad = |message: String| SimError::RunFile {
        path: path.to_path_buf(),
        what: "run log",
        message,
    };
    let text =
        crate::files::read_text(path, crate::limits::MAX_LOG_BYTES).map_err(|e| bad(format!("cannot read: {e}")))?;
    // A run killed while writing leaves a partial last line (no newline): it is dropped if it
    // does not parse, so that the rows before it can still be rendered.
    let unterminated = !text.ends_with('\n');
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut records = reader.records().peekable();
    let header = match records.next() {
        Some(Ok(h)) if !(h.len() == 1 && h[0].is_empty()) => h,
        Some(Err(e)) => return Err(bad(format!("line 1 (the header): {e}"))),
        _ => return Err(bad("empty file (no header row)".into())),
    };
    let mut rec = Recording::new(header.iter().map(String::from).collect());
    let width = rec.columns().len();
    let t_col = rec.index("t");
    let mut last_t = f64::NEG_INFINITY;
    let mut row = Vec::with_capacity(width);
    let mut dropped = false;
    while let Some(record) = records.next() {
        let last = records.peek().is_none();
        let parsed = record.map_err(|e| e.to_string()).and_then(|r| {
            let number = r.position().map_or(0, |p| p.line());
            parse_row(&r, width, t_col, last_t, &mut row).map_err(|e| format!("line {number}: {e}"))
        });
        match parsed {
            Ok(t) => {
                last_t = t.unwrap_or(last_t);
                rec.push(&row);
            }
            Err(_) if last && unterminated => {
                dropped = true;
                break;
            }
            Err(reason) => return Err(bad(reason)),
        }
    }
    if rec.is_empty() {
        return Err(bad(
            "a header but no rows: the run ended before its first logged step, so there is nothing to render".into(),
        ));
    }
    Ok((rec, dropped))
}

/// The I/O error inside a CSV error (the CSV writer's other errors are I/O too).
pub(crate) fn csv_io(e: csv::Error) -> std::io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(io) => io,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

/// The sidecar that documents the columns of the CSV log at `csv` (`log.csv` ->
/// `log.columns.json`).
pub fn columns_path(csv: &Path) -> PathBuf {
    csv.with_extension("columns.json")
}
