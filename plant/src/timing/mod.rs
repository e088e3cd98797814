//! `plant timing`: the real-time mode qualified by a suite, not by one run (DESIGN §13).
//!
//! Each configuration (a load on CPU 1 from `stress-ng`, or none; the processes pinned or not;
//! SCHED_FIFO or normal priority) flies the scenario in real time for a set duration, with
//! `cyclictest` beside it as the platform's reference, and the same flight is flown once in
//! lockstep for the mission outcome the real-time ones must equal. Per configuration: wake-up
//! lateness, compute time and frame age (p50, p99, p99.9, max, from the fsw's own measure in
//! its telemetry), overruns, stale and rejected frames, the stalls seen and the cycles lost to
//! them (from the run's `timing.csv`), and the outcome against the lockstep one. Written to
//! `DIR/timing.json`, `DIR/timing.md` and the figures of [`plot`]; each run in `DIR/<name>/`.

pub mod load;
pub mod plot;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde::Serialize;

use load::{CyclictestResult, Load};

use crate::bench::judge::PercentilesUs;
use crate::bench::summary::{Summary, TIMING_FILE};

/// One configuration of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Config {
    /// Name (the run's directory).
    pub name: &'static str,
    /// What loads CPU 1.
    pub load: Load,
    /// `--pin`: the bench on CPU 0, the fsw on CPU 1.
    pub pinned: bool,
    /// SCHED_FIFO (bench 50, fsw 60) and memory locked; else normal priority (`--sched-other`).
    pub fifo: bool,
}

/// The configurations, in the order they fly.
pub const CONFIGS: [Config; 7] = [
    Config {
        name: "idle",
        load: Load::Idle,
        pinned: false,
        fifo: true,
    },
    Config {
        name: "idle-pinned",
        load: Load::Idle,
        pinned: true,
        fifo: true,
    },
    Config {
        name: "idle-sched-other",
        load: Load::Idle,
        pinned: false,
        fifo: false,
    },
    Config {
        name: "cpu",
        load: Load::Cpu,
        pinned: false,
        fifo: true,
    },
    Config {
        name: "cpu-pinned",
        load: Load::Cpu,
        pinned: true,
        fifo: true,
    },
    Config {
        name: "cache-pinned",
        load: Load::Cache,
        pinned: true,
        fifo: true,
    },
    Config {
        name: "io-pinned",
        load: Load::Io,
        pinned: true,
        fifo: true,
    },
];

/// The configurations named in `list` (comma-separated), or all.
pub fn select(list: Option<&str>) -> Result<Vec<Config>, String> {
    let Some(list) = list else {
        return Ok(CONFIGS.to_vec());
    };
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let c = CONFIGS.iter().find(|c| c.name == name).ok_or_else(|| {
            format!(
                "--configs: no configuration {name:?} (allowed: {})",
                CONFIGS
                    .iter()
                    .map(|c| c.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        if !out.contains(c) {
            out.push(*c);
        }
    }
    if out.is_empty() {
        return Err("--configs: no configuration named".into());
    }
    Ok(out)
}

/// The stalls a run saw, from its `timing.csv`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Stalls {
    /// Maximal runs of cycles the bench flew on telemetry older than the previous cycle's, or
    /// in which the fsw woke more than a minor cycle late.
    pub stalls: u64,
    /// Cycles the bench flew without the previous cycle's telemetry (the fsw's answer late or
    /// lost): what the stalls cost.
    pub cycles_lost: u64,
    /// The longest stall, cycles.
    pub longest_cycles: u64,
}

/// One configuration's result.
#[derive(Debug, Clone, Serialize)]
pub struct ConfigResult {
    /// The configuration.
    pub config: Config,
    /// Real time flown, s (simulated = wall).
    pub duration_s: f64,
    /// Minor cycles flown.
    pub cycles: u64,
    /// fsw wake-up lateness after its deadline, µs (null when the run wrote none).
    pub wake_lateness_us: Option<PercentilesUs>,
    /// fsw compute time of a minor cycle, µs.
    pub compute_us: Option<PercentilesUs>,
    /// Age of the sensor frame the fsw used, µs.
    pub frame_age_us: Option<PercentilesUs>,
    /// Deadlines the fsw skipped (it was late by more than a cycle).
    pub overruns: u64,
    /// Sensor frames the fsw found stale.
    pub stale_frames: u64,
    /// Frames rejected, both sides.
    pub frames_rejected: u64,
    /// Stalls and the cycles they cost.
    pub stalls: Stalls,
    /// `summary.json` `outcome` and `final_mode`.
    pub outcome: String,
    /// Final flight mode.
    pub final_mode: String,
    /// Whether outcome, final mode and impact verdict equal the lockstep run's.
    pub same_as_lockstep: bool,
    /// cyclictest on both CPUs over the same time (null if it did not run).
    pub cyclictest: Option<CyclictestResult>,
}

/// `timing.json`.
#[derive(Debug, Clone, Serialize)]
pub struct TimingReport {
    /// Format tag.
    pub format: String,
    /// Scenario flown.
    pub scenario: String,
    /// Duration of each flight, s.
    pub duration_s: f64,
    /// `uname -r` and the CPUs seen.
    pub machine: String,
    /// The lockstep run's outcome and final mode.
    pub lockstep_outcome: String,
    /// The lockstep run's final mode.
    pub lockstep_final_mode: String,
    /// Per configuration.
    pub configs: Vec<ConfigResult>,
}

/// `summary.json` `timing` percentiles, as the run wrote them.
/// Stalls of a `timing.csv`: `cycle, t_s, fsw_cycle, wake_lateness_us, ...`.
pub fn stalls_of(timing_csv: &str, period_us: f64) -> Stalls {
    let mut s = Stalls::default();
    let mut run = 0u64;
    for line in timing_csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok());
        let (Some(cycle), Some(fsw_cycle), Some(late)) = (num(0), num(2), num(3)) else {
            continue;
        };
        let lost = fsw_cycle + 1.0 < cycle;
        if lost {
            s.cycles_lost += 1;
        }
        if lost || late > period_us {
            run += 1;
        } else if run > 0 {
            s.stalls += 1;
            s.longest_cycles = s.longest_cycles.max(run);
            run = 0;
        }
    }
    if run > 0 {
        s.stalls += 1;
        s.longest_cycles = s.longest_cycles.max(run);
    }
    s
}

/// Flies `plant run` as a child (its own process: real time makes it SCHED_FIFO).
fn fly(scenario: &Path, out: &Path, duration_s: f64, extra: &[&str]) -> Result<Summary, String> {
    let me = std::env::current_exe().map_err(|e| format!("the plant binary: {e}"))?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let log = interfaces::host::files::create_output(&out.join("plant.log"))
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let log2 = log
        .try_clone()
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let status = Command::new(me)
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("--force")
        .arg("--duration")
        .arg(format!("{duration_s}"))
        .args(extra)
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log2)
        .status()
        .map_err(|e| format!("cannot start plant run: {e}"))?;
    // A run that ends with a fault is a result of the suite (its summary says which).
    let summary = Summary::read(out);
    match (summary, status.code()) {
        (Ok(s), _) => Ok(s),
        (Err(e), code) => Err(format!(
            "plant run {extra:?} ended ({code:?}) without a summary: {e} (see {})",
            out.join("plant.log").display()
        )),
    }
}

fn machine() -> String {
    let kernel = Command::new("uname")
        .arg("-r")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("Linux {kernel}, {cpus} CPUs")
}

/// Runs the suite: `configs` each for `duration_s` of real time on `scenario`, into `out`.
pub fn run_suite(
    scenario: &Path,
    configs: &[Config],
    duration_s: f64,
    out: &Path,
    mut progress: impl FnMut(&str),
) -> Result<TimingReport, String> {
    load::ensure_tools()?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let scratch = load::scratch_dir(out);
    std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    progress(&format!("lockstep reference, {duration_s} s of flight"));
    let lockstep = fly(scenario, &out.join("lockstep"), duration_s, &[])?;
    let period_us = 1e6 * (lockstep.sim_time_s / f64::from(lockstep.cycles).max(1.0));
    let verdict = |s: &Summary| (s.outcome, s.final_mode.clone(), s.impact_in_window);
    let reference = verdict(&lockstep);
    let mut results = Vec::new();
    for c in configs {
        progress(&format!(
            "{}: {} load on CPU 1, {}, {}, {duration_s} s in real time",
            c.name,
            c.load.name(),
            if c.pinned { "pinned" } else { "not pinned" },
            if c.fifo { "SCHED_FIFO" } else { "SCHED_OTHER" }
        ));
        let dir = out.join(c.name);
        let _stress = load::start_load(c.load, duration_s, &scratch)?;
        let ct_json = dir.join("cyclictest.json");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let cyclictest = load::start_cyclictest(duration_s, period_us.round() as u64, &ct_json)?;
        let mut extra = vec!["--realtime"];
        if c.pinned {
            extra.push("--pin");
        }
        if !c.fifo {
            extra.push("--sched-other");
        }
        let summary = fly(scenario, &dir, duration_s, &extra)?;
        let ct_done = cyclictest.wait(std::time::Duration::from_secs(30));
        let ct = if ct_done {
            load::read_cyclictest(&ct_json).ok()
        } else {
            None
        };
        let timing = &summary.timing;
        let csv = std::fs::read_to_string(dir.join(TIMING_FILE)).unwrap_or_default();
        results.push(ConfigResult {
            config: *c,
            duration_s: summary.sim_time_s,
            cycles: u64::from(summary.cycles),
            wake_lateness_us: timing.wake_lateness_us,
            compute_us: Some(timing.fsw_cycle_compute_us),
            frame_age_us: timing.frame_age_us,
            overruns: u64::from(timing.overruns.unwrap_or(0)),
            stale_frames: u64::from(timing.stale_frames.unwrap_or(0)),
            frames_rejected: u64::from(summary.frames_rejected),
            stalls: stalls_of(&csv, period_us),
            outcome: summary.outcome.to_string(),
            final_mode: summary.final_mode.clone(),
            same_as_lockstep: verdict(&summary) == reference,
            cyclictest: ct,
        });
    }
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(TimingReport {
        format: "plant-timing-1".into(),
        scenario: scenario.display().to_string(),
        duration_s,
        machine: machine(),
        lockstep_outcome: reference.0.to_string(),
        lockstep_final_mode: reference.1,
        configs: results,
    })
}

/// `timing.md`: one row per configuration.
pub fn markdown(r: &TimingReport) -> String {
    let mut s = format!(
        "# Real-time timing: {} for {} s per configuration ({})\n\n\
         Lockstep reference: `{}`, final mode `{}`. Lateness, compute and frame age are the \
         fsw's own measures, µs p50 / p99 / p99.9 / max; cyclictest on both CPUs (SCHED_FIFO \
         80, the minor cycle's period) beside each run.\n\n\
         | configuration | lateness | compute | frame age | overruns | stale | rejected | stalls (cycles lost) | outcome = lockstep | cyclictest |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        r.scenario, r.duration_s, r.machine, r.lockstep_outcome, r.lockstep_final_mode
    );
    let sp = |x: &Option<PercentilesUs>| {
        x.map_or("-".to_string(), |x| {
            format!(
                "{:.0} / {:.0} / {:.0} / {:.0}",
                x.p50, x.p99, x.p99_9, x.max
            )
        })
    };
    for c in &r.configs {
        let ct = c.cyclictest.as_ref().map_or("-".to_string(), |t| {
            format!(
                "{:.0} / {:.0} / {:.0} / {:.0}",
                t.p50_us, t.p99_us, t.p99_9_us, t.max_us
            )
        });
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} |\n",
            c.config.name,
            sp(&c.wake_lateness_us),
            sp(&c.compute_us),
            sp(&c.frame_age_us),
            c.overruns,
            c.stale_frames,
            c.frames_rejected,
            c.stalls.stalls,
            c.stalls.cycles_lost,
            if c.same_as_lockstep { "yes" } else { "**no**" },
            ct
        ));
    }
    s
}

/// Writes `timing.json`, `timing.md` and the figures into `out`; returns their paths.
pub fn write_report(r: &TimingReport, out: &Path) -> Result<Vec<PathBuf>, String> {
    let json = out.join("timing.json");
    let text = serde_json::to_string_pretty(r).map_err(|e| e.to_string())?;
    interfaces::host::files::write_output(&json, text + "\n")
        .map_err(|e| format!("{}: {e}", json.display()))?;
    let md = out.join("timing.md");
    interfaces::host::files::write_output(&md, markdown(r))
        .map_err(|e| format!("{}: {e}", md.display()))?;
    let mut paths = vec![json, md];
    paths.extend(plot::draw(r, out)?);
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stalls_are_runs_of_late_or_lost_cycles() {
        // Period 20 ms. Cycles 3-4: flown on old telemetry (lost); cycle 7: the fsw woke 25 ms
        // late; the rest on time.
        let csv = "cycle,t_s,fsw_cycle,wake_lateness_us,compute_us,frame_age_us\n\
                   1,0.02,0,5,3,2000\n2,0.04,1,5,3,2000\n3,0.06,1,5,3,2000\n\
                   4,0.08,1,5,3,2000\n5,0.1,4,5,3,2000\n6,0.12,5,5,3,2000\n\
                   7,0.14,6,25000,3,2000\n8,0.16,7,5,3,2000\n";
        let s = stalls_of(csv, 20_000.0);
        assert_eq!(
            s,
            Stalls {
                stalls: 2,
                cycles_lost: 2,
                longest_cycles: 2
            }
        );
        assert_eq!(stalls_of("header\n", 20_000.0), Stalls::default());
    }

    #[test]
    fn configurations_are_chosen_by_name() {
        assert_eq!(select(None).expect("all").len(), CONFIGS.len());
        let two = select(Some("cpu-pinned, idle")).expect("two");
        assert_eq!(
            two.iter().map(|c| c.name).collect::<Vec<_>>(),
            ["cpu-pinned", "idle"]
        );
        let e = select(Some("idle,bogus")).expect_err("refused");
        assert!(e.contains("\"bogus\"") && e.contains("idle-pinned"), "{e}");
    }
}
