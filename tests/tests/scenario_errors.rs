//! A bad scenario gives its own clear error, naming the file, the line and the key as written,
//! and no run (DESIGN §10): the bench runs the flight program's own check of the table first.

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

/// Line (1-based) of the nominal's line that starts with `start`.
fn line_of(start: &str) -> usize {
    system_tests::nominal_text()
        .lines()
        .position(|l| l.starts_with(start))
        .map(|i| i + 1)
        .expect(start)
}

#[test]
fn unknown_key_is_named_with_its_line() {
    refused(
        "wrong-key",
        &[("thrust_n = 2400.0", "thrust_newton = 2400.0")],
        &[
            &format!("wrong-key.toml:{}:", line_of("thrust_n")),
            "unknown key `avum.thrust_newton`",
            "thrust_n",
        ],
        2,
    );
}

#[test]
fn removed_racs_tensioning_is_refused_not_ignored() {
    refused(
        "racs-tensioning",
        &[(
            "ignition_timeout_s = 2.0",
            "ignition_timeout_s = 2.0\ntensioning = \"racs\"",
        )],
        &["unknown key `fsw.tensioning`"],
        2,
    );
}

#[test]
fn wrong_type_is_named() {
    refused(
        "wrong-type",
        &[("isp_s = 315.0", "isp_s = \"high\"")],
        &[
            &format!("wrong-type.toml:{}:", line_of("isp_s")),
            "avum.isp_s = \"high\": expected a number",
        ],
        2,
    );
}

#[test]
fn out_of_range_value_names_key_line_and_range() {
    refused(
        "out-of-range",
        &[("mass_kg = 8000.0", "mass_kg = -5.0")],
        &[
            &format!("out-of-range.toml:{}:", line_of("mass_kg = 8000.0")),
            "debris.mass_kg = -5: out of range, allowed [1, 100000] kg",
        ],
        2,
    );
}

#[test]
fn a_zero_tether_is_refused_on_its_own_key() {
    refused(
        "zero-tether",
        &[("length_m = 1000.0", "length_m = 0.0")],
        &["tether.length_m = 0: out of range, allowed [10, 100000] m"],
        2,
    );
}

#[test]
fn a_table_the_flight_program_would_refuse_is_refused_before_anything_starts() {
    // A 40 ms guidance cycle: today's flight program refuses it at arming; the bench runs the
    // same check first, names the key as written and starts nothing.
    refused(
        "divider",
        &[("guidance_divider = 64", "guidance_divider = 2")],
        &[
            &format!("divider.toml:{}:", line_of("guidance_divider")),
            "fsw.guidance_divider = 2: out of range, allowed [5, 500] cycles",
        ],
        2,
    );
    // A gain on the unmeasured debris attitude (alpha).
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
        &["fsw.tvc_gain_paper = 0.5: out of range, allowed [0, 0]"],
        2,
    );
    // A degree key is reported in degrees.
    refused(
        "window",
        &[("iip_lat_max_deg = -40.0", "iip_lat_max_deg = -60.0")],
        &["fsw.iip_lat_max_deg = -60: out of range, allowed [-55"],
        2,
    );
}
