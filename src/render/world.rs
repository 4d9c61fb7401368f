//! The world and the robot's paths in one SVG: the paper's Figures 4.2 and 4.3.
//!
//! Everything physical is drawn to scale (obstacles, zones, the robot's body); markers that
//! must stay readable whatever the arena's size (start arrows, contact crosses, lights) have
//! fixed pixel sizes. World y points up and SVG y points down: every point goes through
//! [`Frame`], which flips it, so text stays upright and rotations keep their sense on screen.

use std::f64::consts::PI;

use super::csv::Trajectory;
use super::svg::{Svg, attrs, num, path_data, points};
use crate::math;
use crate::world::geometry::wall_as_box;
use crate::world::{BoxObstacle, KsimObjectKind, Origin, Point, World};

/// Colours of successive paths: distinct from each other, from the zones' green and from the
/// contacts' red, and readable on white.
pub const PATH_COLOURS: [&str; 8] =
    ["#1f5fbf", "#e07b00", "#8e44ad", "#00a0b0", "#b8860b", "#d6379b", "#555555", "#6b8e23"];

/// The colour of path `i`.
pub fn path_colour(i: usize) -> &'static str {
    PATH_COLOURS[i % PATH_COLOURS.len()]
}

/// A KSim brick's extent, mm (its kit drawing: 50 x 20 mm).
const KSIM_BRICK_MM: (f64, f64) = (50.0, 20.0);
/// A KSim cork's diameter, mm (a 16 x 16 mm disc).
const KSIM_CORK_DIAMETER_MM: f64 = 16.0;
pub(crate) const OBSTACLE: &str = "#5b5f66";
pub(crate) const ZONE: &str = "#2e9d3a";
pub(crate) const HIT: &str = "#e0201b";
const MARGIN_PX: f64 = 24.0;
const TITLE_PX: f64 = 30.0;
const ROW_PX: f64 = 24.0;
const MIN_WIDTH_PX: f64 = 560.0;

/// How the world picture is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureOptions {
    /// A title above the arena (e.g. the world's name).
    pub title: Option<String>,
    /// Scale in pixels per millimetre; `None`: the arena's longer side is 800 px.
    pub px_per_mm: Option<f64>,
    /// The robot's diameter, mm (70 for the Khepera II).
    pub body_diameter_mm: f64,
    /// Draw a KSim world's object list (bricks, corks, lamps) as light outlines over the
    /// obstacles that its bitmap gave.
    pub ksim_objects: bool,
}

impl Default for PictureOptions {
    fn default() -> Self {
        Self {
            title: None,
            px_per_mm: None,
            body_diameter_mm: crate::world::KHEPERA_II_DIAMETER_MM,
            ksim_objects: true,
        }
    }
}

/// World millimetres to picture pixels: a scale, an offset, and the y flip.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Frame {
    /// Pixels per millimetre.
    pub px_per_mm: f64,
    /// Pixel x of world x = 0.
    pub left_px: f64,
    /// Pixel y of world y = arena height (the arena's top edge).
    pub top_px: f64,
    /// Arena height, mm.
    pub height_mm: f64,
}

/// Farthest a drawn point may lie from the picture's origin, px: far outside any picture, and
/// well inside what the PNG rasteriser handles (a point at 1e19 px made it panic). A point
/// beyond is drawn at the border of that square, so only a line to so wild a point (which no
/// world or trajectory file that loads holds at the default scale) changes its direction.
pub const MAX_DRAWN_PX: f64 = 1e6;

impl Frame {
    /// Pixel x of world `x_mm` (within ±[`MAX_DRAWN_PX`]).
    pub fn x(&self, x_mm: f64) -> f64 {
        (self.left_px + x_mm * self.px_per_mm).clamp(-MAX_DRAWN_PX, MAX_DRAWN_PX)
    }
    /// Pixel y of world `y_mm` (flipped: up in the world is up on the screen; within
    /// ±[`MAX_DRAWN_PX`]).
    pub fn y(&self, y_mm: f64) -> f64 {
        (self.top_px + (self.height_mm - y_mm) * self.px_per_mm).clamp(-MAX_DRAWN_PX, MAX_DRAWN_PX)
    }
    /// A world point in pixels.
    pub fn p(&self, p: Point) -> (f64, f64) {
        (self.x(p.x_mm), self.y(p.y_mm))
    }
    /// A length in pixels.
    pub fn len(&self, mm: f64) -> f64 {
        mm * self.px_per_mm
    }
}

/// Where the parts of the picture go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    pub frame: Frame,
    pub width_px: f64,
    pub height_px: f64,
    /// Top of the rows under the arena (scale bar and key, then one row per path).
    pub legend_top_px: f64,
}

/// The picture's layout for `world` with `paths` legend rows.
pub(crate) fn layout(world: &World, paths: usize, opts: &PictureOptions) -> Layout {
    let (w_mm, h_mm) = (world.arena.width_mm, world.arena.height_mm);
    let s = match opts.px_per_mm {
        Some(s) if s.is_finite() && s > 0.0 => s,
        _ => 800.0 / w_mm.max(h_mm).max(1.0),
    };
    let title = if opts.title.is_some() { TITLE_PX } else { 0.0 };
    let arena_w = w_mm * s;
    let width_px = (arena_w + 2.0 * MARGIN_PX).max(MIN_WIDTH_PX).ceil();
    let left_px = ((width_px - arena_w) / 2.0).round();
    let top_px = MARGIN_PX + title;
    let legend_top_px = top_px + h_mm * s + 14.0;
    let height_px = (legend_top_px + ROW_PX * (1 + paths) as f64 + MARGIN_PX / 2.0).ceil();
    Layout { frame: Frame { px_per_mm: s, left_px, top_px, height_mm: h_mm }, width_px, height_px, legend_top_px }
}

/// The world with `trajectories` drawn over it, as a standalone SVG document.
pub fn world_svg(world: &World, trajectories: &[Trajectory], opts: &PictureOptions) -> String {
    let l = layout(world, trajectories.len(), opts);
    let mut svg = Svg::new(l.width_px, l.height_px, true);
    draw_all(&mut svg, world, trajectories, opts, &l, true);
    svg.finish()
}

/// Everything but the closing tag: the background, the title, the world, the paths (with
/// the bodies at start and end when `bodies`), the scale bar and the legend.
pub(crate) fn draw_all(
    svg: &mut Svg,
    world: &World,
    trajectories: &[Trajectory],
    opts: &PictureOptions,
    l: &Layout,
    bodies: bool,
) {
    svg.leaf("rect", &attrs!["width" => l.width_px, "height" => l.height_px, "fill" => "#ffffff"]);
    if let Some(t) = &opts.title {
        svg.text(
            "text",
            &attrs!["class" => "title", "x" => l.width_px / 2.0, "y" => MARGIN_PX + 8.0, "text-anchor" => "middle",
                "font-size" => 17.0, "font-weight" => "bold", "fill" => "#222222"],
            t,
        );
    }
    draw_world(svg, world, &l.frame, opts);
    draw_zone_entries(svg, world, &l.frame, trajectories);
    draw_trajectories(svg, &l.frame, trajectories, opts.body_diameter_mm, bodies);
    draw_legend(svg, world, trajectories, l, bodies);
}

/// Corners of a (rotated) box, world coordinates, counter-clockwise.
pub(crate) fn box_corners(b: &BoxObstacle) -> [Point; 4] {
    let (s, c) = math::sin_cos(b.angle_deg.to_radians());
    let (hw, hh) = (b.width_mm / 2.0, b.height_mm / 2.0);
    [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
        .map(|(x, y)| Point::new(b.center.x_mm + c * x - s * y, b.center.y_mm + s * x + c * y))
}

fn polygon(svg: &mut Svg, f: &Frame, corners: &[Point], class: &str) {
    let ps: Vec<(f64, f64)> = corners.iter().map(|&p| f.p(p)).collect();
    svg.leaf("polygon", &attrs!["class" => class, "points" => points(&ps)]);
}

/// The largest 1, 2 or 5 times a power of ten not above `target` (at least 1).
pub(crate) fn nice_length(target: f64) -> f64 {
    if !(target.is_finite() && target >= 1.0) {
        return 1.0;
    }
    let p = math::powf(10f64, math::log10(target).floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|&v| v <= target).unwrap_or(p)
}

/// A unit vector on screen for a world heading (degrees counter-clockwise from +x).
fn screen_dir(heading_deg: f64) -> (f64, f64) {
    let (s, c) = math::sin_cos(heading_deg.to_radians());
    (c, -s)
}

/// The arena, a light millimetre grid, obstacles, KSim objects, zones, lights and starts.
pub(crate) fn draw_world(svg: &mut Svg, world: &World, f: &Frame, opts: &PictureOptions) {
    let (w_mm, h_mm) = (world.arena.width_mm, world.arena.height_mm);
    let (x0, y0, w, h) = (f.x(0.0), f.y(h_mm), f.len(w_mm), f.len(h_mm));
    svg.open("defs", &[]);
    svg.open("clipPath", &attrs!["id" => "arena-clip"]);
    svg.leaf("rect", &attrs!["x" => x0, "y" => y0, "width" => w, "height" => h]);
    svg.close();
    svg.close();
    svg.leaf(
        "rect",
        &attrs!["class" => "arena", "x" => x0, "y" => y0, "width" => w, "height" => h, "fill" => "#fbfbf8"],
    );

    // Grid: the scale bar's step, so squares can be counted against it.
    let step = nice_length(w_mm.max(h_mm) / 8.0);
    svg.open("g", &attrs!["class" => "grid", "stroke" => "#e4e4e0", "stroke-width" => 1.0]);
    let mut x = step;
    while x < w_mm {
        svg.leaf("line", &attrs!["x1" => f.x(x), "y1" => y0, "x2" => f.x(x), "y2" => y0 + h]);
        x += step;
    }
    let mut y = step;
    while y < h_mm {
        svg.leaf("line", &attrs!["x1" => x0, "y1" => f.y(y), "x2" => x0 + w, "y2" => f.y(y)]);
        y += step;
    }
    svg.close();

    // Zones first, under everything: they are invisible to the robot and only mark places.
    svg.open(
        "g",
        &attrs!["id" => "zones", "fill" => ZONE, "fill-opacity" => "0.18", "stroke" => ZONE, "stroke-width" => 2.0],
    );
    for (k, z) in world.zones.iter().enumerate() {
        let (cx, cy) = f.p(z.center);
        svg.open("g", &[]);
        svg.title(&format!(
            "zone {k}: ({}, {}) mm, radius {} mm",
            num(z.center.x_mm),
            num(z.center.y_mm),
            num(z.radius_mm)
        ));
        svg.leaf("circle", &attrs!["class" => "zone", "cx" => cx, "cy" => cy, "r" => f.len(z.radius_mm)]);
        svg.text(
            "text",
            &attrs!["class" => "zone-label", "x" => cx, "y" => cy + 4.0, "text-anchor" => "middle", "font-size" => 11.0,
                "stroke" => "none", "fill" => ZONE, "fill-opacity" => "1"],
            &format!("zone {k}"),
        );
        svg.close();
    }
    svg.close();

    // Obstacles, clipped to the arena (they may extend past it); a thin stroke of the fill's
    // colour closes the hairline seams between a KSim world's many adjacent boxes.
    svg.open(
        "g",
        &attrs!["id" => "obstacles", "clip-path" => "url(#arena-clip)", "fill" => OBSTACLE, "stroke" => OBSTACLE,
            "stroke-width" => 0.6, "stroke-linejoin" => "round"],
    );
    for wall in &world.walls {
        polygon(svg, f, &box_corners(&wall_as_box(wall.a, wall.b, wall.thickness_mm)), "wall");
    }
    for b in &world.boxes {
        polygon(svg, f, &box_corners(b), "box");
    }
    for c in &world.cylinders {
        let (cx, cy) = f.p(c.center);
        svg.leaf("circle", &attrs!["class" => "cylinder", "cx" => cx, "cy" => cy, "r" => f.len(c.radius_mm)]);
    }
    svg.close();

    if opts.ksim_objects
        && let Origin::Ksim { objects } = &world.origin
        && !objects.is_empty()
    {
        // The object list drawn lightly: the bitmap (the boxes) is what the robot meets, the
        // list says what the boxes were meant to be.
        svg.open(
            "g",
            &attrs!["id" => "ksim-objects", "fill" => "none", "stroke" => "#c8a070", "stroke-width" => 1.0,
                "stroke-dasharray" => "3 2"],
        );
        for o in objects {
            let (cx, cy) = f.p(o.center);
            match o.kind {
                KsimObjectKind::Brick => {
                    let (bw, bh) = KSIM_BRICK_MM;
                    let b = BoxObstacle { center: o.center, width_mm: bw, height_mm: bh, angle_deg: o.angle_deg };
                    polygon(svg, f, &box_corners(&b), "ksim-object");
                }
                KsimObjectKind::Cork => {
                    let r = f.len(KSIM_CORK_DIAMETER_MM / 2.0);
                    svg.leaf("circle", &attrs!["class" => "ksim-object", "cx" => cx, "cy" => cy, "r" => r]);
                }
                // A lamp that is on is also in the world's lights, drawn below.
                KsimObjectKind::Lamp => {}
                KsimObjectKind::LampOff => {
                    svg.leaf("circle", &attrs!["class" => "ksim-object", "cx" => cx, "cy" => cy, "r" => 6.0]);
                }
            }
        }
        svg.close();
    }

    // The outer walls: a heavy frame just outside the arena.
    svg.leaf(
        "rect",
        &attrs!["class" => "outer-wall", "x" => x0 - 2.0, "y" => y0 - 2.0, "width" => w + 4.0, "height" => h + 4.0,
            "fill" => "none", "stroke" => "#2b2b2b", "stroke-width" => 4.0],
    );

    svg.open("g", &attrs!["id" => "lights"]);
    for l in &world.lights {
        let (cx, cy) = f.p(l.position);
        svg.open("g", &attrs!["class" => "light"]);
        svg.title(&format!(
            "light: ({}, {}) mm, intensity {}",
            num(l.position.x_mm),
            num(l.position.y_mm),
            num(l.intensity)
        ));
        for k in 0..8 {
            let a = f64::from(k) * PI / 4.0;
            let (dx, dy) = (math::cos(a), math::sin(a));
            svg.leaf(
                "line",
                &attrs!["x1" => cx + 8.0 * dx, "y1" => cy + 8.0 * dy, "x2" => cx + 12.0 * dx, "y2" => cy + 12.0 * dy,
                    "stroke" => "#d19a00", "stroke-width" => 1.5],
            );
        }
        svg.leaf("circle", &attrs!["cx" => cx, "cy" => cy, "r" => 6.0, "fill" => "#ffd21f", "stroke" => "#b07d00"]);
        svg.close();
    }
    svg.close();

    svg.open("g", &attrs!["id" => "starts", "fill" => "#30343b", "stroke" => "#30343b"]);
    for (k, s) in world.starts.iter().enumerate() {
        let (cx, cy) = f.p(s.position);
        let (dx, dy) = screen_dir(s.heading_deg);
        let (nx, ny) = (-dy, dx);
        let tip = (cx + 20.0 * dx, cy + 20.0 * dy);
        let base = (cx + 11.0 * dx, cy + 11.0 * dy);
        svg.open("g", &attrs!["class" => "start"]);
        svg.title(&format!(
            "start {k}: ({}, {}) mm, heading {} deg",
            num(s.position.x_mm),
            num(s.position.y_mm),
            num(s.heading_deg)
        ));
        svg.leaf("line", &attrs!["x1" => cx, "y1" => cy, "x2" => base.0, "y2" => base.1, "stroke-width" => 2.0]);
        svg.leaf(
            "polygon",
            &attrs!["points" => points(&[tip, (base.0 + 5.0 * nx, base.1 + 5.0 * ny), (base.0 - 5.0 * nx, base.1 - 5.0 * ny)]),
                "stroke-width" => 1.0, "stroke-linejoin" => "round"],
        );
        svg.leaf("circle", &attrs!["cx" => cx, "cy" => cy, "r" => 2.0]);
        svg.text(
            "text",
            &attrs!["class" => "start-label", "x" => cx - 11.0 * dx, "y" => cy - 11.0 * dy + 4.5, "text-anchor" => "middle",
                "font-size" => 12.0, "font-weight" => "bold", "stroke" => "none"],
            &k.to_string(),
        );
        svg.close();
    }
    svg.close();
}

/// The zones where the paths entered them ([`Trajectory::zone_entries`]): a faint dashed
/// ring of the zone's size at each entry, over the zones and under the paths. A relocated
/// zone (the maze) moves at once after an entry, so the rings show where it was found, and
/// the world's zones only where the zones began. An entry of a zone the world lacks (a
/// path from another world) is not drawn.
fn draw_zone_entries(svg: &mut Svg, world: &World, f: &Frame, trajectories: &[Trajectory]) {
    if trajectories.iter().all(|t| t.zone_entries.is_empty()) {
        return;
    }
    svg.open(
        "g",
        &attrs!["id" => "zone-entries", "fill" => "none", "stroke" => ZONE, "stroke-opacity" => "0.6",
            "stroke-width" => 1.5, "stroke-dasharray" => "5 3"],
    );
    for t in trajectories {
        for (step, e) in &t.zone_entries {
            let Some(zone) = world.zones.get(e.zone) else { continue };
            let (cx, cy) = f.p(e.center);
            svg.open("g", &[]);
            svg.title(&format!(
                "{}: zone {} entered at step {step}, at ({}, {}) mm",
                t.label,
                e.zone,
                num(e.center.x_mm),
                num(e.center.y_mm)
            ));
            svg.leaf("circle", &attrs!["class" => "zone-entry", "cx" => cx, "cy" => cy, "r" => f.len(zone.radius_mm)]);
            svg.close();
        }
    }
    svg.close();
}

/// A contact cross, `r` px from the centre to each arm's end.
fn cross(x: f64, y: f64, r: f64) -> String {
    format!(
        "M{} {} L{} {} M{} {} L{} {}",
        num(x - r),
        num(y - r),
        num(x + r),
        num(y + r),
        num(x - r),
        num(y + r),
        num(x + r),
        num(y - r)
    )
}

/// The robot's body as a circle with a radius line along its heading.
fn body(svg: &mut Svg, f: &Frame, x_mm: f64, y_mm: f64, heading_deg: f64, diameter_mm: f64, class: &str) {
    let (cx, cy) = (f.x(x_mm), f.y(y_mm));
    let r = f.len(diameter_mm / 2.0);
    let (dx, dy) = screen_dir(heading_deg);
    svg.open("g", &attrs!["class" => class]);
    svg.leaf("circle", &attrs!["cx" => cx, "cy" => cy, "r" => r]);
    svg.leaf("line", &attrs!["x1" => cx, "y1" => cy, "x2" => cx + r * dx, "y2" => cy + r * dy]);
    svg.close();
}

/// Path length between two direction marks, mm: a few per arena side (more apart on a path
/// so long that it would have more than [`MAX_DIRECTION_MARKS`]).
pub const DIRECTION_MARK_SPACING_MM: f64 = 150.0;

/// The most direction marks on one path.
pub const MAX_DIRECTION_MARKS: usize = 400;

/// A filled arrowhead of size `r` px centred on (`x`, `y`) px, pointing `dir_rad`
/// (counter-clockwise from +x in the world, so with y flipped on the screen): the path data
/// `M tip L corner L corner Z`.
fn arrowhead(x: f64, y: f64, dir_rad: f64, r: f64) -> String {
    let (ux, uy) = (math::cos(dir_rad), -math::sin(dir_rad));
    let (nx, ny) = (-uy, ux);
    let (bx, by) = (x - 0.6 * r * ux, y - 0.6 * r * uy);
    let p = |px: f64, py: f64| format!("{} {}", num(px), num(py));
    format!(
        "M{} L{} L{} Z",
        p(x + r * ux, y + r * uy),
        p(bx + 0.7 * r * nx, by + 0.7 * r * ny),
        p(bx - 0.7 * r * nx, by - 0.7 * r * ny)
    )
}

/// Paths in distinct colours (one `<path class="trajectory">` each, with `direction` arrowheads
/// along it every [`DIRECTION_MARK_SPACING_MM`]), the bodies at their start
/// (dashed) and end (tinted), and a red cross where each contact began.
pub(crate) fn draw_trajectories(svg: &mut Svg, f: &Frame, trajectories: &[Trajectory], diameter_mm: f64, bodies: bool) {
    svg.open(
        "g",
        &attrs!["id" => "trajectories", "fill" => "none", "stroke-linecap" => "round", "stroke-linejoin" => "round"],
    );
    for (i, t) in trajectories.iter().enumerate() {
        let colour = path_colour(i);
        svg.open("g", &attrs!["class" => "run", "stroke" => colour]);
        svg.title(&t.label);
        let d = path_data(t.steps.iter().map(|s| (f.x(s.x_mm), f.y(s.y_mm))));
        svg.leaf("path", &attrs!["class" => "trajectory", "d" => d, "stroke-width" => 2.0, "stroke-opacity" => "0.9"]);
        // Which way the path runs (a right-wall follower is told from a left one by it).
        svg.open("g", &attrs!["class" => "direction-marks", "fill" => colour, "stroke" => "none"]);
        let spacing_mm = DIRECTION_MARK_SPACING_MM.max(t.distance_mm() / MAX_DIRECTION_MARKS as f64);
        for (x_mm, y_mm, dir_rad) in t.direction_marks(spacing_mm, MAX_DIRECTION_MARKS) {
            svg.leaf("path", &attrs!["class" => "direction", "d" => arrowhead(f.x(x_mm), f.y(y_mm), dir_rad, 5.0)]);
        }
        svg.close();
        if bodies && let (Some(a), Some(b)) = (t.steps.first(), t.steps.last()) {
            svg.open("g", &attrs!["stroke-width" => 1.5]);
            svg.open("g", &attrs!["stroke-dasharray" => "4 3"]);
            body(svg, f, a.x_mm, a.y_mm, a.heading_deg, diameter_mm, "body-start");
            svg.close();
            svg.open("g", &attrs!["fill" => colour, "fill-opacity" => "0.25"]);
            body(svg, f, b.x_mm, b.y_mm, b.heading_deg, diameter_mm, "body-end");
            svg.close();
            svg.close();
        }
        svg.close();
    }
    // Contacts last, over every path and body.
    svg.open("g", &attrs!["id" => "contacts", "stroke" => HIT, "stroke-width" => 3.0]);
    for t in trajectories {
        for i in t.contact_starts() {
            let s = &t.steps[i];
            svg.open("g", &[]);
            svg.title(&format!("{}: contact at step {}", t.label, s.step));
            svg.leaf("path", &attrs!["class" => "hit", "d" => cross(f.x(s.x_mm), f.y(s.y_mm), 6.0)]);
            svg.close();
        }
    }
    svg.close();
    svg.close();
}

/// One legend line for a path: what a person wants to compare between runs.
pub(crate) fn path_summary(t: &Trajectory, zones: bool) -> String {
    let (Some(first), Some(last)) = (t.steps.first(), t.steps.last()) else {
        return format!("{}: no steps", t.label);
    };
    let steps = last.step.saturating_sub(first.step);
    let contacts = t.contact_starts().len();
    let mut s = format!(
        "{}: {steps} steps ({:.1} s), {:.0} mm travelled, {:.0} mm net, {contacts} contact{}",
        t.label,
        last.time_s - first.time_s,
        t.distance_mm(),
        t.net_displacement_mm(),
        if contacts == 1 { "" } else { "s" }
    );
    if zones {
        s.push_str(&format!(", {} zone visit{}", last.zone_visits, if last.zone_visits == 1 { "" } else { "s" }));
    }
    s
}

/// The scale bar, a key of the symbols in use, and one line per path.
fn draw_legend(svg: &mut Svg, world: &World, trajectories: &[Trajectory], l: &Layout, bodies: bool) {
    let f = &l.frame;
    let x0 = f.left_px.min(MARGIN_PX * 2.0);
    let y = l.legend_top_px + 10.0;
    let bar_mm = nice_length(world.arena.width_mm / 5.0);
    let bar = f.len(bar_mm);
    svg.open("g", &attrs!["id" => "scale-bar", "stroke" => "#222222", "stroke-width" => 2.0]);
    svg.leaf("path", &attrs!["d" => format!("M{} {} V{} H{} V{}", num(x0), num(y - 5.0), num(y), num(x0 + bar), num(y - 5.0)), "fill" => "none"]);
    svg.text(
        "text",
        &attrs!["x" => x0 + bar + 8.0, "y" => y + 4.0, "font-size" => 12.0, "stroke" => "none", "fill" => "#222222"],
        &format!("{} mm", num(bar_mm)),
    );
    svg.close();

    // The key: only the symbols this picture uses.
    let mut kx = x0 + bar + 70.0;
    let ky = y;
    svg.open("g", &attrs!["id" => "key", "font-size" => 12.0, "fill" => "#333333"]);
    let label = |svg: &mut Svg, kx: &mut f64, text: &str| {
        svg.text("text", &attrs!["x" => *kx + 14.0, "y" => ky + 4.0], text);
        *kx += 14.0 + 6.5 * text.chars().count() as f64 + 18.0;
    };
    if !world.starts.is_empty() {
        let (cx, cy) = (kx + 4.0, ky);
        svg.leaf("polygon", &attrs!["points" => points(&[(cx + 6.0, cy), (cx - 2.0, cy - 5.0), (cx - 2.0, cy + 5.0)]), "fill" => "#30343b"]);
        label(svg, &mut kx, "start");
    }
    if !world.zones.is_empty() {
        svg.leaf("circle", &attrs!["cx" => kx + 5.0, "cy" => ky, "r" => 6.0, "fill" => ZONE, "fill-opacity" => "0.18", "stroke" => ZONE, "stroke-width" => 1.5]);
        label(svg, &mut kx, "zone");
        if trajectories.iter().any(|t| !t.zone_entries.is_empty()) {
            svg.leaf("circle", &attrs!["cx" => kx + 5.0, "cy" => ky, "r" => 6.0, "fill" => "none", "stroke" => ZONE, "stroke-opacity" => "0.6", "stroke-width" => 1.5, "stroke-dasharray" => "3 2"]);
            label(svg, &mut kx, "zone entered");
        }
    }
    if !world.lights.is_empty() {
        svg.leaf(
            "circle",
            &attrs!["cx" => kx + 5.0, "cy" => ky, "r" => 5.0, "fill" => "#ffd21f", "stroke" => "#b07d00"],
        );
        label(svg, &mut kx, "light");
    }
    if bodies && !trajectories.is_empty() {
        svg.leaf("circle", &attrs!["cx" => kx + 5.0, "cy" => ky, "r" => 6.0, "fill" => "none", "stroke" => "#333333", "stroke-dasharray" => "3 2"]);
        label(svg, &mut kx, "body at start");
        svg.leaf("circle", &attrs!["cx" => kx + 5.0, "cy" => ky, "r" => 6.0, "fill" => "#333333", "fill-opacity" => "0.25", "stroke" => "#333333"]);
        label(svg, &mut kx, "at end");
    }
    if !trajectories.is_empty() {
        svg.leaf("path", &attrs!["d" => cross(kx + 5.0, ky, 5.0), "stroke" => HIT, "stroke-width" => 2.5]);
        label(svg, &mut kx, "contact");
    }
    svg.close();

    svg.open("g", &attrs!["id" => "legend", "font-size" => 12.0]);
    let zones = !world.zones.is_empty();
    for (i, t) in trajectories.iter().enumerate() {
        let ry = y + ROW_PX * (i + 1) as f64;
        svg.leaf(
            "line",
            &attrs!["x1" => x0, "y1" => ry, "x2" => x0 + 26.0, "y2" => ry, "stroke" => path_colour(i), "stroke-width" => 3.0],
        );
        svg.text("text", &attrs!["x" => x0 + 34.0, "y" => ry + 4.0, "fill" => "#222222"], &path_summary(t, zones));
    }
    svg.close();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_lengths() {
        assert_eq!(nice_length(160.0), 100.0);
        assert_eq!(nice_length(200.0), 200.0);
        assert_eq!(nice_length(499.0), 200.0);
        assert_eq!(nice_length(0.1), 1.0);
    }

    #[test]
    fn the_frame_flips_y() {
        let f = Frame { px_per_mm: 2.0, left_px: 10.0, top_px: 20.0, height_mm: 100.0 };
        assert_eq!(f.p(Point::new(0.0, 100.0)), (10.0, 20.0));
        assert_eq!(f.p(Point::new(5.0, 0.0)), (20.0, 220.0));
    }

    #[test]
    fn a_box_turned_a_quarter_swaps_its_extent() {
        let b = BoxObstacle { center: Point::new(0.0, 0.0), width_mm: 4.0, height_mm: 2.0, angle_deg: 90.0 };
        let c = box_corners(&b);
        let max_y = c.iter().map(|p| p.y_mm).fold(f64::MIN, f64::max);
        assert!((max_y - 2.0).abs() < 1e-9);
    }
}
