//! `plant diff RUN_A RUN_B`: a run against another (a regression check of a change against a
//! stored run). `summary.json` field by field, `telemetry.csv` row by row: the first row where
//! any column differs beyond the tolerance, with its time and those columns, and the largest
//! absolute difference of every column. Equal within the tolerance, or not.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

use super::telemetry_csv::{CsvError, MODE_COLUMN, Row, TelemetryReader};

/// Summary fields that differ between two runs of the same scenario and seed (wall clock,
/// processes, run id, the transport to the flight program, the cost of each stage), ignored
/// unless `--compare-all`. A name covers its sub-fields (`timing` is every percentile).
pub const DEFAULT_IGNORED: &[&str] = &[
    "wall_time_s",
    "sim_to_wall_ratio",
    "fsw_pid",
    "plant_pid",
    "run_id",
    "timing",
    "transport",
    "cost",
];

/// Most columns listed in the first diverging row before "and N more".
const FIRST_ROW_COLUMNS_SHOWN: usize = 8;

/// Options of `plant diff`.
#[derive(Debug, Clone)]
pub struct DiffOptions {
    /// Absolute tolerance, in each value's own unit (0: exact).
    pub abs_tol: f64,
    /// Relative tolerance, a fraction of the larger magnitude (0: exact).
    pub rel_tol: f64,
    /// Summary fields not compared.
    pub ignored: Vec<String>,
}

impl Default for DiffOptions {
    fn default() -> Self {
        Self {
            abs_tol: 0.0,
            rel_tol: 0.0,
            ignored: DEFAULT_IGNORED.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// What the comparison found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiffReport {
    /// Equal within the tolerance.
    pub equal: bool,
    /// The lines to print.
    pub lines: Vec<String>,
}

/// Input that cannot be compared (missing file, not a run, headers that differ): exit 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiffError(pub String);

impl std::fmt::Display for DiffError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<CsvError> for DiffError {
    fn from(e: CsvError) -> Self {
        Self(e.message().to_string())
    }
}

impl DiffOptions {
    fn within(&self, a: f64, b: f64) -> bool {
        if a == b || (a.is_nan() && b.is_nan()) {
            return true;
        }
        let d = (a - b).abs();
        d <= self.abs_tol || d <= self.rel_tol * a.abs().max(b.abs())
    }

    fn is_ignored(&self, key: &str) -> bool {
        self.ignored.iter().any(|i| {
            key == i
                || key
                    .strip_prefix(i.as_str())
                    .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
        })
    }

    /// Checks the tolerances: finite and not negative.
    pub fn check(&self) -> Result<(), DiffError> {
        for (name, v) in [("--tol", self.abs_tol), ("--rel-tol", self.rel_tol)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DiffError(format!(
                    "{name} {v}: allowed a finite number >= 0"
                )));
            }
        }
        Ok(())
    }
}

/// Compares the runs in `a` and `b`.
pub fn diff_runs(a: &Path, b: &Path, opts: &DiffOptions) -> Result<DiffReport, DiffError> {
    opts.check()?;
    for dir in [a, b] {
        if !dir.is_dir() {
            return Err(DiffError(format!(
                "{}: not a directory (expected the output directory of a `plant run`)",
                dir.display()
            )));
        }
    }
    let mut lines = vec![format!(
        "plant diff: A = {}, B = {}",
        a.display(),
        b.display()
    )];
    let summary_equal = diff_summaries(a, b, opts, &mut lines)?;
    let telemetry_equal = diff_telemetry(a, b, opts, &mut lines)?;
    let equal = summary_equal && telemetry_equal;
    lines.push(format!(
        "plant diff: {} (absolute tolerance {}, relative tolerance {})",
        if equal { "equal" } else { "the runs differ" },
        opts.abs_tol,
        opts.rel_tol
    ));
    Ok(DiffReport { equal, lines })
}

fn read_summary(dir: &Path) -> Result<Value, DiffError> {
    let path = dir.join(super::summary::SUMMARY_FILE);
    let text =
        interfaces::host::files::read_input_text(&path, interfaces::host::files::DATA_MAX_BYTES)
            .map_err(|e| DiffError(format!("{}: {e}", interfaces::host::files::shown(&path))))?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| DiffError(format!("{}: not a run's summary: {e}", path.display())))?;
    if !v.is_object() {
        return Err(DiffError(format!(
            "{}: not a run's summary: not a JSON object",
            path.display()
        )));
    }
    Ok(v)
}

fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Array(xs) => {
            for (i, x) in xs.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, out);
            }
        }
        leaf => {
            out.insert(prefix.to_string(), leaf.clone());
        }
    }
}

fn diff_summaries(
    a: &Path,
    b: &Path,
    opts: &DiffOptions,
    lines: &mut Vec<String>,
) -> Result<bool, DiffError> {
    let (mut fa, mut fb) = (BTreeMap::new(), BTreeMap::new());
    flatten("", &read_summary(a)?, &mut fa);
    flatten("", &read_summary(b)?, &mut fb);
    let mut keys: Vec<&String> = fa.keys().chain(fb.keys()).collect();
    keys.sort();
    keys.dedup();
    let mut differ = Vec::new();
    let mut compared = 0usize;
    for key in keys {
        if opts.is_ignored(key) {
            continue;
        }
        compared += 1;
        let show = |v: Option<&Value>| v.map_or_else(|| "(absent)".to_string(), Value::to_string);
        let (va, vb) = (fa.get(key), fb.get(key));
        let same = match (va, vb) {
            (Some(Value::Number(x)), Some(Value::Number(y))) => match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) => opts.within(x, y),
                _ => x == y,
            },
            (x, y) => x == y,
        };
        if !same {
            let delta = match (va.and_then(Value::as_f64), vb.and_then(Value::as_f64)) {
                (Some(x), Some(y)) => format!(" (|A - B| = {})", num((x - y).abs())),
                _ => String::new(),
            };
            differ.push(format!("  {key}: A {} | B {}{delta}", show(va), show(vb)));
        }
    }
    let ignored = opts.ignored.join(", ");
    let equal = differ.is_empty();
    if equal {
        lines.push(format!(
            "summary.json: equal ({compared} fields compared; ignored: {ignored})"
        ));
    } else {
        lines.push(format!(
            "summary.json: {} of {compared} fields differ (ignored: {ignored}):",
            differ.len()
        ));
        lines.extend(differ);
    }
    Ok(equal)
}

/// Largest difference of one column.
#[derive(Debug, Clone, Default)]
struct ColumnStat {
    max_abs: f64,
    at_t_s: f64,
    rows_beyond: u64,
}

fn header_mismatch(ha: &[String], hb: &[String]) -> String {
    let only = |x: &[String], y: &[String]| -> Vec<String> {
        x.iter().filter(|c| !y.contains(c)).cloned().collect()
    };
    let (oa, ob) = (only(ha, hb), only(hb, ha));
    if oa.is_empty() && ob.is_empty() {
        let (i, (x, y)) = ha
            .iter()
            .zip(hb)
            .enumerate()
            .find(|(_, (x, y))| x != y)
            .map_or((0, (String::new(), String::new())), |(i, (x, y))| {
                (i, (x.clone(), y.clone()))
            });
        format!(
            "the same columns in another order: column {} is `{x}` in A and `{y}` in B",
            i + 1
        )
    } else {
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        format!(
            "columns only in A: {}; columns only in B: {} (runs of different bench versions?)",
            list(&oa),
            list(&ob)
        )
    }
}

/// A number in its shortest exact form, in exponent form when very small or large.
fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-3..1e7).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A time, to the microsecond (minor cycles are multiples of it).
fn time(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0');
    s.strip_suffix('.').unwrap_or(s).to_string()
}

fn fmt_value(row: &Row, col: usize, mode_col: Option<usize>) -> String {
    if Some(col) == mode_col {
        row.mode.clone()
    } else {
        row.values.get(col).map_or_else(String::new, |v| num(*v))
    }
}

fn diff_telemetry(
    a: &Path,
    b: &Path,
    opts: &DiffOptions,
    lines: &mut Vec<String>,
) -> Result<bool, DiffError> {
    let mut ra = TelemetryReader::open(&a.join(super::summary::TELEMETRY_FILE), false)?;
    let mut rb = TelemetryReader::open(&b.join(super::summary::TELEMETRY_FILE), false)?;
    if ra.header() != rb.header() {
        return Err(DiffError(format!(
            "{} and {}: the telemetry headers differ: {}",
            ra.path().display(),
            rb.path().display(),
            header_mismatch(ra.header(), rb.header())
        )));
    }
    let header = ra.header().to_vec();
    let col = |name: &str| header.iter().position(|h| h == name);
    let keys = KeyColumns {
        t: col("t_s"),
        cycle: col("cycle"),
        mode: col(MODE_COLUMN),
    };
    let mut stats = vec![ColumnStat::default(); header.len()];
    let mut first: Option<String> = None;
    let (mut rows_a, mut rows_b) = (0u64, 0u64);
    loop {
        let (x, y) = (ra.next_row()?, rb.next_row()?);
        rows_a += u64::from(x.is_some());
        rows_b += u64::from(y.is_some());
        let (x, y) = match (x, y) {
            (Some(x), Some(y)) => (x, y),
            (None, None) => break,
            (Some(rest), None) | (None, Some(rest)) => {
                // One file ends: the rest of the other is one difference.
                let a_longer = rows_a > rows_b;
                let longer = if a_longer { "A" } else { "B" };
                if first.is_none() {
                    first = Some(format!(
                        "row {} (line {}): only {longer} has it (the other run ends before){}",
                        rows_a.max(rows_b),
                        rest.line,
                        where_of(&rest, keys)
                    ));
                }
                if a_longer {
                    rows_a += drain(&mut ra)?;
                } else {
                    rows_b += drain(&mut rb)?;
                }
                break;
            }
        };
        let differing = compare_row(&x, &y, keys, opts, &mut stats);
        if first.is_none() && !differing.is_empty() {
            first = Some(first_difference(&header, &x, &y, rows_a, &differing, keys));
        }
    }
    let Some(first) = first else {
        lines.push(format!(
            "telemetry.csv: equal ({rows_a} rows x {} columns)",
            header.len()
        ));
        return Ok(true);
    };
    lines.push(format!("telemetry.csv: first diverging row: {first}"));
    lines.push(format!(
        "telemetry.csv: rows A {rows_a} | B {rows_b}; largest absolute difference per column over the common rows:"
    ));
    for (name, s) in header.iter().zip(&stats) {
        if s.rows_beyond == 0 && s.max_abs == 0.0 {
            continue;
        }
        if Some(name) == keys.mode.and_then(|i| header.get(i)) {
            lines.push(format!("  {name}: differs in {} rows", s.rows_beyond));
        } else {
            lines.push(format!(
                "  {name}: {} at t_s = {} ({} rows beyond the tolerance)",
                num(s.max_abs),
                time(s.at_t_s),
                s.rows_beyond
            ));
        }
    }
    Ok(false)
}

/// The columns a row is located and compared by (absent in a header without them).
#[derive(Debug, Clone, Copy)]
struct KeyColumns {
    /// `t_s`.
    t: Option<usize>,
    /// `cycle`.
    cycle: Option<usize>,
    /// The flight mode, compared as text.
    mode: Option<usize>,
}

/// Compares one row pair column by column, updating each column's largest difference
/// (`stats`); returns the columns beyond the tolerance.
fn compare_row(
    x: &Row,
    y: &Row,
    keys: KeyColumns,
    opts: &DiffOptions,
    stats: &mut [ColumnStat],
) -> Vec<usize> {
    let t = keys
        .t
        .and_then(|i| x.values.get(i).copied())
        .unwrap_or(f64::NAN);
    let mut differing = Vec::new();
    for (i, s) in stats.iter_mut().enumerate() {
        let beyond = if Some(i) == keys.mode {
            x.mode != y.mode
        } else {
            let (va, vb) = (
                x.values.get(i).copied().unwrap_or(f64::NAN),
                y.values.get(i).copied().unwrap_or(f64::NAN),
            );
            let d = if va.is_nan() && vb.is_nan() {
                0.0
            } else if va.is_nan() || vb.is_nan() {
                f64::INFINITY
            } else {
                (va - vb).abs()
            };
            if d > s.max_abs || (d.is_nan() && !s.max_abs.is_nan()) {
                s.max_abs = d;
                s.at_t_s = t;
            }
            !opts.within(va, vb)
        };
        if beyond {
            s.rows_beyond += 1;
            differing.push(i);
        }
    }
    differing
}

/// The report of the first row pair that differs: where it is and its first columns.
fn first_difference(
    header: &[String],
    x: &Row,
    y: &Row,
    row: u64,
    differing: &[usize],
    keys: KeyColumns,
) -> String {
    let shown: Vec<String> = differing
        .iter()
        .take(FIRST_ROW_COLUMNS_SHOWN)
        .map(|&i| {
            format!(
                "{} (A {} | B {})",
                header.get(i).map_or("?", String::as_str),
                fmt_value(x, i, keys.mode),
                fmt_value(y, i, keys.mode)
            )
        })
        .collect();
    let more = differing.len().saturating_sub(FIRST_ROW_COLUMNS_SHOWN);
    format!(
        "row {row} (line {}){}: {} column{} differ: {}{}",
        x.line,
        where_of(x, keys),
        differing.len(),
        if differing.len() == 1 { "" } else { "s" },
        shown.join(", "),
        if more > 0 {
            format!(", and {more} more")
        } else {
            String::new()
        }
    )
}

fn where_of(row: &Row, keys: KeyColumns) -> String {
    let mut parts = Vec::new();
    if let Some(c) = keys.cycle.and_then(|i| row.values.get(i)) {
        parts.push(format!("cycle {c}"));
    }
    if let Some(t) = keys.t.and_then(|i| row.values.get(i)) {
        parts.push(format!("t_s = {}", time(*t)));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!(", {}", parts.join(", "))
    }
}

fn drain(r: &mut TelemetryReader) -> Result<u64, DiffError> {
    let mut n = 0;
    while r.next_row()?.is_some() {
        n += 1;
    }
    Ok(n)
}
