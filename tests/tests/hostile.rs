//! A hostile file system and command line (issue 20, item 6): symbolic links inside `--out`
//! are never followed, inputs that are not regular files (devices, FIFOs) or are too large are
//! refused before they are read, a run id cannot read as an option, and a run id is held by
//! one run at a time.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use system_tests::{bin, plant_run, run_id, scratch, workspace_root};

fn nominal() -> PathBuf {
    workspace_root().join("config/nominal.toml")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `cmd` to its end, killed (and the test failed) if it has not ended within `limit`:
/// a reader stuck on a FIFO or growing on `/dev/zero` never ends by itself. The limit is a
/// hang detector, not a speed requirement: every command here ends in well under a second.
fn output_within(cmd: &mut Command, limit: Duration) -> Output {
    let mut child: Child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not end within {limit:?}: reading without bound?");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

const HANG: Duration = Duration::from_secs(60);

fn mkfifo(path: &Path) {
    let o = Command::new("mkfifo").arg(path).output().expect("mkfifo");
    assert!(o.status.success(), "mkfifo: {}", stderr(&o));
}

#[test]
fn links_inside_the_output_directory_are_never_followed() {
    let dir = scratch("hostile-links");
    let victim = dir.join("victim");
    std::fs::write(&victim, "precious").expect("victim");

    // A lock file that is a link to the victim: refused, the victim untouched.
    let out = dir.join("lock-link");
    std::fs::create_dir_all(&out).expect("dir");
    std::os::unix::fs::symlink(&victim, out.join(".plant-run.lock")).expect("link");
    let o = plant_run(&nominal(), &out, &run_id("hl-lock"), &["--duration", "1"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(".plant-run.lock") && err.contains("symbolic link"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&victim).expect("victim"),
        "precious"
    );

    // Dangling run files: their targets are never created outside the directory.
    for name in ["telemetry.csv", "summary.json"] {
        let out = dir.join(format!("dangling-{name}"));
        std::fs::create_dir_all(&out).expect("dir");
        let target = dir.join(format!("created-by-{name}"));
        std::os::unix::fs::symlink(&target, out.join(name)).expect("link");
        let o = plant_run(
            &nominal(),
            &out,
            &run_id("hl-dangling"),
            &["--duration", "1"],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(!target.exists(), "{name}: its target was created");
    }

    // A recording that is a link to the victim: refused as an output, the victim untouched.
    let out = dir.join("record-link");
    let rec = dir.join("rec-link");
    std::os::unix::fs::symlink(&victim, &rec).expect("link");
    let o = plant_run(
        &nominal(),
        &out,
        &run_id("hl-record"),
        &["--duration", "1", "--record", rec.to_str().expect("path")],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(5), "{err}");
    assert!(err.contains("symbolic link"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&victim).expect("victim"),
        "precious"
    );

    // `plant plot` does not write through a fig3.png link.
    let out = dir.join("plot-link");
    let o = plant_run(&nominal(), &out, &run_id("hl-plot"), &["--duration", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::os::unix::fs::symlink(&victim, out.join("fig3.png")).expect("link");
    let o = Command::new(bin("plant"))
        .arg("plot")
        .arg(&out)
        .output()
        .expect("plot");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(5), "{err}");
    assert!(
        err.contains("fig3.png") && err.contains("symbolic link"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&victim).expect("victim"),
        "precious"
    );

    // Nor `plant analyze --plot` through a Nichols chart's link, PNG or SVG.
    for name in ["nichols_lqr.png", "nichols_baseline.svg"] {
        let plots = dir.join(format!("analyze-link-{name}"));
        std::fs::create_dir_all(&plots).expect("plot dir");
        std::os::unix::fs::symlink(&victim, plots.join(name)).expect("link");
        let o = Command::new(bin("plant"))
            .arg("analyze")
            .arg(nominal())
            .arg("--plot")
            .arg(&plots)
            .output()
            .expect("analyze");
        let err = stderr(&o);
        assert!(!o.status.success(), "{name}: {err}");
        assert!(
            err.contains(name) && err.contains("symbolic link"),
            "{name}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(&victim).expect("victim"),
            "precious",
            "{name}"
        );
    }
}

#[test]
fn inputs_that_are_not_regular_files_or_too_large_are_refused() {
    let dir = scratch("hostile-inputs");
    let fifo = dir.join("fifo.toml");
    mkfifo(&fifo);
    let check =
        |path: &Path| output_within(Command::new(bin("plant")).arg("check").arg(path), HANG);
    for (path, what) in [
        (PathBuf::from("/dev/zero"), "character device"),
        (fifo.clone(), "FIFO"),
        (dir.clone(), "directory"),
    ] {
        let o = check(&path);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", path.display());
        assert!(
            err.contains(what) && err.contains("not a regular file"),
            "{err}"
        );
    }
    // A base that is a device, or a FIFO.
    for base in ["/dev/zero", fifo.to_str().expect("path")] {
        let scenario = dir.join("with-base.toml");
        std::fs::write(&scenario, format!("base = {base:?}\n")).expect("scenario");
        let o = check(&scenario);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("base") && err.contains("not a regular file"),
            "{err}"
        );
    }
    // A scenario larger than the cap: refused with its size and the cap.
    let big = dir.join("big.toml");
    let mut text = std::fs::read_to_string(nominal()).expect("nominal");
    while text.len() <= 5 << 20 {
        text.push_str(&"# padding\n".repeat(10_000));
    }
    std::fs::write(&big, &text).expect("big");
    let o = check(&big);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("is {} bytes", text.len())) && err.contains("bytes allowed"),
        "{err}"
    );
    // A campaign whose scenario is a device.
    let campaign = dir.join("campaign.toml");
    std::fs::write(
        &campaign,
        "[campaign]\nscenario = \"/dev/zero\"\nruns = 1\nseed = 1\n\n[[arm]]\nname = \"a\"\nset = {}\n",
    )
    .expect("campaign");
    let o = output_within(
        Command::new(bin("plant"))
            .args(["campaign", "check"])
            .arg(&campaign),
        HANG,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    // A replay of a device or a FIFO.
    for input in [PathBuf::from("/dev/zero"), fifo.clone()] {
        let o = output_within(
            Command::new(bin("fsw"))
                .arg("--replay")
                .arg(&input)
                .arg("--replay-out")
                .arg(dir.join("replay.out")),
            HANG,
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(4), "{err}");
        assert!(err.contains("not a regular file"), "{err}");
    }
}

#[test]
fn a_run_id_cannot_read_as_an_option() {
    let dir = scratch("hostile-run-id");
    let out = dir.join("run");
    let o = Command::new(bin("plant"))
        .arg("run")
        .arg(nominal())
        .arg("--out")
        .arg(&out)
        .arg("--run-id=-x")
        .args(["--duration", "1"])
        .output()
        .expect("plant");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--run-id") && err.contains("not starting with -"),
        "{err}"
    );
    assert!(!out.exists(), "nothing created");
}

#[test]
fn a_run_id_is_held_by_one_run_at_a_time() {
    let dir = scratch("hostile-same-id");
    let id = run_id("hostile-same-id");
    let first_out = dir.join("first");
    let mut first = Command::new(bin("plant"))
        .arg("run")
        .arg(nominal())
        .arg("--out")
        .arg(&first_out)
        .arg("--run-id")
        .arg(&id)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("plant");
    // The first run holds its id once its telemetry exists.
    let start = Instant::now();
    while !first_out.join("telemetry.csv").exists() {
        assert!(
            first.try_wait().expect("wait").is_none(),
            "the first run ended"
        );
        assert!(start.elapsed() < HANG, "the first run never started");
        std::thread::sleep(Duration::from_millis(20));
    }
    let second_out = dir.join("second");
    let o = plant_run(&nominal(), &second_out, &id, &["--duration", "1"]);
    let err = stderr(&o);
    // End the first run before asserting, so a failure leaves nothing running.
    let _ = Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status();
    let status = first.wait().expect("first");
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&id)
            && err.contains(&format!("plant pid {}", first.id()))
            && err.contains(&first_out.display().to_string()),
        "names the run holding the id: {err}"
    );
    assert!(!second_out.exists(), "nothing of the second run created");
    assert_eq!(status.code(), Some(130), "the first run is unharmed");
}

#[test]
fn plot_refuses_a_time_that_is_not_a_number() {
    let dir = scratch("hostile-plot-nan");
    let out = dir.join("run");
    let o = plant_run(
        &nominal(),
        &out,
        &run_id("hostile-plot-nan"),
        &["--duration", "1"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = out.join("telemetry.csv");
    let text = std::fs::read_to_string(&csv).expect("telemetry");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // Line 8 (the 7th row): its time, the first column, made NaN.
    let (_, rest) = lines[7].split_once(',').expect("a row");
    lines[7] = format!("NaN,{rest}");
    std::fs::write(&csv, lines.join("\n") + "\n").expect("csv");
    let o = Command::new(bin("plant"))
        .arg("plot")
        .arg(&out)
        .output()
        .expect("plot");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("line 8") && err.contains("t_s = NaN"), "{err}");
    assert!(!out.join("fig3.png").exists(), "nothing drawn");
}

#[test]
fn a_huge_value_is_echoed_cut_and_once() {
    let dir = scratch("hostile-huge-value");
    let huge = "z".repeat(1 << 20);
    let scenario = dir.join("huge.toml");
    std::fs::write(&scenario, format!("base = \"{huge}\"\n")).expect("scenario");
    let o = output_within(Command::new(bin("plant")).arg("check").arg(&scenario), HANG);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{}", &err[..err.len().min(2000)]);
    assert!(err.len() < 2000, "{} bytes of message", err.len());
    assert!(
        err.contains("base = \"zzz") && err.contains("characters"),
        "{err}"
    );
}
