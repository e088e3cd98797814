//! The de-orbit boost on the ground, for designing and checking the IIP correction
//! (`plant iip-table`, `plant iip-check`, §5.4): the stack as one point mass under gravity
//! (central + J2) and the engine's thrust along the flight's own boost law
//! ([`fsw::reference::BoostReference`]: retrograde at capture, pitching at the orbital rate),
//! from the scenario's orbit (its phase, inclination and thrust offset by a [`Case`]) and
//! ignition time to the cut-off on the sensed delta-v (`fsw.cutoff_delta_v_mps`, scaled),
//! found in closed form from the rocket equation (constant thrust and mass flow).
//!
//! Against the SIL run of `config/nominal.toml` (baseline guidance) this model's cut-off
//! differs by 0.4 s (the engine's 0.3 s rise, left out). The tether's pendulum motion (under
//! a degree, DESIGN §8) and the bodies' attitude are left out: the stack is a rigid line
//! along the thrust axis rotating at the law's rate, the debris `l1 + L + l2` aft of the
//! AVUM's centre of mass. What the IIP is checked on is the flight's function at a cut-off
//! state against the bench's propagation of the same state, so these simplifications shift
//! the cases, not the error measured on each.

use nalgebra::Vector3;

use crate::ground::ignition::coast;
use crate::scenario::Scenario;
use crate::sim::dynamics::gravity::{GravityModel, RE_M};
use crate::sim::dynamics::world::G0_MPS2;
use crate::sim::initial::circular_orbit;
use crate::sim::reentry::PointMass;

/// Integration step of the boost, s (RK4; the thrust direction turns at 1e-3 rad/s).
const BOOST_STEP_S: f64 = 1.0;

/// One de-orbit of a sweep: offsets from the scenario's nominal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Orbit phase: added to `orbit.arg_latitude_deg`, deg.
    pub phase_deg: f64,
    /// Factor on the cut-off delta-v `fsw.cutoff_delta_v_mps`.
    pub dv_scale: f64,
    /// Factor on both ballistic coefficients.
    pub bc_scale: f64,
    /// Factor on the thrust `avum.thrust_n` (and the mass flow with it).
    pub thrust_scale: f64,
    /// Added to `orbit.inclination_deg`, deg.
    pub inclination_offset_deg: f64,
}

impl Case {
    /// The scenario's own nominal.
    pub const NOMINAL: Case = Case {
        phase_deg: 0.0,
        dv_scale: 1.0,
        bc_scale: 1.0,
        thrust_scale: 1.0,
        inclination_offset_deg: 0.0,
    };
}

/// The state of both bodies just after the cut-off (and the tether cut, §5.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cutoff {
    /// AVUM, with the engine's tail-off increment (it flies alone once the tether is cut).
    pub avum: PointMass,
    /// Debris.
    pub debris: PointMass,
    /// AVUM ballistic coefficient of the case, kg/m^2.
    pub avum_bc_kg_m2: f64,
    /// Debris ballistic coefficient of the case, kg/m^2.
    pub debris_bc_kg_m2: f64,
}

/// The cut-off of case `c` of scenario `s`; `None` if the state is degenerate.
pub fn cutoff(s: &Scenario, c: &Case) -> Option<Cutoff> {
    let o = &s.orbit;
    let (r, v) = circular_orbit(
        RE_M + o.altitude_m,
        (o.inclination_deg + c.inclination_offset_deg).to_radians(),
        o.raan_deg.to_radians(),
        (o.arg_latitude_deg + c.phase_deg).to_radians(),
    );
    let start = PointMass {
        t_s: 0.0,
        pos_eci_m: r,
        vel_eci_mps: v,
    };
    let ign = coast(&start, s.fsw.ignition_time_s);
    let law =
        fsw::reference::BoostReference::capture(&ign.pos_eci_m, &ign.vel_eci_mps, ign.t_s).ok()?;
    let thrust_n = s.avum.thrust_n * c.thrust_scale;
    let ve = s.avum.isp_s * G0_MPS2;
    let mdot = thrust_n / ve;
    let m0 = s.avum.mass_kg + s.debris.mass_kg;
    let dv = s.fsw.cutoff_delta_v_mps * c.dv_scale;
    let t_burn = m0 * (1.0 - (-dv / ve).exp()) / mdot;
    let t_cut = ign.t_s + t_burn;
    let g = GravityModel { j2: true };
    let f = |t: f64, r: &Vector3<f64>, v: &Vector3<f64>| {
        let m = m0 - mdot * (t - ign.t_s);
        let e1 = law.frame_at(t).e1;
        (*v, g.accel_eci_mps2(r) + e1 * (thrust_n / m))
    };
    let mut st = ign;
    for _ in 0..(t_burn / BOOST_STEP_S).ceil() as u32 + 1 {
        let h = (t_cut - st.t_s).min(BOOST_STEP_S);
        if h <= 0.0 {
            break;
        }
        let (t, r, v) = (st.t_s, st.pos_eci_m, st.vel_eci_mps);
        let k1 = f(t, &r, &v);
        let k2 = f(
            t + 0.5 * h,
            &(r + k1.0 * (0.5 * h)),
            &(v + k1.1 * (0.5 * h)),
        );
        let k3 = f(
            t + 0.5 * h,
            &(r + k2.0 * (0.5 * h)),
            &(v + k2.1 * (0.5 * h)),
        );
        let k4 = f(t + h, &(r + k3.0 * h), &(v + k3.1 * h));
        st = PointMass {
            t_s: t + h,
            pos_eci_m: r + (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) * (h / 6.0),
            vel_eci_mps: v + (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) * (h / 6.0),
        };
    }
    let frame = law.frame_at(st.t_s);
    let m_stack = m0 - mdot * t_burn;
    // The flight's own estimate of the tail-off increment, exact here: the towed acceleration
    // is the stack's.
    let attached_s = fsw::iip::tether_attached_s(s.fsw.tether_cut_delay_s, s.fsw.minor_cycle_s);
    let tail = fsw::iip::tail_off_dv_mps(
        thrust_n * s.avum.engine_tail_off_s,
        thrust_n,
        s.debris.mass_kg,
        thrust_n / m_stack,
        attached_s,
    );
    // What the AVUM loses to the tether while it stays on, the debris gains.
    let tension_dv_mps = thrust_n / m_stack * attached_s;
    let arm_m = s.avum.pivot_arm_m + s.tether.length_m + s.debris.attach_arm_m;
    // The debris: aft of the AVUM along the thrust axis, the line turning at the law's rate.
    let debris = PointMass {
        t_s: st.t_s,
        pos_eci_m: st.pos_eci_m - frame.e1 * arm_m,
        vel_eci_mps: st.vel_eci_mps - frame.e3.cross(&frame.e1) * (frame.w0_rad_s * arm_m)
            + frame.e1 * tension_dv_mps,
    };
    let avum = PointMass {
        vel_eci_mps: st.vel_eci_mps + frame.e1 * tail,
        ..st
    };
    Some(Cutoff {
        avum,
        debris,
        avum_bc_kg_m2: s.reentry.avum_ballistic_coeff_kg_m2 * c.bc_scale,
        debris_bc_kg_m2: s.reentry.debris_ballistic_coeff_kg_m2 * c.bc_scale,
    })
}
