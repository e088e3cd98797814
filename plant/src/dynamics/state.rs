//! The plant's continuous state as one flat vector, so one integrator advances all of it.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Length of the state vector.
pub const N: usize = 35;
/// Flat state vector.
pub type StateVector = [f64; N];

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

/// Reads a 3-vector at `at`.
pub fn vec3(y: &StateVector, at: usize) -> Vector3<f64> {
    Vector3::new(y[at], y[at + 1], y[at + 2])
}

/// Writes a 3-vector at `at`.
pub fn set_vec3(y: &mut StateVector, at: usize, v: &Vector3<f64>) {
    y[at..at + 3].copy_from_slice(v.as_slice());
}

impl BodyBlock {
    /// Centre-of-mass position, ECI, m.
    pub fn pos_eci_m(self, y: &StateVector) -> Vector3<f64> {
        vec3(y, self.0)
    }
    /// Centre-of-mass velocity, ECI, m/s.
    pub fn vel_eci_mps(self, y: &StateVector) -> Vector3<f64> {
        vec3(y, self.0 + 3)
    }
    /// Attitude, body to ECI (normalized on read).
    pub fn q_eci_from_body(self, y: &StateVector) -> UnitQuaternion<f64> {
        let o = self.0 + 6;
        UnitQuaternion::from_quaternion(Quaternion::new(y[o], y[o + 1], y[o + 2], y[o + 3]))
    }
    /// Angular rate, body axes, rad/s.
    pub fn rate_body_rad_s(self, y: &StateVector) -> Vector3<f64> {
        vec3(y, self.0 + 10)
    }
    /// Writes the full block.
    pub fn set(
        self,
        y: &mut StateVector,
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
    pub fn normalize_attitude(self, y: &mut StateVector) {
        let o = self.0 + 6;
        let n =
            (y[o] * y[o] + y[o + 1] * y[o + 1] + y[o + 2] * y[o + 2] + y[o + 3] * y[o + 3]).sqrt();
        for v in &mut y[o..o + 4] {
            *v /= n;
        }
    }
}

/// One classical Runge-Kutta step of `dy/dt = f(t, y)` over `h`.
pub fn rk4_step(
    f: &impl Fn(f64, &StateVector) -> StateVector,
    t: f64,
    y: &StateVector,
    h: f64,
) -> StateVector {
    let add = |a: &StateVector, k: &StateVector, s: f64| {
        let mut out = *a;
        for (o, ki) in out.iter_mut().zip(k) {
            *o += s * ki;
        }
        out
    };
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &add(y, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &add(y, &k2, 0.5 * h));
    let k4 = f(t + h, &add(y, &k3, h));
    let mut out = *y;
    for i in 0..N {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}
