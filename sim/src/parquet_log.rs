//! `log.parquet` (`log.format = "parquet"`): the run log as one columnar table for analysis
//! (pandas, polars, DuckDB, Arrow, MATLAB): one required DOUBLE column per CSV column, with the
//! CSV's names, the exact values, zstd-compressed pages, a row group every
//! [`ROW_GROUP_ROWS`] rows; the units and meanings in the file's key-value metadata
//! (`quadsim.columns`, JSON as in `log.columns.json`).
//!
//! Rows are written a row group at a time on the simulation's thread; a run that ends (in any
//! status, an error included) closes the file with its footer. A killed run leaves a file
//! without a footer, which Parquet readers refuse: its CSV or MCAP twin keeps the rows.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Compression, Repetition, Type as PhysicalType, ZstdLevel};
use parquet::data_type::DoubleType;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use crate::error::SimError;
use crate::log::{base_name, describe};
use crate::runner::RowSink;

/// Rows per row group.
pub const ROW_GROUP_ROWS: usize = 1 << 16;
/// The key of the columns' documentation in the file's metadata.
pub const COLUMNS_KEY: &str = "quadsim.columns";

/// A Parquet log being written; see the module documentation.
pub struct ParquetLog {
    path: PathBuf,
    file: Option<File>,
    writer: Option<SerializedFileWriter<File>>,
    width: usize,
    /// Buffered rows, column-major: `columns[j]` holds column `j`'s values.
    columns: Vec<Vec<f64>>,
}

impl std::fmt::Debug for ParquetLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetLog")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

fn fail(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(format!("cannot write Parquet: {e}")),
    }
}

impl ParquetLog {
    /// Creates `path` (a fresh file, never through a planted symlink); the schema is written
    /// once the columns are known.
    pub fn create(path: &Path) -> Result<ParquetLog, SimError> {
        let file = crate::output::create_fresh(path)?;
        Ok(ParquetLog {
            path: path.to_path_buf(),
            file: Some(file),
            writer: None,
            width: 0,
            columns: Vec::new(),
        })
    }

    fn flush_group(&mut self) -> Result<(), SimError> {
        let path = self.path.clone();
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        if self.columns.first().is_none_or(Vec::is_empty) {
            return Ok(());
        }
        let mut group = writer.next_row_group().map_err(|e| fail(&path, e))?;
        for values in &mut self.columns {
            let mut cw = group
                .next_column()
                .map_err(|e| fail(&path, e))?
                .ok_or_else(|| fail(&path, "fewer columns in the schema than in the row"))?;
            cw.typed::<DoubleType>()
                .write_batch(values, None, None)
                .map_err(|e| fail(&path, e))?;
            cw.close().map_err(|e| fail(&path, e))?;
            values.clear();
        }
        group.close().map_err(|e| fail(&path, e))?;
        Ok(())
    }

    fn close(&mut self) -> Result<(), SimError> {
        self.flush_group()?;
        if let Some(w) = self.writer.take() {
            w.close().map_err(|e| fail(&self.path, e))?;
        }
        Ok(())
    }
}

impl RowSink for ParquetLog {
    fn columns(&mut self, columns: &[String]) -> Result<(), SimError> {
        let path = self.path.clone();
        let fields = columns
            .iter()
            .map(|c| {
                Type::primitive_type_builder(base_name(c), PhysicalType::DOUBLE)
                    .with_repetition(Repetition::REQUIRED)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| fail(&path, e))?;
        let schema = Arc::new(
            Type::group_type_builder("quadsim_log")
                .with_fields(fields)
                .build()
                .map_err(|e| fail(&path, e))?,
        );
        let docs: Vec<_> = columns.iter().map(|c| describe(c)).collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(ZstdLevel::try_new(1).map_err(|e| fail(&path, e))?))
            .set_created_by(format!("quadsim {}", env!("CARGO_PKG_VERSION")))
            .set_key_value_metadata(Some(vec![KeyValue::new(
                COLUMNS_KEY.to_string(),
                serde_json::to_string(&docs).unwrap_or_default(),
            )]))
            .build();
        let file = self.file.take().ok_or_else(|| fail(&path, "columns given twice"))?;
        self.writer = Some(SerializedFileWriter::new(file, schema, Arc::new(props)).map_err(|e| fail(&path, e))?);
        self.width = columns.len();
        self.columns = vec![Vec::with_capacity(ROW_GROUP_ROWS); columns.len()];
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        for (col, v) in self.columns.iter_mut().zip(row) {
            col.push(*v);
        }
        if self.columns.first().is_some_and(|c| c.len() >= ROW_GROUP_ROWS) {
            self.flush_group()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), SimError> {
        self.close()
    }
}

impl Drop for ParquetLog {
    fn drop(&mut self) {
        // A run that ended in an error still leaves a readable file of its rows so far.
        let _ = self.close();
    }
}
