//! `plant campaign run`: every (run, arm) of a campaign as a real two-process SIL run, through
//! the code path of `plant run` ([`crate::bench::run`]), a pool of worker threads, one row per
//! (run, arm) in `runs.csv` sorted by (run, arm) so two campaigns give identical files.
//!
//! Layout of the output directory: `scenarios/rNNNN-ARM.toml` (the dispersed scenario, as
//! `plant campaign scenario` writes it), `runs/rNNNN-ARM/` (the run's `summary.json`, its
//! `telemetry.csv` when the run failed or `--keep-telemetry`, `error.txt` when it failed),
//! `runs.csv`, and `campaign.json` ([`super::stats`]) once every run was flown;
//! `campaign-id.json` names the campaign the directory holds (its hash, runs, seed, arms,
//! shard) and each finished run's `row.json` its outcome, so that `--resume` flies only the
//! runs not finished and refuses a directory of another campaign. A shard
//! (`--shard K/N`) writes the same layout under `shard-K-of-N/`, with `shard.json` instead of
//! `campaign.json` ([`super::shard`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use serde_json::Value as Json;

use super::{Campaign, CampaignError, Drawn, run_seed};
use crate::bench::out_dir::{DirLock, SUMMARY_FILE, TELEMETRY_FILE, write_atomically};
use crate::bench::{RunError, RunOptions, exit_code};

/// What `plant campaign run` does.
#[derive(Debug, Clone)]
pub struct CampaignRunOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Runs flown at once.
    pub jobs: usize,
    /// Keep the telemetry of the runs that ended well too.
    pub keep_telemetry: bool,
    /// Overwrite a campaign already in `out_dir`.
    pub force: bool,
    /// Continue the campaign already in `out_dir`: fly only the (run, arm) without a
    /// `row.json`.
    pub resume: bool,
    /// Path of the fsw binary (default: next to plant).
    pub fsw_exe: Option<PathBuf>,
    /// Draw a progress bar on a terminal.
    pub progress: bool,
    /// Fly only shard (K, N) (1-based K): the runs i with i % N == K - 1, into
    /// `out_dir/shard-K-of-N/` with a `shard.json` manifest ([`super::shard`]).
    pub shard: Option<(u64, u64)>,
}

/// One (run, arm) flown.
#[derive(Debug, Clone)]
pub struct Row {
    /// Run index, 0-based.
    pub run: u64,
    /// Arm name.
    pub arm: String,
    /// Sensor seed of the run.
    pub seed: u64,
    /// Values of the dispersed keys.
    pub draws: Vec<Drawn>,
    /// `summary.json` `outcome`, or for a run that produced none what stopped it.
    pub outcome: String,
    /// Whether `plant run` would have exited 0.
    pub ok: bool,
    /// The run's summary, if it wrote one.
    pub summary: Option<Json>,
}

/// What a campaign produced.
#[derive(Debug)]
pub struct CampaignResult {
    /// Directory written (`out_dir`, or its shard directory).
    pub dir: PathBuf,
    /// Rows, sorted by (run, arm index).
    pub rows: Vec<Row>,
    /// Rows not flown (interrupted), if any.
    pub not_flown: usize,
    /// Rows taken from an earlier, stopped flight of the campaign (`--resume`).
    pub resumed: usize,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// The signal that stopped the campaign, if one did.
    pub interrupted_by: Option<i32>,
}

/// Name of the scenario file and run directory of (run, arm).
pub fn run_name(run: u64, arm: &str) -> String {
    format!("r{run:04}-{arm}")
}

/// The outcome of a run that stopped on `e` and wrote no summary.
fn outcome_of_error(e: &RunError) -> crate::bench::summary::Outcome {
    e.outcome()
}

fn io_error(path: &Path, what: &str, e: std::io::Error) -> CampaignError {
    CampaignError {
        path: path.to_path_buf(),
        line: None,
        message: format!("cannot {what}: {e}"),
    }
}

/// Why a campaign stopped before its end, each with its exit code ([`exit_code`]).
#[derive(Debug, Clone)]
pub enum CampaignRunError {
    /// The campaign, its output directory or its options were refused (2).
    Refused(CampaignError),
    /// An output could not be written (5): the first write that failed (a full disk), the
    /// runs flown before it in `runs.csv` if that could still be written.
    Output(CampaignError),
}

impl CampaignRunError {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            Self::Refused(_) => exit_code::USAGE,
            Self::Output(_) => exit_code::OUTPUT_IO,
        }
    }
}

impl std::fmt::Display for CampaignRunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Refused(e) | Self::Output(e) => e.fmt(f),
        }
    }
}

impl From<CampaignError> for CampaignRunError {
    fn from(e: CampaignError) -> Self {
        Self::Refused(e)
    }
}

/// The first failure of the workers: once set, no worker starts another run.
struct FirstFailure(Mutex<Option<CampaignRunError>>);

impl FirstFailure {
    fn set(&self, e: CampaignRunError) {
        if let Ok(mut first) = self.0.lock()
            && first.is_none()
        {
            *first = Some(e);
        }
    }

    fn is_set(&self) -> bool {
        self.0.lock().map_or(true, |f| f.is_some())
    }

    fn take(self) -> Option<CampaignRunError> {
        self.0.into_inner().unwrap_or_else(|p| p.into_inner())
    }
}

/// Flies every (run, arm) of `campaign` and writes `runs.csv`.
///
/// The directory is held for the whole campaign ([`DirLock`]: a second campaign, `--resume`
/// and `--force` included, or a run there is refused naming the holder). A run's scenario is
/// written when it is flown, so that a signal at any stage stops the campaign within a run's
/// orderly stop, with `runs.csv` holding the rows flown.
pub fn run_campaign(
    campaign: &Campaign,
    opts: &CampaignRunOptions,
) -> Result<CampaignResult, CampaignRunError> {
    let out_dir = match opts.shard {
        Some((k, n)) => {
            super::shard::check_shard(k, n).map_err(|m| CampaignError {
                path: campaign.path.clone(),
                line: None,
                message: m,
            })?;
            opts.out_dir.join(super::shard::shard_dir_name(k, n))
        }
        None => opts.out_dir.clone(),
    };
    let out_err = |path: &Path, e: std::io::Error, what: &str| {
        CampaignRunError::Output(io_error(path, what, e))
    };
    let csv_path = out_dir.join("runs.csv");
    // Hashed before any run: a campaign file that cannot be read again stops it here.
    let hash = super::shard::campaign_hash(campaign)?;
    let id = CampaignId::new(campaign, &hash, opts.shard);
    let id_path = out_dir.join(CAMPAIGN_ID);
    let own_files = [&csv_path, &id_path, &out_dir.join("campaign.json")];
    let outputs: Vec<(&str, &Path)> = own_files
        .iter()
        .map(|p| ("the campaign's output", p.as_path()))
        .collect();
    campaign.refuse_overlaps(&outputs)?;
    let pid = std::process::id();
    let _lock = DirLock::take(
        &out_dir,
        &format!(
            "plant campaign pid {pid}, campaign {}",
            campaign.path.display()
        ),
    )
    .map_err(|e| {
        let at = CampaignError {
            path: out_dir.clone(),
            line: None,
            message: e.message().to_string(),
        };
        match e {
            RunError::Usage(_) => CampaignRunError::Refused(at),
            _ => CampaignRunError::Output(at),
        }
    })?;
    let held = csv_path.exists() || id_path.exists();
    if held && opts.resume {
        id.check_against(&id_path)?;
    } else if held && !opts.force {
        return Err(CampaignError {
            path: out_dir.clone(),
            line: None,
            message: "already holds a campaign (runs.csv): --resume to go on with it, --force \
                      to fly it again, or another --out"
                .into(),
        }
        .into());
    } else if held {
        // --force: the runs of the campaign there go, so that no later --resume takes them.
        for d in ["runs", "scenarios"] {
            let d = out_dir.join(d);
            if d.exists() {
                std::fs::remove_dir_all(&d).map_err(|e| out_err(&d, e, "remove"))?;
            }
        }
    }
    // The (run, arm) pairs: job i is run `runs[i / arms]` of arm `i % arms`; their draws and
    // scenarios come when they are flown.
    let arms = campaign.arms.len().max(1);
    let runs: Vec<u64> = (0..campaign.runs)
        .filter(|run| opts.shard.is_none_or(|(k, n)| run % n == k - 1))
        .collect();
    let jobs = runs.len() * campaign.arms.len();
    let job = |i: usize| -> Option<(u64, usize, &super::Arm)> {
        let run = *runs.get(i / arms)?;
        let a = i % arms;
        Some((run, a, campaign.arms.get(a)?))
    };
    let scen_dir = out_dir.join("scenarios");
    let runs_dir = out_dir.join("runs");
    for d in [&scen_dir, &runs_dir] {
        std::fs::create_dir_all(d).map_err(|e| out_err(d, e, "create"))?;
    }
    id.write(&id_path).map_err(CampaignRunError::Output)?;

    // The rows an earlier flight finished (--resume); the others are flown now.
    let mut done: BTreeMap<usize, Row> = BTreeMap::new();
    if opts.resume {
        for i in 0..jobs {
            if interfaces::host::signals::pending().is_some() {
                break;
            }
            if let Some((run, _, arm)) = job(i)
                && let Some(row) =
                    finished_row(campaign, &runs_dir.join(run_name(run, &arm.name)), run, arm)
            {
                done.insert(i, row);
            }
        }
    }
    let resumed = done.len();
    let failed_before = done.values().filter(|r| !r.ok).count();

    let start = Instant::now();
    let next = AtomicUsize::new(0);
    let failures = AtomicUsize::new(failed_before);
    let first_failure = FirstFailure(Mutex::new(None));
    let flown: Mutex<BTreeMap<usize, Row>> = Mutex::new(BTreeMap::new());
    let bar = if opts.progress {
        let bar = indicatif::ProgressBar::new((jobs - resumed) as u64);
        let per_min = |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.0} runs/min", s.per_sec() * 60.0);
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} runs, {msg}, {per_min}, ETA {eta}",
        ) {
            bar.set_style(style.with_key("per_min", per_min));
        }
        let resumed_text = if resumed > 0 {
            format!(" ({resumed} done before)")
        } else {
            String::new()
        };
        bar.set_message(format!("{failed_before} failed{resumed_text}"));
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let job_seq = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1) {
            s.spawn(|| {
                let cpu = crate::bench::run::job_cpu(job_seq.fetch_add(1, Ordering::SeqCst));
                loop {
                    if interfaces::host::signals::pending().is_some() || first_failure.is_set() {
                        return;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if done.contains_key(&i) {
                        continue;
                    }
                    let Some((run, a, arm)) = job(i) else {
                        return;
                    };
                    let draws = match campaign.draws(run) {
                        Ok(d) => d,
                        Err(m) => {
                            first_failure.set(CampaignRunError::Refused(CampaignError {
                                path: campaign.path.clone(),
                                line: None,
                                message: m,
                            }));
                            return;
                        }
                    };
                    let name = run_name(run, &arm.name);
                    let dir = runs_dir.join(&name);
                    let scenario = scen_dir.join(format!("{name}.toml"));
                    if let Err(e) = campaign.write_scenario(run, &arm.name, &scenario) {
                        first_failure.set(CampaignRunError::Output(e));
                        return;
                    }
                    let run_opts = RunOptions {
                        scenario,
                        out_dir: Some(dir.clone()),
                        force: true,
                        run_id: Some(format!("c{pid}-{run}-{a}")),
                        fsw_exe: opts.fsw_exe.clone(),
                        cpu,
                        quiet: true,
                        ..RunOptions::default()
                    };
                    let result = crate::bench::run(&run_opts);
                    if let Err(RunError::OutputIo(m)) = &result {
                        // The disk, not the run: the campaign stops on it, and the run stays
                        // to be flown again (--resume).
                        first_failure.set(CampaignRunError::Output(CampaignError {
                            path: dir.clone(),
                            line: None,
                            message: format!("run {name}: {m}"),
                        }));
                        return;
                    }
                    let summary = std::fs::read_to_string(dir.join(SUMMARY_FILE))
                        .ok()
                        .and_then(|t| serde_json::from_str::<Json>(&t).ok());
                    let (ok, outcome) = match &result {
                        Ok(r) => (true, r.summary.outcome.to_string()),
                        Err(e) => {
                            failures.fetch_add(1, Ordering::SeqCst);
                            let _ = std::fs::create_dir_all(&dir);
                            let path = dir.join(ERROR_FILE);
                            if let Err(io) = write_atomically(&path, format!("{e}\n").as_bytes()) {
                                first_failure.set(out_err(&path, io, "write"));
                                return;
                            }
                            let outcome = summary
                                .as_ref()
                                .and_then(|s| s.get("outcome"))
                                .and_then(Json::as_str)
                                .map_or_else(|| outcome_of_error(e).to_string(), str::to_string);
                            (false, outcome)
                        }
                    };
                    if ok && !opts.keep_telemetry {
                        let _ = std::fs::remove_file(dir.join(TELEMETRY_FILE));
                    }
                    if matches!(result, Err(RunError::Interrupted { .. })) {
                        // Not a result: --resume flies it again.
                        return;
                    }
                    // The marker of a finished run, written whole or not at all.
                    let marker = RowMarker {
                        outcome: outcome.clone(),
                        ok,
                    };
                    let path = dir.join(ROW_MARKER);
                    if let Err(e) = write_json(&path, &marker) {
                        first_failure.set(out_err(&path, e, "write"));
                        return;
                    }
                    let row = Row {
                        run,
                        arm: arm.name.clone(),
                        seed: run_seed(campaign.seed, run),
                        draws,
                        outcome,
                        ok,
                        summary,
                    };
                    if let Ok(mut flown) = flown.lock() {
                        flown.insert(i, row);
                    }
                    bar.set_message(format!(
                        "{} failed{}",
                        failures.load(Ordering::SeqCst),
                        if resumed > 0 {
                            format!(" ({resumed} done before)")
                        } else {
                            String::new()
                        }
                    ));
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut rows = done;
    rows.append(&mut flown.into_inner().unwrap_or_else(|p| p.into_inner()));
    let not_flown = jobs - rows.len();
    let rows: Vec<Row> = rows.into_values().collect();
    let first_failure = first_failure.take();
    let written = write_csv(campaign, &rows, &csv_path).map_err(CampaignRunError::Output);
    let interrupted_by = interfaces::host::signals::pending();
    let complete = not_flown == 0 && interrupted_by.is_none() && first_failure.is_none();
    let json = out_dir.join("campaign.json");
    if let Some(e) = first_failure {
        // Statistics of a partial campaign would pass for the campaign's.
        let _ = std::fs::remove_file(&json);
        return Err(e);
    }
    written?;
    match opts.shard {
        Some((k, n)) => {
            let manifest = super::shard::ShardManifest::new(campaign, hash, k, n, &rows, complete);
            manifest
                .write(&out_dir.join(super::shard::MANIFEST))
                .map_err(CampaignRunError::Output)?;
        }
        _ => {
            if complete {
                super::stats::write_campaign_json(&csv_path, &json)
                    .map_err(CampaignRunError::Output)?;
                // The figures are not the result: a figure that cannot be drawn is said, and
                // the campaign stands.
                if let Err(e) = super::plot::plot_campaign(campaign, &out_dir) {
                    crate::stderr_line!("plant campaign: warning: {e}");
                }
            } else {
                // Statistics of a partial campaign would pass for the campaign's.
                let _ = std::fs::remove_file(&json);
            }
        }
    }
    Ok(CampaignResult {
        dir: out_dir,
        rows,
        not_flown,
        resumed,
        wall_time_s: start.elapsed().as_secs_f64(),
        interrupted_by,
    })
}

/// File of a failed run's directory saying what stopped it.
pub const ERROR_FILE: &str = "error.txt";
/// File of the output directory naming the campaign it holds.
pub const CAMPAIGN_ID: &str = "campaign-id.json";
/// File of a run's directory saying it finished and how.
pub const ROW_MARKER: &str = "row.json";

/// `campaign-id.json`: what `--resume` checks before it takes a directory's runs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignId {
    /// [`super::shard::campaign_hash`].
    campaign_hash: String,
    runs: u64,
    seed: u64,
    arms: Vec<String>,
    /// `[K, N]`, or none for the whole campaign.
    shard: Option<[u64; 2]>,
}

impl CampaignId {
    fn new(campaign: &Campaign, hash: &str, shard: Option<(u64, u64)>) -> Self {
        Self {
            campaign_hash: hash.to_string(),
            runs: campaign.runs,
            seed: campaign.seed,
            arms: campaign.arms.iter().map(|a| a.name.clone()).collect(),
            shard: shard.map(|(k, n)| [k, n]),
        }
    }

    /// Refuses to resume into `path`'s directory unless it holds this campaign.
    fn check_against(&self, path: &Path) -> Result<(), CampaignError> {
        let refuse = |message: String| CampaignError {
            path: path.to_path_buf(),
            line: None,
            message,
        };
        let text = interfaces::host::files::read_input_text(
            path,
            interfaces::host::files::DATA_MAX_BYTES,
        )
        .map_err(|e| {
            refuse(format!(
                "cannot read ({e}): not a campaign directory this bench can resume; --force \
                 flies it again"
            ))
        })?;
        let there: CampaignId = serde_json::from_str(&text)
            .map_err(|e| refuse(format!("not a campaign id ({e}); --force flies it again")))?;
        if there != *self {
            return Err(refuse(format!(
                "holds another campaign than this one (hash {} runs {} seed {} arms {:?} \
                 shard {:?} there, hash {} runs {} seed {} arms {:?} shard {:?} here): the \
                 campaign, its scenario chain or its table changed since; --force flies it \
                 again, or another --out",
                there.campaign_hash,
                there.runs,
                there.seed,
                there.arms,
                there.shard,
                self.campaign_hash,
                self.runs,
                self.seed,
                self.arms,
                self.shard
            )));
        }
        Ok(())
    }

    fn write(&self, path: &Path) -> Result<(), CampaignError> {
        write_json(path, self).map_err(|e| io_error(path, "write", e))
    }
}

/// `row.json`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RowMarker {
    outcome: String,
    ok: bool,
}

/// Writes `value` as JSON to `path` whole or not at all ([`write_atomically`]), so that a
/// reader (a later `--resume`) sees the whole file or none.
fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    write_atomically(path, (text + "\n").as_bytes())
}

/// The row of (run, arm) as an earlier flight finished it, if it did: its `row.json`, and
/// its `summary.json` when the run wrote one (a run that ended well always did).
fn finished_row(campaign: &Campaign, dir: &Path, run: u64, arm: &super::Arm) -> Option<Row> {
    let marker: RowMarker =
        serde_json::from_str(&std::fs::read_to_string(dir.join(ROW_MARKER)).ok()?).ok()?;
    let summary = std::fs::read_to_string(dir.join(SUMMARY_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<Json>(&t).ok());
    if marker.ok && summary.is_none() {
        return None;
    }
    Some(Row {
        run,
        arm: arm.name.clone(),
        seed: run_seed(campaign.seed, run),
        draws: campaign.draws(run).ok()?,
        outcome: marker.outcome,
        ok: marker.ok,
        summary,
    })
}

/// The fixed columns of `runs.csv` after `run, arm, seed` and the dispersed keys.
pub const RESULT_COLUMNS: [&str; 21] = [
    "outcome",
    "classification",
    "avum_perigee_km",
    "avum_lifetime_days",
    "debris_perigee_km",
    "debris_lifetime_days",
    "avum_in_window",
    "debris_in_window",
    "avum_impact_lat_deg",
    "avum_impact_lon_deg",
    "debris_impact_lat_deg",
    "debris_impact_lon_deg",
    "iip_error_km",
    "cutoff_time_s",
    "delta_v_mps",
    "propellant_used_kg",
    "propellant_left_kg",
    "delta_v_margin_mps",
    "max_tether_tension_n",
    "max_attitude_error_deg",
    "ok",
];

/// The cell of a summary value at `path` (empty when absent or null).
fn cell(summary: Option<&Json>, path: &[&str]) -> String {
    let mut v = summary;
    for p in path {
        v = v.and_then(|x| x.get(p));
    }
    match v {
        None | Some(Json::Null) => String::new(),
        Some(Json::Number(n)) => n.as_f64().map(|x| format!("{x:?}")).unwrap_or_default(),
        Some(Json::Bool(b)) => b.to_string(),
        Some(Json::String(s)) => s.clone(),
        Some(other) => other.to_string(),
    }
}

/// The result cells of a row, in the order of [`RESULT_COLUMNS`].
pub fn result_cells(row: &Row) -> Vec<String> {
    let s = row.summary.as_ref();
    vec![
        row.outcome.clone(),
        cell(s, &["classification"]),
        cell(s, &["orbit", "avum", "perigee_alt_km"]),
        cell(s, &["orbit", "avum", "lifetime_days"]),
        cell(s, &["orbit", "debris", "perigee_alt_km"]),
        cell(s, &["orbit", "debris", "lifetime_days"]),
        cell(s, &["impact", "avum", "in_window"]),
        cell(s, &["impact", "debris", "in_window"]),
        cell(s, &["impact", "avum", "lat_deg"]),
        cell(s, &["impact", "avum", "lon_deg"]),
        cell(s, &["impact", "debris", "lat_deg"]),
        cell(s, &["impact", "debris", "lon_deg"]),
        cell(s, &["gnc", "iip_error_at_cutoff_km"]),
        cell(s, &["cutoff_time_s"]),
        cell(s, &["delta_v_mps"]),
        cell(s, &["propellant_used_kg"]),
        cell(s, &["propellant_left_kg"]),
        cell(s, &["delta_v_margin_mps"]),
        cell(s, &["max_tether_tension_n"]),
        cell(s, &["max_attitude_error_deg"]),
        row.ok.to_string(),
    ]
}

fn write_csv(campaign: &Campaign, rows: &[Row], path: &Path) -> Result<(), CampaignError> {
    let err = |e: csv::Error| CampaignError {
        path: path.to_path_buf(),
        line: None,
        message: format!("cannot write: {e}"),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["run".into(), "arm".into(), "seed".into()];
    header.extend(campaign.dispersions.iter().map(|d| d.key.clone()));
    header.extend(RESULT_COLUMNS.iter().map(|c| c.to_string()));
    w.write_record(&header).map_err(err)?;
    for row in rows {
        let mut rec = vec![row.run.to_string(), row.arm.clone(), row.seed.to_string()];
        rec.extend(row.draws.iter().map(|d| match d {
            Drawn::Real(x) => format!("{x:?}"),
            Drawn::Count(n) => n.to_string(),
        }));
        rec.extend(result_cells(row));
        w.write_record(&rec).map_err(err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| io_error(path, "write", e.into_error()))?;
    write_atomically(path, &bytes).map_err(|e| io_error(path, "write", e))
}
