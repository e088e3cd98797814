//! Robustness of the TVC laws as flown to what is not known (the paper's §6.2: "the
//! robustness of the law is not analysed"): each unknown is swept over a declared range with the
//! flight gain fixed (not redesigned at each point), on the model of [`super::robust_model`]
//! (slosh, hinge damping, TVC actuator, delay). At each point: the closed-loop poles (largest real
//! part, number in the right half plane), the gain margins of the loop broken at the actuator
//! (the loop-gain factors at which the number of unstable poles first rises above the nominal's,
//! from the eigenvalues), the phase margin and the delay margin (from `L(jw)` with the exact delay).
//!
//! A law "loses stability" when it has more unstable poles than at its nominal point (the
//! baseline of §4.4 already has one unstable slow trajectory pair there, §7.1; the LQR none). A
//! margin "falls below its floor" below [`GAIN_MARGIN_FLOOR_DB`] or [`PHASE_MARGIN_FLOOR_DEG`].

use serde::Serialize;

use super::AnalysisError;
use super::loop_health::{
    BISECTIONS, GAIN_MARGIN_FLOOR_DB, LoopHealth, PHASE_MARGIN_FLOOR_DEG, evaluate, unstable_at,
};
use super::nichols::log_space;
use super::params::GainVector;
use super::robust_model::RobustModel;

/// An unknown of the robustness analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Unknown {
    /// Debris mass `m2`.
    DebrisMass,
    /// Debris attachment arm `l2`.
    DebrisArm,
    /// Debris pitch inertia `J2`.
    DebrisInertia,
    /// Tether length `L`.
    TetherLength,
    /// Tether axial stiffness `EA`.
    TetherStiffness,
    /// Thrust `F`.
    Thrust,
    /// TVC actuator natural frequency.
    ActuatorBandwidth,
    /// Pure delay on the TVC command.
    Delay,
}

/// Every unknown, in table order.
pub const UNKNOWNS: [Unknown; 8] = [
    Unknown::DebrisMass,
    Unknown::DebrisArm,
    Unknown::DebrisInertia,
    Unknown::TetherLength,
    Unknown::TetherStiffness,
    Unknown::Thrust,
    Unknown::ActuatorBandwidth,
    Unknown::Delay,
];

impl Unknown {
    /// Short name for tables and plots.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::DebrisMass => "debris mass m2",
            Self::DebrisArm => "debris arm l2",
            Self::DebrisInertia => "debris inertia J2",
            Self::TetherLength => "tether length L",
            Self::TetherStiffness => "tether stiffness EA",
            Self::Thrust => "thrust F",
            Self::ActuatorBandwidth => "TVC bandwidth",
            Self::Delay => "command delay",
        }
    }

    /// File-name stem.
    #[must_use]
    pub const fn stem(self) -> &'static str {
        match self {
            Self::DebrisMass => "m2",
            Self::DebrisArm => "l2",
            Self::DebrisInertia => "j2",
            Self::TetherLength => "tether_length",
            Self::TetherStiffness => "tether_stiffness",
            Self::Thrust => "thrust",
            Self::ActuatorBandwidth => "tvc_bandwidth",
            Self::Delay => "delay",
        }
    }

    /// The swept range of the factor on the nominal value.
    #[must_use]
    pub const fn sweep(self) -> (f64, f64) {
        match self {
            Self::Delay => (0.1, 100.0),
            Self::ActuatorBandwidth => (0.02, 10.0),
            _ => (0.1, 10.0),
        }
    }

    /// The declared knowledge of the unknown as a factor on the nominal (the dispersion box of
    /// `config/campaign-robustness.toml` for the debris' three, which that campaign flies):
    /// debris mass ±30 %, l2 ±50 % (capture point), J2 x0.5-2 (inertia from imagery), tether
    /// length ±5 %, EA ±10 %, thrust ±3 % (acceptance), TVC bandwidth ±20 %, delay x0.5-2 (a
    /// cycle more or less).
    #[must_use]
    pub const fn knowledge(self) -> (f64, f64) {
        match self {
            Self::DebrisMass => (0.7, 1.3),
            Self::DebrisArm => (0.5, 1.5),
            Self::DebrisInertia => (0.5, 2.0),
            Self::TetherLength => (0.95, 1.05),
            Self::TetherStiffness => (0.9, 1.1),
            Self::Thrust => (0.97, 1.03),
            Self::ActuatorBandwidth => (0.8, 1.2),
            Self::Delay => (0.5, 2.0),
        }
    }

    /// Whether the linear model depends on it at all. The §6.2 model's tether is inextensible:
    /// its axial mode (about 1.3 rad/s) does not enter the lateral dynamics to first order.
    #[must_use]
    pub const fn in_linear_model(self) -> bool {
        !matches!(self, Self::TetherStiffness)
    }

    /// `model` with this unknown multiplied by `factor`. The slosh pendulums' masses stay (the
    /// debris' liquid is not what is unknown about its mass).
    #[must_use]
    pub fn apply(self, model: &RobustModel, factor: f64) -> RobustModel {
        let mut m = *model;
        match self {
            Self::DebrisMass => m.params.debris_mass_kg *= factor,
            Self::DebrisArm => m.params.debris_attach_arm_m *= factor,
            Self::DebrisInertia => m.params.debris_inertia_kg_m2 *= factor,
            Self::TetherLength => m.params.tether_length_m *= factor,
            Self::TetherStiffness => {}
            Self::Thrust => m.params.thrust_n *= factor,
            Self::ActuatorBandwidth => m.actuator_natural_freq_rad_s *= factor,
            Self::Delay => m.delay_s *= factor,
        }
        m
    }
}

/// A law as flown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Law {
    /// Name for tables.
    pub name: String,
    /// Its gain on the §6.2 state, `delta = -K z`.
    pub gain: GainVector,
}

/// Where, along one unknown, a law first fails.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Edge {
    /// Factor at which the law loses stability (`None`: not within the sweep).
    pub unstable_at: Option<f64>,
    /// Factor at which a margin first falls below its floor or stability is lost.
    pub below_floor_at: Option<f64>,
}

/// One unknown's sweep for one law.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    /// The unknown.
    pub unknown: Unknown,
    /// The health at each factor of `factors`.
    pub points: Vec<(f64, LoopHealth)>,
    /// Failure below the nominal (factor < 1).
    pub down: Edge,
    /// Failure above the nominal (factor > 1).
    pub up: Edge,
    /// The health at the two ends of the declared knowledge ([`Unknown::knowledge`]).
    pub at_knowledge: [LoopHealth; 2],
}

/// Factors swept on each side of the nominal.
const SWEEP_POINTS: usize = 16;

/// Bisection between a passing factor and a failing one on `fails`.
fn refine(
    ok: f64,
    bad: f64,
    mut fails: impl FnMut(f64) -> Result<bool, AnalysisError>,
) -> Result<f64, AnalysisError> {
    let (mut ok, mut bad) = (ok, bad);
    for _ in 0..BISECTIONS / 2 {
        let mid = (ok * bad).sqrt();
        if fails(mid)? {
            bad = mid;
        } else {
            ok = mid;
        }
    }
    Ok((ok * bad).sqrt())
}

fn edge_along(
    model: &RobustModel,
    law: &Law,
    allowed: usize,
    unknown: Unknown,
    factors: &[(f64, LoopHealth)],
) -> Result<Edge, AnalysisError> {
    let eval = |f: f64| evaluate(&unknown.apply(model, f), &law.gain, allowed);
    let mut edge = Edge {
        unstable_at: None,
        below_floor_at: None,
    };
    let mut prev = 1.0;
    let mut prev_floor = 1.0;
    for &(f, h) in factors {
        if edge.below_floor_at.is_none() {
            if h.margins_ok() {
                prev_floor = f;
            } else {
                edge.below_floor_at = Some(refine(prev_floor, f, |x| Ok(!eval(x)?.margins_ok()))?);
            }
        }
        if h.stable {
            prev = f;
        } else {
            edge.unstable_at = Some(refine(prev, f, |x| Ok(!eval(x)?.stable))?);
            break;
        }
    }
    Ok(edge)
}

/// Sweeps `unknown` for `law`; `allowed` is the law's nominal number of unstable poles.
///
/// # Errors
/// [`AnalysisError`] from the model or the eigenvalues.
pub fn sweep(
    model: &RobustModel,
    law: &Law,
    allowed: usize,
    unknown: Unknown,
) -> Result<Sweep, AnalysisError> {
    let (lo, hi) = unknown.sweep();
    let eval = |f: f64| evaluate(&unknown.apply(model, f), &law.gain, allowed);
    let mut downs = Vec::new();
    let mut ups = Vec::new();
    for f in log_space(1.0, lo, SWEEP_POINTS + 1).into_iter().skip(1) {
        downs.push((f, eval(f)?));
    }
    for f in log_space(1.0, hi, SWEEP_POINTS + 1).into_iter().skip(1) {
        ups.push((f, eval(f)?));
    }
    let (down, up) = if unknown.in_linear_model() {
        (
            edge_along(model, law, allowed, unknown, &downs)?,
            edge_along(model, law, allowed, unknown, &ups)?,
        )
    } else {
        let none = Edge {
            unstable_at: None,
            below_floor_at: None,
        };
        (none, none)
    };
    let (k0, k1) = unknown.knowledge();
    let at_knowledge = [eval(k0)?, eval(k1)?];
    let mut points: Vec<(f64, LoopHealth)> = downs.into_iter().rev().collect();
    points.push((1.0, eval(1.0)?));
    points.extend(ups);
    Ok(Sweep {
        unknown,
        points,
        down,
        up,
        at_knowledge,
    })
}

/// A map of the health over a pair of unknowns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HealthMap {
    /// Horizontal unknown.
    pub x: Unknown,
    /// Vertical unknown.
    pub y: Unknown,
    /// Factors along x.
    pub x_factors: Vec<f64>,
    /// Factors along y.
    pub y_factors: Vec<f64>,
    /// `cells[j][i]`: 0 margins above the floors, 1 stable with a margin below its floor,
    /// 2 unstable; at `(x_factors[i], y_factors[j])`.
    pub cells: Vec<Vec<u8>>,
}

/// Points per map axis.
pub const MAP_POINTS: usize = 19;

/// Maps `x` and `y` over their sweep ranges for `law`.
///
/// # Errors
/// [`AnalysisError`] from the model or the eigenvalues.
pub fn health_map(
    model: &RobustModel,
    law: &Law,
    allowed: usize,
    x: Unknown,
    y: Unknown,
) -> Result<HealthMap, AnalysisError> {
    let xs = log_space(x.sweep().0, x.sweep().1, MAP_POINTS);
    let ys = log_space(y.sweep().0, y.sweep().1, MAP_POINTS);
    let mut cells = Vec::with_capacity(ys.len());
    for &fy in &ys {
        let mut row = Vec::with_capacity(xs.len());
        for &fx in &xs {
            let m = y.apply(&x.apply(model, fx), fy);
            let h = evaluate(&m, &law.gain, allowed)?;
            row.push(if !h.stable {
                2
            } else if h.margins_ok() {
                0
            } else {
                1
            });
        }
        cells.push(row);
    }
    Ok(HealthMap {
        x,
        y,
        x_factors: xs,
        y_factors: ys,
        cells,
    })
}

/// The pairs of the debris' unknowns `config/campaign-robustness.toml` disperses, always mapped.
const CAMPAIGN_PAIRS: [(Unknown, Unknown); 2] = [
    (Unknown::DebrisMass, Unknown::DebrisArm),
    (Unknown::DebrisMass, Unknown::DebrisInertia),
];

/// One law's robustness.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawRobustness {
    /// The law.
    pub law: Law,
    /// Its nominal health.
    pub nominal: LoopHealth,
    /// Unstable poles at its nominal point.
    pub nominal_unstable_poles: usize,
    /// One sweep per unknown, in [`UNKNOWNS`] order.
    pub sweeps: Vec<Sweep>,
    /// Maps over the pairs of its three most influential unknowns (the nearest failures), then
    /// over the campaign's pairs ([`CAMPAIGN_PAIRS`]).
    pub maps: Vec<HealthMap>,
}

/// The robustness report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessReport {
    /// The nominal model.
    pub model: RobustModel,
    /// The slosh modes' frequencies at the tow's acceleration, rad/s ([AVUM, debris]).
    pub slosh_frequencies_rad_s: [Option<f64>; 2],
    /// Each law.
    pub laws: Vec<LawRobustness>,
}

/// How far (in log factor) from the nominal a sweep first fails; infinite if never.
fn closeness(s: &Sweep) -> f64 {
    [s.down, s.up]
        .iter()
        .filter_map(|e| e.below_floor_at.or(e.unstable_at))
        .map(|f| f.ln().abs())
        .fold(f64::INFINITY, f64::min)
}

/// Runs the robustness analysis of `laws` on `model`; `with_maps` draws the maps' cells (the
/// costly part).
///
/// # Errors
/// [`AnalysisError`] from the model or the eigenvalues.
pub fn robustness(
    model: &RobustModel,
    laws: &[Law],
    with_maps: bool,
) -> Result<RobustnessReport, AnalysisError> {
    let a0 = model.tow_accel_mps2();
    let freq = |s: Option<super::robust_model::SloshPendulum>| s.map(|s| (a0 / s.length_m).sqrt());
    let mut out = Vec::new();
    for law in laws {
        let lp = model.assemble(&law.gain)?;
        let allowed = unstable_at(&lp, 1.0)?;
        let nominal = evaluate(model, &law.gain, allowed)?;
        let mut sweeps = Vec::new();
        for u in UNKNOWNS {
            sweeps.push(sweep(model, law, allowed, u)?);
        }
        let mut ranked: Vec<&Sweep> = sweeps
            .iter()
            .filter(|s| s.unknown.in_linear_model())
            .collect();
        ranked.sort_by(|a, b| closeness(a).total_cmp(&closeness(b)));
        let top: Vec<Unknown> = ranked.iter().take(3).map(|s| s.unknown).collect();
        let mut pairs: Vec<(Unknown, Unknown)> = Vec::new();
        for i in 0..top.len() {
            for j in i + 1..top.len() {
                pairs.push((top[i], top[j]));
            }
        }
        for pair in CAMPAIGN_PAIRS {
            if !pairs.iter().any(|&(a, b)| (a, b) == pair || (b, a) == pair) {
                pairs.push(pair);
            }
        }
        let mut maps = Vec::new();
        if with_maps {
            for (x, y) in pairs {
                maps.push(health_map(model, law, allowed, x, y)?);
            }
        }
        out.push(LawRobustness {
            law: law.clone(),
            nominal,
            nominal_unstable_poles: allowed,
            sweeps,
            maps,
        });
    }
    Ok(RobustnessReport {
        model: *model,
        slosh_frequencies_rad_s: [freq(model.avum_slosh), freq(model.debris_slosh)],
        laws: out,
    })
}

fn db(x: Option<f64>) -> String {
    x.map_or_else(|| ">40".to_string(), |v| format!("{v:.1}"))
}

fn opt(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.prec$}"))
}

fn factor(x: Option<f64>) -> String {
    x.map_or_else(|| "none".to_string(), |v| format!("x{v:.3}"))
}

/// A human report: per law, the nominal health, a table of each unknown's edges against its
/// declared knowledge, and the verdict lines.
#[must_use]
pub fn format_robustness(r: &RobustnessReport) -> String {
    use core::fmt::Write as _;
    let mut s = String::new();
    let m = &r.model;
    let _ = writeln!(
        s,
        "Robustness of the laws as flown (gain fixed), loop broken at the actuator: TVC {:.1} rad/s \
         damping {:.2}, delay {:.3} s, hinge damping {:.1} %, tow {:.3} m/s^2; floors {GAIN_MARGIN_FLOOR_DB} dB, {PHASE_MARGIN_FLOOR_DEG} deg",
        m.actuator_natural_freq_rad_s,
        m.actuator_damping,
        m.delay_s,
        100.0 * m.structural_damping_ratio,
        m.tow_accel_mps2()
    );
    for (name, sl, f) in [
        ("AVUM", m.avum_slosh, r.slosh_frequencies_rad_s[0]),
        ("debris", m.debris_slosh, r.slosh_frequencies_rad_s[1]),
    ] {
        match sl {
            Some(p) => {
                let _ = writeln!(
                    s,
                    "slosh {name}: m {:.1} kg, L {:.3} m, rest {:+.2} m, zeta {:.3}, {:.3} rad/s at the tow's acceleration",
                    p.mass_kg,
                    p.length_m,
                    p.arm_m,
                    p.damping_ratio,
                    f.unwrap_or(f64::NAN)
                );
            }
            None => {
                let _ = writeln!(s, "slosh {name}: none");
            }
        }
    }
    for l in &r.laws {
        let n = &l.nominal;
        let _ = writeln!(
            s,
            "\n{}: nominal max Re {:+.3e} 1/s (fast modes {:+.3e}), {} unstable pole(s) at the nominal; GM +{} / -{} dB, PM {} deg at {} rad/s, delay margin {} s",
            l.law.name,
            n.spectral_abscissa,
            n.fast_abscissa,
            l.nominal_unstable_poles,
            db(n.gain_margin_up_db),
            db(n.gain_margin_down_db),
            opt(n.phase_margin_deg, 1),
            opt(n.phase_margin_freq_rad_s, 3),
            opt(n.delay_margin_s, 3),
        );
        let _ = writeln!(
            s,
            "{:<20} {:>13} {:>13} {:>13} {:>13} {:>15} {:>27}",
            "unknown",
            "unstable <1",
            "floor <1",
            "floor >1",
            "unstable >1",
            "knowledge",
            "at its ends: PM deg, GM dB"
        );
        for sw in &l.sweeps {
            let (k0, k1) = sw.unknown.knowledge();
            let ends = sw
                .at_knowledge
                .iter()
                .map(|h| {
                    format!(
                        "{}/{}",
                        opt(h.phase_margin_deg, 0),
                        db(h.gain_margin_down_db.map_or(h.gain_margin_up_db, |d| {
                            Some(h.gain_margin_up_db.map_or(d, |u| u.min(d)))
                        }))
                    )
                })
                .collect::<Vec<_>>()
                .join(" ");
            let name = if sw.unknown.in_linear_model() {
                sw.unknown.name().to_string()
            } else {
                format!("{} (*)", sw.unknown.name())
            };
            let _ = writeln!(
                s,
                "{:<20} {:>13} {:>13} {:>13} {:>13} {:>15} {:>27}",
                name,
                factor(sw.down.unstable_at),
                factor(sw.down.below_floor_at),
                factor(sw.up.below_floor_at),
                factor(sw.up.unstable_at),
                format!("x{k0}-x{k1}"),
                ends
            );
        }
        for sw in &l.sweeps {
            if !sw.unknown.in_linear_model() {
                continue;
            }
            let (k0, k1) = sw.unknown.knowledge();
            let inside = |e: &Edge, lo: bool| {
                e.below_floor_at
                    .is_none_or(|f| if lo { f < k0 } else { f > k1 })
            };
            let verdict = if inside(&sw.down, true) && inside(&sw.up, false) {
                "holds over the declared knowledge"
            } else {
                "FAILS within the declared knowledge"
            };
            let _ = writeln!(
                s,
                "verdict {} / {}: loses stability at {} / {}, a margin below its floor at {} / {} (declared x{k0}-x{k1}): {verdict}",
                l.law.name,
                sw.unknown.name(),
                factor(sw.down.unstable_at),
                factor(sw.up.unstable_at),
                factor(sw.down.below_floor_at),
                factor(sw.up.below_floor_at),
            );
        }
    }
    s.push_str(
        "\n(*) not in the linear model: its tether is inextensible, and the axial mode does not enter the lateral dynamics to first order.\n\
         Factors: the smallest deviation from the nominal (x1) below (<1) and above (>1) at which the law loses stability or a margin falls below its floor; none: not within the sweep.\n",
    );
    s
}
