//! The live view: a local web page that shows a running `sim`, `run`, `evolve`, `drive` or
//! `fake-khepera` as it goes, with a STOP button for the real robot.
//!
//! * [`View::start`] serves one page ([`page`]: its HTML, script and style, built into the
//!   program, so it opens offline) and a WebSocket that streams frames ([`frame`], JSON
//!   through `serde_json`), from a tokio runtime on a thread of its own (`server.rs`). The command's own code stays
//!   synchronous: it hands plain copies to a [`Publisher`].
//! * **The program never waits for the browser.** A publisher stores the latest frame in a
//!   `tokio::sync::watch` slot and returns: a slow viewer gets the newest frame when it is
//!   ready for one, the frames in between are dropped. Live frames are sent at most
//!   [`FRAMES_PER_S`] times a second, and nothing is built while no viewer is connected
//!   (the fitness curves are kept, so a late viewer sees them whole). Rays are cast on the
//!   view's thread, from the pose.
//! * **A team** is shown whole: a frame is every robot at one step ([`TeamSteps`] gathers
//!   them as a team's episode shows them robot by robot), each robot in its colour (the
//!   pictures' [`PATH_COLOURS`](crate::render::world::PATH_COLOURS)), with its trail,
//!   contact and, for the first [`RAYED_ROBOTS`], its rays; the panel shows robot 0's
//!   readings. The page draws the team as a few SVG paths (a path per colour, not an
//!   element per robot) and shortens the trails as the team grows, so a swarm of a
//!   thousand stays fluid.
//! * **Security.** The server listens on loopback unless an address is given. Every request
//!   but the page's script, style and icon needs the random 128-bit token of the printed URL
//!   (else 403); a WebSocket upgrade whose `Origin` is not the page's own is refused (403),
//!   so another site open in the browser cannot read the stream or press STOP; STOP
//!   (`POST /stop?token=…`, or the message `stop TOKEN` on the WebSocket) needs the token
//!   too. On loopback, a request for another `Host` than the server's own address is
//!   refused (DNS rebinding), and every answer carries a `Content-Security-Policy` that
//!   allows only the page's own script, style and server and no framing, with
//!   `Referrer-Policy: no-referrer` (the token is in the URL) and `nosniff`.

pub mod frame;
pub mod page;
mod server;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use tokio::sync::watch;

pub use frame::{DriveFrame, GenPoint, RAYED_ROBOTS, RayCaster};
pub use page::{Page, Scenery};

use crate::sim::episode::StepRecord;

/// Most live frames sent per second: smooth to the eye, and little work for the program.
pub const FRAMES_PER_S: u32 = 30;

/// What to do when STOP is pressed: called on the view's thread, must not block.
pub type StopAction = Arc<dyn Fn() + Send + Sync>;

/// Where the view listens: `--view` alone is 127.0.0.1 on a free port; `--view=ADDR` takes an
/// IP address (any free port), `IP:PORT`, or a port alone (on 127.0.0.1).
pub fn parse_addr(text: &str) -> Result<SocketAddr, String> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0));
    }
    if let Ok(a) = t.parse::<SocketAddr>() {
        return Ok(a);
    }
    if let Ok(ip) = t.trim_start_matches('[').trim_end_matches(']').parse::<IpAddr>() {
        return Ok(SocketAddr::new(ip, 0));
    }
    if let Ok(port) = t.parse::<u16>() {
        return Ok(SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port));
    }
    Err(format!("`{t}` is not an address: give IP, IP:PORT or PORT (e.g. 127.0.0.1:8080)"))
}

/// The latest of each kind of frame, shared by the publishers and the connections.
#[derive(Debug)]
struct Hub {
    /// The robots now (a simulated step), robot 0 first.
    live: watch::Sender<Option<Arc<[StepRecord]>>>,
    /// The real robot now.
    drive: watch::Sender<Option<DriveFrame>>,
    /// The fitness curves so far.
    gens: watch::Sender<Vec<GenPoint>>,
    /// The champion's episode to replay.
    champion: watch::Sender<Option<Arc<Champion>>>,
    /// Connected viewers.
    viewers: AtomicUsize,
}

/// An episode to replay in the world: the current champion of `evolve`.
#[derive(Debug)]
struct Champion {
    /// What the page says about it.
    label: String,
    /// Its frames, from the start (step 0): every robot at each step, robot 0 first.
    frames: Vec<Vec<StepRecord>>,
}

/// A running view server. Dropping it stops serving (the process usually just ends).
#[derive(Debug)]
pub struct View {
    url: String,
    addr: SocketAddr,
    hub: Arc<Hub>,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
}

impl View {
    /// Listen on `addr` and serve `page`; `on_stop` makes STOP work (`None`: the page has no
    /// STOP and `/stop` answers 404). Returns once the socket is bound.
    pub fn start(addr: SocketAddr, page: Page, on_stop: Option<StopAction>) -> std::io::Result<Self> {
        let hub = Arc::new(Hub {
            live: watch::Sender::new(None),
            drive: watch::Sender::new(None),
            gens: watch::Sender::new(Vec::new()),
            champion: watch::Sender::new(None),
            viewers: AtomicUsize::new(0),
        });
        let token = server::new_token();
        let (shutdown, stopped) = tokio::sync::oneshot::channel();
        let bound = server::spawn(addr, server::State::new(token.clone(), page, hub.clone(), on_stop), stopped)?;
        let host = match bound.ip() {
            IpAddr::V4(ip) if ip.is_unspecified() => SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), bound.port()),
            IpAddr::V6(ip) if ip.is_unspecified() => SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), bound.port()),
            _ => bound,
        };
        Ok(Self { url: format!("http://{host}/?token={token}"), addr: bound, hub, shutdown: Some(shutdown) })
    }

    /// The page's address, token included: `http://127.0.0.1:PORT/?token=TOKEN`.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The address the server listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// A handle for the command's code to hand frames over with.
    pub fn publisher(&self) -> Publisher {
        Publisher { hub: self.hub.clone(), last: None, checked: Instant::now(), calls: 0, stride: 1 }
    }

    /// How many pages are connected now.
    pub fn viewers(&self) -> usize {
        self.hub.viewers.load(Ordering::Relaxed)
    }
}

impl Drop for View {
    fn drop(&mut self) {
        if let Some(s) = self.shutdown.take() {
            let _ = s.send(());
        }
    }
}

/// Hands frames to the view; every call returns at once (see the module documentation).
#[derive(Debug, Clone)]
pub struct Publisher {
    hub: Arc<Hub>,
    /// When the last live frame was handed over.
    last: Option<Instant>,
    /// When the clock was last read.
    checked: Instant,
    /// Calls since the clock was last read.
    calls: u32,
    /// Calls between readings of the clock: grows while they come fast (a simulation at
    /// 300,000 steps a second reads it a few thousand times a second, not at every step),
    /// shrinks while they come slowly (a drive at 10 Hz reads it every time).
    stride: u32,
}

impl Publisher {
    /// Whether a page is connected.
    pub fn watched(&self) -> bool {
        self.hub.viewers.load(Ordering::Relaxed) > 0
    }

    /// Whether a live frame is due now: a viewer is connected and the last frame is at
    /// least 1/[`FRAMES_PER_S`] s old. Reading the clock at every step of a fast
    /// simulation would cost it a few percent, so the clock is read every `stride` calls,
    /// aiming at about eight readings per frame.
    fn due(&mut self) -> bool {
        self.calls += 1;
        if self.calls < self.stride || !self.watched() {
            return false;
        }
        self.calls = 0;
        let period = Duration::from_secs(1) / FRAMES_PER_S;
        let now = Instant::now();
        let since = now.duration_since(self.checked);
        self.checked = now;
        if since < period / 8 {
            self.stride = (self.stride * 2).min(1 << 16);
        } else if since > period / 4 {
            self.stride = (self.stride / 2).max(1);
        }
        if self.last.is_some_and(|t| now.duration_since(t) < period) {
            return false;
        }
        self.last = Some(now);
        true
    }

    /// The simulated robots' step, robot 0 first (one robot, or a team's every robot);
    /// dropped unless a frame is due.
    pub fn step(&mut self, robots: &[StepRecord]) {
        if self.due() {
            self.hub.live.send_replace(Some(robots.into()));
        }
    }

    /// The simulated robots' last step: always kept, so a page shows how a run ended.
    pub fn last_step(&mut self, robots: &[StepRecord]) {
        self.hub.live.send_replace(Some(robots.into()));
    }

    /// The real robot's step; dropped unless a frame is due.
    pub fn drive(&mut self, d: &DriveFrame) {
        if self.due() {
            self.hub.drive.send_replace(Some(*d));
        }
    }

    /// One more generation for the fitness curves (always kept).
    pub fn generation(&mut self, p: GenPoint) {
        self.hub.gens.send_modify(|v| v.push(p));
    }

    /// The episode of the current champion, to replay in the world: its frames, each
    /// every robot at one step (robot 0 first), from step 0.
    pub fn champion(&mut self, label: String, frames: Vec<Vec<StepRecord>>) {
        self.hub.champion.send_replace(Some(Arc::new(Champion { label, frames })));
    }
}

/// A team's steps gathered into frames: a team's episode shows its steps robot by robot
/// (`run_team_episode`), and a halted robot's not at all; a frame is every robot's latest
/// step, robot 0 first, so a halted robot stays where it stopped.
#[derive(Debug, Default)]
pub struct TeamSteps {
    /// Each robot's latest step, robot 0 first (empty until the start is shown).
    latest: Vec<StepRecord>,
    /// The step being shown.
    step: u64,
}

impl TeamSteps {
    /// Robot `i`'s step `r` (each robot's step 0 comes first, in order). The first step of
    /// a new step number completes the frame of the one before: `complete` is given it.
    pub fn observe(&mut self, i: usize, r: &StepRecord, complete: impl FnOnce(&[StepRecord])) {
        if r.step != self.step {
            complete(&self.latest);
            self.step = r.step;
        }
        match self.latest.get_mut(i) {
            Some(s) => s.clone_from(r),
            None => self.latest.push(r.clone()),
        }
    }

    /// The frame of the latest step (empty before any step): the last one, once the episode
    /// has ended.
    pub fn latest(&self) -> &[StepRecord] {
        &self.latest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses() {
        assert_eq!(parse_addr("").expect("empty"), "127.0.0.1:0".parse().expect("addr"));
        assert_eq!(parse_addr("0.0.0.0").expect("ip"), "0.0.0.0:0".parse().expect("addr"));
        assert_eq!(parse_addr("8080").expect("port"), "127.0.0.1:8080".parse().expect("addr"));
        assert_eq!(parse_addr("[::1]:9").expect("v6"), "[::1]:9".parse().expect("addr"));
        assert_eq!(parse_addr("::1").expect("v6 ip"), "[::1]:0".parse().expect("addr"));
        assert!(parse_addr("localhost:x").is_err());
    }

    #[test]
    fn a_team_frame_keeps_a_halted_robot_where_it_stopped() {
        let at = |step, x_mm| StepRecord {
            pose: crate::sim::Pose { x_mm, y_mm: 0.0, heading_rad: 0.0 },
            step,
            ..StepRecord::start(crate::sim::Pose { x_mm: 0.0, y_mm: 0.0, heading_rad: 0.0 }, [0; 8])
        };
        let mut team = TeamSteps::default();
        let mut frames: Vec<Vec<(u64, f64)>> = Vec::new();
        let mut keep = |f: &[StepRecord]| frames.push(f.iter().map(|r| (r.step, r.pose.x_mm)).collect());
        // Robot 1 halts after step 1: step 2 shows robot 0 alone.
        for (i, r) in [(0, at(0, 0.0)), (1, at(0, 10.0)), (0, at(1, 1.0)), (1, at(1, 11.0)), (0, at(2, 2.0))] {
            team.observe(i, &r, &mut keep);
        }
        keep(team.latest());
        assert_eq!(frames, [vec![(0, 0.0), (0, 10.0)], vec![(1, 1.0), (1, 11.0)], vec![(2, 2.0), (1, 11.0)]]);
    }
}
