//! The IIP ignition (§5.4: "a condition for AVUM ignition ... based on IIP condition ... to
//! anticipate or delay the ignition to fulfil the re-entry footprint constraints"), flown as
//! two processes: a mission planned with a 100 s stand-off, then flown on an orbit 2 deg
//! further along the track than planned (34 s late in phase). Timed, the ignition lands the
//! debris south of the window; on the IIP it ignites 34 s early and both land where planned.

use std::path::{Path, PathBuf};
use std::process::Command;

use interfaces::telemetry::event::{IGNITION_COMMAND, IGNITION_IIP};
use system_tests::{bin, num, plant_run, run_id, scenario_with, scratch, summary, telemetry};

/// Planned: ignition at 100 s, where the nominal's 10 s ignition was (the orbit starts 90 s
/// of mean motion earlier: 5.353 deg of argument of latitude at 0.05948 deg/s). The footprint
/// aimed at the window's southern edge, as before the aim point (270 m/s, the IIP cut-off on
/// the window's entry): where an along-track error of 2 deg is a miss, so what the ignition
/// corrects shows. (Aimed at the centre, the nominal leaves 6.9 deg of room to the edge.)
const PLAN: &[(&str, &str)] = &[
    ("cutoff_delta_v_mps = 288.018", "cutoff_delta_v_mps = 270.0"),
    ("iip_cutoff = \"aim\"", "iip_cutoff = \"window_entry\""),
    ("arg_latitude_deg = 70.0", "arg_latitude_deg = 64.647"),
    ("ignition_time_s = 10.0", "ignition_time_s = 100.0"),
    ("max_duration_s = 1500.0", "max_duration_s = 1600.0"),
];

struct Flight {
    summary: serde_json::Value,
    ignition_t_s: f64,
    ignition_events: u32,
}

fn fly(scenario: &Path, dir: &Path, name: &str) -> Flight {
    let out_dir = dir.join(name);
    let out = plant_run(scenario, &out_dir, &run_id(&format!("ign-{name}")), &[]);
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = telemetry(&out_dir);
    let col = |n: &str| header.iter().position(|h| h == n).expect("column");
    let (t, ev) = (col("t_s"), col("events"));
    let row = rows
        .iter()
        .find(|r| r[ev].parse::<u32>().unwrap_or(0) & IGNITION_COMMAND != 0)
        .unwrap_or_else(|| panic!("{name}: no ignition command"));
    Flight {
        summary: summary(&out_dir),
        ignition_t_s: row[t].parse().expect("t_s"),
        ignition_events: row[ev].parse().expect("events"),
    }
}

fn scenario(dir: &Path, name: &str, extra: &[(&str, &str)]) -> PathBuf {
    let mut all = PLAN.to_vec();
    all.extend_from_slice(extra);
    scenario_with(dir, name, &all)
}

fn lat(f: &Flight, body: &str) -> f64 {
    num(&f.summary["impact"][body], "lat_deg")
}

#[test]
fn iip_ignition_keeps_the_footprint_on_a_late_orbit_where_a_timed_one_misses() {
    let dir = scratch("ignition");
    // Ground design: the trigger of the planned mission (`plant ignition-target --write`).
    let plan = scenario(
        &dir,
        "plan.toml",
        &[("ignition = \"time\"", "ignition = \"iip\"")],
    );
    let design = Command::new(bin("plant"))
        .arg("ignition-target")
        .arg(&plan)
        .arg("--write")
        .output()
        .expect("plant starts");
    assert!(
        design.status.success(),
        "{}",
        String::from_utf8_lossy(&design.stderr)
    );
    let plan_text = std::fs::read_to_string(&plan).expect("plan written");
    let trigger = plan_text
        .lines()
        .find(|l| l.starts_with("ignition_iip_lat_deg"))
        .expect("trigger line")
        .to_string();
    // Flown 2 deg further along the orbit, with the planned trigger.
    let late = |name: &str, ignition: &str| {
        let text = plan_text
            .replacen("arg_latitude_deg = 64.647", "arg_latitude_deg = 66.647", 1)
            .replacen("ignition = \"iip\"", ignition, 1);
        assert!(text.contains(&trigger));
        let path = dir.join(name);
        std::fs::write(&path, text).expect("scenario written");
        path
    };
    let (late_iip, late_time) = (
        late("late-iip.toml", "ignition = \"iip\""),
        late("late-time.toml", "ignition = \"time\""),
    );
    let d = dir.clone();
    let planned = std::thread::spawn(move || fly(&plan, &d, "plan"));
    let timed = fly(&late_time, &dir, "late-time");
    let on_iip = fly(&late_iip, &dir, "late-iip");
    let planned = planned.join().expect("planned run");

    // As planned: the IIP condition comes at the planned ignition (the trigger is the
    // flight's own IIP there), within a minor cycle.
    assert_eq!(
        planned.ignition_events,
        IGNITION_COMMAND | IGNITION_IIP,
        "planned: IIP ignition"
    );
    assert!(
        (planned.ignition_t_s - 100.0).abs() <= 0.021,
        "planned ignition at {} s",
        planned.ignition_t_s
    );
    assert_eq!(planned.summary["impact_in_window"], true);

    // Late orbit, timed ignition: the whole footprint moves 2 deg south, the debris out.
    assert_eq!(timed.ignition_events, IGNITION_COMMAND);
    assert!((timed.ignition_t_s - 100.0).abs() < 1e-9);
    let shift = lat(&timed, "debris") - lat(&planned, "debris");
    assert!(shift < -1.5, "timed: debris {shift} deg from the plan");
    assert_eq!(timed.summary["impact"]["debris"]["in_window"], false);

    // Late orbit, IIP ignition: 2 deg / 0.0595 deg/s = 34 s early, both bodies where planned.
    assert_eq!(on_iip.ignition_events, IGNITION_COMMAND | IGNITION_IIP);
    let early_s = 100.0 - on_iip.ignition_t_s;
    assert!((30.0..38.0).contains(&early_s), "ignited {early_s} s early");
    assert_eq!(
        on_iip.summary["impact_in_window"], true,
        "{}",
        on_iip.summary
    );
    for body in ["avum", "debris"] {
        let miss = lat(&on_iip, body) - lat(&planned, body);
        // A tenth of the 2 deg the timed ignition misses by.
        assert!(miss.abs() < 0.2, "{body}: {miss} deg from the plan");
    }
}
