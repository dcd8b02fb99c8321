//! The results of a sweep: `results.csv`, `results.parquet` and `shard.toml`, read back
//! for merging shards.
//!
//! `results.csv` has the columns `index`, one per swept key, one per metric, `status`,
//! `message`; floats in the shortest form that reads back exactly (`NaN`, `inf`). The
//! Parquet file holds the same table: `index` UInt64, the swept keys and metrics
//! Float64, `status` and `message` Utf8.

use crate::SweepError;
use crate::engine::{CaseRow, Status};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The column layout of a sweep's results.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    /// The swept keys.
    pub params: Vec<String>,
    /// The metric names.
    pub metrics: Vec<String>,
}

impl Layout {
    /// The header: `index`, the keys, the metrics, `status`, `message`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["index".to_string()];
        h.extend(self.params.iter().cloned());
        h.extend(self.metrics.iter().cloned());
        h.push("status".into());
        h.push("message".into());
        h
    }
}

/// What `shard.toml` says about the results in its folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The sweep file, as given.
    pub sweep: String,
    /// FNV-1a 64 of the sweep file's text (shards of different sweeps do not merge).
    pub fingerprint: String,
    /// Cases in the whole sweep.
    pub cases: u64,
    /// `[I, N]`: the cases with `index % N == I` (`[0, 1]`: all).
    pub shard: [u64; 2],
    /// Rows in this folder's results.
    pub rows: u64,
    /// Whether every case of the shard ran (false after Ctrl-C/SIGTERM).
    pub complete: bool,
    /// The columns.
    pub layout: Layout,
}

/// FNV-1a 64 of `text`, in hex.
pub fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `rows` (in case order) as `results.csv`.
pub fn write_csv(path: &Path, layout: &Layout, rows: &[CaseRow]) -> Result<(), SweepError> {
    let f = File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = csv::Writer::from_writer(BufWriter::new(f));
    w.write_record(layout.header()).map_err(|e| io_err(path, e))?;
    let mut rec: Vec<String> = Vec::new();
    for r in rows {
        rec.clear();
        rec.push(r.index.to_string());
        rec.extend(r.values.iter().chain(&r.metrics).map(|v| format!("{v}")));
        rec.push(r.status.name().into());
        rec.push(r.message.clone());
        w.write_record(&rec).map_err(|e| io_err(path, e))?;
    }
    w.into_inner()
        .map_err(|e| io_err(path, e.error()))?
        .into_inner()
        .map_err(|e| io_err(path, e.error()))?
        .sync_all()
        .map_err(|e| io_err(path, e))?;
    Ok(())
}

/// Reads a `results.csv` written by [`write_csv`] with this layout.
pub fn read_csv(path: &Path, layout: &Layout) -> Result<Vec<CaseRow>, SweepError> {
    let mut r = csv::Reader::from_path(path).map_err(|e| io_err(path, e))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| io_err(path, e))?
        .iter()
        .map(str::to_string)
        .collect();
    if header != layout.header() {
        return Err(io_err(
            path,
            format!(
                "columns {header:?} differ from shard.toml's {:?}",
                layout.header()
            ),
        ));
    }
    let (np, nm) = (layout.params.len(), layout.metrics.len());
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| io_err(path, e))?;
        let at = |what: &str| io_err(path, format!("row {}: {what}", line + 1));
        let f = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| at(&format!("{s:?} is not a number")))
        };
        let index = rec[0].parse::<u64>().map_err(|_| at("bad index"))?;
        let values = (1..=np).map(|k| f(&rec[k])).collect::<Result<_, _>>()?;
        let metrics = (np + 1..=np + nm).map(|k| f(&rec[k])).collect::<Result<_, _>>()?;
        let status = Status::from_name(&rec[np + nm + 1]).ok_or_else(|| at("unknown status"))?;
        rows.push(CaseRow {
            index,
            values,
            metrics,
            status,
            message: rec[np + nm + 2].to_string(),
        });
    }
    Ok(rows)
}

fn schema(layout: &Layout) -> Schema {
    let mut fields = vec![Field::new("index", DataType::UInt64, false)];
    for name in layout.params.iter().chain(&layout.metrics) {
        fields.push(Field::new(name, DataType::Float64, false));
    }
    fields.push(Field::new("status", DataType::Utf8, false));
    fields.push(Field::new("message", DataType::Utf8, false));
    Schema::new(fields)
}

/// Writes `rows` as `results.parquet` (one row group, uncompressed).
pub fn write_parquet(path: &Path, layout: &Layout, rows: &[CaseRow]) -> Result<(), SweepError> {
    let schema = Arc::new(schema(layout));
    let mut cols: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from_iter_values(
        rows.iter().map(|r| r.index),
    ))];
    for k in 0..layout.params.len() {
        cols.push(Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|r| r.values[k]),
        )));
    }
    for k in 0..layout.metrics.len() {
        cols.push(Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|r| r.metrics[k]),
        )));
    }
    cols.push(Arc::new(StringArray::from_iter_values(
        rows.iter().map(|r| r.status.name()),
    )));
    cols.push(Arc::new(StringArray::from_iter_values(
        rows.iter().map(|r| r.message.as_str()),
    )));
    let batch = RecordBatch::try_new(Arc::clone(&schema), cols).map_err(|e| io_err(path, e))?;
    let f = File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = ArrowWriter::try_new(f, schema, None).map_err(|e| io_err(path, e))?;
    w.write(&batch).map_err(|e| io_err(path, e))?;
    w.close().map_err(|e| io_err(path, e))?;
    Ok(())
}

/// Reads a `results.parquet` back into rows (for checking and merging).
pub fn read_parquet(path: &Path, layout: &Layout) -> Result<Vec<CaseRow>, SweepError> {
    use arrow_array::Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let f = File::open(path).map_err(|e| io_err(path, e))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(|e| io_err(path, e))?
        .build()
        .map_err(|e| io_err(path, e))?;
    let (np, nm) = (layout.params.len(), layout.metrics.len());
    let mut rows = Vec::new();
    for batch in reader {
        let b = batch.map_err(|e| io_err(path, e))?;
        if b.schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect::<Vec<_>>()
            != layout.header()
        {
            return Err(io_err(path, "columns differ from the layout"));
        }
        let col = |k: usize| b.column(k).as_any();
        let bad = || io_err(path, "unexpected column type");
        let index = col(0).downcast_ref::<UInt64Array>().ok_or_else(bad)?;
        let floats: Vec<&Float64Array> = (1..=np + nm)
            .map(|k| col(k).downcast_ref::<Float64Array>().ok_or_else(bad))
            .collect::<Result<_, _>>()?;
        let status = col(np + nm + 1).downcast_ref::<StringArray>().ok_or_else(bad)?;
        let message = col(np + nm + 2).downcast_ref::<StringArray>().ok_or_else(bad)?;
        for i in 0..b.num_rows() {
            rows.push(CaseRow {
                index: index.value(i),
                values: floats[..np].iter().map(|c| c.value(i)).collect(),
                metrics: floats[np..].iter().map(|c| c.value(i)).collect(),
                status: Status::from_name(status.value(i)).ok_or_else(|| io_err(path, "unknown status"))?,
                message: message.value(i).to_string(),
            });
        }
        let _ = index.len();
    }
    Ok(rows)
}

/// Writes `shard.toml`.
pub fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), SweepError> {
    let p = dir.join("shard.toml");
    let text = toml::to_string(m).map_err(|e| io_err(&p, e))?;
    std::fs::write(&p, text).map_err(|e| io_err(&p, e))
}

/// Reads `DIR/shard.toml`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, SweepError> {
    let p = dir.join("shard.toml");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| io_err(&p, format!("cannot read: {e} (not a sweep output folder?)")))?;
    toml::from_str(&text).map_err(|e| io_err(&p, e.to_string().trim_end()))
}

/// The shards in `dirs`, checked to be complete shards of one sweep that together hold
/// every case exactly once; returns their manifest (of the first) and all rows in case
/// order.
pub fn merge(dirs: &[PathBuf]) -> Result<(Manifest, Vec<CaseRow>), SweepError> {
    let merr = |m: String| SweepError::Merge(m);
    let first = dirs.first().ok_or_else(|| merr("no folders to merge".into()))?;
    let m0 = read_manifest(first)?;
    let mut rows = Vec::new();
    for d in dirs {
        let m = read_manifest(d)?;
        if m.fingerprint != m0.fingerprint || m.cases != m0.cases || m.layout != m0.layout {
            return Err(merr(format!(
                "{} is a shard of another sweep ({} fingerprint {}, {} cases) than {} ({} fingerprint {}, {} cases)",
                d.display(),
                m.sweep,
                m.fingerprint,
                m.cases,
                first.display(),
                m0.sweep,
                m0.fingerprint,
                m0.cases
            )));
        }
        if !m.complete {
            return Err(merr(format!(
                "{}: shard {}/{} is incomplete ({} rows; it was interrupted): run it again",
                d.display(),
                m.shard[0],
                m.shard[1],
                m.rows
            )));
        }
        let r = read_csv(&d.join("results.csv"), &m.layout)?;
        if r.len() as u64 != m.rows {
            return Err(merr(format!(
                "{}: results.csv has {} rows, shard.toml says {}",
                d.display(),
                r.len(),
                m.rows
            )));
        }
        rows.extend(r);
    }
    rows.sort_by_key(|r| r.index);
    for (k, w) in rows.windows(2).enumerate() {
        if w[0].index == w[1].index {
            return Err(merr(format!(
                "case {} is in two of the folders (row {k})",
                w[0].index
            )));
        }
    }
    let n = rows.len() as u64;
    if n != m0.cases || rows.last().is_some_and(|r| r.index + 1 != n) {
        let have: std::collections::HashSet<u64> = rows.iter().map(|r| r.index).collect();
        let missing: Vec<String> = (0..m0.cases)
            .filter(|i| !have.contains(i))
            .take(5)
            .map(|i| i.to_string())
            .collect();
        return Err(merr(format!(
            "the folders hold {n} of the sweep's {} cases (missing e.g. case {}): merge every shard",
            m0.cases,
            missing.join(", ")
        )));
    }
    Ok((m0, rows))
}
