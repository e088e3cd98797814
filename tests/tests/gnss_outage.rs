//! GNSS outage through the cut-off (DESIGN §6, fault handling), flown as two processes with the
//! realistic sensors: the AVUM GNSS is lost from 870 s to 1200 s, so the navigation flies the
//! last 286 s of the boost (the cut-off near 1156 s) and the IIP cut-off on the IRS alone. With the accelerometer bias
//! estimated before the outage (the 9-state filter) the IIP at cut-off stays inside its 10 km
//! budget; the same filter with the bias states switched off (the former 6-state tuning,
//! `nav_dv_sigma_mps` inflated to absorb the bias) lets the unestimated 50 micro-g bias
//! integrate over the outage and misses it.

use std::path::Path;

use interfaces::telemetry::event::CUTOFF;
use interfaces::telemetry::health::IRS_ONLY;
use system_tests::{num, plant_run, run_id, scratch, summary, telemetry, workspace_root};

fn scenario(dir: &Path, name: &str, bias_states: bool) -> std::path::PathBuf {
    // An overlay of the realistic-sensor scenario (itself an overlay of the nominal).
    let base = workspace_root().join("config/nominal-sensors.toml");
    let mut text = format!(
        "base = {:?}\n[[faults]]\nkind = \"gnss_outage\"\nat_s = 870.0\nduration_s = 330.0\n",
        base.display().to_string()
    );
    if !bias_states {
        // Before `[[faults]]`: keys after that header would belong to the fault.
        text.insert_str(
            text.find("[[faults]]").expect("faults"),
            "[fsw]\nnav_dv_sigma_mps = 2.0e-4\nnav_accel_bias_sigma_mps2 = 0.0\n\
             nav_accel_bias_walk_mps2_per_sqrt_s = 0.0\n",
        );
    }
    let path = dir.join(name);
    std::fs::write(&path, text).expect("scenario written");
    path
}

/// The IIP error at cut-off, km, after checking the cut-off was flown on the IRS alone and
/// both bodies landed in the window.
fn fly(dir: &Path, name: &str, bias_states: bool) -> f64 {
    let path = scenario(dir, &format!("{name}.toml"), bias_states);
    let out_dir = dir.join(name);
    let out = plant_run(
        &path,
        &out_dir,
        &run_id(&format!("outage-{name}")),
        &["--guidance", "paper"],
    );
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary(&out_dir);
    assert_eq!(s["outcome"], "cut_off_and_tether_cut", "{s}");
    assert_eq!(s["impact_in_window"], true, "{name}: {s}");
    let (header, rows) = telemetry(&out_dir);
    let col = |n: &str| header.iter().position(|h| h == n).expect("column");
    let (ev, health) = (col("events"), col("health"));
    let cut = rows
        .iter()
        .find(|r| r[ev].parse::<u32>().unwrap_or(0) & CUTOFF != 0)
        .expect("a cut-off");
    assert_ne!(
        cut[health].parse::<u32>().unwrap_or(0) & IRS_ONLY,
        0,
        "{name}: the cut-off is flown on the IRS alone"
    );
    num(&s["gnc"], "iip_error_at_cutoff_km")
}

#[test]
fn estimated_accelerometer_bias_keeps_the_iip_in_budget_through_a_gnss_outage() {
    let dir = scratch("gnss-outage");
    let d = dir.clone();
    let without = std::thread::spawn(move || fly(&d, "six-state", false));
    let with = fly(&dir, "bias-states", true);
    let without = without.join().expect("six-state run");
    assert!(with < 10.0, "bias estimated: IIP {with} km at cut-off");
    assert!(
        without > with + 2.0,
        "bias not estimated: IIP {without} km against {with} km"
    );
}
