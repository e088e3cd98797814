//! Shards of a campaign and their merge (`plant campaign run --shard K/N`, `plant campaign
//! merge DIR`).
//!
//! Shard K of N (K 1-based, as Slurm's `--array=1-N` numbers its tasks) flies the runs i
//! (0-based) with `i % N == K - 1`, every arm of each, into `DIR/shard-K-of-N/` (its
//! `runs.csv`, `scenarios/`, `runs/`) with a manifest `shard.json`: the campaign's hash
//! ([`campaign_hash`]), runs, seed, arms, K, N, the rows written and whether the shard
//! finished. `merge DIR` reads every `DIR/shard-*-of-*/`, checks they are the shards 1..N of
//! one campaign, each complete, and writes `DIR/runs.csv` (the rows sorted by (run, arm order),
//! the unsharded campaign's order), `DIR/campaign.json` from it and, when the shards retained
//! channels, `DIR/retained.parquet` from their runs' `retained.bin`: each identical byte for
//! byte to the unsharded campaign's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::draw::fnv1a64;
use super::row::{RUNS_CSV, RunKey};
use super::{Campaign, CampaignError};

/// File name of a shard's manifest.
pub const MANIFEST: &str = "shard.json";

/// Format tag of the manifest.
pub const MANIFEST_FORMAT: &str = "plant-campaign-shard-1";

/// Directory of shard K of N inside the campaign directory.
pub fn shard_dir_name(k: u64, n: u64) -> String {
    format!("shard-{k}-of-{n}")
}

/// Whether run `run` (0-based) belongs to shard (K, N) (K 1-based): `run % N == K - 1`.
pub fn in_shard(run: u64, (k, n): (u64, u64)) -> bool {
    run % n == k - 1
}

/// Checks a shard (K 1-based, 1 <= K <= N).
pub fn check_shard(k: u64, n: u64) -> Result<(), String> {
    if n == 0 || k == 0 || k > n {
        return Err(format!(
            "shard {k}/{n}: K is 1-based and at most N (1/{n} to {n}/{n}), N >= 1"
        ));
    }
    Ok(())
}

/// Parses `K/N` (1-based K), as `--shard` takes it.
pub fn parse_shard(text: &str) -> Result<(u64, u64), String> {
    let bad = || format!("{text:?}: expected K/N with 1 <= K <= N, e.g. 1/4");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let k = k.trim().parse::<u64>().map_err(|_| bad())?;
    let n = n.trim().parse::<u64>().map_err(|_| bad())?;
    check_shard(k, n).map_err(|_| bad())?;
    Ok((k, n))
}

/// FNV-1a-64 (hex) of the bytes of every file the campaign reads: the campaign file, then its
/// scenario's `base` chain from the top, then the scenario's IIP table file, each followed by
/// a zero byte. Shards of one campaign carry the same hash; a shard flown against a changed
/// base or table does not.
pub fn campaign_hash(campaign: &Campaign) -> Result<String, CampaignError> {
    let read = |p: &Path| {
        interfaces::host::files::read_input(p, interfaces::host::files::TOML_MAX_BYTES).map_err(
            |e| CampaignError {
                path: p.to_path_buf(),
                line: None,
                message: format!("cannot read: {e}"),
            },
        )
    };
    let scenario = crate::scenario::Scenario::load(&campaign.scenario)?;
    let mut files = vec![campaign.path.clone()];
    files.extend(campaign.dispersions_file.iter().cloned());
    files.extend(scenario.origins.chain.iter().cloned());
    files.extend(scenario.iip_table_path());
    let mut bytes = Vec::new();
    for f in &files {
        bytes.extend(read(f)?);
        bytes.push(0);
    }
    Ok(format!("{:016x}", fnv1a64(&bytes)))
}

/// `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardManifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// The campaign file, as given.
    pub campaign: String,
    /// [`campaign_hash`].
    pub campaign_hash: String,
    /// Runs of the whole campaign.
    pub runs: u64,
    /// Master seed.
    pub seed: u64,
    /// Arm names, in file order.
    pub arms: Vec<String>,
    /// This shard, 1-based.
    pub shard: u64,
    /// Shards in all.
    pub shards: u64,
    /// Rows written to this shard's runs.csv.
    pub rows: u64,
    /// Every run of the shard was flown (not interrupted).
    pub complete: bool,
}

impl ShardManifest {
    /// The manifest of shard (k, n) of `campaign` with these rows.
    pub fn new(
        campaign: &Campaign,
        campaign_hash: String,
        k: u64,
        n: u64,
        rows: u64,
        complete: bool,
    ) -> Self {
        Self {
            format: MANIFEST_FORMAT.into(),
            campaign: campaign.path.display().to_string(),
            campaign_hash,
            runs: campaign.runs,
            seed: campaign.seed,
            arms: campaign.arms.iter().map(|a| a.name.clone()).collect(),
            shard: k,
            shards: n,
            rows,
            complete,
        }
    }

    /// Writes the manifest to `path`.
    pub fn write(&self, path: &Path) -> Result<(), CampaignError> {
        let mut text = serde_json::to_string_pretty(self).map_err(|e| CampaignError {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot serialize: {e}"),
        })?;
        text.push('\n');
        crate::bench::out_dir::write_atomically(path, text.as_bytes()).map_err(|e| CampaignError {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot write: {e}"),
        })
    }

    /// Runs of shard `shard` of `shards` over `runs`.
    pub fn expected_runs(&self) -> u64 {
        (0..self.runs)
            .filter(|&run| in_shard(run, (self.shard, self.shards)))
            .count() as u64
    }
}

/// What a merge produced.
#[derive(Debug)]
pub struct Merged {
    /// Shards merged.
    pub shards: u64,
    /// Rows written.
    pub rows: u64,
    /// `DIR/runs.csv`.
    pub csv: PathBuf,
    /// `DIR/campaign.json`.
    pub json: PathBuf,
}

fn err(path: &Path, message: String) -> CampaignError {
    CampaignError {
        path: path.to_path_buf(),
        line: None,
        message,
    }
}

/// Merges the shards in `dir` into `dir/runs.csv` and `dir/campaign.json`.
pub fn merge(dir: &Path) -> Result<Merged, CampaignError> {
    // Held as a campaign holds its directory: no second merge, and no merge of a shard a live
    // campaign still flies (each shard's directory is held too, for the merge's length).
    let holder = format!("plant campaign merge pid {}", std::process::id());
    let lock = |d: &Path| {
        crate::bench::out_dir::DirLock::take(d, &holder)
            .map_err(|e| err(d, e.message().to_string()))
    };
    if !dir.is_dir() {
        return Err(err(dir, "not a directory".into()));
    }
    let _dir_lock = lock(dir)?;
    let entries = std::fs::read_dir(dir).map_err(|e| err(dir, format!("cannot read: {e}")))?;
    let mut found: Vec<(String, PathBuf)> = Vec::new();
    for e in entries {
        let e = e.map_err(|e| err(dir, format!("cannot read: {e}")))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("shard-") && e.path().is_dir() {
            found.push((name, e.path()));
        }
    }
    found.sort();
    if found.is_empty() {
        return Err(err(
            dir,
            "no shard directories (shard-K-of-N/, written by `plant campaign run --shard K/N \
             --out DIR`)"
                .into(),
        ));
    }
    let mut manifests: Vec<(PathBuf, ShardManifest)> = Vec::new();
    let mut _shard_locks = Vec::new();
    for (name, path) in &found {
        interrupted(dir)?;
        _shard_locks.push(lock(path)?);
        manifests.push(read_manifest(name, path)?);
    }
    let n = check_shards(dir, &manifests)?;
    let first = &manifests[0].1;

    let (header, rows) = read_rows(dir, &manifests, first, n)?;
    let csv_out = dir.join(RUNS_CSV);
    let werr = |e: csv::Error| err(&csv_out, format!("cannot write: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).map_err(werr)?;
    for rec in rows.values() {
        w.write_record(rec).map_err(werr)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| err(&csv_out, format!("cannot write: {}", e.error())))?;
    interrupted(dir)?;
    crate::bench::out_dir::write_atomically(&csv_out, &bytes)
        .map_err(|e| err(&csv_out, format!("cannot write: {e}")))?;
    merge_retained(dir, &manifests, first, n, &rows)?;
    let json = dir.join("campaign.json");
    super::stats::write_campaign_json(&csv_out, &json)?;
    Ok(Merged {
        shards: n,
        rows: rows.len() as u64,
        csv: csv_out,
        json,
    })
}

/// With shards that retained channels (each has its `retained.parquet`), assembles
/// `dir/retained.parquet` from their runs' retained rows in (run, arm index) order, as the
/// unsharded campaign does; removes a stale one otherwise.
fn merge_retained(
    dir: &Path,
    manifests: &[(PathBuf, ShardManifest)],
    first: &ShardManifest,
    n: u64,
    rows: &ShardRows,
) -> Result<(), CampaignError> {
    use super::retain::{PARQUET_FILE, parquet_channels, write_parquet};
    let out = dir.join(PARQUET_FILE);
    let files: Vec<PathBuf> = manifests
        .iter()
        .map(|(m, _)| m.with_file_name(PARQUET_FILE))
        .collect();
    let with = files.iter().filter(|f| f.exists()).count();
    if with == 0 {
        let _ = std::fs::remove_file(&out);
        return Ok(());
    }
    let mut channels: Option<(PathBuf, Vec<String>)> = None;
    for f in &files {
        if !f.exists() {
            return Err(err(
                f,
                "missing: the other shards retained channels (`[retain]`)".into(),
            ));
        }
        let these = parquet_channels(f)?;
        match &channels {
            Some((p, c)) if *c != these => {
                return Err(err(
                    f,
                    format!("channels {these:?} differ from {}'s {c:?}", p.display()),
                ));
            }
            Some(_) => {}
            None => channels = Some((f.clone(), these)),
        }
    }
    let channels = channels.map(|(_, c)| c).unwrap_or_default();
    let runs: Vec<(u64, String, PathBuf)> = rows
        .keys()
        .map(|&(run, a)| {
            let arm = first.arms.get(a).cloned().unwrap_or_default();
            let shard = dir.join(shard_dir_name(run % n + 1, n));
            let run_dir = shard.join("runs").join(super::row::run_name(run, &arm));
            (run, arm, run_dir)
        })
        .collect();
    interrupted(dir)?;
    write_parquet(&out, &channels, &runs)?;
    Ok(())
}

/// The rows of a campaign's shards, by (run, arm index): the unsharded campaign's order.
type ShardRows = BTreeMap<(u64, usize), csv::StringRecord>;

/// Refuses to go on once a signal is pending, before anything is written to `dir`.
fn interrupted(dir: &Path) -> Result<(), CampaignError> {
    interfaces::host::signals::pending().map_or(Ok(()), |sig| {
        Err(err(
            dir,
            format!(
                "interrupted by {}: nothing written",
                interfaces::host::signals::name(sig)
            ),
        ))
    })
}

/// The header and the rows of the shards' `runs.csv`, by (run, arm index): the headers equal,
/// each row in its shard, each (run, arm) once, all there.
fn read_rows(
    dir: &Path,
    manifests: &[(PathBuf, ShardManifest)],
    first: &ShardManifest,
    n: u64,
) -> Result<(csv::StringRecord, ShardRows), CampaignError> {
    let arm_index: BTreeMap<&str, usize> = first
        .arms
        .iter()
        .enumerate()
        .map(|(i, a)| (a.as_str(), i))
        .collect();
    let mut header: Option<(PathBuf, csv::StringRecord)> = None;
    let mut rows: BTreeMap<(u64, usize), csv::StringRecord> = BTreeMap::new();
    for (mpath, m) in manifests {
        interrupted(dir)?;
        let csv_path = mpath.with_file_name(RUNS_CSV);
        let mut r = csv::Reader::from_path(&csv_path)
            .map_err(|e| err(&csv_path, format!("cannot read: {e}")))?;
        let h = r
            .headers()
            .map_err(|e| err(&csv_path, format!("cannot read the header: {e}")))?
            .clone();
        match &header {
            None => header = Some((csv_path.clone(), h.clone())),
            Some((p, h0)) if *h0 != h => {
                return Err(err(
                    &csv_path,
                    format!("header differs from {}'s", p.display()),
                ));
            }
            Some(_) => {}
        }
        let mut count = 0u64;
        for (i, rec) in r.records().enumerate() {
            let line = i + 2;
            let at = |message: String| CampaignError {
                path: csv_path.clone(),
                line: Some(line),
                message,
            };
            let rec = rec.map_err(|e| at(format!("{e}")))?;
            let RunKey { run, arm, .. } = super::row::read_columns(&rec, &h).map_err(at)?;
            let a = *arm_index
                .get(arm.as_str())
                .ok_or_else(|| at(format!("arm {arm:?} is not an arm of the campaign")))?;
            if run >= m.runs || !in_shard(run, (m.shard, n)) {
                return Err(at(format!(
                    "run {run} does not belong to shard {}/{n} of {} runs",
                    m.shard, m.runs
                )));
            }
            if rows.insert((run, a), rec).is_some() {
                return Err(at(format!("run {run} arm {arm:?} twice")));
            }
            count += 1;
        }
        let expected = m.expected_runs() * m.arms.len() as u64;
        if count != expected || count != m.rows {
            return Err(err(
                &csv_path,
                format!(
                    "{count} rows, shard {}/{n} has {expected} (manifest: {})",
                    m.shard, m.rows
                ),
            ));
        }
    }
    let Some((_, header)) = header else {
        return Err(err(dir, "no shard runs.csv".into()));
    };
    Ok((header, rows))
}

/// The manifest of the shard in `path` (directory `name`): refused unless it is a finished
/// shard's, of the shard its directory names.
fn read_manifest(name: &str, path: &Path) -> Result<(PathBuf, ShardManifest), CampaignError> {
    let mpath = path.join(MANIFEST);
    let text =
        interfaces::host::files::read_input_text(&mpath, interfaces::host::files::TOML_MAX_BYTES)
            .map_err(|e| err(&mpath, format!("cannot read the shard manifest: {e}")))?;
    let m: ShardManifest = serde_json::from_str(&text)
        .map_err(|e| err(&mpath, format!("not a shard manifest: {e}")))?;
    if m.format != MANIFEST_FORMAT {
        return Err(err(
            &mpath,
            format!("format {:?}, expected {MANIFEST_FORMAT:?}", m.format),
        ));
    }
    check_shard(m.shard, m.shards).map_err(|e| err(&mpath, e))?;
    if *name != shard_dir_name(m.shard, m.shards) {
        return Err(err(
            &mpath,
            format!(
                "is the manifest of shard {}/{} but lies in {name}/",
                m.shard, m.shards
            ),
        ));
    }
    if !m.complete {
        return Err(err(
            &mpath,
            format!(
                "shard {}/{} did not finish ({} of {} rows): fly it again",
                m.shard,
                m.shards,
                m.rows,
                m.expected_runs() * m.arms.len() as u64
            ),
        ));
    }
    Ok((mpath, m))
}

/// Checks that `manifests` (non-empty) are the shards 1..N of one campaign, each once: N.
fn check_shards(dir: &Path, manifests: &[(PathBuf, ShardManifest)]) -> Result<u64, CampaignError> {
    let (first_path, first) = &manifests[0];
    for (path, m) in &manifests[1..] {
        let describe = |m: &ShardManifest| {
            [
                (
                    m.campaign_hash.clone(),
                    format!("campaign hash {} (file {})", m.campaign_hash, m.campaign),
                ),
                (m.shards.to_string(), format!("{} shards", m.shards)),
                (
                    format!("{} {}", m.runs, m.seed),
                    format!("runs {}, seed {}", m.runs, m.seed),
                ),
                (format!("{:?}", m.arms), format!("arms {:?}", m.arms)),
            ]
        };
        let (this, there) = (describe(m), describe(first));
        if let Some(i) = (0..this.len()).find(|&i| this[i].0 != there[i].0) {
            return Err(err(
                path,
                format!(
                    "not a shard of the campaign of {}: {} here, {} there",
                    first_path.display(),
                    this[i].1,
                    there[i].1
                ),
            ));
        }
    }
    let n = first.shards;
    let mut by_k: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    for (path, m) in manifests {
        if let Some(other) = by_k.insert(m.shard, path) {
            return Err(err(
                path,
                format!("shard {}/{n} twice (also {})", m.shard, other.display()),
            ));
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| k.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(err(
            dir,
            format!(
                "shard{} {} of {n} missing (found {})",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", "),
                by_k.keys()
                    .map(|k| k.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }

    Ok(n)
}
