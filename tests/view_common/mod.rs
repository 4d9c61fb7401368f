//! Helpers of the live-view tests: a command started with `--view` and its printed address,
//! plain HTTP requests, and a minimal WebSocket client (handshake, one masked text frame out,
//! unmasked frames in), all over std's TcpStream.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::khepera_common::ChildGuard;

/// A command's printed view address, split up.
#[derive(Debug, Clone)]
pub struct ViewUrl {
    /// The whole URL, as printed.
    pub url: String,
    /// Host and port.
    pub addr: SocketAddr,
    /// The token.
    pub token: String,
}

/// A running command with `--view`: the child, its address, and its standard error so far.
pub struct Viewed {
    pub child: ChildGuard,
    pub view: ViewUrl,
    pub stderr: Arc<Mutex<String>>,
    /// The thread collecting standard error: it ends when the child's standard error closes.
    reader: Option<std::thread::JoinHandle<()>>,
}

impl Viewed {
    /// Standard error so far; all of it once the child has exited (the collecting thread is
    /// waited for, so the last lines written before the exit are never missed).
    pub fn stderr(&mut self) -> String {
        if matches!(self.child.0.try_wait(), Ok(Some(_)))
            && let Some(reader) = self.reader.take()
        {
            let _ = reader.join();
        }
        self.stderr.lock().expect("stderr").clone()
    }

    /// Standard output, once the child has exited.
    pub fn stdout(&mut self) -> String {
        let mut out = String::new();
        if let Some(mut s) = self.child.0.stdout.take() {
            s.read_to_string(&mut out).expect("stdout");
        }
        out
    }
}

/// Start `yaks-rs ARGS` in `dir` and wait (10 s at most) for its `view: URL` line on
/// standard error; the rest of standard error is collected as it comes.
pub fn start_viewed(args: &[&str], dir: &Path) -> Viewed {
    let mut child = ChildGuard(
        Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
            .args(args)
            .current_dir(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn"),
    );
    let stderr = child.0.stderr.take().expect("stderr");
    let collected = Arc::new(Mutex::new(String::new()));
    let (tx, rx) = std::sync::mpsc::channel();
    let reader;
    {
        let collected = collected.clone();
        reader = std::thread::spawn(move || {
            let mut sent = false;
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                collected.lock().expect("stderr").push_str(&format!("{line}\n"));
                if !sent && let Some(url) = line.strip_prefix("view: ") {
                    let _ = tx.send(url.to_string());
                    sent = true;
                }
            }
        });
    }
    let url = rx
        .recv_timeout(Duration::from_secs(20))
        .unwrap_or_else(|_| panic!("no `view: URL` line on standard error: {}", collected.lock().expect("stderr")));
    Viewed { child, view: parse_url(&url), stderr: collected, reader: Some(reader) }
}

/// `http://HOST:PORT/?token=T` split up.
pub fn parse_url(url: &str) -> ViewUrl {
    let rest = url.strip_prefix("http://").expect("http://");
    let (host, query) = rest.split_once("/?token=").expect("/?token=");
    ViewUrl { url: url.to_string(), addr: host.parse().expect("host:port"), token: query.to_string() }
}

/// One HTTP/1.0 request (so the answer is neither chunked nor kept alive): its status and body.
pub fn http(addr: SocketAddr, method: &str, path: &str, headers: &[(&str, &str)]) -> (u16, String) {
    let (status, _, body) = http_with_head(addr, method, path, headers);
    (status, body)
}

/// [`http`], with the answer's head (status line and headers) too. The request's `Host` is
/// `addr` unless `headers` has one.
pub fn http_with_head(addr: SocketAddr, method: &str, path: &str, headers: &[(&str, &str)]) -> (u16, String, String) {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    let mut req = format!("{method} {path} HTTP/1.0\r\nContent-Length: 0\r\n");
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        req.push_str(&format!("Host: {addr}\r\n"));
    }
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    s.write_all(req.as_bytes()).expect("send");
    let mut answer = Vec::new();
    let _ = s.read_to_end(&mut answer);
    let text = String::from_utf8_lossy(&answer).to_string();
    let status = text.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let (head, body) = text.split_once("\r\n\r\n").map_or((text.as_str(), ""), |(h, b)| (h, b));
    (status, head.to_string(), body.to_string())
}

/// The value of header `name` in an answer's head (`None` without it).
pub fn header<'a>(head: &'a str, name: &str) -> Option<&'a str> {
    head.lines()
        .find_map(|l| l.split_once(':').filter(|(k, _)| k.trim().eq_ignore_ascii_case(name)).map(|(_, v)| v.trim()))
}

/// A WebSocket opened on `path`, with `origin` as its `Origin` header if any: the stream
/// once upgraded, else the status the server answered.
pub fn ws_connect(addr: SocketAddr, path: &str, origin: Option<&str>) -> Result<TcpStream, u16> {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    let mut req = format!(
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n\
         Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
    );
    if let Some(o) = origin {
        req.push_str(&format!("Origin: {o}\r\n"));
    }
    req.push_str("\r\n");
    s.write_all(req.as_bytes()).expect("send");
    // The answer's head, byte by byte so no frame is read with it.
    let mut head = Vec::new();
    let mut b = [0u8; 1];
    while !head.ends_with(b"\r\n\r\n") {
        match s.read(&mut b) {
            Ok(1) => head.push(b[0]),
            _ => break,
        }
    }
    let text = String::from_utf8_lossy(&head);
    let status: u16 = text.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    if status == 101 { Ok(s) } else { Err(status) }
}

/// Send one text message (masked, as a client must).
pub fn ws_send_text(s: &mut TcpStream, text: &str) {
    let payload = text.as_bytes();
    assert!(payload.len() < 126, "short messages only");
    let mask = [0x5a, 0x17, 0xc3, 0x81];
    let mut frame = vec![0x81, 0x80 | payload.len() as u8];
    frame.extend_from_slice(&mask);
    frame.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
    s.write_all(&frame).expect("send frame");
}

/// The next text message from the server (`None` once it closes).
pub fn ws_read_text(s: &mut TcpStream) -> Option<String> {
    loop {
        let mut h = [0u8; 2];
        s.read_exact(&mut h).ok()?;
        let len = match h[1] & 0x7f {
            126 => {
                let mut l = [0u8; 2];
                s.read_exact(&mut l).ok()?;
                u64::from(u16::from_be_bytes(l))
            }
            127 => {
                let mut l = [0u8; 8];
                s.read_exact(&mut l).ok()?;
                u64::from_be_bytes(l)
            }
            n => u64::from(n),
        };
        let mut payload = vec![0u8; usize::try_from(len).ok()?];
        s.read_exact(&mut payload).ok()?;
        match h[0] & 0x0f {
            0x1 => return String::from_utf8(payload).ok(),
            0x8 => return None,
            _ => continue,
        }
    }
}
