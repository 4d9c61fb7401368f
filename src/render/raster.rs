//! The world and robots as an image, for programs that want pixels rather than a file
//! (the Python package's `render_mode="rgb_array"`): the arena exactly, no title, legend or
//! margin, drawn with tiny-skia (pure Rust, a handful of crates; the cargo feature `raster`).
//!
//! Obstacles and zones in the colours of the SVG pictures ([`super::world`]), each robot as
//! its body, a line along its heading and its IR rays. World y points up: the image's top
//! row is the arena's far edge (y = height), as in the SVG pictures.

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use super::world::{HIT, OBSTACLE, ZONE, box_corners};
use crate::math;
use crate::sim::Pose;
use crate::world::geometry::wall_as_box;
use crate::world::{Point, World, Zone};

/// Longest side of an image, pixels: 4096 (a 64 MB canvas), far more than a screen shows.
pub const MAX_RASTER_SIDE_PX: u32 = 4096;

/// Why no image could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RasterError {
    /// The requested size is 0 or over [`MAX_RASTER_SIDE_PX`].
    #[error("an image is 1 to {MAX_RASTER_SIDE_PX} px on its longer side, not {0}")]
    Size(u32),
}

/// One robot to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotMark {
    /// Where it is.
    pub pose: Pose,
    /// Its body's diameter, mm.
    pub diameter_mm: f64,
    /// Its IR rays, each `[x0_mm, y0_mm, x1_mm, y1_mm]` (as [`crate::sim::rays::RayCaster`]
    /// gives them); none to draw no rays.
    pub rays_mm: Vec<[f32; 4]>,
    /// Whether it touches something: drawn in the contact colour.
    pub hit: bool,
}

/// An image, rows from the top, 4 bytes (R, G, B, A) a pixel, every pixel opaque (A = 255).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width, pixels.
    pub width_px: u32,
    /// Height, pixels.
    pub height_px: u32,
    /// `height_px * width_px * 4` bytes.
    pub rgba: Vec<u8>,
}

/// `#rrggbb` as a colour with `alpha` (0..=255).
fn colour(hex: &str, alpha: u8) -> Color {
    let byte = |i: usize| u8::from_str_radix(hex.get(i..i + 2).unwrap_or("00"), 16).unwrap_or(0);
    Color::from_rgba8(byte(1), byte(3), byte(5), alpha)
}

fn paint(hex: &str, alpha: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(colour(hex, alpha));
    p.anti_alias = true;
    p
}

const BODY: &str = "#1f5fbf";
const RAY: &str = "#e07b00";
const ARENA_EDGE: &str = "#2b2b2b";

/// `world` with its zones at `zones` (the world's own, or where a maze episode has moved
/// them) and `robots` on it, the arena's longer side `longer_side_px` pixels.
pub fn world_image(
    world: &World,
    zones: &[Zone],
    robots: &[RobotMark],
    longer_side_px: u32,
) -> Result<Image, RasterError> {
    let (w_mm, h_mm) = (world.arena.width_mm, world.arena.height_mm);
    if !(1..=MAX_RASTER_SIDE_PX).contains(&longer_side_px) {
        return Err(RasterError::Size(longer_side_px));
    }
    let scale = f64::from(longer_side_px) / w_mm.max(h_mm);
    let side = |mm: f64| ((mm * scale).round() as u32).clamp(1, MAX_RASTER_SIDE_PX);
    let (w_px, h_px) = (side(w_mm), side(h_mm));
    let mut pixmap = Pixmap::new(w_px, h_px).ok_or(RasterError::Size(longer_side_px))?;
    pixmap.fill(Color::from_rgba8(0xfb, 0xfb, 0xf8, 0xff));
    // Millimetres in, pixels out: y flipped, so the world's up is the image's up.
    let s = scale as f32;
    let to_px = Transform::from_row(s, 0.0, 0.0, -s, 0.0, h_px as f32);
    let px = |n: f32| Stroke { width: n / s, ..Stroke::default() };

    let mut discs = PathBuilder::new();
    for z in zones {
        discs.push_circle(z.center.x_mm as f32, z.center.y_mm as f32, z.radius_mm as f32);
    }
    if let Some(path) = discs.finish() {
        pixmap.fill_path(&path, &paint(ZONE, 60), FillRule::Winding, to_px, None);
        pixmap.stroke_path(&path, &paint(ZONE, 200), &px(1.5), to_px, None);
    }

    let mut solid = PathBuilder::new();
    let boxes = world.walls.iter().map(|w| wall_as_box(w.a, w.b, w.thickness_mm)).chain(world.boxes.iter().copied());
    for b in boxes {
        polygon(&mut solid, &box_corners(&b));
    }
    for c in &world.cylinders {
        solid.push_circle(c.center.x_mm as f32, c.center.y_mm as f32, c.radius_mm as f32);
    }
    if let Some(path) = solid.finish() {
        pixmap.fill_path(&path, &paint(OBSTACLE, 255), FillRule::Winding, to_px, None);
    }

    for r in robots {
        let (x, y, heading) = (r.pose.x_mm as f32, r.pose.y_mm as f32, r.pose.heading_rad as f32);
        if !(x.is_finite() && y.is_finite() && heading.is_finite()) {
            continue;
        }
        let mut rays = PathBuilder::new();
        for &[x0, y0, x1, y1] in &r.rays_mm {
            rays.move_to(x0, y0);
            rays.line_to(x1, y1);
        }
        if let Some(path) = rays.finish() {
            pixmap.stroke_path(&path, &paint(RAY, 170), &px(1.0), to_px, None);
        }
        let radius = (r.diameter_mm / 2.0) as f32;
        let colour = if r.hit { HIT } else { BODY };
        if let Some(body) = PathBuilder::from_circle(x, y, radius) {
            pixmap.fill_path(&body, &paint(colour, 110), FillRule::Winding, to_px, None);
            pixmap.stroke_path(&body, &paint(colour, 255), &px(1.5), to_px, None);
        }
        let mut nose = PathBuilder::new();
        nose.move_to(x, y);
        nose.line_to(x + radius * math::cos_f32(heading), y + radius * math::sin_f32(heading));
        if let Some(path) = nose.finish() {
            pixmap.stroke_path(&path, &paint(colour, 255), &px(2.0), to_px, None);
        }
    }

    let mut edge = PathBuilder::new();
    polygon(&mut edge, &[Point::new(0.0, 0.0), Point::new(w_mm, 0.0), Point::new(w_mm, h_mm), Point::new(0.0, h_mm)]);
    if let Some(path) = edge.finish() {
        pixmap.stroke_path(&path, &paint(ARENA_EDGE, 255), &px(3.0), to_px, None);
    }

    // Every pixel is opaque (the background is), so premultiplied RGBA is plain RGBA.
    Ok(Image { width_px: w_px, height_px: h_px, rgba: pixmap.take() })
}

fn polygon(path: &mut PathBuilder, corners: &[Point]) {
    for (i, p) in corners.iter().enumerate() {
        let (x, y) = (p.x_mm as f32, p.y_mm as f32);
        if i == 0 { path.move_to(x, y) } else { path.line_to(x, y) }
    }
    path.close();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(img: &Image, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * img.width_px + x) * 4) as usize;
        assert_eq!(img.rgba[i + 3], 255, "opaque");
        [img.rgba[i], img.rgba[i + 1], img.rgba[i + 2]]
    }

    fn world(text: &str) -> World {
        crate::world::parse_bytes("t.world", text.as_bytes()).expect("world").0
    }

    #[test]
    fn the_image_is_the_arena_with_y_up() {
        // A box in the top-left corner of the world (high y) is in the image's top-left.
        let w = world("arena 400 200\nbox 50 175 100 50\n");
        let img = world_image(&w, &w.zones, &[], 200).expect("image");
        assert_eq!((img.width_px, img.height_px, img.rgba.len()), (200, 100, 200 * 100 * 4));
        assert_eq!(pixel(&img, 25, 6), [0x5b, 0x5f, 0x66], "the box");
        assert_eq!(pixel(&img, 25, 94), [0xfb, 0xfb, 0xf8], "the floor below it");
    }

    #[test]
    fn a_robot_is_drawn_where_it_is() {
        let w = world("arena 400 400\n");
        let robot = RobotMark {
            pose: Pose { x_mm: 300.0, y_mm: 100.0, heading_rad: 0.0 },
            diameter_mm: 70.0,
            rays_mm: Vec::new(),
            hit: false,
        };
        let img = world_image(&w, &[], &[robot], 400).expect("image");
        // Just behind its centre (the heading line runs forward), at image row 400 - 100.
        assert_ne!(pixel(&img, 290, 300), [0xfb, 0xfb, 0xf8]);
        assert_eq!(pixel(&img, 100, 300), [0xfb, 0xfb, 0xf8]);
    }

    #[test]
    fn sizes_out_of_range_are_refused() {
        let w = world("arena 400 400\n");
        assert_eq!(world_image(&w, &w.zones, &[], 0), Err(RasterError::Size(0)));
        assert_eq!(
            world_image(&w, &w.zones, &[], MAX_RASTER_SIDE_PX + 1),
            Err(RasterError::Size(MAX_RASTER_SIDE_PX + 1))
        );
    }
}
