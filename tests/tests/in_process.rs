//! `--transport in-process` (README "Transport"): the flight program stepped in the bench's
//! process flies exactly the two-process lockstep run. `telemetry.csv` byte for byte and
//! `summary.json` field for field, apart from the pids, the wall time, its ratio to the sim
//! time, the timing percentiles and `transport` itself: on the nominal, on realistic sensors
//! with the paper's law and the IIP ignition, on a mix of injected faults (frames dropped and
//! corrupted on the bus among them) and on 10 dispersed runs of the footprint campaign, flown
//! as a campaign both ways (its runs.csv and campaign.json too).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;
use system_tests::{bin, plant_run, run_id, scratch, summary, workspace_root};

/// Summary fields a transport may change: who ran where, how long it took on the wall clock
/// (each stage's cost too).
const TRANSPORT_FIELDS: &[&str] = &[
    "fsw_pid",
    "plant_pid",
    "wall_time_s",
    "sim_to_wall_ratio",
    "timing",
    "transport",
    "cost",
];

/// `summary` without the fields a transport may change (and `also`), after checking what the
/// transport says of itself: its name, and the fsw's process (none in-process).
fn comparable(out: &Path, transport: &str, also: &[&str]) -> Value {
    let mut s = summary(out);
    assert_eq!(s["transport"], transport, "{}", out.display());
    assert_eq!(
        s["fsw_pid"].is_null(),
        transport == "in_process",
        "fsw_pid of {}: {}",
        out.display(),
        s["fsw_pid"]
    );
    // The compute time of every cycle is stamped, as the host fsw stamps it.
    let compute = &s["timing"]["fsw_cycle_compute_us"];
    assert_eq!(
        compute["samples"],
        s["cycles"],
        "{}: {compute}",
        out.display()
    );
    assert!(
        compute["p50"].as_f64().is_some_and(|p| p > 0.0),
        "{}: the compute time is not stamped: {compute}",
        out.display()
    );
    let fields = s.as_object_mut().expect("summary is an object");
    for f in TRANSPORT_FIELDS.iter().chain(also) {
        assert!(fields.remove(*f).is_some(), "summary has no {f}");
    }
    s
}

/// The run in `ipc` against the run in `in_process`: the same telemetry bytes, the same
/// summary apart from [`TRANSPORT_FIELDS`] (and `also`).
fn assert_same_run(ipc: &Path, in_process: &Path, also: &[&str]) {
    let a = std::fs::read(ipc.join("telemetry.csv")).expect("ipc telemetry.csv");
    let b = std::fs::read(in_process.join("telemetry.csv")).expect("in-process telemetry.csv");
    assert!(a.len() > 1000, "{}: {} bytes", ipc.display(), a.len());
    if a != b {
        let at = a
            .iter()
            .zip(&b)
            .position(|(x, y)| x != y)
            .unwrap_or(a.len().min(b.len()));
        let line = a[..at].iter().filter(|c| **c == b'\n').count() + 1;
        panic!(
            "telemetry.csv of {} and {} differ from line {line} ({} and {} bytes)",
            ipc.display(),
            in_process.display(),
            a.len(),
            b.len()
        );
    }
    assert_eq!(
        comparable(ipc, "ipc", also),
        comparable(in_process, "in_process", also),
        "summary.json of {} and {}",
        ipc.display(),
        in_process.display()
    );
}

/// Flies `scenario` (with `args`) both ways, one after the other on the same run id, and
/// compares them; both end as `plant run` ends them (the same exit status). Returns the
/// in-process run's directory.
fn fly_both_ways(test: &str, scenario: &str, args: &[&str]) -> PathBuf {
    let dir = scratch(test);
    let id = run_id(test);
    let scenario = workspace_root().join(scenario);
    let (ipc, in_process) = (dir.join("ipc"), dir.join("in-process"));
    let fly = |out: &Path, transport: &str| -> Output {
        let mut all = vec!["--transport", transport];
        all.extend_from_slice(args);
        plant_run(&scenario, out, &id, &all)
    };
    let a = fly(&ipc, "ipc");
    let b = fly(&in_process, "in-process");
    assert_eq!(
        a.status.code(),
        b.status.code(),
        "exit status: ipc {}\nin-process {}",
        String::from_utf8_lossy(&a.stderr),
        String::from_utf8_lossy(&b.stderr)
    );
    assert_same_run(&ipc, &in_process, &[]);
    in_process
}

#[test]
fn the_nominal_flies_alike_in_process() {
    let _ = fly_both_ways("inproc-nominal", "config/nominal.toml", &[]);
}

#[test]
fn realistic_sensors_with_the_papers_law_fly_alike_in_process() {
    let _ = fly_both_ways(
        "inproc-sensors",
        "config/nominal-sensors.toml",
        &["--guidance", "paper", "--ignition", "iip"],
    );
}

/// Hostile IRS frames, a GNSS jump, a corrupt probe, sensor frames corrupted and dropped on the
/// bus, a tether rupture: the frames the bench damages are damaged alike in-process, and the
/// flight program's decoder (CRC, sequence gate) rejects them alike.
#[test]
fn injected_faults_fly_alike_in_process() {
    let s = summary(&fly_both_ways(
        "inproc-faults",
        "config/faults-mix.toml",
        &[],
    ));
    assert!(
        s["frames_rejected_by_fsw"].as_u64().is_some_and(|n| n > 0),
        "the bus faults reached the flight program's decoder: {s}"
    );
}

/// Ten dispersed runs of the footprint campaign's dispersions, shortened to 300 s of flight
/// (the ignition and most of the boost), flown as a campaign in-process (the default, two runs
/// at once in threads of one process: each its own flight program) and over ipc: the same
/// runs.csv and campaign.json, and each run's telemetry and summary alike.
#[test]
fn ten_dispersed_runs_fly_alike_in_process() {
    let dir = scratch("inproc-campaign");
    let footprint =
        std::fs::read_to_string(workspace_root().join("config/campaign-footprint.toml"))
            .expect("config/campaign-footprint.toml");
    let dispersions = footprint
        .split_once("[dispersions]")
        .map(|(_, d)| d)
        .expect("the footprint campaign's dispersions");
    let file = dir.join("campaign.toml");
    std::fs::write(
        &file,
        format!(
            "[campaign]\nscenario = {:?}\nruns = 10\nseed = 2026\n\n[[arm]]\nname = \"paper-iip\"\n\
             set = {{ \"fsw.guidance\" = \"paper\", \"fsw.ignition\" = \"iip\", \"run.max_duration_s\" = 300.0 }}\n\n\
             [dispersions]{dispersions}",
            workspace_root().join("config/nominal-sensors.toml").display().to_string()
        ),
    )
    .expect("campaign written");
    let fly = |out: &Path, transport: &[&str]| {
        let o = Command::new(bin("plant"))
            .args(["campaign", "run"])
            .arg(&file)
            .arg("--out")
            .arg(out)
            .args(["--jobs", "2", "--keep-telemetry"])
            .args(transport)
            .output()
            .expect("plant starts");
        assert!(
            o.status.success(),
            "campaign {}: {}",
            out.display(),
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let (ipc, in_process) = (dir.join("ipc"), dir.join("in-process"));
    fly(&ipc, &["--transport", "ipc"]);
    fly(&in_process, &[]);
    for f in ["runs.csv", "campaign.json"] {
        let a = std::fs::read(ipc.join(f)).expect("ipc campaign output");
        let b = std::fs::read(in_process.join(f)).expect("in-process campaign output");
        assert!(a == b, "{f} of the two campaigns differ");
    }
    let runs = std::fs::read_to_string(ipc.join("runs.csv")).expect("runs.csv");
    assert_eq!(runs.lines().count(), 11, "{runs}");
    for run in 0..10 {
        let name = format!("runs/r{run:04}-paper-iip");
        // The run ids carry each campaign's pid, the scenario paths its directory.
        assert_same_run(
            &ipc.join(&name),
            &in_process.join(&name),
            &["run_id", "scenario"],
        );
    }
}

/// Options that need the flight program in a process of its own are refused in-process,
/// naming both, before anything is created.
#[test]
fn options_of_a_second_process_are_refused_in_process() {
    let dir = scratch("inproc-refused");
    let scenario = workspace_root().join("config/nominal.toml");
    for (option, extra) in [
        ("--realtime", &["--realtime"][..]),
        ("--attach", &["--attach"][..]),
        ("--spin", &["--spin"][..]),
        ("--fsw-target qemu", &["--fsw-target", "qemu"][..]),
    ] {
        let out = dir.join("run");
        let mut args = vec!["--transport", "in-process"];
        args.extend_from_slice(extra);
        let o = plant_run(&scenario, &out, &run_id("inproc-refused"), &args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{option}: {err}");
        assert!(
            err.contains(option) && err.contains("--transport in-process"),
            "{option}: {err}"
        );
        assert!(!out.exists(), "{option}: nothing created");
    }
}
