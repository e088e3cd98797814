//! Helpers for the system tests, which launch the bench and the flight program as two processes.
//!
//! The binaries are found next to the test executable's profile directory (`target/<profile>/`):
//! build them first with `cargo build --release --workspace --bins` (the README's test command
//! does). Each test gets its own run id, so parallel tests never share iceoryx2 services.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Path of a workspace binary built in the same profile as this test.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>/<name>
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target profile directory");
    let path = profile_dir.join(name);
    assert!(
        path.is_file(),
        "{} not found: build the binaries first (cargo build --release --workspace --bins)",
        path.display()
    );
    path
}

/// A fresh scratch directory for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = workspace_root()
        .join("target")
        .join("systest")
        .join(format!("{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// A run id unique to this test process and `test`.
pub fn run_id(test: &str) -> String {
    format!("t{}-{test}", std::process::id())
}

/// The nominal scenario's text.
pub fn nominal_text() -> String {
    std::fs::read_to_string(workspace_root().join("config/nominal.toml"))
        .expect("config/nominal.toml")
}

/// Writes the nominal scenario with each `(from, to)` text replacement applied into `dir`.
pub fn scenario_with(dir: &Path, name: &str, replacements: &[(&str, &str)]) -> PathBuf {
    let mut text = nominal_text();
    for (from, to) in replacements {
        assert!(text.contains(from), "nominal.toml has no {from:?}");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).expect("scenario written");
    // The IIP correction table is referenced relative to the scenario: bring it along.
    let table = workspace_root().join("config/nominal-iip.toml");
    std::fs::copy(&table, dir.join("nominal-iip.toml")).expect("IIP table copied");
    path
}

/// `plant run SCENARIO --out DIR --run-id ID ARGS...`.
pub fn plant_run(scenario: &Path, out: &Path, id: &str, args: &[&str]) -> Output {
    Command::new(bin("plant"))
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("--run-id")
        .arg(id)
        .args(args)
        .output()
        .expect("plant starts")
}

/// The run's `summary.json`.
pub fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json parses")
}

/// Field `key` of a summary as a number.
pub fn num(summary: &serde_json::Value, key: &str) -> f64 {
    summary[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary has no number {key}: {summary}"))
}

/// The rows of a run's `telemetry.csv`: the header, then each row's fields.
pub fn telemetry(out: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(out.join("telemetry.csv")).expect("telemetry.csv");
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// A number from the nominal scenario, e.g. `nominal_value("fsw", "cutoff_delta_v_mps")`.
pub fn nominal_value(section: &str, key: &str) -> f64 {
    let doc: toml::Table = nominal_text().parse().expect("nominal.toml parses");
    doc[section][key]
        .as_float()
        .unwrap_or_else(|| panic!("nominal.toml has no number {section}.{key}"))
}
