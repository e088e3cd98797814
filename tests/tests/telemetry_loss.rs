//! Events that survive lost telemetry frames (issue 20, item 2): the nominal with a GNSS
//! outage, flown twice in lockstep, once with every telemetry frame lost (`bus_telemetry_drop`)
//! around the ignition command, the GNSS loss's detection and the cut-off and tether cut.
//! Telemetry loss is on the bench's side only, so the flight is the same; the summary must
//! say the same: the times from the flight program's event stamps, the plant's engine and
//! tether times, propellant and delta-v from the plant, each within one minor cycle.

use std::path::{Path, PathBuf};

use interfaces::telemetry::event::{CUTOFF, GNSS_LOST, IGNITION_COMMAND, TETHER_CUT};
use system_tests::{
    nominal_value, num, plant_run, run_id, scratch, summary, telemetry, workspace_root,
};

/// The GNSS outage first (its fault index, hence its report, the same in both runs), then
/// the telemetry drops: 9.5-11.5 s (the ignition command at 10 s, the thrust confirmed),
/// 801-804 s (the outage detected about 2 s after 800 s), 1155.8-1156.2 s (the cut-off at
/// 1156.0 s, the tether cut a cycle later).
fn scenario(dir: &Path, name: &str, drop_telemetry: bool) -> PathBuf {
    let base = workspace_root().join("config/nominal.toml");
    let mut text = format!(
        "base = {:?}\n[[faults]]\nkind = \"gnss_outage\"\nat_s = 800.0\nduration_s = 300.0\n",
        base.display().to_string()
    );
    if drop_telemetry {
        for (at_s, duration_s) in [(9.5, 2.0), (801.0, 3.0), (1155.8, 0.4)] {
            text.push_str(&format!(
                "[[faults]]\nkind = \"bus_telemetry_drop\"\nat_s = {at_s:?}\n\
                 duration_s = {duration_s:?}\nvalue = 1.0\n"
            ));
        }
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("scenario written");
    path
}

fn fly(dir: &Path, name: &str, drop_telemetry: bool) -> (serde_json::Value, PathBuf) {
    let path = scenario(dir, name, drop_telemetry);
    let out_dir = dir.join(name);
    let out = plant_run(&path, &out_dir, &run_id(&format!("tmloss-{name}")), &[]);
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (summary(&out_dir), out_dir)
}

#[test]
fn events_propellant_and_delta_v_survive_lost_telemetry_frames() {
    let dir = scratch("telemetry-loss");
    let d = dir.clone();
    let clean = std::thread::spawn(move || fly(&d, "clean", false));
    let (lossy, lossy_dir) = fly(&dir, "lossy", true);
    let (clean, _) = clean.join().expect("clean run");
    let dt_s = nominal_value("fsw", "minor_cycle_s");

    // The frames that raised the events never reached the bench.
    let (header, rows) = telemetry(&lossy_dir);
    let events = header.iter().position(|h| h == "events").expect("events");
    for (bit, name) in [
        (IGNITION_COMMAND, "ignition"),
        (GNSS_LOST, "GNSS loss"),
        (CUTOFF, "cut-off"),
        (TETHER_CUT, "tether cut"),
    ] {
        assert!(
            rows.iter()
                .all(|r| r[events].parse::<u32>().unwrap_or(0) & bit == 0),
            "the {name} frame was lost"
        );
    }

    for key in [
        "ignition_time_s",
        "cutoff_time_s",
        "tether_cut_time_s",
        "engine_ignition_time_s",
        "engine_shutoff_time_s",
        "tether_separation_time_s",
    ] {
        let (c, l) = (num(&clean, key), num(&lossy, key));
        assert!((l - c).abs() <= dt_s + 1e-9, "{key}: {l} against {c}");
    }
    let detected = |s: &serde_json::Value| {
        let gnss = s["faults"]
            .as_array()
            .and_then(|f| f.iter().find(|f| f["kind"] == "gnss_outage"))
            .unwrap_or_else(|| panic!("no gnss_outage report: {s}"));
        assert_eq!(gnss["response"], "irs_only", "{s}");
        num(gnss, "detected_at_s")
    };
    let (c, l) = (detected(&clean), detected(&lossy));
    assert!(
        (801.0..804.0).contains(&c),
        "detected at {c} s, inside the drop"
    );
    assert!(
        (l - c).abs() <= dt_s + 1e-9,
        "GNSS loss detected at {l} against {c}"
    );

    // Propellant and delta-v within what one minor cycle of the burn gives.
    let burn_s = num(&clean, "cutoff_time_s") - num(&clean, "ignition_time_s");
    for key in ["propellant_used_kg", "delta_v_mps"] {
        let (c, l) = (num(&clean, key), num(&lossy, key));
        assert!(c > 0.0, "{key}: {c} in the clean run");
        assert!((l - c).abs() <= c / burn_s * dt_s, "{key}: {l} against {c}");
    }
}
