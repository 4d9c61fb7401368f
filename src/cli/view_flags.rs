//! `--view[=ADDR]` (the live web view, `yaks::view`) and `--realtime`, shared by the
//! commands that have them.

use std::time::{Duration, Instant};

use clap::Args;

use super::{Failure, signals};
use yaks::robot::STEP_S;
use yaks::sim::episode::StepRecord;
use yaks::view::{Page, Publisher, StopAction, TeamSteps, View, parse_addr};

/// The live view's flag.
#[derive(Debug, Args)]
pub struct ViewFlags {
    /// Serve a live view of the run in the browser: a page on 127.0.0.1 at a free port, or
    /// on ADDR (IP, IP:PORT or PORT; an address that is not loopback is reachable from
    /// other machines). Its address, with the access token, is printed on standard error
    /// as `view: URL`. The run does not wait for the page and gives the same results.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = "")]
    view: Option<String>,
}

impl ViewFlags {
    /// Start the view if asked for (`page` builds its page) and print its address, with
    /// `-q` too: the address is what `--view` is for.
    pub fn start(&self, page: impl FnOnce() -> Page, on_stop: Option<StopAction>) -> Result<Option<View>, Failure> {
        let Some(text) = &self.view else { return Ok(None) };
        let addr = parse_addr(text).map_err(|e| Failure::Input(format!("--view: {e}")))?;
        let stop = if on_stop.is_some() { " and press STOP" } else { "" };
        let view = View::start(addr, page(), on_stop)
            .map_err(|e| Failure::Runtime(format!("--view: cannot listen on {addr}: {e}")))?;
        // The bound address: the port chosen when none was given.
        let bound = view.local_addr();
        if !bound.ip().is_loopback() && !super::quiet() {
            signals::note(&format!(
                "warning: the live view listens on {bound}, which other machines may reach; anyone with its address \
                 (token included) can watch{stop}"
            ));
        }
        signals::note(&format!("view: {}", view.url()));
        Ok(Some(view))
    }
}

/// `--realtime`: an episode's steps at the robot's pace, 100 ms each, so that it can be
/// watched (the simulation itself is unchanged: only wall time passes between steps).
#[derive(Debug, Args)]
pub struct PaceFlag {
    /// Take 100 ms of wall time per step, as the robot does (to watch the run with --view).
    #[arg(long)]
    realtime: bool,
}

impl PaceFlag {
    /// A pacer that starts now.
    pub fn pacer(&self) -> Pacer {
        Pacer { on: self.realtime, began: Instant::now() }
    }
}

/// Sleeps until each step's time has come (with `--realtime`; else does nothing).
#[derive(Debug)]
pub struct Pacer {
    on: bool,
    began: Instant,
}

impl Pacer {
    /// Wait until `step` × 100 ms after the start.
    pub fn wait(&self, step: u64) {
        if !self.on {
            return;
        }
        let due = self.began + Duration::from_secs_f64(step as f64 * STEP_S);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
    }
}

/// A team's episode as it goes: its steps, shown robot by robot, gathered into frames for
/// the view (if any), and paced once a step (with `--realtime`).
#[derive(Debug)]
pub struct TeamShow {
    publisher: Option<Publisher>,
    frames: TeamSteps,
    pacer: Pacer,
    /// The step last paced.
    paced: u64,
}

impl TeamShow {
    /// Show a team's episode on `view` (if any), at the pace `pace` asks for, from now.
    pub fn new(view: Option<&View>, pace: &PaceFlag) -> Self {
        Self { publisher: view.map(View::publisher), frames: TeamSteps::default(), pacer: pace.pacer(), paced: 0 }
    }

    /// Robot `i`'s step `r`, as the team's episode shows it.
    pub fn observe(&mut self, i: usize, r: &StepRecord) {
        if let Some(p) = &mut self.publisher {
            self.frames.observe(i, r, |f| p.step(f));
        }
        if r.step != self.paced {
            self.paced = r.step;
            self.pacer.wait(r.step);
        }
    }

    /// The episode has ended: its last frame is kept for the page.
    pub fn finish(mut self) {
        if let Some(p) = &mut self.publisher {
            p.last_step(self.frames.latest());
        }
    }
}
