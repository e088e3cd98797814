//! Options of `plant run` ([`RunOptions`]: the command line, flattened into `plant run`, and
//! what a campaign or the fault matrix sets for its runs) and their checks.

use std::path::{Path, PathBuf};

use super::error::RunError;
use super::out_dir::{LOCK_FILE, RUN_OUTPUTS, refuse_overlaps};
use crate::scenario::{GuidanceName, IgnitionName, Scenario};

/// What flies the scenario (`--fsw-target`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum FswTarget {
    // The variants carry no doc comment: clap would print it in `plant run --help`.
    #[default]
    Host,
    Qemu,
}

/// How the host flight program is reached (`--transport`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum FswTransport {
    // The variants carry no doc comment: clap would print it in `plant run --help`.
    #[default]
    Ipc,
    InProcess,
}

impl FswTransport {
    /// Its name in `summary.json` (`transport`).
    pub fn summary_name(self) -> &'static str {
        match self {
            Self::Ipc => "ipc",
            Self::InProcess => "in_process",
        }
    }
}

/// The flight program's target: the host fsw, or the firmware under QEMU.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct TargetChoice {
    /// What flies the scenario: `host` (the fsw process over iceoryx2) or `qemu` (processor
    /// in the loop: the Cortex-M4F firmware under qemu-system-arm -M mps2-an386, over a
    /// byte stream, in lockstep; summary.json `target` has its instruction counts).
    #[arg(long, value_name = "host|qemu", default_value = "host")]
    pub fsw_target: FswTarget,
    /// Firmware image for --fsw-target qemu (default:
    /// firmware/target/thumbv7em-none-eabihf/release/fsw-firmware of this workspace).
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,
}

impl TargetChoice {
    /// The processor-in-the-loop target: QEMU flies the firmware.
    pub fn is_qemu(&self) -> bool {
        self.fsw_target == FswTarget::Qemu
    }
}

/// Options of `plant run` (the doc comments are its `--help`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunOptions {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Output directory (default runs/<timestamp>-<pid>). Refused when it already holds a
    /// run (summary.json or telemetry.csv) unless --force, or when another run holds it.
    #[arg(long = "out", value_name = "OUT")]
    pub out_dir: Option<PathBuf>,
    /// Overwrite the run already in --out.
    #[arg(long)]
    pub force: bool,
    /// Pace both processes on the wall clock instead of lockstep.
    #[arg(long)]
    pub realtime: bool,
    /// Stop after this much simulated time, s (finite, at least one minor cycle; at most the
    /// scenario's run.max_duration_s, which caps it).
    #[arg(long = "duration", value_name = "S", value_parser = parse_duration_s, allow_hyphen_values = true)]
    pub duration_s: Option<f64>,
    /// Random seed (sensor noise); default from the scenario.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Wait for an fsw started by hand (`fsw --run-id ID`).
    #[arg(long)]
    pub attach: bool,
    /// Run id used in the iceoryx2 service names (1-32 characters of A-Z a-z 0-9 _ -).
    #[arg(long)]
    pub run_id: Option<String>,
    /// Path of the fsw binary (default: next to plant).
    #[arg(long = "fsw", value_name = "FSW")]
    pub fsw_exe: Option<PathBuf>,
    /// Busy-poll the link (fastest lockstep; uses a core per process).
    #[arg(long)]
    pub spin: bool,
    /// Lockstep waits block on the event at once (no CPU spent waiting; slower than the
    /// default, which spins up to 60 us before it blocks).
    #[arg(long)]
    pub block: bool,
    /// Pin processes to CPUs (lockstep: both on CPU 0; real time: bench 0, fsw 1).
    #[arg(long)]
    pub pin: bool,
    /// Lockstep: the bench and the fsw on a CPU each even when another process is running
    /// (by default they then share the CPU the bench starts on, the telemetry written from
    /// the other; on an idle machine they have a CPU each).
    #[arg(long)]
    pub spread: bool,
    /// Real time at normal priority (SCHED_OTHER, no memory lock) for both processes,
    /// instead of SCHED_FIFO (bench 50, fsw 60).
    #[arg(long)]
    pub sched_other: bool,
    /// Record the frames sent to the fsw (parameter table, sensor frames) into FILE.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Fly this guidance instead of the scenario's (`baseline` or `paper`).
    #[arg(long, value_parser = parse_guidance)]
    pub guidance: Option<GuidanceName>,
    /// Fly this ignition instead of the scenario's (`time` or `iip`).
    #[arg(long, value_parser = parse_ignition)]
    pub ignition: Option<IgnitionName>,
    /// The host fsw or the firmware under QEMU (processor in the loop).
    #[command(flatten)]
    pub target: TargetChoice,
    /// How the host fsw is reached: `ipc` (its own process, over iceoryx2) or `in-process`
    /// (stepped in this process in lockstep, every frame still encoded and checked; the same
    /// telemetry.csv and summary.json, apart from pids, wall time, timing and `transport`).
    #[arg(long, value_name = "ipc|in-process", default_value = "ipc")]
    pub transport: FswTransport,
    /// Lockstep: the CPU the bench and the fsw share (default: none on an idle machine, else
    /// the one the bench runs on); a campaign gives each of its parallel runs its own.
    #[arg(skip)]
    pub cpu: Option<usize>,
    /// Print no warning about the scenario (a campaign's runs: a dispersed plant differs
    /// from the design the flight program flies by construction); `summary.json` still says
    /// `gains_match_analysis`.
    #[arg(skip)]
    pub quiet: bool,
    /// No `telemetry.csv`: the rows are not formatted nor written. For the runs of a campaign
    /// (or the fault matrix) that nobody keeps the telemetry of; `summary.json` is the same.
    #[arg(skip)]
    pub discard_telemetry: bool,
    /// Channels kept in memory at a lower rate, whether or not `telemetry.csv` is written (a
    /// campaign's `[retain]`); none: nothing kept.
    #[arg(skip)]
    pub retain: Option<super::telemetry_log::Retention>,
}

/// `--duration`: a finite number of seconds > 0 (the run checks it against the minor cycle).
fn parse_duration_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "{s}: allowed a finite number of seconds > 0 (at least one minor cycle)"
        )),
    }
}

fn parse_guidance(s: &str) -> Result<GuidanceName, String> {
    match s {
        "baseline" => Ok(GuidanceName::Baseline),
        "paper" => Ok(GuidanceName::Paper),
        other => Err(format!("{other}: expected baseline or paper")),
    }
}

fn parse_ignition(s: &str) -> Result<IgnitionName, String> {
    match s {
        "time" => Ok(IgnitionName::Time),
        "iip" => Ok(IgnitionName::Iip),
        other => Err(format!("{other}: expected time or iip")),
    }
}

/// Checks the options that need no scenario: nothing is created before they pass.
pub fn check_options(opts: &RunOptions) -> Result<(), RunError> {
    if let Some(id) = &opts.run_id
        && !interfaces::ipc::valid_run_id(id)
    {
        return Err(RunError::Usage(format!(
            "--run-id {:?}: {}",
            interfaces::host::files::shown_str(id),
            interfaces::ipc::RUN_ID_RULE
        )));
    }
    if let Some(d) = opts.duration_s
        && !(d.is_finite() && d > 0.0)
    {
        return Err(RunError::Usage(format!(
            "--duration {d}: allowed a finite number of seconds > 0"
        )));
    }
    check_waiting(opts)?;
    check_target(opts)?;
    check_transport(opts)
}

/// Options that need the flight program in a process of its own, refused in-process.
fn check_transport(opts: &RunOptions) -> Result<(), RunError> {
    if opts.transport != FswTransport::InProcess {
        return Ok(());
    }
    let conflict = [
        (opts.realtime, "--realtime"),
        (opts.attach, "--attach"),
        (opts.spin, "--spin"),
        (opts.block, "--block"),
        (opts.pin, "--pin"),
        (opts.spread, "--spread"),
        (opts.fsw_exe.is_some(), "--fsw"),
        (opts.target.is_qemu(), "--fsw-target qemu"),
    ];
    match conflict.iter().find(|(on, _)| *on) {
        Some((_, name)) => Err(RunError::Usage(format!(
            "{name} has no use with --transport in-process (the flight program is stepped in \
             the bench's process, in lockstep; --transport ipc gives it a process of its own)"
        ))),
        None => Ok(()),
    }
}

/// How the processes wait and where they run: choices that exclude each other.
fn check_waiting(opts: &RunOptions) -> Result<(), RunError> {
    if opts.spin && opts.block {
        return Err(RunError::Usage(
            "--spin and --block are opposite ways to wait: choose one".into(),
        ));
    }
    if opts.spin && opts.pin && !opts.realtime {
        return Err(RunError::Usage(
            "--spin with --pin would make both processes spin on one CPU: choose one".into(),
        ));
    }
    if opts.spread && (opts.realtime || opts.spin || opts.pin) {
        return Err(RunError::Usage(
            "--spread is a lockstep placement of its own: it has no use with --realtime, --spin or --pin"
                .into(),
        ));
    }
    if opts.sched_other && !opts.realtime {
        return Err(RunError::Usage(
            "--sched-other has no use without --realtime (lockstep runs at normal priority)".into(),
        ));
    }
    Ok(())
}

/// What flies the scenario: options of the host fsw refused with the QEMU target.
fn check_target(opts: &RunOptions) -> Result<(), RunError> {
    if opts.target.is_qemu() {
        let conflict = [
            (opts.realtime, "--realtime"),
            (opts.attach, "--attach"),
            (opts.spin, "--spin"),
            (opts.pin, "--pin"),
            (opts.fsw_exe.is_some(), "--fsw"),
        ];
        if let Some((_, name)) = conflict.iter().find(|(on, _)| *on) {
            return Err(RunError::Usage(format!(
                "{name} has no use with --fsw-target qemu (the firmware flies in lockstep, under QEMU)"
            )));
        }
    }
    if opts.attach && opts.fsw_exe.is_some() {
        return Err(RunError::Usage(
            "--fsw has no use with --attach (the flight program is started by hand)".into(),
        ));
    }
    Ok(())
}

/// Refuses (exit 2) an output of the run that is one of its inputs (the scenario's files, the
/// flight program) or another of its outputs (`--record` into the output directory's files).
pub fn check_outputs(
    opts: &RunOptions,
    scenario: &Scenario,
    out_dir: &Path,
    programs: [&Option<PathBuf>; 2],
) -> Result<(), RunError> {
    let out_files: Vec<PathBuf> = RUN_OUTPUTS
        .iter()
        .chain([&LOCK_FILE])
        .map(|f| out_dir.join(f))
        .collect();
    let mut outputs: Vec<(&str, &Path)> = opts
        .record
        .iter()
        .map(|p| ("--record", p.as_path()))
        .collect();
    outputs.extend(out_files.iter().map(|p| ("the run's output", p.as_path())));
    let read = scenario.input_files();
    let mut inputs: Vec<(&str, &Path)> = vec![("the scenario", opts.scenario.as_path())];
    inputs.extend(read.iter().map(|(what, p)| (*what, p.as_path())));
    inputs.extend(
        programs
            .into_iter()
            .flatten()
            .map(|p| ("the flight program", p.as_path())),
    );
    refuse_overlaps(&outputs, &inputs).map_err(RunError::Usage)
}

/// The scenario of the run with the command line's overrides, checked against `--duration`.
pub fn load_scenario(opts: &RunOptions) -> Result<Scenario, RunError> {
    let mut scenario =
        Scenario::load(&opts.scenario).map_err(|e| RunError::Usage(e.to_string()))?;
    if opts.guidance.is_some() || opts.ignition.is_some() {
        scenario = scenario
            .with_overrides(opts.guidance, opts.ignition)
            .map_err(|e| RunError::Usage(e.to_string()))?;
    }
    if let Some(d) = opts.duration_s
        && d < scenario.fsw.minor_cycle_s
    {
        return Err(RunError::Usage(format!(
            "--duration {d}: shorter than one minor cycle of {}; allowed [{}, {}] s",
            opts.scenario.display(),
            scenario.fsw.minor_cycle_s,
            scenario.run.max_duration_s
        )));
    }
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_options_are_refused_before_anything_is_created() {
        let bad = |o: RunOptions| check_options(&o).err().map(|e| (e.code(), e.to_string()));
        let base = RunOptions::default;
        for d in [-5.0, 0.0, f64::NAN, f64::INFINITY] {
            let (code, msg) = bad(RunOptions {
                duration_s: Some(d),
                ..base()
            })
            .expect("refused");
            assert_eq!(code, 2);
            assert!(
                msg.contains("--duration") && msg.contains("allowed"),
                "{msg}"
            );
        }
        for id in ["a b", "-x", "--help"] {
            let (code, msg) = bad(RunOptions {
                run_id: Some(id.into()),
                ..base()
            })
            .expect("refused");
            assert_eq!(code, 2);
            assert!(msg.contains("--run-id"), "{msg}");
        }
        for other in [
            RunOptions {
                realtime: true,
                ..base()
            },
            RunOptions {
                spin: true,
                ..base()
            },
            RunOptions {
                pin: true,
                ..base()
            },
        ] {
            let (code, msg) = bad(RunOptions {
                spread: true,
                ..other
            })
            .expect("refused");
            assert_eq!(code, 2);
            assert!(msg.contains("--spread"), "{msg}");
        }
        let qemu = TargetChoice {
            fsw_target: FswTarget::Qemu,
            firmware: None,
        };
        let (code, msg) = bad(RunOptions {
            realtime: true,
            target: qemu,
            ..base()
        })
        .expect("refused");
        assert_eq!(code, 2);
        assert!(msg.contains("--realtime") && msg.contains("qemu"), "{msg}");
        assert!(bad(base()).is_none(), "the defaults are a valid run");
    }

    #[test]
    fn options_of_a_second_process_are_refused_in_process() {
        let bad = |o: RunOptions| check_options(&o).err().map(|e| (e.code(), e.to_string()));
        let base = RunOptions::default;
        let in_process = || RunOptions {
            transport: FswTransport::InProcess,
            ..base()
        };
        let qemu = TargetChoice {
            fsw_target: FswTarget::Qemu,
            firmware: None,
        };
        for (name, opts) in [
            (
                "--realtime",
                RunOptions {
                    realtime: true,
                    ..in_process()
                },
            ),
            (
                "--attach",
                RunOptions {
                    attach: true,
                    ..in_process()
                },
            ),
            (
                "--spin",
                RunOptions {
                    spin: true,
                    ..in_process()
                },
            ),
            (
                "--block",
                RunOptions {
                    block: true,
                    ..in_process()
                },
            ),
            (
                "--pin",
                RunOptions {
                    pin: true,
                    ..in_process()
                },
            ),
            (
                "--spread",
                RunOptions {
                    spread: true,
                    ..in_process()
                },
            ),
            (
                "--fsw",
                RunOptions {
                    fsw_exe: Some("fsw".into()),
                    ..in_process()
                },
            ),
            (
                "--fsw-target qemu",
                RunOptions {
                    target: qemu,
                    ..in_process()
                },
            ),
        ] {
            let (code, msg) = bad(opts).expect("refused");
            assert_eq!(code, 2);
            assert!(
                msg.starts_with(name) && msg.contains("--transport in-process"),
                "{msg}"
            );
        }
        assert!(
            bad(in_process()).is_none(),
            "in-process lockstep is a valid run"
        );
    }
}
