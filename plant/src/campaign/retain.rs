//! A campaign's retained channels (`[retain]`): a few real columns of `telemetry.csv` kept at a
//! lower rate for every (run, arm), whether or not the run's telemetry is written.
//!
//! Each finished run keeps its rows next to its `row.json` in `retained.bin` ([`RUN_FILE`]:
//! a header naming the columns, then the rows as little-endian f64), written before the
//! marker so that `--resume` finds them with it; once the campaign (or a shard) is complete
//! they are assembled in (run, arm index, time) order into `OUT/retained.parquet`
//! ([`PARQUET_FILE`]): `run` (int64), `arm` (string), `time_s` (double), then each channel
//! (double), in row groups of [`ROW_GROUP_ROWS`] rows whatever the runs' lengths, so that the
//! bytes depend on the rows alone (a merge of shards writes the unsharded campaign's file).

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::column::reader::ColumnReader;
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use serde::Deserialize;
use toml::{Spanned, Value};

use super::CampaignError;
use crate::bench::telemetry_log::{COLUMNS, FLOAT_COLUMNS, Retention};

/// The assembled file of a campaign (or shard) directory.
pub const PARQUET_FILE: &str = "retained.parquet";
/// A finished run's retained rows, in its run directory.
pub const RUN_FILE: &str = "retained.bin";
/// First line of [`RUN_FILE`].
const RUN_FILE_FORMAT: &str = "plant-retained-1";
/// Rows per row group of [`PARQUET_FILE`] (the last one holds the rest).
pub const ROW_GROUP_ROWS: usize = 1 << 16;
/// The key columns of [`PARQUET_FILE`], before the channels.
pub const KEY_COLUMNS: [&str; 3] = ["run", "arm", "time_s"];

/// `[retain]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRetain {
    columns: Spanned<Vec<Spanned<String>>>,
    rate_hz: Spanned<Value>,
    #[serde(default)]
    window_s: Option<Spanned<Value>>,
}

/// A campaign's validated `[retain]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Retain {
    /// Telemetry column names of the channels, in file order.
    pub columns: Vec<String>,
    /// Their indexes in the telemetry's columns.
    pub indexes: Vec<usize>,
    /// Rows kept per second of sim time, Hz: the minor-cycle rate over `every_rows`.
    pub rate_hz: f64,
    /// One row kept every this many minor cycles.
    pub every_rows: u32,
    /// Sim time `[t0, t1]`, s, outside which nothing is kept (none: the whole run).
    pub window_s: Option<[f64; 2]>,
}

/// The real columns a retention may keep (not `t_s`: it is the file's `time_s`).
fn allowed_columns() -> impl Iterator<Item = &'static str> {
    COLUMNS
        .iter()
        .zip(FLOAT_COLUMNS)
        .skip(1)
        .filter(|(_, real)| **real)
        .map(|(name, _)| *name)
}

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl Retain {
    /// Validates `raw` for a scenario of minor cycle `minor_cycle_s`; `at` makes the error of
    /// a span of the campaign file.
    pub(super) fn parse(
        raw: &RawRetain,
        minor_cycle_s: f64,
        at: &dyn Fn(Range<usize>, String) -> CampaignError,
    ) -> Result<Self, CampaignError> {
        let allowed = || allowed_columns().collect::<Vec<_>>().join(", ");
        if raw.columns.get_ref().is_empty() {
            return Err(at(
                raw.columns.span(),
                format!(
                    "retain.columns = []: name at least one telemetry column; allowed: {}",
                    allowed()
                ),
            ));
        }
        let mut columns: Vec<String> = Vec::new();
        let mut indexes = Vec::new();
        for name in raw.columns.get_ref() {
            let text = name.get_ref();
            let index = COLUMNS.iter().position(|c| c == text);
            match index {
                Some(i) if i > 0 && FLOAT_COLUMNS.get(i) == Some(&true) => {}
                _ => {
                    return Err(at(
                        name.span(),
                        format!(
                            "retain.columns: {text:?} is not a real column of telemetry.csv \
                             (time is always kept, as time_s); allowed: {}",
                            allowed()
                        ),
                    ));
                }
            }
            if columns.contains(text) {
                return Err(at(name.span(), format!("retain.columns: {text:?} twice")));
            }
            columns.push(text.clone());
            indexes.extend(index);
        }
        let cycle_hz = 1.0 / minor_cycle_s;
        let rate = number(raw.rate_hz.get_ref()).filter(|r| r.is_finite());
        let rate_at = |m: String| {
            at(
                raw.rate_hz.span(),
                format!("retain.rate_hz = {}: {m}", raw.rate_hz.get_ref()),
            )
        };
        let rate =
            rate.ok_or_else(|| rate_at(format!("expected a number, allowed (0, {cycle_hz}] Hz")))?;
        if !(rate > 0.0 && rate <= cycle_hz) {
            return Err(rate_at(format!(
                "out of range, allowed (0, {cycle_hz}] Hz (at most the minor-cycle rate)"
            )));
        }
        let k = cycle_hz / rate;
        let every = k.round();
        if (every - k).abs() > 1e-9 * k || every > f64::from(u32::MAX) {
            let (lo, hi) = (k.floor().max(1.0), k.ceil());
            return Err(rate_at(format!(
                "the {cycle_hz} Hz minor cycle gives {cycle_hz}/k Hz only (a row every k-th \
                 cycle); nearest allowed: {} or {} Hz",
                cycle_hz / hi,
                cycle_hz / lo
            )));
        }
        let window_s = match &raw.window_s {
            None => None,
            Some(w) => {
                let pair = match w.get_ref() {
                    Value::Array(a) if a.len() == 2 => number(&a[0]).zip(number(&a[1])),
                    _ => None,
                };
                match pair {
                    Some((t0, t1)) if t0.is_finite() && t1.is_finite() && 0.0 <= t0 && t0 < t1 => {
                        Some([t0, t1])
                    }
                    _ => {
                        return Err(at(
                            w.span(),
                            format!(
                                "retain.window_s = {}: expected [T0, T1] s of sim time with \
                                 0 <= T0 < T1",
                                w.get_ref()
                            ),
                        ));
                    }
                }
            }
        };
        Ok(Self {
            columns,
            indexes,
            rate_hz: cycle_hz / every,
            every_rows: every as u32,
            window_s,
        })
    }

    /// A fresh [`Retention`] of these channels for one run (its rows land in `kept`).
    pub fn retention(&self) -> Retention {
        Retention {
            columns: self.indexes.clone(),
            every_rows: self.every_rows,
            window_s: self.window_s,
            kept: Arc::default(),
        }
    }
}

/// The header line of [`RUN_FILE`] for these channels.
fn run_file_header(columns: &[String]) -> String {
    format!("{RUN_FILE_FORMAT}\ntime_s,{}\n", columns.join(","))
}

/// Writes a run's retained rows (`t_s` then each channel, row after row) as [`RUN_FILE`] in
/// `dir`, whole or not at all.
pub fn write_run_file(dir: &Path, columns: &[String], rows: &[f64]) -> std::io::Result<()> {
    let mut bytes = run_file_header(columns).into_bytes();
    bytes.reserve(rows.len() * 8);
    for v in rows {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    crate::bench::out_dir::write_atomically(&dir.join(RUN_FILE), &bytes)
}

/// The rows of the [`RUN_FILE`] in `dir` (flat, as written), refused unless it holds these
/// channels and whole rows.
pub fn read_run_file(dir: &Path, columns: &[String]) -> Result<Vec<f64>, String> {
    let path = dir.join(RUN_FILE);
    let bytes =
        std::fs::read(&path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let header = run_file_header(columns);
    let body = bytes.strip_prefix(header.as_bytes()).ok_or_else(|| {
        format!(
            "{}: not the retained channels time_s,{}",
            path.display(),
            columns.join(",")
        )
    })?;
    let row_bytes = 8 * (columns.len() + 1);
    if body.len() % row_bytes != 0 {
        return Err(format!("{}: a partial row", path.display()));
    }
    Ok(body
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap_or_default()))
        .collect())
}

/// The retained rows of a campaign: key columns and channels, row by row in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RetainedTable {
    /// Channel names (telemetry columns).
    pub channels: Vec<String>,
    /// Run of each row.
    pub run: Vec<i64>,
    /// Arm of each row.
    pub arm: Vec<String>,
    /// Sim time of each row, s.
    pub time_s: Vec<f64>,
    /// `values[c][i]`: channel `c` at row `i`, in the channel's unit.
    pub values: Vec<Vec<f64>>,
}

impl RetainedTable {
    fn new(channels: &[String]) -> Self {
        Self {
            channels: channels.to_vec(),
            values: vec![Vec::new(); channels.len()],
            ..Self::default()
        }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Appends a run's flat rows (`t_s` then each channel).
    fn push_run(&mut self, run: u64, arm: &str, rows: &[f64]) {
        let width = self.channels.len() + 1;
        for row in rows.chunks_exact(width) {
            self.run.push(i64::try_from(run).unwrap_or(i64::MAX));
            self.arm.push(arm.to_string());
            self.time_s.push(row[0]);
            for (c, v) in self.values.iter_mut().zip(&row[1..]) {
                c.push(*v);
            }
        }
    }

    /// Moves the first `n` rows out.
    fn take_front(&mut self, n: usize) -> Self {
        let n = n.min(self.len());
        Self {
            channels: self.channels.clone(),
            run: self.run.drain(..n).collect(),
            arm: self.arm.drain(..n).collect(),
            time_s: self.time_s.drain(..n).collect(),
            values: self
                .values
                .iter_mut()
                .map(|c| c.drain(..n).collect())
                .collect(),
        }
    }
}

/// A required column of the file's schema.
fn column(name: &str, t: PhysicalType) -> parquet::schema::types::PrimitiveTypeBuilder<'_> {
    Type::primitive_type_builder(name, t).with_repetition(Repetition::REQUIRED)
}

fn schema(channels: &[String]) -> parquet::errors::Result<Type> {
    let mut fields = vec![
        Arc::new(column("run", PhysicalType::INT64).build()?),
        Arc::new(
            column("arm", PhysicalType::BYTE_ARRAY)
                .with_logical_type(Some(LogicalType::String))
                .build()?,
        ),
        Arc::new(column("time_s", PhysicalType::DOUBLE).build()?),
    ];
    for c in channels {
        fields.push(Arc::new(column(c, PhysicalType::DOUBLE).build()?));
    }
    Type::group_type_builder("retained")
        .with_fields(fields)
        .build()
}

/// Writes one row group of `t`.
fn write_group<W: std::io::Write + Send>(
    w: &mut SerializedFileWriter<W>,
    t: &RetainedTable,
) -> parquet::errors::Result<()> {
    let mut group = w.next_row_group()?;
    let arms: Vec<ByteArray> = t.arm.iter().map(|a| ByteArray::from(a.as_str())).collect();
    let mut index = 0;
    while let Some(mut col) = group.next_column()? {
        match index {
            0 => col.typed::<Int64Type>().write_batch(&t.run, None, None)?,
            1 => col
                .typed::<ByteArrayType>()
                .write_batch(&arms, None, None)?,
            2 => col
                .typed::<DoubleType>()
                .write_batch(&t.time_s, None, None)?,
            c => {
                let values = t.values.get(c - 3).map_or(&[][..], Vec::as_slice);
                col.typed::<DoubleType>().write_batch(values, None, None)?
            }
        };
        col.close()?;
        index += 1;
    }
    group.close()?;
    Ok(())
}

/// Assembles the [`RUN_FILE`]s of `runs` ((run, arm, run directory), in (run, arm index)
/// order) into `path` ([`PARQUET_FILE`]); returns the rows written.
pub fn write_parquet(
    path: &Path,
    channels: &[String],
    runs: &[(u64, String, PathBuf)],
) -> Result<u64, CampaignError> {
    let fail = |message: String| CampaignError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let pq = |e: parquet::errors::ParquetError| fail(format!("cannot write: {e}"));
    let props = Arc::new(WriterProperties::builder().build());
    let schema = Arc::new(schema(channels).map_err(pq)?);
    let mut w = SerializedFileWriter::new(Vec::new(), schema, props).map_err(pq)?;
    let mut pending = RetainedTable::new(channels);
    let mut rows = 0u64;
    for (run, arm, dir) in runs {
        let flat = read_run_file(dir, channels).map_err(fail)?;
        pending.push_run(*run, arm, &flat);
        while pending.len() >= ROW_GROUP_ROWS {
            let group = pending.take_front(ROW_GROUP_ROWS);
            write_group(&mut w, &group).map_err(pq)?;
            rows += group.len() as u64;
        }
    }
    if !pending.is_empty() {
        write_group(&mut w, &pending).map_err(pq)?;
        rows += pending.len() as u64;
    }
    let bytes = w.into_inner().map_err(pq)?;
    crate::bench::out_dir::write_atomically(path, &bytes)
        .map_err(|e| fail(format!("cannot write: {e}")))?;
    Ok(rows)
}

/// The reader of a [`PARQUET_FILE`] and its column names, refused unless they are the key
/// columns then reals.
fn open_parquet(
    path: &Path,
) -> Result<(SerializedFileReader<std::fs::File>, Vec<String>), CampaignError> {
    let fail = |message: String| CampaignError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let reader = SerializedFileReader::new(file).map_err(|e| fail(format!("cannot read: {e}")))?;
    let descr = reader.metadata().file_metadata().schema_descr_ptr();
    let names: Vec<String> = descr
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let types: Vec<PhysicalType> = descr.columns().iter().map(|c| c.physical_type()).collect();
    let expected = |i: usize| match i {
        0 => PhysicalType::INT64,
        1 => PhysicalType::BYTE_ARRAY,
        _ => PhysicalType::DOUBLE,
    };
    let keys_ok = names.iter().take(3).map(String::as_str).eq(KEY_COLUMNS);
    if !keys_ok || names.len() < 4 || types.iter().enumerate().any(|(i, t)| *t != expected(i)) {
        return Err(fail(format!(
            "columns {names:?}: expected run (int64), arm (string), time_s (double), then \
             the channels (double)"
        )));
    }
    Ok((reader, names))
}

/// The channels of a [`PARQUET_FILE`] (its columns after the key columns).
pub fn parquet_channels(path: &Path) -> Result<Vec<String>, CampaignError> {
    let (_, names) = open_parquet(path)?;
    Ok(names[3..].to_vec())
}

/// Reads a [`PARQUET_FILE`]: refused unless its columns are the key columns, then reals.
pub fn read_parquet(path: &Path) -> Result<RetainedTable, CampaignError> {
    let fail = |message: String| CampaignError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let pq = |e: parquet::errors::ParquetError| fail(format!("cannot read: {e}"));
    let (reader, names) = open_parquet(path)?;
    let mut table = RetainedTable::new(&names[3..]);
    for g in 0..reader.num_row_groups() {
        let group = reader.get_row_group(g).map_err(pq)?;
        let n = usize::try_from(group.metadata().num_rows()).unwrap_or(0);
        for (c, name) in names.iter().enumerate() {
            let short = || fail(format!("row group {g}, column {name}: fewer rows than {n}"));
            let got = match group.get_column_reader(c).map_err(pq)? {
                ColumnReader::Int64ColumnReader(mut r) => {
                    let mut v = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(pq)?;
                    let got = v.len();
                    table.run.extend(v);
                    got
                }
                ColumnReader::ByteArrayColumnReader(mut r) => {
                    let mut v = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(pq)?;
                    let got = v.len();
                    for a in v {
                        let text = a.as_utf8().map_err(pq)?;
                        table.arm.push(text.to_string());
                    }
                    got
                }
                ColumnReader::DoubleColumnReader(mut r) => {
                    let mut v = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(pq)?;
                    let got = v.len();
                    match c {
                        2 => table.time_s.extend(v),
                        _ => table.values[c - 3].extend(v),
                    }
                    got
                }
                _ => 0,
            };
            if got != n {
                return Err(short());
            }
        }
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("plant-retain-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).expect("scratch dir");
        d
    }

    #[test]
    fn run_files_assemble_into_a_parquet_file_that_reads_back_row_for_row() {
        let dir = scratch("parquet");
        let channels = vec!["tether_tension_n".to_string(), "drift_y_m".to_string()];
        // Three runs whose rows cross a row-group boundary (the second group starts in run 1).
        let lengths = [40_000usize, 30_000, 5];
        let mut runs = Vec::new();
        let mut expected = RetainedTable::new(&channels);
        for (run, n) in lengths.iter().enumerate() {
            let arm = if run == 1 { "baseline-dv" } else { "paper-iip" };
            let d = dir.join(format!("r{run}"));
            std::fs::create_dir_all(&d).expect("run dir");
            let flat: Vec<f64> = (0..*n)
                .flat_map(|k| {
                    let t = k as f64 * 0.5;
                    [t, 1000.0 + t.sin(), -(run as f64) - 1.0 / (1.0 + t)]
                })
                .collect();
            write_run_file(&d, &channels, &flat).expect("run file");
            expected.push_run(run as u64, arm, &flat);
            runs.push((run as u64, arm.to_string(), d));
        }
        let path = dir.join(PARQUET_FILE);
        let rows = write_parquet(&path, &channels, &runs).expect("written");
        assert_eq!(rows, 70_005);
        let back = read_parquet(&path).expect("read back");
        assert_eq!(back.channels, channels);
        assert_eq!(back.len(), 70_005);
        assert_eq!(back, expected, "every row and value as written");
        assert_eq!(
            (back.run[40_000], back.arm[40_000].as_str()),
            (1, "baseline-dv")
        );
        assert_eq!(back.values[1][70_004], -2.0 - 1.0 / 3.0);
        let reader =
            SerializedFileReader::new(std::fs::File::open(&path).expect("file")).expect("parquet");
        let groups: Vec<i64> = (0..reader.num_row_groups())
            .map(|g| reader.metadata().row_group(g).num_rows())
            .collect();
        assert_eq!(
            groups,
            [ROW_GROUP_ROWS as i64, 70_005 - ROW_GROUP_ROWS as i64]
        );
        // The same rows give the same bytes.
        let again = dir.join("again.parquet");
        write_parquet(&again, &channels, &runs).expect("written");
        assert_eq!(std::fs::read(&path).ok(), std::fs::read(&again).ok());
        // A run file of other channels, or one cut within a row, is refused.
        let other = ["drift_y_m".to_string()];
        assert!(read_run_file(&runs[2].2, &other).is_err_and(|e| e.contains("not the retained")));
        let cut = runs[2].2.join(RUN_FILE);
        let bytes = std::fs::read(&cut).expect("run file");
        std::fs::write(&cut, &bytes[..bytes.len() - 8]).expect("cut");
        assert!(read_run_file(&runs[2].2, &channels).is_err_and(|e| e.contains("partial row")));
        assert!(write_parquet(&again, &channels, &runs).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
