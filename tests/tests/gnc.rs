//! The paper's GNC against the baseline, both flown as two processes on the nominal scenario
//! (DESIGN §6, paper §5): Fig. 3 behaviour, the unstable slow pole of the baseline (§7.1), IIP cut-off and
//! both impacts in the ocean window.

use interfaces::telemetry::event::CUTOFF_IIP;
use system_tests::{num, plant_run, run_id, scratch, summary, telemetry, workspace_root};

struct Flown {
    summary: serde_json::Value,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Flown {
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
    /// Largest |value| of a column over the boost rows with t in [from, to).
    fn max_abs(&self, name: &str, from: f64, to: f64) -> f64 {
        let (c, t, mode) = (self.col(name), self.col("t_s"), self.col("mode"));
        self.rows
            .iter()
            .filter(|r| r[mode] == "boost")
            .filter(|r| (from..to).contains(&r[t].parse::<f64>().unwrap_or(f64::NAN)))
            .map(|r| r[c].parse::<f64>().unwrap_or(f64::NAN).abs())
            .fold(0.0, f64::max)
    }
}

fn fly(guidance: &str) -> Flown {
    let dir = scratch(&format!("gnc-{guidance}"));
    let scenario = workspace_root().join("config/nominal.toml");
    let out = plant_run(
        &scenario,
        &dir,
        &run_id(&format!("gnc-{guidance}")),
        &["--guidance", guidance],
    );
    assert!(
        out.status.success(),
        "{guidance}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = telemetry(&dir);
    Flown {
        summary: summary(&dir),
        header,
        rows,
    }
}

/// The worst IIP error of the nominal table's check set in the domain's margin beyond its
/// design box, km, as its header declares (`plant iip-table`).
fn margin_check_km() -> f64 {
    let path = workspace_root().join("config/nominal-iip.toml");
    let text = std::fs::read_to_string(&path).expect("the nominal IIP table");
    text.lines()
        .find(|l| l.starts_with('#') && l.contains("in the margin"))
        .and_then(|l| l.trim_end().strip_suffix(" km."))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{}: no margin check in its header", path.display()))
}

#[test]
fn paper_law_aligns_the_tether_and_cuts_off_on_the_iip_where_the_baseline_drifts() {
    let baseline = std::thread::spawn(|| fly("baseline"));
    let paper = fly("paper");
    let baseline = baseline.join().expect("baseline run");

    for f in [&paper, &baseline] {
        let s = &f.summary;
        assert_eq!(s["outcome"], "cut_off_and_tether_cut", "{s}");
        // Both bodies land in the admissible latitude window (South Pacific, §5.4).
        assert_eq!(s["impact_in_window"], true, "{s}");
        assert_eq!(s["impact"]["avum"]["in_window"], true, "{s}");
        assert_eq!(s["impact"]["debris"]["in_window"], true, "{s}");
        // The IIPs the flight program computed at cut-off (§5.4) predict both impacts, found
        // by the bench's own re-entry propagation, within 1 km inside the correction's design
        // box (issue 13; measured 0.17-0.29 km). The baseline's tether swings (theta - psi
        // about 1 deg late in the boost): the debris' velocity is off the aligned stack's the
        // box was designed on by metres per second, into the domain's margin, where the table
        // declares its own check (measured 1.9 km).
        let swinging = std::ptr::eq(f, &baseline);
        for (key, body, bound_km) in [
            ("iip_error_at_cutoff_km", "AVUM", 1.0),
            (
                "iip_debris_error_at_cutoff_km",
                "debris",
                if swinging { margin_check_km() } else { 1.0 },
            ),
        ] {
            let e = s["gnc"][key].as_f64().expect("IIP error");
            assert!(
                e < bound_km,
                "{body} IIP at cut-off {e} km from its impact (bound {bound_km} km)"
            );
        }
        // The 120 km crossing beside each impact.
        for b in ["avum", "debris"] {
            let e = &s["impact"][b]["entry_120km"];
            let fpa = e["flight_path_angle_deg"].as_f64().expect("fpa");
            assert!((-5.0..-2.0).contains(&fpa), "{b}: {e}");
            assert!(e["speed_mps"].as_f64().expect("speed") > 7000.0, "{b}: {e}");
            assert!(
                e["time_s"].as_f64() < s["impact"][b]["time_s"].as_f64(),
                "{b}: {e}"
            );
        }
    }

    // Paper: cut-off on the IIP, not on delta-v.
    let (ev, mode) = (paper.col("events"), paper.col("mode"));
    let iip_cutoffs = paper
        .rows
        .iter()
        .filter(|r| r[ev].parse::<u32>().unwrap_or(0) & CUTOFF_IIP != 0)
        .count();
    assert_eq!(iip_cutoffs, 1, "one IIP cut-off event");
    assert!(
        baseline
            .rows
            .iter()
            .all(|r| r[ev].parse::<u32>().unwrap_or(0) & CUTOFF_IIP == 0)
    );
    assert!(paper.rows.iter().any(|r| r[mode] == "coast"));

    // Fig. 3: theta - psi converges toward 0 in the paper's law, while alpha keeps oscillating.
    let s = &paper.summary;
    let ignition = num(s, "ignition_time_s");
    let cutoff = num(s, "cutoff_time_s");
    let late = &s["gnc"]["late_theta_minus_psi_deg"];
    let late_paper = late[0].as_f64().expect("in-plane");
    assert!(
        late_paper < 0.05,
        "paper |theta - psi| over the last 100 s: {late}"
    );
    let late_baseline = baseline.summary["gnc"]["late_theta_minus_psi_deg"][0]
        .as_f64()
        .expect("in-plane");
    assert!(
        late_baseline > 5.0 * late_paper,
        "baseline {late_baseline} vs paper {late_paper}"
    );
    let alpha_late = paper
        .max_abs("debris_alpha_y_rad", cutoff - 100.0, cutoff)
        .to_degrees();
    assert!(
        alpha_late > 0.5,
        "the debris keeps oscillating (alpha {alpha_late} deg): uncontrollable, §5.2"
    );

    // §7.1: the baseline's slow pole is unstable: its drift oscillation (period ~380 s) grows
    // from one period to the next; the paper's decays.
    let window = |f: &Flown, k: f64| {
        f.max_abs(
            "drift_y_m",
            ignition + 100.0 + 380.0 * k,
            ignition + 100.0 + 380.0 * (k + 1.0),
        )
    };
    let (b1, b2) = (window(&baseline, 0.0), window(&baseline, 1.0));
    assert!(
        b2 > 1.1 * b1,
        "baseline drift should grow: {b1} m then {b2} m"
    );
    let (p1, p2) = (window(&paper, 0.0), window(&paper, 1.0));
    assert!(p2 < p1, "paper drift should decay: {p1} m then {p2} m");
    let max_drift = |f: &Flown| {
        f.summary["gnc"]["max_drift_m"][0]
            .as_f64()
            .expect("in-plane drift")
    };
    assert!(max_drift(&paper) < max_drift(&baseline));
}
