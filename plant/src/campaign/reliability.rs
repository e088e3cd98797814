//! The mission's reliability from a campaign's rows (DESIGN §11, §12): each end of the stack
//! (the judge's classification: `both_in_window`, `avum_only_disposal`, `safe_in_orbit`,
//! `uncontrolled_reentry`, ...) as a probability per arm with its 95 % Wilson interval, and,
//! for a campaign that draws faults (`[faults]`), per fault kind the runs that met it, how often
//! the flight program detected it and the ends of those runs (the conditional outcome table).

use std::collections::BTreeMap;

use serde::Serialize;

use super::intervals::{Rate, rate};
#[cfg(test)]
use super::row::FaultSeen;
use super::row::StatRow;

/// The runs of an arm that met one fault kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultOutcomes {
    /// Runs that met it.
    pub runs: u64,
    /// Of those, the runs in which the flight program detected it.
    pub detected: Rate,
    /// Of those, the runs with both bodies in the window.
    pub both_in_window: Rate,
    /// Their ends: rows per classification.
    pub ends: BTreeMap<String, u64>,
}

/// Each end of these rows: its count over all of them, with the rate and Wilson interval.
pub fn ends(rows: &[&StatRow]) -> BTreeMap<String, Rate> {
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    for r in rows {
        *counts.entry(r.classification.clone()).or_insert(0) += 1;
    }
    let n = rows.len() as u64;
    counts.into_iter().map(|(k, c)| (k, rate(c, n))).collect()
}

/// Key of [`by_fault`] for the runs that met none of the drawn faults.
pub const NO_FAULT: &str = "none";

/// Per fault kind met in these rows (and [`NO_FAULT`] for the runs that met none, when some
/// did), the outcomes of the runs that met it. Empty for rows without drawn faults.
pub fn by_fault(rows: &[&StatRow]) -> BTreeMap<String, FaultOutcomes> {
    let mut out: BTreeMap<String, FaultOutcomes> = BTreeMap::new();
    if rows.iter().all(|r| r.faults.is_empty()) {
        return out;
    }
    let mut tally = |key: &str, r: &StatRow, detected: bool| {
        let e = out.entry(key.to_string()).or_insert_with(|| FaultOutcomes {
            runs: 0,
            detected: rate(0, 0),
            both_in_window: rate(0, 0),
            ends: BTreeMap::new(),
        });
        e.runs += 1;
        e.detected = rate(e.detected.count + u64::from(detected), e.runs);
        let both = r.avum_in_window && r.debris_in_window;
        e.both_in_window = rate(e.both_in_window.count + u64::from(both), e.runs);
        *e.ends.entry(r.classification.clone()).or_insert(0) += 1;
    };
    for r in rows {
        if r.faults.is_empty() {
            tally(NO_FAULT, r, false);
        }
        for f in &r.faults {
            tally(&f.kind, r, f.detected);
        }
    }
    if let Some(none) = out.get_mut(NO_FAULT) {
        // Nothing to detect in those runs.
        none.detected = rate(0, 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(class: &str, both: bool, faults: &[(&str, bool)]) -> StatRow {
        StatRow {
            classification: class.into(),
            faults: faults
                .iter()
                .map(|(k, d)| FaultSeen {
                    kind: (*k).into(),
                    detected: *d,
                })
                .collect(),
            ..crate::campaign::tests::stat_row(0, "a", both, both)
        }
    }

    #[test]
    fn reliability_ends_and_the_conditional_table_count_each_run_once_per_kind() {
        let rows = [
            row("both_in_window", true, &[]),
            row("both_in_window", true, &[("irs_loss", true)]),
            row(
                "safe_in_orbit",
                false,
                &[("irs_loss", true), ("tvc_slow", false)],
            ),
            row("uncontrolled_reentry", false, &[("tvc_slow", false)]),
        ];
        let refs: Vec<&StatRow> = rows.iter().collect();
        let e = ends(&refs);
        assert_eq!(e["both_in_window"].count, 2);
        assert_eq!(e["both_in_window"].of, 4);
        assert_eq!(e["uncontrolled_reentry"].rate, Some(0.25));
        let w = e["safe_in_orbit"].wilson95.expect("interval");
        assert!(w[0] < 0.25 && 0.25 < w[1]);
        let t = by_fault(&refs);
        assert_eq!(
            t.keys().collect::<Vec<_>>(),
            ["irs_loss", "none", "tvc_slow"]
        );
        assert_eq!(t["irs_loss"].runs, 2);
        assert_eq!(t["irs_loss"].detected.count, 2);
        assert_eq!(t["irs_loss"].both_in_window.count, 1);
        assert_eq!(t["tvc_slow"].detected.count, 0);
        assert_eq!(t["tvc_slow"].ends["uncontrolled_reentry"], 1);
        assert_eq!(t["none"].runs, 1);
        assert_eq!(t["none"].detected.of, 0);
        // Rows without drawn faults: no table at all.
        let plain = [row("both_in_window", true, &[])];
        assert!(by_fault(&plain.iter().collect::<Vec<_>>()).is_empty());
    }
}
