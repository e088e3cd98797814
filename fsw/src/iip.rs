//! Instantaneous impact point (§5.4): where a body would land if the thrust stopped now.
//!
//! Two parts, as the paper describes it: the ballistic arc down to the entry interface
//! (`iip_entry_altitude_m`, about 120 km above the local WGS-84 ellipsoid), then an
//! atmospheric correction designed on the ground (`plant iip-table`, DESIGN §8: at these entry
//! angles the Keplerian IIP alone lands 1000-4000 km short): downrange and crossrange central
//! angles and the flight time from the arc's entry point to the impact, each a polynomial
//! ([`correction`], terms [`interfaces::IIP_POLY_EXPONENTS`]) in five variables of the entry
//! ([`correction_variables`]): `-1 / fpa` (the range goes nearly as `1 / |fpa|`), the inertial
//! speed squared, `ln(bc)`, the sine of the geocentric latitude `z / r` and the north component of the
//! along-track direction (with the latitude, the azimuth: the co-rotating atmosphere's wind and
//! the ellipsoid under the track). Geocentric quantities only, from the entry state's
//! geometry; the one geodetic quantity, the impact's latitude, is computed at the end from the
//! impact direction ([`crate::geodesy::surface_geodetic_lat_rad`]). The polynomials are fitted
//! by least squares over the campaign envelope of the scenario (orbit phase +-3 deg, cut-off
//! delta-v +-8 %, ballistic coefficient x/ 1.25, thrust +-10 %, inclination +-1 deg), each
//! sample the flight's own arc against the bench's propagation of the same cut-off state; the
//! variables are held in the design box, but `-1 / fpa` goes on linearly beyond it, so a
//! shallower arc early in the boost still lands further downrange (never inside the window
//! before its time). 28 terms x 3 plus the box: 752 B of the parameter table; about 150 double
//! multiplies and adds and one logarithm per evaluation.
//!
//! Error budget of the IIP at the cut-off against the bench's impact (measured; the
//! acceptance is 1 km on the nominal runs, 2 km over `plant iip-check`'s sweep):
//!
//! | term | size | measured by |
//! | --- | --- | --- |
//! | ballistic arc (RK4 at 62 s, Hermite crossing) | 42-98 m at the entry point, mostly fitted out | `entry_point_matches_a_fine_numerical_propagation` |
//! | correction fit, design samples (480) | rms 0.30 km, max 1.07 km | `plant iip-table` (header of the table file) |
//! | correction fit, check set (120 samples not fitted) | max 0.65 km | `plant iip-table` |
//! | the same over the sweep of `plant iip-check` (+-2 deg, +-5 %, +-20 %) | max 0.37 km | `plant iip-check config/nominal.toml` |
//! | tail-off impulse and the tether's tension until the cut ([`tail_off_dv_mps`]) | 0.6 m/s predicted to about 0.01 m/s: 0.4 km (1 cm/s is 0.42 km at the impact) | nominal SIL runs: 0.25-0.52 km in all |
//! | the one-cycle actuator delay (20 ms more thrust, and 20 ms more tension on the debris after its refresh; not predicted) | 0.005 m/s each: 0.2 km south | included in the SIL figures (AVUM 0.25-0.52, debris 0.10-0.29 km, ideal sensors) |
//! | navigation, ideal sensors | none | |
//! | navigation, realistic sensors: AVUM (IRS + GNSS filter) | 0.1-0.5 km by seed | `config/nominal-sensors.toml`: 0.27, 0.41 km (seed 1), 0.22-0.59 km (seeds 2-6, paper) |
//! | navigation, realistic sensors: debris (probe fixes, 0.05 m/s 1-sigma per axis: 2 km for one fix; smoothed relative velocity, [`crate::navigation::debris::RelativeVelocity`]) | about 0.25 km 1-sigma | `config/nominal-sensors.toml`: 0.55, 0.67 km (seed 1), 0.18-1.10 km (seeds 2-6, paper) |
//! | density (`reentry.density_scale`) or ballistic coefficient unknown to the flight | 10 % of either: about 20 km | not in the IIP: a dispersion |
//!
//! The sensitivity that sets the budget: 1 m/s of velocity at the cut-off moves the impact by
//! about 42 km (`plant iip-check`: 5 % of the delta-v, 13.5 m/s, moves it 570 km).
//!
//! The ballistic arc is flown with the navigation's own gravity model (central term plus J2,
//! [`crate::gravity`]) by a bounded RK4 integration rather than by the Kepler formula: J2's
//! short-period terms move the osculating semi-major axis by about 10 km at 800 km, and at
//! an entry angle of -3 deg a radial error `dr` moves the entry point by `dr / tan(3 deg)`,
//! 19 times as much, far outside the 10 km budget of the IIP (the unit test
//! `j2_matters_for_the_entry_point` measures it). A quick osculating-perigee test keeps the
//! cost at nothing while the orbit cannot reach the entry interface, and an arc that passes
//! its perigee above it stops there (no entry on this pass).
//!
//! Error budget of the arc (tests below, against a 1 s RK4 reference): RK4 at
//! [`ARC_STEP_S`] = 62 s puts the entry point 42-98 m from the reference on the test arcs
//! (37-80 m at 60 s; 62 s saves a step of the longest arcs, the worst cycle's budget; the
//! correction is fitted through this arc, so its error is largely fitted out)
//! (4-6 m at 30 s: the error goes as the fourth power of the step), under 1 % of the 10 km IIP
//! budget; the entry instant is found on the cubic Hermite interpolant of the crossing step
//! (position error about `r w^4 h^4 / 384`, about 10 m at 60 s) to a millimetre of altitude.
//! The altitude is the closed form of [`crate::geodesy::altitude_m`] (1 cm at 120 km). On
//! the Cortex-M4F's soft double an arc costs up to 1.5 M instructions; with the 30 s step,
//! the iterative geodetic height and a full revolution when missing, up to 21 M
//! (firmware/README.md).
//!
//! The paper's IIP assumes "the thrust is stopped immediately" (§5.4). The engine does not
//! stop at once: its tail-off still gives the AVUM an impulse after the cut-off command
//! ([`ParamTable::engine_tail_off_impulse_n_s`], engine data), and with the tether cut at the
//! cut-off (§5.4) the AVUM takes it alone. Nominally 720 N s on 1160 kg, 0.6 m/s retrograde,
//! which moves the AVUM's impact about 28 km uprange: more than the 10 km budget. So the AVUM's
//! IIP is computed from the navigated velocity plus this tail-off increment along the thrust
//! axis ([`tail_off_dv_mps`]), the AVUM mass estimated from the sensed towed acceleration.
//!
//! Rate: called by [`crate::guidance`] on the guidance cycle (1.28 s; the AVUM's and the
//! debris' on consecutive minor cycles, [`crate::schedule`]) and once at the cut-off; on the
//! ground by `plant ignition-target`. Inputs: position and velocity (ECI, m and m/s), sim time
//! (s), the entry altitude (m), the Earth rotation angle at time 0 (rad), the ballistic
//! coefficient (kg/m^2), the correction table. Output ([`Iip`]): geodetic latitude and
//! longitude (WGS-84, rad), impact sim time (s), inertial flight-path angle at the entry
//! interface (rad), pass.
//!
//! [`ParamTable::engine_tail_off_impulse_n_s`]: interfaces::ParamTable::engine_tail_off_impulse_n_s

use interfaces::{IIP_POLY_EXPONENTS, IIP_POLY_TERMS, IIP_POLY_VARS, IipCorrectionTable};

use crate::geodesy::{
    WGS84_A_M, altitude_m, earth_rotation_angle_rad, eci_to_ecef, surface_geodetic_lat_rad,
};
use crate::gravity::{self, MU_M3_S2};
use crate::math::{Vec3, finite3, unit};

/// RK4 step of the ballistic arc, s (error budget in the module doc).
pub const ARC_STEP_S: f64 = 62.0;
/// Steps of the arc at most: 7200 s, more than one revolution at 800 km (100 min).
pub const ARC_MAX_STEPS: u32 = 120;
/// Iterations of the crossing search at most (Illinois false position: superlinear; four
/// iterations reach the tolerance on the test arcs at a 60 s step).
const CROSSING_ITERATIONS: u32 = 16;
/// Altitude tolerance of the crossing, m (a centimetre: 20 cm along the arc at -3 deg, and
/// an iteration fewer than a millimetre on the worst cycle).
const CROSSING_TOLERANCE_M: f64 = 1.0e-2;
/// Margin on the radius under which the altitude is tested, m (the closed-form height differs
/// from `r - R` by under a metre at the entry interface).
const ENTRY_RADIUS_MARGIN_M: f64 = 10.0;
/// An osculating perigee this far above the entry interface cannot reach it: J2's
/// short-period radial terms stay under about 15 km at LEO.
pub const PERIGEE_MARGIN_M: f64 = 30.0e3;

/// Sensed axial acceleration below which the engine is taken as not thrusting and no tail-off
/// is predicted, m/s^2 (a tenth of the towed acceleration of the nominal scenario, 2400 N over
/// 10 t: below it `thrust / a` would exceed ten times the stack's mass).
pub const TAIL_OFF_MIN_ACCEL_MPS2: f64 = 0.025;
/// Smallest AVUM mass a towed acceleration is read as, kg: a mass `thrust / a` that exceeds
/// the debris' by less is not a towed stack but the AVUM thrusting alone (tether slack or cut).
pub const TAIL_OFF_MIN_AVUM_MASS_KG: f64 = 100.0;

/// The velocity the engine's tail-off still gives the AVUM after the cut-off, m/s along the
/// thrust axis: `(impulse - T attached_s) / m_avum`, with the AVUM mass estimated from the
/// sensed axial acceleration `a` of the thrusting AVUM. Towed, the stack accelerates as one
/// body, `a = thrust / (m_avum + m_debris)` (§6.1), so `m_avum = thrust / a - m_debris`, the
/// debris mass being known (§6.2), and the tether pulls the AVUM back along the thrust axis with
/// the tow's tension `T = m_debris a` until it is cut, `attached_s` after the cut-off takes
/// effect (the flight manager cuts it `tether_cut_delay_s` later, on a later minor cycle: at
/// least one cycle): the stretched tether keeps that tension for the few tens of ms, a small
/// part of the quarter period of its axial mode (about 1 s), so `T attached_s` is what the
/// AVUM loses to the debris (nominally 42 N s of the 720: 0.036 m/s, 1.5 km at the impact).
/// If `thrust / a` does not exceed the debris mass by [`TAIL_OFF_MIN_AVUM_MASS_KG`], the AVUM
/// thrusts alone: `m_avum = thrust / a`, no tension. Zero when the engine is not thrusting
/// (`a` below [`TAIL_OFF_MIN_ACCEL_MPS2`]) or an input is not finite.
pub fn tail_off_dv_mps(
    impulse_n_s: f64,
    thrust_n: f64,
    debris_mass_kg: f64,
    axial_accel_mps2: f64,
    attached_s: f64,
) -> f64 {
    // Written so that NaN gives no increment.
    if !(axial_accel_mps2 >= TAIL_OFF_MIN_ACCEL_MPS2
        && thrust_n > 0.0
        && impulse_n_s > 0.0
        && debris_mass_kg >= 0.0
        && attached_s >= 0.0)
    {
        return 0.0;
    }
    let stack_kg = thrust_n / axial_accel_mps2;
    let (avum_kg, tension_n_s) = if stack_kg - debris_mass_kg >= TAIL_OFF_MIN_AVUM_MASS_KG {
        (
            stack_kg - debris_mass_kg,
            debris_mass_kg * axial_accel_mps2 * attached_s,
        )
    } else {
        (stack_kg, 0.0)
    };
    let dv = (impulse_n_s - tension_n_s) / avum_kg;
    if dv.is_finite() { dv } else { 0.0 }
}

/// How long the tether stays on after the cut-off, s, for [`tail_off_dv_mps`]: the flight
/// manager cuts it on the first minor cycle at least `tether_cut_delay_s` after the cut-off,
/// and never on the cut-off cycle itself.
pub fn tether_attached_s(tether_cut_delay_s: f64, minor_cycle_s: f64) -> f64 {
    if !(minor_cycle_s > 0.0 && tether_cut_delay_s >= 0.0) {
        return 0.0;
    }
    libm::ceil(tether_cut_delay_s / minor_cycle_s).max(1.0) * minor_cycle_s
}

/// Why no IIP could be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IipError {
    /// State not finite or degenerate.
    NonFinite,
    /// The body is already below the entry interface.
    BelowEntry,
    /// The arc does not reach the entry interface before its perigee (or within
    /// [`ARC_MAX_STEPS`]).
    NoEntry,
}

/// The entry-interface crossing of the ballistic arc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntryPoint {
    /// Position at the crossing, ECI, m.
    pub pos_eci_m: Vec3,
    /// Velocity at the crossing, ECI, m/s.
    pub vel_eci_mps: Vec3,
    /// Time from the state to the crossing, s.
    pub time_of_flight_s: f64,
    /// Inertial flight-path angle at the crossing, rad (negative: descending).
    pub fpa_rad: f64,
}

/// An impact point prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iip {
    /// Geodetic latitude, rad.
    pub lat_rad: f64,
    /// Longitude, rad.
    pub lon_rad: f64,
    /// Predicted impact, sim time, s.
    pub t_impact_s: f64,
    /// Inertial flight-path angle at the entry interface, rad.
    pub entry_fpa_rad: f64,
    /// The body moves southward on its ground track at the impact.
    pub descending: bool,
    /// The entry lies in the domain of the correction ([`in_domain`]): only then is the
    /// impact point worth acting on (cut-off, ignition, rule of last resort).
    pub in_domain: bool,
}

/// What the IIP needs besides the state.
#[derive(Debug, Clone, Copy)]
pub struct IipConfig<'a> {
    /// Atmospheric range correction (§5.4).
    pub table: &'a IipCorrectionTable,
    /// Entry interface above the ellipsoid, m.
    pub entry_alt_m: f64,
    /// Earth rotation angle at sim time 0, rad.
    pub era_t0_rad: f64,
    /// Ballistic coefficient of the body, kg/m^2.
    pub ballistic_coeff_kg_m2: f64,
}

type State = (Vec3, Vec3);

fn deriv(s: &State) -> Result<State, IipError> {
    let a = gravity::accel_eci(&s.0).map_err(|_| IipError::NonFinite)?;
    Ok((s.1, a))
}

fn rk4(s: &State, h: f64) -> Result<State, IipError> {
    let add = |a: &State, k: &State, f: f64| (a.0 + k.0 * f, a.1 + k.1 * f);
    let k1 = deriv(s)?;
    let k2 = deriv(&add(s, &k1, 0.5 * h))?;
    let k3 = deriv(&add(s, &k2, 0.5 * h))?;
    let k4 = deriv(&add(s, &k3, h))?;
    let w = h / 6.0;
    Ok((
        s.0 + (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * w,
        s.1 + (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * w,
    ))
}

/// Cubic Hermite interpolation of the step `a` to `b` of length `h` at `x` in [0, 1].
fn hermite(a: &State, b: &State, h: f64, x: f64) -> State {
    let x2 = x * x;
    let x3 = x2 * x;
    let h00 = 2.0 * x3 - 3.0 * x2 + 1.0;
    let h10 = x3 - 2.0 * x2 + x;
    let h01 = -2.0 * x3 + 3.0 * x2;
    let h11 = x3 - x2;
    let pos = a.0 * h00 + a.1 * (h10 * h) + b.0 * h01 + b.1 * (h11 * h);
    // d/dx of each basis, over h.
    let d00 = 6.0 * x2 - 6.0 * x;
    let d10 = 3.0 * x2 - 4.0 * x + 1.0;
    let d01 = -6.0 * x2 + 6.0 * x;
    let d11 = 3.0 * x2 - 2.0 * x;
    let vel = a.0 * (d00 / h) + a.1 * d10 + b.0 * (d01 / h) + b.1 * d11;
    (pos, vel)
}

/// The fraction `x` in [0, 1] of the step `a` to `b` at which the Hermite interpolant crosses
/// `entry_alt_m`, given `altitude(a) >= entry > altitude(b)`: Illinois false position, bracket
/// kept, bounded iterations.
fn crossing_fraction(a: &State, b: &State, entry_alt_m: f64) -> f64 {
    let f = |x: f64| altitude_m(&hermite(a, b, ARC_STEP_S, x).0) - entry_alt_m;
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut f_lo, mut f_hi) = (f(lo), f(hi));
    let mut side = 0_i8;
    let mut x = 1.0;
    for _ in 0..CROSSING_ITERATIONS {
        let denom = f_lo - f_hi;
        x = if denom > 0.0 {
            (lo * -f_hi + hi * f_lo) / denom
        } else {
            0.5 * (lo + hi)
        };
        let fx = f(x);
        if fx.is_nan() || fx.abs() <= CROSSING_TOLERANCE_M {
            break;
        }
        if fx > 0.0 {
            lo = x;
            f_lo = fx;
            if side > 0 {
                f_hi *= 0.5;
            }
            side = 1;
        } else {
            hi = x;
            f_hi = fx;
            if side < 0 {
                f_lo *= 0.5;
            }
            side = -1;
        }
    }
    x.clamp(0.0, 1.0)
}

/// Altitude of the osculating perigee above the WGS-84 ellipsoid, m: the perigee radius along
/// the eccentricity vector (on a near-circular orbit, whose perigee direction is ill defined,
/// along the position), `None` if not on a closed orbit. What the rule of last resort reads
/// "stopping keeps the stack in orbit" by ([`interfaces::ParamTable::safe_perigee_alt_m`]);
/// the judge classifies a body left in orbit by the same quantity
/// (`plant::sim::reentry::perigee_altitude_m`).
pub fn perigee_altitude_m(r: &Vec3, v: &Vec3) -> Option<f64> {
    let h = r.cross(v);
    let e = v.cross(&h) / MU_M3_S2 - unit(r)?;
    let e_norm = e.norm();
    if e_norm.partial_cmp(&1.0) != Some(core::cmp::Ordering::Less) {
        return None;
    }
    let rp = h.norm_squared() / MU_M3_S2 / (1.0 + e_norm);
    // Below 1e-6 the direction of e is noise: the orbit is a circle of radius rp anyway.
    let dir = if e_norm > 1.0e-6 {
        e / e_norm
    } else {
        unit(r)?
    };
    let alt = altitude_m(&(dir * rp));
    alt.is_finite().then_some(alt)
}

/// Osculating perigee radius, m (`None` if not on a closed orbit).
fn perigee_radius_m(r: &Vec3, v: &Vec3) -> Option<f64> {
    let h = r.cross(v);
    let e = v.cross(&h) / MU_M3_S2 - unit(r)?;
    let e_norm = e.norm();
    // NaN is not below 1 either.
    if e_norm.partial_cmp(&1.0) != Some(core::cmp::Ordering::Less) {
        return None;
    }
    Some(h.norm_squared() / MU_M3_S2 / (1.0 + e_norm))
}

/// The ballistic arc from `(r, v)` to its first downward crossing of `entry_alt_m` above
/// the WGS-84 ellipsoid.
pub fn entry_point(r: &Vec3, v: &Vec3, entry_alt_m: f64) -> Result<EntryPoint, IipError> {
    if !(finite3(r) && finite3(v)) {
        return Err(IipError::NonFinite);
    }
    if altitude_m(r) < entry_alt_m {
        return Err(IipError::BelowEntry);
    }
    let rp = perigee_radius_m(r, v).ok_or(IipError::NoEntry)?;
    if rp > WGS84_A_M + entry_alt_m + PERIGEE_MARGIN_M {
        return Err(IipError::NoEntry);
    }
    // Only below this radius can the altitude be under the entry interface (the ellipsoid's
    // radius is at most `a`; the closed-form height is within 1e-5 of `r - R`).
    let r_test_m = WGS84_A_M + entry_alt_m + ENTRY_RADIUS_MARGIN_M;
    let r_test2 = r_test_m * r_test_m;
    let mut a: State = (*r, *v);
    let mut t = 0.0;
    for _ in 0..ARC_MAX_STEPS {
        let b = rk4(&a, ARC_STEP_S)?;
        if b.0.norm_squared() < r_test2 && altitude_m(&b.0) < entry_alt_m {
            let x = crossing_fraction(&a, &b, entry_alt_m);
            let (pos, vel) = hermite(&a, &b, ARC_STEP_S, x);
            let sin_fpa = pos.dot(&vel) / (pos.norm() * vel.norm());
            let fpa_rad = libm::asin(sin_fpa.clamp(-1.0, 1.0));
            return Ok(EntryPoint {
                pos_eci_m: pos,
                vel_eci_mps: vel,
                time_of_flight_s: t + x * ARC_STEP_S,
                fpa_rad,
            });
        }
        // Past the perigee without crossing: the arc climbs again, no entry on this pass.
        if a.0.dot(&a.1) < 0.0 && b.0.dot(&b.1) >= 0.0 {
            return Err(IipError::NoEntry);
        }
        a = b;
        t += ARC_STEP_S;
    }
    Err(IipError::NoEntry)
}

/// Entry angle used in `-1 / fpa` at most, rad (the arc only returns descending crossings;
/// this keeps a grazing one finite).
const FPA_MAX_RAD: f64 = -1.0e-3;

/// The variables of the atmospheric correction at an entry point (units and order of
/// [`IIP_POLY_VARS`]): `-1 / fpa`, inertial speed squared, `ln(bc)`, `z / r` (sine of the geocentric
/// latitude: geometry only, no geodetic quantity enters) and the north component of the unit
/// along-track direction.
pub fn correction_variables(ei: &EntryPoint, bc_kg_m2: f64) -> Option<[f64; IIP_POLY_VARS]> {
    // Two square roots and two divisions (soft double on the Cortex-M4F): the north component
    // of `along = n x u` with `n = h / |h|`, `u = r / |r|` is `(h x r).z / (|h| |r|)`.
    let (r, v) = (&ei.pos_eci_m, &ei.vel_eci_mps);
    let r2 = r.norm_squared();
    let h = r.cross(v);
    let inv_r = 1.0 / libm::sqrt(r2);
    let inv_hr = 1.0 / libm::sqrt(h.norm_squared() * r2);
    let x = [
        -1.0 / ei.fpa_rad.min(FPA_MAX_RAD),
        v.norm_squared(),
        libm::log(bc_kg_m2.max(1.0)),
        r.z * inv_r,
        h.cross(r).z * inv_hr,
    ];
    x.iter().all(|x| x.is_finite()).then_some(x)
}

/// The monomials of [`IIP_POLY_EXPONENTS`] at the variables `x` (of
/// [`correction_variables`]), normalized by the table's design box and held in it, except
/// the linear term of `-1 / fpa`, which goes on outside it: the range grows about as
/// `-1 / fpa` (DESIGN §8), so a shallower arc than the box's still lands further, not at
/// the box's edge. The ground design fits the same monomials.
pub fn correction_terms(
    table: &IipCorrectionTable,
    x: &[f64; IIP_POLY_VARS],
) -> [f64; IIP_POLY_TERMS] {
    // powers[k][p] = xi_k^p, p = 0..3.
    let mut powers = [[1.0; 4]; IIP_POLY_VARS];
    let mut free0 = 0.0;
    for (k, pk) in powers.iter_mut().enumerate() {
        let (c, s) = (
            table.centre.get(k).copied().unwrap_or(0.0),
            table.inv_half_width.get(k).copied().unwrap_or(1.0),
        );
        let xi = (x.get(k).copied().unwrap_or(0.0) - c) * s;
        if k == 0 {
            free0 = xi;
        }
        let held = xi.clamp(-1.0, 1.0);
        pk[1] = held;
        pk[2] = held * held;
        pk[3] = pk[2] * held;
    }
    let mut out = [0.0; IIP_POLY_TERMS];
    for (o, e) in out.iter_mut().zip(IIP_POLY_EXPONENTS.iter()) {
        if *e == [1, 0, 0, 0, 0] {
            *o = free0;
            continue;
        }
        // Only the variables the term has (a soft-double multiply costs on the Cortex-M4F).
        let mut m = 1.0;
        for (pk, &ek) in powers.iter().zip(e.iter()) {
            if ek != 0 {
                m *= pk.get(usize::from(ek)).copied().unwrap_or(0.0);
            }
        }
        *o = m;
    }
    out
}

/// How far the variables `x` (of [`correction_variables`]) lie beyond the table's design box,
/// normalized units: `max_k |xi_k| - 1` (negative inside the box).
pub fn domain_excursion(table: &IipCorrectionTable, x: &[f64; IIP_POLY_VARS]) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for (k, xk) in x.iter().enumerate() {
        let (c, s) = (
            table.centre.get(k).copied().unwrap_or(0.0),
            table.inv_half_width.get(k).copied().unwrap_or(1.0),
        );
        let d = libm::fabs((xk - c) * s);
        // NaN propagates (`f64::max` would drop it).
        if d > worst || d.is_nan() {
            worst = d;
        }
    }
    worst - 1.0
}

/// The variables `x` lie in the domain where the table's correction is valid: the design box
/// and the table's `domain_margin` beyond it. Written so that NaN is outside.
pub fn in_domain(table: &IipCorrectionTable, x: &[f64; IIP_POLY_VARS]) -> bool {
    domain_excursion(table, x) <= table.domain_margin
}

/// The atmospheric correction `(downrange_rad, crossrange_rad, flight_time_s)` at the
/// variables `x` of [`correction_variables`]: the table's three polynomials.
pub fn correction(table: &IipCorrectionTable, x: &[f64; IIP_POLY_VARS]) -> (f64, f64, f64) {
    let m = correction_terms(table, x);
    let dot = |c: &[f64; IIP_POLY_TERMS]| c.iter().zip(m.iter()).fold(0.0, |s, (a, b)| s + a * b);
    (
        dot(&table.downrange_rad),
        dot(&table.crossrange_rad),
        dot(&table.flight_time_s),
    )
}

/// The IIP of a body at `(r, v)` at sim time `t_s`.
pub fn predict(r: &Vec3, v: &Vec3, t_s: f64, cfg: &IipConfig<'_>) -> Result<Iip, IipError> {
    let ei = entry_point(r, v, cfg.entry_alt_m)?;
    let x = correction_variables(&ei, cfg.ballistic_coeff_kg_m2).ok_or(IipError::NonFinite)?;
    let (down, cross, dt_atm) = correction(cfg.table, &x);
    let u = unit(&ei.pos_eci_m).ok_or(IipError::NonFinite)?;
    let n = unit(&ei.pos_eci_m.cross(&ei.vel_eci_mps)).ok_or(IipError::NonFinite)?;
    let along = n.cross(&u);
    let u_down = u * crate::trig::cos(down) + along * crate::trig::sin(down);
    let u_imp = unit(&(u_down * crate::trig::cos(cross) + n * crate::trig::sin(cross)))
        .ok_or(IipError::NonFinite)?;
    let t_impact_s = t_s + ei.time_of_flight_s + dt_atm;
    let ecef = eci_to_ecef(&u_imp, earth_rotation_angle_rad(cfg.era_t0_rad, t_impact_s));
    let motion = n.cross(&u_imp);
    let iip = Iip {
        lat_rad: surface_geodetic_lat_rad(&u_imp),
        lon_rad: libm::atan2(ecef.y, ecef.x),
        t_impact_s,
        entry_fpa_rad: ei.fpa_rad,
        descending: motion.z < 0.0,
        in_domain: in_domain(cfg.table, &x),
    };
    if iip.lat_rad.is_finite() && iip.lon_rad.is_finite() && iip.t_impact_s.is_finite() {
        Ok(iip)
    } else {
        Err(IipError::NonFinite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geodesy::WGS84_F;
    use crate::gravity::RE_M;
    use crate::math::rotate_about;

    /// A state on an 800 km circular orbit of inclination 98.6 deg at argument of latitude
    /// `u_rad`, after an impulsive retrograde `dv_mps`.
    fn deorbit_state(u_rad: f64, dv_mps: f64) -> (Vec3, Vec3) {
        let r0 = RE_M + 800.0e3;
        let v0 = libm::sqrt(MU_M3_S2 / r0);
        let inc = 98.6_f64.to_radians();
        let n = rotate_about(&Vec3::z(), &Vec3::x(), -inc);
        let r = rotate_about(&Vec3::new(r0, 0.0, 0.0), &n, u_rad);
        let v = n.cross(&r).normalize() * (v0 - dv_mps);
        (r, v)
    }

    /// Reference: RK4 at 1 s (an independent step) to the crossing, found by linear
    /// interpolation of the altitude on the last step (1 s steps: error in mm).
    fn reference_entry(r: &Vec3, v: &Vec3, alt: f64) -> (Vec3, f64) {
        let mut s = (*r, *v);
        let mut t = 0.0;
        loop {
            let n = rk4(&s, 1.0).unwrap();
            let (h0, h1) = (altitude_m(&s.0), altitude_m(&n.0));
            if h1 < alt {
                let x = (h0 - alt) / (h0 - h1);
                return (s.0 + (n.0 - s.0) * x, t + x);
            }
            s = n;
            t += 1.0;
            assert!(t < 10_000.0);
        }
    }

    #[test]
    fn entry_point_matches_a_fine_numerical_propagation() {
        // Several de-orbit states: early and late in the arc, steep and shallow.
        for &(u_deg, dv) in &[(0.0, 250.0), (40.0, 270.0), (100.0, 300.0), (200.0, 220.0)] {
            let (r, v) = deorbit_state(f64::to_radians(u_deg), dv);
            let ei = entry_point(&r, &v, 120.0e3).unwrap();
            let (p_ref, t_ref) = reference_entry(&r, &v, 120.0e3);
            let err = (ei.pos_eci_m - p_ref).norm();
            std::println!(
                "u {u_deg} dv {dv}: entry {err:.2} m, {:.4} s from the 1 s reference",
                ei.time_of_flight_s - t_ref
            );
            // Budget (module doc): well under 100 m; the reference itself is good to ~1 m.
            assert!(err < 100.0, "u {u_deg} dv {dv}: {err} m");
            assert!((ei.time_of_flight_s - t_ref).abs() < 0.05);
            assert!(ei.fpa_rad < -0.01 && ei.fpa_rad > -0.12, "{}", ei.fpa_rad);
        }
    }

    #[test]
    fn no_entry_from_a_circular_orbit_and_none_below_it() {
        let (r, v) = deorbit_state(0.3, 0.0);
        assert_eq!(entry_point(&r, &v, 120.0e3), Err(IipError::NoEntry));
        let low = Vec3::new(RE_M + 100.0e3, 0.0, 0.0);
        assert_eq!(
            entry_point(&low, &Vec3::new(0.0, 7.8e3, 0.0), 120.0e3),
            Err(IipError::BelowEntry)
        );
        let nan = Vec3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(entry_point(&nan, &v, 120.0e3), Err(IipError::NonFinite));
    }

    #[test]
    fn j2_matters_for_the_entry_point() {
        // The same arc under the central term only: how far a Kepler formula would be.
        let (r, v) = deorbit_state(0.5, 270.0);
        let ei = entry_point(&r, &v, 120.0e3).unwrap();
        let mut s = (r, v);
        let mut t = 0.0;
        let kepler = loop {
            let step = |s: &State| -> State { (s.1, -s.0 * (MU_M3_S2 / s.0.norm().powi(3))) };
            let add = |a: &State, k: &State, f: f64| (a.0 + k.0 * f, a.1 + k.1 * f);
            let k1 = step(&s);
            let k2 = step(&add(&s, &k1, 0.5));
            let k3 = step(&add(&s, &k2, 0.5));
            let k4 = step(&add(&s, &k3, 1.0));
            let n = (
                s.0 + (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) / 6.0,
                s.1 + (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) / 6.0,
            );
            if altitude_m(&n.0) < 120.0e3 {
                break n.0;
            }
            s = n;
            t += 1.0;
            assert!(t < 10_000.0);
        };
        let d_km = (kepler - ei.pos_eci_m).norm() / 1e3;
        std::println!("Kepler vs J2 entry point: {d_km:.1} km");
        assert!(d_km > 10.0, "J2 moves the entry point by {d_km} km");
    }

    fn table_with(down: f64, cross: f64, dt: f64) -> IipCorrectionTable {
        let mut t = IipCorrectionTable::zero();
        t.downrange_rad[0] = down;
        t.crossrange_rad[0] = cross;
        t.flight_time_s[0] = dt;
        t
    }

    #[test]
    fn tail_off_increment_from_the_towed_acceleration() {
        // Nominal cut-off: 1163 kg AVUM towing 8000 kg at 2400 N.
        let a = 2400.0 / (1163.0 + 8000.0);
        let dv = tail_off_dv_mps(720.0, 2400.0, 8000.0, a, 0.0);
        assert!((dv - 720.0 / 1163.0).abs() < 1e-9, "{dv}");
        // One 20 ms cycle attached: the tow's tension takes 8000 a 0.02 N s of it.
        let attached = tail_off_dv_mps(720.0, 2400.0, 8000.0, a, 0.02);
        assert!((attached - (720.0 - 8000.0 * a * 0.02) / 1163.0).abs() < 1e-9);
        assert_eq!(tether_attached_s(0.0, 0.02), 0.02);
        assert!((tether_attached_s(0.05, 0.02) - 0.06).abs() < 1e-12);
        // A 1 % error on the sensed acceleration: 8 % on the AVUM mass, 0.05 m/s.
        let dv_err = tail_off_dv_mps(720.0, 2400.0, 8000.0, a * 1.01, 0.0) - dv;
        assert!(dv_err.abs() < 0.06, "{dv_err}");
        // The AVUM alone (tether slack): its own mass, no tension.
        let alone = tail_off_dv_mps(720.0, 2400.0, 8000.0, 2400.0 / 1163.0, 0.02);
        assert!((alone - 720.0 / 1163.0).abs() < 1e-9, "{alone}");
        // Not thrusting, no impulse, non-finite: nothing.
        assert_eq!(tail_off_dv_mps(720.0, 2400.0, 8000.0, 0.0, 0.0), 0.0);
        assert_eq!(tail_off_dv_mps(0.0, 2400.0, 8000.0, a, 0.0), 0.0);
        assert_eq!(tail_off_dv_mps(720.0, 2400.0, 8000.0, f64::NAN, 0.0), 0.0);
        assert_eq!(tail_off_dv_mps(f64::INFINITY, 2400.0, 8000.0, a, 0.0), 0.0);
    }

    #[test]
    fn correction_holds_the_box_but_extends_linearly_in_one_over_fpa() {
        let mut t = IipCorrectionTable::zero();
        t.centre = [20.0, 7600.0, 5.0, -0.7, -0.6];
        t.inv_half_width = [0.2, 0.02, 2.0, 10.0, 10.0];
        // downrange = 0.3 + 0.1 xi0 + 0.02 xi0^2 + 0.01 xi2.
        let idx = |e: [u8; 5]| IIP_POLY_EXPONENTS.iter().position(|x| *x == e).unwrap();
        t.downrange_rad[0] = 0.3;
        t.downrange_rad[idx([1, 0, 0, 0, 0])] = 0.1;
        t.downrange_rad[idx([2, 0, 0, 0, 0])] = 0.02;
        t.downrange_rad[idx([0, 0, 1, 0, 0])] = 0.01;
        let at = |x0: f64, x2: f64| correction(&t, &[x0, 7600.0, x2, -0.7, -0.6]).0;
        assert!((at(20.0, 5.0) - 0.3).abs() < 1e-15);
        assert!((at(22.5, 5.25) - (0.3 + 0.05 + 0.005 + 0.005)).abs() < 1e-15);
        // Beyond the box: xi2 held at 1, xi0^2 held at 1, the linear xi0 term goes on.
        assert!((at(35.0, 9.0) - (0.3 + 0.3 + 0.02 + 0.01)).abs() < 1e-15);
        // Every term of the list is a distinct monomial.
        for (i, a) in IIP_POLY_EXPONENTS.iter().enumerate() {
            assert!(IIP_POLY_EXPONENTS[..i].iter().all(|b| b != a));
            assert!(a.iter().all(|&e| e <= 3));
        }
    }

    #[test]
    fn the_domain_is_the_box_and_its_margin_and_nothing_beyond() {
        let mut t = IipCorrectionTable::zero();
        t.centre = [20.0, 6.3e7, 5.0, -0.7, -0.6];
        t.inv_half_width = [0.25, 1.0e-6, 2.0, 10.0, 10.0];
        t.domain_margin = 0.1;
        let centre = t.centre;
        assert!(in_domain(&t, &centre));
        assert!(domain_excursion(&t, &centre) < -0.99);
        // Each variable at the domain's edge (1.1 half-widths out) is in, just past it out,
        // on either side.
        for k in 0..IIP_POLY_VARS {
            let half = 1.0 / t.inv_half_width[k];
            for sign in [-1.0, 1.0] {
                let mut x = centre;
                x[k] = centre[k] + sign * 1.1 * half * (1.0 - 1e-12);
                assert!(in_domain(&t, &x), "var {k} sign {sign}: edge");
                x[k] = centre[k] + sign * 1.1 * half * (1.0 + 1e-9);
                assert!(!in_domain(&t, &x), "var {k} sign {sign}: past the edge");
            }
        }
        // A grazing arc: -1/fpa 5 half-widths out (-1.3 deg where the box ends at -3.5 deg).
        let mut grazing = centre;
        grazing[0] = 45.0;
        assert!(!in_domain(&t, &grazing));
        assert!((domain_excursion(&t, &grazing) - 5.25).abs() < 1e-12);
        // NaN is outside.
        let mut nan = centre;
        nan[3] = f64::NAN;
        assert!(!in_domain(&t, &nan));
        // The zero table's explicit rule: no domain to leave.
        assert!(in_domain(&IipCorrectionTable::zero(), &grazing));
    }

    #[test]
    fn predict_says_whether_its_entry_is_in_the_domain() {
        let (r, v) = deorbit_state(0.0, 270.0);
        let ei = entry_point(&r, &v, 120.0e3).unwrap();
        let x = correction_variables(&ei, 100.0).unwrap();
        // A box about this very entry, and one that ends short of its entry angle.
        let mut t = IipCorrectionTable::zero();
        t.centre = x;
        t.inv_half_width = x.map(|xk| 1.0 / (0.05 * libm::fabs(xk)).max(1e-3));
        t.domain_margin = 0.1;
        let cfg = |t| IipConfig {
            table: t,
            entry_alt_m: 120.0e3,
            era_t0_rad: 0.0,
            ballistic_coeff_kg_m2: 100.0,
        };
        assert!(predict(&r, &v, 0.0, &cfg(&t)).unwrap().in_domain);
        let mut shifted = t;
        shifted.centre[0] = x[0] * 0.8;
        assert!(!predict(&r, &v, 0.0, &cfg(&shifted)).unwrap().in_domain);
    }

    #[test]
    fn perigee_altitude_is_above_the_ellipsoid_under_the_perigee() {
        // 800 km circular after a retrograde impulse at argument of latitude 0: the perigee
        // half a revolution on, over the equator at 98.6 deg of inclination.
        let (r, v) = deorbit_state(0.0, 0.0);
        let h = perigee_altitude_m(&r, &v).unwrap();
        assert!((h - (RE_M + 800.0e3 - WGS84_A_M)).abs() < 1.0, "{h}");
        let (r, v) = deorbit_state(0.0, 200.0);
        let rp = perigee_radius_m(&r, &v).unwrap();
        let h = perigee_altitude_m(&r, &v).unwrap();
        // The perigee point is opposite the burn, on the equator: altitude over the
        // equatorial radius.
        assert!((h - (rp - WGS84_A_M)).abs() < 10.0, "{h} {rp}");
        assert!(h > 50.0e3 && h < 150.0e3, "{h}");
        // Hyperbolic or not finite: none.
        assert_eq!(perigee_altitude_m(&r, &(v * 2.0)), None);
        assert_eq!(perigee_altitude_m(&Vec3::new(f64::NAN, 0.0, 0.0), &v), None);
    }

    #[test]
    fn impact_point_applies_the_correction_and_the_earth_rotation() {
        let (r, v) = deorbit_state(0.0, 270.0);
        let zero = table_with(0.0, 0.0, 0.0);
        let cfg = |t| IipConfig {
            table: t,
            entry_alt_m: 120.0e3,
            era_t0_rad: 0.0,
            ballistic_coeff_kg_m2: 100.0,
        };
        let ei = entry_point(&r, &v, 120.0e3).unwrap();
        let k = predict(&r, &v, 0.0, &cfg(&zero)).unwrap();
        let u = ei.pos_eci_m.normalize();
        assert!((k.lat_rad - surface_geodetic_lat_rad(&u)).abs() < 1e-12);
        let lon_expected =
            libm::atan2(u.y, u.x) - crate::geodesy::OMEGA_EARTH_RAD_S * ei.time_of_flight_s;
        let dlon = libm::remainder(k.lon_rad - lon_expected, core::f64::consts::TAU);
        assert!(dlon.abs() < 1e-9, "{dlon}");
        // 10 degrees further along the arc, 100 s later.
        let ten = f64::to_radians(10.0);
        let shifted = table_with(ten, 0.0, 100.0);
        let c = predict(&r, &v, 0.0, &cfg(&shifted)).unwrap();
        let n = ei.pos_eci_m.cross(&ei.vel_eci_mps).normalize();
        let u2 = rotate_about(&u, &n, ten);
        assert!((c.lat_rad - surface_geodetic_lat_rad(&u2)).abs() < 1e-9);
        assert!((c.t_impact_s - k.t_impact_s - 100.0).abs() < 1e-9);
        // Geodetic, not geocentric: differs by up to f rad at 45 deg.
        let _ = WGS84_F;
    }
}
