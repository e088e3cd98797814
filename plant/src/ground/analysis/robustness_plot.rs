//! Maps of the robustness analysis ([`super::robustness::HealthMap`]) as PNG and SVG: the health
//! of a law over a pair of unknowns (log factors on their nominal), with the declared knowledge
//! (the campaign's dispersion box for the debris' unknowns) drawn over it.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::AnalysisError;
use super::loop_health::{GAIN_MARGIN_FLOOR_DB, PHASE_MARGIN_FLOOR_DEG};
use super::robustness::{HealthMap, RobustnessReport};
use crate::ground::fonts::FONT;
use crate::ground::plot_out::{DrawError, write_png, write_svg};

/// Map size in pixels.
const MAP_SIZE_PX: (u32, u32) = (900, 800);
/// Cell colours: margins above the floors, a margin below its floor, unstable.
const COLOURS: [RGBColor; 3] = [
    RGBColor(170, 220, 170),
    RGBColor(250, 220, 120),
    RGBColor(230, 120, 110),
];

/// Cell edges: geometric midpoints between the factors, the ends extended by half a step.
fn edges(f: &[f64]) -> Vec<f64> {
    let n = f.len();
    if n < 2 {
        return f.to_vec();
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(f[0] * (f[0] / f[1]).sqrt());
    for w in f.windows(2) {
        e.push((w[0] * w[1]).sqrt());
    }
    e.push(f[n - 1] * (f[n - 1] / f[n - 2]).sqrt());
    e
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &HealthMap,
    title: &str,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let (ex, ey) = (edges(&map.x_factors), edges(&map.y_factors));
    let (x0, x1) = (ex[0], ex[ex.len() - 1]);
    let (y0, y1) = (ey[0], ey[ey.len() - 1]);
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 20))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(format!("{} (factor on the nominal)", map.x.name()))
        .y_desc(format!("{} (factor on the nominal)", map.y.name()))
        .label_style((FONT, 15))
        .draw()?;
    for (j, row) in map.cells.iter().enumerate() {
        for (i, &c) in row.iter().enumerate() {
            let colour = COLOURS[usize::from(c.min(2))];
            chart.draw_series(std::iter::once(Rectangle::new(
                [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                colour.filled(),
            )))?;
        }
    }
    let (kx0, kx1) = map.x.knowledge();
    let (ky0, ky1) = map.y.knowledge();
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(kx0, ky0), (kx1, ky1)],
            BLACK.stroke_width(2),
        )))?
        .label("declared knowledge (campaign's dispersion box)")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], BLACK.stroke_width(2)));
    chart
        .draw_series(std::iter::once(Cross::new(
            (1.0, 1.0),
            6,
            BLACK.stroke_width(2),
        )))?
        .label("nominal")
        .legend(|(x, y)| Cross::new((x + 7, y), 5, BLACK));
    for (c, label) in [
        (
            0,
            format!("margins >= {GAIN_MARGIN_FLOOR_DB} dB, {PHASE_MARGIN_FLOOR_DEG} deg"),
        ),
        (1, "stable, a margin below its floor".to_string()),
        (
            2,
            "unstable (more unstable poles than the nominal)".to_string(),
        ),
    ] {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label(label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 15, y + 5)], COLOURS[c].filled())
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;
    Ok(())
}

/// File stem of a law's name: lower case, alphanumerics and underscores.
fn stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect::<String>()
        .split('_')
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

/// Writes `robust_<law>_<x>_<y>.{png,svg}` for every map of the report into `dir` (created if
/// needed), `suffix` appended to each stem (e.g. `_slosh`), and returns the paths.
///
/// # Errors
/// [`AnalysisError::Plot`] naming the file that could not be written.
pub fn write_robustness_maps(
    report: &RobustnessReport,
    dir: &Path,
    suffix: &str,
) -> Result<Vec<PathBuf>, AnalysisError> {
    let err = |p: &Path, e: String| AnalysisError::Plot {
        path: p.to_path_buf(),
        message: e,
    };
    std::fs::create_dir_all(dir).map_err(|e| err(dir, e.to_string()))?;
    let mut out = Vec::new();
    for law in &report.laws {
        for map in &law.maps {
            let file = format!(
                "robust_{}_{}_{}{suffix}",
                stem(&law.law.name),
                map.x.stem(),
                map.y.stem()
            );
            let with = if suffix.is_empty() {
                ""
            } else {
                ", with slosh"
            };
            let title = format!(
                "{}: {} x {}{with}",
                law.law.name,
                map.x.name(),
                map.y.name()
            );
            let png = dir.join(format!("{file}.png"));
            let svg = dir.join(format!("{file}.svg"));
            write_png(&png, MAP_SIZE_PX, |root| draw(root, map, &title))
                .map_err(|e| err(&png, e.0))?;
            write_svg(&svg, MAP_SIZE_PX, |root| draw(root, map, &title))
                .map_err(|e| err(&svg, e.0))?;
            out.push(png);
            out.push(svg);
        }
    }
    Ok(out)
}
