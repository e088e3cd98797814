//! Figures drawn in memory and written as PNG or SVG through
//! [`interfaces::host::files::write_output`] (so never through a symbolic link): the one way
//! the bench writes a figure.

use std::path::Path;

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea, SVGBackend};

/// The drawing area of a figure in memory.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// The drawing area of an SVG figure in memory.
pub type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Draws a figure of `size_px` (width, height) with `draw` and writes it to `path` as PNG.
pub fn write_png(
    path: &Path,
    size_px: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    let (width, height) = size_px;
    let mut rgb = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size_px).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, width, height, image::ColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    interfaces::host::files::write_output(path, png).map_err(|e| e.to_string())
}

/// Draws a figure of `size_px` (width, height) with `draw` and writes it to `path` as SVG.
pub fn write_svg(
    path: &Path,
    size_px: (u32, u32),
    draw: impl FnOnce(&SvgArea) -> Result<(), String>,
) -> Result<(), String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size_px).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    interfaces::host::files::write_output(path, text).map_err(|e| e.to_string())
}
