//! `calibrate --svg`: each sensor's readings against its distance to the wall, with the
//! fitted model, one panel a sensor, in Khepera order.

use super::svg::{Svg, attrs, num, path_data};
use crate::calibrate::Calibration;
use crate::robot::{IR_COUNT, IR_RAW_MAX};

const READING: &str = "#1f5fbf";
const MODEL: &str = "#e07b00";

/// Panel width and height, px.
const PANEL: (f64, f64) = (300.0, 220.0);

/// The sensors' names, Khepera order.
const NAMES: [&str; IR_COUNT] =
    ["left 90°", "left 45°", "front left", "front right", "right 45°", "right 90°", "back right", "back left"];

/// The picture as a standalone SVG document, under `title`.
pub fn calibration_svg(fit: &Calibration, title: &str) -> String {
    let cols = 4;
    let (pw, ph) = PANEL;
    let (w, h) = (pw * cols as f64 + 20.0, ph * 2.0 + 90.0);
    let mut svg = Svg::new(w, h, true);
    svg.leaf("rect", &attrs!["width" => w, "height" => h, "fill" => "#ffffff"]);
    svg.text(
        "text",
        &attrs!["class" => "title", "x" => w / 2.0, "y" => 24.0, "text-anchor" => "middle", "font-size" => 15.0,
            "font-weight" => "bold", "fill" => "#222222"],
        title,
    );
    let x_max = fit.plots.iter().flat_map(|p| p.model.last().map(|m| m.0)).fold(150.0_f64, f64::max);
    for (s, (name, (f, plot))) in NAMES.iter().zip(fit.sensors.iter().zip(&fit.plots)).enumerate() {
        let (col, row) = (s % cols, s / cols);
        let (x0, y0) = (10.0 + pw * col as f64, 40.0 + ph * row as f64);
        let (left, right, top, bottom) = (x0 + 48.0, x0 + pw - 10.0, y0 + 26.0, y0 + ph - 34.0);
        let sx = |d: f64| left + d.clamp(0.0, x_max) / x_max * (right - left);
        let sy = |v: f64| bottom - v.clamp(0.0, f64::from(IR_RAW_MAX)) / f64::from(IR_RAW_MAX) * (bottom - top);
        svg.open(
            "g",
            &attrs!["class" => "sensor", "id" => format!("sensor-{s}"), "font-size" => 11.0, "fill" => "#333333"],
        );
        svg.title(&format!(
            "sensor {s}: gain {:.3}, offset {:.1} raw, RMS error {:.1} raw",
            f.gain, f.offset_raw, f.rms_raw
        ));
        svg.text(
            "text",
            &attrs!["x" => (left + right) / 2.0, "y" => y0 + 14.0, "text-anchor" => "middle", "font-weight" => "bold"],
            &format!("{s} {}: gain {:.3}, offset {:.1}, rms {:.1}", name, f.gain, f.offset_raw, f.rms_raw),
        );
        for v in [0.0, 256.0, 512.0, 768.0, 1023.0] {
            svg.leaf("line", &attrs!["x1" => left, "y1" => sy(v), "x2" => right, "y2" => sy(v), "stroke" => "#ececec"]);
            svg.text("text", &attrs!["x" => left - 5.0, "y" => sy(v) + 4.0, "text-anchor" => "end"], &num(v));
        }
        let mut d = 0.0;
        while d <= x_max {
            svg.text("text", &attrs!["x" => sx(d), "y" => bottom + 14.0, "text-anchor" => "middle"], &num(d));
            d += 25.0;
        }
        svg.leaf(
            "path",
            &attrs!["d" => format!("M{} {} V{} H{}", num(left), num(top), num(bottom), num(right)), "fill" => "none",
                "stroke" => "#333333"],
        );
        svg.text(
            "text",
            &attrs!["x" => (left + right) / 2.0, "y" => bottom + 28.0, "text-anchor" => "middle"],
            "distance to the wall, mm",
        );
        svg.open("g", &attrs!["class" => "readings", "fill" => READING, "fill-opacity" => "0.5"]);
        for &(dist, raw) in &plot.readings {
            svg.leaf("circle", &attrs!["cx" => sx(dist), "cy" => sy(raw), "r" => 1.8]);
        }
        svg.close();
        let line = path_data(plot.model.iter().map(|&(d, v)| (sx(d), sy(v))));
        svg.leaf(
            "path",
            &attrs!["class" => "model", "d" => line, "fill" => "none", "stroke" => MODEL, "stroke-width" => 2.0],
        );
        svg.close();
    }
    let ly = h - 16.0;
    svg.leaf("circle", &attrs!["cx" => 30.0, "cy" => ly - 4.0, "r" => 3.0, "fill" => READING]);
    svg.text(
        "text",
        &attrs!["x" => 40.0, "y" => ly, "font-size" => 12.0],
        "readings with the sensor within 10° of facing the wall",
    );
    svg.leaf("line", &attrs!["x1" => 400.0, "y1" => ly - 4.0, "x2" => 424.0, "y2" => ly - 4.0, "stroke" => MODEL, "stroke-width" => 2.0]);
    svg.text(
        "text",
        &attrs!["x" => 432.0, "y" => ly, "font-size" => 12.0],
        "fitted model, the sensor facing the wall squarely",
    );
    svg.finish()
}
