//! `plant check` (DESIGN §10, §2): it validates a scenario without running it and prints what
//! a GNC engineer wants before a run; the quantities it prints are checked here against values
//! computed independently from the nominal's numbers. Stiff or too-long-step combinations are
//! refused by `check` and by `run` alike (exit 2, the key named with its largest stable value),
//! and a fast engine lag (2 ms at a 10 ms step) flies the right thrust.

use std::path::Path;
use std::process::{Command, Output};

use system_tests::{
    bin, nominal_value, num, plant_run, run_id, scenario_with, scratch, summary, workspace_root,
};

/// Standard gravity, m/s^2 (Isp to exhaust velocity).
const G0_MPS2: f64 = 9.806_65;

fn plant_check(scenario: &Path) -> Output {
    Command::new(bin("plant"))
        .arg("check")
        .arg(scenario)
        .output()
        .expect("plant starts")
}

/// The number after `label ... = ` on the first line that contains `label`.
fn printed(text: &str, label: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.contains(label))
        .unwrap_or_else(|| panic!("no line with {label:?} in:\n{text}"));
    let from = line.find(label).unwrap_or(0) + label.len();
    let after = line[from..]
        .split_once(" = ")
        .map(|(_, v)| v)
        .unwrap_or_else(|| panic!("no value on {line:?}"));
    after
        .split_whitespace()
        .next()
        .and_then(|v| v.trim_end_matches(',').parse().ok())
        .unwrap_or_else(|| panic!("no number on {line:?}"))
}

/// `a` within `tol` of `b`, with a message.
fn close(what: &str, a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol,
        "{what}: printed {a}, expected {b} (within {tol})"
    );
}

#[test]
fn check_of_the_nominal_prints_its_masses_modes_step_and_boost() {
    let out = plant_check(&workspace_root().join("config/nominal.toml"));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = |s, k| nominal_value(s, k);
    let (m1, prop, m2) = (
        v("avum", "mass_kg"),
        v("avum", "propellant_kg"),
        v("debris", "mass_kg"),
    );
    let m1_dry = m1 - prop;
    let f = v("avum", "thrust_n");
    // Printed to 0.1 kg and 1e-4 in eps and rad/s: half a unit of the last digit.
    close("wet mass", printed(&text, "AVUM wet mass"), m1, 0.05);
    close("dry mass", printed(&text, "AVUM dry mass"), m1_dry, 0.05);
    close("debris mass", printed(&text, "debris mass"), m2, 0.05);
    let eps = m2 / (m1 + m2);
    let eps_dry = m2 / (m1_dry + m2);
    close(
        "eps",
        printed(&text, "eps = m2/(m1+m2) at ignition"),
        eps,
        5e-5,
    );
    close(
        "eps dry",
        printed(&text, "eps = m2/(m1+m2) at depletion"),
        eps_dry,
        5e-5,
    );
    // Eq. 6-7: w1^2 = F eps l1 / J1, w2^2 = F eps l2 / J2.
    let w1 = (f * eps * v("avum", "pivot_arm_m") / v("avum", "inertia_pitch_kg_m2")).sqrt();
    let w1_dry =
        (f * eps_dry * v("avum", "pivot_arm_dry_m") / v("avum", "inertia_pitch_dry_kg_m2")).sqrt();
    let j2 = v("debris", "inertia_pitch_kg_m2");
    let w2 = (f * eps * v("debris", "attach_arm_m") / j2).sqrt();
    let w2_dry = (f * eps_dry * v("debris", "attach_arm_m") / j2).sqrt();
    close("w1", printed(&text, "w1 at ignition"), w1, 5e-5);
    close("w1 dry", printed(&text, "w1 at depletion"), w1_dry, 5e-5);
    close("w2", printed(&text, "w2 at ignition"), w2, 5e-5);
    close("w2 dry", printed(&text, "w2 at depletion"), w2_dry, 5e-5);
    // The paper's §7.1 values, to its rounding.
    close("w1 (paper)", printed(&text, "w1 at ignition"), 1.0, 0.005);
    close("w2 (paper)", printed(&text, "w2 at ignition"), 0.6, 0.005);
    // Axial mode: k = EA / L on the reduced mass, the damping ratio the scenario gives.
    let k = v("tether", "axial_stiffness_n") / v("tether", "length_m");
    let m_r = m1 * m2 / (m1 + m2);
    let m_r_dry = m1_dry * m2 / (m1_dry + m2);
    close(
        "axial",
        printed(&text, "axial frequency at ignition"),
        (k / m_r).sqrt(),
        5e-5,
    );
    close(
        "axial dry",
        printed(&text, "axial frequency at depletion"),
        (k / m_r_dry).sqrt(),
        5e-5,
    );
    let zeta = v("tether", "axial_damping_ratio");
    let line = text
        .lines()
        .find(|l| l.contains("axial frequency at ignition"))
        .unwrap_or_default();
    assert!(line.contains(&format!("damping ratio {zeta:.4}")), "{line}");
    // The step against the fastest mode, the TVC actuator (underdamped: |lambda| = wn).
    let h = v("run", "integrator_max_step_s");
    let wn = v("tvc", "natural_freq_rad_s");
    let fastest = text
        .lines()
        .find(|l| l.contains("fastest mode"))
        .unwrap_or_default();
    assert!(
        fastest.contains("TVC actuator") && fastest.contains(&format!("{:.4}", h * wn)),
        "{fastest}"
    );
    close(
        "largest step",
        printed(&text, "largest stable step"),
        0.5 / wn,
        1e-8,
    );
    // Both lags are advanced exactly.
    for lag in ["engine build-up", "engine tail-off"] {
        let l = text.lines().find(|l| l.contains(lag)).unwrap_or_default();
        assert!(l.contains("exact"), "{l}");
    }
    // The rocket equation on AVUM + debris: capacity of the propellant, and the planned boost.
    let c = v("avum", "isp_s") * G0_MPS2;
    let capacity = c * ((m1 + m2) / (m1 + m2 - prop)).ln();
    let planned = v("fsw", "cutoff_delta_v_mps");
    close(
        "capacity",
        printed(&text, "delta-v capacity"),
        capacity,
        5e-4,
    );
    close("planned", printed(&text, "planned delta-v"), planned, 5e-4);
    let burn_kg = (m1 + m2) * (1.0 - (-planned / c).exp());
    let duration = burn_kg * c / f + v("avum", "engine_rise_time_s");
    close(
        "propellant",
        printed(&text, "propellant for the planned delta-v"),
        burn_kg,
        5e-3,
    );
    close(
        "duration",
        printed(&text, "expected boost duration"),
        duration,
        5e-3,
    );
    let ignition = v("fsw", "ignition_time_s");
    close(
        "ignition",
        printed(&text, "planned ignition"),
        ignition,
        5e-3,
    );
    close(
        "cut-off",
        printed(&text, "expected delta-v cut-off"),
        ignition + duration,
        5e-3,
    );
    // The IIP window as the scenario gives it.
    let window = text
        .lines()
        .find(|l| l.starts_with("IIP window"))
        .unwrap_or_default();
    let (lo, hi) = (v("fsw", "iip_lat_min_deg"), v("fsw", "iip_lat_max_deg"));
    assert!(window.contains(&format!("[{lo}, {hi}] deg")), "{window}");
    assert!(window.contains("descending"), "{window}");
    assert!(
        text.contains("guidance = baseline, ignition = time"),
        "{text}"
    );
}

/// A scenario `check` and `run` both refuse with exit 2 and a message containing `expected`.
fn refused_by_check_and_run(
    name: &str,
    replacements: &[(&str, &str)],
    expected: &[&str],
) -> String {
    let dir = scratch(name);
    let scenario = scenario_with(&dir, &format!("{name}.toml"), replacements);
    let out = plant_check(&scenario);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "check: {err}");
    let out_dir = dir.join("run");
    let run = plant_run(&scenario, &out_dir, &run_id(name), &[]);
    let run_err = String::from_utf8_lossy(&run.stderr).to_string();
    assert_eq!(run.status.code(), Some(2), "run: {run_err}");
    assert!(!out_dir.join("telemetry.csv").exists(), "no run may start");
    for text in [&err, &run_err] {
        assert!(
            text.contains(&format!("{name}.toml")),
            "the file is named: {text}"
        );
        for e in expected {
            assert!(text.contains(e), "expected {e:?} in: {text}");
        }
    }
    err
}

/// The number right after `marker` in `text`.
fn after(text: &str, marker: &str) -> f64 {
    text.split_once(marker)
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .and_then(|v| v.trim_end_matches([',', ';']).parse().ok())
        .unwrap_or_else(|| panic!("no number after {marker:?} in {text}"))
}

#[test]
fn the_issues_stiff_tether_is_refused_by_check_and_run_with_its_largest_stiffness() {
    // Issue 10: 10 m of EA 1e9 N, in range, diverged in flight and was reported as an iceoryx2
    // encode error (exit 3).
    let err = refused_by_check_and_run(
        "stiff-tether",
        &[
            ("length_m = 1000.0 ", "length_m = 10.0 "),
            ("axial_stiffness_n = 2.8e6 ", "axial_stiffness_n = 1e9 "),
        ],
        &[
            "tether.axial_stiffness_n = 1000000000",
            "tether.length_m = 10",
            "RK4 is unstable",
        ],
    );
    // Independently: the fastest axial mode is at depletion, on the reduced mass of the dry
    // AVUM and the debris; h omega = 0.5 gives the largest EA = (0.5 / h)^2 m_r L.
    let (m1, prop, m2) = (
        nominal_value("avum", "mass_kg"),
        nominal_value("avum", "propellant_kg"),
        nominal_value("debris", "mass_kg"),
    );
    let m_r = (m1 - prop) * m2 / (m1 - prop + m2);
    let h = nominal_value("run", "integrator_max_step_s");
    let omega = (1e9 / 10.0 / m_r).sqrt();
    close("h omega", after(&err, "h |lambda| ="), h * omega, 5e-4);
    let largest = after(&err, "largest tether.axial_stiffness_n for this step:");
    let expected = (0.5 / h).powi(2) * m_r * 10.0;
    // Printed to 5 significant digits.
    assert!(
        (largest - expected).abs() < 1e-4 * expected,
        "largest EA {largest}, expected {expected}"
    );
    let step = after(&err, "run.integrator_max_step_s <=");
    assert!((step - 0.5 / omega).abs() < 1e-4 * step, "{step}");
}

#[test]
fn a_too_long_step_is_refused_by_check_and_run_with_the_largest_step() {
    // A 40 rad/s actuator at the longest step the range allows (one minor cycle, 20 ms):
    // h wn = 0.8 over the 0.5 limit; 12.5 ms passes.
    let err = refused_by_check_and_run(
        "long-step",
        &[
            (
                "integrator_max_step_s = 0.01 ",
                "integrator_max_step_s = 0.02 ",
            ),
            ("natural_freq_rad_s = 25.0", "natural_freq_rad_s = 40.0"),
        ],
        &[
            "tvc.natural_freq_rad_s = 40",
            "run.integrator_max_step_s = 0.02",
            "run.integrator_max_step_s <=",
        ],
    );
    close(
        "largest step",
        after(&err, "run.integrator_max_step_s <="),
        0.5 / 40.0,
        1e-7,
    );
    close(
        "largest frequency",
        after(&err, "largest tvc.natural_freq_rad_s for this step:"),
        0.5 / 0.02,
        1e-3,
    );
}

#[test]
fn a_two_millisecond_engine_lag_passes_check_and_flies_the_right_thrust() {
    // Issue 10: a 2 ms build-up at the 10 ms step applied half the thrust while the log showed
    // none (15.6 instead of 31.3 m/s over 130 s). Advanced in closed form, it gives the same
    // delta-v cut-off as the 0.3 s lag, (0.3 - 0.002) s earlier: the build-up's own loss.
    let dir = scratch("fast-lag");
    let scenario = scenario_with(
        &dir,
        "fast-lag.toml",
        &[
            ("engine_rise_time_s = 0.3", "engine_rise_time_s = 0.002"),
            ("engine_tail_off_s = 0.3", "engine_tail_off_s = 0.002"),
        ],
    );
    let out = plant_check(&scenario);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let nominal = workspace_root().join("config/nominal.toml");
    let (a, b) = (dir.join("fast"), dir.join("nominal"));
    let (sa, ia, sb, ib) = (scenario.clone(), a.clone(), nominal.clone(), b.clone());
    let fast = std::thread::spawn(move || plant_run(&sa, &ia, &run_id("fast-lag-a"), &[]));
    let slow = plant_run(&sb, &ib, &run_id("fast-lag-b"), &[]);
    let fast = fast.join().expect("fast run");
    for o in [&fast, &slow] {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (fa, sl) = (summary(&a), summary(&b));
    let planned = nominal_value("fsw", "cutoff_delta_v_mps");
    for s in [&fa, &sl] {
        assert_eq!(s["outcome"], "cut_off_and_tether_cut", "{s}");
        // The delta-v cut-off within one minor cycle's increment (0.24 m/s^2 x 20 ms).
        assert!((num(s, "delta_v_mps") - planned).abs() < 0.05, "{s}");
    }
    // Same delta-v, less lag: the cut-off comes 0.298 s earlier and burns the same propellant
    // (the rocket equation: same delta-v, same mass ratio), to the 20 ms cycle the cut-off is
    // commanded on (0.0155 kg of flow) and to what the harsher take-up of the slack at
    // ignition leaves of AVUM's velocity relative to the centre of mass in the undamped
    // debris pendulum (observed about 0.5 mm/s, 2 ms of thrust): 0.03 s and 0.025 kg.
    // Observed: 0.32 s earlier, 0.017 kg less.
    let earlier_s = num(&sl, "cutoff_time_s") - num(&fa, "cutoff_time_s");
    assert!(
        (earlier_s - 0.298).abs() <= 0.03,
        "cut-off {earlier_s} s earlier"
    );
    let dm = num(&sl, "propellant_used_kg") - num(&fa, "propellant_used_kg");
    assert!(dm.abs() < 0.025, "propellant differs by {dm} kg");
}
