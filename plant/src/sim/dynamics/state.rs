//! The plant's continuous state as one flat vector, so one integrator advances all of it.
//!
//! The first [`N_CORE`] entries are the two rigid bodies and the AVUM's equipment; a lumped-mass
//! tether appends 6 entries per bead (position then velocity, ECI) from [`BEADS`]. The vector is
//! allocated once, at [`World::new`](super::World::new); the integrator keeps its own scratch
//! buffers ([`Rk4`]) so nothing is allocated in the hot loop.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Length of the rigid part of the state vector (what the massless tether needs).
pub const N_CORE: usize = 35;
/// Flat state vector (length `N_CORE + 6 * beads`).
pub type StateVector = Vec<f64>;

/// Offset of a rigid body's block: position (3), velocity (3), quaternion w,x,y,z (4), rate (3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BodyBlock(pub usize);

/// AVUM rigid-body block.
pub const AVUM: BodyBlock = BodyBlock(0);
/// Debris rigid-body block.
pub const DEBRIS: BodyBlock = BodyBlock(13);
/// AVUM mass, kg.
pub const MASS: usize = 26;
/// TVC deflections [y, z], rad.
pub const TVC_POS: usize = 27;
/// TVC deflection rates [y, z], rad/s.
pub const TVC_RATE: usize = 29;
/// Engine thrust fraction, 0..1.
pub const ENGINE: usize = 31;
/// Accumulated sensed (non-gravitational) velocity increment of AVUM, ECI, m/s.
pub const SENSED_DV: usize = 32;
/// First bead of a lumped-mass tether: bead `i` has its position (ECI, m) at `BEADS + 6 i` and
/// its velocity (ECI, m/s) at `BEADS + 6 i + 3`.
pub const BEADS: usize = N_CORE;

/// Reads a 3-vector at `at`.
#[inline]
pub fn vec3(y: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(y[at], y[at + 1], y[at + 2])
}

/// Writes a 3-vector at `at`.
#[inline]
pub fn set_vec3(y: &mut [f64], at: usize, v: &Vector3<f64>) {
    y[at..at + 3].copy_from_slice(v.as_slice());
}

impl BodyBlock {
    /// Centre-of-mass position, ECI, m.
    #[inline]
    pub fn pos_eci_m(self, y: &[f64]) -> Vector3<f64> {
        vec3(y, self.0)
    }
    /// Centre-of-mass velocity, ECI, m/s.
    #[inline]
    pub fn vel_eci_mps(self, y: &[f64]) -> Vector3<f64> {
        vec3(y, self.0 + 3)
    }
    /// Attitude, body to ECI (normalized on read).
    #[inline]
    pub fn q_eci_from_body(self, y: &[f64]) -> UnitQuaternion<f64> {
        let o = self.0 + 6;
        UnitQuaternion::from_quaternion(Quaternion::new(y[o], y[o + 1], y[o + 2], y[o + 3]))
    }
    /// Angular rate, body axes, rad/s.
    #[inline]
    pub fn rate_body_rad_s(self, y: &[f64]) -> Vector3<f64> {
        vec3(y, self.0 + 10)
    }
    /// Writes the full block.
    pub fn set(
        self,
        y: &mut [f64],
        pos_eci_m: &Vector3<f64>,
        vel_eci_mps: &Vector3<f64>,
        q_eci_from_body: &UnitQuaternion<f64>,
        rate_body_rad_s: &Vector3<f64>,
    ) {
        set_vec3(y, self.0, pos_eci_m);
        set_vec3(y, self.0 + 3, vel_eci_mps);
        let q = q_eci_from_body.quaternion();
        y[self.0 + 6..self.0 + 10].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        set_vec3(y, self.0 + 10, rate_body_rad_s);
    }
    /// Renormalizes the stored quaternion (after an integration step).
    pub fn normalize_attitude(self, y: &mut [f64]) {
        let o = self.0 + 6;
        let n =
            (y[o] * y[o] + y[o + 1] * y[o + 1] + y[o + 2] * y[o + 2] + y[o + 3] * y[o + 3]).sqrt();
        for v in &mut y[o..o + 4] {
            *v /= n;
        }
    }
}

/// Classical fourth-order Runge-Kutta with preallocated stage buffers.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k: [Vec<f64>; 4],
    stage: Vec<f64>,
}

impl Rk4 {
    /// Buffers for a state of length `n`.
    pub fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
        }
    }

    /// One step of `dy/dt = f(y)` over `h`, in place; `f(y, out)` writes the derivative.
    pub fn step(&mut self, f: impl Fn(&[f64], &mut [f64]), y: &mut [f64], h: f64) {
        let [k1, k2, k3, k4] = &mut self.k;
        let stage = &mut self.stage;
        f(y, k1);
        for ((s, yi), ki) in stage.iter_mut().zip(y.iter()).zip(k1.iter()) {
            *s = yi + 0.5 * h * ki;
        }
        f(stage, k2);
        for ((s, yi), ki) in stage.iter_mut().zip(y.iter()).zip(k2.iter()) {
            *s = yi + 0.5 * h * ki;
        }
        f(stage, k3);
        for ((s, yi), ki) in stage.iter_mut().zip(y.iter()).zip(k3.iter()) {
            *s = yi + h * ki;
        }
        f(stage, k4);
        let h6 = h / 6.0;
        let ks = k1.iter().zip(k2.iter()).zip(k3.iter()).zip(k4.iter());
        for (yi, (((a, b), c), e)) in y.iter_mut().zip(ks) {
            *yi += h6 * (a + 2.0 * b + 2.0 * c + e);
        }
    }
}
