//! Run logs: an in-memory table of every logged row, and a CSV file written as the run goes,
//! so that a run that fails midway leaves a readable log up to that point.
//!
//! Inside the program, column names carry their unit in brackets: `x[m]`, `p[rad/s]`, `U2[N m]`;
//! look columns up with or without the unit ([`Recording::index`]). The CSV header has the plain
//! names (`x`, `p`, `U2`: letters, digits and `_`, which numpy's `genfromtxt(names=True)`,
//! pandas and MATLAB keep as they are), and `<log>.columns.json` beside it gives each column's
//! unit and meaning.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::error::SimError;

mod columns;
pub mod obstacle_columns;

pub use columns::{ColumnInfo, base_name, describe};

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
fn csv_io(e: csv::Error) -> std::io::Error {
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

/// Rows per chunk handed to the writer thread.
const CHUNK_ROWS: usize = 512;
/// Chunks in flight between the simulation and the writer thread.
const CHUNKS_IN_FLIGHT: usize = 4;

/// What the simulation sends the writer thread.
enum Message {
    /// Rows of the log's width, one after the other.
    Rows(Vec<f64>),
    /// Write out everything so far, then answer.
    Flush(std::sync::mpsc::SyncSender<std::io::Result<()>>),
}

/// A CSV log written row by row. The rows are formatted and written by a thread of the log's
/// own, so that the simulation goes on while the text is made (a full log of a paper scenario
/// is 3 million numbers); the file is byte for byte what a writer on the simulation's thread
/// would write. [`CsvLog::flush`] (and [`CsvLog::finish`]) return once every row is in the file,
/// with the first write error if there was one.
pub struct CsvLog {
    path: PathBuf,
    width: usize,
    chunk: Vec<f64>,
    tx: Option<std::sync::mpsc::SyncSender<Message>>,
    writer: Option<std::thread::JoinHandle<std::io::Result<()>>>,
}

impl std::fmt::Debug for CsvLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvLog")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// Formats rows of `width` numbers into the file.
struct RowWriter {
    file: File,
    text: Vec<u8>,
    buf: ryu::Buffer,
}

impl RowWriter {
    /// Each value as the shortest text that reads back to the same double (ryu), `NaN`, `inf`
    /// or `-inf` otherwise; comma-separated, one row per line. Numbers never need CSV quoting,
    /// so the text is made here without a CSV writer's per-field scan.
    fn rows(&mut self, rows: &[f64], width: usize) -> std::io::Result<()> {
        self.text.clear();
        for row in rows.chunks(width.max(1)) {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    self.text.push(b',');
                }
                let field: &[u8] = if v.to_bits() == 0 {
                    // +0.0 and 1.0 are frequent (faults, references, rotor health): no formatting.
                    b"0"
                } else if *v == 1.0 {
                    b"1"
                } else if v.is_finite() {
                    self.buf.format_finite(*v).as_bytes()
                } else if v.is_nan() {
                    b"NaN"
                } else if *v > 0.0 {
                    b"inf"
                } else {
                    b"-inf"
                };
                self.text.extend_from_slice(field);
            }
            self.text.push(b'\n');
        }
        std::io::Write::write_all(&mut self.file, &self.text)
    }

    /// Serves the log's messages until the sender is dropped or a write fails.
    fn serve(mut self, rx: std::sync::mpsc::Receiver<Message>, width: usize) -> std::io::Result<()> {
        let mut failed: Option<std::io::Error> = None;
        for msg in rx {
            match msg {
                Message::Rows(rows) if failed.is_none() => {
                    if let Err(e) = self.rows(&rows, width) {
                        failed = Some(e);
                    }
                }
                Message::Rows(_) => {}
                Message::Flush(ack) => {
                    let r = match &failed {
                        Some(e) => Err(std::io::Error::new(e.kind(), e.to_string())),
                        None => Ok(()),
                    };
                    let _ = ack.send(r);
                }
            }
        }
        failed.map_or(Ok(()), Err)
    }
}

impl CsvLog {
    /// Creates the file (its folder must exist) and writes the header, and the column sidecar
    /// ([`columns_path`]) beside it.
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, SimError> {
        let err = |source| SimError::Output {
            path: path.to_path_buf(),
            source,
        };
        // One write call per chunk of rows (a log is tens of MB). A file or symlink already at
        // `path` is replaced, never written through. The header is quoted where a name needs it (a controller's telemetry names are
        // free text); the rows are numbers, which never do (no scan of each field).
        let mut file: File = crate::files::create_fresh(path)?;
        let header: Vec<&str> = columns.iter().map(|c| base_name(c)).collect();
        let mut head = csv::Writer::from_writer(Vec::new());
        head.write_record(&header).map_err(|e| err(csv_io(e)))?;
        let head = head
            .into_inner()
            .map_err(|e| err(std::io::Error::other(e.to_string())))?;
        std::io::Write::write_all(&mut file, &head).map_err(err)?;
        let described: Vec<ColumnInfo> = columns.iter().map(|c| describe(c)).collect();
        crate::files::write_json(
            &columns_path(path),
            &serde_json::json!({
                "log": path.file_name().map(|n| n.to_string_lossy().into_owned()),
                "quadsim_version": env!("CARGO_PKG_VERSION"),
                "columns": described,
            }),
        )?;
        let width = columns.len();
        let (tx, rx) = std::sync::mpsc::sync_channel(CHUNKS_IN_FLIGHT);
        let writer = RowWriter {
            file,
            text: Vec::with_capacity(CHUNK_ROWS * width * 20),
            buf: ryu::Buffer::new(),
        };
        let handle = std::thread::Builder::new()
            .name("csv-log".into())
            .spawn(move || writer.serve(rx, width))
            .map_err(err)?;
        Ok(Self {
            path: path.to_path_buf(),
            width,
            chunk: Vec::with_capacity(CHUNK_ROWS * width),
            tx: Some(tx),
            writer: Some(handle),
        })
    }

    fn error(&self, source: std::io::Error) -> SimError {
        SimError::Output {
            path: self.path.clone(),
            source,
        }
    }

    /// The writer thread's error, once it has stopped (its channel closed).
    fn stopped(&mut self) -> SimError {
        self.tx = None;
        let e = match self.writer.take().map(|h| h.join()) {
            Some(Ok(Err(e))) => e,
            Some(Err(_)) => std::io::Error::other("the log's writer thread panicked"),
            _ => std::io::Error::other("the log is closed"),
        };
        self.error(e)
    }

    fn send_chunk(&mut self) -> Result<(), SimError> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let rows = std::mem::replace(&mut self.chunk, Vec::with_capacity(CHUNK_ROWS * self.width));
        match &self.tx {
            Some(tx) if tx.send(Message::Rows(rows)).is_ok() => Ok(()),
            _ => Err(self.stopped()),
        }
    }

    /// Appends one row of the log's width (as [`RowWriter::rows`] formats it).
    pub fn write_row(&mut self, row: &[f64]) -> Result<(), SimError> {
        if row.len() != self.width {
            return Err(self.error(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("a row of {} values in a log of {} columns", row.len(), self.width),
            )));
        }
        self.chunk.extend_from_slice(row);
        if self.chunk.len() >= CHUNK_ROWS * self.width {
            self.send_chunk()?;
        }
        Ok(())
    }

    /// Writes every row so far into the file and flushes it.
    pub fn flush(&mut self) -> Result<(), SimError> {
        self.send_chunk()?;
        let (ack, done) = std::sync::mpsc::sync_channel(1);
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(Message::Flush(ack)).is_ok());
        match done.recv() {
            Ok(r) if sent => r.map_err(|e| self.error(e)),
            _ => Err(self.stopped()),
        }
    }

    /// Writes every row, flushes and closes the file.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.send_chunk()?;
        self.tx = None;
        match self.writer.take().map(|h| h.join()) {
            Some(Ok(r)) => r.map_err(|e| self.error(e)),
            Some(Err(_)) => Err(self.error(std::io::Error::other("the log's writer thread panicked"))),
            None => Ok(()),
        }
    }
}

impl Drop for CsvLog {
    /// Writes what is left and waits for the writer thread (errors are for `finish`).
    fn drop(&mut self) {
        let _ = self.send_chunk();
        self.tx = None;
        if let Some(h) = self.writer.take() {
            let _ = h.join();
        }
    }
}
