//! The 95 % intervals of a campaign's rates (DESIGN §11): the Wilson score interval of one
//! rate, and for the paired comparison of two arms over the same runs (common random numbers)
//! the difference of their rates with the interval of Newcombe's method 10 (Newcombe 1998,
//! Statist. Med. 17:2635, "square and add" of the two Wilson intervals with the phi correlation
//! of the pairs, phi corrected as in the paper: `max(AD - BC - n/2, 0)` when AD > BC). It keeps
//! within [-1, 1], is not degenerate at 0 or n discordant pairs, and covers better than a Wald
//! interval for the small counts of a few hundred runs.

use serde::Serialize;

/// The 0.975 quantile of the standard normal (95 % two-sided).
pub const Z95: f64 = 1.959_963_984_540_054;

/// A count over a number of rows, with its rate and 95 % Wilson interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    /// Rows counted.
    pub count: u64,
    /// Rows in all.
    pub of: u64,
    /// count / of (null when of = 0).
    pub rate: Option<f64>,
    /// 95 % Wilson score interval [low, high] (null when of = 0).
    pub wilson95: Option<[f64; 2]>,
}

/// The 95 % Wilson score interval of `k` successes in `n`.
pub fn wilson95(k: u64, n: u64) -> Option<[f64; 2]> {
    if n == 0 || k > n {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let z2 = Z95 * Z95;
    let p = k / n;
    let d = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / d;
    let half = Z95 / d * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some([(centre - half).max(0.0), (centre + half).min(1.0)])
}

pub(super) fn rate(count: u64, of: u64) -> Rate {
    Rate {
        count,
        of,
        rate: (of > 0).then(|| count as f64 / of as f64),
        wilson95: wilson95(count, of),
    }
}

/// Newcombe's method 10: 95 % interval of p1 - p2 for paired proportions from the 2x2 table of
/// pairs (a: both, b: first only, c: second only, d: neither).
pub fn newcombe10_95(a: u64, b: u64, c: u64, d: u64) -> Option<[f64; 2]> {
    let n = a + b + c + d;
    let [l1, u1] = wilson95(a + b, n)?;
    let [l2, u2] = wilson95(a + c, n)?;
    let nf = n as f64;
    let (af, bf, cf, df) = (a as f64, b as f64, c as f64, d as f64);
    let p1 = (af + bf) / nf;
    let p2 = (af + cf) / nf;
    let diff = p1 - p2;
    let denom = (af + bf) * (cf + df) * (af + cf) * (bf + df);
    let ad_bc = af * df - bf * cf;
    let corrected = if ad_bc > nf / 2.0 {
        ad_bc - nf / 2.0
    } else if ad_bc < 0.0 {
        ad_bc
    } else {
        0.0
    };
    let phi = if denom > 0.0 {
        corrected / denom.sqrt()
    } else {
        0.0
    };
    let lo = ((p1 - l1).powi(2) - 2.0 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2).powi(2))
        .max(0.0)
        .sqrt();
    let hi = ((p2 - l2).powi(2) - 2.0 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1).powi(2))
        .max(0.0)
        .sqrt();
    Some([(diff - lo).max(-1.0), (diff + hi).min(1.0)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::tests::close;

    #[test]
    fn campaign_wilson_interval_matches_the_hand_computed_ones() {
        let [lo, hi] = wilson95(8, 10).expect("interval");
        close(lo, 0.490, 5e-4);
        close(hi, 0.943, 5e-4);
        // 0 of 10: [0, 0.278]; 10 of 10: [0.722, 1].
        let [lo, hi] = wilson95(0, 10).expect("interval");
        close(lo, 0.0, 1e-12);
        close(hi, 0.2775, 5e-4);
        let [lo, hi] = wilson95(10, 10).expect("interval");
        close(lo, 0.7225, 5e-4);
        close(hi, 1.0, 1e-12);
        assert_eq!(wilson95(0, 0), None);
        assert_eq!(wilson95(3, 2), None);
    }

    #[test]
    fn campaign_newcombe_interval_matches_the_paper_example() {
        // Newcombe (1998)'s paired table (36, 12, 2, 0), method 10: 0.0569 to 0.3404 (from an
        // independent script of the published formulas).
        let [lo, hi] = newcombe10_95(36, 12, 2, 0).expect("interval");
        close(lo, 0.0569, 5e-5);
        close(hi, 0.3404, 5e-5);
        // No discordant pair: the interval contains 0 and stays in [-1, 1].
        let [lo, hi] = newcombe10_95(5, 0, 0, 5).expect("interval");
        assert!(lo < 0.0 && hi > 0.0 && lo >= -1.0 && hi <= 1.0);
        assert_eq!(newcombe10_95(0, 0, 0, 0), None);
    }
}
