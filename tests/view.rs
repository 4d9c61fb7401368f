//! The live view (`--view`) end to end, real processes over real sockets: the token, the
//! Origin check, STOP on `drive` (over HTTP and over the WebSocket) reaching a fake robot on
//! a pty as `D,0,0`, frames streamed, and results the same with or without a view.
#![cfg(feature = "cli")]

mod khepera_common;
mod view_common;

use std::time::{Duration, Instant};

use khepera_common::{AVOIDER_NET, fake_server, scratch, world_path};
use view_common::{Viewed, header, http, http_with_head, start_viewed, ws_connect, ws_read_text, ws_send_text};
use yaks::khepera::fake::{Clock, FakeServer};

/// `drive --view` against a fake robot on a pty, driving (10 motion commands received).
fn driving_with_view(name: &str) -> (FakeServer, Viewed) {
    let dir = scratch(name);
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let server = fake_server(Clock::RealTime, "");
    let viewed = start_viewed(&["drive", "--port", server.pty_path(), "avoid.net", "--view"], &dir);
    let moving = |log: &[String]| log.iter().filter(|l| l.starts_with("D,") && *l != "D,0,0").count() >= 10;
    assert!(server.wait_for(Duration::from_secs(10), moving), "drive did not drive: {:?}", server.received());
    (server, viewed)
}

/// The number of `D,0,0` the fake received.
fn stops(server: &FakeServer) -> usize {
    server.received().iter().filter(|l| *l == "D,0,0").count()
}

/// STOPped: drive exits as after Ctrl-C (130), the fake's last command is `D,0,0`, its
/// wheels are still, and both outputs say what happened.
fn stopped_by_the_view(server: &FakeServer, viewed: &mut Viewed) {
    let status = viewed.child.wait_timeout(Duration::from_secs(5)).expect("drive exits within 5 s of STOP");
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(server.speeds(), (0, 0));
    let out = viewed.stdout();
    let err = viewed.stderr();
    assert_eq!(status.code(), Some(130), "{status:?}: {out}{err}");
    assert!(out.contains("motors:      stopped (D,0,0 acknowledged)"), "{out}");
    assert!(err.contains("STOP (live view): stopping the robot"), "{err}");
    assert!(err.contains("stopped by STOP in the live view"), "{err}");
}

#[test]
fn requests_without_the_token_get_403_and_change_nothing_then_stop_over_http_stops_the_motors() {
    let (server, mut viewed) = driving_with_view("token");
    let (addr, token) = (viewed.view.addr, viewed.view.token.clone());
    let before = stops(&server);
    let wrong = format!("{}0", &token[1..]);
    for (method, path) in [
        ("GET", "/".to_string()),
        ("GET", "/ws".to_string()),
        ("POST", "/stop".to_string()),
        ("POST", format!("/stop?token={wrong}")),
        ("POST", format!("/stop?token={}", &token[..16])),
        ("GET", "/nothing".to_string()),
    ] {
        let (status, body) = http(addr, method, &path, &[]);
        assert_eq!(status, 403, "{method} {path}: {body}");
    }
    // A page of another site posting STOP with the token it cannot know, or even with it.
    let (status, _) = http(addr, "POST", &format!("/stop?token={token}"), &[("Origin", "http://evil.example")]);
    assert_eq!(status, 403);
    // Nothing changed: still driving, no stop sent.
    let driven = server.received().len();
    std::thread::sleep(Duration::from_millis(500));
    assert!(viewed.child.0.try_wait().expect("try_wait").is_none(), "drive ended: {}", viewed.stderr());
    assert_eq!(stops(&server), before, "{:?}", server.received());
    assert!(server.received().len() > driven, "drive kept driving");
    // The page itself, with the token: served, with its STOP.
    let (status, page) = http(addr, "GET", &format!("/?token={token}"), &[]);
    assert_eq!(status, 200);
    assert!(page.contains("id=\"stop\"") && page.contains("<svg"), "{page}");

    let (status, body) = http(addr, "POST", &format!("/stop?token={token}"), &[]);
    assert_eq!((status, body.as_str()), (200, "stopping\n"));
    stopped_by_the_view(&server, &mut viewed);
}

#[test]
fn stop_over_the_websocket_stops_the_motors_and_a_foreign_origin_is_refused() {
    let (server, mut viewed) = driving_with_view("ws-stop");
    let (addr, token) = (viewed.view.addr, viewed.view.token.clone());
    let path = format!("/ws?token={token}");
    assert_eq!(ws_connect(addr, &path, Some("http://evil.example")).err(), Some(403));
    assert_eq!(ws_connect(addr, &path, Some("null")).err(), Some(403));
    assert_eq!(ws_connect(addr, "/ws", Some(&format!("http://{addr}"))).err(), Some(403), "no token");
    let mut ws = ws_connect(addr, &path, Some(&format!("http://{addr}"))).expect("the page's own origin is let in");
    // The real robot's steps stream in.
    let first = ws_read_text(&mut ws).expect("a frame");
    assert!(first.starts_with("{\"type\":\"drive\",\"step\":") && first.contains("\"late\":"), "{first}");
    // A message without the token does nothing.
    ws_send_text(&mut ws, "stop");
    ws_send_text(&mut ws, &format!("stop {}", &token[..31]));
    std::thread::sleep(Duration::from_millis(400));
    assert!(viewed.child.0.try_wait().expect("try_wait").is_none(), "drive ended: {}", viewed.stderr());
    assert_eq!(server.received().last().map(String::as_str).filter(|l| *l == "D,0,0"), None);

    ws_send_text(&mut ws, &format!("stop {token}"));
    let mut acknowledged = false;
    while let Some(m) = ws_read_text(&mut ws) {
        if m == "{\"type\":\"stopping\"}" {
            acknowledged = true;
            break;
        }
    }
    assert!(acknowledged, "the view answers STOP");
    stopped_by_the_view(&server, &mut viewed);
}

/// Read live frames from a view until `enough` of them (or the end of the run); returns them.
fn frames(addr: std::net::SocketAddr, token: &str, enough: usize) -> Vec<String> {
    let mut ws = ws_connect(addr, &format!("/ws?token={token}"), Some(&format!("http://{addr}"))).expect("ws");
    let mut got = Vec::new();
    while got.len() < enough {
        match ws_read_text(&mut ws) {
            Some(m) => got.push(m),
            None => break,
        }
    }
    got
}

/// `sim --view --realtime` with a page watching writes the same trajectory and prints the
/// same results as `sim` alone; the page gets the robot with its rays.
#[test]
fn a_watched_sim_gives_the_same_results_and_streams_the_robot() {
    let dir = scratch("sim-same");
    let world = world_path("avoid-walls.world").display().to_string();
    let common = ["sim", world.as_str(), "--start", "2", "--seed", "7", "--steps", "15"];
    let plain = std::process::Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(common)
        .args(["--trajectory", "plain.csv"])
        .current_dir(&dir)
        .output()
        .expect("sim");
    assert!(plain.status.success());
    let mut viewed =
        start_viewed(&[&common[..], &["--trajectory", "viewed.csv", "--view", "--realtime"]].concat(), &dir);
    let began = Instant::now();
    let got = frames(viewed.view.addr, &viewed.view.token, 5);
    let status = viewed.child.wait_timeout(Duration::from_secs(20)).expect("sim ends");
    assert!(status.success(), "{}", viewed.stderr());
    assert!(began.elapsed() >= Duration::from_millis(1000), "--realtime: 15 steps take 1.5 s");
    assert_eq!(got.len(), 5, "{got:?}");
    let steps: Vec<&str> = got.iter().filter_map(|m| m.split("\"step\":").nth(1)?.split(',').next()).collect();
    assert!(got.iter().all(|m| m.starts_with("{\"type\":\"live\"") && m.contains("\"rays\":[")), "{got:?}");
    assert!(steps.windows(2).all(|w| w[0] != w[1]), "the robot moves on: {steps:?}");

    let read = |name: &str| std::fs::read_to_string(dir.join(name)).expect("trajectory");
    assert_eq!(read("plain.csv"), read("viewed.csv"));
    let results = |out: &str| {
        out.lines()
            .filter(|l| !l.starts_with("time:") && !l.starts_with("trajectory:"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(results(&String::from_utf8_lossy(&plain.stdout)), results(&viewed.stdout()));
}

/// `sim --robots 3 --view --realtime` streams the whole team (robot 0 as `now`, every robot
/// in `team`) at 100 ms a step, as a lone robot's; `run --robots 2 --view` its team of two.
#[test]
fn a_watched_team_streams_every_robot_at_the_robots_pace() {
    let dir = scratch("team");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path("avoid-walls.world").display().to_string();
    for (command, robots) in [
        (vec!["sim", &world, "--robots", "3", "--steps", "12"], 3),
        (vec!["run", &world, "avoid.net", "--robots", "2", "--steps", "12"], 2),
    ] {
        let mut viewed = start_viewed(&[&command[..], &["--view", "--realtime"]].concat(), &dir);
        let began = Instant::now();
        let got = frames(viewed.view.addr, &viewed.view.token, 3);
        let status = viewed.child.wait_timeout(Duration::from_secs(20)).expect("the run ends");
        assert!(status.success(), "{}", viewed.stderr());
        assert!(began.elapsed() >= Duration::from_millis(1000), "{}: --realtime: 12 steps take 1.2 s", command[0]);
        assert_eq!(got.len(), 3, "{got:?}");
        for m in &got {
            let v: serde_json::Value = serde_json::from_str(m).expect("JSON");
            let team = v["team"]["robots"].as_array().unwrap_or_else(|| panic!("no team: {m}"));
            assert_eq!((v["type"].as_str(), team.len()), (Some("live"), robots), "{m}");
            let x = v["now"]["x"].as_f64().expect("x");
            assert!((team[0][0].as_f64().expect("x") - x).abs() < 0.06, "robot 0 is `now`: {m}");
            assert!(team.iter().all(|r| r.as_array().is_some_and(|r| r.len() == 6)), "each with rays: {m}");
        }
    }
}

/// `evolve --view` with a page watching (so the best network is replayed for it) writes the
/// same networks, checkpoint and log (but for the timing column) as `evolve` alone.
#[test]
fn a_watched_evolution_gives_the_same_run_and_streams_fitness_and_the_champion() {
    let dir = scratch("evolve-same");
    let world = world_path("avoid-walls.world").display().to_string();
    let common =
        ["evolve", world.as_str(), "--population", "12", "--generations", "6", "--steps", "60", "--threads", "2"];
    let plain = std::process::Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(common)
        .args(["--out", "plain"])
        .current_dir(&dir)
        .output()
        .expect("evolve");
    assert!(plain.status.success(), "{}", String::from_utf8_lossy(&plain.stderr));
    let mut viewed = start_viewed(&[&common[..], &["--out", "viewed", "--view"]].concat(), &dir);
    let got = frames(viewed.view.addr, &viewed.view.token, usize::MAX);
    let status = viewed.child.wait_timeout(Duration::from_secs(60)).expect("evolve ends");
    assert!(status.success(), "{}", viewed.stderr());
    assert!(got.iter().any(|m| m.starts_with("{\"type\":\"gens\",\"rows\":[[")), "{got:?}");
    assert!(got.iter().any(|m| m.starts_with("{\"type\":\"replay\"") && m.contains("\"rays\":[")), "{got:?}");

    for file in ["best.net", "last.net", "checkpoint", "config"] {
        let a = std::fs::read(dir.join("plain").join(file)).expect(file);
        let b = std::fs::read(dir.join("viewed").join(file)).expect(file);
        assert!(a == b, "{file} differs");
    }
    // log.csv: the same but for `seconds` (column 7).
    let log = |d: &str| {
        std::fs::read_to_string(dir.join(d).join("log.csv"))
            .expect("log")
            .lines()
            .map(|l| l.split(',').enumerate().filter(|(i, _)| *i != 6).map(|(_, f)| f).collect::<Vec<_>>().join(","))
            .collect::<Vec<_>>()
    };
    assert_eq!(log("plain"), log("viewed"));
}

#[test]
fn an_address_that_is_not_loopback_is_warned_about_and_a_bad_one_is_bad_input() {
    let dir = scratch("addr");
    let world = world_path("avoid-walls.world").display().to_string();
    let mut viewed = start_viewed(&["sim", &world, "--steps", "5", "--view=0.0.0.0"], &dir);
    let status = viewed.child.wait_timeout(Duration::from_secs(20)).expect("sim ends");
    assert!(status.success());
    std::thread::sleep(Duration::from_millis(100));
    // The port it listens on, not the 0 asked for.
    let listening = format!("warning: the live view listens on 0.0.0.0:{},", viewed.view.addr.port());
    assert!(viewed.view.addr.port() != 0 && viewed.stderr().contains(&listening), "{}", viewed.stderr());
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(["sim", &world, "--view=nowhere:1"])
        .output()
        .expect("sim");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("error: --view: `nowhere:1` is not an address"));
}

/// `run --view` and `fake-khepera --view` serve their page too (the fake's first stdout line
/// is still its pty path).
#[test]
fn run_and_fake_khepera_serve_a_view() {
    let dir = scratch("run-fake");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path("avoid-walls.world").display().to_string();
    let mut run = start_viewed(&["run", &world, "avoid.net", "--steps", "20", "--view"], &dir);
    let status = run.child.wait_timeout(Duration::from_secs(20)).expect("run ends");
    assert!(status.success(), "{}", run.stderr());
    assert!(run.stdout().contains("fitness:"));

    let mut fake = start_viewed(&["fake-khepera", "--world", &world, "--view"], &dir);
    let (status, page) = http(fake.view.addr, "GET", &format!("/?token={}", fake.view.token), &[]);
    assert_eq!(status, 200);
    assert!(page.contains("fake-khepera: ") && page.contains("id=\"robot\"") && !page.contains("id=\"stop\""));
    let mut first = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(fake.child.0.stdout.as_mut().expect("stdout")),
        &mut first,
    )
    .expect("first line");
    assert!(first.starts_with("/dev/pts/"), "{first}");
}

/// Every answer forbids inline and foreign script and framing, sends no referrer (the token
/// is in the address) and no sniffing; the page's script, style and icon need no token; and
/// on loopback a request for another host name (DNS rebinding) is refused.
#[test]
fn answers_carry_security_headers_and_a_foreign_host_is_refused() {
    let dir = scratch("headers");
    let world = world_path("avoid-walls.world").display().to_string();
    let viewed = start_viewed(&["sim", &world, "--steps", "300", "--realtime", "--view"], &dir);
    let (addr, token) = (viewed.view.addr, viewed.view.token.clone());
    let page = format!("/?token={token}");
    for path in [page.as_str(), "/app.js", "/style.css", "/nothing"] {
        let (status, head, body) = http_with_head(addr, "GET", path, &[]);
        assert_eq!(status, if path == "/nothing" { 403 } else { 200 }, "{path}: {head}");
        let csp = header(&head, "Content-Security-Policy").unwrap_or_else(|| panic!("{path}: no CSP: {head}"));
        for rule in ["script-src 'self'", "style-src 'self'", "frame-ancestors 'none'", "default-src 'none'"] {
            assert!(csp.contains(rule), "{path}: {csp}");
        }
        assert!(!csp.contains("unsafe"), "{csp}");
        assert_eq!(header(&head, "Referrer-Policy"), Some("no-referrer"), "{path}");
        assert_eq!(header(&head, "X-Content-Type-Options"), Some("nosniff"), "{path}");
        if path == "/app.js" {
            assert!(header(&head, "Content-Type").is_some_and(|t| t.starts_with("text/javascript")), "{head}");
            assert!(body.contains("new WebSocket("), "{body}");
        }
        if path == "/style.css" {
            assert!(header(&head, "Content-Type").is_some_and(|t| t.starts_with("text/css")), "{head}");
            assert!(body.contains("#panel"), "{body}");
        }
    }
    // A browser asks for the icon without the token: no icon, and no 403 in its console.
    assert_eq!(http(addr, "GET", "/favicon.ico", &[]).0, 204);
    // The names of loopback pass, with the port; any other name is refused, token or not.
    let port = addr.port();
    for host in [format!("localhost:{port}"), format!("127.0.0.1:{port}"), format!("LOCALHOST:{port}")] {
        assert_eq!(http(addr, "GET", &page, &[("Host", &host)]).0, 200, "{host}");
    }
    for host in [format!("evil.example:{port}"), "evil.example".to_string(), format!("localhost:{}", port ^ 1)] {
        for path in [page.as_str(), "/app.js", "/favicon.ico"] {
            let (status, body) = http(addr, "GET", path, &[("Host", &host)]);
            assert_eq!(status, 403, "{host} {path}: {body}");
        }
    }
    let origin = format!("http://evil.example:{port}");
    let upgrade = [
        ("Host", &origin[7..]),
        ("Origin", origin.as_str()),
        ("Connection", "Upgrade"),
        ("Upgrade", "websocket"),
        ("Sec-WebSocket-Version", "13"),
        ("Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="),
    ];
    assert_eq!(http(addr, "GET", &format!("/ws?token={token}"), &upgrade).0, 403, "a WebSocket for another host");
}

/// The readings in a frame: its `"ir":[...]`.
fn frame_ir(frame: &str) -> Vec<u16> {
    let list = frame.split("\"ir\":[").nth(1).and_then(|r| r.split(']').next()).unwrap_or_else(|| panic!("{frame}"));
    list.split(',').map(|v| v.trim().parse().expect("a reading")).collect()
}

/// `fake-khepera --view` in real-time mode shows the readings its host reads (each `N` reads
/// afresh, with noise of its own), not the start's.
#[test]
fn a_real_time_fake_shows_the_readings_it_answers() {
    use std::io::{BufRead, Write};
    let dir = scratch("fake-readings");
    let world = world_path("avoid-walls.world").display().to_string();
    // Start 0 is 70 mm from a wall: the readings are not all 0.
    let mut fake =
        start_viewed(&["fake-khepera", "--world", &world, "--start", "0", "--tcp", "127.0.0.1:0", "--view"], &dir);
    let mut first = String::new();
    std::io::BufReader::new(fake.child.0.stdout.as_mut().expect("stdout")).read_line(&mut first).expect("first line");
    let tcp = first.split(" tcp:").nth(1).unwrap_or_else(|| panic!("{first}")).trim().to_string();
    let (addr, token) = (fake.view.addr, fake.view.token.clone());
    let mut ws = ws_connect(addr, &format!("/ws?token={token}"), Some(&format!("http://{addr}"))).expect("ws");
    let host = std::net::TcpStream::connect(&tcp).expect("connect to the fake");
    host.set_read_timeout(Some(Duration::from_secs(5))).expect("timeout");
    let mut replies = std::io::BufReader::new(host.try_clone().expect("clone"));
    let mut readings = Vec::new();
    for _ in 0..4 {
        // Slower than the view's frame rate, so each command's frame is sent.
        std::thread::sleep(Duration::from_millis(80));
        (&host).write_all(b"N\n").expect("send N");
        let mut reply = String::new();
        replies.read_line(&mut reply).expect("reply");
        let read: Vec<u16> = reply
            .trim()
            .strip_prefix("n,")
            .unwrap_or_else(|| panic!("{reply}"))
            .split(',')
            .map(|v| v.parse().expect("raw"))
            .collect();
        let frame = ws_read_text(&mut ws).expect("a frame");
        assert_eq!(frame_ir(&frame), read, "the page shows what N answered: {frame}");
        readings.push(read);
    }
    assert!(readings.iter().any(|r| r.iter().any(|&v| v > 0)), "{readings:?}");
    assert!(readings.windows(2).any(|w| w[0] != w[1]), "fresh noise at every N: {readings:?}");
}
