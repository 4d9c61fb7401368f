//! The live view in a real browser: headless Chromium (Debian's `chromium` and
//! `chromium-driver` packages) driven by chromedriver over WebDriver (plain HTTP + JSON).
//! In a 1280×900 window, it opens the view of a `sim` run in the maze and sees the drawn
//! robot move between frames, then of a `sim --robots 3` (three robots drawn, in three
//! colours, moving), then the view of an `evolve` (the fitness curves labelled with the
//! run's best) and of an `evolve --robots 2` (its champion replayed as a team of two), each
//! page within the window, keeping screenshots (`target/view-browser/sim.png`,
//! `sim-team.png`, `evolve.png`, `evolve-team.png`), then presses STOP on the view of a `drive`
//! against a fake robot on a pty: the fake receives `D,0,0`, drive exits as after Ctrl-C, and
//! the button says the run ended.
//!
//! Without chromium or chromedriver the test says so and passes, unless
//! `YAKS_BROWSER_TESTS=1` (set by `.ci/run`), which makes a missing browser a failure.
//! `CHROMIUM` and `CHROMEDRIVER` name other binaries.
#![cfg(feature = "cli")]

mod data_common;
mod khepera_common;
mod view_common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine;
use serde_json::{Value, json};

use khepera_common::{AVOIDER_NET, ChildGuard, fake_server, scratch, world_path};
use view_common::start_viewed;
use yaks::khepera::fake::Clock;

/// The element key of WebDriver's JSON.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

fn find(env: &str, names: &[&str]) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(env) {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).flat_map(|d| names.iter().map(move |n| d.join(n))).find(|p| p.is_file())
}

/// A free loopback port (bound, then released for chromedriver).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// A WebDriver session on a chromedriver of our own.
struct Browser {
    addr: SocketAddr,
    session: String,
    _driver: ChildGuard,
}

impl Browser {
    fn start(chromium: &Path, chromedriver: &Path) -> Self {
        let port = free_port();
        let driver = ChildGuard(
            Command::new(chromedriver)
                .arg(format!("--port={port}"))
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("start chromedriver"),
        );
        let addr: SocketAddr = format!("127.0.0.1:{port}").parse().expect("addr");
        let deadline = Instant::now() + Duration::from_secs(20);
        while TcpStream::connect(addr).is_err() {
            assert!(Instant::now() < deadline, "chromedriver does not listen on {addr}");
            std::thread::sleep(Duration::from_millis(50));
        }
        // Listening is not ready: wait for its status to say so.
        let mut b = Self { addr, session: String::new(), _driver: driver };
        while b.call("GET", "/status", None)["ready"] != Value::Bool(true) {
            assert!(Instant::now() < deadline, "chromedriver is not ready");
            std::thread::sleep(Duration::from_millis(50));
        }
        let caps = json!({"capabilities": {"alwaysMatch": {"goog:chromeOptions": {
            "binary": chromium.display().to_string(),
            "args": ["--headless", "--no-sandbox", "--disable-background-networking", "--disable-gpu",
                     "--disable-dev-shm-usage", "--window-size=1300,900"]
        }}}});
        let answer = b.call("POST", "/session", Some(&caps));
        b.session = answer["sessionId"].as_str().unwrap_or_else(|| panic!("no session: {answer}")).to_string();
        b
    }

    /// One WebDriver command; its `value`.
    fn call(&self, method: &str, path: &str, body: Option<&Value>) -> Value {
        let body = body.map(Value::to_string).unwrap_or_default();
        let mut s = TcpStream::connect(self.addr).expect("connect chromedriver");
        s.set_read_timeout(Some(Duration::from_secs(60))).expect("timeout");
        let req = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
            self.addr,
            body.len()
        );
        s.write_all(req.as_bytes()).expect("send");
        // chromedriver keeps the connection open: read the head, then Content-Length bytes
        // (written without a space: `Content-Length:251`).
        let mut answer = Vec::new();
        let mut buf = [0u8; 65536];
        let (head_len, length) = loop {
            let n = s.read(&mut buf).expect("read");
            assert!(n > 0, "{method} {path}: chromedriver hung up: {}", String::from_utf8_lossy(&answer));
            answer.extend_from_slice(&buf[..n]);
            if let Some(end) = answer.windows(4).position(|w| w == b"\r\n\r\n") {
                let head = String::from_utf8_lossy(&answer[..end]).to_string();
                let length = head
                    .lines()
                    .find_map(|l| l.split_once(':').filter(|(k, _)| k.trim().eq_ignore_ascii_case("content-length")))
                    .and_then(|(_, v)| v.trim().parse::<usize>().ok())
                    .expect("Content-Length");
                break (end + 4, length);
            }
        };
        while answer.len() < head_len + length {
            let n = s.read(&mut buf).expect("read");
            assert!(n > 0, "{method} {path}: a short answer");
            answer.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8_lossy(&answer);
        let json = String::from_utf8_lossy(&answer[head_len..head_len + length]);
        let v: Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{method} {path}: {e}: {text}"));
        if v["value"].get("error").is_some() {
            panic!("{method} {path}: {}", v["value"]);
        }
        v["value"].clone()
    }

    fn cmd(&self, method: &str, what: &str, body: Option<&Value>) -> Value {
        self.call(method, &format!("/session/{}/{what}", self.session), body)
    }

    fn open(&self, url: &str) {
        self.cmd("POST", "url", Some(&json!({ "url": url })));
    }

    fn script(&self, js: &str) -> Value {
        self.cmd("POST", "execute/sync", Some(&json!({ "script": js, "args": [] })))
    }

    /// Wait (60 s at most: the machine may be busy) until `js` returns true.
    fn wait_for(&self, js: &str, what: &str) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while self.script(js) != Value::Bool(true) {
            assert!(Instant::now() < deadline, "timed out waiting for {what}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Make the page's viewport `width` × `height` px (the window around it is larger).
    fn viewport(&self, width: i64, height: i64) {
        let inner = "return [window.innerWidth, window.innerHeight]";
        self.cmd("POST", "window/rect", Some(&json!({"width": width, "height": height})));
        let got = self.script(inner);
        let (w, h) = (got[0].as_i64().expect("innerWidth"), got[1].as_i64().expect("innerHeight"));
        self.cmd("POST", "window/rect", Some(&json!({"width": 2 * width - w, "height": 2 * height - h})));
        let got = self.script(inner);
        assert_eq!(got, json!([width, height]), "the viewport");
    }

    /// A screenshot of the page, as PNG bytes.
    fn screenshot(&self, path: &Path) {
        let b64 = self.cmd("GET", "screenshot", None);
        let bytes = base64::engine::general_purpose::STANDARD.decode(b64.as_str().expect("base64")).expect("decode");
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "a PNG");
        std::fs::create_dir_all(path.parent().expect("dir")).expect("artefact dir");
        std::fs::write(path, bytes).expect("write screenshot");
    }
}

impl Drop for Browser {
    /// End the session, which makes chromedriver quit Chromium (killing chromedriver alone
    /// would leave Chromium running): the request, then its answer's first bytes.
    fn drop(&mut self) {
        if self.session.is_empty() {
            return;
        }
        if let Ok(mut s) = TcpStream::connect(self.addr) {
            let _ = s.set_read_timeout(Some(Duration::from_secs(20)));
            let _ = write!(
                s,
                "DELETE /session/{} HTTP/1.1\r\nHost: {}\r\nContent-Length: 0\r\n\r\n",
                self.session, self.addr
            );
            let _ = s.read(&mut [0u8; 256]);
        }
    }
}

/// Where the screenshots are kept: `target/view-browser/`.
fn artefacts() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target").join("view-browser")
}

#[test]
fn the_browser_sees_the_robot_move_and_stop_stops_the_real_robot() {
    let (Some(chromium), Some(chromedriver)) =
        (find("CHROMIUM", &["chromium", "chromium-browser"]), find("CHROMEDRIVER", &["chromedriver"]))
    else {
        data_common::needs(
            "needs chromium and chromedriver (apt-get install chromium chromium-driver; with YAKS_BROWSER_TESTS=1 their absence fails)",
            std::env::var("YAKS_BROWSER_TESTS").as_deref() == Ok("1"),
        );
        return;
    };
    let browser = Browser::start(&chromium, &chromedriver);
    browser.viewport(1280, 900);

    // sim: the drawn robot moves between frames.
    let dir = scratch("browser");
    let world = world_path("maze.world").display().to_string();
    let mut sim = start_viewed(&["sim", &world, "--steps", "600", "--realtime", "--view"], &dir);
    browser.open(&sim.view.url);
    browser.wait_for("return document.getElementById('status').textContent === 'live'", "the WebSocket");
    let transform = "return document.getElementById('robot').getAttribute('transform')";
    let at_origin = browser.script(transform);
    browser.wait_for(
        &format!("return document.getElementById('robot').getAttribute('transform') !== {at_origin}"),
        "a frame",
    );
    let first = browser.script(transform);
    std::thread::sleep(Duration::from_millis(700));
    let second = browser.script(transform);
    assert!(first.as_str().is_some_and(|t| t.starts_with("translate(")), "{first}");
    assert_ne!(first, second, "the robot's drawn position changes between frames");
    let readout = browser.script("return document.getElementById('readout').textContent");
    assert!(readout.as_str().is_some_and(|t| t.starts_with("step ")), "{readout}");
    fits_the_window(&browser, "sim", "body");
    browser.screenshot(&artefacts().join("sim.png"));
    let _ = sim.child.0.kill();

    // sim --robots 3: three robots drawn, each in its colour, moving; the lone robot hidden.
    let mut team = start_viewed(&["sim", &world, "--robots", "3", "--steps", "600", "--realtime", "--view"], &dir);
    browser.open(&team.view.url);
    browser.wait_for(&format!("return {DRAWN_ROBOTS}[0] === 3"), "3 robots drawn");
    let drawn = browser.script(&format!("return {DRAWN_ROBOTS}"));
    assert_eq!(drawn[1], 3, "each robot in a colour of its own: {drawn}");
    let hidden = browser.script("return document.getElementById('robot').getAttribute('visibility')");
    assert_eq!(hidden.as_str(), Some("hidden"), "the lone robot is not drawn over the team");
    let bodies = format!("return {DRAWN_ROBOTS}[2]");
    let first = browser.script(&bodies);
    std::thread::sleep(Duration::from_millis(700));
    assert_ne!(first, browser.script(&bodies), "the team moves between frames");
    let readout = browser.script("return document.getElementById('readout').textContent");
    assert!(readout.as_str().is_some_and(|t| t.starts_with("3 robots, step ")), "{readout}");
    fits_the_window(&browser, "sim --robots 3", "team");
    browser.screenshot(&artefacts().join("sim-team.png"));
    let _ = team.child.0.kill();

    // evolve: the world, readings and fitness curves all in the window; the curves' label
    // is the best fitness of the run.
    let evolve_world = world_path("avoid-walls.world").display().to_string();
    let mut evolve = start_viewed(
        &[
            "evolve",
            &evolve_world,
            "--population",
            "12",
            "--generations",
            "8",
            "--steps",
            "60",
            "--out",
            "ev",
            "--view",
        ],
        &dir,
    );
    browser.open(&evolve.view.url);
    browser.wait_for("return document.getElementById('status').textContent.indexOf('disconnected') === 0", "the end");
    let status = evolve.child.wait_timeout(Duration::from_secs(60)).expect("evolve ends");
    assert!(status.success(), "{}", evolve.stderr());
    let log = std::fs::read_to_string(dir.join("ev").join("log.csv")).expect("log.csv");
    let best = log.lines().skip(1).filter_map(|l| l.split(',').nth(1)?.parse::<f64>().ok()).fold(f64::MIN, f64::max);
    let label = browser.script("return document.getElementById('fit-top').textContent");
    assert_eq!(label.as_str(), Some(format!("best {best:.4}").as_str()), "{log}");
    fits_the_window(&browser, "evolve", "body");
    let fitness_bottom = browser.script("return document.getElementById('fit-readout').getBoundingClientRect().bottom");
    assert!(
        fitness_bottom.as_f64().is_some_and(|b| b > 0.0 && b <= 900.0),
        "fitness below the window: {fitness_bottom}"
    );
    browser.screenshot(&artefacts().join("evolve.png"));

    // evolve --robots 2: the best network is replayed as the team it was evaluated as.
    let mut evolve = start_viewed(
        &[
            "evolve",
            &evolve_world,
            "--robots",
            "2",
            "--population",
            "8",
            "--generations",
            "3",
            "--steps",
            "60",
            "--out",
            "ev-team",
            "--view",
        ],
        &dir,
    );
    browser.open(&evolve.view.url);
    browser.wait_for(&format!("return {DRAWN_ROBOTS}[0] === 2"), "the replayed team of 2");
    let status = evolve.child.wait_timeout(Duration::from_secs(60)).expect("evolve ends");
    assert!(status.success(), "{}", evolve.stderr());
    let readout = browser.script("return document.getElementById('readout').textContent");
    assert!(readout.as_str().is_some_and(|t| t.starts_with("best network: ") && t.contains("2 robots")), "{readout}");
    fits_the_window(&browser, "evolve --robots 2", "team");
    browser.screenshot(&artefacts().join("evolve-team.png"));

    // drive against a fake robot: STOP.
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let server = fake_server(Clock::RealTime, "");
    let mut drive = start_viewed(&["drive", "--port", server.pty_path(), "avoid.net", "--view"], &dir);
    browser.open(&drive.view.url);
    browser
        .wait_for("return document.getElementById('readout').textContent.indexOf('speeds sent') >= 0", "a drive frame");
    browser.screenshot(&artefacts().join("drive.png"));
    assert!(!server.received().iter().any(|l| l == "D,0,0"), "not stopped yet: {:?}", server.received());
    let stop = browser.cmd("POST", "element", Some(&json!({"using": "css selector", "value": "#stop"})));
    let id = stop[ELEMENT].as_str().expect("the STOP button").to_string();
    browser.cmd("POST", &format!("element/{id}/click"), Some(&json!({})));
    let status = drive.child.wait_timeout(Duration::from_secs(10)).expect("drive ends after STOP");
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(status.code(), Some(130), "as after Ctrl-C: {}", drive.stderr());
    assert!(drive.stdout().contains("motors:      stopped (D,0,0 acknowledged)"));
    browser.wait_for(
        "return document.getElementById('status').textContent.indexOf('stopped') === 0",
        "the page to say so",
    );
    // The button no longer says the robot is stopping.
    let button = browser.script("var b = document.getElementById('stop'); return [b.textContent, b.disabled]");
    assert_eq!(button, json!(["STOPPED: RUN ENDED", true]));
}

/// What the page draws of a team: `[robots drawn, colours used, the bodies' path data]` (a
/// robot is a circle, one `M` in its colour's body path).
const DRAWN_ROBOTS: &str = "(function () { var n = 0, c = 0, d = ''; \
     document.querySelectorAll('#team .team-body').forEach(function (p) { \
       var k = (p.getAttribute('d').match(/M/g) || []).length; n += k; c += k > 0 ? 1 : 0; d += p.getAttribute('d'); }); \
     return [n, c, d]; })()";

/// At 1280×900 the page needs no scrolling (world, readings and curves side by side), and the
/// robot (the element `robot`: `body`, or a team's layer `team`), once drawn, lies within the
/// world's picture and the window.
fn fits_the_window(browser: &Browser, page: &str, robot: &str) {
    let sizes = browser.script(
        "var e = document.documentElement; return [e.scrollHeight, window.innerHeight, e.scrollWidth, window.innerWidth]",
    );
    let v: Vec<f64> = sizes.as_array().expect("sizes").iter().filter_map(Value::as_f64).collect();
    assert!(v[0] <= v[1] && v[2] <= v[3], "{page}: the page is larger than the window: {sizes}");
    let panel = browser.script(
        "var p = document.getElementById('panel'); return [p.scrollWidth, p.clientWidth, p.scrollHeight, p.clientHeight]",
    );
    let p: Vec<f64> = panel.as_array().expect("sizes").iter().filter_map(Value::as_f64).collect();
    assert!(p[0] <= p[1] && p[2] <= p[3], "{page}: the panel's content does not fit it: {panel}");
    let inside = browser.script(&format!(
        "var r = document.getElementById('{robot}').getBoundingClientRect(); \
         var w = document.querySelector('#view svg').getBoundingClientRect(); \
         return r.width > 0 && r.left >= w.left && r.right <= w.right && r.top >= w.top && r.bottom <= w.bottom \
           && w.bottom <= window.innerHeight && w.right <= window.innerWidth"
    ));
    assert_eq!(inside, Value::Bool(true), "{page}: the robot or the world is cut off");
}
