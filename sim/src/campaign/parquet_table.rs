//! The results table as one Parquet file (one row group, uncompressed; pandas, polars, DuckDB
//! and MATLAB read it): `run`, `case`, `seed` INT64; `controller`, `status` strings; `reason`
//! an optional string; axes DOUBLE (numbers), INT64 (integers) or strings (TOML literals);
//! metrics optional DOUBLE (null where a metric does not apply).

use std::path::Path;
use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use super::merge::Table;
use super::{CampaignError, write_atomic};

enum Column {
    Int(Vec<i64>),
    Text(Vec<Option<String>>),
    Float(Vec<Option<f64>>),
}

fn columns(t: &Table) -> Vec<(String, Column, bool)> {
    let rows = &t.rows;
    let mut c = vec![
        (
            "run".into(),
            Column::Int(rows.iter().map(|r| r.run as i64).collect()),
            false,
        ),
        (
            "case".into(),
            Column::Int(rows.iter().map(|r| r.case as i64).collect()),
            false,
        ),
        (
            "controller".into(),
            Column::Text(rows.iter().map(|r| Some(r.controller.clone())).collect()),
            false,
        ),
        (
            "seed".into(),
            Column::Int(rows.iter().map(|r| r.seed as i64).collect()),
            false,
        ),
        (
            "status".into(),
            Column::Text(rows.iter().map(|r| Some(r.status.clone())).collect()),
            false,
        ),
        (
            "reason".into(),
            Column::Text(rows.iter().map(|r| r.reason.clone()).collect()),
            true,
        ),
    ];
    for (i, a) in t.info.axes.iter().enumerate() {
        let ints: Option<Vec<i64>> = a
            .integer
            .then(|| rows.iter().map(|r| r.values.get(i)?.parse::<i64>().ok()).collect())
            .flatten();
        let col = match ints {
            Some(v) => Column::Int(v),
            None if a.numeric => Column::Float(rows.iter().map(|r| t.axis_value(r, i)).collect()),
            None => Column::Text(rows.iter().map(|r| r.values.get(i).cloned()).collect()),
        };
        let optional = !matches!(col, Column::Int(_));
        c.push((a.key.clone(), col, optional));
    }
    for (m, name) in t.info.metrics.iter().enumerate() {
        c.push((
            name.clone(),
            Column::Float(rows.iter().map(|r| r.metrics.get(m).copied().flatten()).collect()),
            true,
        ));
    }
    c
}

fn levels<T: Clone>(values: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
    let present = values.iter().flatten().cloned().collect();
    let defs = values.iter().map(|v| i16::from(v.is_some())).collect();
    (present, defs)
}

/// Writes the table to `path` (atomically).
pub fn write(t: &Table, path: &Path) -> Result<(), CampaignError> {
    let fail = |e: parquet::errors::ParquetError| CampaignError::Data {
        path: path.to_path_buf(),
        reason: format!("cannot write Parquet: {e}"),
    };
    let cols = columns(t);
    let fields = cols
        .iter()
        .map(|(name, col, optional)| {
            let (physical, logical) = match col {
                Column::Int(_) => (PhysicalType::INT64, None),
                Column::Text(_) => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
                Column::Float(_) => (PhysicalType::DOUBLE, None),
            };
            let repetition = if *optional {
                Repetition::OPTIONAL
            } else {
                Repetition::REQUIRED
            };
            Type::primitive_type_builder(name, physical)
                .with_repetition(repetition)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(fail)?;
    let schema = Arc::new(
        Type::group_type_builder("quadsim_campaign")
            .with_fields(fields)
            .build()
            .map_err(fail)?,
    );
    let props = Arc::new(WriterProperties::builder().build());
    let mut buf = Vec::new();
    let mut writer = SerializedFileWriter::new(&mut buf, schema, props).map_err(fail)?;
    let mut group = writer.next_row_group().map_err(fail)?;
    let mut cols = cols.into_iter();
    while let Some(mut cw) = group.next_column().map_err(fail)? {
        let Some((_, col, optional)) = cols.next() else { break };
        match col {
            Column::Int(v) => {
                cw.typed::<Int64Type>().write_batch(&v, None, None).map_err(fail)?;
            }
            Column::Float(v) => {
                let (present, defs) = levels(&v);
                cw.typed::<DoubleType>()
                    .write_batch(&present, Some(&defs), None)
                    .map_err(fail)?;
            }
            Column::Text(v) => {
                let (present, defs) = levels(&v);
                let bytes: Vec<ByteArray> = present.into_iter().map(|s| ByteArray::from(s.into_bytes())).collect();
                let defs = optional.then_some(&defs[..]);
                cw.typed::<ByteArrayType>()
                    .write_batch(&bytes, defs, None)
                    .map_err(fail)?;
            }
        }
        cw.close().map_err(fail)?;
    }
    group.close().map_err(fail)?;
    writer.close().map_err(fail)?;
    write_atomic(path, &buf)
}
