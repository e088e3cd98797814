//! Drift and drift velocity with respect to the reference trajectory (§4.2): integration of
//! the sensed (non-gravitational) acceleration projected on the lateral axes of the boost
//! reference frame, from zero at boost start.

use crate::math::Vec3;

/// Lateral drift per channel `[y (in-plane, e2), z (out-of-plane, e3)]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drift {
    /// Drift along the lateral axes, m.
    pub drift_m: [f64; 2],
    /// Drift velocity along the lateral axes, m/s.
    pub drift_rate_mps: [f64; 2],
}

impl Drift {
    /// Zero drift (boost start).
    pub const fn new() -> Self {
        Self {
            drift_m: [0.0; 2],
            drift_rate_mps: [0.0; 2],
        }
    }

    /// Adds one minor cycle: the sensed increment `dv_eci_mps` projected on the lateral axes
    /// `e_lat`, the drift integrated by the trapezoidal rule over `dt_s`.
    pub fn step(&mut self, dv_eci_mps: &Vec3, e_lat: &[Vec3; 2], dt_s: f64) {
        for ((x, xd), e) in self
            .drift_m
            .iter_mut()
            .zip(self.drift_rate_mps.iter_mut())
            .zip(e_lat.iter())
        {
            let xd_new = *xd + dv_eci_mps.dot(e);
            *x += 0.5 * (*xd + xd_new) * dt_s;
            *xd = xd_new;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_lateral_acceleration_gives_a_parabola() {
        let mut d = Drift::new();
        let e = [Vec3::y(), Vec3::z()];
        for _ in 0..50 {
            d.step(&Vec3::new(0.0, 0.002, -0.001), &e, 0.02);
        }
        // a = 0.1 m/s^2 over 1 s: 0.1 m/s, 0.05 m.
        assert!((d.drift_rate_mps[0] - 0.1).abs() < 1e-12);
        assert!((d.drift_m[0] - 0.05).abs() < 1e-12);
        assert!((d.drift_m[1] + 0.025).abs() < 1e-12);
    }
}
