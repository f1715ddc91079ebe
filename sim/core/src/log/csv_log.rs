//! [`CsvLog`]: the run log written row by row, formatted on threads of its own.
//!
//! A full log of a paper scenario is 40,000 rows of 80 numbers, each written as the shortest
//! text that reads back to the same double: making that text costs several times the
//! simulation. The simulation hands chunks of rows to two formatter threads in turn, and a
//! writer thread writes their text in the order the chunks were sent, so the file is byte for
//! byte what one thread would write, while the simulation goes on and, once it has ended, both
//! cores finish the text.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::{ColumnInfo, base_name, columns_path, csv_io, describe};
use crate::error::SimError;

/// Rows per chunk handed to a formatter.
const CHUNK_ROWS: usize = 512;
/// Chunks waiting per formatter (bounds the memory a slow disk can hold up).
const CHUNKS_IN_FLIGHT: usize = 2;
/// Formatter threads.
const FORMATTERS: usize = 2;

/// What the log sends a formatter, and a formatter the writer: the chunks, and flush requests
/// in their place in the sequence.
enum Message<T> {
    /// Rows of the log's width one after the other (to a formatter), or their text (to the
    /// writer).
    Data(T),
    /// Write out everything before it, then answer with the first write error if any.
    Flush(SyncSender<std::io::Result<()>>),
}

/// A CSV log written row by row; see the module documentation. [`CsvLog::flush`] and
/// [`CsvLog::finish`] return once every row so far is in the file, with the first write error
/// if there was one; a write error also ends the next [`CsvLog::write_row`] after it is seen.
pub struct CsvLog {
    path: PathBuf,
    width: usize,
    chunk: Vec<f64>,
    /// The formatter the next message goes to.
    next: usize,
    /// One sender per formatter; empty once closed.
    formatters: Vec<SyncSender<Message<Vec<f64>>>>,
    threads: Vec<JoinHandle<()>>,
    writer: Option<JoinHandle<std::io::Result<()>>>,
    /// Set by the writer when a write failed.
    failed: Arc<AtomicBool>,
}

impl std::fmt::Debug for CsvLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvLog")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// The text of rows of `width` numbers: each value as the shortest text that reads back to the
/// same double (ryu), `NaN`, `inf` or `-inf` otherwise; comma-separated, one row per line.
/// Numbers never need CSV quoting, so no CSV writer scans each field.
fn format_rows(rows: &[f64], width: usize, buf: &mut ryu::Buffer) -> Vec<u8> {
    let mut text = Vec::with_capacity(rows.len() * 20);
    for row in rows.chunks(width.max(1)) {
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                text.push(b',');
            }
            let field: &[u8] = if v.to_bits() == 0 {
                // +0.0 and 1.0 are frequent (faults, references, rotor health): no formatting.
                b"0"
            } else if *v == 1.0 {
                b"1"
            } else if v.is_finite() {
                buf.format_finite(*v).as_bytes()
            } else if v.is_nan() {
                b"NaN"
            } else if *v > 0.0 {
                b"inf"
            } else {
                b"-inf"
            };
            text.extend_from_slice(field);
        }
        text.push(b'\n');
    }
    text
}

/// A formatter thread: rows in, text out, in order.
fn format_loop(rx: Receiver<Message<Vec<f64>>>, tx: SyncSender<Message<Vec<u8>>>, width: usize) {
    let mut buf = ryu::Buffer::new();
    for msg in rx {
        let out = match msg {
            Message::Data(rows) => Message::Data(format_rows(&rows, width, &mut buf)),
            Message::Flush(ack) => Message::Flush(ack),
        };
        if tx.send(out).is_err() {
            break;
        }
    }
}

/// The writer thread: takes the formatters' output in turn (the order the log sent it) until
/// the next one in turn has closed. After a failed write it keeps taking (and dropping) text so
/// that nothing waits on it, and answers every flush with the error.
fn write_loop(mut file: File, outputs: Vec<Receiver<Message<Vec<u8>>>>, failed: &AtomicBool) -> std::io::Result<()> {
    let mut error: Option<std::io::Error> = None;
    let copy = |e: &std::io::Error| std::io::Error::new(e.kind(), e.to_string());
    for k in 0.. {
        let Ok(msg) = outputs[k % outputs.len()].recv() else {
            break;
        };
        match msg {
            Message::Data(text) => {
                if error.is_none()
                    && let Err(e) = file.write_all(&text)
                {
                    failed.store(true, Ordering::Relaxed);
                    error = Some(e);
                }
            }
            Message::Flush(ack) => {
                let _ = ack.send(error.as_ref().map_or(Ok(()), |e| Err(copy(e))));
            }
        }
    }
    error.map_or(Ok(()), Err)
}

impl CsvLog {
    /// Creates the file (its folder must exist) and writes the header, and the column sidecar
    /// ([`columns_path`]) beside it.
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, SimError> {
        let err = |source| SimError::Output {
            path: path.to_path_buf(),
            source,
        };
        // A file or symlink already at `path` is replaced, never written through. The header is
        // quoted where a name needs it (a controller's telemetry names are free text).
        let mut file: File = crate::files::create_fresh(path)?;
        let header: Vec<&str> = columns.iter().map(|c| base_name(c)).collect();
        let mut head = csv::Writer::from_writer(Vec::new());
        head.write_record(&header).map_err(|e| err(csv_io(e)))?;
        let head = head
            .into_inner()
            .map_err(|e| err(std::io::Error::other(e.to_string())))?;
        file.write_all(&head).map_err(err)?;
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
        let mut formatters = Vec::new();
        let mut threads = Vec::new();
        let mut outputs = Vec::new();
        for i in 0..FORMATTERS {
            let (tx, rx) = sync_channel(CHUNKS_IN_FLIGHT);
            let (out_tx, out_rx) = sync_channel(CHUNKS_IN_FLIGHT);
            let t = std::thread::Builder::new()
                .name(format!("csv-format-{i}"))
                .spawn(move || format_loop(rx, out_tx, width))
                .map_err(err)?;
            formatters.push(tx);
            threads.push(t);
            outputs.push(out_rx);
        }
        let failed = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&failed);
        let writer = std::thread::Builder::new()
            .name("csv-write".into())
            .spawn(move || write_loop(file, outputs, &flag))
            .map_err(err)?;
        Ok(Self {
            path: path.to_path_buf(),
            width,
            chunk: Vec::with_capacity(CHUNK_ROWS * width),
            next: 0,
            formatters,
            threads,
            writer: Some(writer),
            failed,
        })
    }

    fn error(&self, source: std::io::Error) -> SimError {
        SimError::Output {
            path: self.path.clone(),
            source,
        }
    }

    /// Closes the formatters and waits for every thread; the writer's result.
    fn close(&mut self) -> std::io::Result<()> {
        self.formatters.clear();
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(std::io::Error::other("the log's writer thread panicked")),
            None => Err(std::io::Error::other("the log is closed")),
        }
    }

    /// Sends `msg` to the formatter in turn; the error of a log whose threads have stopped.
    fn send(&mut self, msg: Message<Vec<f64>>) -> Result<(), SimError> {
        let sent = match self.formatters.get(self.next) {
            Some(tx) => tx.send(msg).is_ok(),
            None => false,
        };
        self.next = (self.next + 1) % FORMATTERS;
        if sent {
            Ok(())
        } else {
            let e = self
                .close()
                .err()
                .unwrap_or_else(|| std::io::Error::other("the log is closed"));
            Err(self.error(e))
        }
    }

    fn send_chunk(&mut self) -> Result<(), SimError> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let rows = std::mem::replace(&mut self.chunk, Vec::with_capacity(CHUNK_ROWS * self.width));
        self.send(Message::Data(rows))
    }

    /// Appends one row of the log's width.
    pub fn write_row(&mut self, row: &[f64]) -> Result<(), SimError> {
        if row.len() != self.width {
            return Err(self.error(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("a row of {} values in a log of {} columns", row.len(), self.width),
            )));
        }
        self.chunk.extend_from_slice(row);
        if self.chunk.len() >= CHUNK_ROWS * self.width {
            if self.failed.load(Ordering::Relaxed) {
                return self.flush();
            }
            self.send_chunk()?;
        }
        Ok(())
    }

    /// Writes every row so far into the file.
    pub fn flush(&mut self) -> Result<(), SimError> {
        self.send_chunk()?;
        let (ack, done) = sync_channel(1);
        self.send(Message::Flush(ack))?;
        match done.recv() {
            Ok(r) => r.map_err(|e| self.error(e)),
            Err(_) => {
                let e = self
                    .close()
                    .err()
                    .unwrap_or_else(|| std::io::Error::other("the log is closed"));
                Err(self.error(e))
            }
        }
    }

    /// Writes every row and closes the file.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.send_chunk()?;
        self.close().map_err(|e| self.error(e))
    }
}

impl Drop for CsvLog {
    /// Writes what is left and waits for the threads (errors are for `finish`).
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = self.send_chunk();
            let _ = self.close();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("quadsim-csvlog-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir.join("log.csv")
    }

    /// The threads write the chunks in the order they were sent: the file is the rows, in
    /// order, over many chunks, with flushes between them, and after `finish` and after a drop.
    #[test]
    fn rows_arrive_in_order_across_chunks_and_flushes() {
        let columns: Vec<String> = ["t", "x", "y"].iter().map(|s| s.to_string()).collect();
        let n = 5 * CHUNK_ROWS + 17;
        // As the log formats them: 0 and 1 bare, other numbers by ryu (2 is "2.0").
        let num = |v: f64| match v {
            0.0 => "0".to_string(),
            1.0 => "1".to_string(),
            _ => ryu::Buffer::new().format(v).to_string(),
        };
        let expected: String = std::iter::once("t,x,y\n".to_string())
            .chain((0..n).map(|i| {
                let third = if i % 3 == 0 { "NaN" } else { "0" };
                format!("{},{},{third}\n", num(i as f64), num(i as f64 * 0.5))
            }))
            .collect();
        for ending in ["finish", "drop"] {
            let path = temp(ending);
            let mut log = CsvLog::create(&path, &columns).expect("log");
            for i in 0..n {
                let third = if i % 3 == 0 { f64::NAN } else { 0.0 };
                log.write_row(&[i as f64, i as f64 * 0.5, third]).expect("row");
                if i == 700 || i == 701 {
                    log.flush().expect("flush");
                    let text = std::fs::read_to_string(&path).expect("read");
                    assert_eq!(text.lines().count(), i + 2, "flushed rows are in the file");
                }
            }
            match ending {
                "finish" => log.finish().expect("finish"),
                _ => drop(log),
            }
            assert_eq!(std::fs::read_to_string(&path).expect("read"), expected, "{ending}");
        }
    }

    #[test]
    fn a_row_of_the_wrong_width_is_an_error() {
        let columns: Vec<String> = ["t", "x"].iter().map(|s| s.to_string()).collect();
        let mut log = CsvLog::create(&temp("width"), &columns).expect("log");
        let err = log.write_row(&[1.0]).expect_err("short row");
        assert!(
            err.to_string().contains("a row of 1 values in a log of 2 columns"),
            "{err}"
        );
    }

    /// A write error (here: /dev/full) reaches `flush` and then every later call, as an error
    /// naming the file.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_write_error_reaches_the_caller() {
        let file = std::fs::OpenOptions::new().write(true).open("/dev/full");
        let Ok(file) = file else { return };
        let (tx, rx) = sync_channel(1);
        let (out_tx, out_rx) = sync_channel(1);
        let failed = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&failed);
        let t = std::thread::spawn(move || format_loop(rx, out_tx, 1));
        let w = std::thread::spawn(move || write_loop(file, vec![out_rx], &flag));
        let mut log = CsvLog {
            path: PathBuf::from("/dev/full"),
            width: 1,
            chunk: Vec::new(),
            next: 0,
            formatters: vec![tx.clone(), tx],
            threads: vec![t],
            writer: Some(w),
            failed,
        };
        for i in 0..CHUNK_ROWS {
            log.write_row(&[i as f64]).expect("buffered");
        }
        let err = log.flush().expect_err("disk full");
        assert!(err.to_string().contains("/dev/full"), "{err}");
        assert!(log.failed.load(Ordering::Relaxed));
    }
}
