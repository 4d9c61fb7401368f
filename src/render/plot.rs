//! Fitness curves from one or more `log.csv`: best and mean fitness per generation.
//!
//! One log: its best and mean, with the population's spread (mean ± std, kept within
//! min..best) as a light band. Several logs (runs of one experiment with different seeds):
//! the mean over runs of the best and of the mean, each with a band from the lowest to the
//! highest run, so one lucky seed cannot pass for the method. A generation is averaged over
//! the runs that reached it, so runs of different lengths can be drawn together.
//!
//! Hand-written SVG rather than plotters: two lines, two bands, axes and a legend are a page
//! of code, and this keeps the text in the SVG for the viewer to lay out (no font files).

use crate::math;
use std::collections::BTreeMap;

use super::csv::FitnessLog;
use super::svg::{Svg, attrs, num, path_data, points};

const BEST: &str = "#1f5fbf";
const MEAN: &str = "#e07b00";

/// How the fitness plot is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// A title above the plot.
    pub title: Option<String>,
    /// Width of the whole picture, px.
    pub width_px: f64,
    /// Height of the whole picture, px.
    pub height_px: f64,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self { title: None, width_px: 780.0, height_px: 440.0 }
    }
}

/// Why there is nothing to plot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// No log was given, or none has a generation yet.
    #[error("nothing to plot: the log{} {} no generation yet", if *.0 == 1 { "" } else { "s" }, if *.0 == 1 { "has" } else { "have" })]
    NoData(usize),
}

/// One drawn curve: a line per generation and a band around it.
#[derive(Debug, Clone, PartialEq)]
struct Curve {
    /// (generation, value, band low, band high).
    points: Vec<(f64, f64, f64, f64)>,
}

/// The best and mean curves of `logs`, as described in the module documentation.
fn curves(logs: &[FitnessLog]) -> (Curve, Curve) {
    if let [log] = logs {
        let best = log.rows.iter().map(|r| (f64::from(r.generation), r.best, r.best, r.best)).collect();
        let mean = log
            .rows
            .iter()
            .map(|r| {
                let lo = (r.mean - r.std).max(r.min.min(r.mean));
                let hi = (r.mean + r.std).min(r.best.max(r.mean));
                (f64::from(r.generation), r.mean, lo, hi)
            })
            .collect();
        return (Curve { points: best }, Curve { points: mean });
    }
    let mut by_gen: BTreeMap<u32, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for log in logs {
        for r in &log.rows {
            let e = by_gen.entry(r.generation).or_default();
            e.0.push(r.best);
            e.1.push(r.mean);
        }
    }
    let summarise = |g: u32, v: &[f64]| {
        let avg = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (f64::from(g), avg, lo, hi)
    };
    let best = by_gen.iter().map(|(&g, (b, _))| summarise(g, b)).collect();
    let mean = by_gen.iter().map(|(&g, (_, m))| summarise(g, m)).collect();
    (Curve { points: best }, Curve { points: mean })
}

/// A tick step of 1, 2 or 5 times a power of ten giving about `n` intervals over `span`.
fn tick_step(span: f64, n: f64) -> f64 {
    let raw = (span / n).max(f64::MIN_POSITIVE);
    let p = math::powf(10f64, math::log10(raw).floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&v| v >= raw).unwrap_or(10.0 * p)
}

/// Tick values from `lo` to `hi` (both multiples of `step`).
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round().clamp(0.0, 1000.0) as usize;
    (0..=n).map(|i| lo + i as f64 * step).collect()
}

/// A tick label with as many decimals as the step needs.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-math::log10(step).floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { format!("{:.decimals$}", 0.0) } else { s }
}

/// The fitness curves of `logs` as a standalone SVG document.
pub fn fitness_svg(logs: &[FitnessLog], opts: &PlotOptions) -> Result<String, PlotError> {
    if logs.iter().all(|l| l.rows.is_empty()) {
        return Err(PlotError::NoData(logs.len()));
    }
    let used: Vec<FitnessLog> = logs.iter().filter(|l| !l.rows.is_empty()).cloned().collect();
    let runs = used.len();
    let (best, mean) = curves(&used);

    let (w, h) = (opts.width_px.max(400.0), opts.height_px.max(250.0));
    let top = if opts.title.is_some() { 46.0 } else { 20.0 };
    let (left, right, bottom) = (72.0, w - 210.0, h - 52.0);

    let all = best.points.iter().chain(&mean.points);
    let (mut lo, mut hi) = (0.0f64, f64::NEG_INFINITY);
    let (mut g0, mut g1) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(g, v, a, b) in all {
        lo = lo.min(v).min(a);
        hi = hi.max(v).max(b);
        g0 = g0.min(g);
        g1 = g1.max(g);
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let ystep = tick_step(hi - lo, 5.0);
    let (ylo, yhi) = ((lo / ystep).floor() * ystep, (hi / ystep).ceil() * ystep);
    if g1 <= g0 {
        g0 -= 1.0;
        g1 += 1.0;
    }
    let xstep = tick_step(g1 - g0, 8.0).max(1.0).round();
    let sx = |g: f64| left + (g - g0) / (g1 - g0) * (right - left);
    let sy = |v: f64| bottom - (v - ylo) / (yhi - ylo) * (bottom - top);

    let mut svg = Svg::new(w, h, true);
    svg.leaf("rect", &attrs!["width" => w, "height" => h, "fill" => "#ffffff"]);
    if let Some(t) = &opts.title {
        svg.text(
            "text",
            &attrs!["class" => "title", "x" => (left + right) / 2.0, "y" => 26.0, "text-anchor" => "middle",
                "font-size" => 16.0, "font-weight" => "bold", "fill" => "#222222"],
            t,
        );
    }

    // Grid and ticks.
    svg.open("g", &attrs!["id" => "axes", "font-size" => 12.0, "fill" => "#333333"]);
    for v in ticks(ylo, yhi, ystep) {
        let y = sy(v);
        svg.leaf("line", &attrs!["x1" => left, "y1" => y, "x2" => right, "y2" => y, "stroke" => "#e6e6e6"]);
        svg.text("text", &attrs!["x" => left - 8.0, "y" => y + 4.0, "text-anchor" => "end"], &tick_label(v, ystep));
    }
    let first_tick = (g0 / xstep).ceil() * xstep;
    for g in ticks(first_tick, (g1 / xstep).floor() * xstep, xstep) {
        let x = sx(g);
        svg.leaf("line", &attrs!["x1" => x, "y1" => bottom, "x2" => x, "y2" => bottom + 5.0, "stroke" => "#333333"]);
        svg.text("text", &attrs!["x" => x, "y" => bottom + 19.0, "text-anchor" => "middle"], &tick_label(g, 1.0));
    }
    svg.leaf(
        "path",
        &attrs!["d" => format!("M{} {} V{} H{}", num(left), num(top), num(bottom), num(right)), "fill" => "none",
            "stroke" => "#333333", "stroke-width" => 1.2],
    );
    svg.text(
        "text",
        &attrs!["class" => "axis-label", "x" => (left + right) / 2.0, "y" => h - 12.0, "text-anchor" => "middle", "font-size" => 13.0],
        "generation",
    );
    let (lx, ly) = (18.0, (top + bottom) / 2.0);
    svg.text(
        "text",
        &attrs!["class" => "axis-label", "x" => lx, "y" => ly, "text-anchor" => "middle", "font-size" => 13.0,
            "transform" => format!("rotate(-90 {} {})", num(lx), num(ly))],
        "fitness",
    );
    svg.close();

    let band = |svg: &mut Svg, c: &Curve, class: &str, colour: &str| {
        let mut ps: Vec<(f64, f64)> = c.points.iter().map(|&(g, _, _, b)| (sx(g), sy(b))).collect();
        ps.extend(c.points.iter().rev().map(|&(g, _, a, _)| (sx(g), sy(a))));
        svg.leaf("polygon", &attrs!["class" => class, "points" => points(&ps), "fill" => colour, "fill-opacity" => "0.18", "stroke" => "none"]);
    };
    let line = |svg: &mut Svg, c: &Curve, class: &str, colour: &str, width: f64| {
        let d = path_data(c.points.iter().map(|&(g, v, _, _)| (sx(g), sy(v))));
        svg.leaf(
            "path",
            &attrs!["class" => class, "d" => d, "fill" => "none", "stroke" => colour, "stroke-width" => width,
            "stroke-linejoin" => "round"],
        );
        if let [(g, v, _, _)] = c.points[..] {
            svg.leaf("circle", &attrs!["cx" => sx(g), "cy" => sy(v), "r" => 3.0, "fill" => colour]);
        }
    };
    svg.open("g", &attrs!["id" => "curves"]);
    if runs > 1 {
        band(&mut svg, &best, "band-best", BEST);
    }
    band(&mut svg, &mean, "band-mean", MEAN);
    line(&mut svg, &mean, "series-mean", MEAN, 2.0);
    line(&mut svg, &best, "series-best", BEST, 2.4);
    svg.close();

    // Legend, to the right of the plot.
    let entries: Vec<(&str, &str, &str)> = if runs == 1 {
        vec![("line", BEST, "best"), ("line", MEAN, "mean"), ("band", MEAN, "mean ± std")]
    } else {
        vec![
            ("line", BEST, "best (mean of runs)"),
            ("band", BEST, "best (range of runs)"),
            ("line", MEAN, "mean (mean of runs)"),
            ("band", MEAN, "mean (range of runs)"),
        ]
    };
    let lx = right + 18.0;
    svg.open("g", &attrs!["id" => "legend", "font-size" => 12.0, "fill" => "#222222"]);
    for (i, (kind, colour, text)) in entries.iter().enumerate() {
        let y = top + 10.0 + 22.0 * i as f64;
        svg.open("g", &attrs!["class" => "legend-item"]);
        if *kind == "line" {
            svg.leaf("line", &attrs!["x1" => lx, "y1" => y, "x2" => lx + 26.0, "y2" => y, "stroke" => *colour, "stroke-width" => 2.4]);
        } else {
            svg.leaf("rect", &attrs!["x" => lx, "y" => y - 6.0, "width" => 26.0, "height" => 12.0, "fill" => *colour, "fill-opacity" => "0.18"]);
        }
        svg.text("text", &attrs!["x" => lx + 34.0, "y" => y + 4.0], text);
        svg.close();
    }
    let y = top + 10.0 + 22.0 * entries.len() as f64 + 10.0;
    let about = if runs == 1 { format!("1 run: {}", used[0].label) } else { format!("{runs} runs:") };
    svg.text("text", &attrs!["x" => lx, "y" => y, "fill" => "#555555"], &about);
    if runs > 1 {
        for (i, l) in used.iter().enumerate().take(12) {
            svg.text("text", &attrs!["x" => lx + 8.0, "y" => y + 16.0 * (i + 1) as f64, "fill" => "#555555"], &l.label);
        }
        if runs > 12 {
            svg.text(
                "text",
                &attrs!["x" => lx + 8.0, "y" => y + 16.0 * 13.0, "fill" => "#555555"],
                &format!("and {} more", runs - 12),
            );
        }
    }
    svg.close();
    Ok(svg.finish())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::csv::LogRow;

    fn log(label: &str, bests: &[f64]) -> FitnessLog {
        let rows = bests
            .iter()
            .enumerate()
            .map(|(i, &b)| LogRow { generation: i as u32 + 1, best: b, mean: b / 2.0, std: 0.1, min: 0.0 })
            .collect();
        FitnessLog { label: label.into(), rows }
    }

    #[test]
    fn ticks_are_round() {
        assert_eq!(tick_step(1.0, 5.0), 0.2);
        assert_eq!(tick_step(150.0, 8.0), 20.0);
        assert_eq!(tick_label(0.6000000001, 0.2), "0.6");
        assert_eq!(tick_label(-0.0, 0.2), "0.0");
    }

    #[test]
    fn several_runs_average_over_the_runs_that_reached_a_generation() {
        let (best, _) = curves(&[log("a", &[0.2, 0.4]), log("b", &[0.4])]);
        assert_eq!(best.points[0], (1.0, 0.30000000000000004, 0.2, 0.4));
        assert_eq!(best.points[1], (2.0, 0.4, 0.4, 0.4));
    }

    #[test]
    fn empty_logs_are_an_error() {
        assert_eq!(fitness_svg(&[log("a", &[])], &PlotOptions::default()), Err(PlotError::NoData(1)));
    }
}
