//! `evolve` with a robot: every individual evaluated on it (`--evaluate-on`, [`Run`]), or
//! each generation's best tested on it after the simulator chose them (`--robot-champions`,
//! [`Bench`]). The evaluation itself is the library's ([`RobotEvaluator`]); this is its edge:
//! the serial port, the run folder's files, progress, and the robot's motors stopped on
//! every way out, as `drive` stops them:
//! * the end of the run, an interruption (the first signal ends the run after the
//!   evaluation in progress), an error of the robot or the link, a file that cannot be
//!   written: `D,0,0`, acknowledged, before the command exits;
//! * a second signal: `D,0,0` written from the signal thread, then the command exits;
//! * a panic: a hook writes `D,0,0` at once, and the driver's `Drop` stops the robot.
//!
//! SIGKILL cannot be caught: the robot then keeps its last speeds until the run is resumed
//! (whose first act is the avoider's drive).
//!
//! Files of a run evaluated on a robot, besides those of every run:
//! * `evaluations.csv`: one row per evaluation, in order (generation, individual, fitness in
//!   its exact form, steps, mean |speed|, highest sensor activity, seconds). A row is
//!   written before the checkpoint that counts it; a resume keeps the rows its checkpoint
//!   counts, so none is ever there twice.
//!
//! And of a run whose champions are tested, `robot.csv`: one row per (generation, rank).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::super::robot_link::{DEFAULT_PERIOD_MS, LinkFlags, Stopper, robot_line};
use super::{Failure, RunConfig, State, finish_run, folder_failure, input, runtime, say, show};
use yaks::evolve::checkpoint;
use yaks::evolve::config::{OnRobot, shell_quote};
use yaks::evolve::evaluate::Evaluator;
use yaks::evolve::evolution::Ranked;
use yaks::evolve::on_robot::{RobotEvalError, RobotEvaluation, RobotEvaluator};
use yaks::evolve::run_folder::{RunFolder, resume_command};
use yaks::khepera::driver::{DriverError, KheperaRobot};
use yaks::view::Publisher;

/// The header of `evaluations.csv`.
pub const EVALUATIONS_HEADER: &str = "generation,individual,fitness,steps,mean_speed_mm_s,max_activity,seconds";

/// The header of `robot.csv`.
pub const ROBOT_HEADER: &str =
    "generation,rank,sim_fitness,robot_fitness,robot_steps,robot_mean_speed_mm_s,robot_max_activity";

/// A run evaluated on a robot (`evolve --evaluate-on`), ready to go on.
pub(super) struct Run<'a> {
    /// The run's folder, with its settings.
    pub folder: &'a mut RunFolder,
    /// The simulator's evaluator, for the live view and the pictures of the best network.
    pub evaluator: &'a Evaluator<'a>,
    /// Asked by the first signal to stop after the evaluation in progress; writes `D,0,0`
    /// on a second signal or a panic.
    pub stopper: &'a Stopper,
}

impl Run<'_> {
    /// Evaluate the rest of the run on the robot, one individual after another, a checkpoint
    /// after each; then finish it as a simulated run finishes.
    pub fn evolve(
        self,
        mut state: State,
        on: &OnRobot,
        link: &LinkFlags,
        mut view: Option<Publisher>,
    ) -> Result<(), Failure> {
        let Run { folder, evaluator, stopper } = self;
        let config: &RunConfig = &folder.config().clone();
        let dir = &folder.dir().to_path_buf();
        let n = config.ga.population;
        let total = config.generations;
        let counted = u64::from(state.generation) * n as u64 + state.evaluated.len() as u64;
        let (mut evaluations, kept) = Csv::keep(&dir.join("evaluations.csv"), EVALUATIONS_HEADER, |i, _| i < counted)?;
        // The seconds of the generation under way, as its rows measured them.
        let this_generation = (state.generation + 1).to_string();
        let mut seconds: f64 = kept
            .iter()
            .filter(|row| row.split(',').next() == Some(this_generation.as_str()))
            .filter_map(|row| row.rsplit(',').next().and_then(|s| s.parse::<f64>().ok()))
            .sum();
        if state.generation >= total {
            // Nothing to evaluate: the robot is not needed.
            return finish_run(folder, &state, evaluator, 0.0);
        }
        let resume = folder.resume_command();
        let driver = link.driver_config(config.robot.max_speed, on.period_ms)?;
        let (mut robot, answered) = stopper.open(&on.port, driver).map_err(|f| not_open(f, &resume))?;
        say(&robot_line(&answered));
        let robot_eval = RobotEvaluator::new(config.eval_config());
        say(&format!(
            "evolving {} ({}) on the robot on {}: population {n}, {total} generations, {} steps every {} ms, seed {} -> {}",
            config.world,
            config.experiment.name(),
            on.port,
            config.steps,
            on.period_ms,
            config.seed,
            dir.display()
        ));
        let mut progress = Progress::new(counted, u64::from(total) * n as u64);
        let began = Instant::now();
        let mut replayed = None;
        let failure = loop {
            let Some(i) = state.next_individual() else {
                let saved = state.generation;
                let stats = state.finish_recorded(config.trials, &config.ga, config.seed).map_err(runtime)?;
                if let Err(e) = folder.save_generation(&stats, seconds, &state, saved) {
                    let stopped = motors(robot.stop());
                    stopper.disarm();
                    break Some(match folder_failure(e) {
                        Failure::Runtime(m) => Failure::Runtime(format!("{m}\n({stopped})")),
                        f => f,
                    });
                }
                seconds = 0.0;
                if let Some(v) = &mut view {
                    show(v, config, &state, &stats, evaluator, &mut replayed);
                }
                progress.generation(&format!(
                    "generation {}/{total}: best {:.4}  mean {:.4}",
                    stats.generation + 1,
                    stats.best,
                    stats.mean
                ));
                if state.generation >= total {
                    break None;
                }
                continue;
            };
            if stopper.interrupted() {
                break None;
            }
            robot.restart_clock();
            let t = Instant::now();
            let e = match robot_eval.evaluate(&mut robot, &state.population[i]) {
                Ok(e) => e,
                Err(e) => {
                    let saved = format!("the checkpoint holds the {} evaluations before this one", progress.done);
                    break Some(robot_failed(&mut robot, stopper, e, &saved, &resume));
                }
            };
            let secs = t.elapsed().as_secs_f64();
            let row = format!(
                "{},{},{},{},{:.3},{:.4},{secs:.3}",
                state.generation + 1,
                i + 1,
                e.fitness,
                e.steps,
                e.mean_speed_mm_s,
                e.max_activity
            );
            // The row, then the checkpoint that counts it: a crash between them loses the
            // evaluation (a resume drops the row and redoes it), never the order.
            let written = evaluations
                .append(&row)
                .map_err(|err| format!("cannot write {}: {err}", evaluations.path.display()))
                .and_then(|()| state.record(e.fitness).map_err(|err| err.to_string()))
                .and_then(|()| folder.save_checkpoint(&state));
            if let Err(what) = written {
                let stopped = motors(robot.stop());
                stopper.disarm();
                break Some(Failure::Runtime(format!(
                    "{what}\n{stopped}; the run stopped, its checkpoint intact (the evaluation just made is \
                     lost). Once there is room, continue with:\n  {resume}"
                )));
            }
            seconds += secs;
            progress.evaluated(&format!(
                "generation {}/{total}, individual {}/{n}: fitness {:.4} ({} steps, {secs:.1} s)",
                state.generation + 1,
                i + 1,
                e.fitness,
                e.steps
            ));
        };
        progress.finish();
        if let Some(failure) = failure {
            return Err(failure);
        }
        let stopped = robot.stop();
        stopper.disarm();
        say(&format!("motors:      {}", motors_line(&stopped)));
        stopped.map_err(|e| runtime(format!("the motors may still be running: {e}")))?;
        if state.generation < total {
            return Err(Failure::Signal {
                message: format!(
                    "interrupted after {} of the {n} evaluations of generation {} of {total}; the motors are stopped \
                     and the checkpoint is saved: continue with `{resume}`",
                    state.evaluated.len(),
                    state.generation + 1,
                ),
                signal: stopper.signal(),
            });
        }
        finish_run(folder, &state, evaluator, began.elapsed().as_secs_f64())
    }
}

/// The robot of `--robot-champions`: after each generation its best are tested on it, and
/// `robot.csv` gets a row for each.
pub(super) struct Bench<'a> {
    robot: KheperaRobot,
    evaluator: RobotEvaluator,
    champions: usize,
    csv: Csv,
    stopper: &'a Stopper,
    /// How to resume the run with the robot (for messages).
    resume: String,
}

impl<'a> Bench<'a> {
    /// Open the robot on `port`, and `robot.csv` in the run folder with the rows of the
    /// generations the checkpoint has (what a resumed run goes on after).
    pub fn open(
        folder: &RunFolder,
        state: &State,
        champions: usize,
        port: &str,
        link: &LinkFlags,
        stopper: &'a Stopper,
    ) -> Result<Self, Failure> {
        let (config, dir) = (folder.config(), folder.dir());
        let done = state.generation;
        let (csv, _) = Csv::keep(&dir.join("robot.csv"), ROBOT_HEADER, |_, row| {
            row.split(',').next().and_then(|g| g.parse::<u32>().ok()).is_some_and(|g| g <= done)
        })?;
        let mut args = format!("--robot-champions {champions} --robot-port {}", shell_quote(port));
        if let Some(ms) = link.period_ms {
            args.push_str(&format!(" --period-ms {ms}"));
        }
        let resume = format!("{} {args}", resume_command(dir));
        let driver = link.driver_config(config.robot.max_speed, link.period_ms_or(DEFAULT_PERIOD_MS))?;
        let (robot, answered) = stopper.open(port, driver).map_err(|f| not_open(f, &resume))?;
        say(&robot_line(&answered));
        Ok(Self { robot, evaluator: RobotEvaluator::new(config.eval_config()), champions, csv, stopper, resume })
    }

    /// How many of each generation's best are tested.
    pub fn champions(&self) -> usize {
        self.champions
    }

    /// Test `ranked` (generation `generation`'s best, best first) on the robot, one episode
    /// each, stopping early after a signal; the motors are stopped at the end. Returns a line
    /// per champion for the terminal.
    pub fn test(&mut self, generation: u32, ranked: &[Ranked]) -> Result<Vec<String>, Failure> {
        let mut lines = Vec::new();
        for (rank, r) in ranked.iter().enumerate() {
            if self.stopper.interrupted() {
                break;
            }
            self.robot.restart_clock();
            let e = match self.evaluator.evaluate(&mut self.robot, &r.genome) {
                Ok(e) => e,
                Err(e) => {
                    let saved =
                        format!("the checkpoint holds generation {} and the robot.csv rows before", generation + 1);
                    return Err(robot_failed(&mut self.robot, self.stopper, e, &saved, &self.resume));
                }
            };
            let row = robot_row(generation, rank + 1, r.score, &e);
            if let Err(err) = self.csv.append(&row) {
                let stopped = motors(self.robot.stop());
                return Err(Failure::Runtime(format!(
                    "cannot write {}: {err}\n{stopped}; the run's checkpoint holds generation {}. Once there \
                     is room, continue with:\n  {}",
                    self.csv.path.display(),
                    generation + 1,
                    self.resume
                )));
            }
            lines.push(format!(
                "robot, generation {} rank {}: sim {:.4}, robot {:.4} ({} steps, {:.0} mm/s, activity up to {:.2})",
                generation + 1,
                rank + 1,
                r.score,
                e.fitness,
                e.steps,
                e.mean_speed_mm_s,
                e.max_activity
            ));
        }
        // The motors rest while the simulator evaluates the next generation.
        if let Err(e) = self.robot.stop() {
            let e = self.robot.explain(e);
            return Err(Failure::Runtime(format!(
                "{e}\nthe motors may still be running; the run's checkpoint holds generation {}: continue \
                 with:\n  {}",
                generation + 1,
                self.resume
            )));
        }
        Ok(lines)
    }

    /// The end of the run: the motors stopped (they are, after every generation), and the
    /// stop of the signal thread put away.
    pub fn close(mut self) -> Result<(), Failure> {
        let stopped = self.robot.stop();
        self.stopper.disarm();
        say(&format!("motors:      {}", motors_line(&stopped)));
        stopped.map_err(|e| runtime(format!("the motors may still be running: {e}")))
    }
}

/// A `robot.csv` row: generation (from 1), rank (from 1), the simulator's score, what the
/// robot measured.
fn robot_row(generation: u32, rank: usize, sim: f64, e: &RobotEvaluation) -> String {
    format!(
        "{},{rank},{sim:.6},{:.6},{},{:.3},{:.4}",
        generation + 1,
        e.fitness,
        e.steps,
        e.mean_speed_mm_s,
        e.max_activity
    )
}

/// The robot did not open: the run folder is there (a new run's too), to go on with once it
/// answers.
fn not_open(failure: Failure, resume: &str) -> Failure {
    match failure {
        Failure::Runtime(m) => Failure::Runtime(format!(
            "{m}\nThe run's folder is kept as it was: once the robot answers, continue with:\n  {resume}"
        )),
        f => f,
    }
}

/// The robot or the link failed during an evaluation: stop the motors, then say what went
/// wrong (explained, once the robot is stopped), what the run kept and how it goes on.
fn robot_failed(
    robot: &mut KheperaRobot,
    stopper: &Stopper,
    error: RobotEvalError<DriverError>,
    saved: &str,
    resume: &str,
) -> Failure {
    let stopped = robot.stop();
    stopper.disarm();
    let error = match error {
        RobotEvalError::Robot(e) => robot.explain(e).to_string(),
        RobotEvalError::Network(e) => e.to_string(),
    };
    Failure::Runtime(format!(
        "{error}\n{}; the evaluation in progress is lost, {saved}. Once the robot answers again, continue \
         with:\n  {resume}",
        motors(stopped)
    ))
}

/// What became of the motors, for a message.
fn motors(stopped: Result<(), DriverError>) -> String {
    match stopped {
        Ok(()) => "the motors are stopped".into(),
        Err(e) => format!("the motors may still be running ({e})"),
    }
}

/// The summary's `motors:` line, as `drive` prints it.
fn motors_line(stopped: &Result<(), DriverError>) -> &'static str {
    if stopped.is_ok() { "stopped (D,0,0 acknowledged)" } else { "STOP NOT CONFIRMED" }
}

/// A CSV file of the run that grows a row at a time, each row with one `write`, so a killed
/// run leaves whole rows (and at most a partial last one, which the next open drops).
struct Csv {
    file: std::fs::File,
    path: PathBuf,
    /// Bytes of whole rows.
    whole: u64,
}

impl Csv {
    /// Open `path` with its header and the whole rows that `keep(index, row)` accepts, up to
    /// the first it refuses (rewritten atomically); created with `header` if missing. Returns
    /// the rows kept.
    fn keep(
        path: &Path,
        header: &str,
        mut keep: impl FnMut(u64, &str) -> bool,
    ) -> Result<(Self, Vec<String>), Failure> {
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(input(format!("cannot read {}: {e}", path.display()))),
        };
        let whole = text.rfind('\n').map_or("", |end| &text[..=end]);
        let rows: Vec<String> = whole
            .lines()
            .skip(1)
            .enumerate()
            .take_while(|&(i, row)| keep(i as u64, row))
            .map(|(_, row)| row.to_string())
            .collect();
        let mut kept = format!("{header}\n");
        for row in &rows {
            kept.push_str(row);
            kept.push('\n');
        }
        checkpoint::write_atomically(path, &kept).map_err(|e| Failure::cannot_write(path, &e))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| runtime(format!("cannot open {}: {e}", path.display())))?;
        Ok((Self { file, path: path.to_path_buf(), whole: kept.len() as u64 }, rows))
    }

    /// Append one row; on failure cut the file back to its last whole row.
    fn append(&mut self, row: &str) -> std::io::Result<()> {
        let line = format!("{row}\n");
        match self.file.write_all(line.as_bytes()) {
            Ok(()) => {
                self.whole += line.len() as u64;
                Ok(())
            }
            Err(e) => {
                let _ = self.file.set_len(self.whole);
                Err(e)
            }
        }
    }
}

/// Progress of a run on a robot, on standard error: a bar with the time left on a terminal,
/// else a line per evaluation with it (none under `-q`).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    /// Evaluations done in the run (the ones before a resume included).
    done: u64,
    total: u64,
    /// Evaluations done by this process, and since when.
    here: u64,
    began: Instant,
}

impl Progress {
    fn new(done: u64, total: u64) -> Self {
        let bar = (std::io::stderr().is_terminal() && !super::super::quiet()).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} evaluations  {msg}  ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_position(done);
            bar
        });
        Self { bar, done, total, here: 0, began: Instant::now() }
    }

    /// One more evaluation, described by `line`.
    fn evaluated(&mut self, line: &str) {
        self.done += 1;
        self.here += 1;
        let left = self.total.saturating_sub(self.done);
        let eta = self.began.elapsed().as_secs_f64() / self.here as f64 * left as f64;
        match &self.bar {
            Some(bar) => {
                bar.set_position(self.done);
                bar.set_message(line.to_string());
            }
            None if !super::super::quiet() => super::super::signals::note(&format!(
                "{line}; {left} of {} evaluations left, ETA {}",
                self.total,
                duration(eta)
            )),
            None => {}
        }
    }

    /// A generation finished: its line on standard output, as a simulated run prints it.
    fn generation(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.suspend(|| say(line)),
            None => say(line),
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// A time left, for people: `1 h 05 min`, `3 min 20 s`, `12 s`.
fn duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, s % 3600 / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_left_read_as_people_say_them() {
        assert_eq!(duration(12.4), "12 s");
        assert_eq!(duration(200.0), "3 min 20 s");
        assert_eq!(duration(3900.0), "1 h 05 min");
    }

    #[test]
    fn a_csv_keeps_whole_rows_that_are_asked_for() {
        let dir = std::env::temp_dir().join(format!("yaks-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("e.csv");
        std::fs::write(&path, "old header\n1,a\n1,b\n2,c\n2,d-partial").expect("write");
        let (mut csv, rows) = Csv::keep(&path, "h", |i, _| i < 2).expect("keep");
        assert_eq!(rows, ["1,a", "1,b"]);
        csv.append("2,e").expect("append");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "h\n1,a\n1,b\n2,e\n");
        let (_, rows) = Csv::keep(&path, "h", |_, row| row.starts_with('1')).expect("keep");
        assert_eq!(rows.len(), 2);
        let (_, rows) = Csv::keep(&dir.join("new.csv"), "h", |_, _| true).expect("create");
        assert!(rows.is_empty());
        assert_eq!(std::fs::read_to_string(dir.join("new.csv")).expect("read"), "h\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
