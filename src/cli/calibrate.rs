//! `yaks-rs calibrate`: measure a real Khepera (or a fake one) and write its robot file.
//!
//! The procedure and the fit are `yaks::calibrate`'s (its documentation says what to set up
//! and what the robot does); this command runs the procedure over the serial driver, a step
//! every `--period-ms` (0 against `fake-khepera --lockstep`, where each `D` is a step), fits
//! the recording against the `--base` robot's sensor model, prints the fit and writes the
//! base robot file with the measured units and motors. Speeds are at most
//! [`yaks::calibrate::MAX_SPEED`] units; the motors are stopped on every way out, as `drive`
//! stops them (`super::robot_link`).

use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use clap::Args;

use super::robot_flags::read_robot_file;
use super::robot_link::{Ending, PortFlags, Stopper, robot_line, say};
use super::{Failure, signals};
use yaks::calibrate::{self, Calibration, ProcedureError, Rig, Stage};
use yaks::khepera::driver::{DriverError, KheperaRobot};
use yaks::render::calibration_svg;
use yaks::robot::{ProximityRaw, Robot, STEP_S};
use yaks::sim::{Body, RobotSpec};

/// Options of `yaks-rs calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The robot's port and link.
    #[command(flatten)]
    link: PortFlags,
    /// The robot file whose body and IR curve are fitted [default: the shipped Khepera II,
    /// worlds/khepera2.robot].
    #[arg(long, value_name = "FILE")]
    base: Option<PathBuf>,
    /// Where to write the measured robot file.
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// Replace the output files if they exist.
    #[arg(long)]
    force: bool,
    /// Also draw each sensor's readings against distance with the fitted model (SVG).
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
}

pub(super) fn run(args: CalibrateArgs) -> Result<(), Failure> {
    let config = args.link.driver_config(calibrate::MAX_SPEED)?;
    let (base, base_name) = match &args.base {
        Some(path) => (read_robot_file(path)?, path.display().to_string()),
        None => (RobotSpec::khepera2(), "the shipped Khepera II (worlds/khepera2.robot)".to_string()),
    };
    if !matches!(base.ir, yaks::sim::IrSpec::Geometric(_)) {
        return Err(Failure::Input(format!("{base_name}: {}", calibrate::FitError::NotGeometric)));
    }
    // The outputs are created (empty) before the robot moves: a bad path, an existing file
    // or a read-only folder must not cost a run.
    let output = Output::create(&args.output, args.force)?;
    let svg = args.svg.as_deref().map(|p| Output::create(p, args.force)).transpose()?;

    let stopper = Stopper::watch("calibrate", Ending::AfterTheStep);
    let (mut robot, answered) = stopper.open(&args.link.port, config)?;
    say(&robot_line(&answered));
    robot.restart_clock();
    let wheel_base_mm = f64::from(Body::new(base.model).wheel_base_mm);
    let recorded = {
        let mut rig =
            DriverRig { robot: &mut robot, lockstep: args.link.period_ms() == 0, began: Instant::now(), steps: 0 };
        calibrate::run(&mut rig, wheel_base_mm)
    };
    let stopped = robot.stop();
    stopper.disarm();
    let motors = if stopped.is_ok() { "stopped (D,0,0 acknowledged)" } else { "STOP NOT CONFIRMED" };
    let recording = match recorded {
        Ok(r) => r,
        Err(e) => {
            output.discard();
            if let Some(svg) = svg {
                svg.discard();
            }
            say(&format!("motors:      {motors}"));
            return Err(refusal(e, &mut robot, stopped.err(), stopper.signal()));
        }
    };
    if let Err(e) = stopped {
        output.discard();
        return Err(Failure::Runtime(format!("the motors may still be running: {}", robot.explain(e))));
    }
    let fit = match calibrate::fit(&recording, &base) {
        Ok(f) => f,
        Err(e) => {
            output.discard();
            return Err(Failure::Runtime(e.to_string()));
        }
    };
    say(&report(&fit, motors));
    let measured = fit.apply(&base);
    let text = measured.to_text(&comments(&fit, &args.link.port, &base_name));
    output.write(&text)?;
    say(&format!("written:     {}", args.output.display()));
    if let (Some(svg), Some(path)) = (svg, &args.svg) {
        let title = format!("{} on {}", args.output.display(), args.link.port);
        svg.write(&calibration_svg(&fit, &title))?;
        say(&format!("picture:     {}", path.display()));
    }
    Ok(())
}

/// The procedure through the serial driver: one step is `D`, the wait for the tick, `N`, `H`.
struct DriverRig<'a> {
    robot: &'a mut KheperaRobot,
    /// Against a lockstep fake (`--period-ms 0`) the clock is the steps', 0.1 s each.
    lockstep: bool,
    began: Instant,
    steps: u64,
}

impl Rig for DriverRig<'_> {
    type Error = DriverError;

    fn sense(&mut self) -> Result<(ProximityRaw, (i32, i32)), DriverError> {
        let raw = self.robot.proximity_raw()?;
        let counters = self.robot.read_position()?;
        Ok((raw, counters))
    }

    fn drive(&mut self, left: i32, right: i32) -> Result<(), DriverError> {
        self.robot.set_speed_units(left, right)
    }

    fn wait(&mut self) -> Result<(), DriverError> {
        self.robot.step()?;
        self.steps += 1;
        Ok(())
    }

    fn now_s(&self) -> f64 {
        if self.lockstep { self.steps as f64 * STEP_S } else { self.began.elapsed().as_secs_f64() }
    }

    fn stage(&mut self, stage: Stage, moved_mm: f64) {
        if !super::quiet() {
            // Within half a millimetre of the start is the start (no "-0 mm").
            let moved_mm = if moved_mm.abs() < 0.5 { 0.0 } else { moved_mm };
            signals::note(&format!(
                "step {:>4}: {}, {moved_mm:.0} mm back from the start",
                self.steps,
                stage.describe()
            ));
        }
    }
}

/// The failure for a procedure that did not end, the robot stopped (or not: `stop_error`).
fn refusal(
    e: ProcedureError<DriverError>,
    robot: &mut KheperaRobot,
    stop_error: Option<DriverError>,
    signal: i32,
) -> Failure {
    if let Some(stop) = stop_error {
        return Failure::Runtime(format!("{e}; and the motors may still be running: {stop}"));
    }
    match e {
        ProcedureError::Robot(DriverError::Interrupted) => {
            Failure::Signal { message: format!("stopped by {}; nothing was written", signals::name(signal)), signal }
        }
        ProcedureError::Robot(e) => Failure::Runtime(format!("{}", robot.explain(e))),
        refused => Failure::Runtime(format!("{refused}")),
    }
}

/// The fit, as printed.
fn report(fit: &Calibration, motors: &str) -> String {
    let mut lines = vec![
        format!("steps:       {} ({:.1} s of robot time)", fit.steps, fit.duration_s),
        format!(
            "start:       {:.1} mm from the wall, {:+.1}° off square (found by the fit)",
            fit.start_gap_mm, fit.start_heading_deg
        ),
        "sensor  gain    offset  floor   noise  rms     readings".to_string(),
    ];
    for (s, f) in fit.sensors.iter().enumerate() {
        lines.push(format!(
            "{s:<7} {:<7.3} {:<7.1} {:<7.1} {:<6.1} {:<7.1} {}",
            f.gain, f.offset_raw, f.floor_raw, f.floor_noise_raw, f.rms_raw, f.readings
        ));
    }
    lines.push("        (offset, floor, noise and rms in raw units; noise: sd in open space)".to_string());
    lines.push(format!("wheels:      gain {:.4} left, {:.4} right", fit.wheel_gain[0], fit.wheel_gain[1]));
    lines.push(format!("lag:         time constant {:.3} s", fit.time_constant_s));
    lines.push(format!("motors:      {motors}"));
    lines.join("\n")
}

/// The robot file's comments: when and how it was measured, and how well the fit explains
/// the readings.
fn comments(fit: &Calibration, port: &str, base: &str) -> Vec<String> {
    let join = |v: Vec<String>| v.join(" ");
    vec![
        format!(
            "Measured by `yaks-rs calibrate` on {port}, {}: {} steps ({:.1} s), the robot facing a flat wall {:.1} mm away.",
            utc_now(),
            fit.steps,
            fit.duration_s,
            fit.start_gap_mm
        ),
        format!(
            "Base: {base}; measured here: sensor-gain, sensor-offset-raw, sensor-noise, wheel-gain, motor-time-constant-s."
        ),
        format!(
            "Fit RMS error per sensor, raw: {}.",
            join(fit.sensors.iter().map(|f| format!("{:.1}", f.rms_raw)).collect())
        ),
        format!(
            "Floor noise per sensor (sd in open space), raw: {}.",
            join(fit.sensors.iter().map(|f| format!("{:.1}", f.floor_noise_raw)).collect())
        ),
        "Format: yaks-rs robot file (see `src/sim/spec/file.rs`); sensor values in Khepera order.".to_string(),
    ]
}

/// Now, UTC, as `YYYY-MM-DD HH:MM UTC`.
fn utc_now() -> String {
    utc(SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()))
}

/// `secs` after 1970-01-01 00:00 UTC as `YYYY-MM-DD HH:MM UTC` (Howard Hinnant's
/// civil-from-days).
fn utc(secs: u64) -> String {
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02} UTC", rest / 3600, rest % 3600 / 60)
}

/// An output file, made sure of before the robot moves.
struct Output {
    path: PathBuf,
    /// Whether it was there before (then it is kept until the new text replaces it).
    existed: bool,
}

impl Output {
    /// A new file at `path` (created empty now, so a bad path fails before the run), or,
    /// with `force`, one that replaces the file there at the end.
    fn create(path: &Path, force: bool) -> Result<Self, Failure> {
        if let Ok(meta) = std::fs::metadata(path) {
            if !force {
                return Err(Failure::Input(format!(
                    "{} exists: name another file, or give --force to replace it",
                    path.display()
                )));
            }
            if meta.is_dir() {
                return Err(Failure::Input(format!("{} is a folder, not a file", path.display())));
            }
            return Ok(Self { path: path.to_path_buf(), existed: true });
        }
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| Failure::Input(format!("cannot create {}: {e}", path.display())))?;
        Ok(Self { path: path.to_path_buf(), existed: false })
    }

    /// Write the whole text; a failure removes the partial file.
    fn write(self, text: &str) -> Result<(), Failure> {
        std::fs::write(&self.path, text).map_err(|e| Failure::partial_write(&self.path, &e))
    }

    /// Nothing is written: remove the empty file created at the start (a file that was there
    /// before stays as it was).
    fn discard(self) {
        if !self.existed && std::fs::symlink_metadata(&self.path).is_ok_and(|m| m.file_type().is_file()) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn dates_are_civil() {
        assert_eq!(super::utc(0), "1970-01-01 00:00 UTC");
        assert_eq!(super::utc(951_782_400 + 3_660), "2000-02-29 01:01 UTC");
        assert_eq!(super::utc(1_767_225_599), "2025-12-31 23:59 UTC");
    }
}
