//! `plant diff RUN_A RUN_B` (regression checks against a stored run): two lockstep runs of the same scenario and seed
//! are equal (exit 0); baseline against the paper's guidance differs (exit 1) from a named row
//! and column; input that cannot be compared exits 2 with the reason.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use system_tests::{bin, plant_run, run_id, scratch, workspace_root};

/// 60 s of sim: through the ignition (10 s) into the boost, where the guidance laws differ.
fn run(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec!["--duration", "60"];
    args.extend_from_slice(extra);
    let o = plant_run(
        &workspace_root().join("config/nominal.toml"),
        &out,
        &run_id(name),
        &args,
    );
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn diff(a: &Path, b: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let o: Output = Command::new(bin("plant"))
        .arg("diff")
        .arg(a)
        .arg(b)
        .args(extra)
        .output()
        .expect("plant runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn two_runs_of_the_same_scenario_and_seed_are_equal() {
    let dir = scratch("diff-same");
    let (a, b) = (run(&dir, "diff-same-a", &[]), run(&dir, "diff-same-b", &[]));
    let (code, out, err) = diff(&a, &b, &[]);
    assert_eq!(code, Some(0), "stdout: {out}\nstderr: {err}");
    assert!(out.contains("summary.json: equal"), "{out}");
    assert!(out.contains("telemetry.csv: equal (3000 rows"), "{out}");
    // What differs between the two is listed as ignored.
    for f in [
        "wall_time_s",
        "sim_to_wall_ratio",
        "fsw_pid",
        "plant_pid",
        "run_id",
        "timing",
        "cost",
    ] {
        assert!(out.contains(f), "{f} listed as ignored: {out}");
    }
    // ...and compared on request.
    let (code, out, _) = diff(&a, &b, &["--compare-all"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("run_id: A "), "{out}");
}

#[test]
fn baseline_against_paper_names_the_first_diverging_row_and_column() {
    let dir = scratch("diff-guidance");
    let a = run(&dir, "diff-baseline", &[]);
    let b = run(&dir, "diff-paper", &["--guidance", "paper"]);
    let (code, out, err) = diff(&a, &b, &[]);
    assert_eq!(code, Some(1), "stdout: {out}\nstderr: {err}");
    assert!(
        out.contains("guidance: A \"baseline\" | B \"paper\""),
        "{out}"
    );
    let first = out
        .lines()
        .find(|l| l.starts_with("telemetry.csv: first diverging row: row "))
        .unwrap_or_else(|| panic!("first diverging row named: {out}"));
    // The TVC law is the first to differ, after the ignition (10 s).
    assert!(first.contains("tvc_cmd_y_rad (A "), "{first}");
    let t: f64 = first
        .split("t_s = ")
        .nth(1)
        .and_then(|r| r.split(':').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("time of the first diverging row: {first}"));
    assert!((10.0..60.0).contains(&t), "diverges in the boost: {t}");
    // Largest difference per column.
    assert!(out.contains("  tvc_cmd_y_rad: "), "{out}");

    // A tolerance wider than every telemetry difference leaves only the guidance name.
    let (code, out, _) = diff(&a, &b, &["--tol", "1", "--rel-tol", "0.5"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("telemetry.csv: equal"), "{out}");
    let (code, out, _) = diff(
        &a,
        &b,
        &["--tol", "1", "--rel-tol", "0.5", "--ignore", "guidance"],
    );
    assert_eq!(code, Some(0), "{out}");
}

#[test]
fn input_that_cannot_be_compared_exits_2_with_the_reason() {
    let dir = scratch("diff-bad");
    let a = run(&dir, "diff-bad-a", &[]);

    let (code, _, err) = diff(&a, &dir.join("absent"), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("absent") && err.contains("not a directory"),
        "{err}"
    );

    // No summary.
    let b = dir.join("no-summary");
    std::fs::create_dir_all(&b).expect("dir");
    std::fs::copy(a.join("telemetry.csv"), b.join("telemetry.csv")).expect("copy");
    let (code, _, err) = diff(&a, &b, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("summary.json"), "{err}");

    // A column renamed: the headers differ, and how.
    let c = dir.join("renamed");
    std::fs::create_dir_all(&c).expect("dir");
    std::fs::copy(a.join("summary.json"), c.join("summary.json")).expect("copy");
    let text = std::fs::read_to_string(a.join("telemetry.csv")).expect("telemetry");
    std::fs::write(
        c.join("telemetry.csv"),
        text.replacen("thrust_n", "thrust_kn", 1),
    )
    .expect("write");
    let (code, _, err) = diff(&a, &c, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("headers differ")
            && err.contains("only in A: thrust_n")
            && err.contains("only in B: thrust_kn"),
        "{err}"
    );

    // A truncated telemetry file is not compared.
    let d = dir.join("truncated");
    std::fs::create_dir_all(&d).expect("dir");
    std::fs::copy(a.join("summary.json"), d.join("summary.json")).expect("copy");
    std::fs::write(d.join("telemetry.csv"), &text[..text.len() / 2]).expect("write");
    let (code, _, err) = diff(&a, &d, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("telemetry.csv: line "), "{err}");
}
