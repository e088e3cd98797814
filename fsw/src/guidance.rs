//! Guidance, run once per guidance cycle (1.28 s, §4.3) by the [`crate::schedule`].
//!
//! Issue 2 flies the VEGA open-loop guidance: the predefined linear pitch law of
//! [`crate::reference`], sampled here each guidance cycle and extrapolated by the control at
//! the minor rate (the law is linear in time, so the extrapolation is exact). The cut-off is
//! the baseline delta-v condition checked by the flight manager every minor cycle.
//! Issue 5 adds the IIP (§5.4) here, with the interpolated cut-off instant.

use crate::reference::{BoostReference, RefFrame};

/// What guidance hands to the flight manager and the control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceOutput {
    /// Time of the sample, s.
    pub t_s: f64,
    /// Minor cycle of the sample.
    pub cycle: u32,
    /// Reference frame at `t_s`, during the boost.
    pub reference: Option<RefFrame>,
}

/// The guidance function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    law: Option<BoostReference>,
    output: GuidanceOutput,
    runs: u32,
}

impl Default for Guidance {
    fn default() -> Self {
        Self::new()
    }
}

impl Guidance {
    /// No law loaded.
    pub const fn new() -> Self {
        Self {
            law: None,
            output: GuidanceOutput {
                t_s: 0.0,
                cycle: 0,
                reference: None,
            },
            runs: 0,
        }
    }

    /// Loads the boost law captured at boost start and samples it at once (the initial
    /// condition of the law, not a guidance cycle).
    pub fn start_boost(&mut self, law: BoostReference, t_s: f64, cycle: u32) {
        self.law = Some(law);
        self.output = GuidanceOutput {
            t_s,
            cycle,
            reference: Some(law.frame_at(t_s)),
        };
    }

    /// Ends the boost law.
    pub fn end_boost(&mut self) {
        self.law = None;
        self.output.reference = None;
    }

    /// One guidance cycle at `t_s`.
    pub fn step(&mut self, t_s: f64, cycle: u32) {
        self.runs = self.runs.wrapping_add(1);
        self.output = GuidanceOutput {
            t_s,
            cycle,
            reference: self.law.map(|l| l.frame_at(t_s)),
        };
    }

    /// The latest output.
    pub fn output(&self) -> &GuidanceOutput {
        &self.output
    }

    /// Guidance cycles run so far.
    pub fn runs(&self) -> u32 {
        self.runs
    }

    /// The reference frame extrapolated from the last sample to `t_s`.
    pub fn reference_at(&self, t_s: f64) -> Option<RefFrame> {
        self.output
            .reference
            .map(|f| f.advanced(t_s - self.output.t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn extrapolated_sample_matches_the_law() {
        let law = BoostReference::capture(
            &Vec3::new(7.0e6, 1.0e5, 2.0e5),
            &Vec3::new(10.0, 7.5e3, 300.0),
            5.0,
        )
        .unwrap();
        let mut g = Guidance::new();
        g.start_boost(law, 5.0, 250);
        g.step(6.25, 312);
        let f = g.reference_at(7.0).unwrap();
        assert!((f.e1 - law.frame_at(7.0).e1).norm() < 1e-14);
        assert_eq!(g.runs(), 1);
        g.end_boost();
        assert!(g.reference_at(7.0).is_none());
    }
}
