//! Every scenario in `config/` that sets a designed value carries the value its design gives
//! today (DESIGN §10): the LQR gain (`plant analyze --write-gains`), the aim point and its
//! planned delta-v (`plant aim-point --write`) and the IIP ignition latitude (`plant
//! ignition-target --write`). A value inherited from a base is checked where
//! it is set, and again through each overlay (an overlay that changes what the design depends
//! on must carry its own). Every IIP correction table a scenario names (`plant iip-table`) is
//! designed again and compared with the committed file, and `plant iip-check`'s sweep is held
//! to its 2 km (issue 13).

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
                .any(|l| l.starts_with("centre") || l.trim() == "[campaign]")
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_config_scenario_carries_its_designed_gain_aim_and_ignition_latitude() {
    let files = config_scenarios();
    assert!(files.len() >= 2, "{files:?}");
    let mut stale = Vec::new();
    for path in &files {
        let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        if let Some(m) = plant::ground::design::gain_mismatch(&s) {
            stale.push(format!("{}: {m}", path.display()));
        }
        match plant::ground::aim::stale_values(&s) {
            Ok(lines) => stale.extend(lines.into_iter().map(|l| {
                format!(
                    "{}: {l}: run `plant aim-point {} --write`, then `plant iip-table` and \
                     `plant ignition-target --write`",
                    path.display(),
                    path.display()
                )
            })),
            Err(e) => stale.push(format!("{}: the aim point: {e}", path.display())),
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

/// Every committed IIP correction table is what `plant iip-table` designs today. The design is
/// deterministic (a Halton sequence, an SVD), so on one machine the file is reproduced to the
/// last bit; across machines the platform's `sin`/`exp` may move the last bits of the samples,
/// which the least squares may amplify in the coefficients, so the tables are compared by what
/// they predict: the flight's correction on the design's own samples, equal within 10 m and
/// 10 ms (1 % of the 1 km the IIP is accepted to). A stale table (after a change to the orbit,
/// the delta-v, a ballistic coefficient, the atmosphere or the design) is off by kilometres.
#[test]
fn every_committed_iip_table_is_fresh() {
    let mut seen = std::collections::BTreeSet::new();
    let mut stale = Vec::new();
    for path in config_scenarios() {
        let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let Some(table_path) = s.iip_table_path() else {
            continue;
        };
        let table_path = table_path.canonicalize().expect("table file");
        if !seen.insert(table_path.clone()) {
            continue;
        }
        let committed = s.iip_table.expect("table loaded");
        let d = plant::ground::iip_table::design(&s).expect("design");
        let worst = plant::ground::iip_table::compare_tables(&s, &committed, &d.table);
        println!(
            "{}: regenerated vs committed: {:.3} m, {:.4} s",
            table_path.display(),
            worst.0,
            worst.1
        );
        if worst.0 > 10.0 || worst.1 > 0.01 {
            stale.push(format!(
                "{}: {:.1} m, {:.3} s from the design of {}: run `plant iip-table {}`",
                table_path.display(),
                worst.0,
                worst.1,
                path.display(),
                path.display()
            ));
        }
    }
    assert!(!seen.is_empty(), "no scenario names an IIP table");
    assert!(stale.is_empty(), "stale IIP tables:\n{}", stale.join("\n"));
}

/// `plant iip-check config/nominal.toml`: the worst case of the sweep (orbit phase +-2 deg,
/// cut-off delta-v +-5 %, ballistic coefficient +-20 %, both bodies) within 2 km.
#[test]
fn iip_check_of_the_nominal_is_within_2_km() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/nominal.toml"
    ));
    let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    let rows = plant::ground::iip_check::sweep(&s);
    assert_eq!(rows.len(), 27);
    let worst = plant::ground::iip_check::worst_km(&rows);
    println!("iip-check worst {worst:.3} km");
    assert!(worst <= 2.0, "{worst} km");
}
