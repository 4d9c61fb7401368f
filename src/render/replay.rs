//! The animated replay: one self-contained HTML page with the world as inline SVG, the robot
//! moving along its trajectory, play/pause, speed, a step slider and the eight IR readings.
//!
//! Self-contained means no reference to anything outside the file: no scripts, styles, fonts
//! or images to fetch, no namespace URLs (the inline SVG does not need one, and the script
//! only changes attributes of elements the page already has), so it works offline from a
//! double-click. The trajectory is embedded as JSON in a `<script type="application/json">`
//! block, with `<`, `>` and `&` escaped so no label can close the block.

use std::fmt::Write as _;

use super::csv::Trajectory;
use super::svg::{Svg, attrs, escape, num};
use super::world::{Frame, PictureOptions, draw_all, layout, path_colour};
use crate::math;
use crate::robot::IR_COUNT;
use crate::sim::Body;

/// How the replay is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// The world picture under the robot (title, scale, body size).
    pub picture: PictureOptions,
    /// The IR sensors in the robot frame (x forward, y left, mm) and the direction each
    /// faces (radians counter-clockwise from forward), Khepera order.
    pub sensors: [(f64, f64, f64); IR_COUNT],
    /// Length of a drawn sensor ray, mm (the sensor model's range).
    pub ray_length_mm: f64,
}

impl ReplayOptions {
    /// A replay of `body` with rays `ray_length_mm` long; the picture's body size is the body's.
    pub fn for_body(body: &Body, ray_length_mm: f64, picture: PictureOptions) -> Self {
        let sensors =
            body.sensors.map(|s| (f64::from(s.position.x), f64::from(s.position.y), f64::from(s.direction_rad)));
        let picture = PictureOptions { body_diameter_mm: f64::from(body.diameter_mm), ..picture };
        Self { picture, sensors, ray_length_mm }
    }
}

/// Why a replay page could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// There is nothing to animate.
    #[error("a replay needs at least one trajectory")]
    NoTrajectory,
}

/// `value` as JSON that is also safe inside an HTML `<script>` element: `<`, `>` and `&`,
/// which JSON has only inside strings, are written as `\u` escapes, so no string can close
/// the element or open a comment.
pub(crate) fn script_json<T: serde::Serialize + ?Sized>(value: &T) -> String {
    // Plain data (numbers, strings, arrays, structs of them) always serializes.
    let json = serde_json::to_string(value).expect("plain data serializes to JSON");
    json.replace('<', "\\u003c").replace('>', "\\u003e").replace('&', "\\u0026")
}

/// The data the page's script animates, as JSON: the frame (mm to px), and per trajectory
/// its label, colour and rows `[step, time_s, x_mm, y_mm, heading_deg, ir0..ir7, left,
/// right, hit, zone_visits]` (the CSV's columns, in its order).
fn data_json(frame: &Frame, trajectories: &[Trajectory]) -> String {
    let mut j = String::new();
    let _ = write!(
        j,
        "{{\"frame\":{{\"px_per_mm\":{},\"left_px\":{},\"top_px\":{},\"height_mm\":{}}},\"runs\":[",
        frame.px_per_mm, frame.left_px, frame.top_px, frame.height_mm
    );
    for (i, t) in trajectories.iter().enumerate() {
        if i > 0 {
            j.push(',');
        }
        let _ =
            write!(j, "{{\"label\":{},\"colour\":{},\"steps\":[", script_json(&t.label), script_json(path_colour(i)));
        for (k, s) in t.steps.iter().enumerate() {
            if k > 0 {
                j.push(',');
            }
            let _ = write!(j, "[{},{},{},{},{}", s.step, num(s.time_s), num(s.x_mm), num(s.y_mm), num(s.heading_deg));
            for v in s.ir {
                let _ = write!(j, ",{v}");
            }
            let _ = write!(j, ",{},{},{},{}]", s.left, s.right, u8::from(s.hit), s.zone_visits);
        }
        j.push_str("]}");
    }
    j.push_str("]}");
    j.replace('<', "\\u003c")
}

/// Sensor names in Khepera order, for the bars.
const SENSOR_NAMES: [&str; IR_COUNT] =
    ["left", "left 45°", "front left", "front right", "right 45°", "right", "back right", "back left"];

/// The style of [`push_sensor_bars`], for a page's `<style>`.
pub(crate) const SENSOR_BARS_CSS: &str = r#"
#bars { display: flex; gap: 6px; align-items: flex-end; height: 150px; border-bottom: 1px solid #999; }
.bar { flex: 1; display: flex; flex-direction: column; justify-content: flex-end; align-items: center; height: 100%; }
.fill { width: 100%; background: #e0201b; height: 0; }
.val { font-family: monospace; font-size: 11px; }
.names { display: flex; gap: 6px; font-size: 10px; text-align: center; }
.names div { flex: 1; }
"#;

/// The 8 readings as bars, their values in `#val-K` and heights in `#fill-K` (set by the
/// page's script), with the sensors' names under them: the replay's and the live view's.
pub(crate) fn push_sensor_bars(h: &mut String) {
    h.push_str("<div id=\"bars\">\n");
    for k in 0..IR_COUNT {
        let _ = writeln!(
            h,
            "<div class=\"bar\"><span class=\"val\" id=\"val-{k}\">0</span><div class=\"fill\" id=\"fill-{k}\"></div></div>"
        );
    }
    h.push_str("</div>\n<div class=\"names\">");
    for (k, name) in SENSOR_NAMES.iter().enumerate() {
        let _ = write!(h, "<div>{k}<br>{name}</div>");
    }
    h.push_str("</div>\n");
}

/// The robots, drawn at the origin in their own frame; the script moves each with a
/// `transform` and shades its rays by the readings.
fn draw_robots(svg: &mut Svg, frame: &Frame, trajectories: &[Trajectory], opts: &ReplayOptions) {
    let s = frame.px_per_mm;
    let r = opts.picture.body_diameter_mm / 2.0 * s;
    svg.open("g", &attrs!["id" => "robots"]);
    for i in 0..trajectories.len() {
        let colour = path_colour(i);
        svg.leaf(
            "polyline",
            &attrs!["id" => format!("trail-{i}"), "class" => "trail", "points" => "", "fill" => "none", "stroke" => colour,
                "stroke-width" => 3.0, "stroke-linejoin" => "round", "stroke-linecap" => "round"],
        );
    }
    for i in 0..trajectories.len() {
        let colour = path_colour(i);
        svg.open("g", &attrs!["id" => format!("robot-{i}"), "class" => "robot"]);
        for (k, &(x, y, dir)) in opts.sensors.iter().enumerate() {
            // Robot frame (y left) to screen (y down) at the origin: y is negated.
            let (x1, y1) = (x * s, -y * s);
            let l = opts.ray_length_mm * s;
            svg.leaf(
                "line",
                &attrs!["id" => format!("ray-{i}-{k}"), "class" => "ray", "x1" => x1, "y1" => y1,
                    "x2" => x1 + l * math::cos(dir), "y2" => y1 - l * math::sin(dir), "stroke" => "#e0201b",
                    "stroke-opacity" => "0.15", "stroke-width" => 1.0, "stroke-linecap" => "round"],
            );
        }
        svg.leaf(
            "circle",
            &attrs!["id" => format!("body-{i}"), "class" => "body", "r" => r, "fill" => colour, "fill-opacity" => "0.35",
                "stroke" => colour, "stroke-width" => 2.0],
        );
        svg.leaf(
            "line",
            &attrs!["x1" => 0.0, "y1" => 0.0, "x2" => r, "y2" => 0.0, "stroke" => "#222222", "stroke-width" => 2.0],
        );
        svg.close();
    }
    svg.close();
}

const STYLE: &str = r#"
body { font-family: sans-serif; margin: 16px; color: #222; background: #f4f4f2; }
h1 { font-size: 18px; margin: 0 0 10px 0; }
#wrap { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
#view .trajectory { stroke-opacity: 0.3; }
#view svg { max-width: 100%; height: auto; background: #fff; box-shadow: 0 1px 4px rgba(0,0,0,.2); }
#panel { min-width: 300px; max-width: 360px; background: #fff; padding: 12px; box-shadow: 0 1px 4px rgba(0,0,0,.2); }
.controls { display: flex; gap: 8px; align-items: center; flex-wrap: wrap; margin-bottom: 8px; }
button { font-size: 14px; padding: 4px 12px; min-width: 84px; }
#slider { width: 100%; }
#readout { font-family: monospace; font-size: 13px; white-space: pre; margin: 8px 0; }
.help { font-size: 12px; color: #666; }
"#;

const SCRIPT: &str = r##"
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("replay-data").textContent);
  var F = D.frame;
  function X(x) { return F.left_px + x * F.px_per_mm; }
  function Y(y) { return F.top_px + (F.height_mm - y) * F.px_per_mm; }
  var runs = D.runs.map(function (r, i) {
    var rays = [];
    for (var k = 0; k < 8; k++) rays.push(document.getElementById("ray-" + i + "-" + k));
    var pts = r.steps.map(function (s) { return X(s[2]).toFixed(1) + "," + Y(s[3]).toFixed(1); });
    return { steps: r.steps, label: r.label, pts: pts, rays: rays,
             g: document.getElementById("robot-" + i), body: document.getElementById("body-" + i),
             trail: document.getElementById("trail-" + i), colour: r.colour };
  });
  var last = 0;
  runs.forEach(function (r) { last = Math.max(last, r.steps.length - 1); });
  var slider = document.getElementById("slider");
  var play = document.getElementById("play");
  var speed = document.getElementById("speed");
  var which = document.getElementById("which");
  var readout = document.getElementById("readout");
  slider.max = last;
  var idx = 0, playing = false, before = null, acc = 0;
  function row(r) { return r.steps[Math.min(idx, r.steps.length - 1)]; }
  function show(i) {
    idx = Math.max(0, Math.min(last, i | 0));
    slider.value = idx;
    runs.forEach(function (r) {
      var s = row(r);
      r.g.setAttribute("transform", "translate(" + X(s[2]).toFixed(2) + " " + Y(s[3]).toFixed(2) + ") rotate(" + (-s[4]).toFixed(2) + ")");
      for (var k = 0; k < 8; k++) {
        var v = s[5 + k] / 1023;
        r.rays[k].setAttribute("stroke-opacity", (0.15 + 0.85 * v).toFixed(3));
        r.rays[k].setAttribute("stroke-width", (1 + 4 * v).toFixed(2));
      }
      r.body.setAttribute("stroke", s[15] ? "#e0201b" : r.colour);
      r.trail.setAttribute("points", r.pts.slice(0, Math.min(idx, r.steps.length - 1) + 1).join(" "));
    });
    var r = runs[which ? which.selectedIndex : 0], s = row(r);
    readout.textContent =
      r.label + "\nstep " + s[0] + " of " + r.steps[r.steps.length - 1][0] + "   t = " + s[1].toFixed(1) + " s" +
      "\nx = " + s[2].toFixed(1) + " mm   y = " + s[3].toFixed(1) + " mm" +
      "\nheading = " + s[4].toFixed(1) + " deg" +
      "\nwheels: left " + s[13] + ", right " + s[14] + " units" +
      "\nzone visits " + s[16] + (s[15] ? "   CONTACT" : "");
    for (var k = 0; k < 8; k++) {
      document.getElementById("fill-" + k).style.height = (100 * s[5 + k] / 1023).toFixed(1) + "%";
      document.getElementById("val-" + k).textContent = s[5 + k];
    }
  }
  function tick(t) {
    if (!playing) return;
    if (before === null) before = t;
    acc += (t - before) / 1000 * 10 * parseFloat(speed.value);
    before = t;
    var n = Math.floor(acc);
    if (n > 0) {
      acc -= n;
      if (idx + n >= last) { show(last); stop(); return; }
      show(idx + n);
    }
    requestAnimationFrame(tick);
  }
  function start() {
    if (idx >= last) show(0);
    playing = true; before = null; acc = 0; play.textContent = "\u275A\u275A Pause";
    requestAnimationFrame(tick);
  }
  function stop() { playing = false; play.textContent = "\u25B6 Play"; }
  play.addEventListener("click", function () { if (playing) stop(); else start(); });
  slider.addEventListener("input", function () { show(parseInt(slider.value, 10)); });
  if (which) which.addEventListener("change", function () { show(idx); });
  document.addEventListener("keydown", function (e) {
    if (e.target && e.target.tagName === "SELECT") return;
    if (e.key === " ") { e.preventDefault(); if (playing) stop(); else start(); }
    else if (e.key === "ArrowRight") { stop(); show(idx + 1); }
    else if (e.key === "ArrowLeft") { stop(); show(idx - 1); }
    else if (e.key === "Home") { stop(); show(0); }
    else if (e.key === "End") { stop(); show(last); }
  });
  // #step=N shows step row N; #autoplay starts playing (for screenshots and links; not
  // #play, which would also scroll to the button of that id).
  var h = location.hash.replace(/^#/, "").split("&"), autoplay = false, first = 0;
  h.forEach(function (p) {
    var kv = p.split("=");
    if (kv[0] === "step") first = parseInt(kv[1], 10) || 0;
    if (kv[0] === "autoplay") autoplay = true;
  });
  show(first);
  if (autoplay) start();
})();
"##;

/// The replay page of `trajectories` in `world`.
pub fn replay_html(
    world: &crate::world::World,
    trajectories: &[Trajectory],
    opts: &ReplayOptions,
) -> Result<String, ReplayError> {
    if trajectories.is_empty() || trajectories.iter().any(|t| t.steps.is_empty()) {
        return Err(ReplayError::NoTrajectory);
    }
    let l = layout(world, trajectories.len(), &opts.picture);
    let mut svg = Svg::new(l.width_px, l.height_px, false);
    draw_all(&mut svg, world, trajectories, &opts.picture, &l, false);
    draw_robots(&mut svg, &l.frame, trajectories, opts);
    let svg = svg.finish();

    let title = opts.picture.title.clone().unwrap_or_else(|| "yaks-rs replay".into());
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    let _ = writeln!(h, "<title>{} – replay</title>", escape(&title));
    let _ = writeln!(h, "<style>{STYLE}{SENSOR_BARS_CSS}</style>\n</head>\n<body>");
    let _ = writeln!(h, "<h1>{}</h1>", escape(&title));
    h.push_str("<div id=\"wrap\">\n<div id=\"view\">\n");
    h.push_str(&svg);
    h.push_str("</div>\n<div id=\"panel\">\n<div class=\"controls\">\n");
    h.push_str("<button id=\"play\" type=\"button\">&#9654; Play</button>\n");
    h.push_str("<label>speed <select id=\"speed\">");
    for (v, text) in
        [("0.25", "¼×"), ("0.5", "½×"), ("1", "1× (real time)"), ("2", "2×"), ("5", "5×"), ("10", "10×"), ("30", "30×")]
    {
        let sel = if v == "2" { " selected" } else { "" };
        let _ = write!(h, "<option value=\"{v}\"{sel}>{text}</option>");
    }
    h.push_str("</select></label>\n");
    if trajectories.len() > 1 {
        h.push_str("<label>readings of <select id=\"which\">");
        for t in trajectories {
            let _ = write!(h, "<option>{}</option>", escape(&t.label));
        }
        h.push_str("</select></label>\n");
    }
    h.push_str(
        "</div>\n<input id=\"slider\" type=\"range\" min=\"0\" max=\"0\" value=\"0\" step=\"1\" aria-label=\"step\">\n",
    );
    h.push_str("<div id=\"readout\"></div>\n");
    push_sensor_bars(&mut h);
    h.push_str(
        "<p class=\"help\">IR proximity, raw 0–1023 (high = close); the rays on the robot show the same readings. ",
    );
    h.push_str("Keys: space play/pause, ←/→ one step, Home/End.</p>\n</div>\n</div>\n");
    let _ = writeln!(
        h,
        "<script type=\"application/json\" id=\"replay-data\">{}</script>",
        data_json(&l.frame, trajectories)
    );
    let _ = writeln!(h, "<script>{SCRIPT}</script>\n</body>\n</html>");
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_strings_cannot_close_the_script() {
        assert_eq!(script_json("a</script>\"\\\n&"), "\"a\\u003c/script\\u003e\\\"\\\\\\n\\u0026\"");
    }
}
