//! `plant run`: boots the flight program, uploads its table, steps it in lockstep or real time
//! against the plant, logs and judges the run, and shuts the flight program down (DESIGN §2).

// The link's frame filters hand unmatched frames back by value (`Err(Incoming)`): a large
// variant, on purpose, since they are moved once per frame and never stored.
#![allow(clippy::result_large_err)]

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use interfaces::host::{
    allowed_cpus, current_cpu, enter_realtime, monotonic_ns, pin_to_cpu, sleep_until_ns,
};
use interfaces::{
    ActuatorFrame, ControlMessage, FlightMode, FswTelemetry, ParamTable, SensorFrame,
};

use super::fsw_process::{FswProcess, locate_fsw};
use super::judge::Judge;
use super::link::{BenchLink, HUNG_PEER_TIMEOUT, Incoming, LinkFault};
use super::out_dir::{
    LOCK_FILE, OutDir, RUN_OUTPUTS, RunIdLock, SUMMARY_FILE, TARGET_CONSOLE_FILE, TELEMETRY_FILE,
    TIMING_FILE,
};
use super::stream_link::{StreamLink, StreamPaths};
use super::summary::{GncFigures, Impacts, Orbits, RunResult, Summary};
use super::target::{TargetReport, locate_firmware, parse_report, spawn_qemu};
use super::telemetry_log::{RowValues, TelemetryLog, tether_angle_rad};
use crate::scenario::{GuidanceName, IgnitionName, Scenario};
use crate::sim::dynamics::state::{AVUM, DEBRIS};
use crate::sim::dynamics::{HeldCommands, World};
use crate::sim::faults::{FaultInjector, SensorBus};
use crate::sim::initial::initial_world;
use crate::sim::reentry::{
    OrbitFate, PointMass, ReentryConfig, impact_report, orbit_fate, propagate, surface_distance_m,
};
use crate::sim::sensors::{EquipmentEcho, Sensors};
use interfaces::host::signals as interrupt;

/// The processor-in-the-loop target of `plant run --fsw-target qemu`.
#[derive(Debug, Clone, Default)]
pub struct TargetChoice {
    /// The firmware image (default: `firmware/target/...` of this workspace).
    pub firmware: Option<PathBuf>,
}

/// Options of `plant run`.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Output directory (default `runs/<timestamp>`).
    pub out_dir: Option<PathBuf>,
    /// Overwrite an output directory that already holds a run.
    pub force: bool,
    /// Real-time pacing instead of lockstep.
    pub realtime: bool,
    /// Stop after this much simulated time, s.
    pub duration_s: Option<f64>,
    /// Random seed (overrides the scenario's).
    pub seed: Option<u64>,
    /// Wait for an fsw started by hand.
    pub attach: bool,
    /// Run id (default: made from the pid and the clock).
    pub run_id: Option<String>,
    /// Path of the fsw binary.
    pub fsw_exe: Option<PathBuf>,
    /// Busy-poll the link instead of blocking (both processes).
    pub spin: bool,
    /// Lockstep waits block at once, without the bounded spin first (both processes).
    pub block: bool,
    /// Pin the bench to CPU 0 and the fsw to CPU 1 (real time) or both to CPU 0 (lockstep).
    pub pin: bool,
    /// Lockstep: the bench and the fsw on a CPU each, even on a busy machine
    /// ([`lockstep_cpu`]).
    pub spread: bool,
    /// Lockstep: the CPU the bench and the fsw share (default: none on an idle machine, else
    /// the one the bench runs on); a campaign gives each of its parallel runs its own.
    pub cpu: Option<usize>,
    /// Real time at normal priority (SCHED_OTHER, no memory lock), both processes, instead of
    /// SCHED_FIFO.
    pub sched_other: bool,
    /// Record every frame sent to the fsw into this file (replay input for the firmware).
    pub record: Option<PathBuf>,
    /// Fly this guidance instead of the scenario's `[fsw] guidance`.
    pub guidance: Option<GuidanceName>,
    /// Fly this ignition instead of the scenario's `[fsw] ignition`.
    pub ignition: Option<IgnitionName>,
    /// Fly the firmware under QEMU instead of the host fsw (processor in the loop).
    pub target: Option<TargetChoice>,
    /// Print no warning about the scenario (a campaign's runs: a dispersed plant differs
    /// from the design the flight program flies by construction); `summary.json` still says
    /// `gains_match_analysis`.
    pub quiet: bool,
}

/// Exit codes of `plant run`, one per [`RunError`] variant (`plant --help` and the README list
/// them).
pub mod exit_code {
    /// Bad command line, scenario, run id or output directory; nothing was started.
    pub const USAGE: u8 = 2;
    /// The flight program died, went silent, or the link failed.
    pub const PEER_FAULT: u8 = 3;
    /// The flight program refused the parameter table.
    pub const TABLE_REFUSED: u8 = 4;
    /// An output (telemetry, summary, recording, output directory) could not be written.
    pub const OUTPUT_IO: u8 = 5;
    /// The simulation diverged (a state became non-finite).
    pub const PHYSICS: u8 = 6;
    /// Stopped by a signal: 128 + its number (130 SIGINT, 143 SIGTERM).
    pub const SIGNAL_BASE: u8 = 128;
}

/// Why a run did not complete; each variant has its own exit code ([`exit_code`]).
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// Bad command line, scenario, run id or output directory (2).
    Usage(String),
    /// The flight program died, stopped answering, or the link failed (3).
    PeerFault(String),
    /// The flight program refused the parameter table (4).
    TableRefused(String),
    /// An output could not be written (5).
    OutputIo(String),
    /// The simulation diverged: the message names the state and the time (6).
    Physics(String),
    /// SIGINT or SIGTERM (128 + signal).
    Interrupted {
        /// Signal number.
        signal: i32,
        /// What was stopped where.
        message: String,
    },
}

/// The former name of [`RunError`].
pub type BenchError = RunError;

impl RunError {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            Self::Usage(_) => exit_code::USAGE,
            Self::PeerFault(_) => exit_code::PEER_FAULT,
            Self::TableRefused(_) => exit_code::TABLE_REFUSED,
            Self::OutputIo(_) => exit_code::OUTPUT_IO,
            Self::Physics(_) => exit_code::PHYSICS,
            Self::Interrupted { signal, .. } => interrupt::exit_code(*signal),
        }
    }

    /// The message for the user.
    pub fn message(&self) -> &str {
        match self {
            Self::Usage(m)
            | Self::PeerFault(m)
            | Self::TableRefused(m)
            | Self::OutputIo(m)
            | Self::Physics(m)
            | Self::Interrupted { message: m, .. } => m,
        }
    }

    /// `summary.json`'s outcome for a run that ended on this error.
    fn outcome(&self) -> &'static str {
        match self {
            Self::Interrupted { .. } => "interrupted",
            Self::Physics(_) => "diverged",
            Self::OutputIo(_) => "output_error",
            Self::Usage(_) | Self::PeerFault(_) | Self::TableRefused(_) => "fault",
        }
    }

    fn with_message(&self, message: String) -> Self {
        match self {
            Self::Usage(_) => Self::Usage(message),
            Self::PeerFault(_) => Self::PeerFault(message),
            Self::TableRefused(_) => Self::TableRefused(message),
            Self::OutputIo(_) => Self::OutputIo(message),
            Self::Physics(_) => Self::Physics(message),
            Self::Interrupted { signal, .. } => Self::Interrupted {
                signal: *signal,
                message,
            },
        }
    }
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for RunError {}

impl From<LinkFault> for RunError {
    fn from(f: LinkFault) -> Self {
        match f {
            LinkFault::Peer(m) => Self::PeerFault(m),
            LinkFault::Interrupted(signal) => Self::Interrupted {
                signal,
                message: format!("interrupted by {}", interrupt::name(signal)),
            },
            LinkFault::Output(m) => Self::OutputIo(m),
        }
    }
}

fn default_out_dir() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    PathBuf::from("runs").join(format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}-{}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
        std::process::id()
    ))
}

fn default_run_id() -> String {
    format!("r{}-{}", std::process::id(), monotonic_ns() % 1_000_000)
}

/// The plant side of a run in progress.
///
/// The link's match closures hand an unexpected [`Incoming`] back as their `Err`: it carries a
/// whole frame (the telemetry is the largest) by value on purpose, once per cycle, hence the
/// `result_large_err` allowances below.
struct Bench {
    world: World,
    sensors: Sensors,
    judge: Judge,
    log: TelemetryLog,
    link: BenchLink,
    fsw: FswProcess,
    minor_cycle_s: f64,
    delay_cycles: usize,
    pending: VecDeque<ActuatorFrame>,
    applied: ActuatorFrame,
    /// The last telemetry frame the bus delivered (held when one is lost).
    last_telemetry: FswTelemetry,
    stale_frames_rt: u32,
    /// Injected faults (DESIGN §12).
    faults: FaultInjector,
    /// The cutter fired (latched; a rupture is not a cut).
    cutter_fired: bool,
    /// Last actuator frame the bus delivered (held when one is lost).
    last_delivered: ActuatorFrame,
    /// Real time: a lost sensor frame is silence (lockstep: a one-byte stub in its slot).
    realtime: bool,
}

fn sim_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().max(0.0) as u64
}

impl Bench {
    fn echo(&self) -> EquipmentEcho {
        EquipmentEcho {
            engine_on: self.applied.engine_on,
            cutter_fired: self.cutter_fired,
        }
    }

    /// Sends the sensor frame `clean` with the scenario's sensor and bus faults applied
    /// (DESIGN §12); the judge keeps the clean one.
    fn send_sensor(&mut self, clean: &SensorFrame) -> Result<(), RunError> {
        let t_ns = sim_ns(self.world.t_s);
        if self.faults.is_empty() {
            return Ok(self.link.send(clean, t_ns)?);
        }
        let mut f = *clean;
        self.faults.apply_sensors(&mut f);
        match self.faults.sensor_bus(f.t_s) {
            SensorBus::Deliver => self.link.send(&f, t_ns)?,
            SensorBus::Drop if self.realtime => {}
            SensorBus::Drop => self.link.send_damaged(&f, t_ns, false)?,
            SensorBus::Corrupt => self.link.send_damaged(&f, t_ns, true)?,
        }
        Ok(())
    }

    /// Applies `frame` after the transport delay and integrates one minor cycle; a state that is
    /// no longer physical ([`crate::sim::dynamics::World::check_state`]) is a physics error naming it
    /// (exit 6), not a link fault.
    fn integrate_cycle(&mut self, cycle: u32, frame: ActuatorFrame) -> Result<(), RunError> {
        let t_s = f64::from(cycle) * self.minor_cycle_s;
        let (lost, extra_delay) = self.faults.actuator_bus(t_s);
        // A lost frame leaves the last delivered one applied (the actuators hold).
        let frame = if lost { self.last_delivered } else { frame };
        self.last_delivered = frame;
        self.pending.push_back(frame);
        while self.pending.len() > self.delay_cycles + extra_delay {
            if let Some(f) = self.pending.pop_front() {
                self.applied = f;
            }
        }
        self.step_applied(cycle)
    }

    /// [`Self::integrate_cycle`] before this cycle's commands are known: with a transport
    /// delay of one cycle or more they are not applied in this cycle, so the step can run while
    /// the fsw computes. The same commands are applied as by `integrate_cycle`; push this
    /// cycle's commands into `pending` once they come.
    fn integrate_delayed(&mut self, cycle: u32) -> Result<(), RunError> {
        while self.delay_cycles > 0 && self.pending.len() >= self.delay_cycles {
            if let Some(f) = self.pending.pop_front() {
                self.applied = f;
            }
        }
        self.step_applied(cycle)
    }

    fn step_applied(&mut self, cycle: u32) -> Result<(), RunError> {
        let a = self.applied;
        let hw = self.faults.hardware(f64::from(cycle) * self.minor_cycle_s);
        self.world.faults = hw;
        self.cutter_fired |= a.tether_cut && !hw.cutter_blocked;
        self.world.tether_cut |= self.cutter_fired || hw.tether_rupture;
        let held = HeldCommands {
            tvc_cmd_rad: a.tvc_cmd_rad,
            engine_on: a.engine_on,
            racs_on: [false; 6],
        };
        let checked = self
            .world
            .advance_checked(self.minor_cycle_s, &held, &a.racs_on_time_s);
        // Sim time from the cycle count, so no rounding accumulates over a run.
        self.world.t_s = f64::from(cycle + 1) * self.minor_cycle_s;
        checked.map_err(|e| RunError::Physics(format!("{e} (in cycle {cycle})")))
    }

    #[allow(clippy::result_large_err)]
    fn boot(
        &mut self,
        table: &ParamTable,
        scenario_path: &Path,
        boot_timeout: Duration,
    ) -> Result<(), RunError> {
        if self.link.peer_announces_boot() {
            let booted =
                self.link
                    .await_frame(
                        &mut self.fsw,
                        boot_timeout,
                        "boot message",
                        None,
                        |m| match m {
                            Incoming::Control(ControlMessage::Booted { pid }) => Some(pid),
                            _ => None,
                        },
                    )?;
            if let FswProcess::Attached { pid } = &mut self.fsw {
                *pid = Some(booted);
            }
        }
        self.link.peer_attached();
        self.link.send(table, 0)?;
        let ack = self.link.await_frame(
            &mut self.fsw,
            HUNG_PEER_TIMEOUT,
            "parameter acknowledgement",
            None,
            |m| match m {
                Incoming::Ack(a) => Some(a),
                _ => None,
            },
        )?;
        if let Some(refusal) = ack.refusal {
            return Err(RunError::TableRefused(format!(
                "the flight program refused the parameter table of {}: {refusal}",
                scenario_path.display()
            )));
        }
        Ok(())
    }

    /// Lockstep: one sensor frame out, that cycle's actuator and telemetry frames back, integrate.
    ///
    /// Pipelined, with the same outputs as doing it in turn: while the fsw computes cycle k, the
    /// bench logs the row of cycle k-1 (from a copy of the state at its start) and, with a
    /// transport delay of one cycle or more (the default), integrates cycle k, whose commands
    /// are older than cycle k's. The row of the last cycle is logged however the loop ends.
    #[allow(clippy::result_large_err)]
    fn run_lockstep(&mut self, cycles: u32, coast_cycles: u32) -> Result<EndReason, RunError> {
        let mut at_start = self.world.clone();
        let mut row: Option<PendingRow> = None;
        let flown = self.lockstep_cycles(cycles, coast_cycles, &mut at_start, &mut row);
        let logged = match row {
            Some((sensor, tm, cmd)) => log_cycle(
                &mut self.judge,
                &mut self.log,
                &at_start,
                &sensor,
                &tm,
                &cmd,
            ),
            None => Ok(()),
        };
        flown.and_then(|reason| logged.map(|()| reason))
    }

    #[allow(clippy::result_large_err)]
    fn lockstep_cycles(
        &mut self,
        cycles: u32,
        coast_cycles: u32,
        at_start: &mut World,
        row: &mut Option<PendingRow>,
    ) -> Result<EndReason, RunError> {
        let mut end_countdown: Option<u32> = None;
        for k in 0..cycles {
            check_interrupt()?;
            let echo = self.echo();
            let sensor = self.sensors.sample(k, &mut self.world, echo);
            self.send_sensor(&sensor)?;
            // While the fsw computes: the last cycle's row, then this cycle's step.
            if let Some((s, tm, cmd)) = row.take() {
                log_cycle(&mut self.judge, &mut self.log, at_start, &s, &tm, &cmd)?;
            }
            at_start.copy_state_from(&self.world);
            // Pipelined only where the commands of this cycle cannot act in it: a transport
            // delay, and no actuator-bus fault (a lost or delayed frame decides which command
            // is applied only once it comes).
            let pipelined = self.delay_cycles > 0 && !self.faults.touches_actuator_bus();
            let stepped = pipelined.then(|| self.integrate_delayed(k));
            let mut telemetry: Option<FswTelemetry> = None;
            let cmd = self.link.await_frame(
                &mut self.fsw,
                HUNG_PEER_TIMEOUT,
                "actuator frame",
                Some(k),
                |m| match m {
                    Incoming::Actuator(a) if a.cycle == k => Some(a),
                    Incoming::Telemetry(t) if t.cycle == k => {
                        telemetry = Some(t);
                        None
                    }
                    _ => None,
                },
            )?;
            let tm = match telemetry {
                Some(t) => t,
                None => self.link.await_frame(
                    &mut self.fsw,
                    HUNG_PEER_TIMEOUT,
                    "telemetry frame",
                    Some(k),
                    |m| match m {
                        Incoming::Telemetry(t) if t.cycle == k => Some(t),
                        _ => None,
                    },
                )?,
            };
            let tm = self.deliver_telemetry(tm);
            *row = Some((sensor, tm, cmd));
            match stepped {
                Some(result) => {
                    self.pending.push_back(cmd);
                    result?;
                }
                None => self.integrate_cycle(k, cmd)?,
            }
            if let Some(reason) = self.check_end(&tm, coast_cycles, &mut end_countdown) {
                return Ok(reason);
            }
        }
        Ok(EndReason::Duration)
    }

    /// The telemetry the bench has once `tm` came over the bus: `tm`, or the last one
    /// delivered when the scenario's `bus_telemetry_drop` loses it.
    fn deliver_telemetry(&mut self, tm: FswTelemetry) -> FswTelemetry {
        let t_s = f64::from(tm.cycle) * self.minor_cycle_s;
        if self.faults.is_empty() || !self.faults.telemetry_lost(t_s) {
            self.last_telemetry = tm;
        }
        self.last_telemetry
    }

    fn check_end(
        &self,
        tm: &FswTelemetry,
        coast_cycles: u32,
        countdown: &mut Option<u32>,
    ) -> Option<EndReason> {
        if countdown.is_none() && (tm.mode == FlightMode::Coast || tm.mode == FlightMode::Safe) {
            *countdown = Some(coast_cycles);
        }
        match countdown {
            Some(0) => Some(if tm.mode == FlightMode::Safe {
                EndReason::Safe
            } else {
                EndReason::Complete
            }),
            Some(n) => {
                *n -= 1;
                None
            }
            None => None,
        }
    }

    /// Real time: the bench publishes on its own absolute deadlines; the fsw wakes on its own.
    fn run_realtime(&mut self, cycles: u32, coast_cycles: u32) -> Result<EndReason, RunError> {
        let period_ns = sim_ns(self.minor_cycle_s);
        let epoch = monotonic_ns() + 200_000_000;
        let fsw_offset_ns = period_ns / 10;
        self.link.send(
            &ControlMessage::StartRealtime {
                epoch_monotonic_ns: epoch,
                fsw_offset_ns,
                cycles,
            },
            0,
        )?;
        let mut end_countdown = None;
        let mut last_heard = Instant::now();
        let mut latest_cmd = ActuatorFrame::default();
        let mut latest_tm = FswTelemetry::default();
        for k in 0..cycles {
            let lateness_ns = sleep_until_ns(epoch + u64::from(k) * period_ns, 300_000);
            self.judge.bench_woke(lateness_ns);
            check_interrupt()?;
            let echo = self.echo();
            let sensor = self.sensors.sample(k, &mut self.world, echo);
            self.send_sensor(&sensor)?;
            // Collect what the fsw sent during the last cycle.
            let mut heard = false;
            while let Some(m) = self.link.try_next()? {
                heard = true;
                match m {
                    Incoming::Actuator(a) => latest_cmd = a,
                    Incoming::Telemetry(t) => latest_tm = self.deliver_telemetry(t),
                    _ => {}
                }
            }
            if heard {
                last_heard = Instant::now();
            } else if k > 0 {
                self.stale_frames_rt += 1;
            }
            if let Err(how) = self.fsw.check_alive() {
                return Err(RunError::PeerFault(format!(
                    "fsw{} {how} after cycle {k}",
                    pid_suffix(&self.fsw)
                )));
            }
            // Frames missing in real time are counted, not waited for; a dead fsw is its
            // process's end (above), a silent one that lives on is hung only after this long.
            if last_heard.elapsed() > HUNG_PEER_TIMEOUT {
                return Err(RunError::PeerFault(format!(
                    "fsw{} stopped answering: nothing received for {:.0} s after cycle {k} (its process is alive)",
                    pid_suffix(&self.fsw),
                    HUNG_PEER_TIMEOUT.as_secs_f64()
                )));
            }
            let tm = latest_tm;
            log_cycle(
                &mut self.judge,
                &mut self.log,
                &self.world,
                &sensor,
                &tm,
                &latest_cmd,
            )?;
            self.integrate_cycle(k, latest_cmd)?;
            if let Some(reason) = self.check_end(&tm, coast_cycles, &mut end_countdown) {
                return Ok(reason);
            }
        }
        Ok(EndReason::Duration)
    }
}
/// Judges and logs one cycle: `world` at its start, its sensor frame, the fsw's telemetry and
/// commands.
fn log_cycle(
    judge: &mut Judge,
    log: &mut TelemetryLog,
    world: &World,
    sensor: &SensorFrame,
    tm: &FswTelemetry,
    cmd: &ActuatorFrame,
) -> Result<(), RunError> {
    let derived = world.derived();
    let angle = tether_angle_rad(world);
    judge.cycle(world, tm, derived.tension_n, angle);
    let alpha = judge.debris_alpha_rad(world, tm.mode);
    // Axial: what an accelerometer on the thrust axis integrates; tether surges cancel out.
    let dv = sensor.irs.dv_body_mps[0];
    judge.add_sensed_dv(dv);
    log.row(RowValues::of(world, &derived, angle, tm, cmd, alpha))
        .map_err(|e| RunError::OutputIo(format!("writing telemetry.csv: {e}")))
}

/// A cycle's row waiting to be logged: its sensor frame, the fsw's telemetry and commands.
type PendingRow = (SensorFrame, FswTelemetry, ActuatorFrame);

/// Stops the loop at a cycle boundary when a signal came: every cycle before is complete.
fn check_interrupt() -> Result<(), RunError> {
    match interrupt::pending() {
        None => Ok(()),
        Some(signal) => Err(RunError::Interrupted {
            signal,
            message: format!("interrupted by {}", interrupt::name(signal)),
        }),
    }
}

fn pid_suffix(fsw: &FswProcess) -> String {
    fsw.pid().map(|p| format!(" (pid {p})")).unwrap_or_default()
}

/// Why the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EndReason {
    Complete,
    Safe,
    Duration,
}

/// Checks the options that need no scenario: nothing is created before they pass.
/// Refuses (exit 2) an output of the run that is one of its inputs (the scenario's files, the
/// flight program) or another of its outputs (`--record` into the output directory's files).
fn check_outputs(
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
    super::out_dir::refuse_overlaps(&outputs, &inputs).map_err(RunError::Usage)
}

fn check_options(opts: &RunOptions) -> Result<(), RunError> {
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
    if opts.target.is_some() {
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

/// The CPU the bench and the fsw share in a lockstep run, if they share one (DESIGN §9).
///
/// They take turns, so one CPU is enough for both: the waiting side's `sched_yield` hands the
/// CPU to the other at once (about 0.5 µs), and the other CPU is left to the telemetry writer
/// and to the rest of the machine (the scheduler moves other busy processes there). On a CPU
/// each, a process busy on either CPU makes the hand-overs on it wait for its time slices; on
/// an idle machine a CPU each is faster (the bench's row and step overlap the fsw's cycle).
/// So: shared when `busy()` says another process is running ([`machine_busy`]), with `--block`,
/// when a CPU is given ([`RunOptions::cpu`]: a campaign's parallel jobs) or with `--pin` (CPU
/// 0); the CPU is
/// the given one or the one the bench runs on now (a new process starts on the idlest). Never
/// shared: real time, `--spin` (a core per process), `--spread`, an fsw started by hand, the
/// QEMU target.
fn lockstep_cpu(
    opts: &RunOptions,
    qemu_target: bool,
    busy: impl FnOnce() -> bool,
) -> Option<usize> {
    if opts.realtime || opts.spin || opts.spread || opts.attach || qemu_target {
        return None;
    }
    if opts.pin {
        return Some(0);
    }
    // Blocking waits always share: the wake-up is then a local one (DESIGN §9).
    if opts.cpu.is_none() && !opts.block && !busy() {
        return None;
    }
    let allowed = allowed_cpus();
    opts.cpu
        .or_else(current_cpu)
        .filter(|c| allowed.contains(c))
        .or_else(|| allowed.first().copied())
}

/// Whether another process is running on the machine now: the kernel's count of runnable
/// tasks (`/proc/loadavg`, fourth field, this thread included) sampled 8 times over about 4 ms,
/// above 1.5 on average. Unreadable: taken as busy (sharing a CPU is the safe choice).
fn machine_busy() -> bool {
    let mut others = 0u32;
    for i in 0..8 {
        if i > 0 {
            std::thread::sleep(Duration::from_micros(500));
        }
        let runnable = std::fs::read_to_string("/proc/loadavg").ok().and_then(|t| {
            let field = t.split_whitespace().nth(3)?;
            field.split('/').next()?.parse::<u32>().ok()
        });
        match runnable {
            Some(n) => others += n.saturating_sub(1),
            None => return true,
        }
    }
    others >= 4
}

/// The CPU of parallel job `job` (a campaign's, the fault matrix's): the allowed CPUs in turn,
/// so that each job's bench and fsw share a CPU of their own ([`lockstep_cpu`]).
pub fn job_cpu(job: usize) -> Option<usize> {
    let allowed = allowed_cpus();
    allowed.get(job % allowed.len().max(1)).copied()
}

/// The host fsw for the run: started by the bench, or by hand (`--attach`).
#[allow(clippy::result_large_err)]
fn spawn_host_fsw(
    fsw_exe: Option<PathBuf>,
    opts: &RunOptions,
    run_id: &str,
    fsw_cpu: Option<usize>,
) -> Result<FswProcess, RunError> {
    Ok(if let Some(exe) = fsw_exe {
        let mut extra = Vec::new();
        if opts.spin {
            extra.push("--spin".to_string());
        }
        if opts.block {
            extra.push("--block".to_string());
        }
        if let Some(cpu) = fsw_cpu {
            extra.push("--cpu".to_string());
            extra.push(cpu.to_string());
        }
        if opts.sched_other {
            extra.push("--sched-other".to_string());
        }
        FswProcess::spawn(&exe, run_id, &extra).map_err(RunError::Usage)?
    } else {
        crate::tell!(
            "plant: waiting for a flight program: start `fsw --run-id {run_id}` in another terminal"
        );
        FswProcess::Attached { pid: None }
    })
}

/// The processor-in-the-loop target of a run: its pipes' directory and its console.
struct PilTarget {
    dir: PathBuf,
    console: PathBuf,
}

impl PilTarget {
    /// The target's report from its console, once it has exited; the pipes go.
    fn finish(self, exit_status: Option<i32>) -> TargetReport {
        let text = std::fs::read_to_string(&self.console).unwrap_or_default();
        let _ = std::fs::remove_dir_all(&self.dir);
        TargetReport {
            exit_status,
            ..parse_report(&text)
        }
    }
}

/// Boots QEMU on `image` with the run's pipes (in a directory of the system's temporary one:
/// QEMU's semihosting command line cannot carry every output path) and connects to it.
#[allow(clippy::result_large_err)]
fn start_target(
    image: &Path,
    run_id: &str,
    out_dir: &Path,
) -> Result<(BenchLink, FswProcess, PilTarget), RunError> {
    let dir = std::env::temp_dir().join(format!("plant-pil-{run_id}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)
        .map_err(|e| RunError::OutputIo(format!("cannot create {}: {e}", dir.display())))?;
    let paths = StreamPaths::create(&dir).map_err(|e| {
        RunError::OutputIo(format!("cannot create the pipes in {}: {e}", dir.display()))
    })?;
    let target = PilTarget {
        dir,
        console: out_dir.join(TARGET_CONSOLE_FILE),
    };
    let mut fsw = spawn_qemu(image, &paths, &target.console).map_err(RunError::Usage)?;
    let stream = StreamLink::connect(&paths, Duration::from_secs(10), || fsw.check_alive())
        .map_err(|e| RunError::PeerFault(format!("the QEMU target: {e}")))?;
    Ok((BenchLink::over_stream(stream), fsw, target))
}

/// Runs a scenario; writes `telemetry.csv` and `summary.json` into the output directory.
///
/// Polls [`interrupt::pending`] (install the handlers with [`interrupt::install`]): a SIGINT or
/// SIGTERM ends the run at the next minor-cycle boundary with [`RunError::Interrupted`], after
/// the orderly shutdown of the fsw and with the summary written.
#[allow(clippy::result_large_err)]
pub fn run(opts: &RunOptions) -> Result<RunResult, RunError> {
    check_options(opts)?;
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
    let table = scenario.param_table();
    let gain_mismatch = crate::ground::design::gain_mismatch(&scenario);
    if let Some(m) = gain_mismatch.as_ref().filter(|_| !opts.quiet) {
        crate::tell!("plant: warning: {m}");
    }
    // Usage errors that need no output directory come before it is created.
    let firmware = match &opts.target {
        Some(t) => Some(locate_firmware(t.firmware.as_deref()).map_err(RunError::Usage)?),
        None => None,
    };
    let fsw_exe = if opts.attach || firmware.is_some() {
        None
    } else {
        Some(locate_fsw(opts.fsw_exe.as_deref()).map_err(RunError::Usage)?)
    };
    let shared_cpu = lockstep_cpu(opts, firmware.is_some(), machine_busy);
    // The telemetry writer's CPUs, read before the bench's thread is pinned.
    let writer_cpus: Vec<usize> = shared_cpu
        .map(|c| allowed_cpus().into_iter().filter(|&x| x != c).collect())
        .unwrap_or_default();
    // Real time with --pin: the bench on CPU 0, the fsw on CPU 1; lockstep: the shared CPU.
    let (bench_cpu, fsw_cpu) = if opts.realtime && opts.pin {
        (Some(0), Some(1))
    } else {
        (shared_cpu, shared_cpu)
    };
    if let Some(cpu) = bench_cpu {
        pin_to_cpu(cpu).map_err(RunError::Usage)?;
    }
    let run_id = opts.run_id.clone().unwrap_or_else(default_run_id);
    let out_dir = opts.out_dir.clone().unwrap_or_else(default_out_dir);
    check_outputs(opts, &scenario, &out_dir, [&fsw_exe, &firmware])?;
    let _run_id_lock = RunIdLock::take(&run_id, &out_dir)?;
    let out = OutDir::claim(&out_dir, opts.force, &run_id)?;
    let out_dir = out.path().to_path_buf();
    let telemetry_path = out_dir.join(TELEMETRY_FILE);
    let log = if writer_cpus.is_empty() {
        TelemetryLog::create(&telemetry_path)
    } else {
        TelemetryLog::create_background(&telemetry_path, writer_cpus)
    }
    .map_err(|e| {
        RunError::OutputIo(format!(
            "cannot create telemetry.csv in {}: {e}",
            out_dir.display()
        ))
    })?;
    let seed = opts.seed.unwrap_or(scenario.run.seed);
    if opts.realtime && !opts.sched_other {
        for w in enter_realtime(50) {
            crate::tell!("plant: {w}");
        }
    }
    let mut pil: Option<PilTarget> = None;
    let (mut link, fsw) = match &firmware {
        Some(image) => {
            let (link, fsw, target) = start_target(image, &run_id, &out_dir)?;
            pil = Some(target);
            (link, fsw)
        }
        None => (
            BenchLink::open(&run_id, opts.spin, opts.block).map_err(RunError::from)?,
            spawn_host_fsw(fsw_exe, opts, &run_id, fsw_cpu)?,
        ),
    };
    if let Some(path) = &opts.record {
        link.record_to(path).map_err(RunError::from)?;
    }
    let minor_cycle_s = scenario.fsw.minor_cycle_s;
    let mut bench = Bench {
        world: initial_world(&scenario),
        sensors: Sensors::new(
            scenario.sensors.gnss_period_s,
            scenario.sensors.probe_period_s,
            minor_cycle_s,
            &scenario.sensor_model(),
            seed,
        ),
        judge: Judge::new(minor_cycle_s),
        log,
        link,
        fsw,
        minor_cycle_s,
        delay_cycles: scenario.run.command_delay_cycles as usize,
        pending: VecDeque::new(),
        applied: ActuatorFrame::default(),
        last_telemetry: FswTelemetry::default(),
        stale_frames_rt: 0,
        faults: FaultInjector::new(&scenario.faults(), minor_cycle_s, seed),
        cutter_fired: false,
        last_delivered: ActuatorFrame::default(),
        realtime: opts.realtime,
    };
    bench.judge.set_faults(&scenario.faults());
    let started = Instant::now();
    let boot_timeout = if opts.attach {
        Duration::from_secs(300)
    } else {
        Duration::from_secs(10)
    };
    let duration_s = opts
        .duration_s
        .unwrap_or(scenario.run.max_duration_s)
        .min(scenario.run.max_duration_s);
    let cycles = (duration_s / minor_cycle_s).round() as u32;
    let coast_cycles = (scenario.run.coast_duration_s / minor_cycle_s).round() as u32;

    let booted = bench.boot(&table, &opts.scenario, boot_timeout);
    let fsw_booted = booted.is_ok();
    let flown = booted.and_then(|()| {
        if opts.realtime {
            bench.run_realtime(cycles, coast_cycles)
        } else {
            bench.run_lockstep(cycles, coast_cycles)
        }
    });
    // Orderly shutdown whatever happened; a dead fsw simply does not answer. A signal does not
    // cut this exchange short (a second one ends the process at once, see `interrupt`).
    bench.link.interruptible = false;
    let _ = bench
        .link
        .send(&ControlMessage::Shutdown, sim_ns(bench.world.t_s));
    let nobody = matches!(bench.fsw, FswProcess::Attached { pid: None });
    let fsw_answers = !nobody
        && match &flown {
            Ok(_) => true,
            Err(RunError::Interrupted { .. }) => fsw_booted,
            Err(e) => matches!(e, RunError::Physics(_) | RunError::OutputIo(_)),
        };
    if !fsw_booted && matches!(flown, Err(RunError::Interrupted { .. })) {
        // Still starting, the fsw is not reading the link yet: the signal is passed on.
        bench.fsw.terminate();
    }
    if fsw_answers {
        let _ = bench.link.await_frame(
            &mut bench.fsw,
            Duration::from_secs(1),
            "goodbye",
            None,
            |m| match m {
                Incoming::Control(ControlMessage::Goodbye { .. }) => Some(()),
                _ => None,
            },
        );
    }
    let fsw_exit = bench.fsw.finish(Duration::from_secs(2));
    let target = pil.map(|t| t.finish(bench.fsw.exit_code()));
    // Every completed cycle to disk, whatever ended the run.
    let mut flown = flown;
    let written = bench
        .log
        .flush()
        .map_err(|e| {
            RunError::OutputIo(format!(
                "writing telemetry.csv in {}: {e}",
                out_dir.display()
            ))
        })
        .and_then(|()| bench.link.finish_recording().map_err(RunError::from));
    if let (Err(e), Ok(_)) = (&written, &flown) {
        flown = Err(e.clone());
    }
    let wall_time_s = started.elapsed().as_secs_f64();

    let (outcome, fault, interrupted_by) = match &flown {
        Ok(EndReason::Complete) => ("cut_off_and_tether_cut".to_string(), None, None),
        Ok(EndReason::Safe) => ("safe".to_string(), None, None),
        Ok(EndReason::Duration) if opts.duration_s.is_some() => {
            ("stopped_early".to_string(), None, None)
        }
        Ok(EndReason::Duration) => ("max_duration".to_string(), None, None),
        Err(RunError::Interrupted { signal, .. }) => (
            "interrupted".to_string(),
            None,
            Some(interrupt::name(*signal)),
        ),
        Err(e) => (e.outcome().to_string(), Some(e.message().to_string()), None),
    };
    // Re-entry of both bodies, as point masses, once the tether is cut (DESIGN §5).
    let window_deg = [scenario.fsw.iip_lat_min_deg, scenario.fsw.iip_lat_max_deg];
    let pass = scenario.reentry.iip_pass;
    let mut reentry_error = None;
    // Bodies still flying after the re-entry propagation's span ([AVUM, debris]): left in
    // orbit, with what becomes of them (perigee, lifetime under drag).
    let mut fates: [Option<OrbitFate>; 2] = [None, None];
    let reentry_cfg = |bc: f64| ReentryConfig {
        drag: scenario.reentry.drag,
        density_scale: scenario.reentry.density_scale,
        ..ReentryConfig::nominal(
            bc,
            scenario.reentry.step_s,
            scenario.reentry.earth_rotation_angle_t0_deg.to_radians(),
        )
    };
    let body_start = |b: crate::sim::dynamics::state::BodyBlock| PointMass {
        t_s: bench.world.t_s,
        pos_eci_m: b.pos_eci_m(&bench.world.y),
        vel_eci_mps: b.vel_eci_mps(&bench.world.y),
    };
    // A run that ended safe is propagated too, to tell a stack kept in orbit from one coming
    // down outside the window (DESIGN §12); the nominal's condition is unchanged.
    let ended = matches!(flown, Ok(EndReason::Complete))
        || (matches!(flown, Ok(EndReason::Safe)) && !bench.faults.is_empty());
    let impact = (ended
        && (bench.world.tether_cut || !bench.faults.is_empty())
        && scenario.reentry.propagate)
        .then(|| {
            let mut one = |b: crate::sim::dynamics::state::BodyBlock, bc: f64| {
                let cfg = reentry_cfg(bc);
                let start = body_start(b);
                match propagate(&start, &cfg) {
                    Ok(tr) => Some(impact_report(
                        &tr,
                        &cfg,
                        (window_deg[0], window_deg[1]),
                        pass,
                    )),
                    Err(e) => {
                        if matches!(e, crate::sim::reentry::ReentryError::NoImpact) {
                            fates[usize::from(b != AVUM)] = orbit_fate(&start, &cfg).ok();
                        }
                        reentry_error = Some(e.to_string());
                        None
                    }
                }
            };
            Impacts {
                avum: one(AVUM, scenario.true_ballistic_coeff_kg_m2(AVUM)),
                debris: one(DEBRIS, scenario.true_ballistic_coeff_kg_m2(DEBRIS)),
            }
        });
    let judge = &mut bench.judge;
    let iip_error_at_cutoff_km = match (&impact, judge.iip_at_cutoff_deg) {
        (Some(Impacts { avum: Some(a), .. }), Some((lat, lon))) => {
            Some(surface_distance_m(lat, lon, a.lat_deg, a.lon_deg) / 1e3)
        }
        _ => None,
    };
    let iip_debris_error_at_cutoff_km = match (&impact, judge.iip_debris_at_cutoff_deg) {
        (
            Some(Impacts {
                debris: Some(d), ..
            }),
            Some((lat, lon)),
        ) => Some(surface_distance_m(lat, lon, d.lat_deg, d.lon_deg) / 1e3),
        _ => None,
    };
    let gnc = GncFigures {
        max_drift_m: judge.max_drift_m,
        late_theta_minus_psi_deg: judge.late_theta_minus_psi_deg(),
        tvc_rms_deg: judge.tvc_rms_rad.map(f64::to_degrees),
        iip_at_cutoff_deg: judge.iip_at_cutoff_deg.map(|(a, b)| [a, b]),
        iip_debris_lat_at_cutoff_deg: judge.iip_debris_at_cutoff_deg.map(|(a, _)| a),
        iip_debris_at_cutoff_deg: judge.iip_debris_at_cutoff_deg.map(|(a, b)| [a, b]),
        iip_error_at_cutoff_km,
        iip_debris_error_at_cutoff_km,
    };
    let impact_in_window = impact
        .as_ref()
        .map(|i| i.avum.is_some_and(|a| a.in_window) && i.debris.is_some_and(|d| d.in_window));
    let propellant_used_kg = judge.propellant_used_kg(&bench.world);
    if opts.realtime {
        let path = out_dir.join(TIMING_FILE);
        if let Err(e) = judge.write_timing_csv(&path) {
            crate::tell!("plant: warning: cannot write {}: {e}", path.display());
        }
    }
    // A stack gone safe without a re-entry propagation (no fault injected, or propagation
    // off) is still in orbit as one: what becomes of it is its orbit's to say.
    if matches!(flown, Ok(EndReason::Safe)) && impact.is_none() {
        fates = [AVUM, DEBRIS].map(|b| {
            orbit_fate(
                &body_start(b),
                &reentry_cfg(scenario.true_ballistic_coeff_kg_m2(b)),
            )
            .ok()
        });
    }
    let classification = match (&flown, &impact) {
        (Ok(EndReason::Complete | EndReason::Safe), Some(i)) => super::judge::classify(
            i.avum.map(|a| a.in_window),
            i.debris.map(|d| d.in_window),
            fates,
        ),
        (Ok(EndReason::Safe), None) => super::judge::classify(None, None, fates),
        (Ok(EndReason::Complete), None) => "cut_off_and_tether_cut",
        _ => outcome.as_str(),
    }
    .to_string();
    let fault_reports = judge.fault_reports();
    let summary = Summary {
        outcome,
        fault,
        interrupted_by,
        scenario: opts.scenario.display().to_string(),
        guidance: format!("{:?}", scenario.fsw.guidance).to_lowercase(),
        ignition: format!("{:?}", scenario.fsw.ignition).to_lowercase(),
        pacing: if opts.realtime {
            "realtime"
        } else {
            "lockstep"
        }
        .into(),
        run_id,
        seed,
        sim_time_s: bench.world.t_s,
        cycles: judge.cycles,
        ignition_time_s: judge.ignition_time_s(),
        cutoff_time_s: judge.cutoff_time_s,
        tether_cut_time_s: judge.tether_cut_time_s,
        engine_ignition_time_s: judge.engine_ignition_time_s,
        engine_shutoff_time_s: judge.engine_shutoff_time_s,
        tether_separation_time_s: judge.tether_separation_time_s,
        delta_v_mps: judge.delta_v_mps(),
        propellant_used_kg,
        propellant_left_kg: judge.propellant_left_kg(&bench.world),
        delta_v_margin_mps: judge.delta_v_margin_mps(&bench.world),
        max_tether_tension_n: judge.max_tether_tension_n,
        tether_slack_time_s: judge.tether_slack_time_s,
        max_tether_angle_deg: judge.max_tether_angle_deg,
        max_attitude_error_deg: judge.max_attitude_error_deg,
        final_mode: judge.last_mode.name().into(),
        frames_rejected: bench.link.rejected + judge.fsw_frames_rejected,
        frames_rejected_by_bench: bench.link.rejected,
        frames_rejected_by_fsw: judge.fsw_frames_rejected,
        fsw_pid: bench.fsw.pid(),
        plant_pid: std::process::id(),
        wall_time_s,
        sim_to_wall_ratio: bench.world.t_s / wall_time_s.max(1e-9),
        gains_match_analysis: gain_mismatch.is_none(),
        gain_mismatch,
        timing: judge.timing(opts.realtime, bench.stale_frames_rt),
        target,
        iip_window_deg: window_deg,
        iip_pass: format!("{:?}", scenario.reentry.iip_pass).to_lowercase(),
        impact_in_window,
        impact,
        orbit: Orbits {
            avum: fates[0],
            debris: fates[1],
        },
        reentry_error,
        gnc,
        classification,
        faults: fault_reports,
    };
    // Whole or not at all; when the run already failed (a full disk: its telemetry write),
    // that first failure is the one reported.
    let summary_written = serde_json::to_string_pretty(&summary)
        .map_err(std::io::Error::other)
        .and_then(|json| {
            super::out_dir::write_atomically(&out_dir.join(SUMMARY_FILE), (json + "\n").as_bytes())
        })
        .map_err(|e| {
            RunError::OutputIo(format!(
                "cannot write {SUMMARY_FILE} in {}: {e}",
                interfaces::host::files::shown(&out_dir)
            ))
        });
    match (summary_written, &mut flown) {
        (Err(e), Ok(_)) => return Err(e),
        (Err(e), Err(first)) => {
            *first = first.with_message(format!("{}; {}", first.message(), e.message()))
        }
        (Ok(()), _) => {}
    }
    if let Err(e) = flown {
        let mut message = match &e {
            RunError::TableRefused(m) | RunError::Usage(m) => m.clone(),
            RunError::Interrupted { signal, .. } => format!(
                "interrupted by {} after {} cycles (t = {:.2} s): fsw stopped, telemetry of every completed cycle and summary.json are in {}",
                interrupt::name(*signal),
                summary.cycles,
                summary.sim_time_s,
                out_dir.display()
            ),
            other => format!(
                "{}; telemetry up to that cycle is in {}",
                other.message(),
                out_dir.display()
            ),
        };
        if let (RunError::PeerFault(_), Some(exit)) = (&e, &fsw_exit) {
            message.push_str(&format!(" (fsw {exit})"));
        }
        return Err(e.with_message(message));
    }
    Ok(RunResult { summary, out_dir })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_error_has_its_own_exit_code() {
        let m = String::new;
        let codes = [
            RunError::Usage(m()).code(),
            RunError::PeerFault(m()).code(),
            RunError::TableRefused(m()).code(),
            RunError::OutputIo(m()).code(),
            RunError::Physics(m()).code(),
            RunError::Interrupted {
                signal: interrupt::SIGINT,
                message: m(),
            }
            .code(),
            RunError::Interrupted {
                signal: interrupt::SIGTERM,
                message: m(),
            }
            .code(),
        ];
        assert_eq!(codes, [2, 3, 4, 5, 6, 130, 143]);
        assert_eq!(RunError::Physics(m()).outcome(), "diverged");
        assert_eq!(
            RunError::Interrupted {
                signal: 2,
                message: m()
            }
            .outcome(),
            "interrupted"
        );
    }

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
    }

    #[test]
    fn lockstep_shares_one_allowed_cpu_when_busy_or_told() {
        let allowed = allowed_cpus();
        let base = RunOptions::default;
        let busy = || true;
        let idle = || false;
        let shared = lockstep_cpu(&base(), false, busy).expect("busy: one CPU shared");
        assert!(allowed.contains(&shared), "{shared} not in {allowed:?}");
        assert_eq!(lockstep_cpu(&base(), false, idle), None, "idle: a CPU each");
        let pinned = RunOptions {
            pin: true,
            ..base()
        };
        assert_eq!(lockstep_cpu(&pinned, false, idle), Some(0));
        let last = *allowed.last().expect("some CPU");
        let given = RunOptions {
            cpu: Some(last),
            ..base()
        };
        assert_eq!(lockstep_cpu(&given, false, idle), Some(last));
        let blocking = RunOptions {
            block: true,
            ..base()
        };
        assert!(
            lockstep_cpu(&blocking, false, idle).is_some(),
            "--block shares"
        );
        for apart in [
            RunOptions {
                spin: true,
                ..base()
            },
            RunOptions {
                spread: true,
                ..base()
            },
            RunOptions {
                realtime: true,
                ..base()
            },
            RunOptions {
                attach: true,
                ..base()
            },
        ] {
            assert_eq!(lockstep_cpu(&apart, false, busy), None, "{apart:?}");
        }
        assert_eq!(lockstep_cpu(&base(), true, busy), None, "the QEMU target");
        assert_eq!(
            job_cpu(allowed.len()),
            allowed.first().copied(),
            "jobs wrap"
        );
    }
}
