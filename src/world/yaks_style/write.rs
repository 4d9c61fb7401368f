//! Yaks-style world writer: the inverse of the parser (`parse(write(w)) == w` for every
//! valid world), with optional fields left out when they hold their default.

use std::fmt::Write as _;

use crate::experiment::{ChampionScore, FlockGain};

use crate::world::{
    ALL_AROUND_BEAM_DEG, DEFAULT_LAMP_RANGE_MM, DEFAULT_LIGHT_INTENSITY, DEFAULT_WALL_THICKNESS_MM, Halt, Origin, World,
};

/// Write `world` in the Yaks-style format. KSim object lists are not part of the format:
/// a converted KSim world keeps its obstacles (the bitmap's boxes) and lights.
pub fn write(world: &World) -> String {
    let mut out = String::new();
    out.push_str("# Yaks-style world (see worlds/README.md), written by yaks-rs\n");
    if let Origin::Ksim { objects } = &world.origin {
        let _ = writeln!(
            out,
            "# converted from a Khepera Simulator 2.0 world ({} objects); obstacles are its bitmap as boxes",
            objects.len()
        );
    }
    if let Some(name) = &world.name {
        let _ = writeln!(out, "name {}", quote(name));
    }
    let _ = writeln!(out, "arena {} {}", num(world.arena.width_mm), num(world.arena.height_mm));
    if let Some(e) = world.experiment {
        let _ = writeln!(out, "experiment {}", e.name());
    }
    if world.champion_score != ChampionScore::default() {
        let _ = writeln!(out, "champion-score {}", world.champion_score.name());
    }
    if let Some(t) = world.champion_trials {
        let _ = writeln!(out, "champion-trials {t}");
    }
    if world.halt != Halt::default() {
        let _ = writeln!(out, "halt {}", world.halt.name());
    }
    if world.flock_gain != FlockGain::default() {
        let _ = writeln!(out, "flock-gain {}", world.flock_gain.name());
    }
    if let Some(w) = world.centre_window_steps {
        let _ = writeln!(out, "centre-window {w}");
    }
    if let Some(r) = world.scatter_mm {
        let _ = writeln!(out, "scatter {}", num(r));
    }
    for w in &world.walls {
        let _ = write!(out, "wall {} {} {} {}", num(w.a.x_mm), num(w.a.y_mm), num(w.b.x_mm), num(w.b.y_mm));
        optional(&mut out, "thickness", w.thickness_mm, DEFAULT_WALL_THICKNESS_MM);
    }
    for b in &world.boxes {
        let _ =
            write!(out, "box {} {} {} {}", num(b.center.x_mm), num(b.center.y_mm), num(b.width_mm), num(b.height_mm));
        optional(&mut out, "angle", b.angle_deg, 0.0);
    }
    for c in &world.cylinders {
        let _ = writeln!(out, "cylinder {} {} {}", num(c.center.x_mm), num(c.center.y_mm), num(c.radius_mm));
    }
    for l in &world.lights {
        let _ = write!(out, "light {} {}", num(l.position.x_mm), num(l.position.y_mm));
        optional(&mut out, "intensity", l.intensity, DEFAULT_LIGHT_INTENSITY);
    }
    if let Some(lamp) = &world.robot_lamp {
        let _ = write!(out, "robot-lamp {}", num(lamp.intensity));
        optional_field(&mut out, "range", lamp.range_mm, DEFAULT_LAMP_RANGE_MM);
        optional(&mut out, "beam", lamp.beam_deg, ALL_AROUND_BEAM_DEG);
    }
    for s in &world.starts {
        let _ = writeln!(out, "start {} {} {}", num(s.position.x_mm), num(s.position.y_mm), num(s.heading_deg));
    }
    for z in &world.zones {
        let _ = writeln!(out, "zone {} {} {}", num(z.center.x_mm), num(z.center.y_mm), num(z.radius_mm));
    }
    out
}

/// ` key value` unless `value` is the default, then the end of the line.
fn optional(out: &mut String, key: &str, value: f64, default: f64) {
    optional_field(out, key, value, default);
    out.push('\n');
}

/// ` key value` unless `value` is the default; the line goes on.
fn optional_field(out: &mut String, key: &str, value: f64, default: f64) {
    if value != default {
        let _ = write!(out, " {key} {}", num(value));
    }
}

/// The shortest text that reads back as exactly `v`; plain decimals for ordinary sizes,
/// an exponent for very large or very small magnitudes.
fn num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) { format!("{v:e}") } else { format!("{v}") }
}

fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\r' => q.push_str("\\r"),
            '\t' => q.push_str("\\t"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_are_short_and_exact() {
        assert_eq!(num(100.0), "100");
        assert_eq!(num(-0.25), "-0.25");
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(1.5e-7), "1.5e-7");
        for v in [0.1, 1.0 / 3.0, 123456.789, f64::MIN_POSITIVE, f64::MAX] {
            assert_eq!(num(v).parse::<f64>().ok(), Some(v));
        }
    }
}
