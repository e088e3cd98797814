//! Nichols plots of the TVC loop broken at the actuator (paper Fig. 2), as PNG and SVG.
//!
//! Text is rendered with DejaVu Sans embedded from the `dejavu` crate through plotters' `ab_glyph`
//! backend, so no system font is needed. As in the paper's Fig. 2, a small damping is added to the
//! pendulum modes for readability (hinge dampers, [`super::linear_model::hinge_damping_matrix`]);
//! the margins printed on the plot are those of the undamped model.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::AnalysisError;
use super::eigen::eigenvalues;
use super::linear_model::{StateSpace, state_space};
use super::nichols::{LoopMargins, NicholsPoint, frequency_grid, loop_transfer, nichols_curve};
use super::params::{GainVector, PlanarModelParams};
use super::report::{AnalysisReport, fmt_sig};
use crate::ground::fonts::FONT;
use crate::ground::plot_out::{DrawError, write_png, write_svg};

/// Plot size in pixels.
const PLOT_SIZE_PX: (u32, u32) = (1100, 800);
/// Gain axis limits (dB): the curve is clipped to this band.
const GAIN_AXIS_DB: (f64, f64) = (-60.0, 80.0);
/// Frequencies (rad/s) marked along the curve.
const FREQ_MARKS_RAD_S: [f64; 6] = [1e-3, 1e-2, 0.1, 0.3, 3.0, 10.0];

fn plot_error(path: &Path, e: impl core::fmt::Display) -> AnalysisError {
    AnalysisError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Everything drawn on one Nichols chart.
struct NicholsChart<'a> {
    title: String,
    curve: Vec<NicholsPoint>,
    /// Points at the open-loop pendulum pole frequencies (circles in Fig. 2), with labels.
    mode_points: Vec<(NicholsPoint, String)>,
    /// Points at [`FREQ_MARKS_RAD_S`].
    freq_points: Vec<NicholsPoint>,
    margins: &'a LoopMargins,
}

fn fmt_opt(x: Option<f64>, unit: &str) -> String {
    x.map_or_else(|| "none".to_string(), |v| format!("{v:.1} {unit}"))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart_data: &NicholsChart<'_>,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let visible: Vec<&NicholsPoint> = chart_data
        .curve
        .iter()
        .filter(|p| p.gain_db >= GAIN_AXIS_DB.0 && p.gain_db <= GAIN_AXIS_DB.1)
        .collect();
    let pmin = visible
        .iter()
        .map(|p| p.phase_deg)
        .fold(f64::INFINITY, f64::min);
    let pmax = visible
        .iter()
        .map(|p| p.phase_deg)
        .fold(f64::NEG_INFINITY, f64::max);
    let (pmin, pmax) = if pmin.is_finite() && pmax.is_finite() {
        (pmin, pmax)
    } else {
        (-360.0, 0.0)
    };
    let x0 = (pmin / 90.0).floor() * 90.0 - 30.0;
    let x1 = (pmax / 90.0).ceil() * 90.0 + 30.0;
    let mut chart = ChartBuilder::on(root)
        .caption(&chart_data.title, (FONT, 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, GAIN_AXIS_DB.0..GAIN_AXIS_DB.1)?;
    chart
        .configure_mesh()
        .x_desc("phase of L(jw) (deg)")
        .y_desc("gain of L(jw) (dB)")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_labels(12)
        .y_labels(15)
        .draw()?;
    // 0 dB line.
    chart.draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.mix(0.4)))?;
    // Critical points (2k+1) 180 deg, 0 dB.
    let k_lo = ((x0 - 180.0) / 360.0).ceil() as i64;
    let k_hi = ((x1 - 180.0) / 360.0).floor() as i64;
    let crit: Vec<(f64, f64)> = (k_lo..=k_hi)
        .map(|k| (360.0 * k as f64 + 180.0, 0.0))
        .collect();
    chart
        .draw_series(crit.iter().map(|&c| Cross::new(c, 9, RED.stroke_width(3))))?
        .label("critical point (2k+1)·180°, 0 dB")
        .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(3)));
    // The curve, split where it leaves the gain band so that clipped parts do not draw chords.
    let mut segment: Vec<(f64, f64)> = Vec::new();
    let mut segments: Vec<Vec<(f64, f64)>> = Vec::new();
    // Also split at phase jumps through undamped zeros on the imaginary axis (|L| -> 0 there,
    // e.g. the tether pendulum for the baseline law, which does not feed back theta).
    let mut last_phase: Option<f64> = None;
    for p in &chart_data.curve {
        let jump = last_phase.is_some_and(|ph| (p.phase_deg - ph).abs() > 90.0);
        last_phase = Some(p.phase_deg);
        if jump && !segment.is_empty() {
            segments.push(core::mem::take(&mut segment));
        }
        if p.gain_db >= GAIN_AXIS_DB.0 - 20.0 && p.gain_db <= GAIN_AXIS_DB.1 + 20.0 {
            segment.push((p.phase_deg, p.gain_db));
        } else if !segment.is_empty() {
            segments.push(core::mem::take(&mut segment));
        }
    }
    if !segment.is_empty() {
        segments.push(segment);
    }
    for (i, seg) in segments.into_iter().enumerate() {
        let series = chart.draw_series(LineSeries::new(seg, BLUE.stroke_width(2)))?;
        if i == 0 {
            series
                .label("L(jw) = K (jwI - A)^-1 B, w = 1e-4..1e2 rad/s")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        }
    }
    // Frequency marks.
    for p in &chart_data.freq_points {
        if p.gain_db < GAIN_AXIS_DB.0 || p.gain_db > GAIN_AXIS_DB.1 {
            continue;
        }
        chart.draw_series([Circle::new((p.phase_deg, p.gain_db), 3, BLACK.filled())])?;
        chart.draw_series([Text::new(
            format!("{} rad/s", p.freq_rad_s),
            (p.phase_deg + 4.0, p.gain_db + 1.5),
            (FONT, 14),
        )])?;
    }
    // Open-loop pendulum poles (circles of Fig. 2).
    for (p, label) in &chart_data.mode_points {
        let y = p.gain_db.clamp(GAIN_AXIS_DB.0, GAIN_AXIS_DB.1);
        chart.draw_series([Circle::new((p.phase_deg, y), 8, GREEN.stroke_width(3))])?;
        let near_right = p.phase_deg > x1 - 0.3 * (x1 - x0);
        let (dx, hpos) = if near_right {
            (-6.0, HPos::Right)
        } else {
            (6.0, HPos::Left)
        };
        let style = TextStyle::from((FONT, 15).into_font()).pos(Pos::new(hpos, VPos::Top));
        chart.draw_series([Text::new(label.clone(), (p.phase_deg + dx, y - 2.0), style)])?;
    }
    let m = chart_data.margins;
    let summary = [
        "margins (undamped model):".to_string(),
        format!(
            "phase margin {} at {}",
            fmt_opt(m.phase_margin_deg, "deg"),
            fmt_sig(m.phase_margin_freq_rad_s, "rad/s")
        ),
        format!(
            "gain reduction margin {} at {}",
            fmt_opt(m.gain_reduction_margin_db, "dB"),
            fmt_sig(m.gain_reduction_margin_freq_rad_s, "rad/s")
        ),
        m.gain_increase_margin_db.map_or_else(
            || "gain increase margin: no -180° crossing below 0 dB".to_string(),
            |g| format!("gain increase margin {g:.1} dB"),
        ),
        if m.closed_loop_stable {
            "closed loop stable".to_string()
        } else {
            "closed loop UNSTABLE".to_string()
        },
    ];
    for (i, line) in summary.iter().enumerate() {
        chart.draw_series([Text::new(
            line.clone(),
            (
                x0 + 0.64 * (x1 - x0),
                GAIN_AXIS_DB.0 + 26.0 - 4.5 * i as f64,
            ),
            (FONT, 15),
        )])?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Writes `DIR/<stem>.png` and `DIR/<stem>.svg`: the Nichols chart of `L(jw)` for `gain` on the
/// model of `params` with `damping_ratio` added to the pendulum modes. `margins` (normally those of
/// the undamped model) are printed on the chart. Creates `dir` if needed.
///
/// # Errors
/// [`AnalysisError::Plot`] if the directory or a file cannot be written, or others from the model.
pub fn write_nichols_plot(
    params: &PlanarModelParams,
    gain: &GainVector,
    margins: &LoopMargins,
    law_name: &str,
    damping_ratio: f64,
    dir: &Path,
    file_stem: &str,
) -> Result<Vec<PathBuf>, AnalysisError> {
    std::fs::create_dir_all(dir).map_err(|e| plot_error(dir, e))?;
    let StateSpace { a, b } = state_space(params, damping_ratio)?;
    let ol_undamped = eigenvalues(&state_space(params, 0.0)?.a)?;
    let mode_freqs: Vec<f64> = ol_undamped
        .iter()
        .filter(|s| s.im > 1e-3)
        .map(|s| s.im)
        .collect();
    let grid = frequency_grid(&mode_freqs);
    let curve = nichols_curve(&a, &b, gain, &grid);
    // Continue the phase of the marked points from the nearest curve point.
    let point_at = |w: f64| -> Option<NicholsPoint> {
        let l = loop_transfer(&a, &b, gain, w)?;
        let near = curve.iter().min_by(|x, y| {
            (x.freq_rad_s / w)
                .ln()
                .abs()
                .total_cmp(&(y.freq_rad_s / w).ln().abs())
        })?;
        let raw = l.arg().to_degrees();
        let phase = near.phase_deg + (raw - near.phase_deg + 180.0).rem_euclid(360.0) - 180.0;
        Some(NicholsPoint {
            freq_rad_s: w,
            phase_deg: phase,
            gain_db: 20.0 * l.norm().log10(),
        })
    };
    let mode_points = mode_freqs
        .iter()
        .filter_map(|&w| point_at(w).map(|p| (p, format!("open-loop pole {w:.2} rad/s"))))
        .collect();
    let freq_points = FREQ_MARKS_RAD_S
        .iter()
        .filter_map(|&w| point_at(w))
        .collect();
    let data = NicholsChart {
        title: format!(
            "Nichols, {law_name}: TVC loop broken at the actuator (damping {:.1} % added)",
            100.0 * damping_ratio
        ),
        curve,
        mode_points,
        freq_points,
        margins,
    };
    let png = dir.join(format!("{file_stem}.png"));
    let svg = dir.join(format!("{file_stem}.svg"));
    write_png(&png, PLOT_SIZE_PX, |root| draw(root, &data)).map_err(|e| plot_error(&png, e))?;
    write_svg(&svg, PLOT_SIZE_PX, |root| draw(root, &data)).map_err(|e| plot_error(&svg, e))?;
    Ok(vec![png, svg])
}

/// Writes `nichols_baseline.{png,svg}` and `nichols_lqr.{png,svg}` for a report.
///
/// # Errors
/// See [`write_nichols_plot`].
pub fn write_nichols_plots(
    report: &AnalysisReport,
    dir: &Path,
) -> Result<Vec<PathBuf>, AnalysisError> {
    let mut out = write_nichols_plot(
        &report.params,
        &report.baseline_gain,
        &report.margins.baseline,
        "baseline gains (§4.4)",
        report.plot_damping_ratio,
        dir,
        "nichols_baseline",
    )?;
    out.extend(write_nichols_plot(
        &report.params,
        &report.lqr_gain,
        &report.margins.lqr,
        "LQR (§6.3)",
        report.plot_damping_ratio,
        dir,
        "nichols_lqr",
    )?);
    Ok(out)
}

/// Writes every plot of the analysis into `dir` (created if needed) and returns their paths.
///
/// # Errors
/// See [`write_nichols_plot`].
pub fn write_plots(report: &AnalysisReport, dir: &Path) -> Result<Vec<PathBuf>, AnalysisError> {
    write_nichols_plots(report, dir)
}
