//! Writes rendered RGB buffers as PNG files.

use std::path::Path;

use crate::error::VizError;

/// Writes a `w x h` RGB buffer to `path` as PNG.
pub(crate) fn save_rgb_png(path: &Path, w: u32, h: u32, buf: Vec<u8>) -> Result<(), VizError> {
    let img = image::RgbImage::from_raw(w, h, buf).ok_or(VizError::Size(w, h))?;
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| VizError::Write {
            path: path.to_path_buf(),
            source,
        })
}
