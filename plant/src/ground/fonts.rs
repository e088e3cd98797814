//! The one font of the bench's plots: DejaVu Sans embedded from the `dejavu` crate, registered
//! with plotters' `ab_glyph` backend once per process, so no system font is needed.

use std::sync::Once;

use plotters::style::FontStyle;

/// Font family name registered for plotters.
pub const FONT: &str = "sans-serif";

static FONT_INIT: Once = Once::new();

/// Registers [`FONT`] (idempotent).
pub fn register_font() {
    FONT_INIT.call_once(|| {
        // A failure leaves plotters without this family; text drawing then reports an error.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}
