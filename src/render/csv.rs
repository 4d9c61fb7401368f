//! Readers for the two CSV files the pictures draw: trajectories (`sim`/`run --trajectory`)
//! and evolution logs (`log.csv`).
//!
//! Both are read by column name, so extra columns and another column order are fine, and
//! every problem is reported as `file:line: what is wrong` (lines 1-based, the header is
//! line 1). Nothing here panics on bad input: a picture of a hand-edited or truncated file
//! either draws or says which line to fix.

use std::path::Path;

use crate::math;
use crate::robot::IR_COUNT;
use crate::sim::episode::{StepRecord, TRAJECTORY_HEADER, ZONE_ENTRIES_COLUMN};
use crate::sim::zones::ZoneEntry;
use crate::world::Point;

/// One row of a trajectory CSV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryStep {
    /// Step number (0 = the start).
    pub step: u64,
    /// Time at the end of the step, s.
    pub time_s: f64,
    /// Robot centre x, mm.
    pub x_mm: f64,
    /// Robot centre y, mm.
    pub y_mm: f64,
    /// Heading, degrees counter-clockwise from +x.
    pub heading_deg: f64,
    /// The eight IR proximity readings, raw 0..=1023.
    pub ir: [u16; IR_COUNT],
    /// Left wheel speed, pulse units.
    pub left: i32,
    /// Right wheel speed, pulse units.
    pub right: i32,
    /// Whether the step ended in contact.
    pub hit: bool,
    /// Zone visits so far.
    pub zone_visits: u32,
}

/// A robot's path: its rows and a label for legends.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Shown in legends (a file stem, or "start 2").
    pub label: String,
    /// The rows, in file order; never empty when read from a file.
    pub steps: Vec<TrajectoryStep>,
    /// The zones the path entered, in order, each with its step: where each zone was then
    /// (a relocated zone moves at once after). Empty for a file without the
    /// [`ZONE_ENTRIES_COLUMN`], whose zones stayed where the world puts them.
    pub zone_entries: Vec<(u64, ZoneEntry)>,
}

impl Trajectory {
    /// A trajectory from an episode's records, as the simulator produced them.
    pub fn from_records(label: impl Into<String>, records: &[StepRecord]) -> Self {
        let steps = records
            .iter()
            .map(|r| TrajectoryStep {
                step: r.step,
                time_s: r.time_s,
                x_mm: r.pose.x_mm,
                y_mm: r.pose.y_mm,
                heading_deg: r.pose.heading_rad.to_degrees(),
                ir: r.proximity,
                left: r.units.0,
                right: r.units.1,
                hit: r.hit,
                zone_visits: r.zone_visits,
            })
            .collect();
        let zone_entries = records.iter().flat_map(|r| r.zones_entered.iter().map(|&e| (r.step, e))).collect();
        Self { label: label.into(), steps, zone_entries }
    }

    /// A trajectory of `steps` that entered no zone (or whose file does not say).
    pub fn new(label: impl Into<String>, steps: Vec<TrajectoryStep>) -> Self {
        Self { label: label.into(), steps, zone_entries: Vec::new() }
    }

    /// Indices of the steps where a contact begins (a hit after a step without one): a robot
    /// pushing against a wall for 50 steps is one contact, drawn as one cross.
    pub fn contact_starts(&self) -> Vec<usize> {
        let mut prev = false;
        let mut out = Vec::new();
        for (i, s) in self.steps.iter().enumerate() {
            if s.hit && !prev {
                out.push(i);
            }
            prev = s.hit;
        }
        out
    }

    /// Distance travelled by the centre, mm: the odometer, which a robot vibrating in place
    /// runs up as fast as one that drives on.
    pub fn distance_mm(&self) -> f64 {
        self.steps.windows(2).map(|w| math::hypot(w[1].x_mm - w[0].x_mm, w[1].y_mm - w[0].y_mm)).sum()
    }

    /// Net displacement of the centre, mm: the straight line from the first row to the last.
    pub fn net_displacement_mm(&self) -> f64 {
        match (self.steps.first(), self.steps.last()) {
            (Some(a), Some(b)) => math::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm),
            _ => 0.0,
        }
    }

    /// Points every `spacing_mm` of the path's length (the first `spacing_mm / 2` in, so a
    /// short path has one), at most `max_marks` of them, with the direction of travel there:
    /// (x mm, y mm, direction rad, counter-clockwise from +x). Where the direction marks of a
    /// picture go.
    pub fn direction_marks(&self, spacing_mm: f64, max_marks: usize) -> Vec<(f64, f64, f64)> {
        let mut marks = Vec::new();
        if !(spacing_mm.is_finite() && spacing_mm > 0.0) {
            return marks;
        }
        let mut next_mm = spacing_mm / 2.0;
        let mut walked_mm = 0.0;
        for w in self.steps.windows(2) {
            let (dx, dy) = (w[1].x_mm - w[0].x_mm, w[1].y_mm - w[0].y_mm);
            let len = math::hypot(dx, dy);
            while len > 0.0 && walked_mm + len >= next_mm && marks.len() < max_marks {
                let t = (next_mm - walked_mm) / len;
                marks.push((w[0].x_mm + t * dx, w[0].y_mm + t * dy, math::atan2(dy, dx)));
                next_mm += spacing_mm;
            }
            walked_mm += len;
        }
        marks
    }
}

/// One row of `log.csv`: one generation's statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Generation, numbered from 1 as in the file.
    pub generation: u32,
    /// Best fitness.
    pub best: f64,
    /// Mean fitness.
    pub mean: f64,
    /// Standard deviation of the fitness.
    pub std: f64,
    /// Lowest fitness.
    pub min: f64,
}

/// An evolution run's log.
#[derive(Debug, Clone, PartialEq)]
pub struct FitnessLog {
    /// Shown in legends (usually the run folder's name).
    pub label: String,
    /// The generations, in file order; may be empty for a run that has only just started.
    pub rows: Vec<LogRow>,
}

/// Why a CSV file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be read at all.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A line is wrong.
    #[error("{file}:{line}: {message}")]
    Bad {
        /// The file, as given.
        file: String,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// What is wrong, and what was expected.
        message: String,
    },
}

fn read_text(path: &Path) -> Result<String, CsvError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CsvError::Io { path: shown.clone(), source })?;
    String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        CsvError::Bad { file: shown, line, message: "the file is not UTF-8 text".into() }
    })
}

/// A label from a path: the file stem, or the folder's name for a `log.csv`.
pub fn label_for(path: &Path) -> String {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    if stem == "log"
        && let Some(dir) = path.parent().and_then(Path::file_name)
    {
        return dir.to_string_lossy().into_owned();
    }
    if stem.is_empty() { path.display().to_string() } else { stem }
}

/// Read a trajectory CSV; the label is the file stem.
pub fn read_trajectory(path: &Path) -> Result<Trajectory, CsvError> {
    let text = read_text(path)?;
    parse_trajectory(&path.display().to_string(), label_for(path), &text)
}

/// Read a `log.csv`; the label is the run folder's name.
pub fn read_log(path: &Path) -> Result<FitnessLog, CsvError> {
    let text = read_text(path)?;
    parse_log(&path.display().to_string(), label_for(path), &text)
}

/// The columns a file must have, located in its header.
struct Table<'a> {
    file: &'a str,
    /// Index of each wanted column in a row.
    index: Vec<usize>,
    /// Number of fields in the header.
    width: usize,
}

impl<'a> Table<'a> {
    fn bad(&self, line: usize, message: impl Into<String>) -> CsvError {
        CsvError::Bad { file: self.file.into(), line, message: message.into() }
    }

    /// Find `wanted` in the header; the first non-blank line must be the header.
    fn new(file: &'a str, text: &'a str, wanted: &[&str], expected: &str) -> Result<(Self, usize), CsvError> {
        let bad = |line, message: String| CsvError::Bad { file: file.into(), line, message };
        let Some((n, header)) = text.lines().enumerate().find(|(_, l)| !l.trim().is_empty()) else {
            return Err(bad(1, format!("the file is empty; expected the header `{expected}`")));
        };
        let names: Vec<&str> = header.trim_start_matches('\u{FEFF}').split(',').map(str::trim).collect();
        let mut index = Vec::with_capacity(wanted.len());
        let mut missing = Vec::new();
        for w in wanted {
            match names.iter().position(|n| n == w) {
                Some(i) => index.push(i),
                None => missing.push(*w),
            }
        }
        if !missing.is_empty() {
            return Err(bad(
                n + 1,
                format!(
                    "the header lacks the column{} {}; expected `{expected}`",
                    if missing.len() == 1 { "" } else { "s" },
                    missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        Ok((Self { file, index, width: names.len() }, n + 1))
    }

    /// The wanted fields of a data line, in `wanted` order.
    fn fields<'l>(&self, line_no: usize, line: &'l str) -> Result<Vec<&'l str>, CsvError> {
        let all: Vec<&str> = line.split(',').map(str::trim).collect();
        if all.len() != self.width {
            return Err(self.bad(line_no, format!("{} fields, but the header has {}", all.len(), self.width)));
        }
        Ok(self.index.iter().map(|&i| all[i]).collect())
    }
}

/// Parse one field as `T`, or say which column holds what.
fn field<T: std::str::FromStr>(
    t: &Table<'_>,
    line: usize,
    column: &str,
    text: &str,
    what: &str,
) -> Result<T, CsvError> {
    text.parse().map_err(|_| t.bad(line, format!("column `{column}`: `{text}` is not {what}")))
}

/// Farthest a trajectory point may lie from the origin, mm (1 km): worlds are at most 20 m
/// (see [`crate::world::limits`]), so a point beyond is a corrupt row, not a robot.
pub const MAX_TRAJECTORY_MM: f64 = 1e6;

fn position(t: &Table<'_>, line: usize, column: &str, text: &str) -> Result<f64, CsvError> {
    let v = finite(t, line, column, text)?;
    if v.abs() <= MAX_TRAJECTORY_MM {
        Ok(v)
    } else {
        Err(t
            .bad(line, format!("column `{column}`: {text} mm is farther than {MAX_TRAJECTORY_MM:e} mm from any world")))
    }
}

fn finite(t: &Table<'_>, line: usize, column: &str, text: &str) -> Result<f64, CsvError> {
    let v: f64 = field(t, line, column, text, "a number")?;
    if v.is_finite() { Ok(v) } else { Err(t.bad(line, format!("column `{column}`: `{text}` is not a finite number"))) }
}

/// Parse a trajectory CSV (the `sim --trajectory` format). `file` names it in messages. A
/// `robot` column, if any, is ignored: every row is one path's ([`parse_trajectories`]
/// splits a team's file by robot).
pub fn parse_trajectory(file: &str, label: String, text: &str) -> Result<Trajectory, CsvError> {
    let (rows, table, header_line) = parse_rows(file, text, false)?;
    if rows.is_empty() {
        return Err(table.bad(header_line, "the header is not followed by any step"));
    }
    Ok(path_of(label, rows))
}

/// One path of `rows`: their steps and zone entries.
fn path_of(label: String, rows: Vec<Row>) -> Trajectory {
    let mut t = Trajectory::new(label, Vec::with_capacity(rows.len()));
    for row in rows {
        t.zone_entries.extend(row.zones_entered.into_iter().map(|e| (row.step.step, e)));
        t.steps.push(row.step);
    }
    t
}

/// Parse a trajectory CSV that may hold a team (`sim`/`run --robots N`: a `robot` column,
/// 0-based): one trajectory per robot, in robot order, labelled `LABEL robot K`; a file
/// without the column is one trajectory labelled `label`, as [`parse_trajectory`] reads it.
pub fn parse_trajectories(file: &str, label: String, text: &str) -> Result<Vec<Trajectory>, CsvError> {
    let (rows, table, header_line) = parse_rows(file, text, true)?;
    if rows.is_empty() {
        return Err(table.bad(header_line, "the header is not followed by any step"));
    }
    if rows.iter().all(|r| r.robot.is_none()) {
        return Ok(vec![path_of(label, rows)]);
    }
    let mut robots: std::collections::BTreeMap<usize, Vec<Row>> = Default::default();
    for r in rows {
        robots.entry(r.robot.unwrap_or(0)).or_default().push(r);
    }
    Ok(robots.into_iter().map(|(k, rows)| path_of(format!("{label} robot {k}"), rows)).collect())
}

/// Read a trajectory CSV, a team's split by robot ([`parse_trajectories`]).
pub fn read_trajectories(path: &Path) -> Result<Vec<Trajectory>, CsvError> {
    let text = read_text(path)?;
    parse_trajectories(&path.display().to_string(), label_for(path), &text)
}

/// Largest robot number a team trajectory may hold (`--robots` takes at most
/// [`crate::sim::team::MAX_ROBOTS`]).
const MAX_ROBOT_NUMBER: usize = crate::sim::team::MAX_ROBOTS - 1;

/// One row of a trajectory CSV.
struct Row {
    /// The robot's number, for a team's file read as one.
    robot: Option<usize>,
    step: TrajectoryStep,
    /// The [`ZONE_ENTRIES_COLUMN`]'s entries.
    zones_entered: Vec<ZoneEntry>,
}

/// Whether the header (the first non-blank line of `text`) has the column `name`.
fn has_column(text: &str, name: &str) -> bool {
    text.lines().find(|l| !l.trim().is_empty()).is_some_and(|h| h.split(',').any(|c| c.trim() == name))
}

/// The rows of a trajectory CSV, each with its robot number when `robots` is asked for and
/// the header has a `robot` column, and its zone entries if it has the
/// [`ZONE_ENTRIES_COLUMN`]; the table and its header's line.
fn parse_rows<'a>(file: &'a str, text: &'a str, robots: bool) -> Result<(Vec<Row>, Table<'a>, usize), CsvError> {
    let mut wanted: Vec<&str> = TRAJECTORY_HEADER.split(',').collect();
    let has_robot = robots && has_column(text, "robot");
    if has_robot {
        wanted.push("robot");
    }
    let has_entries = has_column(text, ZONE_ENTRIES_COLUMN);
    if has_entries {
        wanted.push(ZONE_ENTRIES_COLUMN);
    }
    let (table, header_line) = Table::new(file, text, &wanted, TRAJECTORY_HEADER)?;
    let mut steps = Vec::new();
    for (i, line) in text.lines().enumerate().skip(header_line) {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f = table.fields(n, line)?;
        let mut ir = [0u16; IR_COUNT];
        for (k, v) in ir.iter_mut().enumerate() {
            let column = wanted[5 + k];
            let raw: u16 = field(&table, n, column, f[5 + k], "a reading 0..=1023")?;
            if raw > crate::robot::IR_RAW_MAX {
                return Err(table.bad(n, format!("column `{column}`: {raw} is above 1023")));
            }
            *v = raw;
        }
        let hit = match f[15] {
            "0" => false,
            "1" => true,
            other => return Err(table.bad(n, format!("column `hit`: `{other}` is not 0 or 1"))),
        };
        let robot = if has_robot {
            let r: usize = field(&table, n, "robot", f[17], "a robot number")?;
            if r > MAX_ROBOT_NUMBER {
                return Err(table.bad(n, format!("column `robot`: {r} is above {MAX_ROBOT_NUMBER}")));
            }
            Some(r)
        } else {
            None
        };
        let step = TrajectoryStep {
            step: field(&table, n, "step", f[0], "a step number")?,
            time_s: finite(&table, n, "time_s", f[1])?,
            x_mm: position(&table, n, "x_mm", f[2])?,
            y_mm: position(&table, n, "y_mm", f[3])?,
            heading_deg: finite(&table, n, "heading_deg", f[4])?,
            ir,
            left: field(&table, n, "left", f[13], "a whole number")?,
            right: field(&table, n, "right", f[14], "a whole number")?,
            hit,
            zone_visits: field(&table, n, "zone_visits", f[16], "a count")?,
        };
        let zones_entered = if has_entries { zone_entries(&table, n, f[wanted.len() - 1])? } else { Vec::new() };
        steps.push(Row { robot, step, zones_entered });
    }
    Ok((steps, table, header_line))
}

/// The [`ZONE_ENTRIES_COLUMN`] of line `n`: `zone:x_mm:y_mm` entries, `;` between two.
fn zone_entries(t: &Table<'_>, n: usize, text: &str) -> Result<Vec<ZoneEntry>, CsvError> {
    let column = ZONE_ENTRIES_COLUMN;
    text.split(';')
        .filter(|e| !e.trim().is_empty())
        .map(|e| {
            let parts: Vec<&str> = e.split(':').map(str::trim).collect();
            let [zone, x, y] = parts[..] else {
                return Err(t.bad(n, format!("column `{column}`: `{e}` is not zone:x_mm:y_mm")));
            };
            Ok(ZoneEntry {
                zone: field(t, n, column, zone, "a zone number")?,
                center: Point::new(position(t, n, column, x)?, position(t, n, column, y)?),
            })
        })
        .collect()
}

/// The `log.csv` header, as an evolution writes it (one row per generation: see
/// [`LogRow`]).
pub const LOG_HEADER: &str = "generation,best,mean,std,min,evaluations,seconds,champion";

/// The `log.csv` columns the plot needs (`evaluations` and `seconds` may be there too).
pub const LOG_COLUMNS: [&str; 5] = ["generation", "best", "mean", "std", "min"];

/// Parse a `log.csv`. A log with a header and no rows is valid (a run that has just begun).
pub fn parse_log(file: &str, label: String, text: &str) -> Result<FitnessLog, CsvError> {
    let expected = LOG_HEADER;
    let (table, header_line) = Table::new(file, text, &LOG_COLUMNS, expected)?;
    let mut rows: Vec<LogRow> = Vec::new();
    for (i, line) in text.lines().enumerate().skip(header_line) {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f = table.fields(n, line)?;
        let generation: u32 = field(&table, n, "generation", f[0], "a generation number")?;
        if let Some(prev) = rows.last()
            && generation <= prev.generation
        {
            return Err(table.bad(
                n,
                format!("generation {generation} after generation {}: generations must increase", prev.generation),
            ));
        }
        rows.push(LogRow {
            generation,
            best: finite(&table, n, "best", f[1])?,
            mean: finite(&table, n, "mean", f[2])?,
            std: finite(&table, n, "std", f[3])?,
            min: finite(&table, n, "min", f[4])?,
        });
    }
    Ok(FitnessLog { label, rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROW: &str = "0,0.0,100.000,200.000,90.000,0,0,0,0,0,0,0,0,0,0,0,0";

    #[test]
    fn a_trajectory_reads_by_column_name() {
        let text = format!("{TRAJECTORY_HEADER}\n{ROW}\n1,0.1,101.0,200.0,90.0,5,0,0,0,0,0,0,1023,3,4,1,0\n");
        let t = parse_trajectory("t.csv", "t".into(), &text).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(t.steps.len(), 2);
        assert_eq!(t.steps[1].ir[0], 5);
        assert_eq!(t.steps[1].ir[7], 1023);
        assert!(t.steps[1].hit);
        assert_eq!(t.contact_starts(), vec![1]);
        assert!((t.distance_mm() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let text = format!("{TRAJECTORY_HEADER}\n{ROW}\n1,0.1,abc,200,90,0,0,0,0,0,0,0,0,0,0,0,0\n");
        let e = parse_trajectory("t.csv", "t".into(), &text).unwrap_err().to_string();
        assert_eq!(e, "t.csv:3: column `x_mm`: `abc` is not a number");
        let e = parse_trajectory("t.csv", "t".into(), "step,x_mm\n").unwrap_err().to_string();
        assert!(e.starts_with("t.csv:1: the header lacks the columns `time_s`"), "{e}");
        let e = parse_trajectory("t.csv", "t".into(), "").unwrap_err().to_string();
        assert!(e.starts_with("t.csv:1: the file is empty"), "{e}");
        let e = parse_trajectory("t.csv", "t".into(), &format!("{TRAJECTORY_HEADER}\n1,2\n")).unwrap_err().to_string();
        assert_eq!(e, "t.csv:2: 2 fields, but the header has 17");
    }

    #[test]
    fn zone_entries_read_by_step_and_bad_ones_are_located() {
        let header = format!("{TRAJECTORY_HEADER},{ZONE_ENTRIES_COLUMN}");
        let text = format!("{header}\n{ROW},\n1,0.1,101,200,90,0,0,0,0,0,0,0,0,0,0,0,2,0:500.000:900.000;1:10.5:20\n");
        let t = parse_trajectory("t.csv", "t".into(), &text).unwrap_or_else(|e| panic!("{e}"));
        let at = |zone, x, y| ZoneEntry { zone, center: Point::new(x, y) };
        assert_eq!(t.zone_entries, [(1, at(0, 500.0, 900.0)), (1, at(1, 10.5, 20.0))]);
        for (cell, what) in [("0:500", "`0:500` is not zone:x_mm:y_mm"), ("x:1:2", "`x` is not a zone number")] {
            let text = format!("{header}\n{ROW},{cell}\n");
            let e = parse_trajectory("t.csv", "t".into(), &text).unwrap_err().to_string();
            assert_eq!(e, format!("t.csv:2: column `{ZONE_ENTRIES_COLUMN}`: {what}"));
        }
    }

    #[test]
    fn logs_need_increasing_generations() {
        let text = "generation,best,mean,std,min,evaluations,seconds\n1,0.5,0.2,0.1,0,10,0.1\n1,0.5,0.2,0.1,0,20,0.1\n";
        let e = parse_log("log.csv", "run".into(), text).unwrap_err().to_string();
        assert!(e.starts_with("log.csv:3: generation 1 after generation 1"), "{e}");
        let l = parse_log("log.csv", "run".into(), "generation,best,mean,std,min\n").unwrap_or_else(|e| panic!("{e}"));
        assert!(l.rows.is_empty());
    }

    #[test]
    fn labels_come_from_file_or_run_folder() {
        assert_eq!(label_for(Path::new("runs/maze-1/log.csv")), "maze-1");
        assert_eq!(label_for(Path::new("/tmp/t.csv")), "t");
    }
}
