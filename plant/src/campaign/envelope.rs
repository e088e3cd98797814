//! `envelopes.png`: for each retained channel of a campaign ([`super::retain`]), the p1, p50
//! and p99 across runs against sim time, at each retained time over the runs still flying
//! then (nearest rank, [`NearestRank`]), one row of panels per channel and one column per arm,
//! the arms of a channel on the same y-range so that they compare.

use std::path::{Path, PathBuf};

use interfaces::host::NearestRank;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::plot::{arm_color, padded};
use super::retain::{PARQUET_FILE, RetainedTable, read_parquet};
use super::{Campaign, CampaignError};
use crate::ground::fonts::FONT;
use crate::ground::plot_out::{DrawError, write_png};

/// The figure of a campaign directory.
pub const ENVELOPE_FILE: &str = "envelopes.png";
/// The percentiles drawn, as fractions: the lower edge, the median, the upper edge.
pub const PERCENTILES: [f64; 3] = [0.01, 0.50, 0.99];

/// One channel of one arm: at each retained time, the percentiles across the runs with a
/// finite value then.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Envelope {
    /// Sim time, s, ascending.
    pub time_s: Vec<f64>,
    /// `[p1, p50, p99]` at each time, in the channel's unit.
    pub percentiles: Vec<[f64; 3]>,
    /// Runs counted at each time.
    pub runs: Vec<usize>,
}

/// The envelope of channel `channel` of `table` over the rows of `arm`.
pub fn envelope(table: &RetainedTable, arm: &str, channel: usize) -> Envelope {
    let Some(values) = table.values.get(channel) else {
        return Envelope::default();
    };
    let mut points: Vec<(f64, f64)> = table
        .arm
        .iter()
        .zip(&table.time_s)
        .zip(values)
        .filter(|((a, _), v)| a.as_str() == arm && v.is_finite())
        .map(|((_, t), v)| (*t, *v))
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Envelope::default();
    let mut samples: Vec<f64> = Vec::new();
    for (k, &(t, v)) in points.iter().enumerate() {
        samples.push(v);
        if points.get(k + 1).is_some_and(|next| next.0 == t) {
            continue;
        }
        let ranked = NearestRank::sort(&mut samples);
        let at = |p: f64| ranked.at(p).unwrap_or(f64::NAN);
        out.time_s.push(t);
        out.percentiles.push(PERCENTILES.map(at));
        out.runs.push(ranked.len());
        samples.clear();
    }
    out
}

/// The unit a channel is drawn in and the factor from its telemetry unit (radians drawn in
/// degrees), from the unit suffix of its name.
fn display_unit(channel: &str) -> (&'static str, f64) {
    let suffixes: [(&str, &str, f64); 5] = [
        ("_rad", "deg", 180.0 / std::f64::consts::PI),
        ("_mps", "m/s", 1.0),
        ("_n", "N", 1.0),
        ("_m", "m", 1.0),
        ("_kg", "kg", 1.0),
    ];
    suffixes
        .iter()
        .find(|(s, _, _)| channel.ends_with(s))
        .map_or(("", 1.0), |(_, unit, k)| (*unit, *k))
}

/// Draws one panel: the envelope of one channel in one arm, on `y_range`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    unit: &str,
    color: RGBColor,
    env: &Envelope,
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 17))
        .margin(10)
        .x_label_area_size(34)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
    chart
        .configure_mesh()
        .x_desc("sim time (s)")
        .y_desc(unit)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    let series = |k: usize| -> Vec<(f64, f64)> {
        env.time_s
            .iter()
            .zip(&env.percentiles)
            .map(|(t, p)| (*t, p[k]))
            .collect()
    };
    let (low, mid, high) = (series(0), series(1), series(2));
    let band: Vec<(f64, f64)> = low.iter().chain(high.iter().rev()).copied().collect();
    chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.2).filled())))?;
    for (line, name, width) in [(&low, "p1", 1), (&high, "p99", 1), (&mid, "p50", 2)] {
        chart
            .draw_series(LineSeries::new(
                line.iter().copied(),
                color.stroke_width(width),
            ))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width))
            });
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Draws `DIR/envelopes.png` from `DIR/retained.parquet` for a campaign with a `[retain]`;
/// none for a campaign without.
pub fn plot_envelopes(campaign: &Campaign, dir: &Path) -> Result<Option<PathBuf>, CampaignError> {
    if campaign.retain.is_none() {
        return Ok(None);
    }
    let table = read_parquet(&dir.join(PARQUET_FILE))?;
    let arms: Vec<&str> = campaign.arms.iter().map(|a| a.name.as_str()).collect();
    // envs[channel][arm], in the drawn unit.
    let envs: Vec<Vec<Envelope>> = (0..table.channels.len())
        .map(|c| {
            let (_, k) = display_unit(&table.channels[c]);
            arms.iter()
                .map(|arm| {
                    let mut e = envelope(&table, arm, c);
                    for p in e.percentiles.iter_mut().flatten() {
                        *p *= k;
                    }
                    e
                })
                .collect()
        })
        .collect();
    let times = table.time_s.iter().copied().filter(|t| t.is_finite());
    let (t0, t1) = times.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
        (a.min(t), b.max(t))
    });
    let x_range = if t0 < t1 { (t0, t1) } else { (0.0, 1.0) };
    let path = dir.join(ENVELOPE_FILE);
    let columns = u32::try_from(arms.len()).unwrap_or(1).max(1);
    let rows = u32::try_from(envs.len()).unwrap_or(1).max(1);
    let drawn = write_png(&path, (760 * columns, 300 * rows), |root| {
        let cells = root.split_evenly((envs.len().max(1), arms.len().max(1)));
        for (c, per_arm) in envs.iter().enumerate() {
            let name = &table.channels[c];
            let (unit, _) = display_unit(name);
            let values = per_arm.iter().flat_map(|e| e.percentiles.iter().flatten());
            let (lo, hi) = values
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let y_range = if lo.is_finite() {
                padded(lo, hi, 0.05, 1e-9)
            } else {
                (0.0, 1.0)
            };
            for (a, env) in per_arm.iter().enumerate() {
                let runs = env.runs.iter().max().copied().unwrap_or(0);
                let title = format!("{name} - {} (p1/p50/p99 of {runs} runs)", arms[a]);
                let Some(cell) = cells.get(c * arms.len() + a) else {
                    continue;
                };
                draw_panel(cell, &title, unit, arm_color(a), env, x_range, y_range)?;
            }
        }
        Ok(())
    });
    drawn.map_err(|e| CampaignError {
        path: path.clone(),
        line: None,
        message: format!("cannot draw: {e}"),
    })?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_envelope_is_the_nearest_rank_percentiles_at_each_time_over_the_runs_there() {
        // Arm "a": 100 runs at t = 0 with values 1..=100, 3 runs still flying at t = 1; arm
        // "b" rows must not count.
        let mut t = RetainedTable {
            channels: vec!["x_m".into()],
            values: vec![Vec::new()],
            ..RetainedTable::default()
        };
        let mut push = |run: i64, arm: &str, time: f64, v: f64| {
            t.run.push(run);
            t.arm.push(arm.into());
            t.time_s.push(time);
            t.values[0].push(v);
        };
        for r in 0..100 {
            push(r, "a", 0.0, f64::from(100 - r as i32));
            push(r, "b", 0.0, 1e9);
        }
        for (r, v) in [(0, 5.0), (1, -2.0), (2, 7.0)] {
            push(r, "a", 1.0, v);
        }
        push(3, "a", 1.0, f64::NAN);
        let e = envelope(&t, "a", 0);
        assert_eq!(e.time_s, vec![0.0, 1.0]);
        assert_eq!(e.runs, vec![100, 3]);
        assert_eq!(e.percentiles[0], [1.0, 50.0, 99.0]);
        assert_eq!(e.percentiles[1], [-2.0, 5.0, 7.0]);
        assert_eq!(envelope(&t, "c", 0), Envelope::default());
    }

    #[test]
    fn radians_are_drawn_in_degrees_and_other_units_as_they_are() {
        assert_eq!(display_unit("iip_lat_rad").0, "deg");
        assert!((display_unit("tvc_pos_y_rad").1 - 57.29577951308232).abs() < 1e-12);
        assert_eq!(display_unit("tether_tension_n"), ("N", 1.0));
        assert_eq!(display_unit("drift_y_m"), ("m", 1.0));
        assert_eq!(display_unit("nav_nis"), ("", 1.0));
    }
}
