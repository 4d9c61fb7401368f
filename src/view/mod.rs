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

pub use frame::{DriveFrame, GenPoint, RayCaster};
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
    /// The robot now (a simulated step).
    live: watch::Sender<Option<StepRecord>>,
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
    /// Its steps, from the start (step 0).
    records: Vec<StepRecord>,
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

    /// The simulated robot's step; dropped unless a frame is due.
    pub fn step(&mut self, r: &StepRecord) {
        if self.due() {
            self.hub.live.send_replace(Some(r.clone()));
        }
    }

    /// The simulated robot's last step: always kept, so a page shows how a run ended.
    pub fn last_step(&mut self, r: &StepRecord) {
        self.hub.live.send_replace(Some(r.clone()));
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

    /// The episode of the current champion, to replay in the world.
    pub fn champion(&mut self, label: String, records: Vec<StepRecord>) {
        self.hub.champion.send_replace(Some(Arc::new(Champion { label, records })));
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
}
