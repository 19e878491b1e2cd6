//! PNG output of rendered frames and screenshots, written atomically (a temporary file in the
//! target's folder, renamed into place when complete).

use std::path::Path;
use svdag_core::Frame;

/// Writes an RGBA8 frame as a PNG at `path`, atomically.
pub fn save_png(frame: &Frame, path: &Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".svdag-png.")
        .suffix(".tmp")
        .tempfile_in(dir)
        .with_context(|| format!("{}: cannot create a temporary file", path.display()))?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file());
        let encoder = image::codecs::png::PngEncoder::new(&mut w);
        image::ImageEncoder::write_image(
            encoder,
            &frame.rgba,
            frame.width,
            frame.height,
            image::ExtendedColorType::Rgba8,
        )
        .with_context(|| format!("{}: cannot encode the PNG", path.display()))?;
        std::io::Write::flush(&mut w).with_context(|| format!("{}: write failed", path.display()))?;
    }
    tmp.persist(path).with_context(|| format!("{}: cannot write the PNG", path.display()))?;
    Ok(())
}
