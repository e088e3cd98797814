//! `campaign.json`: the statistics of a campaign, computed from the rows of `runs.csv` alone
//! ([`statistics`] is a pure function of the rows), so the unsharded campaign and the merge of
//! its shards write the same file byte for byte.
//!
//! Definitions (every one is documented in the file's own field names too):
//! - **In-window rate** of a body: rows whose `*_in_window` cell is `true`, over every row of
//!   the arm (a run that ended without an impact point, or failed, counts as not in the
//!   window). `both`: both cells `true`. Interval: the 95 % Wilson score interval.
//! - **Footprint** of a body: the rows with both impact coordinates. Mean point: the
//!   normalized mean of the impacts' unit vectors (no longitude wrap to care about). The
//!   impacts are projected orthographically onto the tangent plane at the mean point (east,
//!   north km, Earth radius [`EARTH_RADIUS_KM`]); their sample covariance (n - 1) gives the
//!   ellipse, semi-axes `k sqrt(eigenvalue)` for k = 1 and 3.
//!   ellipse: its principal semi-axes `k sqrt(eigenvalue)` for k = 1 and 3 (`major_*`,
//!   `minor_*`, `major_axis_azimuth_deg`), and the along- and cross-track semi-extents
//!   `k sqrt(u' C u)` of that ellipse, u the along-track unit vector and its normal.
//!   **Along track** is the direction of the ground track, taken from the rows alone: the great
//!   circle through the mean AVUM impact and the mean debris impact of every row with both
//!   (all arms pooled: one orbit). Both bodies leave the same stack at the same cut-off and
//!   land on its ground track, the debris short of or beyond the AVUM by their different
//!   ballistic coefficients (about 160 km in the nominal case), so that line is the track; at
//!   each footprint's mean point the along-track direction is that great circle's
//!   (`along_track_from` = `"avum_debris_track"`). The principal axis of the points'
//!   covariance is not used for it: with the paper's IIP cut-off the footprint is a few km
//!   and its largest spread need not lie along the track (in the smoke campaign the debris
//!   cloud's major axis is 130 deg off the track), which would compare a cross-track length of
//!   one arm with an along-track length of the other. Only when no row has both impacts (or
//!   the two means are within 1 km) does the principal axis stand in for the track
//!   (`along_track_from` = `"principal_axis"`). Azimuths are from north towards east, in
//!   [0, 180).
//! - **Percentiles** (IIP error): nearest rank, the smallest value with at least p % of the
//!   values at or below it: sorted ascending, `x[ceil(p n / 100) - 1]`.
//! - **Paired comparison** of the two first arms, over the runs both flew (common random
//!   numbers): the difference of their both-in-window rates (first minus second) with the
//!   95 % interval of Newcombe's method 10 (Newcombe 1998, Statist. Med. 17:2635, "square and
//!   add" of the two Wilson intervals with the phi correlation of the pairs, phi corrected as
//!   in the paper: `max(AD - BC - n/2, 0)` when AD > BC). It keeps within [-1, 1], is not
//!   degenerate at 0 or n discordant pairs, and covers better than a Wald interval for the
//!   small counts of a few hundred runs.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::CampaignError;
use super::row::{self, RunKey, RunResults};

/// Mean Earth radius, km, of the tangent-plane projection.
pub const EARTH_RADIUS_KM: f64 = crate::sim::earth::MEAN_RADIUS_M / 1000.0;

/// The 0.975 quantile of the standard normal (95 % two-sided).
pub const Z95: f64 = 1.959_963_984_540_054;

/// What the statistics read of one row of `runs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatRow {
    /// Run index, 0-based.
    pub run: u64,
    /// Arm name.
    pub arm: String,
    /// `outcome`.
    pub outcome: String,
    /// `classification` (the judge's, DESIGN §12; empty in a `runs.csv` without the column).
    pub classification: String,
    /// `avum_in_window` is `true`.
    pub avum_in_window: bool,
    /// `debris_in_window` is `true`.
    pub debris_in_window: bool,
    /// AVUM impact (lat, lon), deg.
    pub avum_impact_deg: Option<(f64, f64)>,
    /// Debris impact (lat, lon), deg.
    pub debris_impact_deg: Option<(f64, f64)>,
    /// `iip_error_km`.
    pub iip_error_km: Option<f64>,
    /// `delta_v_mps`.
    pub delta_v_mps: Option<f64>,
    /// `propellant_used_kg`.
    pub propellant_used_kg: Option<f64>,
    /// `propellant_left_kg`.
    pub propellant_left_kg: Option<f64>,
    /// `delta_v_margin_mps`.
    pub delta_v_margin_mps: Option<f64>,
}

impl StatRow {
    /// The row of `runs.csv` (its key and results) as the statistics read it: an impact point
    /// needs both coordinates or neither.
    pub fn new(key: RunKey, results: RunResults) -> Result<Self, String> {
        let point = |lat: Option<f64>, lon: Option<f64>, body: &str| match (lat, lon) {
            (Some(lat), Some(lon)) => Ok(Some((lat, lon))),
            (None, None) => Ok(None),
            _ => Err(format!(
                "{body} impact: latitude and longitude must both be given or both empty"
            )),
        };
        if key.arm.is_empty() {
            return Err("`arm` is empty".into());
        }
        Ok(Self {
            run: key.run,
            arm: key.arm,
            avum_impact_deg: point(
                results.avum_impact_lat_deg,
                results.avum_impact_lon_deg,
                "avum",
            )?,
            debris_impact_deg: point(
                results.debris_impact_lat_deg,
                results.debris_impact_lon_deg,
                "debris",
            )?,
            outcome: results.outcome,
            classification: results.classification,
            avum_in_window: results.avum_in_window.unwrap_or(false),
            debris_in_window: results.debris_in_window.unwrap_or(false),
            iip_error_km: results.iip_error_km,
            delta_v_mps: results.delta_v_mps,
            propellant_used_kg: results.propellant_used_kg,
            propellant_left_kg: results.propellant_left_kg,
            delta_v_margin_mps: results.delta_v_margin_mps,
        })
    }
}

/// A count over a number of rows, with its rate and 95 % Wilson interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    /// Rows counted.
    pub count: u64,
    /// Rows in all.
    pub of: u64,
    /// count / of (null when of = 0).
    pub rate: Option<f64>,
    /// 95 % Wilson score interval [low, high] (null when of = 0).
    pub wilson95: Option<[f64; 2]>,
}

/// In-window rates of an arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InWindow {
    /// AVUM in the window.
    pub avum: Rate,
    /// Debris in the window.
    pub debris: Rate,
    /// Both in the window.
    pub both: Rate,
}

/// The impact footprint of one body in one arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Footprint {
    /// Impacts.
    pub impacts: u64,
    /// Mean impact latitude, deg.
    pub mean_lat_deg: f64,
    /// Mean impact longitude, deg, in (-180, 180].
    pub mean_lon_deg: f64,
    /// Where the along-track direction comes from: `avum_debris_track` or `principal_axis`.
    pub along_track_from: String,
    /// Azimuth of the along-track direction at the mean point, deg from north towards east,
    /// [0, 180). Null with fewer than 2 impacts.
    pub along_track_azimuth_deg: Option<f64>,
    /// Along-track semi-extent of the 1-sigma ellipse, km (null with fewer than 2 impacts).
    pub along_1sigma_km: Option<f64>,
    /// Cross-track semi-extent of the 1-sigma ellipse, km.
    pub cross_1sigma_km: Option<f64>,
    /// Along-track semi-extent of the 3-sigma ellipse, km.
    pub along_3sigma_km: Option<f64>,
    /// Cross-track semi-extent of the 3-sigma ellipse, km.
    pub cross_3sigma_km: Option<f64>,
    /// Azimuth of the ellipse's major axis, deg from north towards east, [0, 180).
    pub major_axis_azimuth_deg: Option<f64>,
    /// 1-sigma semi-major axis, km.
    pub major_1sigma_km: Option<f64>,
    /// 1-sigma semi-minor axis, km.
    pub minor_1sigma_km: Option<f64>,
}

/// Footprints of both bodies (null for a body without impacts).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Footprints {
    /// AVUM.
    pub avum: Option<Footprint>,
    /// Debris.
    pub debris: Option<Footprint>,
}

/// Nearest-rank percentiles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Percentiles {
    /// Values.
    pub n: u64,
    /// Median (nearest rank).
    pub p50: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// Mean, smallest and largest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// Values.
    pub n: u64,
    /// Mean.
    pub mean: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// Statistics of one arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmStats {
    /// Arm name.
    pub name: String,
    /// Rows (runs) of the arm.
    pub runs: u64,
    /// Rows per outcome.
    pub outcomes: BTreeMap<String, u64>,
    /// Rows per classification (what became of the stack: `both_in_window`,
    /// `uncontrolled_reentry`, `safe_in_orbit`, ...).
    pub classifications: BTreeMap<String, u64>,
    /// In-window rates.
    pub in_window: InWindow,
    /// The shortest along-track window that holds both bodies' impacts in
    /// [`WINDOW_COVERAGE`] of the runs.
    pub required_window: Option<RequiredWindow>,
    /// Every run without both bodies in the window, with what became of it.
    pub misses: Vec<Miss>,
    /// Impact footprints.
    pub footprint: Footprints,
    /// IIP error at cut-off, km (null without values).
    pub iip_error_km: Option<Percentiles>,
    /// Delta-v at cut-off, m/s.
    pub delta_v_mps: Option<Spread>,
    /// Propellant used, kg.
    pub propellant_used_kg: Option<Spread>,
    /// Propellant left at cut-off, kg: the propellant margin.
    pub propellant_left_kg: Option<Spread>,
    /// Delta-v AVUM alone could still give at cut-off, m/s: the delta-v margin.
    pub delta_v_margin_mps: Option<Spread>,
}

/// Share of the runs whose both impacts the required window holds (99.7 %, the 3-sigma
/// coverage of a normal).
pub const WINDOW_COVERAGE: f64 = 0.997;
/// Resamples of the percentile bootstrap of the required window's length.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;
/// Seed of the bootstrap's resampling (fixed: `campaign.json` is a pure function of the rows).
pub const BOOTSTRAP_SEED: u64 = 0x1a22_2026;

/// The shortest along-track window holding both bodies' impacts in [`WINDOW_COVERAGE`] of an
/// arm's runs: how narrow a window the arm's GNC can be given (issue 22). Along the great
/// circle of the AVUM-to-debris track ([`track_pole`]), km, downrange positive, from the
/// mean impact of all rows of the campaign projected on it. A run without both impacts cannot
/// be held by any window and counts against the coverage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RequiredWindow {
    /// Runs of the arm.
    pub runs: u64,
    /// Runs it may leave out: `floor((1 - coverage) runs)`.
    pub excluded_allowed: u64,
    /// Runs without both impacts (left out first).
    pub runs_without_both_impacts: u64,
    /// Length, km (null when the runs without both impacts are more than may be left out).
    pub length_km: Option<f64>,
    /// Its start and end along track, km.
    pub from_to_km: Option<[f64; 2]>,
    /// 95 % percentile-bootstrap interval of the length ([`BOOTSTRAP_RESAMPLES`] resamples of
    /// the runs with replacement, seed [`BOOTSTRAP_SEED`]), km.
    pub bootstrap95_km: Option<[f64; 2]>,
}

/// A run of an arm without both bodies in the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Miss {
    /// Run index.
    pub run: u64,
    /// The judge's classification.
    pub classification: String,
    /// The run's outcome.
    pub outcome: String,
    /// AVUM impact latitude, deg (null: none).
    pub avum_lat_deg: Option<f64>,
    /// Debris impact latitude, deg (null: none).
    pub debris_lat_deg: Option<f64>,
}

/// The paired difference of the two first arms' required window lengths.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowDifference {
    /// First arm's length minus the second's, km.
    pub difference_km: Option<f64>,
    /// 95 % paired percentile-bootstrap interval (the same run indices resampled for both
    /// arms, [`BOOTSTRAP_RESAMPLES`], seed [`BOOTSTRAP_SEED`]), km.
    pub bootstrap95_km: Option<[f64; 2]>,
}

/// The 3-sigma along-track footprint lengths of one arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FootprintLengths {
    /// Arm name.
    pub arm: String,
    /// AVUM 3-sigma along-track semi-axis, km.
    pub avum_along_3sigma_km: Option<f64>,
    /// Debris 3-sigma along-track semi-axis, km.
    pub debris_along_3sigma_km: Option<f64>,
}

/// The paired comparison of the two first arms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Paired {
    /// First arm.
    pub first: String,
    /// Second arm.
    pub second: String,
    /// Runs both arms flew.
    pub runs: u64,
    /// Runs with both bodies in the window in both arms.
    pub both_in_window_in_both: u64,
    /// ... in the first arm only.
    pub first_only: u64,
    /// ... in the second arm only.
    pub second_only: u64,
    /// ... in neither.
    pub neither: u64,
    /// Both-in-window rate of the first arm minus the second's, over these runs.
    pub both_in_window_rate_difference: Option<f64>,
    /// Its 95 % interval (Newcombe method 10).
    pub newcombe10_95: Option<[f64; 2]>,
    /// 3-sigma along-track footprint lengths, first arm then second, over all their rows.
    pub footprint_lengths: [FootprintLengths; 2],
    /// Required window lengths ([`RequiredWindow`]), first arm minus second, paired by run.
    pub required_window_difference: WindowDifference,
}

/// `campaign.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignStats {
    /// Format tag.
    pub format: String,
    /// Rows of runs.csv.
    pub rows: u64,
    /// Per arm, in the order the arms first appear in the rows (the file's order).
    pub arms: Vec<ArmStats>,
    /// Paired comparison of the two first arms (null with one arm).
    pub paired: Option<Paired>,
}

/// Format tag of `campaign.json`.
pub const FORMAT: &str = "plant-campaign-stats-3";

/// The 95 % Wilson score interval of `k` successes in `n`.
pub fn wilson95(k: u64, n: u64) -> Option<[f64; 2]> {
    if n == 0 || k > n {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let z2 = Z95 * Z95;
    let p = k / n;
    let d = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / d;
    let half = Z95 / d * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some([(centre - half).max(0.0), (centre + half).min(1.0)])
}

fn rate(count: u64, of: u64) -> Rate {
    Rate {
        count,
        of,
        rate: (of > 0).then(|| count as f64 / of as f64),
        wilson95: wilson95(count, of),
    }
}

/// Newcombe's method 10: 95 % interval of p1 - p2 for paired proportions from the 2x2 table of
/// pairs (a: both, b: first only, c: second only, d: neither).
pub fn newcombe10_95(a: u64, b: u64, c: u64, d: u64) -> Option<[f64; 2]> {
    let n = a + b + c + d;
    let [l1, u1] = wilson95(a + b, n)?;
    let [l2, u2] = wilson95(a + c, n)?;
    let nf = n as f64;
    let (af, bf, cf, df) = (a as f64, b as f64, c as f64, d as f64);
    let p1 = (af + bf) / nf;
    let p2 = (af + cf) / nf;
    let diff = p1 - p2;
    let denom = (af + bf) * (cf + df) * (af + cf) * (bf + df);
    let ad_bc = af * df - bf * cf;
    let corrected = if ad_bc > nf / 2.0 {
        ad_bc - nf / 2.0
    } else if ad_bc < 0.0 {
        ad_bc
    } else {
        0.0
    };
    let phi = if denom > 0.0 {
        corrected / denom.sqrt()
    } else {
        0.0
    };
    let lo = ((p1 - l1).powi(2) - 2.0 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2).powi(2))
        .max(0.0)
        .sqrt();
    let hi = ((p2 - l2).powi(2) - 2.0 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1).powi(2))
        .max(0.0)
        .sqrt();
    Some([(diff - lo).max(-1.0), (diff + hi).min(1.0)])
}

/// Nearest-rank percentile `p` (0 < p <= 100) of ascending `sorted` (non-empty).
pub fn nearest_rank(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let rank = ((p / 100.0) * n as f64).ceil() as usize;
    sorted[rank.clamp(1, n) - 1]
}

fn percentiles(values: &[f64]) -> Option<Percentiles> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    Some(Percentiles {
        n: v.len() as u64,
        p50: nearest_rank(&v, 50.0),
        p95: nearest_rank(&v, 95.0),
        max: v[v.len() - 1],
    })
}

fn spread(values: &[f64]) -> Option<Spread> {
    if values.is_empty() {
        return None;
    }
    Some(Spread {
        n: values.len() as u64,
        mean: values.iter().sum::<f64>() / values.len() as f64,
        min: values.iter().copied().fold(f64::INFINITY, f64::min),
        max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

fn unit(lat_deg: f64, lon_deg: f64) -> [f64; 3] {
    let (la, lo) = (lat_deg.to_radians(), lon_deg.to_radians());
    [la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalized(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

fn mean_unit(points: &[(f64, f64)]) -> Option<[f64; 3]> {
    let mut m = [0.0; 3];
    for &(la, lo) in points {
        let u = unit(la, lo);
        for i in 0..3 {
            m[i] += u[i];
        }
    }
    normalized(m)
}

/// The pole of the ground track: the unit normal of the great circle from the mean AVUM impact
/// to the mean debris impact of the rows with both (None when there is none, or the two means
/// are within 1 km).
pub fn track_pole(rows: &[StatRow]) -> Option<[f64; 3]> {
    type Points = Vec<(f64, f64)>;
    let (avum, debris): (Points, Points) = rows
        .iter()
        .filter_map(|r| Some((r.avum_impact_deg?, r.debris_impact_deg?)))
        .unzip();
    let (a, d) = (mean_unit(&avum)?, mean_unit(&debris)?);
    let p = cross(a, d);
    if dot(p, p).sqrt() * EARTH_RADIUS_KM < 1.0 {
        return None;
    }
    normalized(p)
}

/// The footprint of these impacts (lat, lon deg), along track the great circle of `pole`
/// (principal axis when None); None without impacts.
pub fn footprint(impacts: &[(f64, f64)], pole: Option<[f64; 3]>) -> Option<Footprint> {
    if impacts.is_empty() {
        return None;
    }
    let units: Vec<[f64; 3]> = impacts.iter().map(|&(la, lo)| unit(la, lo)).collect();
    let mut m = [0.0; 3];
    for u in &units {
        for i in 0..3 {
            m[i] += u[i];
        }
    }
    let norm = dot(m, m).sqrt();
    let m = if norm > 0.0 {
        [m[0] / norm, m[1] / norm, m[2] / norm]
    } else {
        units[0]
    };
    let lat0 = m[2].clamp(-1.0, 1.0).asin();
    let lon0 = m[1].atan2(m[0]);
    let mut lon0_deg = lon0.to_degrees();
    if lon0_deg <= -180.0 {
        lon0_deg += 360.0;
    }
    let mut fp = Footprint {
        impacts: impacts.len() as u64,
        mean_lat_deg: lat0.to_degrees(),
        mean_lon_deg: lon0_deg,
        along_track_from: String::new(),
        along_track_azimuth_deg: None,
        along_1sigma_km: None,
        cross_1sigma_km: None,
        along_3sigma_km: None,
        cross_3sigma_km: None,
        major_axis_azimuth_deg: None,
        major_1sigma_km: None,
        minor_1sigma_km: None,
    };
    if impacts.len() < 2 {
        fp.along_track_from = if pole.is_some() {
            "avum_debris_track"
        } else {
            "principal_axis"
        }
        .into();
        return Some(fp);
    }
    let east = [-lon0.sin(), lon0.cos(), 0.0];
    let north = [
        -lat0.sin() * lon0.cos(),
        -lat0.sin() * lon0.sin(),
        lat0.cos(),
    ];
    let pts: Vec<(f64, f64)> = units
        .iter()
        .map(|u| {
            (
                EARTH_RADIUS_KM * dot(*u, east),
                EARTH_RADIUS_KM * dot(*u, north),
            )
        })
        .collect();
    let n = pts.len() as f64;
    let me = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let mn = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut cee, mut cnn, mut cen) = (0.0, 0.0, 0.0);
    for (e, nn) in &pts {
        cee += (e - me) * (e - me);
        cnn += (nn - mn) * (nn - mn);
        cen += (e - me) * (nn - mn);
    }
    let (cee, cnn, cen) = (cee / (n - 1.0), cnn / (n - 1.0), cen / (n - 1.0));
    let mid = 0.5 * (cee + cnn);
    let r = (0.25 * (cee - cnn).powi(2) + cen * cen).sqrt();
    let (l_major, l_minor) = (mid + r, (mid - r).max(0.0));
    // Angle of the major axis from east towards north; azimuth is from north towards east.
    let theta = 0.5 * (2.0 * cen).atan2(cee - cnn);
    let major_az = (90.0 - theta.to_degrees()).rem_euclid(180.0);
    // Along-track unit vector (east, north) at the mean point.
    let track = pole.and_then(|p| {
        let t = normalized(cross(p, m))?;
        let (e, n) = (dot(t, east), dot(t, north));
        let l = (e * e + n * n).sqrt();
        (l > 1e-9).then(|| (e / l, n / l))
    });
    fp.along_track_from = if track.is_some() {
        "avum_debris_track"
    } else {
        "principal_axis"
    }
    .into();
    let (ue, un) = track.unwrap_or((theta.cos(), theta.sin()));
    let (ve, vn) = (un, -ue);
    let var = |a: f64, b: f64| (a * a * cee + 2.0 * a * b * cen + b * b * cnn).max(0.0);
    let (sa, sc) = (var(ue, un).sqrt(), var(ve, vn).sqrt());
    fp.along_track_azimuth_deg = Some(ue.atan2(un).to_degrees().rem_euclid(180.0));
    fp.along_1sigma_km = Some(sa);
    fp.cross_1sigma_km = Some(sc);
    fp.along_3sigma_km = Some(3.0 * sa);
    fp.cross_3sigma_km = Some(3.0 * sc);
    fp.major_axis_azimuth_deg = Some(major_az);
    fp.major_1sigma_km = Some(l_major.sqrt());
    fp.minor_1sigma_km = Some(l_minor.sqrt());
    Some(fp)
}

/// Along-track frame of the campaign: the reference point (the mean of every impact projected
/// on the track's great circle) and the downrange direction there.
#[derive(Debug, Clone, Copy)]
struct TrackFrame {
    origin: [f64; 3],
    downrange: [f64; 3],
}

impl TrackFrame {
    fn of(rows: &[StatRow], pole: [f64; 3]) -> Option<Self> {
        let all: Vec<(f64, f64)> = rows
            .iter()
            .flat_map(|r| [r.avum_impact_deg, r.debris_impact_deg])
            .flatten()
            .collect();
        let m = mean_unit(&all)?;
        let k = dot(pole, m);
        let origin = normalized([m[0] - k * pole[0], m[1] - k * pole[1], m[2] - k * pole[2]])?;
        Some(Self {
            origin,
            downrange: cross(pole, origin),
        })
    }

    /// Along-track coordinate of a point, km.
    fn along_km(&self, (lat, lon): (f64, f64)) -> f64 {
        let u = unit(lat, lon);
        EARTH_RADIUS_KM * dot(u, self.downrange).atan2(dot(u, self.origin))
    }

    /// Both impacts' along-track interval of a row, km.
    fn span(&self, r: &StatRow) -> Option<(f64, f64)> {
        let (a, d) = (
            self.along_km(r.avum_impact_deg?),
            self.along_km(r.debris_impact_deg?),
        );
        Some((a.min(d), a.max(d)))
    }
}

/// The shortest interval holding every span but `budget` of them: `(from, to)` km. Exact: the
/// best window leaves out the spans starting before it (the `a` lowest starts) and then the
/// spans ending after it (the highest ends among the rest), so trying every `a` in
/// `0..=budget` with the `budget - a` highest ends left out finds it.
pub fn shortest_window(spans: &[(f64, f64)], budget: usize) -> Option<(f64, f64)> {
    if spans.len() <= budget {
        return None;
    }
    let mut by_start = spans.to_vec();
    by_start.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut best: Option<(f64, f64)> = None;
    for a in 0..=budget {
        let mut rest = by_start[a..].to_vec();
        rest.sort_by(|x, y| y.1.total_cmp(&x.1));
        let kept = &rest[(budget - a).min(rest.len())..];
        let Some(from) = kept.iter().map(|x| x.0).min_by(f64::total_cmp) else {
            continue;
        };
        let to = kept.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
        if best.is_none_or(|(f, t)| to - from < t - f) {
            best = Some((from, to));
        }
    }
    best
}

/// How many of `n` runs the required window may leave out.
fn excluded_allowed(n: usize) -> usize {
    ((1.0 - WINDOW_COVERAGE) * n as f64 + 1e-9).floor() as usize
}

/// The required window's length of these spans (`None` per run without both impacts).
fn window_length_km(spans: &[Option<(f64, f64)>]) -> Option<f64> {
    let budget = excluded_allowed(spans.len());
    let missing = spans.iter().filter(|s| s.is_none()).count();
    let held: Vec<(f64, f64)> = spans.iter().flatten().copied().collect();
    let (from, to) = shortest_window(&held, budget.checked_sub(missing)?)?;
    Some(to - from)
}

/// SplitMix64: the bootstrap's deterministic resampling stream.
struct SplitMix(u64);

impl SplitMix {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((u128::from(z) * n as u128) >> 64) as usize
    }
}

/// 95 % percentile interval of `f` over [`BOOTSTRAP_RESAMPLES`] resamples of `0..n` (indices
/// with replacement); resamples where `f` is undefined are left out (`None` if more than 5 %
/// are).
fn bootstrap95(n: usize, f: &dyn Fn(&[usize]) -> Option<f64>) -> Option<[f64; 2]> {
    if n == 0 {
        return None;
    }
    let mut rng = SplitMix(BOOTSTRAP_SEED);
    let mut idx = vec![0; n];
    let mut v = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
    for _ in 0..BOOTSTRAP_RESAMPLES {
        idx.iter_mut().for_each(|i| *i = rng.below(n));
        if let Some(x) = f(&idx) {
            v.push(x);
        }
    }
    if v.len() * 20 < BOOTSTRAP_RESAMPLES * 19 {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some([nearest_rank(&v, 2.5), nearest_rank(&v, 97.5)])
}

fn required_window(spans: &[Option<(f64, f64)>]) -> RequiredWindow {
    let budget = excluded_allowed(spans.len());
    let missing = spans.iter().filter(|s| s.is_none()).count();
    let held: Vec<(f64, f64)> = spans.iter().flatten().copied().collect();
    let w = budget
        .checked_sub(missing)
        .and_then(|b| shortest_window(&held, b));
    RequiredWindow {
        runs: spans.len() as u64,
        excluded_allowed: budget as u64,
        runs_without_both_impacts: missing as u64,
        length_km: w.map(|(f, t)| t - f),
        from_to_km: w.map(|(f, t)| [f, t]),
        bootstrap95_km: bootstrap95(spans.len(), &|idx| {
            let s: Vec<_> = idx.iter().map(|&i| spans[i]).collect();
            window_length_km(&s)
        }),
    }
}

fn arm_stats(
    name: &str,
    rows: &[&StatRow],
    pole: Option<[f64; 3]>,
    frame: Option<TrackFrame>,
) -> ArmStats {
    let n = rows.len() as u64;
    let mut outcomes = BTreeMap::new();
    let mut classifications = BTreeMap::new();
    for r in rows {
        *outcomes.entry(r.outcome.clone()).or_insert(0) += 1;
        *classifications.entry(r.classification.clone()).or_insert(0) += 1;
    }
    let misses = rows
        .iter()
        .filter(|r| !(r.avum_in_window && r.debris_in_window))
        .map(|r| Miss {
            run: r.run,
            classification: r.classification.clone(),
            outcome: r.outcome.clone(),
            avum_lat_deg: r.avum_impact_deg.map(|p| p.0),
            debris_lat_deg: r.debris_impact_deg.map(|p| p.0),
        })
        .collect();
    let count = |f: &dyn Fn(&StatRow) -> bool| rows.iter().filter(|r| f(r)).count() as u64;
    let avum: Vec<(f64, f64)> = rows.iter().filter_map(|r| r.avum_impact_deg).collect();
    let debris: Vec<(f64, f64)> = rows.iter().filter_map(|r| r.debris_impact_deg).collect();
    let values = |f: &dyn Fn(&StatRow) -> Option<f64>| -> Vec<f64> {
        rows.iter().filter_map(|r| f(r)).collect()
    };
    ArmStats {
        name: name.to_string(),
        runs: n,
        outcomes,
        classifications,
        required_window: frame.map(|f| {
            let spans: Vec<_> = rows.iter().map(|r| f.span(r)).collect();
            required_window(&spans)
        }),
        misses,
        in_window: InWindow {
            avum: rate(count(&|r| r.avum_in_window), n),
            debris: rate(count(&|r| r.debris_in_window), n),
            both: rate(count(&|r| r.avum_in_window && r.debris_in_window), n),
        },
        footprint: Footprints {
            avum: footprint(&avum, pole),
            debris: footprint(&debris, pole),
        },
        iip_error_km: percentiles(&values(&|r| r.iip_error_km)),
        delta_v_mps: spread(&values(&|r| r.delta_v_mps)),
        propellant_used_kg: spread(&values(&|r| r.propellant_used_kg)),
        propellant_left_kg: spread(&values(&|r| r.propellant_left_kg)),
        delta_v_margin_mps: spread(&values(&|r| r.delta_v_margin_mps)),
    }
}

fn lengths(a: &ArmStats) -> FootprintLengths {
    FootprintLengths {
        arm: a.name.clone(),
        avum_along_3sigma_km: a.footprint.avum.as_ref().and_then(|f| f.along_3sigma_km),
        debris_along_3sigma_km: a.footprint.debris.as_ref().and_then(|f| f.along_3sigma_km),
    }
}

/// The statistics of these rows (a pure function of them: the same rows give the same value).
pub fn statistics(rows: &[StatRow]) -> CampaignStats {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.arm.as_str()) {
            names.push(&r.arm);
        }
    }
    let pole = track_pole(rows);
    let frame = pole.and_then(|p| TrackFrame::of(rows, p));
    let arms: Vec<ArmStats> = names
        .iter()
        .map(|name| {
            let of: Vec<&StatRow> = rows.iter().filter(|r| r.arm == *name).collect();
            arm_stats(name, &of, pole, frame)
        })
        .collect();
    let paired = (arms.len() >= 2).then(|| {
        let both = |arm: &str| -> BTreeMap<u64, bool> {
            rows.iter()
                .filter(|r| r.arm == arm)
                .map(|r| (r.run, r.avum_in_window && r.debris_in_window))
                .collect()
        };
        let (first, second) = (both(names[0]), both(names[1]));
        let (mut a, mut b, mut c, mut d) = (0, 0, 0, 0);
        for (run, x) in &first {
            match (x, second.get(run)) {
                (true, Some(true)) => a += 1,
                (true, Some(false)) => b += 1,
                (false, Some(true)) => c += 1,
                (false, Some(false)) => d += 1,
                (_, None) => {}
            }
        }
        let n = a + b + c + d;
        // The runs both arms flew, in run order: their spans side by side.
        let spans = |arm: &str| -> BTreeMap<u64, Option<(f64, f64)>> {
            rows.iter()
                .filter(|r| r.arm == arm)
                .map(|r| (r.run, frame.and_then(|f| f.span(r))))
                .collect()
        };
        let (s1, s2) = (spans(names[0]), spans(names[1]));
        type Span = Option<(f64, f64)>;
        let pairs: Vec<(Span, Span)> = s1
            .iter()
            .filter_map(|(run, x)| Some((*x, *s2.get(run)?)))
            .collect();
        let difference = |idx: &mut dyn Iterator<Item = usize>| -> Option<f64> {
            let (p, q): (Vec<_>, Vec<_>) = idx.map(|i| pairs[i]).unzip();
            Some(window_length_km(&p)? - window_length_km(&q)?)
        };
        let required_window_difference = WindowDifference {
            difference_km: frame.and_then(|_| difference(&mut (0..pairs.len()))),
            bootstrap95_km: frame.and_then(|_| {
                bootstrap95(pairs.len(), &|idx| difference(&mut idx.iter().copied()))
            }),
        };
        Paired {
            first: names[0].to_string(),
            second: names[1].to_string(),
            runs: n,
            both_in_window_in_both: a,
            first_only: b,
            second_only: c,
            neither: d,
            both_in_window_rate_difference: (n > 0).then(|| (b as f64 - c as f64) / n as f64),
            newcombe10_95: newcombe10_95(a, b, c, d),
            footprint_lengths: [lengths(&arms[0]), lengths(&arms[1])],
            required_window_difference,
        }
    });
    CampaignStats {
        format: FORMAT.to_string(),
        rows: rows.len() as u64,
        arms,
        paired,
    }
}

/// `campaign.json` text of these statistics (pretty, fields in declaration order, ends with a
/// newline).
pub fn json_text(stats: &CampaignStats) -> String {
    let mut t = serde_json::to_string_pretty(stats)
        .unwrap_or_else(|e| format!("{{\"error\": {:?}}}", e.to_string()));
    t.push('\n');
    t
}

/// Parses the rows of a `runs.csv` text (read from `path`, named in errors).
pub fn parse_rows(text: &str, path: &Path) -> Result<Vec<StatRow>, CampaignError> {
    let err = |line: usize, message: String| CampaignError {
        path: path.to_path_buf(),
        line: Some(line),
        message,
    };
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = r
        .headers()
        .map_err(|e| err(1, format!("cannot read the header: {e}")))?
        .clone();
    row::check_header(&header).map_err(|m| err(1, m))?;
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| err(line, format!("{e}")))?;
        let key: RunKey = row::read_columns(&rec, &header).map_err(|m| err(line, m))?;
        let results: RunResults = row::read_columns(&rec, &header).map_err(|m| err(line, m))?;
        rows.push(StatRow::new(key, results).map_err(|m| err(line, m))?);
    }
    Ok(rows)
}

/// Reads `csv_path` and writes the statistics of its rows to `json_path`.
pub fn write_campaign_json(
    csv_path: &Path,
    json_path: &Path,
) -> Result<CampaignStats, CampaignError> {
    let text = std::fs::read_to_string(csv_path).map_err(|e| CampaignError {
        path: csv_path.to_path_buf(),
        line: None,
        message: format!("cannot read: {e}"),
    })?;
    let stats = statistics(&parse_rows(&text, csv_path)?);
    crate::bench::out_dir::write_atomically(json_path, json_text(&stats).as_bytes()).map_err(
        |e| CampaignError {
            path: json_path.to_path_buf(),
            line: None,
            message: format!("cannot write: {e}"),
        },
    )?;
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
    }

    /// The point at (east, north) km on the tangent plane at (lat0, lon0): inverse of the
    /// orthographic projection.
    fn at(lat0: f64, lon0: f64, e_km: f64, n_km: f64) -> (f64, f64) {
        let (la, lo) = (lat0.to_radians(), lon0.to_radians());
        let u = unit(lat0, lon0);
        let east = [-lo.sin(), lo.cos(), 0.0];
        let north = [-la.sin() * lo.cos(), -la.sin() * lo.sin(), la.cos()];
        let (x, y) = (e_km / EARTH_RADIUS_KM, n_km / EARTH_RADIUS_KM);
        let z = (1.0 - x * x - y * y).sqrt();
        let p: Vec<f64> = (0..3)
            .map(|i| z * u[i] + x * east[i] + y * north[i])
            .collect();
        (p[2].asin().to_degrees(), p[1].atan2(p[0]).to_degrees())
    }

    fn row(run: u64, arm: &str, avum: bool, debris: bool) -> StatRow {
        StatRow {
            run,
            arm: arm.into(),
            outcome: "disposed".into(),
            classification: String::new(),
            avum_in_window: avum,
            debris_in_window: debris,
            avum_impact_deg: None,
            debris_impact_deg: None,
            iip_error_km: None,
            delta_v_mps: None,
            propellant_used_kg: None,
            propellant_left_kg: None,
            delta_v_margin_mps: None,
        }
    }

    #[test]
    fn campaign_wilson_interval_matches_the_hand_computed_ones() {
        let [lo, hi] = wilson95(8, 10).expect("interval");
        close(lo, 0.490, 5e-4);
        close(hi, 0.943, 5e-4);
        // 0 of 10: [0, 0.278]; 10 of 10: [0.722, 1].
        let [lo, hi] = wilson95(0, 10).expect("interval");
        close(lo, 0.0, 1e-12);
        close(hi, 0.2775, 5e-4);
        let [lo, hi] = wilson95(10, 10).expect("interval");
        close(lo, 0.7225, 5e-4);
        close(hi, 1.0, 1e-12);
        assert_eq!(wilson95(0, 0), None);
        assert_eq!(wilson95(3, 2), None);
    }

    #[test]
    fn campaign_newcombe_interval_matches_the_paper_example() {
        // Newcombe (1998)'s paired table (36, 12, 2, 0), method 10: 0.0569 to 0.3404 (from an
        // independent script of the published formulas).
        let [lo, hi] = newcombe10_95(36, 12, 2, 0).expect("interval");
        close(lo, 0.0569, 5e-5);
        close(hi, 0.3404, 5e-5);
        // No discordant pair: the interval contains 0 and stays in [-1, 1].
        let [lo, hi] = newcombe10_95(5, 0, 0, 5).expect("interval");
        assert!(lo < 0.0 && hi > 0.0 && lo >= -1.0 && hi <= 1.0);
        assert_eq!(newcombe10_95(0, 0, 0, 0), None);
    }

    #[test]
    fn campaign_shortest_window_leaves_out_the_spans_that_cost_most() {
        // Ten spans of 1 km at 0..9 km, one far uprange and one far downrange.
        let mut spans: Vec<(f64, f64)> = (0..10)
            .map(|i| (f64::from(i), f64::from(i) + 1.0))
            .collect();
        spans.push((-100.0, -99.0));
        spans.push((200.0, 201.0));
        assert_eq!(shortest_window(&spans, 0), Some((-100.0, 201.0)));
        // One left out: either far end, the downrange one the cheaper.
        assert_eq!(shortest_window(&spans, 1), Some((-100.0, 10.0)));
        assert_eq!(shortest_window(&spans, 2), Some((0.0, 10.0)));
        // A third: the cheaper end of the ten goes too.
        assert_eq!(shortest_window(&spans, 3), Some((0.0, 9.0)));
        // One span that both starts first and ends last: one exclusion removes both ends.
        let wide = vec![(-50.0, 50.0), (0.0, 1.0), (0.5, 2.0)];
        assert_eq!(shortest_window(&wide, 1), Some((0.0, 2.0)));
        assert_eq!(shortest_window(&wide, 3), None);
        // Brute force over every subset of a small set agrees.
        let small = [
            (3.0, 4.0),
            (0.0, 9.0),
            (1.0, 2.0),
            (5.0, 5.5),
            (-2.0, 1.0),
            (2.0, 7.0),
        ];
        for budget in 0..4 {
            let mut best = f64::INFINITY;
            for mask in 0u32..64 {
                if mask.count_ones() as usize != small.len() - budget {
                    continue;
                }
                let kept: Vec<_> = (0..6)
                    .filter(|i| mask & (1 << i) != 0)
                    .map(|i| small[i])
                    .collect();
                let lo = kept.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
                let hi = kept.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
                best = best.min(hi - lo);
            }
            let (f, t) = shortest_window(&small, budget).expect("window");
            close(t - f, best, 1e-12);
        }
    }

    #[test]
    fn campaign_required_window_and_its_bootstrap() {
        // 1000 runs, both impacts at along-track k/10 and k/10 + 2 km (k = 0..999): the window
        // may leave out 3 runs, so 99.8 + 2 = 101.7 km after leaving out the 3 at one end.
        let spans: Vec<Option<(f64, f64)>> = (0..1000)
            .map(|k| Some((f64::from(k) / 10.0, f64::from(k) / 10.0 + 2.0)))
            .collect();
        let w = required_window(&spans);
        assert_eq!(w.excluded_allowed, 3);
        close(w.length_km.expect("length"), 99.9 - 0.3 + 2.0, 1e-9);
        let [lo, hi] = w.bootstrap95_km.expect("interval");
        assert!(
            lo <= w.length_km.unwrap() && w.length_km.unwrap() <= hi + 1e-9,
            "{lo} {hi}"
        );
        assert!(hi - lo < 5.0, "{lo} {hi}");
        // Four runs without both impacts: more than may be left out.
        let mut holed = spans.clone();
        for s in holed.iter_mut().take(4) {
            *s = None;
        }
        let w = required_window(&holed);
        assert_eq!((w.runs_without_both_impacts, w.length_km), (4, None));
    }

    #[test]
    fn campaign_percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(nearest_rank(&v, 50.0), 10.0);
        assert_eq!(nearest_rank(&v, 95.0), 19.0);
        assert_eq!(nearest_rank(&v, 100.0), 20.0);
        assert_eq!(nearest_rank(&[7.0], 50.0), 7.0);
        let p = percentiles(&[3.0, 1.0, 2.0]).expect("values");
        assert_eq!((p.p50, p.p95, p.max), (2.0, 3.0, 3.0));
    }

    #[test]
    fn campaign_ellipse_of_points_on_known_axes_gives_those_axes() {
        // Four points at +-x along an axis of azimuth 30 deg and +-y across it, about
        // (-45, 170): sample variances 2 x^2 / 3 and 2 y^2 / 3.
        let (lat0, lon0, az) = (-45.0_f64, 170.0_f64, 30.0_f64);
        let (sigma_along, sigma_cross) = (40.0, 8.0);
        let k = (1.5_f64).sqrt();
        let (x, y) = (k * sigma_along, k * sigma_cross);
        let (sa, ca) = az.to_radians().sin_cos();
        // Along-track unit (east, north) = (sin az, cos az); across = (cos az, -sin az).
        let pts = [
            at(lat0, lon0, x * sa, x * ca),
            at(lat0, lon0, -x * sa, -x * ca),
            at(lat0, lon0, y * ca, -y * sa),
            at(lat0, lon0, -y * ca, y * sa),
        ];
        let f = footprint(&pts, None).expect("footprint");
        close(f.mean_lat_deg, lat0, 1e-9);
        close(f.mean_lon_deg, lon0, 1e-9);
        close(f.along_track_azimuth_deg.expect("axis"), az, 1e-6);
        close(f.along_1sigma_km.expect("1s"), sigma_along, 1e-6);
        close(f.cross_1sigma_km.expect("1s"), sigma_cross, 1e-6);
        close(f.along_3sigma_km.expect("3s"), 3.0 * sigma_along, 1e-6);
        close(f.cross_3sigma_km.expect("3s"), 3.0 * sigma_cross, 1e-6);
        assert_eq!(f.along_track_from, "principal_axis");
        close(f.major_axis_azimuth_deg.expect("axis"), az, 1e-6);
        close(f.major_1sigma_km.expect("1s"), sigma_along, 1e-6);
        close(f.minor_1sigma_km.expect("1s"), sigma_cross, 1e-6);
        // Along a ground track: the track of azimuth 30 deg gives the same lengths; the
        // track at 120 deg (across this cloud) swaps them, the ellipse staying put.
        let track = |az_deg: f64| {
            let (s, c) = az_deg.to_radians().sin_cos();
            let (la, lo) = (lat0.to_radians(), lon0.to_radians());
            let east = [-lo.sin(), lo.cos(), 0.0];
            let north = [-la.sin() * lo.cos(), -la.sin() * lo.sin(), la.cos()];
            let dir = [0, 1, 2].map(|i| s * east[i] + c * north[i]);
            cross(unit(lat0, lon0), dir)
        };
        let f = footprint(&pts, Some(track(30.0))).expect("footprint");
        assert_eq!(f.along_track_from, "avum_debris_track");
        close(f.along_track_azimuth_deg.expect("axis"), 30.0, 1e-6);
        close(f.along_1sigma_km.expect("1s"), sigma_along, 1e-6);
        close(f.cross_3sigma_km.expect("3s"), 3.0 * sigma_cross, 1e-6);
        let f = footprint(&pts, Some(track(120.0))).expect("footprint");
        close(f.along_track_azimuth_deg.expect("axis"), 120.0, 1e-6);
        close(f.along_1sigma_km.expect("1s"), sigma_cross, 1e-6);
        close(f.cross_1sigma_km.expect("1s"), sigma_along, 1e-6);
        close(f.major_axis_azimuth_deg.expect("axis"), 30.0, 1e-6);
        // The track pole of the rows: AVUM impacts about the equator at lon 0, debris at lon 1:
        // an east-west track.
        let mut rows = vec![row(0, "a", true, true), row(1, "a", true, true)];
        rows[0].avum_impact_deg = Some((-0.5, 0.0));
        rows[0].debris_impact_deg = Some((0.0, 1.0));
        rows[1].avum_impact_deg = Some((0.5, 0.0));
        rows[1].debris_impact_deg = Some((0.0, 1.0));
        let s = statistics(&rows);
        let f = s.arms[0].footprint.avum.as_ref().expect("footprint");
        assert_eq!(f.along_track_from, "avum_debris_track");
        close(f.along_track_azimuth_deg.expect("axis"), 90.0, 1e-6);
        // The two AVUM impacts are 1 deg apart north-south: all of it across the track.
        close(f.along_1sigma_km.expect("1s"), 0.0, 1e-6);
        close(
            f.cross_1sigma_km.expect("1s"),
            EARTH_RADIUS_KM * 0.5_f64.to_radians().sin() * 2.0_f64.sqrt(),
            1e-3,
        );
        // Across the antimeridian: the same cloud about lon 180 has the same ellipse.
        let pts: Vec<(f64, f64)> = [(x, 0.0), (-x, 0.0), (0.0, y), (0.0, -y)]
            .iter()
            .map(|&(e, n)| at(10.0, 180.0, e, n))
            .collect();
        let f = footprint(&pts, None).expect("footprint");
        close(f.mean_lon_deg, 180.0, 1e-9);
        close(f.along_track_azimuth_deg.expect("axis"), 90.0, 1e-6);
        close(f.along_1sigma_km.expect("1s"), sigma_along, 1e-6);
        // One impact: a mean and no ellipse.
        let f = footprint(&[(1.0, 2.0)], None).expect("footprint");
        assert_eq!(f.along_1sigma_km, None);
        assert!(footprint(&[], None).is_none());
    }

    #[test]
    fn campaign_statistics_count_rates_and_pair_the_runs() {
        let mut rows = Vec::new();
        for run in 0..10 {
            let mut a = row(run, "paper", run < 8, true);
            a.delta_v_mps = Some(100.0 + run as f64);
            a.iip_error_km = Some(run as f64);
            let mut b = row(run, "base", run < 5, run != 0);
            b.outcome = if run == 9 {
                "fault".into()
            } else {
                "disposed".into()
            };
            rows.push(a);
            rows.push(b);
        }
        let s = statistics(&rows);
        assert_eq!(s.rows, 20);
        assert_eq!(s.arms.len(), 2);
        let (p, b) = (&s.arms[0], &s.arms[1]);
        assert_eq!((p.name.as_str(), b.name.as_str()), ("paper", "base"));
        assert_eq!(p.runs, 10);
        assert_eq!(p.in_window.both.count, 8);
        close(p.in_window.both.wilson95.expect("ci")[0], 0.490, 5e-4);
        assert_eq!(b.in_window.avum.count, 5);
        assert_eq!(b.in_window.debris.count, 9);
        assert_eq!(b.in_window.both.count, 4);
        assert_eq!(b.outcomes.get("fault"), Some(&1));
        assert_eq!(b.outcomes.get("disposed"), Some(&9));
        let dv = p.delta_v_mps.as_ref().expect("dv");
        assert_eq!((dv.n, dv.mean, dv.min, dv.max), (10, 104.5, 100.0, 109.0));
        let iip = p.iip_error_km.as_ref().expect("iip");
        assert_eq!((iip.p50, iip.p95, iip.max), (4.0, 9.0, 9.0));
        assert!(b.delta_v_mps.is_none() && p.footprint.avum.is_none());
        let pr = s.paired.as_ref().expect("paired");
        assert_eq!(
            (
                pr.runs,
                pr.both_in_window_in_both,
                pr.first_only,
                pr.second_only,
                pr.neither
            ),
            (10, 4, 4, 0, 2)
        );
        close(pr.both_in_window_rate_difference.expect("diff"), 0.4, 1e-12);
        // A run only one arm flew is not paired.
        let mut some = rows.clone();
        some.pop();
        assert_eq!(statistics(&some).paired.expect("paired").runs, 9);
        // Same rows, same bytes; the fields in their declared order.
        let t = json_text(&s);
        assert_eq!(t, json_text(&statistics(&rows)));
        let i = |k: &str| t.find(k).expect(k);
        assert!(i("\"format\"") < i("\"rows\"") && i("\"rows\"") < i("\"arms\""));
        assert!(
            i("\"in_window\"") < i("\"footprint\"") && i("\"footprint\"") < i("\"iip_error_km\"")
        );
    }

    #[test]
    fn campaign_rows_are_read_from_runs_csv_and_bad_cells_are_named() {
        let path = Path::new("x/runs.csv");
        let text = "run,arm,seed,avum.thrust_n,outcome,avum_in_window,debris_in_window,\
                    avum_impact_lat_deg,avum_impact_lon_deg,debris_impact_lat_deg,\
                    debris_impact_lon_deg,iip_error_km,cutoff_time_s,delta_v_mps,\
                    propellant_used_kg,propellant_left_kg,delta_v_margin_mps,\
                    max_tether_tension_n,max_attitude_error_deg,ok\n\
                    0,paper,5,2400.0,disposed,true,false,-40.0,170.0,-41.0,171.0,1.5,10.0,120.0,300.0,100.0,400.0,10.0,1.0,true\n\
                    0,base,5,2400.0,fault,,,,,,,,,,,,,,,false\n";
        let rows = parse_rows(text, path).expect("rows");
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].avum_impact_deg, Some((-40.0, 170.0)));
        assert!(rows[0].avum_in_window && !rows[0].debris_in_window);
        assert_eq!(rows[1].iip_error_km, None);
        assert_eq!(rows[0].propellant_left_kg, Some(100.0));
        assert_eq!(rows[0].delta_v_margin_mps, Some(400.0));
        assert_eq!(rows[1].outcome, "fault");
        let bad = text.replace("-41.0,", "x,");
        let e = parse_rows(&bad, path).expect_err("refused").to_string();
        assert!(
            e.contains("x/runs.csv:2:") && e.contains("debris_impact_lat_deg"),
            "{e}"
        );
        let bad = text
            .replace(",ok\n", "\n")
            .replace("avum_in_window", "avum_in");
        let e = parse_rows(&bad, path).expect_err("refused").to_string();
        assert!(
            e.contains("x/runs.csv:1: no column `avum_in_window`"),
            "{e}"
        );
    }
}
