//! Faults of the processes themselves (issue 2, point 7 and 9c): a dead or silent peer ends the
//! other within 2 s with a message naming it and the last cycle; the telemetry up to that cycle
//! is on disk; stale iceoryx2 resources of a killed run do not block the next one.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use system_tests::{bin, plant_run, run_id, scratch, summary, telemetry, workspace_root};

fn wait_with_deadline(
    child: &mut std::process::Child,
    deadline: Duration,
) -> Option<std::process::ExitStatus> {
    let start = Instant::now();
    while start.elapsed() < deadline {
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

fn start_attached(id: &str, out: &std::path::Path) -> (std::process::Child, std::process::Child) {
    let scenario = workspace_root().join("config/nominal.toml");
    let plant = Command::new(bin("plant"))
        .args([
            "run",
            scenario.to_str().expect("path"),
            "--attach",
            "--run-id",
            id,
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("plant starts");
    let fsw = Command::new(bin("fsw"))
        .args(["--run-id", id])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fsw starts");
    (plant, fsw)
}

fn stderr_of(child: std::process::Child) -> String {
    let out = child.wait_with_output().expect("output");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Waits until the run has logged at least `rows` cycles.
fn wait_for_rows(out: &std::path::Path, rows: usize) {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        if let Ok(text) = std::fs::read_to_string(out.join("telemetry.csv"))
            && text.lines().count() > rows
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the run did not reach {rows} cycles");
}

#[test]
fn killing_fsw_ends_the_bench_within_2_s_and_keeps_the_telemetry() {
    let dir = scratch("kill-fsw");
    let id = run_id("kill-fsw");
    let out = dir.join("run");
    let (mut plant, mut fsw) = start_attached(&id, &out);
    // The bench flushes its log at the end; before that the rows trickle out in 64 KiB blocks.
    wait_for_rows(&out, 2000);
    fsw.kill().expect("kill fsw");
    let _ = fsw.wait();
    let killed_at = Instant::now();
    let status =
        wait_with_deadline(&mut plant, Duration::from_secs(2)).expect("plant exits within 2 s");
    assert!(killed_at.elapsed() < Duration::from_secs(2));
    assert!(!status.success());
    let err = stderr_of(plant);
    assert!(
        err.contains("fsw") && err.contains("after cycle"),
        "message: {err}"
    );
    let last_cycle: u32 = err
        .split("after cycle ")
        .nth(1)
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .expect("the message names the last cycle");
    let s = summary(&out);
    assert_eq!(s["outcome"], "fault");
    let (_, rows) = telemetry(&out);
    // Every cycle up to the one the fsw did not answer is logged.
    assert_eq!(
        rows.len() as u32,
        last_cycle,
        "rows on disk vs last cycle {last_cycle}"
    );

    // The dead node's iceoryx2 resources must not block a new run on the same run id.
    let again = dir.join("again");
    let scenario = workspace_root().join("config/nominal.toml");
    let o = plant_run(&scenario, &again, &id, &["--duration", "5"]);
    assert!(
        o.status.success(),
        "rerun failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(summary(&again)["outcome"], "stopped_early");
}

#[test]
fn killing_the_bench_ends_fsw_within_2_s() {
    let dir = scratch("kill-plant");
    let id = run_id("kill-plant");
    let out = dir.join("run");
    let (mut plant, mut fsw) = start_attached(&id, &out);
    wait_for_rows(&out, 2000);
    plant.kill().expect("kill plant");
    let _ = plant.wait();
    let status =
        wait_with_deadline(&mut fsw, Duration::from_secs(2)).expect("fsw exits within 2 s");
    assert!(!status.success());
    let err = stderr_of(fsw);
    assert!(
        err.contains("bench") && err.contains("after cycle"),
        "message: {err}"
    );
}
