//! `plant plot RUN_DIR`: the run's time histories like the paper's Fig. 3 (§7.2) from
//! `telemetry.csv`, as one PNG (`RUN_DIR/fig3.png`): tether angle relative to the launcher
//! `theta - psi`, debris attitude `alpha` (true, from the bench), drift, TVC deflection,
//! tether tension, and the IIP latitude against the admissible window (§5.4).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::bench::telemetry_csv::{CsvError, TelemetryReader};
use crate::ground::fonts::FONT;
use crate::ground::plot_out::{DrawError, write_png};
use interfaces::host::files::shown;

/// Size of the figure, pixels.
const FIGURE_PX: (u32, u32) = (1600, 1500);

/// A plot that could not be drawn.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlotError {
    /// The run's files are not a run's (header, truncated or garbage rows): exit 2.
    BadInput(String),
    /// A file cannot be read, or the figure cannot be written: exit 5.
    Io(String),
}

impl PlotError {
    /// The process exit code (2 bad input, 5 I/O).
    pub fn code(&self) -> u8 {
        match self {
            Self::BadInput(_) => 2,
            Self::Io(_) => 5,
        }
    }
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BadInput(m) | Self::Io(m) => f.write_str(m),
        }
    }
}

impl From<CsvError> for PlotError {
    fn from(e: CsvError) -> Self {
        match e {
            CsvError::Unreadable(m) => Self::Io(m),
            CsvError::Malformed(m) => Self::BadInput(m),
        }
    }
}

/// Columns of `telemetry.csv`, by name.
pub struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    /// Reads `path`, refusing anything but a run's complete telemetry (header, every row with
    /// every column numeric and a finite `t_s`, at least one row); the mode column reads as NaN.
    pub fn read(path: &Path) -> Result<Self, PlotError> {
        let (header, rows) = TelemetryReader::open(path, true)?.read_all()?;
        if rows.is_empty() {
            return Err(PlotError::BadInput(format!(
                "{}: no rows after the header: nothing to plot",
                shown(path)
            )));
        }
        let t_col = header.iter().position(|h| h == "t_s");
        if let Some(i) = t_col
            && let Some(bad) = rows
                .iter()
                .find(|r| !r.values.get(i).is_some_and(|t| t.is_finite()))
        {
            return Err(PlotError::BadInput(format!(
                "{}: line {}: t_s = {}: the time of every row must be a finite number of seconds",
                shown(path),
                bad.line,
                bad.values.get(i).copied().unwrap_or(f64::NAN)
            )));
        }
        Ok(Self {
            header,
            rows: rows.into_iter().map(|r| r.values).collect(),
        })
    }

    /// One column.
    pub fn col(&self, name: &str) -> Result<Vec<f64>, PlotError> {
        let i =
            self.header.iter().position(|h| h == name).ok_or_else(|| {
                PlotError::BadInput(format!("telemetry.csv has no column {name}"))
            })?;
        Ok(self
            .rows
            .iter()
            .map(|r| r.get(i).copied().unwrap_or(f64::NAN))
            .collect())
    }
}

/// One curve: legend, points `(t, y)`, colour.
type Series = (String, Vec<(f64, f64)>, RGBColor);

struct Panel {
    title: &'static str,
    unit: &'static str,
    series: Vec<Series>,
    /// Horizontal lines (value, label).
    hlines: Vec<(f64, String)>,
}

fn range_of(p: &Panel) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, s, _) in &p.series {
        for &(_, y) in s {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    for (y, _) in &p.hlines {
        lo = lo.min(*y);
        hi = hi.max(*y);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
    t_range: (f64, f64),
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = range_of(p);
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, (FONT, 22))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .build_cartesian_2d(t_range.0..t_range.1, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(p.unit)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()?;
    for (name, s, color) in &p.series {
        let c = *color;
        chart
            .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    for (y, label) in &p.hlines {
        let y = *y;
        chart
            .draw_series(LineSeries::new(
                [(t_range.0, y), (t_range.1, y)],
                BLACK.stroke_width(1),
            ))?
            .label(label.clone())
            .legend(move |(x, yy)| PathElement::new(vec![(x, yy), (x + 20, yy)], BLACK));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

fn zip_t(t: &[f64], y: impl Iterator<Item = f64>, keep: &[bool]) -> Vec<(f64, f64)> {
    t.iter()
        .zip(y)
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|((t, y), _)| (*t, y))
        .collect()
}

/// Draws `RUN_DIR/fig3.png`; returns its path.
pub fn plot_run(run_dir: &Path) -> Result<PathBuf, PlotError> {
    if !run_dir.is_dir() {
        return Err(PlotError::BadInput(format!(
            "{}: not a directory (expected the output directory of a `plant run`)",
            run_dir.display()
        )));
    }
    let csv = Csv::read(&run_dir.join(crate::bench::summary::TELEMETRY_FILE))?;
    let t = csv.col("t_s")?;
    let deg = |v: Vec<f64>| v.into_iter().map(f64::to_degrees).collect::<Vec<_>>();
    let mode_boost: Vec<bool> = {
        // Planar angles are measured in the boost reference only: the cut-off ends them.
        let psi = csv.col("psi_y_rad")?;
        let th = csv.col("theta_y_rad")?;
        psi.iter()
            .zip(&th)
            .map(|(a, b)| *a != 0.0 || *b != 0.0)
            .collect()
    };
    let all = vec![true; t.len()];
    let (psi_y, psi_z) = (csv.col("psi_y_rad")?, csv.col("psi_z_rad")?);
    let (th_y, th_z) = (csv.col("theta_y_rad")?, csv.col("theta_z_rad")?);
    let rel = |a: &[f64], b: &[f64]| deg(a.iter().zip(b).map(|(x, y)| x - y).collect());
    let blue = RGBColor(31, 119, 180);
    let orange = RGBColor(255, 127, 14);
    let green = RGBColor(44, 160, 44);
    let red = RGBColor(214, 39, 40);
    let iip_valid = csv.col("iip_valid")?;
    let iip_keep: Vec<bool> = iip_valid.iter().map(|v| *v > 0.5).collect();
    let iip_d_valid = csv.col("iip_debris_valid")?;
    let iip_d_keep: Vec<bool> = iip_d_valid.iter().map(|v| *v > 0.5).collect();
    let mut window = Vec::new();
    if let Ok(summary) = crate::bench::summary::Summary::read(run_dir) {
        for (x, name) in summary
            .iip_window_deg
            .iter()
            .zip(["window south", "window north"])
        {
            window.push((*x, name.to_string()));
        }
    }
    let panels = vec![
        Panel {
            title: "tether angle relative to the launcher theta - psi",
            unit: "deg",
            series: vec![
                (
                    "in-plane (y)".into(),
                    zip_t(&t, rel(&th_y, &psi_y).into_iter(), &mode_boost),
                    blue,
                ),
                (
                    "out-of-plane (z)".into(),
                    zip_t(&t, rel(&th_z, &psi_z).into_iter(), &mode_boost),
                    orange,
                ),
            ],
            hlines: vec![],
        },
        Panel {
            title: "debris attitude alpha (true, boost reference)",
            unit: "deg",
            series: vec![
                (
                    "in-plane (y)".into(),
                    zip_t(
                        &t,
                        deg(csv.col("debris_alpha_y_rad")?).into_iter(),
                        &mode_boost,
                    ),
                    blue,
                ),
                (
                    "out-of-plane (z)".into(),
                    zip_t(
                        &t,
                        deg(csv.col("debris_alpha_z_rad")?).into_iter(),
                        &mode_boost,
                    ),
                    orange,
                ),
            ],
            hlines: vec![],
        },
        Panel {
            title: "drift x (navigation, §4.2)",
            unit: "m",
            series: vec![
                (
                    "in-plane (y)".into(),
                    zip_t(&t, csv.col("drift_y_m")?.into_iter(), &mode_boost),
                    blue,
                ),
                (
                    "out-of-plane (z)".into(),
                    zip_t(&t, csv.col("drift_z_m")?.into_iter(), &mode_boost),
                    orange,
                ),
            ],
            hlines: vec![],
        },
        Panel {
            title: "TVC deflection (actuator position)",
            unit: "deg",
            series: vec![
                (
                    "y".into(),
                    zip_t(&t, deg(csv.col("tvc_pos_y_rad")?).into_iter(), &all),
                    blue,
                ),
                (
                    "z".into(),
                    zip_t(&t, deg(csv.col("tvc_pos_z_rad")?).into_iter(), &all),
                    orange,
                ),
            ],
            hlines: vec![],
        },
        Panel {
            title: "tether tension",
            unit: "N",
            series: vec![(
                "tension".into(),
                zip_t(&t, csv.col("tether_tension_n")?.into_iter(), &all),
                green,
            )],
            hlines: vec![],
        },
        Panel {
            title: "IIP geodetic latitude (fsw) against the window",
            unit: "deg",
            series: vec![
                (
                    "AVUM".into(),
                    zip_t(&t, deg(csv.col("iip_lat_rad")?).into_iter(), &iip_keep),
                    blue,
                ),
                (
                    "debris".into(),
                    zip_t(
                        &t,
                        deg(csv.col("iip_debris_lat_rad")?).into_iter(),
                        &iip_d_keep,
                    ),
                    red,
                ),
            ],
            hlines: window,
        },
    ];
    let t_range = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0).max(1.0),
    );
    let out = run_dir.join(crate::bench::out_dir::FIG3_FILE);
    write_png(&out, FIGURE_PX, |root| {
        for (area, p) in root.split_evenly((3, 2)).iter().zip(&panels) {
            draw_panel(area, p, t_range)?;
        }
        Ok(())
    })
    .map_err(|e| PlotError::Io(format!("{}: {e}", shown(&out))))?;
    Ok(out)
}
