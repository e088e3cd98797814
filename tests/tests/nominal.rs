//! The nominal lockstep de-orbit as two processes (DESIGN §2: lockstep, same seed, bit-identical telemetry).

use system_tests::{
    nominal_value, num, plant_run, run_id, scratch, summary, telemetry, workspace_root,
};

#[test]
fn nominal_runs_reach_cut_off_taut_and_held_and_two_at_once_log_identical_bytes() {
    let dir = scratch("nominal");
    let scenario = workspace_root().join("config/nominal.toml");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let out = plant_run(&scenario, &a, &run_id("nominal-a"), &["--seed", "7"]);
    assert!(
        out.status.success(),
        "plant failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary(&a);
    assert_eq!(s["outcome"], "cut_off_and_tether_cut", "{s}");
    assert_ne!(s["fsw_pid"], s["plant_pid"]);
    assert_eq!(num(&s, "frames_rejected"), 0.0);
    // Delta-v cut-off (§4.3): within one minor cycle's increment (0.24 m/s/s * 0.02 s) of the plan.
    let planned = nominal_value("fsw", "cutoff_delta_v_mps");
    assert!((num(&s, "delta_v_mps") - planned).abs() < 0.05, "{s}");
    // About 1000 s of boost (§1); 837 kg is the rocket equation's 270 m/s at Isp 315 s.
    let boost_s = num(&s, "cutoff_time_s") - num(&s, "ignition_time_s");
    assert!((900.0..1300.0).contains(&boost_s), "boost of {boost_s} s");
    assert!(num(&s, "max_attitude_error_deg") < 3.0, "{s}");
    assert!(num(&s, "max_tether_tension_n") > 1500.0, "{s}");
    // Slack only while the engine-tensioned tether settles (§5.3), not through the boost.
    assert!(num(&s, "tether_slack_time_s") < 10.0, "{s}");
    let (header, rows) = telemetry(&a);
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (t, mode, tension) = (col("t_s"), col("mode"), col("tether_tension_n"));
    let ignition = num(&s, "ignition_time_s");
    let taut_from = ignition + 60.0;
    let boost_rows: Vec<&Vec<String>> = rows.iter().filter(|r| r[mode] == "boost").collect();
    assert!(boost_rows.len() > 40_000);
    for r in boost_rows
        .iter()
        .filter(|r| r[t].parse::<f64>().unwrap_or(0.0) > taut_from)
    {
        assert!(
            r[tension].parse::<f64>().unwrap_or(0.0) > 0.0,
            "slack tether in the boost at t = {}",
            r[t]
        );
    }

    let out = plant_run(&scenario, &b, &run_id("nominal-b"), &["--seed", "7"]);
    assert!(
        out.status.success(),
        "plant failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes_a = std::fs::read(a.join("telemetry.csv")).expect("a");
    let bytes_b = std::fs::read(b.join("telemetry.csv")).expect("b");
    assert!(
        bytes_a == bytes_b,
        "telemetry.csv differs between two runs of the same seed"
    );
}
