//! A bad scenario gives its own clear error, naming the file and the key, and no run (DESIGN §1: refused with a reason);
//! a table the flight program refuses is reported with the field (point 3).

use system_tests::{plant_run, run_id, scenario_with, scratch};

fn refused(name: &str, replacements: &[(&str, &str)], expected: &[&str], code: i32) {
    let dir = scratch(name);
    let scenario = scenario_with(&dir, &format!("{name}.toml"), replacements);
    let out_dir = dir.join("run");
    let out = plant_run(&scenario, &out_dir, &run_id(name), &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert!(
        err.contains(&format!("{name}.toml")),
        "the file is named: {err}"
    );
    for e in expected {
        assert!(err.contains(e), "expected {e:?} in: {err}");
    }
    if code == 2 {
        assert!(!out_dir.join("telemetry.csv").exists(), "no run may start");
    }
}

#[test]
fn unknown_key_is_named() {
    refused(
        "wrong-key",
        &[("thrust_n = 2400.0", "thrust_newton = 2400.0")],
        &["unknown field `thrust_newton`", "thrust_n"],
        2,
    );
}

#[test]
fn wrong_type_is_named() {
    refused(
        "wrong-type",
        &[("isp_s = 315.0", "isp_s = \"high\"")],
        &["invalid type", "isp_s", "line"],
        2,
    );
}

#[test]
fn out_of_range_value_names_key_and_range() {
    refused(
        "out-of-range",
        &[("mass_kg = 8000.0", "mass_kg = -5.0")],
        &["debris.mass_kg = -5", "allowed [1, 1000000] kg"],
        2,
    );
}

#[test]
fn table_refused_by_the_flight_program_names_the_field() {
    // The fsw refuses gains on the unmeasured debris attitude (alpha): its own check, after upload.
    let nominal = system_tests::nominal_text();
    let line = nominal
        .lines()
        .find(|l| l.starts_with("tvc_gain_paper"))
        .expect("gain line")
        .to_string();
    let bad = "tvc_gain_paper = [0.0, -1.76, 0.0, 0.5, 0.0, -1.425, 0.0, 0.0]";
    refused(
        "refused-table",
        &[(&line, bad)],
        &["refused the parameter table", "tvc_gain_paper"],
        4,
    );
}
