//! The AVUM's engine chamber lag and RACS valve timing, in closed form over one step (DESIGN §5).

/// On-time a RACS valve actually delivers for a commanded `on_s` (s), within a cycle `dt_s`.
///
/// A pulse shorter than the minimum `min_s` gives the minimum impulse when it is at least half
/// of it and nothing otherwise: the delivered impulse is then the nearest the thruster can give
/// to the commanded one (error at most `F min_s / 2`, zero on average for uniformly spread
/// requests), as a valve driver that neither stretches every short request nor silently drops
/// them all would do. The flight program's PWM (fsw `control::pwm`) already avoids such pulses;
/// this is what the hardware does when it does not.
pub fn racs_delivered_on_time_s(on_s: f64, min_s: f64, dt_s: f64) -> f64 {
    let on = if on_s.is_finite() { on_s.max(0.0) } else { 0.0 };
    let on = if on >= min_s {
        on
    } else if on >= 0.5 * min_s {
        min_s
    } else {
        0.0
    };
    on.min(dt_s)
}

/// The engine's first-order lag over one integration step, in closed form (DESIGN §5: engine build-up and tail-off).
///
/// The chamber's thrust fraction `f` relaxes toward 1 while the valve is open (time constant
/// `engine_rise_time_s`) and toward 0 once it closes (`engine_tail_off_s`). Over a step `h`
/// from `f0` toward the target `g` it is `f(s) = g + (f0 - g) e^(-s/tau)`, so
///
/// - at the step's end `f(h) = g + (f0 - g) e^(-h/tau)`: the state (and the logged thrust) is
///   the exact solution at every step, stable for any `tau >= 0` (`tau = 0`: a step change);
/// - the thrust inside the RK4 stages is held at the step's mean
///   `g + (f0 - g) (tau/h) (1 - e^(-h/tau))`, so the impulse of every step, hence its
///   propellant (the mass flow is the thrust over `Isp g0`) and its delta-v (the rocket
///   equation on that propellant), are exact too. Only where within the step the impulse falls
///   is approximated, an error in position of order `F h^2 / m` during the transients alone
///   (2e-5 m for a whole rise at the nominal 10 ms step).
///
/// Evaluating `f(s)` at the stage times instead would be exact for slow lags but integrates a
/// fast one (`tau` well below `h`) by Simpson's rule, missing `F h / 6` of impulse per switch.
/// An explicit RK4 of `df/dt = (g - f)/tau` would be unstable for `h > 2.8 tau`: a 2 ms
/// build-up at a 10 ms step would apply half the thrust while the state, clamped to [0, 1],
/// logged none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineLag {
    /// Thrust fraction at the step's end.
    pub end: f64,
    /// Mean thrust fraction over the step (what the RK4 stages apply).
    pub mean: f64,
}

impl EngineLag {
    /// Over a step of `h_s` from the fraction `f0`, valve open (`burning`) or closed, with the
    /// time constant `tau_s` of that direction (0 or less: an immediate change).
    pub fn over(f0: f64, burning: bool, tau_s: f64, h_s: f64) -> Self {
        let target = if burning { 1.0 } else { 0.0 };
        let f0 = if f0.is_finite() {
            f0.clamp(0.0, 1.0)
        } else {
            target
        };
        if tau_s.is_nan() || tau_s <= 0.0 || h_s.is_nan() || h_s <= 0.0 {
            return Self {
                end: target,
                mean: target,
            };
        }
        let x = h_s / tau_s;
        // 1 - e^(-x), accurate for small x; (1 - e^(-x)) / x is then accurate too.
        let decayed = -(-x).exp_m1();
        // (1 - e^(-x)) / x, which tends to 1 - x/2 as x -> 0 (an infinite time constant).
        let mean_ratio = if x > 1e-12 {
            decayed / x
        } else {
            1.0 - 0.5 * x
        };
        let gap = f0 - target;
        Self {
            end: target + gap * (1.0 - decayed),
            mean: target + gap * mean_ratio,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn racs_pulses_below_the_minimum_give_the_minimum_or_nothing() {
        let (min, dt) = (0.02, 0.02);
        assert_eq!(racs_delivered_on_time_s(0.009, min, dt), 0.0);
        assert_eq!(racs_delivered_on_time_s(0.011, min, dt), min);
        assert_eq!(racs_delivered_on_time_s(0.03, min, dt), dt);
        assert_eq!(racs_delivered_on_time_s(f64::NAN, min, dt), 0.0);
        assert_eq!(racs_delivered_on_time_s(0.015, 0.01, dt), 0.015);
    }

    #[test]
    fn engine_lag_is_the_closed_form_for_any_time_constant() {
        // From rest over 10 ms: end 1 - e^(-h/tau), mean 1 - (tau/h)(1 - e^(-h/tau)).
        for tau in [0.3, 0.01, 0.002, 1e-6] {
            let l = EngineLag::over(0.0, true, tau, 0.01);
            let e = (-0.01 / tau).exp();
            assert!((l.end - (1.0 - e)).abs() < 1e-15, "{tau}: {l:?}");
            assert!(
                (l.mean - (1.0 - tau / 0.01 * (1.0 - e))).abs() < 1e-14,
                "{tau}: {l:?}"
            );
        }
        // Tail-off from full: f e^(-h/tau); a zero time constant is a step change.
        let l = EngineLag::over(1.0, false, 0.3, 0.01);
        assert!((l.end - (-0.01_f64 / 0.3).exp()).abs() < 1e-15);
        assert_eq!(
            EngineLag::over(1.0, false, 0.0, 0.01),
            EngineLag {
                end: 0.0,
                mean: 0.0
            }
        );
        // Nothing non-finite comes out of a non-finite chamber state or time constant.
        for (f0, tau) in [(f64::NAN, 0.3), (0.5, f64::NAN), (0.5, f64::INFINITY)] {
            let l = EngineLag::over(f0, true, tau, 0.01);
            assert!(l.end.is_finite() && l.mean.is_finite(), "{f0} {tau}: {l:?}");
        }
        // The steady states stay exactly where they are.
        assert_eq!(EngineLag::over(1.0, true, 0.3, 0.01).end, 1.0);
        assert_eq!(EngineLag::over(0.0, false, 0.3, 0.01).mean, 0.0);
    }
}
