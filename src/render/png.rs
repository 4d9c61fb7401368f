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
    /// The picture has no area, or more than [`MAX_PNG_PIXELS`] pixels.
    #[error(
        "cannot make a {0} x {1} px image: a PNG has 1 to {MAX_PNG_PIXELS} pixels, at most {MAX_PNG_SIDE_PX} a side \
         (choose a smaller --px-per-mm or --png-scale, or write an SVG)"
    )]
    Size(u32, u32),
    /// Encoding failed.
    #[error("cannot encode the PNG: {0}")]
    Encode(String),
}

/// Most pixels in a PNG: 64 million (256 MB while drawing), a 8000 x 8000 picture, far more
/// than a page or a screen shows; a 20 m arena at 20 px/mm would otherwise ask for 640 GB.
pub const MAX_PNG_PIXELS: u64 = 64_000_000;

/// Longest side of a PNG, pixels.
pub const MAX_PNG_SIDE_PX: u32 = 32_768;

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
    // Float-to-int casts saturate: a huge size becomes u32::MAX, and is refused here.
    let (w, h) = ((size.width() * scale).ceil() as u32, (size.height() * scale).ceil() as u32);
    if w > MAX_PNG_SIDE_PX || h > MAX_PNG_SIDE_PX || u64::from(w) * u64::from(h) > MAX_PNG_PIXELS {
        return Err(PngError::Size(w, h));
    }
    let mut pixmap = tiny_skia::Pixmap::new(w, h).ok_or(PngError::Size(w, h))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| PngError::Encode(e.to_string()))
}
