//! PNG output of rendered frames and screenshots, through the core's atomic writer (a temporary
//! file renamed into place when complete; non-regular targets refused).

use std::path::Path;
use svdag_core::Frame;

/// Writes an RGBA8 frame as a PNG at `path`, atomically.
pub fn save_png(frame: &Frame, path: &Path) -> anyhow::Result<()> {
    svdag_core::write_atomically(path, |w| {
        let encoder = image::codecs::png::PngEncoder::new(w);
        image::ImageEncoder::write_image(
            encoder,
            &frame.rgba,
            frame.width,
            frame.height,
            image::ExtendedColorType::Rgba8,
        )
        .map_err(std::io::Error::other)
    })?;
    Ok(())
}
