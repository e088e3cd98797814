//! Reproduction tests of the paper's §7.1 and end-to-end checks of the analysis.

use super::params::{LqrWeights, PlanarModelParams, paper_baseline_gain};
use super::report::{AnalysisReport, analyze, format_report};

fn nominal_report() -> AnalysisReport {
    match analyze(
        &PlanarModelParams::nominal(),
        &LqrWeights::paper(),
        paper_baseline_gain(),
    ) {
        Ok(r) => r,
        Err(e) => panic!("nominal analysis failed: {e}"),
    }
}

#[test]
fn report_table_lists_every_set() {
    let r = nominal_report();
    let text = format_report(&r);
    println!("{text}");
    for needle in [
        "open loop",
        "baseline",
        "LQR",
        "launcher",
        "debris",
        "slow trajectory",
        "rigid",
        "residual",
    ] {
        assert!(text.contains(needle), "missing {needle}");
    }
}

#[test]
fn plots_are_written() {
    let r = nominal_report();
    let dir = std::env::temp_dir().join("analysis-plots-test");
    let files = super::plot::write_plots(&r, &dir);
    let Ok(files) = files else {
        panic!("{files:?}");
    };
    assert_eq!(files.len(), 4);
    for f in &files {
        let len = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
        assert!(len > 1000, "{} is {len} bytes", f.display());
    }
}

use super::poles::ModeKind;

/// Relative error metric of the §7.1 comparison: `|s_ours - s_paper| / |s_paper|` (the complex
/// distance relative to the paper's magnitude: it bounds the real-part and the imaginary-part
/// errors, each relative to `|s|`).
const POLE_TOLERANCE: f64 = 0.03;

#[test]
fn every_paper_pole_within_3_percent() {
    let r = nominal_report();
    assert_eq!(r.paper_comparison.len(), 10);
    for c in &r.paper_comparison {
        assert!(
            c.error_percent < 100.0 * POLE_TOLERANCE,
            "{} {}: paper {:?} ours {:?} error {:.2} %",
            c.case,
            c.mode,
            c.paper,
            c.ours,
            c.error_percent
        );
        // Zero-real-part poles (open loop; debris "unchanged"): the real part is essentially zero.
        if c.paper[0] == 0.0 {
            assert!(
                c.ours[0].abs() < 1e-5,
                "{} {}: re = {}",
                c.case,
                c.mode,
                c.ours[0]
            );
        }
        // Same sign of the real part (the baseline's slow mode is unstable, the others stable).
        assert!(c.paper[0] == 0.0 || c.paper[0].signum() == c.ours[0].signum());
    }
}

fn count(poles: &[super::poles::LabelledPole], mode: ModeKind) -> usize {
    poles.iter().filter(|p| p.mode == mode).count()
}

#[test]
fn mode_labels_and_counts() {
    let r = nominal_report();
    let ol = &r.modes.open_loop;
    assert_eq!(
        (
            count(ol, ModeKind::Rigid),
            count(ol, ModeKind::Launcher),
            count(ol, ModeKind::Debris)
        ),
        (4, 2, 2)
    );
    for set in [&r.modes.baseline, &r.modes.lqr] {
        assert_eq!(count(set, ModeKind::Launcher), 2);
        assert_eq!(count(set, ModeKind::Debris), 2);
        assert_eq!(count(set, ModeKind::SlowTrajectory), 4);
    }
    // LQR: two slow oscillatory pairs, each with a period 2 pi / |Im s|.
    let lqr_slow: Vec<f64> = r
        .modes
        .lqr
        .iter()
        .filter(|p| p.mode == ModeKind::SlowTrajectory && p.im > 0.0)
        .filter_map(|p| p.period_s)
        .collect();
    assert_eq!(lqr_slow.len(), 2);
}

#[test]
fn riccati_nominal_residual_and_stability() {
    let r = nominal_report();
    assert!(r.riccati_residual < 1e-9, "residual {}", r.riccati_residual);
    assert!(r.riccati.lqr_spectral_abscissa < 0.0);
    // nalgebra's Schur eigenvalues, after balancing, are accurate to rounding (backward error).
    assert!(
        r.riccati.max_pole_backward_error < 1e-13,
        "{}",
        r.riccati.max_pole_backward_error
    );
    // The debris mode: barely moved (paper-parameters "numerical trap"), Re about -1.4e-6.
    let debris_re = r
        .modes
        .lqr
        .iter()
        .find(|p| p.mode == ModeKind::Debris)
        .map_or(0.0, |p| p.re);
    assert!(
        debris_re < 0.0 && debris_re > -1e-5,
        "debris re {debris_re}"
    );
    let h = r.riccati.hamiltonian_min_abs_real;
    assert!(h > 1e-6 && h < 2e-6, "Hamiltonian min |Re| {h}");
    // The gain is finite and its x entry is sqrt(q_x / r) = 1e-4 (integrator-like drift channel).
    assert!((r.lqr_gain[0] - 1e-4).abs() < 1e-9, "{:?}", r.lqr_gain);
}

#[test]
fn margins_sanity() {
    let r = nominal_report();
    let lqr = &r.margins.lqr;
    assert!(lqr.closed_loop_stable);
    // Single-input LQR guarantees: phase margin >= 60 deg, gain reduction to 1/2 (-6.02 dB).
    let pm = lqr.phase_margin_deg.unwrap_or(0.0);
    assert!(pm >= 60.0, "PM {pm}");
    for c in &lqr.gain_crossings {
        assert!(c.phase_margin_deg.abs() >= 60.0 - 1e-6, "{c:?}");
    }
    let range = lqr.stable_gain_range_db.unwrap_or([0.0, 0.0]);
    assert!(range[0] <= -6.02 && range[1] >= 59.9, "{range:?}");
    // The low-frequency gain reduction margin (drift control, §7.1) agrees with the eigenvalues.
    let red = lqr.gain_reduction_margin_db.unwrap_or(0.0);
    assert!((red + range[0]).abs() < 1e-3, "{red} vs {range:?}");
    assert!(lqr.gain_reduction_margin_freq_rad_s.unwrap_or(1.0) < 0.05);
    // The baseline is (slightly) unstable in closed loop, as in §7.1.
    assert!(!r.margins.baseline.closed_loop_stable);
    assert!(r.margins.baseline.stable_gain_range_db.is_none());
}

#[test]
fn json_has_issue_fields() {
    let r = nominal_report();
    let v = serde_json::to_value(&r).unwrap_or_default();
    for key in [
        "open_loop",
        "baseline",
        "lqr",
        "lqr_gain",
        "riccati_residual",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["open_loop"].as_array().map(Vec::len), Some(8));
    assert_eq!(v["lqr"][0].as_array().map(Vec::len), Some(2));
    assert_eq!(v["lqr_gain"].as_array().map(Vec::len), Some(8));
    assert!(v["riccati_residual"].as_f64().is_some_and(|x| x < 1e-9));
}

#[test]
fn mass_schedule_start_mid_end() {
    let r = nominal_report();
    assert_eq!(r.mass_schedule.len(), 3);
    let masses: Vec<f64> = r
        .mass_schedule
        .iter()
        .map(|m| m.redesign.launcher_mass_kg)
        .collect();
    assert!((masses[0] - 2000.0).abs() < 1e-9 && (masses[2] - 1050.0).abs() < 1e-9);
    let mut w1_prev = 0.0;
    for m in &r.mass_schedule {
        assert!(m.redesign.riccati_residual < 1e-9);
        assert!(m.redesign.poles.iter().all(|p| p.re < 0.0));
        assert!(m.nominal_lqr_gain.margins.closed_loop_stable);
        // Lighter launcher: eps and w1 grow (Eq. 5-6 with J1 proportional to m1).
        assert!(m.redesign.launcher_frequency_rad_s > w1_prev);
        w1_prev = m.redesign.launcher_frequency_rad_s;
    }
    // design_at_mass agrees with the schedule's redesign.
    let d = super::schedule::design_at_mass(
        &PlanarModelParams::nominal(),
        &LqrWeights::paper(),
        1050.0,
    );
    let Ok(d) = d else { panic!("{d:?}") };
    assert_eq!(d.gain, r.mass_schedule[2].redesign.gain);
}

#[test]
fn bad_inputs_are_errors_naming_the_field() {
    let nominal = PlanarModelParams::nominal();
    let cases = [
        (
            PlanarModelParams {
                launcher_mass_kg: 0.0,
                ..nominal
            },
            "launcher_mass_kg",
        ),
        (
            PlanarModelParams {
                thrust_n: f64::NAN,
                ..nominal
            },
            "thrust_n",
        ),
        (
            PlanarModelParams {
                debris_inertia_kg_m2: -5.0,
                ..nominal
            },
            "debris_inertia_kg_m2",
        ),
        (
            PlanarModelParams {
                tether_length_m: f64::INFINITY,
                ..nominal
            },
            "tether_length_m",
        ),
    ];
    for (p, field) in cases {
        let e = analyze(&p, &LqrWeights::paper(), paper_baseline_gain()).err();
        let msg = e.map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains(field), "{field}: {msg}");
    }
    let w = LqrWeights {
        r: 0.0,
        ..LqrWeights::paper()
    };
    let msg = analyze(&nominal, &w, paper_baseline_gain())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(msg.contains('r'), "{msg}");
    let mut g = paper_baseline_gain();
    g[3] = f64::NAN;
    assert!(analyze(&nominal, &LqrWeights::paper(), g).is_err());
    let m = super::schedule::design_at_mass(&nominal, &LqrWeights::paper(), -1.0);
    assert!(m.is_err());
}

#[test]
fn baseline_gain_convention() {
    // delta = Kp psi + Kd psi' - Kz x - Kzd x' = -K z
    let k = super::params::baseline_gain(1.76, 1.425, 0.004, 0.064);
    let z = [10.0, 0.02, 0.001, 0.003, 0.5, 0.01, 0.0, 0.0];
    let delta: f64 = -k.iter().zip(z.iter()).map(|(a, b)| a * b).sum::<f64>();
    let expect = 1.76 * 0.02 + 1.425 * 0.01 - 0.004 * 10.0 - 0.064 * 0.5;
    assert!((delta - expect).abs() < 1e-15);
}

#[test]
fn common_weight_scale_gives_the_same_controller() {
    let p = PlanarModelParams::nominal();
    let w = LqrWeights::paper();
    let scaled = LqrWeights {
        q_diag: w.q_diag.map(|q| q * 1e-4),
        r: w.r * 1e-4,
    };
    let (Ok(a), Ok(b)) = (
        super::schedule::design_lqr(&p, &w),
        super::schedule::design_lqr(&p, &scaled),
    ) else {
        panic!("LQR design failed");
    };
    for (x, y) in a.gain.iter().zip(b.gain.iter()) {
        assert!((x - y).abs() <= 1e-8 * x.abs().max(1e-6), "{x} vs {y}");
    }
}
