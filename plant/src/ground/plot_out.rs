//! Figures drawn in memory and written as PNG or SVG through
//! [`interfaces::host::files::write_output`] (so never through a symbolic link): the one way
//! the bench sets up and writes a figure. [`write_png`] and [`write_svg`] register the plot
//! font, create the in-memory backend, fill it white, hand it to the drawing and write the
//! result; every failure on the way is a [`DrawError`], which plotters' errors convert into
//! with `?`.

use std::path::Path;

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::{
    BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend, WHITE,
};

use crate::ground::fonts::register_font;

/// The drawing area of a figure in memory.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// The drawing area of an SVG figure in memory.
pub type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Why a figure could not be drawn or written: the message of plotters, the PNG encoder or
/// the file system.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DrawError(pub String);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DrawError {}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self(e.to_string())
    }
}

impl From<image::ImageError> for DrawError {
    fn from(e: image::ImageError) -> Self {
        Self(e.to_string())
    }
}

impl From<interfaces::host::files::FileError> for DrawError {
    fn from(e: interfaces::host::files::FileError) -> Self {
        Self(e.to_string())
    }
}

/// The set-up of every figure: the plot font registered, `root` filled white, drawn by `draw`,
/// presented (the backend's buffer complete).
fn draw_on<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    draw: impl FnOnce(&DrawingArea<DB, Shift>) -> Result<(), DrawError>,
) -> Result<(), DrawError> {
    register_font();
    root.fill(&WHITE)?;
    draw(&root)?;
    root.present()?;
    Ok(())
}

/// Draws a figure of `size_px` (width, height) on a white background with `draw` and writes it
/// to `path` as PNG.
pub fn write_png(
    path: &Path,
    size_px: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), DrawError>,
) -> Result<(), DrawError> {
    let (width, height) = size_px;
    let mut rgb = vec![0u8; width as usize * height as usize * 3];
    draw_on(
        BitMapBackend::with_buffer(&mut rgb, size_px).into_drawing_area(),
        draw,
    )?;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png).write_image(
        &rgb,
        width,
        height,
        image::ColorType::Rgb8,
    )?;
    Ok(interfaces::host::files::write_output(path, png)?)
}

/// Draws a figure of `size_px` (width, height) on a white background with `draw` and writes it
/// to `path` as SVG.
pub fn write_svg(
    path: &Path,
    size_px: (u32, u32),
    draw: impl FnOnce(&SvgArea) -> Result<(), DrawError>,
) -> Result<(), DrawError> {
    let mut text = String::new();
    draw_on(
        SVGBackend::with_string(&mut text, size_px).into_drawing_area(),
        draw,
    )?;
    Ok(interfaces::host::files::write_output(path, text)?)
}
