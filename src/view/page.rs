//! The live view's one page: the world as inline SVG (drawn by [`crate::render`], as the
//! pictures and the replay page are), the robot with its rays, the readings as bars, the
//! wheels, step and time, zone visits, the fitness curves of an evolution, and STOP for the
//! real robot. Pure.
//!
//! A team is drawn by a layer of its own (`#team`, shown by the first team frame instead of
//! the lone robot's `#robot`): one path per colour for the bodies and one for the trails,
//! four for the rays (by reading, as the lone robot's are shaded), one for the heading
//! marks and one for the contacts, each holding every robot of its kind, so a frame of a
//! thousand robots sets a score of attributes, not thousands of elements.
//!
//! The HTML, script and style are files in `src/view/page/` (`index.html` with its pieces
//! `stop.html` and `fitness.html`, `app.js`, `style.css`), built into the program: the
//! server serves the page, its script and its style at three addresses of its own, so its
//! `Content-Security-Policy` can forbid inline script. Nothing else is fetched but the
//! WebSocket: no fonts, images or other sites, so the page works offline.

use serde::Serialize;

use super::frame::RayCaster;
use crate::math;
use crate::render::PictureOptions;
use crate::render::replay::{SENSOR_BARS_CSS, push_sensor_bars, script_json};
use crate::render::svg::{Svg, attrs, escape, num};
use crate::render::world::{Frame, PATH_COLOURS, draw_all, layout};
use crate::robot::IR_COUNT;
use crate::sim::Body;
use crate::sim::sensor::RAYS;
use crate::world::World;

/// What the robot is drawn in.
#[derive(Debug, Clone)]
pub enum Scenery {
    /// A simulated world: the robot moves in it, its rays are cut by its obstacles.
    World {
        /// The world (boxed: it is large, and the page is built once).
        world: Box<World>,
        /// The robot's body.
        body: Body,
        /// The IR model's range, mm (the rays' longest).
        range_mm: f32,
    },
    /// The real robot: no world; the robot stays in the middle, its rays shaded by the
    /// readings.
    Robot {
        /// The robot's body.
        body: Body,
        /// The IR model's range, mm.
        range_mm: f32,
    },
}

/// The page of one command.
#[derive(Debug, Clone)]
pub struct Page {
    /// The heading, e.g. `sim: worlds/maze.world`.
    pub title: String,
    /// What is drawn.
    pub scenery: Scenery,
    /// Show the fitness curves (`evolve`).
    pub fitness: bool,
}

/// The page, with `{{title}}`, `{{stop}}`, `{{world}}`, `{{bars}}`, `{{fitness}}` and
/// `{{data}}` to fill in ([`Page::html`]).
pub const INDEX_HTML: &str = include_str!("page/index.html");
/// The STOP button, for a page with STOP.
const STOP_HTML: &str = include_str!("page/stop.html");
/// The fitness curves, for `evolve`'s page.
const FITNESS_HTML: &str = include_str!("page/fitness.html");
/// The page's script (served at `app.js`): it reads the page data, then draws each frame.
pub const APP_JS: &str = include_str!("page/app.js");
/// The page's own style; [`style_css`] adds the sensor bars' to it.
const STYLE_CSS: &str = include_str!("page/style.css");

/// The page's whole style sheet (served at `style.css`): the sensor bars' (shared with the
/// replay page), then the page's own, which may override it.
pub fn style_css() -> String {
    format!("{SENSOR_BARS_CSS}{STYLE_CSS}")
}

/// What the page's script needs to draw frames, read from the page's `view-data` block.
#[derive(Debug, Serialize)]
struct PageData {
    /// World millimetres to picture pixels.
    frame: Frame,
    /// Whether there is a world (else the robot stays in the middle: the real robot).
    world: bool,
    /// Whether the page shows the fitness curves.
    fitness: bool,
    /// Whether the page has STOP.
    stop: bool,
    /// The rays' longest, mm.
    range_mm: f32,
    /// Each ray's angle off its sensor's axis, radians counter-clockwise.
    offsets: [f64; RAYS],
    /// Each sensor's place in the robot frame, mm, and the direction it faces, radians:
    /// `[x_mm, y_mm, direction_rad]`.
    sensors: [[f32; 3]; IR_COUNT],
    /// The body's radius, mm.
    radius_mm: f32,
    /// The colours of a team's robots, robot `i` in `colours[i % len]` (the pictures').
    colours: &'static [&'static str],
}

/// `template` with each `{{name}}` replaced by its value in `values` (and an unknown name by
/// nothing), in one pass: a value is never searched for names itself.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len() + values.iter().map(|(_, v)| v.len()).sum::<usize>());
    let mut rest = template;
    while let Some(open) = rest.find("{{") {
        out.push_str(&rest[..open]);
        let after = &rest[open + 2..];
        let Some(close) = after.find("}}") else {
            out.push_str(&rest[open..]);
            return out;
        };
        let name = &after[..close];
        out.push_str(values.iter().find(|(k, _)| *k == name).map_or("", |(_, v)| v));
        rest = &after[close + 2..];
    }
    out.push_str(rest);
    out
}

/// Scale of the robot-only picture, px per mm.
const ROBOT_PX_PER_MM: f64 = 2.5;
/// Side of the robot-only picture, px.
const ROBOT_PICTURE_PX: f64 = 360.0;

impl Page {
    /// The ray caster for this page's world (`None` without a world).
    pub fn caster(&self) -> Option<RayCaster> {
        match &self.scenery {
            Scenery::World { world, body, range_mm } => Some(RayCaster::new(world, body.clone(), *range_mm)),
            Scenery::Robot { .. } => None,
        }
    }

    fn body(&self) -> &Body {
        match &self.scenery {
            Scenery::World { body, .. } | Scenery::Robot { body, .. } => body,
        }
    }

    /// The whole page ([`INDEX_HTML`] filled in); `stop`: with the STOP button. Its style
    /// and script are [`style_css`] and [`APP_JS`], served at `style.css` and `app.js`.
    pub fn html(&self, stop: bool) -> String {
        let body = self.body();
        let (svg, frame, range_mm) = match &self.scenery {
            Scenery::World { world, body, range_mm } => {
                let opts =
                    PictureOptions { body_diameter_mm: f64::from(body.diameter_mm), ..PictureOptions::default() };
                let l = layout(world, 0, &opts);
                let mut svg = Svg::new(l.width_px, l.height_px, false);
                draw_all(&mut svg, world, &[], &opts, &l, false);
                draw_team(&mut svg);
                draw_robot(&mut svg, &l.frame, body, *range_mm);
                (svg.finish(), l.frame, *range_mm)
            }
            Scenery::Robot { body, range_mm } => {
                let s = ROBOT_PX_PER_MM;
                let side_mm = ROBOT_PICTURE_PX / s;
                let frame =
                    Frame { px_per_mm: s, left_px: ROBOT_PICTURE_PX / 2.0, top_px: 0.0, height_mm: side_mm / 2.0 };
                let mut svg = Svg::new(ROBOT_PICTURE_PX, ROBOT_PICTURE_PX, false);
                svg.leaf(
                    "rect",
                    &attrs!["width" => ROBOT_PICTURE_PX, "height" => ROBOT_PICTURE_PX, "fill" => "#ffffff"],
                );
                draw_robot(&mut svg, &frame, body, *range_mm);
                (svg.finish(), frame, *range_mm)
            }
        };
        let offsets_rad = match self.caster() {
            Some(c) => c.offsets_rad().map(f64::from),
            None => [0.0; RAYS],
        };
        let data = PageData {
            frame,
            world: matches!(self.scenery, Scenery::World { .. }),
            fitness: self.fitness,
            stop,
            range_mm,
            offsets: offsets_rad,
            sensors: body.sensors.map(|s| [s.position.x, s.position.y, s.direction_rad]),
            radius_mm: body.radius_mm(),
            colours: &PATH_COLOURS,
        };
        let mut bars = String::new();
        push_sensor_bars(&mut bars);
        fill(
            INDEX_HTML,
            &[
                ("title", &escape(&self.title)),
                ("stop", if stop { STOP_HTML } else { "" }),
                ("world", &svg),
                ("bars", &bars),
                ("fitness", if self.fitness { FITNESS_HTML } else { "" }),
                ("data", &script_json(&data)),
            ],
        )
    }
}

/// Opacity of a team's rays by their sensor's reading: up to a quarter of the range (0..=1023)
/// in the first path, and so on (the lone robot's rays go from 0.3 to 1 smoothly).
const TEAM_RAY_OPACITY: [&str; 4] = ["0.3", "0.5", "0.75", "1"];

/// A team's layer, hidden until the first team frame: empty paths the script fills with
/// every robot (see the module documentation), trails under rays under bodies. The script
/// writes whole tenths of a pixel: the layer is scaled by 0.1, its stroke widths by 10.
fn draw_team(svg: &mut Svg) {
    svg.open("g", &attrs!["id" => "team", "visibility" => "hidden", "transform" => "scale(0.1)"]);
    for (c, colour) in PATH_COLOURS.iter().enumerate() {
        svg.leaf(
            "path",
            &attrs!["id" => format!("team-trail-{c}"), "class" => "team-trail", "d" => "", "fill" => "none",
                "stroke" => *colour, "stroke-opacity" => "0.5", "stroke-width" => 15.0],
        );
    }
    for (b, opacity) in TEAM_RAY_OPACITY.iter().enumerate() {
        svg.leaf(
            "path",
            &attrs!["id" => format!("team-rays-{b}"), "class" => "team-rays", "d" => "", "stroke" => "#e0201b",
                "stroke-opacity" => *opacity, "stroke-width" => 10.0, "stroke-linecap" => "round"],
        );
    }
    for (c, colour) in PATH_COLOURS.iter().enumerate() {
        svg.leaf(
            "path",
            &attrs!["id" => format!("team-body-{c}"), "class" => "team-body", "d" => "", "fill" => *colour,
                "fill-opacity" => "0.35", "stroke" => *colour, "stroke-width" => 15.0],
        );
    }
    svg.leaf(
        "path",
        &attrs!["id" => "team-hit", "d" => "", "fill" => "none", "stroke" => "#e0201b", "stroke-width" => 20.0],
    );
    svg.leaf("path", &attrs!["id" => "team-heading", "d" => "", "stroke" => "#222222", "stroke-width" => 15.0]);
    svg.close();
}

/// The robot at the origin in its own frame, hidden until the first frame (the script moves
/// it with a `transform` and shows it): a trail, the rays (their ends set by each frame), the body and a heading mark.
fn draw_robot(svg: &mut Svg, frame: &Frame, body: &Body, range_mm: f32) {
    let s = frame.px_per_mm;
    let r = f64::from(body.radius_mm()) * s;
    svg.leaf(
        "polyline",
        &attrs!["id" => "trail", "points" => "", "fill" => "none", "stroke" => "#1f5fbf", "stroke-opacity" => "0.5",
            "stroke-width" => 2.0, "stroke-linejoin" => "round"],
    );
    svg.open(
        "g",
        &attrs!["id" => "robot", "transform" => format!("translate({} {})", num(frame.x(0.0)), num(frame.y(0.0))),
            "visibility" => "hidden"],
    );
    for (k, sensor) in body.sensors.iter().enumerate() {
        let (x1, y1) = (f64::from(sensor.position.x) * s, -f64::from(sensor.position.y) * s);
        let l = f64::from(range_mm) * s;
        let dir = f64::from(sensor.direction_rad);
        for j in 0..RAYS {
            svg.leaf(
                "line",
                &attrs!["id" => format!("ray-{k}-{j}"), "class" => "ray", "x1" => x1, "y1" => y1,
                    "x2" => x1 + l * math::cos(dir), "y2" => y1 - l * math::sin(dir), "stroke" => "#e0201b",
                    "stroke-opacity" => "0.35", "stroke-width" => 1.0, "stroke-linecap" => "round"],
            );
        }
    }
    svg.leaf(
        "circle",
        &attrs!["id" => "body", "r" => r, "fill" => "#1f5fbf", "fill-opacity" => "0.35", "stroke" => "#1f5fbf", "stroke-width" => 2.0],
    );
    svg.leaf(
        "line",
        &attrs!["x1" => 0.0, "y1" => 0.0, "x2" => r, "y2" => 0.0, "stroke" => "#222222", "stroke-width" => 2.0],
    );
    svg.close();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Model;

    #[test]
    fn the_page_fetches_nothing_and_has_a_stop_only_when_asked() {
        let world = crate::world::parse_bytes("t.world", b"arena 500 400\nbox 100 100 40 40\n").expect("world").0;
        let page = Page {
            title: "sim: <t>".into(),
            scenery: Scenery::World { world: Box::new(world), body: Body::new(Model::KheperaII), range_mm: 50.0 },
            fitness: true,
        };
        let html = page.html(false);
        assert!(html.contains("sim: &lt;t&gt;"));
        assert!(!html.contains("id=\"stop\""));
        assert!(page.html(true).contains("id=\"stop\""));
        // It fetches its own script and style only, and has no inline script or style that
        // the server's Content-Security-Policy would refuse.
        let refs: Vec<&str> = html
            .split(['"', '\''])
            .collect::<Vec<_>>()
            .windows(2)
            .filter(|w| w[0].ends_with("src=") || w[0].ends_with("href="))
            .map(|w| w[1])
            .collect();
        assert_eq!(refs, ["style.css", "app.js"]);
        assert_eq!(html.matches("<script").count(), 2);
        assert!(html.contains("<script type=\"application/json\" id=\"view-data\">"));
        for needle in ["style=", "<style", "onclick", "javascript:", "@import", "xmlns:xlink"] {
            assert!(!html.contains(needle), "inline style or script, or an outside reference: {needle}");
        }
        assert_eq!(html.matches("url(").count(), html.matches("url(#").count(), "only references within the page");
        assert!(html.contains("id=\"ray-7-4\"") && html.contains("id=\"fit-best\""));
        assert!(html.contains("id=\"team-body-7\"") && html.contains("id=\"team-rays-3\""), "the team layer");
        assert!(!html.contains("{{"), "every piece filled in");
        for (css_js, needle) in [(style_css(), "url("), (APP_JS.to_string(), "http://")] {
            assert!(!css_js.contains(needle), "the style or script refers to something outside: {needle}");
        }
    }

    #[test]
    fn filling_a_template_does_not_fill_the_values() {
        assert_eq!(fill("a{{x}}b{{y}}c{{z}}", &[("x", "{{y}}"), ("y", "2")]), "a{{y}}b2c");
        assert_eq!(fill("open {{x", &[("x", "1")]), "open {{x");
    }
}
