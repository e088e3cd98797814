//! The timing suite's figures: per configuration, the histogram of the fsw's wake-up lateness
//! beside cyclictest's, on a log count axis as OSADL plots them (`latency-histograms.png`), and
//! the lateness of every cycle against time (`lateness-series.png`).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::TimingReport;
use crate::ground::fonts::FONT;
use crate::ground::plot_out::{DrawError, write_png};
use interfaces::host::files::shown;

/// (t s, wake lateness µs) of a run's `timing.csv`.
fn lateness_series(dir: &Path) -> Vec<(f64, f64)> {
    let text =
        std::fs::read_to_string(dir.join(crate::bench::summary::TIMING_FILE)).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.get(1)?.parse().ok()?, f.get(3)?.parse().ok()?))
        })
        .collect()
}

/// Counts of `values` in bins of `width` from 0: (bin start, count), non-empty bins.
fn bins(values: impl Iterator<Item = f64>, width: f64) -> Vec<(f64, u64)> {
    let mut m: std::collections::BTreeMap<u64, u64> = std::collections::BTreeMap::new();
    for v in values.filter(|v| v.is_finite() && *v >= 0.0) {
        *m.entry((v / width).floor() as u64).or_default() += 1;
    }
    m.into_iter().map(|(k, n)| (k as f64 * width, n)).collect()
}

fn histogram_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    fsw: &[(f64, u64)],
    cyclictest: &[(f64, u64)],
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let xmax = fsw
        .iter()
        .chain(cyclictest)
        .map(|(x, _)| *x)
        .fold(10.0_f64, f64::max)
        * 1.05;
    let ymax = fsw
        .iter()
        .chain(cyclictest)
        .map(|(_, n)| *n as f64)
        .fold(10.0_f64, f64::max)
        * 2.0;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(56)
        // A little room left of 0, where an on-time wake-up's bin stands.
        .build_cartesian_2d(-0.03 * xmax..xmax, (0.8..ymax).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("latency (us)")
        .y_desc("samples")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    let grey = RGBColor(120, 120, 120);
    for (name, pts, c) in [
        ("fsw wake-up lateness", fsw, blue),
        ("cyclictest (both CPUs)", cyclictest, grey),
    ] {
        chart.draw_series(
            pts.iter()
                .map(|&(x, n)| Circle::new((x, n as f64), 3, c.filled())),
        )?;
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(x, n)| (x, n as f64)),
                c.stroke_width(1),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

fn series_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    pts: &[(f64, f64)],
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let tmax = pts.iter().map(|p| p.0).fold(1.0_f64, f64::max);
    let ymax = pts.iter().map(|p| p.1).fold(10.0_f64, f64::max) * 2.0;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..tmax, (0.1..ymax).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("wake-up lateness (us)")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    chart.draw_series(
        pts.iter()
            .map(|&(t, y)| Circle::new((t, y.max(0.1)), 1, blue.filled())),
    )?;
    Ok(())
}

/// Draws both figures into `out`; returns their paths.
pub fn draw(r: &TimingReport, out: &Path) -> Result<Vec<PathBuf>, String> {
    let n = r.configs.len().max(1);
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    let size = (
        600 * u32::try_from(cols).unwrap_or(3),
        420 * u32::try_from(rows).unwrap_or(3),
    );
    let hist = out.join("latency-histograms.png");
    let series = out.join("lateness-series.png");
    write_png(&hist, size, |root| {
        for (cell, c) in root.split_evenly((rows, cols)).iter().zip(&r.configs) {
            let fsw = bins(
                lateness_series(&out.join(c.config.name))
                    .into_iter()
                    .map(|p| p.1),
                10.0,
            );
            let ct: Vec<(f64, u64)> = c
                .cyclictest
                .as_ref()
                .map(|t| {
                    // Re-binned to the fsw's 10 us bins.
                    let mut m: std::collections::BTreeMap<u64, u64> = Default::default();
                    for &(us, k) in &t.histogram {
                        *m.entry(us / 10).or_default() += k;
                    }
                    m.into_iter().map(|(b, k)| (b as f64 * 10.0, k)).collect()
                })
                .unwrap_or_default();
            histogram_panel(cell, c.config.name, &fsw, &ct)?;
        }
        Ok(())
    })
    .map_err(|e| format!("{}: {e}", shown(&hist)))?;
    write_png(&series, size, |root| {
        for (cell, c) in root.split_evenly((rows, cols)).iter().zip(&r.configs) {
            series_panel(
                cell,
                c.config.name,
                &lateness_series(&out.join(c.config.name)),
            )?;
        }
        Ok(())
    })
    .map_err(|e| format!("{}: {e}", shown(&series)))?;
    Ok(vec![hist, series])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lateness_bins_count_each_value_once() {
        let b = bins([0.0, 9.9, 10.0, 25.0, f64::NAN, -1.0].into_iter(), 10.0);
        assert_eq!(b, [(0.0, 2), (10.0, 1), (20.0, 1)]);
    }
}
