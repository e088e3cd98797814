//! A bench that fails cleanly (DESIGN §3, §12: nothing lost on a fault): signals stop both processes at a cycle
//! boundary with a summary and every completed cycle on disk and nothing of the run left behind;
//! output directories are not shared or overwritten; every CLI number and path is checked
//! before anything is created; `plant plot` refuses what is not a run's telemetry; a closed
//! stdout pipe ends quietly; `fsw --replay` never overwrites its input or flies unarmed.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use system_tests::{bin, plant_run, run_id, scratch, summary, telemetry, workspace_root};

fn nominal() -> PathBuf {
    workspace_root().join("config/nominal.toml")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `plant run ARGS --out OUT --run-id ID` as the leader of a process group of its own, as a
/// shell starts a foreground job (a terminal's Ctrl-C goes to that whole group).
fn spawn_plant(args: &[&str], out: &Path, id: &str) -> Child {
    use std::os::unix::process::CommandExt;
    Command::new(bin("plant"))
        .process_group(0)
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--run-id")
        .arg(id)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("plant starts")
}

/// `kill -SIG TARGET` (a pid, or `-PGID` for a whole process group).
fn signal(target: impl std::fmt::Display, sig: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg("--")
        .arg(target.to_string())
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{sig} {target}");
}

fn wait_with_deadline(child: &mut Child, deadline: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    while start.elapsed() < deadline {
        if let Ok(Some(status)) = child.try_wait() {
            return status;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    panic!("the process did not exit within {deadline:?}");
}

/// Sim time of the last complete row of the telemetry written so far.
fn last_logged_t_s(out: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(out.join("telemetry.csv")).ok()?;
    let complete = &text[..text.rfind('\n')?];
    let last = complete.lines().last()?;
    last.split(',').next()?.parse().ok()
}

/// Waits until the telemetry on disk reaches `t_s` of sim time.
fn wait_for_sim_time(out: &Path, t_s: f64, child: &mut Child) {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        if last_logged_t_s(out).is_some_and(|t| t > t_s) {
            return;
        }
        if let Ok(Some(s)) = child.try_wait() {
            panic!("the run ended ({s}) before reaching t = {t_s} s");
        }
        std::thread::sleep(Duration::from_millis(3));
    }
    panic!("the run did not reach t = {t_s} s");
}

/// Pids of the children of `pid` (from /proc).
fn children_of(pid: u32) -> Vec<u32> {
    let mut kids = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(child) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid ...: the comm may hold spaces, so split after its ')'.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if ppid == Some(pid) {
            kids.push(child);
        }
    }
    kids
}

fn process_exists(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

/// Where iceoryx2 0.10 keeps its resources with its built-in defaults (no config file), as
/// this project runs it: static service and node files under /tmp/iceoryx2, shared memory
/// (data segments, dynamic service configs, connections, event management) under /dev/shm,
/// all prefixed `iox2_`. Service files carry the service name (`tdsil/<run id>/...`); shared
/// memory files are named by the service's unique id or by port ids, which the nodes' port tags
/// list.
const IOX2_ROOT: &str = "/tmp/iceoryx2";
const SHM: &str = "/dev/shm";

/// Every identifier of run `id`'s iceoryx2 resources while it runs: service hashes and unique
/// ids, node ids and port ids (of the nodes of processes `pids`).
fn iox2_ids_of_run(id: &str, pids: &[u32]) -> BTreeSet<String> {
    let mut ids = BTreeSet::new();
    let services = Path::new(IOX2_ROOT).join("services");
    for e in std::fs::read_dir(&services).into_iter().flatten().flatten() {
        let Ok(text) = std::fs::read_to_string(e.path()) else {
            continue;
        };
        if !text.contains(&format!("\"tdsil/{id}/")) {
            continue;
        }
        let field = |key: &str| -> Option<String> {
            text.lines()
                .find_map(|l| l.strip_prefix(key)?.trim().strip_prefix('=').map(str::trim))
                .map(|v| v.trim_matches('"').to_string())
        };
        if let Some(h) = field("service_hash") {
            ids.insert(h);
        }
        // The unique service id (u128) names the service's dynamic config in /dev/shm.
        if let (Some(p), Some(u)) = (field("payload_value"), field("unique_value"))
            && let (Ok(p), Ok(u)) = (p.parse::<u128>(), u.parse::<u128>())
        {
            ids.insert(((u << 64) | p).to_string());
        }
    }
    let nodes = Path::new(IOX2_ROOT).join("nodes");
    for e in std::fs::read_dir(&nodes).into_iter().flatten().flatten() {
        let details = e.path().join("iox2_node.details");
        let Ok(text) = std::fs::read_to_string(&details) else {
            continue;
        };
        let pid = text
            .lines()
            .find_map(|l| l.strip_prefix("process = "))
            .and_then(|p| p.trim().parse::<u32>().ok());
        if !pid.is_some_and(|p| pids.contains(&p)) {
            continue;
        }
        ids.insert(e.file_name().to_string_lossy().into_owned());
        for tag in std::fs::read_dir(e.path()).into_iter().flatten().flatten() {
            let name = tag.file_name().to_string_lossy().into_owned();
            if let Some(port) = name
                .strip_prefix("iox2_")
                .and_then(|n| n.strip_suffix(".port_tag"))
            {
                ids.insert(port.to_string());
            }
        }
    }
    ids
}

/// The iceoryx2 files that still carry any of `ids` or name run `id`.
fn iox2_leftovers(id: &str, ids: &BTreeSet<String>) -> Vec<String> {
    let mut left = Vec::new();
    let scan = |dir: &Path, depth: u32, left: &mut Vec<String>| {
        fn walk(dir: &Path, depth: u32, f: &mut dyn FnMut(&Path)) {
            for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                let p = e.path();
                f(&p);
                if depth > 0 && p.is_dir() {
                    walk(&p, depth - 1, f);
                }
            }
        }
        walk(dir, depth, &mut |p: &Path| {
            let name = p.to_string_lossy().into_owned();
            let named = ids.iter().any(|i| name.contains(i.as_str()));
            let mentions = p.is_file()
                && p.extension().is_some_and(|x| x == "service")
                && std::fs::read_to_string(p).is_ok_and(|t| t.contains(&format!("\"tdsil/{id}/")));
            if named || mentions {
                left.push(name);
            }
        });
    };
    scan(Path::new(SHM), 0, &mut left);
    scan(Path::new(IOX2_ROOT), 2, &mut left);
    left
}

/// Checks that the telemetry holds cycles 0, 1, ... n-1 consecutively, n = summary `cycles`;
/// returns the last row.
fn assert_complete_telemetry(out: &Path) -> Vec<String> {
    let s = summary(out);
    let (header, rows) = telemetry(out);
    let cycle = header
        .iter()
        .position(|h| h == "cycle")
        .expect("cycle column");
    assert_eq!(
        rows.len() as u64,
        s["cycles"].as_u64().expect("cycles"),
        "one row per completed cycle"
    );
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "row {k} complete");
        assert_eq!(r[cycle], k.to_string(), "rows consecutive at row {k}");
    }
    rows.last().cloned().expect("rows")
}

#[test]
fn sigint_mid_boost_stops_both_processes_cleanly() {
    let dir = scratch("sigint");
    let id = run_id("sigint");
    let out = dir.join("run");
    let mut plant = spawn_plant(&[nominal().to_str().expect("path")], &out, &id);
    // Ignition at 10 s: well inside the boost.
    wait_for_sim_time(&out, 30.0, &mut plant);
    let kids = children_of(plant.id());
    assert_eq!(kids.len(), 1, "one fsw child: {kids:?}");
    let fsw = kids[0];
    let ids = iox2_ids_of_run(&id, &[plant.id(), fsw]);
    assert!(
        ids.len() >= 8,
        "the live run's iceoryx2 resources are found: {ids:?}"
    );

    // As Ctrl-C in a terminal: SIGINT to the whole foreground group. The fsw has a group of its
    // own, so only the bench gets it, and stops the fsw in order.
    signal(format!("-{}", plant.id()), "INT");
    let sent = Instant::now();
    let status = wait_with_deadline(&mut plant, Duration::from_secs(5));
    let took = sent.elapsed();
    eprintln!("SIGINT to exit: {} ms", took.as_millis());
    let err = {
        use std::io::Read;
        let mut e = String::new();
        let _ = plant.stderr.take().expect("stderr").read_to_string(&mut e);
        e
    };
    assert_eq!(status.code(), Some(130), "SIGINT exit code; stderr: {err}");
    assert!(err.contains("interrupted by SIGINT"), "message: {err}");

    let s = summary(&out);
    assert_eq!(s["outcome"], "interrupted");
    assert_eq!(s["interrupted_by"], "SIGINT");
    let last = assert_complete_telemetry(&out);
    let (header, _) = telemetry(&out);
    let col = |n: &str| header.iter().position(|h| h == n).expect(n);
    assert_eq!(last[col("mode")], "boost", "stopped mid-boost");
    let t_last: f64 = last[col("t_s")].parse().expect("t_s");
    assert!(t_last > 30.0, "last row at {t_last} s");

    assert!(!process_exists(fsw), "fsw (pid {fsw}) is gone");
    let left = iox2_leftovers(&id, &ids);
    assert!(left.is_empty(), "iceoryx2 files of run {id} left: {left:?}");
}

#[test]
fn sigterm_stops_a_realtime_run_cleanly() {
    let dir = scratch("sigterm-rt");
    let id = run_id("sigterm-rt");
    let out = dir.join("run");
    let mut plant = spawn_plant(
        &[
            nominal().to_str().expect("path"),
            "--realtime",
            "--duration",
            "30",
        ],
        &out,
        &id,
    );
    // Rows reach the disk in 64 KiB blocks: about 1.3 s of real time each.
    wait_for_sim_time(&out, 1.0, &mut plant);
    let kids = children_of(plant.id());
    let ids = iox2_ids_of_run(&id, &[vec![plant.id()], kids.clone()].concat());
    signal(plant.id(), "TERM");
    let status = wait_with_deadline(&mut plant, Duration::from_secs(5));
    assert_eq!(status.code(), Some(143), "SIGTERM exit code");
    let s = summary(&out);
    assert_eq!(s["outcome"], "interrupted");
    assert_eq!(s["interrupted_by"], "SIGTERM");
    assert_eq!(s["pacing"], "realtime");
    let (header, rows) = telemetry(&out);
    assert_eq!(rows.len() as u64, s["cycles"].as_u64().expect("cycles"));
    assert!(
        rows.iter().all(|r| r.len() == header.len()),
        "rows complete"
    );
    for k in kids {
        assert!(!process_exists(k), "fsw (pid {k}) is gone");
    }
    let left = iox2_leftovers(&id, &ids);
    assert!(left.is_empty(), "iceoryx2 files of run {id} left: {left:?}");
}

#[test]
fn sigint_while_waiting_for_an_attached_fsw_ends_at_once() {
    let dir = scratch("sigint-attach");
    let id = run_id("sigint-attach");
    let out = dir.join("run");
    let mut plant = spawn_plant(&[nominal().to_str().expect("path"), "--attach"], &out, &id);
    let start = Instant::now();
    while !out.join("telemetry.csv").exists() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    signal(plant.id(), "INT");
    let status = wait_with_deadline(&mut plant, Duration::from_secs(3));
    assert_eq!(status.code(), Some(130));
    let s = summary(&out);
    assert_eq!(s["outcome"], "interrupted");
    assert_eq!(s["cycles"], 0);
}

/// A signal while the flight program is still starting (it does not read the link yet) is
/// passed on to it: the run ends within the second signals are honoured in, not after the
/// goodbye and exit waits meant for a flight program that answers (3.2 s before).
#[test]
fn sigint_while_the_fsw_starts_ends_within_a_second_and_stops_it() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("sigint-fsw-start");
    let id = run_id("sigint-fsw-start");
    let out = dir.join("run");
    // A flight program that never gets as far as its boot message.
    let stand_in = dir.join("slow-fsw");
    std::fs::write(&stand_in, "#!/bin/sh\nexec sleep 60\n").expect("stand-in written");
    std::fs::set_permissions(&stand_in, std::fs::Permissions::from_mode(0o755))
        .expect("stand-in executable");
    let fsw = stand_in.to_str().expect("path");
    let mut plant = spawn_plant(
        &[nominal().to_str().expect("path"), "--fsw", fsw],
        &out,
        &id,
    );
    let start = Instant::now();
    let mut kids = Vec::new();
    while kids.is_empty() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
        kids = children_of(plant.id());
    }
    assert!(!kids.is_empty(), "the stand-in flight program started");
    std::thread::sleep(Duration::from_millis(100));
    let sent = Instant::now();
    signal(plant.id(), "INT");
    let status = wait_with_deadline(&mut plant, Duration::from_secs(10));
    let took = sent.elapsed();
    let err = plant
        .stderr
        .take()
        .map(|mut e| {
            let mut t = String::new();
            let _ = std::io::Read::read_to_string(&mut e, &mut t);
            t
        })
        .unwrap_or_default();
    assert_eq!(status.code(), Some(130), "stderr: {err}");
    assert!(
        took < Duration::from_secs(1),
        "SIGINT during the fsw's start-up took {} ms",
        took.as_millis()
    );
    for k in kids {
        assert!(!process_exists(k), "the stand-in (pid {k}) is gone");
    }
    assert_eq!(summary(&out)["outcome"], "interrupted");
}

#[test]
fn an_output_directory_holding_a_run_is_refused_unless_force() {
    let dir = scratch("out-held");
    let out = dir.join("run");
    let o = plant_run(
        &nominal(),
        &out,
        &run_id("out-held-1"),
        &["--duration", "2"],
    );
    assert!(o.status.success(), "first run: {}", stderr(&o));
    let before = std::fs::read(out.join("telemetry.csv")).expect("telemetry");

    let o = plant_run(
        &nominal(),
        &out,
        &run_id("out-held-2"),
        &["--duration", "1"],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(
        err.contains(&out.display().to_string())
            && err.contains("already holds a run")
            && err.contains("--force"),
        "message names the directory and --force: {err}"
    );
    assert_eq!(
        std::fs::read(out.join("telemetry.csv")).expect("telemetry"),
        before,
        "the first run is untouched"
    );

    let o = plant_run(
        &nominal(),
        &out,
        &run_id("out-held-3"),
        &["--duration", "1", "--force"],
    );
    assert!(o.status.success(), "--force: {}", stderr(&o));
    assert_eq!(summary(&out)["cycles"], 50);
    assert!(
        !out.join(".plant-run.lock").exists(),
        "the lock file goes with the run"
    );
}

#[test]
fn two_runs_cannot_share_an_output_directory() {
    let dir = scratch("out-shared");
    let out = dir.join("run");
    let first_id = run_id("out-shared-1");
    let mut first = spawn_plant(&[nominal().to_str().expect("path")], &out, &first_id);
    wait_for_sim_time(&out, 5.0, &mut first);
    let o = plant_run(
        &nominal(),
        &out,
        &run_id("out-shared-2"),
        &["--duration", "1", "--force"],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(
        err.contains(&out.display().to_string())
            && err.contains("in use by another run")
            && err.contains(&format!("plant pid {}", first.id()))
            && err.contains(&first_id),
        "message names the directory and the holder: {err}"
    );
    // End the first run early; it is unharmed by the second.
    signal(first.id(), "INT");
    let status = wait_with_deadline(&mut first, Duration::from_secs(5));
    assert_eq!(status.code(), Some(130));
    assert_eq!(summary(&out)["run_id"], first_id.as_str());
    assert_complete_telemetry(&out);
}

#[test]
fn a_bad_run_id_exits_2_before_creating_anything() {
    let dir = scratch("bad-run-id");
    let out = dir.join("run");
    let o = plant_run(&nominal(), &out, "bad id!", &["--duration", "1"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains("--run-id") && err.contains("allowed"), "{err}");
    assert!(!out.exists(), "no output directory");

    let o = Command::new(bin("fsw"))
        .args(["--run-id", "bad/id", "--wait-bench-s", "1"])
        .output()
        .expect("fsw runs");
    assert_eq!(o.status.code(), Some(2), "fsw: {}", stderr(&o));
    assert!(stderr(&o).contains("--run-id"));
}

#[test]
fn cli_numbers_are_checked_with_the_option_and_range_named() {
    let dir = scratch("cli-numbers");
    for (k, bad) in ["-5", "0", "nan", "inf", "-inf", "abc", "0.001"]
        .iter()
        .enumerate()
    {
        let out = dir.join(format!("run{k}"));
        let o = plant_run(
            &nominal(),
            &out,
            &run_id(&format!("cli{k}")),
            &["--duration", bad],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "--duration {bad}: {err}");
        assert!(
            err.contains("--duration") && err.contains("allowed"),
            "--duration {bad}: {err}"
        );
        assert!(!out.exists(), "--duration {bad}: nothing created");
    }
    for bad in ["nan", "-1", "0", "inf"] {
        let o = Command::new(bin("fsw"))
            .args(["--run-id", "never-used", "--wait-bench-s", bad])
            .output()
            .expect("fsw runs");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "--wait-bench-s {bad}: {err}");
        assert!(
            err.contains("--wait-bench-s") && err.contains("allowed"),
            "{err}"
        );
    }
    let o = Command::new(bin("fsw"))
        .args([
            "--replay",
            "x",
            "--replay-out",
            "y",
            "--replay-max-cycles",
            "0",
        ])
        .output()
        .expect("fsw runs");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--replay-max-cycles"));
    for (opt, bad) in [("--tol", "nan"), ("--tol", "-1"), ("--rel-tol", "inf")] {
        let o = Command::new(bin("plant"))
            .args(["diff", "a", "b", opt, bad])
            .output()
            .expect("plant runs");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{opt} {bad}: {err}");
        assert!(err.contains(opt) && err.contains("allowed"), "{err}");
    }
}

#[test]
fn help_documents_the_exit_codes() {
    let o = Command::new(bin("plant"))
        .arg("--help")
        .output()
        .expect("plant runs");
    let help = String::from_utf8_lossy(&o.stdout);
    for line in [
        "  2    bad command line",
        "  3    peer fault",
        "  4    the flight program refused the parameter table",
        "  5    an output could not be written",
        "  6    physics",
        "  130  interrupted by SIGINT (143: SIGTERM",
    ] {
        assert!(help.contains(line), "{line:?} in plant --help:\n{help}");
    }
}

/// A short run's output directory.
fn short_run(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec!["--duration", "3"];
    args.extend_from_slice(extra);
    let o = plant_run(&nominal(), &out, &run_id(name), &args);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    out
}

#[test]
fn plot_refuses_what_is_not_a_runs_telemetry() {
    let dir = scratch("plot-bad");
    let good = short_run(&dir, "plot-good", &[]);
    let text = std::fs::read_to_string(good.join("telemetry.csv")).expect("telemetry");
    let lines: Vec<&str> = text.lines().collect();
    let rejoin = |ls: &[&str]| ls.iter().map(|l| format!("{l}\n")).collect::<String>();
    let mut garbage_cell: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    garbage_cell[5] = garbage_cell[5].replacen(",stand_off,", ",stand_off,x", 1);
    let garbage_cell: Vec<&str> = garbage_cell.iter().map(String::as_str).collect();
    let cases: Vec<(&str, String, &[&str])> = vec![
        // Cut in the middle of the last row.
        (
            "truncated",
            text[..text.len() - 7].to_string(),
            &["line 151", "cut in the middle of a row"],
        ),
        // A row short of columns.
        (
            "short-row",
            rejoin(&lines[..10]) + "0.2,10,stand_off,0\n",
            &["line 11", "4 fields where the header has"],
        ),
        (
            "bad-header",
            text.replacen("thrust_n", "thrust_kn", 1),
            &["line 1", "`thrust_kn`", "`thrust_n`"],
        ),
        (
            "garbage-cell",
            rejoin(&garbage_cell),
            &["line 6", "column `events`", "not a number"],
        ),
        ("header-only", rejoin(&lines[..1]), &["no rows"]),
    ];
    for (name, content, expected) in cases {
        let run = dir.join(name);
        std::fs::create_dir_all(&run).expect("dir");
        let csv = run.join("telemetry.csv");
        std::fs::write(&csv, content).expect("csv");
        let o = Command::new(bin("plant"))
            .arg("plot")
            .arg(&run)
            .output()
            .expect("plant runs");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(&csv.display().to_string()),
            "{name}: the file is named: {err}"
        );
        for e in expected {
            assert!(err.contains(e), "{name}: {e:?} in {err}");
        }
        assert!(!run.join("fig3.png").exists(), "{name}: no plot written");
    }
    let missing = dir.join("missing");
    std::fs::create_dir_all(&missing).expect("dir");
    let o = Command::new(bin("plant"))
        .arg("plot")
        .arg(&missing)
        .output()
        .expect("plant runs");
    assert_eq!(o.status.code(), Some(5), "unreadable: {}", stderr(&o));

    let o = Command::new(bin("plant"))
        .arg("plot")
        .arg(&good)
        .output()
        .expect("plant runs");
    assert!(o.status.success(), "good run: {}", stderr(&o));
    assert!(good.join("fig3.png").is_file());
}

#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    let dir = scratch("broken-pipe");
    let out = dir.join("run");
    let mut child = Command::new(bin("plant"))
        .arg("run")
        .arg(nominal())
        .args([
            "--duration",
            "5",
            "--run-id",
            &run_id("broken-pipe"),
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("plant starts");
    // The reader goes away before the first line (as `| head -0` would).
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("plant ends");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "stderr: {err}");
    assert!(!err.contains("panicked"), "no panic: {err}");
    assert_eq!(summary(&out)["outcome"], "stopped_early");
}

/// A recording of a short run (parameter table, sensor frames, shutdown), as records.
fn recording(dir: &Path, name: &str) -> (PathBuf, Vec<Vec<u8>>) {
    let rec = dir.join("run.rec");
    let o = plant_run(
        &nominal(),
        &dir.join("recorded"),
        &run_id(name),
        &["--duration", "1", "--record", rec.to_str().expect("path")],
    );
    assert!(o.status.success(), "recording: {}", stderr(&o));
    let bytes = std::fs::read(&rec).expect("recording");
    let records = interfaces::record::records(&bytes)
        .map(|r| {
            let frame = r.expect("a record");
            let mut v = interfaces::record::prefix(frame.len())
                .expect("prefix")
                .to_vec();
            v.extend_from_slice(frame);
            v
        })
        .collect();
    (rec, records)
}

fn replay(input: &Path, output: &Path) -> Output {
    Command::new(bin("fsw"))
        .arg("--replay")
        .arg(input)
        .arg("--replay-out")
        .arg(output)
        .output()
        .expect("fsw runs")
}

#[test]
fn replay_refuses_to_overwrite_its_input() {
    let dir = scratch("replay-self");
    let (rec, _) = recording(&dir, "replay-self-rec");
    let before = std::fs::read(&rec).expect("recording");
    let sub = dir.join("sub");
    std::fs::create_dir_all(&sub).expect("dir");
    let link = dir.join("link.rec");
    std::os::unix::fs::symlink(&rec, &link).expect("symlink");
    for out in [rec.clone(), sub.join("../run.rec"), link] {
        let o = replay(&rec, &out);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", out.display());
        assert!(
            err.contains("--replay-out") && err.contains("is the recording itself"),
            "{err}"
        );
    }
    assert_eq!(
        std::fs::read(&rec).expect("recording"),
        before,
        "input untouched"
    );
    let o = replay(&rec, &dir.join("out.rec"));
    assert!(o.status.success(), "a good replay: {}", stderr(&o));
}

#[test]
fn replay_without_an_armed_table_fails() {
    let dir = scratch("replay-unarmed");
    let (_, records) = recording(&dir, "replay-unarmed-rec");
    assert!(records.len() > 3, "table, sensor frames, shutdown");
    let write = |name: &str, rs: &[Vec<u8>]| {
        let p = dir.join(name);
        std::fs::write(&p, rs.concat()).expect("recording written");
        p
    };
    // No table.
    let missing = write("missing.rec", &records[1..]);
    // A corrupt table (a payload byte flipped: the CRC fails).
    let mut corrupt = records.clone();
    corrupt[0][40] ^= 0xff;
    let corrupt = write("corrupt.rec", &corrupt);
    // A table the flight program refuses: re-encoded with a negative minor cycle.
    let frame = &records[0][interfaces::record::LEN_BYTES..];
    let (header, mut table) = interfaces::frame::decode::<interfaces::ParamTable>(frame)
        .expect("the first record is the table");
    table.minor_cycle_s = -1.0;
    let mut buf = vec![0u8; interfaces::WIRE_CAPACITY + 2];
    let n =
        interfaces::record::encode_record(&table, header.sequence, header.sim_time_ns, &mut buf)
            .expect("encodes");
    let mut refused = records.clone();
    refused[0] = buf[..n].to_vec();
    let refused = write("refused.rec", &refused);

    for (input, expected) in [
        (missing, "holds no parameter table"),
        (corrupt, "does not decode"),
        (refused, "was refused: fsw.minor_cycle_s = -1: out of range"),
    ] {
        let out = dir.join("out.rec");
        let o = replay(&input, &out);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(4), "{}: {err}", input.display());
        assert!(
            err.contains("never armed") && err.contains(expected),
            "{expected:?} in {err}"
        );
        assert!(!out.exists(), "no output of an unarmed replay");
    }
}

#[test]
fn an_output_that_is_an_input_or_another_output_is_refused() {
    let dir = scratch("out-is-in");
    let scenario = system_tests::scenario_with(&dir, "s.toml", &[]);
    let before = std::fs::read(&scenario).expect("scenario");
    let out = dir.join("run");
    // --record onto the scenario.
    let o = plant_run(
        &scenario,
        &out,
        &run_id("out-is-in-1"),
        &[
            "--duration",
            "1",
            "--record",
            scenario.to_str().expect("path"),
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--record") && err.contains("the scenario"),
        "{err}"
    );
    assert_eq!(std::fs::read(&scenario).expect("scenario"), before);
    assert!(!out.exists(), "nothing created");
    // --record onto the run's own telemetry, spelt another way.
    std::fs::create_dir_all(dir.join("elsewhere")).expect("dir");
    let record = dir.join("elsewhere/../run/telemetry.csv");
    let o = plant_run(
        &scenario,
        &out,
        &run_id("out-is-in-2"),
        &[
            "--duration",
            "1",
            "--record",
            record.to_str().expect("path"),
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--record") && err.contains("telemetry.csv"),
        "{err}"
    );
    assert!(!out.join("summary.json").exists(), "no run flown");

    // `campaign scenario --out` onto the campaign file or onto its scenario.
    let campaign = dir.join("c.toml");
    let text = "[campaign]\nscenario = \"s.toml\"\nruns = 2\nseed = 1\n\n[[arm]]\nname = \"a\"\n";
    std::fs::write(&campaign, text).expect("campaign");
    for (target, what) in [(&campaign, "the campaign file"), (&scenario, "scenario")] {
        let o = Command::new(bin("plant"))
            .args(["campaign", "scenario"])
            .arg(&campaign)
            .args(["--run", "0", "--arm", "a", "--out"])
            .arg(target)
            .output()
            .expect("plant starts");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("--out") && err.contains(what), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&campaign).expect("campaign"), text);
    assert_eq!(std::fs::read(&scenario).expect("scenario"), before);
}

/// `plant ARGS` with `disk` a 2 MB tmpfs in a mount namespace of its own (the mount goes with
/// the command, whatever happens), then what the disk holds copied into `copy`; `None` with
/// the reason printed where mounting is not allowed (not root).
fn plant_on_a_full_disk(disk: &Path, copy: &Path, args: &[&std::ffi::OsStr]) -> Option<Output> {
    let uid = Command::new("id").arg("-u").output().expect("id runs");
    if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
        println!("skipped: mounting the 2 MB tmpfs needs root");
        return None;
    }
    std::fs::create_dir_all(disk).expect("mount point");
    std::fs::create_dir_all(copy).expect("copy");
    let script = "disk=$1; copy=$2; shift 2; \
                  mount -t tmpfs -o size=2m plant-test \"$disk\" || exit 99; \
                  \"$@\"; rc=$?; cp -a \"$disk/.\" \"$copy/\"; exit $rc";
    let o = Command::new("unshare")
        .args(["-m", "sh", "-c", script, "sh"])
        .arg(disk)
        .arg(copy)
        .arg(bin("plant"))
        .args(args)
        .output()
        .expect("unshare starts");
    if o.status.code() == Some(99) {
        println!("skipped: cannot mount a tmpfs here: {}", stderr(&o));
        return None;
    }
    Some(o)
}

/// Every file under `dir`, recursively.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![dir.to_path_buf()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// No half-written file: no temporary, no lock left, and each of `whole` absent or complete
/// (non-empty and, for JSON, parsing).
fn assert_nothing_half_written(dir: &Path, whole: &[&str]) {
    for p in files_under(dir) {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        assert!(
            !name.ends_with(".tmp"),
            "temporary file left: {}",
            p.display()
        );
        assert_ne!(name, ".plant-run.lock", "lock file left: {}", p.display());
        if whole.contains(&name) {
            let text = std::fs::read_to_string(&p).expect("readable");
            assert!(!text.is_empty(), "empty {}", p.display());
            if name.ends_with(".json") {
                serde_json::from_str::<serde_json::Value>(&text)
                    .unwrap_or_else(|e| panic!("{} half-written: {e}", p.display()));
            }
        }
    }
}

#[test]
fn a_full_disk_exits_5_naming_the_first_failed_write_and_leaves_nothing_half_written() {
    let dir = scratch("disk-full");
    let copy = dir.join("copy-run");
    let Some(o) = plant_on_a_full_disk(
        &dir.join("disk-run"),
        &copy,
        &[
            "run".as_ref(),
            nominal().as_os_str(),
            "--out".as_ref(),
            dir.join("disk-run/run").as_os_str(),
            "--run-id".as_ref(),
            run_id("disk-full-1").as_ref(),
        ],
    ) else {
        return;
    };
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(5), "plant run: {err}");
    assert!(
        err.contains("telemetry.csv"),
        "the telemetry write failed first: {err}"
    );
    assert_nothing_half_written(&copy, &["summary.json"]);

    let campaign = dir.join("c.toml");
    std::fs::write(
        &campaign,
        format!(
            "[campaign]\nscenario = {:?}\nruns = 2\nseed = 1\n\n[[arm]]\nname = \"a\"\n",
            nominal().display().to_string()
        ),
    )
    .expect("campaign");
    let copy = dir.join("copy-campaign");
    let Some(o) = plant_on_a_full_disk(
        &dir.join("disk-campaign"),
        &copy,
        &[
            "campaign".as_ref(),
            "run".as_ref(),
            campaign.as_os_str(),
            "--out".as_ref(),
            dir.join("disk-campaign/c").as_os_str(),
            "--jobs".as_ref(),
            "1".as_ref(),
            // A campaign's run writes telemetry only when it is kept: kept, it fills the disk.
            "--keep-telemetry".as_ref(),
        ],
    ) else {
        return;
    };
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(5), "plant campaign run: {err}");
    assert!(
        err.contains("telemetry.csv"),
        "the telemetry write failed first: {err}"
    );
    assert_nothing_half_written(
        &copy,
        &[
            "runs.csv",
            "campaign.json",
            "campaign-id.json",
            "row.json",
            "summary.json",
            "error.txt",
        ],
    );
}
