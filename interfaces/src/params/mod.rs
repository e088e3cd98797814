//! Mission parameters (DESIGN §1, §10, STYLE 12): the table uploaded by the bench at boot and
//! checked by the flight program before it arms, and the declaration of every scenario key.
//! Each parameter is declared once ([`table`] for the table's fields, [`bench_keys`] for the
//! keys only the bench reads): key, unit, range, default, scale to SI. The bench validates a
//! scenario and the flight program its table with the same declarations and the same
//! [`ParamTable::check`], so a scenario the bench accepts is never refused at arming.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::all_finite_fields;
use crate::frame::{Frame, FrameKind};

pub mod bench_keys;
pub mod faults;
pub mod spec;
mod table;

pub use spec::{Bounds, DEG, ParamDefault, ParamKind, ParamSpec, Source};
pub use table::{ParamField, ParamTable};

/// Length of a TVC gain vector: state `z = [x, psi, theta, alpha, x', psi', theta', alpha']`
/// of the planar model (§6.2), law `delta = -K z` per channel.
pub const TVC_GAIN_LEN: usize = 8;

/// Which GNC the flight program flies (§4 baseline, §5 the paper's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
#[serde(rename_all = "lowercase")]
pub enum GuidanceMode {
    /// VEGA baseline: PD attitude + PD drift, cut-off on a delta-v condition (§4.3, §4.4).
    #[default]
    Baseline,
    /// The paper's: debris-angle feedback (LQR gains), cut-off on the IIP (§5.2, §5.4).
    Paper,
}

/// What commands the ignition (§4.3, §5.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
#[serde(rename_all = "lowercase")]
pub enum IgnitionMode {
    /// At `ignition_time_s` (the baseline's range condition, computed on the ground).
    #[default]
    Time,
    /// When the IIP of the planned boost, applied as an impulse now, reaches
    /// `ignition_iip_lat_rad` (§5.4: "a condition for AVUM ignition ... based on IIP"), within
    /// `ignition_window_s` of `ignition_time_s`.
    Iip,
}

/// Where the IIP cut-off aims (§5.4, DESIGN §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
#[serde(rename_all = "snake_case")]
pub enum IipCutoffRule {
    /// At the first instant every IIP is inside the window shrunk by `iip_window_margin_rad`:
    /// the footprint lands at the edge the IIPs enter by (the southern one, on the nominal).
    #[default]
    WindowEntry,
    /// When the midpoint of both bodies' IIPs reaches `iip_aim_lat_rad` (designed on the
    /// ground: `plant aim-point`, the window's centre), every IIP inside the shrunk window:
    /// the footprint centred where the window leaves most room on both sides.
    Aim,
}

/// Variables of the IIP atmospheric correction (§5.4, `fsw::iip`), in this order: `-1 / fpa`
/// (inertial flight-path angle at the entry interface, 1/rad), the inertial entry speed
/// squared (m^2/s^2: no square root),
/// `ln(bc)` (ballistic coefficient in kg/m^2), `z / r` of the entry position (the sine of its
/// geocentric latitude) and the northward component of the unit along-track direction there
/// (with the latitude, the azimuth of the ground track).
pub const IIP_POLY_VARS: usize = 5;
/// Terms of the correction polynomial in the normalized variables ([`IIP_POLY_EXPONENTS`]).
pub const IIP_POLY_TERMS: usize = 28;
/// The exponent of each variable in each term, in the order of the coefficients: every
/// monomial of total degree at most 2, and the cubic terms of `-1/fpa` and `ln(bc)` and the
/// products of `(-1/fpa)^2` with the three others (the range goes nearly as `-1/fpa`).
pub const IIP_POLY_EXPONENTS: [[u8; IIP_POLY_VARS]; IIP_POLY_TERMS] = [
    [0, 0, 0, 0, 0],
    [1, 0, 0, 0, 0],
    [0, 1, 0, 0, 0],
    [0, 0, 1, 0, 0],
    [0, 0, 0, 1, 0],
    [0, 0, 0, 0, 1],
    [2, 0, 0, 0, 0],
    [1, 1, 0, 0, 0],
    [1, 0, 1, 0, 0],
    [1, 0, 0, 1, 0],
    [1, 0, 0, 0, 1],
    [0, 2, 0, 0, 0],
    [0, 1, 1, 0, 0],
    [0, 1, 0, 1, 0],
    [0, 1, 0, 0, 1],
    [0, 0, 2, 0, 0],
    [0, 0, 1, 1, 0],
    [0, 0, 1, 0, 1],
    [0, 0, 0, 2, 0],
    [0, 0, 0, 1, 1],
    [0, 0, 0, 0, 2],
    [3, 0, 0, 0, 0],
    [2, 0, 1, 0, 0],
    [1, 0, 2, 0, 0],
    [0, 0, 3, 0, 0],
    [2, 1, 0, 0, 0],
    [2, 0, 0, 1, 0],
    [2, 0, 0, 0, 1],
];

/// Which pass of the ground track the admissible IIP window lies on (§5.4: the window is an
/// interval of latitudes on the ground track; a track crosses each latitude twice per orbit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
#[serde(rename_all = "lowercase")]
pub enum IipPass {
    /// The impact point moves southward on the ground track.
    #[default]
    Descending,
    /// The impact point moves northward on the ground track.
    Ascending,
    /// Either pass.
    Either,
}

/// The atmospheric range correction of the IIP (§5.4, DESIGN §8), designed on the ground by
/// least squares over the bench's re-entry propagation of the campaign envelope
/// (`plant iip-table`): from the entry interface (the flight's ballistic arc's crossing of
/// `iip_entry_altitude_m` above the WGS-84 ellipsoid) to the impact, three polynomials in the
/// normalized variables `xi_k = (x_k - centre[k]) * inv_half_width[k]` of [`IIP_POLY_VARS`], terms
/// [`IIP_POLY_EXPONENTS`]. The flight's evaluation (`fsw::iip::correction`) holds each
/// `xi_k` in [-1, 1], the design box, except in the linear term of `-1 / fpa`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct IipCorrectionTable {
    /// Centre of the design box of each variable (units of [`IIP_POLY_VARS`]).
    pub centre: [f64; IIP_POLY_VARS],
    /// One over the half-width of the design box of each variable, positive (a multiply for
    /// a division on the Cortex-M4F's soft double).
    pub inv_half_width: [f64; IIP_POLY_VARS],
    /// Central angle from the entry-interface position to the impact, measured in the inertial
    /// orbit plane in the direction of motion, rad: coefficients.
    pub downrange_rad: [f64; IIP_POLY_TERMS],
    /// Central angle of the impact out of the orbit plane, positive along the orbit normal,
    /// rad: coefficients.
    pub crossrange_rad: [f64; IIP_POLY_TERMS],
    /// Flight time from the entry interface to the impact, s: coefficients.
    pub flight_time_s: [f64; IIP_POLY_TERMS],
    /// The domain where the correction is valid, in normalized units beyond the design box:
    /// an IIP is in it when every `|xi_k| <= 1 + domain_margin` (`fsw::iip`); outside it the
    /// polynomials are extrapolated and the flight program never acts on the IIP. A designed
    /// table carries the margin `plant iip-table` justifies from its check set;
    /// [`Self::zero`] carries `f64::MAX`, its explicit rule (no fit, so no domain).
    pub domain_margin: f64,
}

all_finite_fields!(IipCorrectionTable {
    centre,
    inv_half_width,
    downrange_rad,
    crossrange_rad,
    flight_time_s,
    domain_margin,
});

impl IipCorrectionTable {
    /// No correction (Keplerian IIP at the entry interface), for tests and analysis. Its rule
    /// is explicit: with no fit there is no domain to leave, so every IIP whose arc reaches
    /// the entry interface is taken (`domain_margin = f64::MAX`), 1000-4000 km short of the
    /// impact (DESIGN §8).
    pub const fn zero() -> Self {
        Self {
            centre: [0.0; IIP_POLY_VARS],
            inv_half_width: [1.0; IIP_POLY_VARS],
            downrange_rad: [0.0; IIP_POLY_TERMS],
            crossrange_rad: [0.0; IIP_POLY_TERMS],
            flight_time_s: [0.0; IIP_POLY_TERMS],
            domain_margin: f64::MAX,
        }
    }
}

/// Index of the debris attitude `alpha` in a TVC gain vector (not measured: its gain must be 0).
pub const GAIN_ALPHA: usize = 3;
/// Index of the debris attitude rate `alpha'` in a TVC gain vector (not measured either).
pub const GAIN_ALPHA_DOT: usize = 7;

/// Shortest and longest guidance cycle (`minor_cycle_s * guidance_divider`) accepted, s.
pub const GUIDANCE_PERIOD_RANGE_S: (f64, f64) = (0.1, 10.0);
/// Longest time inputs may be held (`max_stale_cycles` minor cycles) before the flight program
/// degrades, s.
pub const MAX_HOLD_S: f64 = 1.0;
/// Shortest ignition timeout, in minor cycles: twice the flight manager's confirmation (the
/// thrust seen on 2 consecutive cycles), so that one missed sample does not end the ignition.
pub const MIN_IGNITION_TIMEOUT_CYCLES: u32 = 4;
/// Largest tail-off impulse, in seconds of full thrust: a tail-off, not a burn.
pub const MAX_TAIL_OFF_FULL_THRUST_S: f64 = 10.0;
/// Largest IIP window margin, as a fraction of the window on each side.
pub const MAX_IIP_MARGIN_FRACTION: f64 = 0.25;
/// Chamber fraction below which the thrust is low (the nominal reads 1.0 in the boost): the
/// flight program's thrust-loss monitor (`fsw::fdir`).
pub const THRUST_LOW_FRACTION: f64 = 0.9;
/// Low-thrust cycles that declare a thrust loss: 1 s.
pub const THRUST_LOW_PERSIST_CYCLES: u32 = 50;
/// Boost cycles before the thrust-loss monitor looks: 2 s, past the build-up (0.3 s time
/// constant from the 0.5 that confirmed the thrust). The bench refuses a build-up
/// (`avum.engine_rise_time_s`) that has not reached [`THRUST_LOW_FRACTION`] by the end of
/// this and [`THRUST_LOW_PERSIST_CYCLES`].
pub const ENGINE_SETTLE_CYCLES: u32 = 100;

/// Why a parameter table was refused: the field and its allowed range, in the unit of the
/// field's scenario key ([`ParamSpec::unit`]: degrees for a `_deg` key flown in radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct ParamError {
    /// Offending field.
    pub field: ParamField,
    /// The value refused (the offending element of an array), in the key's unit.
    pub value: f64,
    /// Smallest allowed value, in the key's unit.
    pub min: f64,
    /// Largest allowed value, in the key's unit.
    pub max: f64,
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let spec = self.field.spec();
        if self.field == ParamField::UploadInFlight {
            return write!(
                f,
                "a table is accepted only unarmed or in stand-off, not in flight"
            );
        }
        match spec.source {
            Source::Key(key) => write!(f, "{key}")?,
            Source::Derived(from) => write!(f, "{} (from {from})", spec.key)?,
        }
        write!(
            f,
            " = {}: out of range, allowed [{}, {}]",
            shown(self.value),
            shown(self.min),
            shown(self.max)
        )?;
        if !spec.unit.is_empty() {
            write!(f, " {}", spec.unit)?;
        }
        Ok(())
    }
}

/// `x` to 12 significant digits, so that a bound or value converted back from SI reads as the
/// user wrote it (`-60`, not `-59.99999999999999`).
fn shown(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = libm::pow(10.0, 11.0 - libm::floor(libm::log10(libm::fabs(x))));
    if !scale.is_finite() || scale == 0.0 {
        return x;
    }
    libm::round(x * scale) / scale
}

/// The refusal of `field` unless `value_si` is within `[min_si, max_si]` (NaN fails); the
/// error reports the bounds in the key's unit.
fn range_si(field: ParamField, value_si: f64, min_si: f64, max_si: f64) -> Result<(), ParamError> {
    if value_si >= min_si && value_si <= max_si {
        Ok(())
    } else {
        let scale = field.bounds().scale;
        Err(ParamError {
            field,
            value: value_si / scale,
            min: min_si / scale,
            max: max_si / scale,
        })
    }
}

/// The refusal of `field` unless `value_si` is within its declared range.
fn declared_range(field: ParamField, value_si: f64) -> Result<(), ParamError> {
    let spec = field.bounds();
    if value_si >= spec.min * spec.scale && value_si <= spec.max * spec.scale {
        Ok(())
    } else {
        Err(ParamError {
            field,
            value: value_si / spec.scale,
            min: spec.min,
            max: spec.max,
        })
    }
}

/// A field's range check against its declaration ([`ParamField::spec`]).
trait CheckRange {
    fn check_range(&self, field: ParamField) -> Result<(), ParamError>;
}

impl CheckRange for f64 {
    fn check_range(&self, field: ParamField) -> Result<(), ParamError> {
        declared_range(field, *self)
    }
}

impl CheckRange for u32 {
    fn check_range(&self, field: ParamField) -> Result<(), ParamError> {
        declared_range(field, f64::from(*self))
    }
}

impl<const N: usize> CheckRange for [f64; N] {
    fn check_range(&self, field: ParamField) -> Result<(), ParamError> {
        self.iter().try_for_each(|&v| declared_range(field, v))
    }
}

impl CheckRange for IipCorrectionTable {
    fn check_range(&self, _: ParamField) -> Result<(), ParamError> {
        use ParamField as P;
        self.centre.check_range(P::IipTableCentre)?;
        self.inv_half_width.check_range(P::IipTableInvHalfWidth)?;
        self.downrange_rad.check_range(P::IipTableDownrange)?;
        self.crossrange_rad.check_range(P::IipTableCrossrange)?;
        self.flight_time_s.check_range(P::IipTableFlightTime)?;
        self.domain_margin.check_range(P::IipTableDomainMargin)
    }
}

macro_rules! no_range {
    ($($ty:ty),*) => {$(
        impl CheckRange for $ty {
            fn check_range(&self, _: ParamField) -> Result<(), ParamError> {
                Ok(())
            }
        }
        impl crate::finite::AllFinite for $ty {
            fn all_finite(&self) -> bool {
                true
            }
        }
    )*};
}
no_range!(GuidanceMode, IgnitionMode, IipPass, IipCutoffRule);

impl crate::finite::AllFinite for u32 {
    fn all_finite(&self) -> bool {
        true
    }
}

/// The value of a field in [`ParamTable::blank`].
trait Blank {
    const BLANK: Self;
}
impl Blank for f64 {
    const BLANK: Self = 0.0;
}
impl Blank for u32 {
    const BLANK: Self = 0;
}
impl<const N: usize> Blank for [f64; N] {
    const BLANK: Self = [0.0; N];
}
impl Blank for GuidanceMode {
    const BLANK: Self = GuidanceMode::Baseline;
}
impl Blank for IgnitionMode {
    const BLANK: Self = IgnitionMode::Time;
}
impl Blank for IipCutoffRule {
    const BLANK: Self = IipCutoffRule::WindowEntry;
}
impl Blank for IipPass {
    const BLANK: Self = IipPass::Descending;
}
impl Blank for IipCorrectionTable {
    const BLANK: Self = IipCorrectionTable::zero();
}

impl Frame for ParamTable {
    const KIND: FrameKind = FrameKind::ParamUpload;
    const VERSION: u8 = 7;
}

impl ParamTable {
    /// Format version of the table (the frame version of [`FrameKind::ParamUpload`]).
    pub const VERSION: u8 = <Self as Frame>::VERSION;

    /// The one validation of the table, run by the bench before it starts anything and by the
    /// flight program before it arms: every field against its declared range, then the fields
    /// against each other. The first violation found is returned.
    pub fn check(&self) -> Result<(), ParamError> {
        self.check_ranges()?;
        self.check_relations()
    }

    /// The rules between fields (each bound in SI, reported in the key's unit).
    fn check_relations(&self) -> Result<(), ParamError> {
        use ParamField as P;
        let dt = self.minor_cycle_s;
        let guidance_cycle_s = dt * f64::from(self.guidance_divider);
        let (lo, hi) = GUIDANCE_PERIOD_RANGE_S;
        range_si(
            P::GuidanceDivider,
            f64::from(self.guidance_divider),
            libm::ceil(lo / dt),
            libm::floor(hi / dt),
        )?;
        range_si(
            P::MaxStaleCycles,
            f64::from(self.max_stale_cycles),
            1.0,
            libm::floor(MAX_HOLD_S / dt),
        )?;
        range_si(
            P::IgnitionTimeout,
            self.ignition_timeout_s,
            f64::from(MIN_IGNITION_TIMEOUT_CYCLES) * dt,
            P::IgnitionTimeout.bounds().max,
        )?;
        // An IIP ignition needs a window of at least one guidance cycle to see the crossing.
        if self.ignition_mode == IgnitionMode::Iip {
            range_si(
                P::IgnitionWindow,
                self.ignition_window_s,
                guidance_cycle_s,
                P::IgnitionWindow.bounds().max,
            )?;
        }
        range_si(
            P::EngineTailOffImpulse,
            self.engine_tail_off_impulse_n_s,
            0.0,
            MAX_TAIL_OFF_FULL_THRUST_S * self.thrust_nominal_n,
        )?;
        range_si(
            P::RacsMinOnTime,
            self.racs_min_on_time_s,
            P::RacsMinOnTime.bounds().min,
            dt,
        )?;
        range_si(
            P::IipLatMax,
            self.iip_lat_max_rad,
            self.iip_lat_min_rad,
            P::IipLatMax.bounds().max * DEG,
        )?;
        range_si(
            P::IipWindowMargin,
            self.iip_window_margin_rad,
            0.0,
            MAX_IIP_MARGIN_FRACTION * (self.iip_lat_max_rad - self.iip_lat_min_rad),
        )?;
        // An aim outside the shrunk window would be a cut-off outside it.
        if self.iip_cutoff_rule == IipCutoffRule::Aim {
            range_si(
                P::IipAimLat,
                self.iip_aim_lat_rad,
                self.iip_lat_min_rad + self.iip_window_margin_rad,
                self.iip_lat_max_rad - self.iip_window_margin_rad,
            )?;
        }
        // The debris attitude is not measured: a gain on it would be silently dropped.
        for (field, k) in [
            (P::TvcGainBaseline, &self.tvc_gain_baseline),
            (P::TvcGainPaper, &self.tvc_gain_paper),
        ] {
            for i in [GAIN_ALPHA, GAIN_ALPHA_DOT] {
                range_si(field, k.get(i).copied().unwrap_or(f64::NAN), 0.0, 0.0)?;
            }
        }
        Ok(())
    }
}

/// Every declared field of the table, in table order.
pub fn table_specs() -> impl Iterator<Item = &'static ParamSpec> {
    ParamField::ALL.iter().map(|f| f.spec())
}

/// Every scenario key: the table's keyed fields, then the bench's own keys.
pub fn scenario_specs() -> impl Iterator<Item = &'static ParamSpec> {
    table_specs()
        .filter(|s| s.scenario_key().is_some())
        .chain(bench_keys::BENCH_KEYS.iter())
}

/// The declaration of a scenario key, if it is one.
pub fn scenario_spec(key: &str) -> Option<&'static ParamSpec> {
    scenario_specs().find(|s| s.key == key)
}

/// The table field a scenario key feeds, if the flight program uses it.
pub fn field_of_key(key: &str) -> Option<ParamField> {
    ParamField::ALL
        .iter()
        .copied()
        .find(|f| f.spec().scenario_key() == Some(key))
}

#[cfg(test)]
mod tests;

// The worst case of every field (postcard's maximum varint and option sizes) fits one wire buffer.
const _: () = assert!(crate::frame::max_frame_len::<ParamTable>() <= crate::frame::WIRE_CAPACITY);
