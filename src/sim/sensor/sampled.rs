//! The sampled IR model: readings looked up in tables recorded on a real Khepera (the
//! Evorobot `.sample` files of Miglino, Lund & Nolfi's "sampling" approach).
//!
//! A table holds, for each of `distances` gaps and `angles` orientations, the 8 sensor
//! activations (0..1) of a real robot facing an obstacle (the files and their loader:
//! `xdiscrim/khepera-*.sample` and `lib/robot-env.cpp` of Stefano Nolfi's evorobotpy2).
//! Lookup, as Evorobot's `updateInfraredSensor` does it but with its wall convention for
//! every obstacle: for every obstacle near the robot, the obstacle's point nearest to the
//! robot's centre gives
//!
//! * the gap: centre distance − body radius; row `k = round((gap − first) / step)`,
//!   clamped to the table (the wall convention, row k ↔ gap 5 + 2k mm, for posts too);
//!   gaps beyond the last row + half a step contribute nothing;
//! * the bearing: clockwise from the heading, orientation `i = round(bearing / (360° /
//!   angles))`, with `angles` wrapping to 0 (index i = the object at 2·i° clockwise for
//!   the Evorobot files: their data put the right-hand sensors 4–5 at i = 45).
//!
//! Walls, boxes and the arena's outer walls use the wall table, posts the cylinder table.
//! The rows of all obstacles are summed, each sensor clipped to 1, and raw = round(v · 1023).
//! Noise (off by default) as in [`IrNoise`].

use std::fmt;
use std::path::Path;

use parry2d::math::Vector;
use rand::Rng;

use super::{IrNoise, SensorModel, SensorUnits};
use crate::math;
use crate::robot::{IR_COUNT, IR_RAW_MAX, ProximityRaw};
use crate::sim::scene::{Obstacle, ObstacleKind};
use crate::sim::{Body, Pose, Scene, SimRng};

/// A `.sample` file could not be read or is not a valid table.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// The file could not be read.
    #[error("{file}: cannot read the sample table: {source}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a valid table.
    #[error("{file}:{line}: expected {expected}, found {found}")]
    Syntax {
        /// The file (or the name given to [`SampleTable::parse`]).
        file: String,
        /// 1-based line number (one past the last line at the end of the file).
        line: usize,
        /// What the table needs here.
        expected: String,
        /// What is there.
        found: String,
    },
}

/// One real-robot table: 8 activations (0..=1) per (gap row, orientation).
#[derive(Clone, PartialEq)]
pub struct SampleTable {
    angles: usize,
    distances: usize,
    first_mm: f32,
    step_mm: f32,
    /// `values[(row * angles + orientation) * IR_COUNT + sensor]`.
    values: Vec<f32>,
}

impl fmt::Debug for SampleTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SampleTable")
            .field("angles", &self.angles)
            .field("distances", &self.distances)
            .field("first_mm", &self.first_mm)
            .field("step_mm", &self.step_mm)
            .finish_non_exhaustive()
    }
}

/// Lines of a text with their 1-based numbers, blank lines skipped, split on whitespace (the
/// Evorobot files end lines with CR LF and a trailing space).
struct Lines<'a> {
    file: &'a str,
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    last: usize,
}

impl<'a> Lines<'a> {
    fn new(file: &'a str, text: &'a str) -> Self {
        Self { file, lines: text.lines().enumerate().peekable(), last: 0 }
    }

    /// The next non-blank line: its number and tokens; `None` at the end.
    fn next(&mut self) -> Option<(usize, Vec<&'a str>)> {
        for (i, line) in self.lines.by_ref() {
            self.last = i + 1;
            let tokens: Vec<&str> = line.split_whitespace().collect();
            if !tokens.is_empty() {
                return Some((i + 1, tokens));
            }
        }
        None
    }

    fn error(&self, line: usize, expected: impl Into<String>, found: impl Into<String>) -> SampleError {
        SampleError::Syntax { file: self.file.to_string(), line, expected: expected.into(), found: found.into() }
    }

    /// The next line, or an error saying `expected` was due at the end of the file.
    fn require(&mut self, expected: &str) -> Result<(usize, Vec<&'a str>), SampleError> {
        match self.next() {
            Some(l) => Ok(l),
            None => Err(self.error(self.last + 1, expected, "the end of the file")),
        }
    }
}

/// A line's tokens for a message, shortened.
fn shown(tokens: &[&str]) -> String {
    let s = tokens.join(" ");
    if s.chars().count() > 60 { format!("`{}…`", s.chars().take(60).collect::<String>()) } else { format!("`{s}`") }
}

impl SampleTable {
    /// Parse the text of a `.sample` file; `file` names it in errors.
    ///
    /// Format: a header `sensors angles distances first_mm step_mm` (sensors must be 8),
    /// then for each row `k` a line `TURN k` followed by `angles` lines of 8 activations in
    /// 0..=1, then `END`. Blank lines and trailing spaces are ignored; anything else is an
    /// error naming the line.
    pub fn parse(file: &str, text: &str) -> Result<Self, SampleError> {
        let mut lines = Lines::new(file, text);
        let (line, header) = lines.require("the header `sensors angles distances first step`")?;
        if header.len() != 5 {
            return Err(lines.error(
                line,
                "a header of 5 numbers `sensors angles distances first step`",
                format!("{} fields: {}", header.len(), shown(&header)),
            ));
        }
        let count = |i: usize, what: &str| -> Result<usize, SampleError> {
            match header[i].parse::<usize>() {
                Ok(n) if n > 0 && n <= 100_000 => Ok(n),
                _ => Err(lines.error(
                    line,
                    format!("the {what} (a whole number, 1..=100000)"),
                    format!("`{}`", header[i]),
                )),
            }
        };
        let sensors = count(0, "number of sensors")?;
        let angles = count(1, "number of orientations")?;
        let distances = count(2, "number of distances")?;
        if sensors != IR_COUNT {
            return Err(lines.error(line, format!("{IR_COUNT} sensors (the Khepera's)"), format!("{sensors}")));
        }
        let length = |i: usize, what: &str, positive: bool| -> Result<f32, SampleError> {
            match header[i].parse::<f32>() {
                Ok(v) if v.is_finite() && (v > 0.0 || (!positive && v >= 0.0)) => Ok(v),
                _ => Err(lines.error(
                    line,
                    format!("the {what}, mm (a {} number)", if positive { "positive" } else { "non-negative" }),
                    format!("`{}`", header[i]),
                )),
            }
        };
        let first_mm = length(3, "first distance", false)?;
        let step_mm = length(4, "distance step", true)?;
        if angles.saturating_mul(distances) > 1_000_000 {
            return Err(lines.error(
                line,
                "at most 1000000 orientations × distances",
                format!("{angles} × {distances}"),
            ));
        }

        // Capacity bounded by the text, so a lying header cannot reserve much.
        let mut values = Vec::with_capacity((angles * distances * IR_COUNT).min(text.len() / 2));
        for k in 0..distances {
            let turn = format!("`TURN {k}`");
            let (line, tokens) = lines.require(&turn)?;
            if tokens.len() != 2 || tokens[0] != "TURN" || tokens[1].parse::<usize>() != Ok(k) {
                return Err(lines.error(line, turn, shown(&tokens)));
            }
            for i in 0..angles {
                let what = format!("{IR_COUNT} activations (orientation {i} of `TURN {k}`)");
                let (line, tokens) = lines.require(&what)?;
                if tokens.len() != IR_COUNT {
                    let found = format!(
                        "{} field{}: {}",
                        tokens.len(),
                        if tokens.len() == 1 { "" } else { "s" },
                        shown(&tokens)
                    );
                    return Err(lines.error(line, what, found));
                }
                for (s, t) in tokens.iter().enumerate() {
                    match t.parse::<f32>() {
                        Ok(v) if (0.0..=1.0).contains(&v) => values.push(v),
                        _ => {
                            return Err(lines.error(
                                line,
                                format!("an activation between 0 and 1 (sensor {s}, orientation {i} of `TURN {k}`)"),
                                format!("`{t}`"),
                            ));
                        }
                    }
                }
            }
        }
        let (line, tokens) = lines.require("`END`")?;
        if tokens != ["END"] {
            return Err(lines.error(line, "`END`", shown(&tokens)));
        }
        if let Some((line, tokens)) = lines.next() {
            return Err(lines.error(line, "the end of the file after `END`", shown(&tokens)));
        }
        Ok(Self { angles, distances, first_mm, step_mm, values })
    }

    /// Read and parse a `.sample` file.
    pub fn load(path: &Path) -> Result<Self, SampleError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| SampleError::Io { file: file.clone(), source })?;
        Self::parse(&file, &String::from_utf8_lossy(&bytes))
    }

    /// Number of orientations (360° / angles apart).
    pub fn angles(&self) -> usize {
        self.angles
    }

    /// Number of distance rows.
    pub fn distances(&self) -> usize {
        self.distances
    }

    /// Gap of row 0, mm.
    pub fn first_mm(&self) -> f32 {
        self.first_mm
    }

    /// Gap between rows, mm.
    pub fn step_mm(&self) -> f32 {
        self.step_mm
    }

    /// The 8 activations (0..=1, Khepera order) at `row` and `orientation`; `None` outside
    /// the table.
    pub fn activations(&self, row: usize, orientation: usize) -> Option<&[f32]> {
        if row >= self.distances || orientation >= self.angles {
            return None;
        }
        let at = (row * self.angles + orientation) * IR_COUNT;
        self.values.get(at..at + IR_COUNT)
    }

    /// Largest gap that still reads a row, mm: the last row + half a step.
    pub fn reach_mm(&self) -> f32 {
        self.first_mm + self.step_mm * (self.distances as f32 - 0.5)
    }

    /// The row of a gap (mm, body edge to obstacle), or `None` beyond the table.
    #[inline]
    pub fn row(&self, gap_mm: f32) -> Option<usize> {
        // NaN gaps read nothing too.
        if gap_mm.is_nan() || gap_mm > self.reach_mm() {
            return None;
        }
        let k = ((gap_mm - self.first_mm) / self.step_mm).round();
        Some((k.max(0.0) as usize).min(self.distances - 1))
    }

    /// The orientation index of a bearing, radians clockwise from the heading (any value).
    #[inline]
    pub fn orientation(&self, clockwise_rad: f32) -> usize {
        let turns = (clockwise_rad / std::f32::consts::TAU).rem_euclid(1.0);
        let i = (turns * self.angles as f32).round() as usize;
        if i >= self.angles { 0 } else { i }
    }
}

/// The sampled model: real-robot tables for walls and for posts.
#[derive(Debug, Clone)]
pub struct SampledIr {
    wall: SampleTable,
    cylinder: SampleTable,
    /// Noise on the raw reading, [`IrNoise::NONE`] by default (the tables already carry the
    /// real robot's noise, frozen).
    pub noise: IrNoise,
}

impl SampledIr {
    /// The model from the two tables, without noise.
    pub fn new(wall: SampleTable, cylinder: SampleTable) -> Self {
        Self { wall, cylinder, noise: IrNoise::NONE }
    }

    /// Load the wall table (e.g. Evorobot's `khepera-wall.sample`) and the cylinder table
    /// (`khepera-cylinder.sample`; not `khepera-light.sample`, which holds the same data
    /// under another header).
    pub fn load(wall_path: impl AsRef<Path>, cylinder_path: impl AsRef<Path>) -> Result<Self, SampleError> {
        Ok(Self::new(SampleTable::load(wall_path.as_ref())?, SampleTable::load(cylinder_path.as_ref())?))
    }

    /// Parse the two tables from text (errors name them `wall` and `cylinder`).
    pub fn parse(wall_text: &str, cylinder_text: &str) -> Result<Self, SampleError> {
        Ok(Self::new(SampleTable::parse("wall", wall_text)?, SampleTable::parse("cylinder", cylinder_text)?))
    }

    /// This model with `noise` instead.
    pub fn with_noise(self, noise: IrNoise) -> Self {
        Self { noise, ..self }
    }

    /// The wall table.
    pub fn wall(&self) -> &SampleTable {
        &self.wall
    }

    /// The cylinder table.
    pub fn cylinder(&self) -> &SampleTable {
        &self.cylinder
    }
}

impl SensorModel for SampledIr {
    fn proximity(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        self.proximity_among(scene, &[], body, pose, &SensorUnits::IDEAL, rng, out);
    }

    /// Other robots read as posts, through the cylinder table.
    fn proximity_among(
        &self,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
        pose: &Pose,
        units: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let heading = pose.heading_rad as f32;
        let radius = body.radius_mm();
        let mut sum = [0.0f32; IR_COUNT];
        let world = scene.near(centre).iter().map(|&i| &scene.obstacles()[i as usize]);
        for obstacle in world.chain(others) {
            let table = match obstacle.kind {
                ObstacleKind::OuterWall | ObstacleKind::Flat => &self.wall,
                ObstacleKind::Round => &self.cylinder,
            };
            let to = obstacle.nearest_point(centre) - centre;
            let Some(row) = table.row(to.length() - radius) else { continue };
            let orientation = table.orientation(heading - math::atan2_f32(to.y, to.x));
            if let Some(a) = table.activations(row, orientation) {
                for (s, v) in sum.iter_mut().zip(a) {
                    *s += v;
                }
            }
        }
        let noisy = !self.noise.is_none();
        for (i, (o, s)) in out.iter_mut().zip(sum).enumerate() {
            let mut v = units.apply(i, s.min(1.0) * f32::from(IR_RAW_MAX));
            if noisy {
                v = units.noise_of(i, &self.noise).apply(v, rng.next_u64());
            }
            *o = super::geometric::to_raw(v);
        }
    }

    fn range_mm(&self) -> f32 {
        self.wall.reach_mm().max(self.cylinder.reach_mm())
    }
}
