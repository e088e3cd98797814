//! Every scenario in `config/` that sets a designed value carries the value its design gives
//! today (DESIGN §10): the LQR gain (`plant analyze --write-gains`) and the IIP ignition
//! latitude (`plant ignition-target --write`). A value inherited from a base is checked where
//! it is set, and again through each overlay (an overlay that changes what the design depends
//! on must carry its own). The IIP correction table files are regenerated and compared by the
//! IIP work of DESIGN §5 (`plant iip-table`); this test does not cover them.

use std::path::{Path, PathBuf};

use plant::scenario::Scenario;

fn config_scenarios() -> Vec<PathBuf> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../config"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("config/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        // IIP correction tables are data files of a scenario, and campaign files (a
        // `[campaign]` table) name one: neither is a scenario.
        .filter(|p| {
            let text = std::fs::read_to_string(p).expect("readable");
            !text
                .lines()
                .any(|l| l.starts_with("fpa_rad") || l.trim() == "[campaign]")
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_config_scenario_carries_its_designed_gain_and_ignition_latitude() {
    let files = config_scenarios();
    assert!(files.len() >= 2, "{files:?}");
    let mut stale = Vec::new();
    for path in &files {
        let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        if let Some(m) = plant::ground::design::gain_mismatch(&s) {
            stale.push(format!("{}: {m}", path.display()));
        }
        if let Some(written) = s.fsw.ignition_iip_lat_deg {
            let t = plant::ground::ignition::ignition_target(&s)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            // Written with 6 decimals; a stale value (after an orbit or delta-v change) fails.
            if (t.iip_lat_deg - written).abs() >= 1e-5 {
                stale.push(format!(
                    "{}: fsw.ignition_iip_lat_deg = {written}, designed {:.6}: run `plant \
                     ignition-target {} --write`",
                    path.display(),
                    t.iip_lat_deg,
                    path.display()
                ));
            }
        }
    }
    assert!(
        stale.is_empty(),
        "stale designed values:\n{}",
        stale.join("\n")
    );
}
