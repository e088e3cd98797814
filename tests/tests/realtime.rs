//! A short real-time run reports its timing percentiles (issue 2, 9e). No wall-clock bound is
//! asserted (STYLE 14): the numbers are reported, their presence and sanity checked.

use system_tests::{num, plant_run, run_id, scratch, workspace_root};

#[test]
fn short_realtime_run_reports_timing_percentiles() {
    let dir = scratch("realtime");
    let scenario = workspace_root().join("config/nominal.toml");
    let out = plant_run(
        &scenario,
        &dir,
        &run_id("realtime"),
        &["--realtime", "--duration", "3"],
    );
    assert!(
        out.status.success(),
        "plant failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = system_tests::summary(&dir);
    assert_eq!(s["pacing"], "realtime");
    assert_eq!(s["outcome"], "stopped_early");
    let t = &s["timing"];
    for key in ["wake_lateness_us", "frame_age_us", "fsw_cycle_compute_us"] {
        let p = &t[key];
        let samples = p["samples"].as_u64().unwrap_or(0);
        assert!(samples >= 100, "{key}: {p}");
        let (p50, p99, max) = (num(p, "p50"), num(p, "p99"), num(p, "max"));
        assert!(p50 <= p99 && p99 <= max, "{key}: {p}");
    }
    // The frame the fsw uses is the one published this cycle: younger than a minor cycle.
    assert!(num(&t["frame_age_us"], "p50") < 20_000.0, "{t}");
    assert!(t["overruns"].as_u64().is_some());
    // Real time: the run lasted about its simulated time.
    assert!(num(&s, "sim_to_wall_ratio") < 1.5, "{s}");
}
