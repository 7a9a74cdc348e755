//! Registers the bundled font with plotters, once per process.

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::error::VizError;

/// The family name every figure uses.
pub(crate) const FAMILY: &str = "sans-serif";

/// Makes [`FAMILY`] available to plotters' text rendering.
pub(crate) fn ensure_registered() -> Result<(), VizError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(VizError::Draw(
            "the bundled DejaVu font did not load".into(),
        ))
    }
}
