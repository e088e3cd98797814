//! The integration-step rule (DESIGN §10, §2) that every scenario must pass: checked when a
//! scenario is loaded, and printed mode by mode by `plant check` ([`crate::ground::check`]).
//!
//! The rule ([`stability`]): every mode the plant integrates with its explicit RK4 must have
//! `h |lambda| <= ACCURACY_LIMIT` (0.5) at the integration step `h`, where `|lambda|` is the
//! largest eigenvalue magnitude of the mode (its natural frequency when underdamped, its fast
//! root `omega (zeta + sqrt(zeta^2 - 1))` when overdamped). RK4 is *stable* up to
//! `h |lambda| = 2 sqrt 2 = 2.83` on the imaginary axis (2.79 on the real one), but far from
//! accurate there. At `h omega = 0.5` the amplification factor of an undamped mode,
//! `|R(i y)|^2 = 1 - y^6/72 + y^8/576`, loses 1.05e-4 of amplitude per step: an artificial
//! damping ratio of 2.1e-4, 0.4 % of the smallest physical damping in the plant (the tether's
//! 5 %); its phase lags 2.4e-4 rad per step (about `y^5/120`), a frequency 5e-4 low. At
//! `h omega = 1` the artificial damping would be 6.1e-3, 12 % of the tether's: too much for the
//! axial mode whose damping the bench is meant to show. The nominal's fastest mode is the TVC
//! actuator, `25 rad/s x 0.01 s = 0.25`.
//!
//! Modes and who sets them (the scenario key an error names, with its largest or smallest stable
//! value for the step, and the largest step for the scenario as it is):
//! - the tether's axial mode `omega = sqrt(k / m_r)`, `k = EA / L`, on the reduced mass of the
//!   two bodies, fastest at depletion (`tether.axial_stiffness_n`, largest);
//! - the TVC actuator, second order (`tvc.natural_freq_rad_s`, largest);
//! - the pendulum modes of Eq. 6-7, `omega_1^2 = F eps l1 / J1`, `omega_2^2 = F eps l2 / J2`,
//!   `eps = m2 / (m1 + m2)`, at ignition and at depletion (`avum.inertia_pitch_kg_m2`,
//!   `avum.inertia_pitch_dry_kg_m2`, `debris.inertia_pitch_kg_m2`, smallest);
//! - a lumped tether's bead chain: its highest mode `2 sqrt(k_s / m_b) sin(N pi / 2(N + 1))`
//!   (`N` beads of `rho L / (N + 1)`, segments of `EA / (L / (N + 1))`) and its Kelvin-Voigt
//!   root are far above anything of interest; the plant lowers its step to keep them stable
//!   ([`TetherModel::stable_step_s`]), and the rule above applies at that lowered step. It is
//!   refused only when that step falls under [`MIN_STEP_S`] (`tether.beads`, largest).
//!
//! The engine's build-up and tail-off lags are advanced in closed form
//! ([`crate::sim::dynamics::world::EngineLag`]): exact for any time constant, so not limited.

use std::fmt;

use super::Scenario;
use crate::sim::dynamics::tether::TetherModel;

/// Largest `h |lambda|` allowed for a mode integrated by RK4 (accuracy; see the module header).
pub const ACCURACY_LIMIT: f64 = 0.5;
/// `h |lambda|` at which RK4 turns unstable on the imaginary axis, `2 sqrt 2`.
pub const RK4_STABILITY_LIMIT: f64 = 2.828;
/// Smallest step the plant may be driven to by a lumped tether, s: 2000 RK4 steps per 20 ms
/// minor cycle, a run about 14 times slower than the nominal lumped one (1.4e-4 s, 35 times
/// real time) and no longer a bench one waits for.
pub const MIN_STEP_S: f64 = 1e-5;
/// Rounding allowance on the limits (a TVC at 50 rad/s and a 10 ms step is exactly at 0.5).
const SLACK: f64 = 1e-9;

/// Whether an error bounds its key from above or from below.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The value must not exceed the bound.
    Largest,
    /// The value must not fall below the bound.
    Smallest,
}

/// A mode of the plant against the integration step.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// What it is, e.g. `tether axial mode at depletion`.
    pub name: String,
    /// The scenario key that sets it, as written.
    pub key: &'static str,
    /// How that key is bounded.
    pub bound: Bound,
    /// Natural frequency, rad/s.
    pub natural_freq_rad_s: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Largest eigenvalue magnitude, 1/s.
    pub eigen_magnitude_per_s: f64,
    /// The step it is integrated at times that magnitude.
    pub h_lambda: f64,
}

/// A first-order lag of the plant and how it is integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct Lag {
    /// What it is.
    pub name: &'static str,
    /// Its scenario key.
    pub key: &'static str,
    /// Time constant, s.
    pub time_constant_s: f64,
    /// How it is advanced, e.g. `exact (closed form)`.
    pub handling: &'static str,
}

/// The modes and lags of a scenario against its integration step, when all pass.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityReport {
    /// `run.integrator_max_step_s`, s.
    pub max_step_s: f64,
    /// The step the plant integrates at (lowered by a lumped tether), s.
    pub step_s: f64,
    /// Why the step is lower than `max_step_s`, if it is.
    pub step_reduced_by: Option<String>,
    /// The modes integrated by RK4, fastest first.
    pub modes: Vec<Mode>,
    /// First-order lags.
    pub lags: Vec<Lag>,
    /// The largest `run.integrator_max_step_s` all modes would pass at, s.
    pub largest_step_s: f64,
}

impl StabilityReport {
    /// The fastest mode.
    pub fn fastest(&self) -> Option<&Mode> {
        self.modes.first()
    }
}

/// A scenario whose integration step is too long for one of its modes.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityError {
    /// The scenario key refused, as written (`tether.axial_stiffness_n`).
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// Its unit.
    pub unit: &'static str,
    /// Why, with the numbers.
    pub reason: String,
    /// Largest (or smallest, see `bound`) value of `key` that passes with everything else as it
    /// is; `None` when no value does.
    pub stable_value: Option<f64>,
    /// Which way `key` is bounded.
    pub bound: Bound,
    /// The largest `run.integrator_max_step_s` that passes with everything else as it is, s
    /// (`None` when the step is not what limits, as for the lumped tether's floor).
    pub largest_step_s: Option<f64>,
}

impl fmt::Display for StabilityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.reason)?;
        let which = match self.bound {
            Bound::Largest => "largest",
            Bound::Smallest => "smallest",
        };
        match self.stable_value {
            Some(v) => write!(
                f,
                "; {which} {} for this step: {v:.4e} {}",
                self.key, self.unit
            )?,
            None => write!(f, "; no value of {} alone passes", self.key)?,
        }
        if let Some(h) = self.largest_step_s {
            write!(f, ", or run.integrator_max_step_s <= {h:.4e} s")?;
        }
        Ok(())
    }
}

impl std::error::Error for StabilityError {}

/// Largest eigenvalue magnitude of `x'' + 2 zeta omega x' + omega^2 x = 0`, 1/s.
pub fn second_order_eigen_magnitude(omega_rad_s: f64, zeta: f64) -> f64 {
    if zeta <= 1.0 {
        omega_rad_s
    } else {
        omega_rad_s * (zeta + (zeta * zeta - 1.0).sqrt())
    }
}

/// Mass ratio `eps = m2 / (m1 + m2)` of Eq. 5.
pub fn epsilon(avum_mass_kg: f64, debris_mass_kg: f64) -> f64 {
    debris_mass_kg / (avum_mass_kg + debris_mass_kg)
}

/// The pendulum frequency of Eq. 6 or 7, `sqrt(F eps l / J)`, rad/s.
pub fn pendulum_freq_rad_s(thrust_n: f64, eps: f64, arm_m: f64, inertia_kg_m2: f64) -> f64 {
    (thrust_n * eps * arm_m / inertia_kg_m2).sqrt()
}

/// The lumped tether's bead chain: highest axial mode (rad/s) and the magnitude of its damping
/// root (1/s), for a line of `N` beads between fixed ends.
pub fn bead_chain_modes(t: &TetherModel) -> Option<(f64, f64)> {
    if t.beads == 0 {
        return None;
    }
    let n = t.beads as f64;
    let seg = t.segment();
    let m = t.bead_mass_kg();
    let s2 = (n * std::f64::consts::PI / (2.0 * (n + 1.0))).sin().powi(2);
    let omega = 2.0 * (seg.stiffness_n_per_m / m * s2).sqrt();
    let a = 4.0 * seg.damping_n_s_per_m / m * s2;
    // Roots of lambda^2 + a lambda + omega^2: complex of magnitude omega, or real.
    let zeta = a / (2.0 * omega);
    Some((omega, second_order_eigen_magnitude(omega, zeta)))
}

/// The step the plant integrates `s` at, s: `run.integrator_max_step_s`, or less when a lumped
/// tether needs it (what [`crate::sim::dynamics::World::step_s`] does).
fn plant_step_s(s: &Scenario) -> f64 {
    s.run
        .integrator_max_step_s
        .min(s.plant_params().tether.stable_step_s())
}

fn modes(s: &Scenario) -> Vec<Mode> {
    let p = s.plant_params();
    let h = plant_step_s(s);
    let mut out = Vec::new();
    let mut push = |name: String, key, bound, omega: f64, zeta: f64| {
        let lambda = second_order_eigen_magnitude(omega, zeta);
        out.push(Mode {
            name,
            key,
            bound,
            natural_freq_rad_s: omega,
            damping_ratio: zeta,
            eigen_magnitude_per_s: lambda,
            h_lambda: h * lambda,
        });
    };
    let (m_full, m_dry, m2) = (p.avum_mass_kg, p.avum_dry_mass_kg, p.debris_mass_kg);
    let t = &p.tether;
    for (when, m1) in [("at ignition", m_full), ("at depletion", m_dry)] {
        let m_r = m1 * m2 / (m1 + m2);
        let omega = (t.stiffness_n_per_m / m_r).sqrt();
        let zeta = t.damping_n_s_per_m / (2.0 * (t.stiffness_n_per_m * m_r).sqrt());
        push(
            format!("tether axial mode {when}"),
            "tether.axial_stiffness_n",
            Bound::Largest,
            omega,
            zeta,
        );
    }
    push(
        "TVC actuator".into(),
        "tvc.natural_freq_rad_s",
        Bound::Largest,
        p.tvc_natural_freq_rad_s,
        p.tvc_damping,
    );
    let f = p.thrust_n;
    let pend = [
        (
            "AVUM pendulum w1 (Eq. 6) at ignition",
            "avum.inertia_pitch_kg_m2",
            m_full,
            p.pivot_arm_m,
            p.avum_inertia_kg_m2[1],
        ),
        (
            "AVUM pendulum w1 (Eq. 6) at depletion",
            "avum.inertia_pitch_dry_kg_m2",
            m_dry,
            p.pivot_arm_dry_m,
            p.avum_dry_inertia_kg_m2[1],
        ),
    ];
    for (name, key, m1, l1, j1) in pend {
        let w = pendulum_freq_rad_s(f, epsilon(m1, m2), l1, j1);
        push(name.into(), key, Bound::Smallest, w, 0.0);
    }
    for (when, m1) in [("at ignition", m_full), ("at depletion", m_dry)] {
        let w = pendulum_freq_rad_s(
            f,
            epsilon(m1, m2),
            p.debris_attach_arm_m,
            p.debris_inertia_kg_m2[1],
        );
        push(
            format!("debris pendulum w2 (Eq. 7) {when}"),
            "debris.inertia_pitch_kg_m2",
            Bound::Smallest,
            w,
            0.0,
        );
    }
    out.sort_by(|a, b| b.h_lambda.total_cmp(&a.h_lambda));
    out
}

/// Sets `key` of a copy of `s` to `v` (the keys the rule may name).
fn with_value(s: &Scenario, key: &str, v: f64) -> Scenario {
    let mut s = s.clone();
    match key {
        "tether.axial_stiffness_n" => s.tether.axial_stiffness_n = v,
        "tvc.natural_freq_rad_s" => s.tvc.natural_freq_rad_s = v,
        "avum.inertia_pitch_kg_m2" => s.avum.inertia_pitch_kg_m2 = v,
        "avum.inertia_pitch_dry_kg_m2" => s.avum.inertia_pitch_dry_kg_m2 = v,
        "debris.inertia_pitch_kg_m2" => s.debris.inertia_pitch_kg_m2 = v,
        "run.integrator_max_step_s" => s.run.integrator_max_step_s = v,
        "tether.beads" => s.tether.beads = v as u32,
        _ => {}
    }
    s
}

/// The boundary value of `key`, starting from `value` (failing), toward `bound`, at which
/// `passes` turns true: bisection in log space over twelve decades (each of the rules is
/// monotonic in its key). `None` when even the far end fails.
fn boundary(
    s: &Scenario,
    key: &str,
    value: f64,
    bound: Bound,
    passes: impl Fn(&Scenario) -> bool,
) -> Option<f64> {
    if !(value.is_finite() && value > 0.0) {
        return None;
    }
    let far = match bound {
        Bound::Largest => value * 1e-12,
        Bound::Smallest => value * 1e12,
    };
    if !passes(&with_value(s, key, far)) {
        return None;
    }
    let (mut bad, mut good) = (value.ln(), far.ln());
    for _ in 0..80 {
        let mid = 0.5 * (bad + good);
        if passes(&with_value(s, key, mid.exp())) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Some(good.exp())
}

fn mode_passes(s: &Scenario, name: &str) -> bool {
    modes(s)
        .iter()
        .find(|m| m.name == name)
        .is_none_or(|m| m.h_lambda <= ACCURACY_LIMIT + SLACK)
}

/// The integration-step rule of `plant check` and `plant run` (see the module header): the
/// modes and lags of `s` against its step, or the first key it refuses, with the reason and the
/// largest (or smallest) value of that key that passes, and the largest step that would.
pub fn stability(s: &Scenario) -> Result<StabilityReport, StabilityError> {
    let p = s.plant_params();
    let max_step_s = s.run.integrator_max_step_s;
    let step_s = plant_step_s(s);
    let mut step_reduced_by = None;
    if let Some((omega, lambda)) = bead_chain_modes(&p.tether) {
        let needed_s = p.tether.stable_step_s();
        if needed_s < MIN_STEP_S {
            let beads = f64::from(s.tether.beads);
            // Fewer beads, heavier and on longer segments, are slower; search the count.
            let fewer = (1..s.tether.beads)
                .rev()
                .find(|&n| {
                    let t = TetherModel {
                        beads: n as usize,
                        ..p.tether
                    };
                    t.stable_step_s() >= MIN_STEP_S
                })
                .map(f64::from);
            return Err(StabilityError {
                key: "tether.beads",
                value: beads,
                unit: "beads",
                reason: format!(
                    "the lumped tether's bead chain (highest mode {omega:.4e} rad/s, damping \
                     root {lambda:.4e} 1/s) needs an RK4 step of {needed_s:.3e} s to stay \
                     stable, below the {MIN_STEP_S:e} s the bench accepts ({:.0} steps per \
                     {} s minor cycle)",
                    s.fsw.minor_cycle_s / needed_s,
                    s.fsw.minor_cycle_s
                ),
                stable_value: fewer,
                bound: Bound::Largest,
                largest_step_s: None,
            });
        }
        if needed_s < max_step_s {
            step_reduced_by = Some(format!(
                "lumped tether: bead chain highest mode {omega:.1} rad/s, damping root \
                 {lambda:.4e} 1/s, kept stable by (root + mode) h <= 2"
            ));
        }
    }
    let all = modes(s);
    let fastest_lambda = all
        .iter()
        .map(|m| m.eigen_magnitude_per_s)
        .fold(0.0, f64::max);
    let largest_step_s = if fastest_lambda > 0.0 {
        ACCURACY_LIMIT / fastest_lambda
    } else {
        f64::INFINITY
    };
    if let Some(m) = all
        .iter()
        .find(|m| m.h_lambda.is_nan() || m.h_lambda > ACCURACY_LIMIT + SLACK)
    {
        let value = match m.key {
            "tether.axial_stiffness_n" => s.tether.axial_stiffness_n,
            "tvc.natural_freq_rad_s" => s.tvc.natural_freq_rad_s,
            "avum.inertia_pitch_kg_m2" => s.avum.inertia_pitch_kg_m2,
            "avum.inertia_pitch_dry_kg_m2" => s.avum.inertia_pitch_dry_kg_m2,
            _ => s.debris.inertia_pitch_kg_m2,
        };
        let unit = match m.key {
            "tether.axial_stiffness_n" => "N",
            "tvc.natural_freq_rad_s" => "rad/s",
            _ => "kg m^2",
        };
        let context = match m.key {
            "tether.axial_stiffness_n" => format!(
                " with tether.length_m = {} (k = {:.4e} N/m)",
                s.tether.length_m, p.tether.stiffness_n_per_m
            ),
            "tvc.natural_freq_rad_s" => format!(" with tvc.damping = {}", s.tvc.damping),
            _ => String::new(),
        };
        let stability = if m.h_lambda > RK4_STABILITY_LIMIT {
            format!("RK4 is unstable above {RK4_STABILITY_LIMIT}")
        } else {
            format!("RK4 is stable up to {RK4_STABILITY_LIMIT} but inaccurate")
        };
        let name = m.name.clone();
        return Err(StabilityError {
            key: m.key,
            value,
            unit,
            reason: format!(
                "{}{context}: {} {:.4} rad/s (damping {:.3}, |lambda| {:.4} 1/s), h |lambda| = \
                 {:.3} at the {:.4e} s step (run.integrator_max_step_s = {}), over the {} limit \
                 of `plant check` ({stability})",
                m.name,
                "natural frequency",
                m.natural_freq_rad_s,
                m.damping_ratio,
                m.eigen_magnitude_per_s,
                m.h_lambda,
                step_s,
                max_step_s,
                ACCURACY_LIMIT,
            ),
            stable_value: boundary(s, m.key, value, m.bound, |t| mode_passes(t, &name)),
            bound: m.bound,
            largest_step_s: Some(ACCURACY_LIMIT / m.eigen_magnitude_per_s),
        });
    }
    let lags = vec![
        Lag {
            name: "engine build-up",
            key: "avum.engine_rise_time_s",
            time_constant_s: p.engine_rise_time_s,
            handling: "exact (closed form over each step, any time constant)",
        },
        Lag {
            name: "engine tail-off",
            key: "avum.engine_tail_off_s",
            time_constant_s: p.engine_tail_off_s,
            handling: "exact (closed form over each step, any time constant)",
        },
    ];
    Ok(StabilityReport {
        max_step_s,
        step_s,
        step_reduced_by,
        modes: all,
        lags,
        largest_step_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::TetherModelName;

    fn nominal() -> Scenario {
        crate::scenario::load_nominal()
    }

    /// RK4's amplification factor for `y' = lambda y` at `h lambda = i y`: (|R|, arg R).
    fn rk4_on_imaginary_axis(y: f64) -> (f64, f64) {
        // R = 1 + z + z^2/2 + z^3/6 + z^4/24 with z = i y.
        let re = 1.0 - y * y / 2.0 + y.powi(4) / 24.0;
        let im = y - y.powi(3) / 6.0;
        (re.hypot(im), im.atan2(re))
    }

    #[test]
    fn the_accuracy_limit_is_what_the_module_header_says() {
        // At h omega = 0.5: 1.05e-4 of amplitude lost per step (damping ratio 2.1e-4), phase
        // 2.4e-4 rad per step behind.
        let (mag, arg) = rk4_on_imaginary_axis(ACCURACY_LIMIT);
        assert!(((1.0 - mag) - 1.05e-4).abs() < 0.01e-4, "{mag}");
        assert!((((1.0 - mag) / ACCURACY_LIMIT) - 2.1e-4).abs() < 0.05e-4);
        assert!(((ACCURACY_LIMIT - arg) - 2.4e-4).abs() < 0.05e-4, "{arg}");
        // At 1: 6.1e-3 per step, 12 % of the tether's 5 % damping.
        let (mag, _) = rk4_on_imaginary_axis(1.0);
        assert!(((1.0 - mag) - 6.1e-3).abs() < 0.05e-3, "{mag}");
        // Neutral at 2 sqrt 2, growing beyond.
        let (mag, _) = rk4_on_imaginary_axis(8.0_f64.sqrt());
        assert!((mag - 1.0).abs() < 1e-12);
        assert!(rk4_on_imaginary_axis(RK4_STABILITY_LIMIT + 0.01).0 > 1.0);
    }

    #[test]
    fn the_nominal_passes_with_the_tvc_fastest() {
        let r = stability(&nominal()).expect("nominal passes");
        let fastest = r.fastest().expect("modes");
        assert_eq!(fastest.key, "tvc.natural_freq_rad_s");
        // 25 rad/s at damping 0.7 (underdamped: |lambda| = omega) times 0.01 s.
        assert!((fastest.h_lambda - 0.25).abs() < 1e-12);
        assert!((r.largest_step_s - 0.02).abs() < 1e-12);
    }

    #[test]
    fn the_issues_stiff_tether_is_refused_naming_the_stiffness_and_its_largest_value() {
        let mut s = nominal();
        s.tether.length_m = 10.0;
        s.tether.axial_stiffness_n = 1e9;
        let e = stability(&s).expect_err("refused");
        let text = e.to_string();
        assert_eq!(e.key, "tether.axial_stiffness_n", "{text}");
        assert!(text.contains("tether.length_m = 10"), "{text}");
        // Fastest at depletion: m_r = 1050 * 8000 / 9050 kg, k = 1e8 N/m.
        let m_r: f64 = 1050.0 * 8000.0 / 9050.0;
        let omega = (1e8 / m_r).sqrt();
        assert!(text.contains(&format!("{omega:.4} rad/s")), "{text}");
        assert!(text.contains("RK4 is unstable"), "{text}");
        // Largest EA: omega h = 0.5 -> EA = (0.5 / 0.01)^2 m_r L (the damping ratio, 0.05
        // at ignition and 0.066 at depletion, keeps the mode underdamped).
        let ea = (0.5_f64 / 0.01).powi(2) * m_r * 10.0;
        let got = e.stable_value.expect("a stiffness passes");
        assert!((got - ea).abs() < 1e-6 * ea, "{got} vs {ea}");
        assert!(stability(&with_value(&s, e.key, got)).is_ok());
        assert!(stability(&with_value(&s, e.key, got * 1.001)).is_err());
        let h = e.largest_step_s.expect("a step");
        assert!((h - 0.5 / omega).abs() < 1e-12);
    }

    #[test]
    fn a_too_long_step_for_a_fast_tvc_is_refused_with_the_largest_step() {
        let mut s = nominal();
        s.tvc.natural_freq_rad_s = 40.0;
        s.run.integrator_max_step_s = 0.02;
        let e = stability(&s).expect_err("refused");
        assert_eq!(e.key, "tvc.natural_freq_rad_s");
        assert_eq!(e.largest_step_s, Some(0.5 / 40.0));
        let got = e.stable_value.expect("a frequency passes");
        // 0.5 / 0.02 s, within the 1e-9 rounding allowance on the limit.
        assert!((got - 25.0).abs() < 1e-6, "{got}");
        assert!(e.to_string().contains("run.integrator_max_step_s"), "{e}");
        s.run.integrator_max_step_s = 0.0125;
        assert!(stability(&s).is_ok());
    }

    #[test]
    fn a_light_avum_pendulum_is_refused_naming_its_inertia() {
        let mut s = nominal();
        s.avum.inertia_pitch_dry_kg_m2 = 1.0;
        let e = stability(&s).expect_err("refused");
        assert_eq!(e.key, "avum.inertia_pitch_dry_kg_m2");
        assert_eq!(e.bound, Bound::Smallest);
        // w1^2 = F eps l1 / J1 at depletion = (0.5 / h)^2.
        let eps = 8000.0 / 9050.0;
        let j1 = 2400.0 * eps * 1.2 / (0.5_f64 / 0.01).powi(2);
        let got = e.stable_value.expect("an inertia passes");
        assert!((got - j1).abs() < 1e-6 * j1, "{got} vs {j1}");
    }

    #[test]
    fn a_lumped_tether_lowers_the_step_and_an_impossible_one_is_refused() {
        let mut s = nominal();
        s.tether.model = TetherModelName::Lumped;
        let r = stability(&s).expect("nominal lumped passes");
        assert!(r.step_s < 2e-4 && r.step_reduced_by.is_some(), "{r:?}");
        s.tether.length_m = 10.0;
        s.tether.axial_stiffness_n = 1e9;
        let e = stability(&s).expect_err("refused");
        assert_eq!(e.key, "tether.beads", "{e}");
        assert_eq!(e.stable_value, None, "{e}");
    }
}
