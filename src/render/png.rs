//! SVG to PNG, for a person who wants a file to paste into a document.
//!
//! resvg (pure Rust) with one font compiled in, DejaVu Sans from the `dejavu` crate, and no
//! system fonts: the same SVG gives the same pixels on every machine, and text appears on a
//! fresh machine without fonts (with no font at all, resvg drops text without a word; the
//! tests check that text is drawn). fontdb's default sans-serif family is "Arial", so every
//! generic family is pointed at DejaVu Sans rather than left to resvg's fallback search.

use resvg::{tiny_skia, usvg};

/// The font every text in a PNG is drawn with.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// Why an SVG could not be turned into a PNG.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The SVG does not parse (a bug in the writer, or a hand-made file).
    #[error("cannot read the SVG: {0}")]
    Svg(#[from] usvg::Error),
    /// The picture has no area or is too large to allocate.
    #[error("cannot make a {0} x {1} px image")]
    Size(u32, u32),
    /// Encoding failed.
    #[error("cannot encode the PNG: {0}")]
    Encode(String),
}

fn options() -> usvg::Options<'static> {
    let mut opt = usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_font_data(dejavu::sans::regular().to_vec());
    db.load_font_data(dejavu::sans::bold().to_vec());
    db.set_sans_serif_family(FONT_FAMILY);
    db.set_serif_family(FONT_FAMILY);
    db.set_monospace_family(FONT_FAMILY);
    db.set_cursive_family(FONT_FAMILY);
    db.set_fantasy_family(FONT_FAMILY);
    opt
}

/// Render `svg` at `scale` times its declared size (its `width` and `height`, rounded up),
/// on white, and encode it as PNG.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, PngError> {
    let tree = usvg::Tree::from_str(svg, &options())?;
    let scale = if scale.is_finite() && scale > 0.0 { scale } else { 1.0 };
    let size = tree.size();
    let (w, h) = ((size.width() * scale).ceil() as u32, (size.height() * scale).ceil() as u32);
    let mut pixmap = tiny_skia::Pixmap::new(w, h).ok_or(PngError::Size(w, h))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| PngError::Encode(e.to_string()))
}
