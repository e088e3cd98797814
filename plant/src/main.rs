//! `plant`: the bench's command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use plant::bench::diff::{DEFAULT_IGNORED, DiffOptions, diff_runs};
use plant::bench::{RunOptions, exit_code, run};
use plant::{stderr_line, stdout_line};

/// Exit codes, for `plant --help` (the values are [`exit_code`]'s; a test checks them).
const EXIT_CODES_HELP: &str = "\
Exit codes of `plant run`:
  0    the run ended: cut_off_and_tether_cut, safe, stopped_early or max_duration
  2    bad command line, scenario, run id or output directory (nothing was started)
  3    peer fault: the flight program died or stopped answering, or the link failed
  4    the flight program refused the parameter table
  5    an output could not be written (output directory, telemetry, summary, recording)
  6    physics: the simulation diverged (the message names the state)
  130  interrupted by SIGINT (143: SIGTERM; 128 + the signal, as shells report it);
       summary.json says `interrupted` and the telemetry holds every completed cycle
`plant campaign run`: 0 flown (failed runs are rows), 2 bad campaign, option or output directory
(held by another run or campaign, or holding another campaign), 5 an output could not be written
(the first failed write named), 130 or 143 interrupted (runs.csv holds the rows finished).
`plant plot`: 0 drawn, 2 not a run's telemetry (header, truncated or garbage rows), 5 unreadable.
`plant diff`: 0 equal within the tolerance, 1 different, 2 bad input.";

#[derive(Parser)]
#[command(
    name = "plant",
    about = "SIL bench of the tethered-debris de-orbit: simulator, test bench, ground analysis",
    after_help = EXIT_CODES_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly a scenario with the flight program as a second process.
    ///
    /// SIGINT (Ctrl-C) or SIGTERM stops the run at the next minor cycle: the flight program is
    /// shut down, the telemetry flushed, summary.json written with outcome `interrupted`, the
    /// run's iceoryx2 resources removed; exit 130 (SIGINT) or 143 (SIGTERM). A second signal
    /// exits at once.
    #[command(after_help = EXIT_CODES_HELP)]
    Run {
        #[command(flatten)]
        options: RunOptions,
    },
    /// Validate a scenario without running it and print its masses, modes (Eq. 6-7), the
    /// integration step against the fastest mode and every lag, the planned boost and the IIP
    /// window. Exit 0 when valid, 2 when not (with the reason).
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
    },
    /// Linear model, LQR design, poles and Nichols plots of a scenario (§6.2-§7.1).
    Analyze {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Write the report as JSON into FILE.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Write the Nichols plots (PNG and SVG) into DIR.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        /// Write the designed gain into the scenario's `fsw.tvc_gain_paper`.
        #[arg(long)]
        write_gains: bool,
        /// Robustness of both laws as flown instead: sweeps of the unknowns, margins
        /// against 6 dB / 30 deg, verdict lines; --json writes that report, --plot its maps.
        #[arg(long, conflicts_with = "write_gains")]
        robustness: bool,
    },
    /// Draw a run's time histories like the paper's Fig. 3 into RUN_DIR/fig3.png.
    ///
    /// Refuses (exit 2, nothing drawn) a telemetry.csv whose header is not a run's or whose rows
    /// are truncated or not numbers, naming the file, line and column; exit 5 when unreadable.
    Plot {
        /// Output directory of a `plant run`.
        run_dir: PathBuf,
    },
    /// Compare two runs: summary.json field by field, telemetry.csv row by row (the first
    /// diverging row, the largest difference per column). Exit 0 equal within the tolerance,
    /// 1 different, 2 bad input (missing files, headers that differ).
    #[command(after_help = diff_help())]
    Diff {
        /// Output directory of the reference run.
        run_a: PathBuf,
        /// Output directory of the run to check.
        run_b: PathBuf,
        /// Absolute tolerance, in each value's own unit (0: exact).
        #[arg(long, value_name = "X", default_value_t = 0.0, value_parser = parse_tolerance, allow_hyphen_values = true)]
        tol: f64,
        /// Relative tolerance, a fraction of the larger magnitude (0: exact).
        #[arg(long, value_name = "Y", default_value_t = 0.0, value_parser = parse_tolerance, allow_hyphen_values = true)]
        rel_tol: f64,
        /// Also ignore this summary field (and its sub-fields); repeatable.
        #[arg(long, value_name = "FIELD")]
        ignore: Vec<String>,
        /// Compare the summary fields ignored by default too.
        #[arg(long)]
        compare_all: bool,
    },
    /// Design the aim point (§5.4, DESIGN §8): the window's centre for the midpoint of both
    /// bodies' impacts, and the planned delta-v that lands it there (the baseline's cut-off;
    /// the IIP table and the IIP ignition are designed around it: rerun `plant iip-table` and
    /// `plant ignition-target --write` after writing it).
    AimPoint {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Write it into the scenario's `fsw.cutoff_delta_v_mps`, `fsw.iip_aim_lat_deg` and
        /// `fsw.iip_aim_avum_offset_deg`.
        #[arg(long)]
        write: bool,
    },
    /// Design the IIP ignition (§5.4): the IIP latitude of the planned boost, as an impulse at
    /// the nominal ignition, computed with the bench's re-entry propagation.
    IgnitionTarget {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Write it into the scenario's `fsw.ignition_iip_lat_deg`.
        #[arg(long)]
        write: bool,
    },
    /// Every scenario key: unit, allowed range, default, whether the flight program uses it
    /// (declared once in interfaces/src/params), as a Markdown table.
    Keys,
    /// Real-time timing suite (DESIGN §13): the scenario flown in real time in configurations
    /// (idle; stress-ng CPU, cache and I/O load on CPU 1; pinned or not; SCHED_FIFO or not),
    /// each with cyclictest beside it, against one lockstep flight; writes OUT/timing.json,
    /// OUT/timing.md, OUT/latency-histograms.png, OUT/lateness-series.png and each run in
    /// OUT/<configuration>/. Installs stress-ng and rt-tests with apt-get if missing. Exit 0
    /// when every configuration ends as the lockstep flight does, 1 when one does not.
    Timing {
        /// Scenario file (TOML).
        #[arg(default_value = "config/nominal.toml")]
        scenario: PathBuf,
        /// Real time flown per configuration, s (the whole mission: the scenario's
        /// run.max_duration_s, about 18 min of wall time each).
        #[arg(long, default_value_t = 180.0, value_parser = parse_positive_s)]
        duration: f64,
        /// Configurations, comma-separated (default all: idle, idle-pinned, idle-sched-other,
        /// cpu, cpu-pinned, cache-pinned, io-pinned).
        #[arg(long)]
        configs: Option<String>,
        /// Output directory.
        #[arg(long, default_value = "runs/timing")]
        out: PathBuf,
    },
    /// The fault matrix (DESIGN §12): every fault kind flown once on the scenario, at a
    /// representative time and magnitude; prints and writes DIR/faults.md and faults.json
    /// (kind | injected | detected after | response | outcome). Exit 1 when a run failed or
    /// a body landed outside the window, 2 on a bad scenario.
    Faults {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "runs/faults")]
        out: PathBuf,
        /// Runs flown at once.
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        /// How each run's flight program is reached: `in-process` (stepped in this process,
        /// every frame still encoded and checked) or `ipc` (a process of its own per run).
        #[arg(long, value_name = "ipc|in-process", default_value = "in-process")]
        transport: plant::bench::run::FswTransport,
    },
    /// Monte Carlo campaigns: dispersed runs of a scenario, arm by arm (DESIGN §11).
    Campaign {
        #[command(subcommand)]
        command: plant::campaign::cli::CampaignCommand,
    },
    /// Design the IIP atmospheric correction (§5.4): a least-squares fit over the campaign
    /// envelope with the bench's re-entry propagation, written where the scenario's
    /// `reentry.iip_table_file` points.
    IipTable {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Write here instead of `reentry.iip_table_file`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Check the IIP (§5.4): the flight's IIP at the cut-off against the propagated impact
    /// over a sweep of orbit phase (+-2 deg), cut-off delta-v (+-5 %) and ballistic
    /// coefficient (+-20 %), each case flown to its cut-off on the ground; prints every case
    /// and the worst.
    IipCheck {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Exit 1 when the worst error exceeds this, km.
        #[arg(long, value_name = "KM")]
        limit_km: Option<f64>,
    },
}

fn diff_help() -> String {
    format!(
        "Summary fields ignored by default (they differ between two runs of the same scenario and seed): {}.\n\
         A value is equal when |A - B| <= --tol or |A - B| <= --rel-tol * max(|A|, |B|); NaN equals NaN.",
        DEFAULT_IGNORED.join(", ")
    )
}

/// `--tol`, `--rel-tol`: a finite number >= 0.
fn parse_tolerance(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s}: allowed a finite number >= 0")),
    }
}

fn analyze(
    path: &std::path::Path,
    json: Option<PathBuf>,
    plot: Option<PathBuf>,
    write_gains: bool,
) -> ExitCode {
    let result = (|| -> Result<(), String> {
        let scenario = plant::scenario::Scenario::load(path).map_err(|e| e.to_string())?;
        let params = plant::ground::design::planar_params(&scenario);
        let weights = plant::ground::design::lqr_weights(&scenario);
        let report =
            plant::ground::analysis::analyze(&params, &weights, scenario.baseline_gain_vector())
                .map_err(|e| format!("{}: {e}", path.display()))?;
        stdout_line!(
            "{}",
            plant::ground::analysis::format_report(&report).trim_end()
        );
        let flight = plant::ground::design::flight_gain(&report.lqr_gain);
        stdout_line!("flight gain (alpha entries zeroed, not measured): {flight:?}");
        if let Some(file) = json {
            let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
            interfaces::host::files::write_output(&file, text + "\n")
                .map_err(|e| format!("{}: {e}", file.display()))?;
            stdout_line!("report written to {}", file.display());
        }
        if let Some(dir) = plot {
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            for p in
                plant::ground::analysis::write_plots(&report, &dir).map_err(|e| e.to_string())?
            {
                stdout_line!("plot written to {}", p.display());
            }
        }
        if write_gains {
            let written = plant::ground::design::write_gain_into_scenario(path, &flight)?;
            stdout_line!(
                "fsw.tvc_gain_paper of {} now holds the designed gain",
                written.display()
            );
        } else if let Some(m) = plant::ground::design::gain_mismatch(&scenario) {
            stdout_line!("note: {m}");
        }
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            stderr_line!("plant analyze: {e}");
            ExitCode::from(exit_code::USAGE)
        }
    }
}

/// `plant analyze --robustness`: the robustness report, its JSON and its maps.
fn analyze_robustness(path: &Path, json: Option<PathBuf>, plot: Option<PathBuf>) -> ExitCode {
    let result = (|| -> Result<(), String> {
        let scenario = plant::scenario::Scenario::load(path).map_err(|e| e.to_string())?;
        let model = plant::ground::robust::robust_model(&scenario);
        let laws = plant::ground::robust::flown_laws(&scenario);
        let report = plant::ground::analysis::robustness::robustness(&model, &laws, plot.is_some())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        stdout_line!(
            "{}",
            plant::ground::analysis::robustness::format_robustness(&report).trim_end()
        );
        if let Some(file) = json {
            let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
            std::fs::write(&file, text + "\n").map_err(|e| format!("{}: {e}", file.display()))?;
            stdout_line!("report written to {}", file.display());
        }
        if let Some(dir) = plot {
            let suffix = if model.avum_slosh.is_some() || model.debris_slosh.is_some() {
                "_slosh"
            } else {
                ""
            };
            for p in plant::ground::analysis::robustness_plot::write_robustness_maps(
                &report, &dir, suffix,
            )
            .map_err(|e| e.to_string())?
            {
                stdout_line!("map written to {}", p.display());
            }
        }
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            stderr_line!("plant analyze: {e}");
            ExitCode::from(exit_code::USAGE)
        }
    }
}

/// `plant check SCENARIO`: exit 0 and the report when valid, 2 and the reason when not.
fn check(path: &std::path::Path) -> ExitCode {
    let result = plant::scenario::Scenario::load(path)
        .map_err(|e| e.to_string())
        .and_then(|s| {
            plant::ground::check::report(&s, &path.display().to_string())
                .map_err(|e| format!("{}: {e}", path.display()))
        });
    match result {
        Ok(text) => {
            stdout_line!("{}", text.trim_end());
            ExitCode::SUCCESS
        }
        Err(e) => {
            stderr_line!("plant check: {e}");
            ExitCode::from(exit_code::USAGE)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { scenario } => check(&scenario),
        Command::Analyze {
            scenario,
            json,
            plot,
            write_gains,
            robustness,
        } => {
            if robustness {
                analyze_robustness(&scenario, json, plot)
            } else {
                analyze(&scenario, json, plot, write_gains)
            }
        }
        Command::Run { options } => run_command(&options),
        Command::Campaign { command } => plant::campaign::cli::main(command),
        Command::Timing {
            scenario,
            duration,
            configs,
            out,
        } => timing(&scenario, duration, configs.as_deref(), &out),
        Command::Faults {
            scenario,
            out,
            jobs,
            transport,
        } => fault_matrix(&scenario, &out, jobs, transport),
        Command::Keys => {
            stdout_line!("{}", plant::scenario::keys_reference().trim_end());
            ExitCode::SUCCESS
        }
        Command::Plot { run_dir } => match plant::ground::plot::plot_run(&run_dir) {
            Ok(path) => {
                stdout_line!("plant: wrote {}", path.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                stderr_line!("plant plot: {e}");
                ExitCode::from(e.code())
            }
        },
        Command::Diff {
            run_a,
            run_b,
            tol,
            rel_tol,
            ignore,
            compare_all,
        } => {
            let mut opts = DiffOptions {
                abs_tol: tol,
                rel_tol,
                ..DiffOptions::default()
            };
            if compare_all {
                opts.ignored.clear();
            }
            opts.ignored.extend(ignore);
            match diff_runs(&run_a, &run_b, &opts) {
                Ok(report) => {
                    for l in &report.lines {
                        stdout_line!("{l}");
                    }
                    ExitCode::from(if report.equal { 0 } else { 1 })
                }
                Err(e) => {
                    stderr_line!("plant diff: {e}");
                    ExitCode::from(exit_code::USAGE)
                }
            }
        }
        Command::AimPoint { scenario, write } => match aim_point(&scenario, write) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                stderr_line!("plant aim-point: {e}");
                ExitCode::from(exit_code::USAGE)
            }
        },
        Command::IgnitionTarget { scenario, write } => match ignition_target(&scenario, write) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                stderr_line!("plant ignition-target: {e}");
                ExitCode::from(exit_code::USAGE)
            }
        },
        Command::IipCheck { scenario, limit_km } => match iip_check(&scenario, limit_km) {
            Ok(true) => ExitCode::SUCCESS,
            Ok(false) => ExitCode::from(1),
            Err(e) => {
                stderr_line!("plant iip-check: {e}");
                ExitCode::from(exit_code::USAGE)
            }
        },
        Command::IipTable { scenario, out } => match iip_table(&scenario, out) {
            Ok(path) => {
                stdout_line!("plant: wrote {}", path.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                stderr_line!("plant iip-table: {e}");
                ExitCode::from(exit_code::USAGE)
            }
        },
    }
}

/// `plant run`: flies the run, prints its summary, exits with its code.
fn run_command(opts: &RunOptions) -> ExitCode {
    if let Err(e) = interfaces::host::signals::install() {
        stderr_line!("plant: warning: {e}: SIGINT and SIGTERM will not stop the run cleanly");
    }
    if opts.target.firmware.is_some() && !opts.target.is_qemu() {
        stderr_line!("plant run: --firmware has no use without --fsw-target qemu");
        return ExitCode::from(exit_code::USAGE);
    }
    match run(opts) {
        Ok(result) => {
            print_summary(&result);
            ExitCode::SUCCESS
        }
        Err(e) => {
            stderr_line!("plant: {}", e.message());
            ExitCode::from(e.code())
        }
    }
}

/// The lines `plant run` prints of a run that ended.
fn print_summary(result: &plant::bench::RunResult) {
    let s = &result.summary;
    stdout_line!(
        "plant: {} ({}, {} ignition, {}) in {}",
        s.outcome,
        s.guidance,
        s.ignition,
        s.pacing,
        result.out_dir.display()
    );
    stdout_line!(
        "  sim {:.1} s in {:.2} s wall ({:.0}x), {} cycles, ignition at {}, cut-off at {}, tether cut at {}",
        s.sim_time_s,
        s.wall_time_s,
        s.sim_to_wall_ratio,
        s.cycles,
        opt_s(s.ignition_time_s),
        opt_s(s.cutoff_time_s),
        opt_s(s.tether_cut_time_s)
    );
    stdout_line!(
        "  delta-v {:.2} m/s, propellant {:.1} kg, max tension {:.0} N, slack {:.2} s",
        s.delta_v_mps,
        s.propellant_used_kg,
        s.max_tether_tension_n,
        s.tether_slack_time_s
    );
    stdout_line!(
        "  max tether angle {:.2} deg, max attitude error {:.2} deg, frames rejected {}",
        s.max_tether_angle_deg,
        s.max_attitude_error_deg,
        s.frames_rejected
    );
    let t = &s.timing;
    stdout_line!(
        "  fsw cycle compute p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        t.fsw_cycle_compute_us.p50,
        t.fsw_cycle_compute_us.p99,
        t.fsw_cycle_compute_us.max
    );
    if let (Some(l), Some(a)) = (&t.wake_lateness_us, &t.frame_age_us) {
        stdout_line!(
            "  wake-up lateness p50 {:.1} / p99 {:.1} / p99.9 {:.1} / max {:.1} us; frame age p99 {:.1} us; overruns {}",
            l.p50,
            l.p99,
            l.p99_9,
            l.max,
            a.p99,
            t.overruns.unwrap_or(0)
        );
    }
    if let Some(i) = &s.impact {
        for (name, imp) in [("avum", &i.avum), ("debris", &i.debris)] {
            if let Some(m) = imp {
                stdout_line!(
                    "  {name} impact {:.2} deg, {:.2} deg at {:.0} s, {:.0} m/s, fpa(120 km) {:.2} deg, in window: {}",
                    m.lat_deg,
                    m.lon_deg,
                    m.time_s,
                    m.velocity_mps,
                    m.flight_path_angle_120km_deg,
                    m.in_window
                );
            }
        }
    }
    if let Some(e) = s.gnc.iip_error_at_cutoff_km {
        stdout_line!("  IIP at cut-off to the AVUM impact: {e:.2} km");
    }
    if let Some(e) = s.gnc.iip_debris_error_at_cutoff_km {
        stdout_line!("  debris IIP at cut-off to the debris impact: {e:.2} km");
    }
}

/// `plant faults`: the fault matrix, printed and written into `out`.
fn fault_matrix(
    scenario: &Path,
    out: &Path,
    jobs: usize,
    transport: plant::bench::run::FswTransport,
) -> ExitCode {
    match plant::bench::fault_matrix::fly(scenario, out, jobs, None, transport) {
        Ok(rows) => {
            stdout_line!("{}", plant::bench::fault_matrix::table(&rows).trim_end());
            stdout_line!("written to {}", out.join("faults.md").display());
            let outside = plant::bench::summary::Classification::ImpactOutsideWindow.to_string();
            let bad = rows.iter().any(|r| !r.ok || r.outcome == outside);
            if bad {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            stderr_line!("plant faults: {e}");
            ExitCode::from(exit_code::USAGE)
        }
    }
}

fn aim_point(scenario: &std::path::Path, write: bool) -> Result<(), String> {
    // Read without its table and checks: the table is designed around what this writes.
    let s = plant::scenario::Scenario::load_for_design(scenario).map_err(|e| e.to_string())?;
    let a =
        plant::ground::aim::aim_point(&s).map_err(|e| format!("{}: {e}", scenario.display()))?;
    for (_, line) in plant::ground::aim::scenario_lines(&a) {
        stdout_line!("{line}");
    }
    stdout_line!(
        "# impacts at {:.3} m/s: AVUM {:.3} deg, debris {:.3} deg; {:.1} kg of propellant of {} kg",
        a.delta_v_mps,
        a.impacts_lat_deg.0,
        a.impacts_lat_deg.1,
        a.propellant_kg,
        s.avum.propellant_kg
    );
    if write {
        for written in plant::ground::aim::write_into_scenario(scenario, &a)? {
            stdout_line!("plant: wrote the aim into {}", written.display());
        }
        stdout_line!(
            "plant: now redesign what depends on the planned delta-v: `plant iip-table {0}`, then `plant ignition-target {0} --write`",
            scenario.display()
        );
    }
    Ok(())
}

fn ignition_target(scenario: &std::path::Path, write: bool) -> Result<(), String> {
    let s = plant::scenario::Scenario::load(scenario).map_err(|e| e.to_string())?;
    let t = plant::ground::ignition::ignition_target(&s)
        .map_err(|e| format!("{}: {e}", scenario.display()))?;
    stdout_line!(
        "ignition_iip_lat_deg = {:.6}   # flight IIP of {} m/s as an impulse at t = {} s: {:.3} deg, {:.3} deg (re-entry propagation: {:.3} deg, {:.3} deg)",
        t.iip_lat_deg,
        s.fsw.cutoff_delta_v_mps,
        s.fsw.ignition_time_s,
        t.iip_lat_deg,
        t.iip_lon_deg,
        t.propagated_lat_deg,
        t.propagated_lon_deg
    );
    if write {
        let written = plant::ground::ignition::write_target_into_scenario(scenario, t.iip_lat_deg)?;
        stdout_line!(
            "plant: wrote fsw.ignition_iip_lat_deg into {}",
            written.display()
        );
    }
    Ok(())
}

fn iip_table(scenario: &std::path::Path, out: Option<PathBuf>) -> Result<PathBuf, String> {
    // Read without its table and checks: the table it references may not exist yet.
    let s = plant::scenario::Scenario::load_for_design(scenario).map_err(|e| e.to_string())?;
    let path = out.or_else(|| s.iip_table_path()).ok_or_else(|| {
        format!(
            "{}: no reentry.iip_table_file and no --out",
            scenario.display()
        )
    })?;
    let (text, d) = plant::ground::iip_table::table_file(&s, &scenario.display().to_string())
        .ok_or_else(|| {
            format!(
                "{}: too few de-orbits of the envelope reach the ground",
                scenario.display()
            )
        })?;
    stdout_line!(
        "plant iip-table: {} samples; IIP vs propagated impact: fit max {:.3} km, rms {:.3} km; check set max {:.3} km in the box, {:.3} km in the domain's margin",
        d.samples,
        d.fit_max_km,
        d.fit_rms_km,
        d.check_km,
        d.check_margin_km
    );
    interfaces::host::files::write_output(&path, text)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

fn iip_check(scenario: &std::path::Path, limit_km: Option<f64>) -> Result<bool, String> {
    let s = plant::scenario::Scenario::load(scenario).map_err(|e| e.to_string())?;
    let rows = plant::ground::iip_check::sweep(&s);
    let km = |e: Option<f64>| e.map_or("-".to_string(), |e| format!("{e:.3}"));
    stdout_line!(
        "phase_deg  dv_scale  bc_scale  avum_impact_lat_deg  avum_impact_lon_deg  avum_iip_error_km  debris_iip_error_km"
    );
    for r in &rows {
        let (lat, lon) = r
            .avum_impact_deg
            .map_or(("-".to_string(), "-".to_string()), |(a, b)| {
                (format!("{a:.3}"), format!("{b:.3}"))
            });
        stdout_line!(
            "{:9.1}  {:8.2}  {:8.2}  {lat:>19}  {lon:>19}  {:>17}  {:>19}",
            r.case.phase_deg,
            r.case.dv_scale,
            r.case.bc_scale,
            km(r.avum_km),
            km(r.debris_km)
        );
    }
    let worst = plant::ground::iip_check::worst_km(&rows);
    stdout_line!("worst IIP error over {} cases: {worst:.3} km", rows.len());
    Ok(limit_km.is_none_or(|l| worst <= l))
}

fn opt_s(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.2} s")).unwrap_or_else(|| "-".into())
}

/// A finite number of seconds > 0.
fn parse_positive_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s}: allowed a finite number of seconds > 0")),
    }
}

/// `plant timing`.
fn timing(scenario: &Path, duration_s: f64, configs: Option<&str>, out: &Path) -> ExitCode {
    let configs = match plant::timing::select(configs) {
        Ok(c) => c,
        Err(e) => {
            stderr_line!("plant timing: {e}");
            return ExitCode::from(exit_code::USAGE);
        }
    };
    if let Err(e) = plant::scenario::Scenario::load(scenario) {
        stderr_line!("plant timing: {e}");
        return ExitCode::from(exit_code::USAGE);
    }
    let report = plant::timing::run_suite(scenario, &configs, duration_s, out, |m| {
        stdout_line!("plant timing: {m}")
    });
    let report = match report {
        Ok(r) => r,
        Err(e) => {
            stderr_line!("plant timing: {e}");
            return ExitCode::from(exit_code::OUTPUT_IO);
        }
    };
    match plant::timing::write_report(&report, out) {
        Ok(paths) => {
            stdout_line!("{}", plant::timing::markdown(&report).trim_end());
            for p in paths {
                stdout_line!("plant timing: {}", p.display());
            }
        }
        Err(e) => {
            stderr_line!("plant timing: {e}");
            return ExitCode::from(exit_code::OUTPUT_IO);
        }
    }
    if report.configs.iter().all(|c| c.same_as_lockstep) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
