//! The live view's one page: the world as inline SVG (drawn by [`crate::render`], as the
//! pictures and the replay page are), the robot with its rays, the readings as bars, the
//! wheels, step and time, zone visits, the fitness curves of an evolution, and STOP for the
//! real robot. Self-contained as the replay page is: nothing is fetched but the page itself
//! and its WebSocket, so it opens offline. Pure.

use std::fmt::Write as _;

use super::frame::RayCaster;
use crate::render::PictureOptions;
use crate::render::replay::{SENSOR_BARS_CSS, push_sensor_bars};
use crate::render::svg::{Svg, attrs, escape, num};
use crate::render::world::{Frame, draw_all, layout};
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

    /// The whole page; `stop`: with the STOP button.
    pub fn html(&self, stop: bool) -> String {
        let body = self.body();
        let (svg, frame, range_mm) = match &self.scenery {
            Scenery::World { world, body, range_mm } => {
                let opts =
                    PictureOptions { body_diameter_mm: f64::from(body.diameter_mm), ..PictureOptions::default() };
                let l = layout(world, 0, &opts);
                let mut svg = Svg::new(l.width_px, l.height_px, false);
                draw_all(&mut svg, world, &[], &opts, &l, false);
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
        let caster = self.caster();
        let offsets: Vec<f64> = match &caster {
            Some(c) => c.offsets_rad().iter().map(|&o| f64::from(o)).collect(),
            None => vec![0.0; RAYS],
        };
        let mut data = String::new();
        let _ = write!(
            data,
            "{{\"frame\":{{\"px_per_mm\":{},\"left_px\":{},\"top_px\":{},\"height_mm\":{}}},\"world\":{},\"fitness\":{},\"stop\":{},\"range_mm\":{},\"offsets\":{:?},\"sensors\":[",
            frame.px_per_mm,
            frame.left_px,
            frame.top_px,
            frame.height_mm,
            matches!(self.scenery, Scenery::World { .. }),
            self.fitness,
            stop,
            range_mm,
            offsets
        );
        for (k, s) in body.sensors.iter().enumerate() {
            if k > 0 {
                data.push(',');
            }
            let _ = write!(data, "[{},{},{}]", s.position.x, s.position.y, s.direction_rad);
        }
        data.push_str("]}");

        let mut h = String::with_capacity(svg.len() + 16_000);
        h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        let _ = writeln!(h, "<title>{} – live</title>", escape(&self.title));
        let _ = writeln!(h, "<style>{STYLE}{SENSOR_BARS_CSS}</style>\n</head>\n<body>");
        let _ = writeln!(h, "<h1>{} <span id=\"status\">connecting…</span></h1>", escape(&self.title));
        if stop {
            h.push_str("<button id=\"stop\" type=\"button\" title=\"Stop the motors (D,0,0) and end the run, as Ctrl-C does\">STOP</button>\n");
        }
        h.push_str("<div id=\"wrap\">\n<div id=\"view\">\n");
        h.push_str(&svg);
        h.push_str("</div>\n<div id=\"panel\">\n<div id=\"readout\">waiting for the first frame…</div>\n");
        push_sensor_bars(&mut h);
        h.push_str("<p class=\"help\">IR proximity, raw 0–1023 (high = close).</p>\n");
        if self.fitness {
            h.push_str("<h2>Fitness per generation</h2>\n");
            h.push_str("<svg id=\"fitness\" width=\"360\" height=\"200\" viewBox=\"0 0 360 200\">");
            h.push_str("<rect width=\"360\" height=\"200\" fill=\"#ffffff\"/>");
            h.push_str("<polyline id=\"fit-best\" points=\"\" fill=\"none\" stroke=\"#1f5fbf\" stroke-width=\"2\"/>");
            h.push_str("<polyline id=\"fit-mean\" points=\"\" fill=\"none\" stroke=\"#e07b00\" stroke-width=\"2\"/>");
            h.push_str("<polyline id=\"fit-champion\" points=\"\" fill=\"none\" stroke=\"#2e9d3a\" stroke-width=\"1.5\" stroke-dasharray=\"4 3\"/>");
            h.push_str("<text id=\"fit-top\" x=\"4\" y=\"12\" font-size=\"11\" fill=\"#444\"></text>");
            h.push_str(
                "<text id=\"fit-gens\" x=\"356\" y=\"196\" font-size=\"11\" fill=\"#444\" text-anchor=\"end\"></text>",
            );
            h.push_str("</svg>\n<p class=\"help\"><span style=\"color:#1f5fbf\">best</span>, <span style=\"color:#e07b00\">mean</span>, <span style=\"color:#2e9d3a\">champion (post-evaluation)</span>; the world replays the best network so far.</p>\n<div id=\"fit-readout\"></div>\n");
        }
        h.push_str("</div>\n</div>\n");
        let _ =
            writeln!(h, "<script type=\"application/json\" id=\"view-data\">{}</script>", data.replace('<', "\\u003c"));
        let _ = writeln!(h, "<script>{SCRIPT}</script>\n</body>\n</html>");
        h
    }
}

/// The robot at the origin in its own frame (the script moves it with a `transform`): a
/// trail, the rays (their ends set by each frame), the body and a heading mark.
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
        &attrs!["id" => "robot", "transform" => format!("translate({} {})", num(frame.x(0.0)), num(frame.y(0.0)))],
    );
    for (k, sensor) in body.sensors.iter().enumerate() {
        let (x1, y1) = (f64::from(sensor.position.x) * s, -f64::from(sensor.position.y) * s);
        let l = f64::from(range_mm) * s;
        let dir = f64::from(sensor.direction_rad);
        for j in 0..RAYS {
            svg.leaf(
                "line",
                &attrs!["id" => format!("ray-{k}-{j}"), "class" => "ray", "x1" => x1, "y1" => y1,
                    "x2" => x1 + l * dir.cos(), "y2" => y1 - l * dir.sin(), "stroke" => "#e0201b",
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

const STYLE: &str = r#"
body { font-family: sans-serif; margin: 16px; color: #222; background: #f4f4f2; }
h1 { font-size: 18px; margin: 0 0 10px 0; }
h2 { font-size: 14px; margin: 14px 0 4px 0; }
#status { font-size: 13px; font-weight: normal; color: #666; margin-left: 12px; }
#status.live { color: #2e9d3a; }
#status.gone { color: #e0201b; }
#stop { font-size: 28px; font-weight: bold; color: #fff; background: #d0101b; border: 3px solid #800; border-radius: 10px;
        padding: 12px 48px; margin: 0 0 12px 0; cursor: pointer; }
#stop:disabled { background: #888; border-color: #555; cursor: default; }
#wrap { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
#view svg { max-width: 100%; height: auto; background: #fff; box-shadow: 0 1px 4px rgba(0,0,0,.2); }
#panel { min-width: 300px; max-width: 380px; background: #fff; padding: 12px; box-shadow: 0 1px 4px rgba(0,0,0,.2); }
#readout, #fit-readout { font-family: monospace; font-size: 13px; white-space: pre; margin: 0 0 8px 0; }
.help { font-size: 12px; color: #666; }
"#;

const SCRIPT: &str = r##"
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("view-data").textContent);
  var F = D.frame, S = F.px_per_mm, NR = D.offsets.length;
  function X(x) { return F.left_px + x * S; }
  function Y(y) { return F.top_px + (F.height_mm - y) * S; }
  var token = new URLSearchParams(location.search).get("token") || "";
  var status = document.getElementById("status");
  var readout = document.getElementById("readout");
  var robot = document.getElementById("robot"), bodyEl = document.getElementById("body");
  var trail = document.getElementById("trail"), trailPts = [];
  var rays = [];
  for (var k = 0; k < 8; k++) for (var j = 0; j < NR; j++) rays.push(document.getElementById("ray-" + k + "-" + j));
  function setStatus(text, cls) { status.textContent = text; status.className = cls || ""; }
  function bars(ir) {
    for (var k = 0; k < 8; k++) {
      document.getElementById("fill-" + k).style.height = (100 * ir[k] / 1023).toFixed(1) + "%";
      document.getElementById("val-" + k).textContent = ir[k];
    }
  }
  function setRays(lengths, ir) {
    for (var k = 0; k < 8; k++) {
      var s = D.sensors[k], x1 = s[0] * S, y1 = -s[1] * S, v = ir ? ir[k] / 1023 : 0;
      for (var j = 0; j < NR; j++) {
        var a = s[2] + D.offsets[j], l = (lengths ? lengths[k * NR + j] : D.range_mm) * S, el = rays[k * NR + j];
        el.setAttribute("x2", (x1 + l * Math.cos(a)).toFixed(2));
        el.setAttribute("y2", (y1 - l * Math.sin(a)).toFixed(2));
        el.setAttribute("stroke-opacity", ((lengths ? 0.3 : 0.1) + 0.7 * v).toFixed(3));
      }
    }
  }
  function place(s, keepTrail) {
    robot.setAttribute("visibility", "visible");
    robot.setAttribute("transform", "translate(" + X(s.x).toFixed(2) + " " + Y(s.y).toFixed(2) + ") rotate(" + (-s.h).toFixed(2) + ")");
    bodyEl.setAttribute("stroke", s.hit ? "#e0201b" : "#1f5fbf");
    if (keepTrail) {
      trailPts.push(X(s.x).toFixed(1) + "," + Y(s.y).toFixed(1));
      if (trailPts.length > 600) trailPts.shift();
      trail.setAttribute("points", trailPts.join(" "));
    }
    setRays(s.rays, s.ir);
    bars(s.ir);
  }
  function stepText(s, what) {
    return (what ? what + "\n" : "") + "step " + s.step + "   t = " + s.time_s.toFixed(1) + " s" +
      "\nx = " + (s.x === null ? "?" : s.x.toFixed(1)) + " mm   y = " + (s.y === null ? "?" : s.y.toFixed(1)) + " mm" +
      "\nheading = " + (s.h === null ? "?" : s.h.toFixed(1)) + " deg" +
      "\nwheels: left " + s.l + ", right " + s.r + " units" +
      "\nzone visits " + s.zones + (s.hit ? "   CONTACT" : "");
  }
  var lastStep = -1;
  function live(s) {
    if (s.step < lastStep) trailPts = [];
    lastStep = s.step;
    place(s, true);
    readout.textContent = stepText(s, null);
  }
  // The champion's episode, replayed at 10 steps per second, over and over.
  var replay = null, ri = 0, timer = null;
  function startReplay(m) {
    replay = m; ri = 0; trailPts = [];
    if (timer === null) timer = setInterval(function () {
      if (!replay || replay.steps.length === 0) return;
      if (ri >= replay.steps.length) { ri = 0; trailPts = []; }
      var s = replay.steps[ri++];
      place(s, true);
      readout.textContent = stepText(s, replay.label);
    }, 100);
  }
  function gens(rows) {
    if (rows.length === 0) return;
    var top = 0;
    rows.forEach(function (r) { top = Math.max(top, r[1] || 0, r[3] || 0); });
    top = top > 0 ? top * 1.1 : 1;
    var n = rows[rows.length - 1][0];
    function px(g) { return (4 + 352 * (n > 1 ? (g - 1) / (n - 1) : 1)).toFixed(1); }
    function py(v) { return (196 - 180 * v / top).toFixed(1); }
    function line(id, i) {
      var pts = [];
      rows.forEach(function (r) { if (r[i] !== null) pts.push(px(r[0]) + "," + py(r[i])); });
      document.getElementById(id).setAttribute("points", pts.join(" "));
    }
    line("fit-best", 1); line("fit-mean", 2); line("fit-champion", 3);
    document.getElementById("fit-top").textContent = "max " + top.toFixed(3);
    document.getElementById("fit-gens").textContent = "generation " + n;
    var last = rows[rows.length - 1];
    document.getElementById("fit-readout").textContent = "generation " + last[0] + ": best " + last[1].toFixed(4) +
      "  mean " + last[2].toFixed(4) + (last[3] !== null ? "\nchampion " + last[3].toFixed(4) : "");
  }
  function drive(m) {
    robot.setAttribute("visibility", "visible");
    setRays(null, m.ir);
    bars(m.ir);
    readout.textContent = "step " + m.step + "   t = " + m.time_s.toFixed(2) + " s" +
      "\nspeeds sent: left " + m.l + ", right " + m.r + " units" +
      "\nlate ticks " + m.late + " of " + m.ticks + " (" + m.skipped + " skipped)" +
      "\nworst jitter " + m.jitter_ms.toFixed(1) + " ms" +
      "\nretries " + m.retries + " (" + m.timeouts + " timeouts)";
  }
  var ws = null, stopping = false;
  var stopButton = document.getElementById("stop");
  if (stopButton) stopButton.addEventListener("click", function () {
    stopping = true; stopButton.disabled = true; stopButton.textContent = "STOPPING…";
    if (ws && ws.readyState === 1) ws.send("stop " + token);
    else fetch("/stop" + location.search, { method: "POST" });
  });
  function connect() {
    ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" + location.search);
    ws.onopen = function () { setStatus("live", "live"); };
    ws.onmessage = function (e) {
      var m = JSON.parse(e.data);
      if (m.type === "live") live(m.now);
      else if (m.type === "replay") startReplay(m);
      else if (m.type === "gens") gens(m.rows);
      else if (m.type === "drive") drive(m);
      else if (m.type === "stopping") { setStatus("stopping the robot…", "gone"); if (stopButton) stopButton.disabled = true; }
    };
    ws.onclose = function () { setStatus(stopping ? "stopped: the run has ended" : "disconnected: the run has ended (or the server is gone)", "gone"); };
  }
  setRays(null, null);
  connect();
})();
"##;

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
        for needle in ["src=", "href=", "@import", "xmlns:xlink"] {
            assert!(!html.contains(needle), "the page refers to something outside: {needle}");
        }
        assert_eq!(html.matches("url(").count(), html.matches("url(#").count(), "only references within the page");
        assert!(html.contains("id=\"ray-7-4\"") && html.contains("id=\"fit-best\""));
    }
}
