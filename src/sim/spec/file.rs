//! The robot file: a [`RobotSpec`] as text, one setting a line.
//!
//! ```text
//! # my Khepera, measured by `yaks-rs calibrate`
//! yaks-robot 1
//! body khepera2
//! max-speed 10
//! ir geometric
//! ir-curve cone-deg 60 sigma-deg 28.49 gain-raw-mm2 420274 threshold-raw 0.39 range-mm 120 offset-mm 8.9
//! ir-noise relative 0.1 additive-min-raw -10 additive-max-raw 12
//! sensor-gain 1 1 1 1 1 1 1 1
//! sensor-offset-raw 80 80 80 80 80 80 80 80
//! sensor-noise 1 1 1 1 1 1 1 1
//! motor-noise 0.05
//! wheel-gain 1 1
//! motor-time-constant-s 0.04
//! ```
//!
//! `#` starts a comment; words are separated by blanks. `body` (`khepera2` or `khepera1`) is
//! required; every other line is optional and defaults to that body's ideal robot
//! ([`RobotSpec::for_model`]), so a file may say only what differs. `ir sampled WALL
//! CYLINDER` names real-robot tables instead of the curve (paths relative to the robot
//! file's folder; a path with blanks or `#` in quotes, `"my tables/wall.sample"`, with `\"`
//! for `"` and `\\` for `\` inside). Sensor values are in Khepera order (0 left 90°, …, 5 right 90°, 6 back
//! right, 7 back left). Each setting may appear once.

use std::fmt::Write as _;
use std::path::Path;

use super::{IrSpec, RobotSpec, SpecError};
use crate::robot::IR_COUNT;
use crate::sim::Model;
use crate::sim::sensor::{IrCurve, IrNoise};

/// The format version this build writes and reads.
pub const VERSION: u32 = 1;

/// Why a robot file cannot be read: where (1-based line and column) and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct RobotFileError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters) of the word at fault.
    pub column: usize,
    /// What is wrong, and what is expected.
    pub message: String,
}

/// Why a robot file cannot be loaded ([`RobotSpec::load`]): it cannot be read, or its text
/// is not a robot. The messages are those every front end reports.
#[derive(Debug, thiserror::Error)]
pub enum RobotLoadError {
    /// The file could not be read.
    #[error("cannot read the robot file {path}: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The text is not a robot: the file, then where and what.
    #[error("{path}:{error}")]
    Invalid {
        /// The path as given.
        path: String,
        /// Where (line and column) and what.
        error: RobotFileError,
    },
}

/// A word of a line and its 1-based column.
#[derive(Debug, Clone, Copy)]
struct Word<'a> {
    text: &'a str,
    column: usize,
}

/// The words of `line` before any `#` outside quotes, with their columns. A word that
/// starts with `"` runs to the next `"` not after a `\` (inside, `\"` is `"` and `\\` is `\`:
/// see [`unquoted`]), so that a table path may hold blanks and `#`.
///
/// # Errors
/// The column of a quoted word without its closing `"`, or with more than a blank after it.
fn words(line: &str) -> Result<Vec<Word<'_>>, usize> {
    let mut out = Vec::new();
    let mut chars = line.char_indices().peekable();
    while let Some(&(start, c)) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
            continue;
        }
        if c == '#' {
            break;
        }
        let column = line[..start].chars().count() + 1;
        let ends = |c: char| c.is_whitespace() || c == '#';
        let mut end = line.len();
        chars.next();
        if c == '"' {
            let mut closed = false;
            while let Some((i, c)) = chars.next() {
                match c {
                    '\\' => drop(chars.next()),
                    '"' => {
                        (end, closed) = (i + 1, true);
                        break;
                    }
                    _ => {}
                }
            }
            if !closed || chars.peek().is_some_and(|&(_, c)| !ends(c)) {
                return Err(column);
            }
        } else {
            while let Some(&(i, c)) = chars.peek() {
                if ends(c) {
                    end = i;
                    break;
                }
                chars.next();
            }
        }
        out.push(Word { text: &line[start..end], column });
    }
    Ok(out)
}

/// The text a word stands for: a quoted word's without its quotes and escapes, any other as
/// it is.
fn unquoted(word: &str) -> String {
    let Some(inner) = word.strip_prefix('"').and_then(|w| w.strip_suffix('"')) else { return word.into() };
    let mut out = String::new();
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        out.extend(if c == '\\' { chars.next() } else { Some(c) });
    }
    out
}

/// A table path as one word of a robot file: as it is, or quoted (see [`words`]) when it is
/// empty, holds a blank or `#`, or starts with `"`.
fn quoted(path: &Path) -> String {
    let p = path.display().to_string();
    if !p.is_empty() && !p.starts_with('"') && !p.chars().any(|c| c.is_whitespace() || c == '#') {
        return p;
    }
    format!("\"{}\"", p.replace('\\', "\\\\").replace('"', "\\\""))
}

/// One line being read: its number, its words after the key, and the key's column.
struct Line<'a> {
    number: usize,
    key: Word<'a>,
    args: Vec<Word<'a>>,
}

impl Line<'_> {
    fn error(&self, column: usize, message: impl Into<String>) -> RobotFileError {
        RobotFileError { line: self.number, column, message: message.into() }
    }

    /// Exactly `n` words after the key.
    fn exactly(&self, n: usize, what: &str) -> Result<(), RobotFileError> {
        if self.args.len() == n {
            return Ok(());
        }
        let column = self.args.get(n).map_or(self.end(), |w| w.column);
        Err(self.error(column, format!("`{}` takes {what}", self.key.text)))
    }

    /// The column just after the line's last word.
    fn end(&self) -> usize {
        let last = self.args.last().unwrap_or(&self.key);
        last.column + last.text.chars().count()
    }

    fn number<T: std::str::FromStr>(&self, w: Word<'_>, what: &str) -> Result<T, RobotFileError> {
        w.text.parse().map_err(|_| self.error(w.column, format!("expected {what}, found `{}`", w.text)))
    }

    /// `n` numbers, the line's only words.
    fn numbers<T: std::str::FromStr + Copy + Default, const N: usize>(
        &self,
        what: &str,
    ) -> Result<[T; N], RobotFileError> {
        self.exactly(N, &format!("{N} numbers ({what})"))?;
        let mut out = [T::default(); N];
        for (o, w) in out.iter_mut().zip(&self.args) {
            *o = self.number(*w, "a number")?;
        }
        Ok(out)
    }

    /// `name value` pairs, every name of `names` once, in any order.
    fn pairs<const N: usize>(&self, names: [&str; N]) -> Result<[f32; N], RobotFileError> {
        let list = names.join(" V ") + " V";
        if self.args.len() != 2 * N {
            return Err(self.error(self.end(), format!("`{}` takes {list}", self.key.text)));
        }
        let mut out = [None; N];
        for pair in self.args.chunks(2) {
            let (name, value) = (pair[0], pair[1]);
            let i = names.iter().position(|n| *n == name.text).ok_or_else(|| {
                self.error(name.column, format!("unknown name `{}`: `{}` takes {list}", name.text, self.key.text))
            })?;
            if out[i].is_some() {
                return Err(self.error(name.column, format!("`{}` given twice", name.text)));
            }
            out[i] = Some(self.number(value, "a number")?);
        }
        Ok(out.map(|v| v.unwrap_or_default()))
    }
}

impl RobotSpec {
    /// Read and parse the robot file at `path`; relative table paths are taken from its folder.
    ///
    /// # Errors
    /// The file cannot be read, or its text is not a robot ([`RobotSpec::from_text`]).
    pub fn load(path: &Path) -> Result<Self, RobotLoadError> {
        let shown = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|source| RobotLoadError::Read { path: shown.clone(), source })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::from_text(&text, base).map_err(|error| RobotLoadError::Invalid { path: shown, error })
    }

    /// Read a robot file's text; relative table paths are taken from `base` (the file's
    /// folder). A leading byte-order mark is skipped.
    ///
    /// # Errors
    /// The first line at fault, with its column, or a value no robot can have (on the line
    /// that gives it).
    pub fn from_text(text: &str, base: &Path) -> Result<Self, RobotFileError> {
        let text = text.strip_prefix('\u{FEFF}').unwrap_or(text);
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let mut w = words(raw).map_err(|column| RobotFileError {
                line: i + 1,
                column,
                message: "a quoted word must end with `\"` and a blank".into(),
            })?;
            if w.is_empty() {
                continue;
            }
            let key = w.remove(0);
            if let Some(first) = lines.iter().find(|l: &&Line<'_>| l.key.text == key.text) {
                return Err(RobotFileError {
                    line: i + 1,
                    column: key.column,
                    message: format!("`{}` given twice (first on line {})", key.text, first.number),
                });
            }
            lines.push(Line { number: i + 1, key, args: w });
        }
        let find = |k: &str| lines.iter().find(|l| l.key.text == k);
        let body = find("body").ok_or(RobotFileError {
            line: 1,
            column: 1,
            message: "no `body` line: say `body khepera2` or `body khepera1`".into(),
        })?;
        body.exactly(1, "one word, khepera2 or khepera1")?;
        let model = match body.args[0].text {
            "khepera2" => Model::KheperaII,
            "khepera1" => Model::KheperaI,
            other => {
                return Err(body.error(body.args[0].column, format!("unknown body `{other}`: khepera2 or khepera1")));
            }
        };
        let mut spec = RobotSpec::for_model(model);
        let mut curve = IrCurve::for_model(model);
        let mut sampled = false;
        // Which line set what a validation error names.
        let mut blame: Vec<(&str, &Line<'_>)> = Vec::new();
        for line in &lines {
            let k = line.key.text;
            match k {
                "body" => {}
                "yaks-robot" => {
                    line.exactly(1, "the format version")?;
                    let v: u32 = line.number(line.args[0], "the format version")?;
                    if v != VERSION {
                        return Err(line.error(
                            line.args[0].column,
                            format!("format version {v}: this yaks-rs reads version {VERSION}; update yaks-rs"),
                        ));
                    }
                }
                "max-speed" => {
                    let [m] = line.numbers::<i32, 1>("full speed, pulse units")?;
                    spec.max_speed = m;
                }
                "ir" => match line.args.first().map(|w| w.text) {
                    Some("geometric") => line.exactly(1, "`geometric`, or `sampled WALL CYLINDER`")?,
                    Some("sampled") => {
                        line.exactly(3, "`sampled WALL CYLINDER`: the two table files")?;
                        spec.ir = IrSpec::Sampled {
                            wall_table: base.join(unquoted(line.args[1].text)),
                            cylinder_table: base.join(unquoted(line.args[2].text)),
                        };
                        sampled = true;
                    }
                    _ => return Err(line.error(line.end(), "`ir` takes `geometric`, or `sampled WALL CYLINDER`")),
                },
                "ir-curve" => {
                    let [cone, sigma, gain, threshold, range, offset] = line.pairs([
                        "cone-deg",
                        "sigma-deg",
                        "gain-raw-mm2",
                        "threshold-raw",
                        "range-mm",
                        "offset-mm",
                    ])?;
                    curve = IrCurve {
                        cone_half_angle_deg: cone,
                        weight_sigma_deg: sigma,
                        gain_raw_mm2: gain,
                        threshold_raw: threshold,
                        range_mm: range,
                        offset_mm: offset,
                    };
                }
                "ir-noise" => {
                    let [relative, lo, hi] = line.pairs(["relative", "additive-min-raw", "additive-max-raw"])?;
                    spec.ir_noise = IrNoise { relative, additive_min_raw: lo, additive_max_raw: hi };
                }
                "sensor-gain" => spec.sensors.gain = line.numbers::<f32, IR_COUNT>("one gain a sensor")?,
                "sensor-offset-raw" => {
                    spec.sensors.offset_raw = line.numbers::<f32, IR_COUNT>("one offset a sensor, raw")?;
                }
                "sensor-noise" => spec.sensors.noise = line.numbers::<f32, IR_COUNT>("one noise scale a sensor")?,
                "motor-noise" => spec.motor_noise = line.numbers::<f64, 1>("the noise fraction")?[0],
                "wheel-gain" => spec.motors.gain = line.numbers::<f64, 2>("left and right")?,
                "motor-time-constant-s" => {
                    spec.motors.time_constant_s = line.numbers::<f64, 1>("seconds")?[0];
                }
                _ => {
                    return Err(line.error(
                        line.key.column,
                        format!(
                            "unknown setting `{k}`: body, max-speed, ir, ir-curve, ir-noise, sensor-gain, \
                             sensor-offset-raw, sensor-noise, motor-noise, wheel-gain, motor-time-constant-s"
                        ),
                    ));
                }
            }
            blame.push((k, line));
        }
        if !sampled {
            spec.ir = IrSpec::Geometric(curve);
        } else if find("ir-noise").is_none() {
            // The tables carry the real robot's noise already.
            spec.ir_noise = IrNoise::NONE;
        }
        spec.validate().map_err(|e| {
            let key = match e {
                SpecError::MaxSpeed(_) => "max-speed",
                SpecError::MotorNoise(_) => "motor-noise",
                SpecError::SensorGain { .. } => "sensor-gain",
                SpecError::SensorOffset { .. } => "sensor-offset-raw",
                SpecError::SensorNoise { .. } => "sensor-noise",
                SpecError::WheelGain(_) => "wheel-gain",
                SpecError::TimeConstant(_) => "motor-time-constant-s",
                SpecError::IrNoise => "ir-noise",
                SpecError::Curve => "ir-curve",
            };
            let (line, column) =
                blame.iter().find(|(k, _)| *k == key).map_or((1, 1), |(_, l)| (l.number, l.key.column));
            RobotFileError { line, column, message: e.to_string() }
        })?;
        Ok(spec)
    }

    /// The robot file's text: every setting, so the file says exactly this robot; table
    /// paths as they are (relative to the file's folder if relative). `comment` lines come
    /// first, each after `# `.
    pub fn to_text(&self, comment: &[String]) -> String {
        let mut s = String::new();
        for c in comment {
            let _ = writeln!(s, "# {c}");
        }
        let _ = writeln!(s, "yaks-robot {VERSION}");
        let body = match self.model {
            Model::KheperaII => "khepera2",
            Model::KheperaI => "khepera1",
        };
        let _ = writeln!(s, "body {body}");
        let _ = writeln!(s, "max-speed {}", self.max_speed);
        match &self.ir {
            IrSpec::Geometric(c) => {
                let _ = writeln!(s, "ir geometric");
                let _ = writeln!(
                    s,
                    "ir-curve cone-deg {} sigma-deg {} gain-raw-mm2 {} threshold-raw {} range-mm {} offset-mm {}",
                    c.cone_half_angle_deg, c.weight_sigma_deg, c.gain_raw_mm2, c.threshold_raw, c.range_mm, c.offset_mm
                );
            }
            IrSpec::Sampled { wall_table, cylinder_table } => {
                let _ = writeln!(s, "ir sampled {} {}", quoted(wall_table), quoted(cylinder_table));
            }
        }
        let n = &self.ir_noise;
        let _ = writeln!(
            s,
            "ir-noise relative {} additive-min-raw {} additive-max-raw {}",
            n.relative, n.additive_min_raw, n.additive_max_raw
        );
        let join = |v: &[f32]| v.iter().map(f32::to_string).collect::<Vec<_>>().join(" ");
        let _ = writeln!(s, "sensor-gain {}", join(&self.sensors.gain));
        let _ = writeln!(s, "sensor-offset-raw {}", join(&self.sensors.offset_raw));
        let _ = writeln!(s, "sensor-noise {}", join(&self.sensors.noise));
        let _ = writeln!(s, "motor-noise {}", self.motor_noise);
        let _ = writeln!(s, "wheel-gain {} {}", self.motors.gain[0], self.motors.gain[1]);
        let _ = writeln!(s, "motor-time-constant-s {}", self.motors.time_constant_s);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn read(text: &str) -> Result<RobotSpec, RobotFileError> {
        RobotSpec::from_text(text, Path::new("robots"))
    }

    #[test]
    fn a_body_alone_is_its_ideal_robot_and_text_round_trips() {
        assert_eq!(read("body khepera2\n"), Ok(RobotSpec::khepera2()));
        assert_eq!(read("# mine\nbody khepera1 # the small one\n"), Ok(RobotSpec::khepera1()));
        for spec in [RobotSpec::khepera2(), RobotSpec::khepera1()] {
            let text = spec.to_text(&["a comment".into()]);
            assert!(text.starts_with("# a comment\nyaks-robot 1\n"), "{text}");
            assert_eq!(read(&text), Ok(spec));
        }
        let mut odd = RobotSpec::khepera2();
        odd.sensors.offset_raw = [80.0, 81.5, 79.0, 65.25, 95.0, 80.0, 70.0, 90.0];
        odd.sensors.gain = [0.85, 1.15, 1.0, 0.9, 1.1, 1.05, 0.95, 1.0];
        odd.sensors.noise = [1.0, 1.2, 0.8, 1.0, 1.0, 1.5, 1.0, 0.9];
        odd.motors.gain = [0.97, 1.02];
        odd.motors.time_constant_s = 0.04;
        odd.max_speed = 12;
        assert_eq!(read(&odd.to_text(&[])), Ok(odd.clone()));
        let sampled = RobotSpec {
            ir: IrSpec::Sampled { wall_table: "robots/w.sample".into(), cylinder_table: "robots/c.sample".into() },
            ..odd
        };
        let text = sampled.to_text(&[]).replace("robots/", "");
        assert_eq!(read(&text), Ok(sampled));
    }

    #[test]
    fn errors_give_line_and_column() {
        let e = read("body khepera2\nwheel-gain 1 x\n").expect_err("bad");
        assert_eq!((e.line, e.column), (2, 14), "{e}");
        let e = read("body khepera3\n").expect_err("bad");
        assert_eq!((e.line, e.column), (1, 6), "{e}");
        assert!(e.message.contains("khepera2 or khepera1"), "{e}");
        let e = read("max-speed 10\n").expect_err("bad");
        assert!(e.message.contains("no `body`"), "{e}");
        let e = read("body khepera2\n  sensor-gain 1 1 1\n").expect_err("bad");
        assert_eq!((e.line, e.column), (2, 20), "{e}");
        let e = read("body khepera2\nmax-speed 200\n").expect_err("bad");
        assert_eq!((e.line, e.column), (2, 1), "{e}");
        assert!(e.message.contains("1 to 127"), "{e}");
        let e = read("body khepera2\nbody khepera1\n").expect_err("bad");
        assert!(e.message.contains("twice"), "{e}");
        let e = read("body khepera2\nspeed 3\n").expect_err("bad");
        assert!(e.message.contains("unknown setting `speed`"), "{e}");
        let e = read("yaks-robot 2\nbody khepera2\n").expect_err("bad");
        assert!(e.message.contains("update yaks-rs"), "{e}");
        let e = read("body khepera2\nir-curve cone-deg 60\n").expect_err("bad");
        assert_eq!(e.line, 2, "{e}");
        let e = read("body khepera2\nsensor-gain 1 1 1 1 1 1 1 -1\n").expect_err("bad");
        assert!(e.message.contains("sensor 7"), "{e}");
    }

    #[test]
    fn table_paths_with_blanks_quotes_or_hashes_are_quoted_and_read_back() {
        for (wall, cylinder) in [("my tables/w.sample", "c#1.sample"), ("\"odd\\name\"", ""), ("C:\\a b\\w", "plain")] {
            let spec = RobotSpec::khepera1().with_sampled_ir(wall.into(), cylinder.into());
            let text = spec.to_text(&[]);
            assert_eq!(RobotSpec::from_text(&text, Path::new("")), Ok(spec), "{text}");
        }
        let text = "body khepera2\nir sampled \"my tables/w.sample\" c.sample # the tables\n";
        let spec = read(text).expect("reads");
        assert_eq!(
            spec.ir,
            IrSpec::Sampled {
                wall_table: "robots/my tables/w.sample".into(),
                cylinder_table: "robots/c.sample".into()
            }
        );
        let e = read("body khepera2\nir sampled \"w.sample c.sample\n").expect_err("unclosed");
        assert_eq!((e.line, e.column), (2, 12), "{e}");
        let e = read("body khepera2\nir sampled \"w\"x c.sample\n").expect_err("glued");
        assert_eq!((e.line, e.column), (2, 12), "{e}");
    }

    /// The shipped robot files are the ideal robots, written out.
    #[test]
    fn the_shipped_robot_files_are_the_ideal_robots() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
        for (name, spec) in [("khepera2.robot", RobotSpec::khepera2()), ("khepera1.robot", RobotSpec::khepera1())] {
            let path = dir.join(name);
            let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(RobotSpec::from_text(&text, &dir), Ok(spec.clone()), "{name}");
            let body = text.lines().filter(|l| !l.starts_with('#')).collect::<Vec<_>>().join("\n") + "\n";
            assert_eq!(body, spec.to_text(&[]), "{name} is what to_text writes");
        }
    }

    proptest! {
        #[test]
        fn any_text_reads_or_says_where(text in "[ -~\n]{0,200}") {
            match read(&text) {
                Ok(spec) => prop_assert_eq!(spec.validate(), Ok(())),
                Err(e) => prop_assert!(e.line >= 1 && e.column >= 1),
            }
        }

        #[test]
        fn written_specs_read_back(
            gains in proptest::array::uniform8(0.5f32..1.5),
            offsets in proptest::array::uniform8(-100f32..100.0),
            noise in proptest::array::uniform8(0f32..3.0),
            wheels in proptest::array::uniform2(0.9f64..1.1),
            tau in 0.0f64..0.2,
        ) {
            let mut spec = RobotSpec::khepera2();
            spec.sensors.gain = gains;
            spec.sensors.offset_raw = offsets;
            spec.sensors.noise = noise;
            spec.motors.gain = wheels;
            spec.motors.time_constant_s = tau;
            prop_assert_eq!(read(&spec.to_text(&[])), Ok(spec));
        }
    }
}
