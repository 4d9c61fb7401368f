//! The HTTP and WebSocket server of the live view: axum on a current-thread tokio runtime,
//! on a thread of its own, so the command's code never runs on it nor waits for it.
//!
//! Every answer carries a `Content-Security-Policy` that lets the page run only its own
//! script and style and connect only to its own server, and may not be framed, with
//! `Referrer-Policy: no-referrer` (the token is in the page's address) and
//! `X-Content-Type-Options: nosniff`. Bound to a loopback address, the server answers only
//! requests whose `Host` is that address (`127.0.0.1:PORT`, `[::1]:PORT`, `localhost:PORT`):
//! a page of another site whose name it points at 127.0.0.1 (DNS rebinding) gets 403.
//!
//! `GET /style.css`, `GET /app.js` (the page's style and script, the same for every run)
//! and `GET /favicon.ico` (204, no icon) need no token. Every other route is behind the
//! token check (403 without the token, whatever the path):
//! * `GET /?token=T`: the page;
//! * `GET /ws?token=T`: the frames (WebSocket; refused with 403 when `Origin` is not the
//!   page's own origin, `http://` + the request's `Host`);
//! * `POST /stop?token=T`: STOP (404 when the command has none; 403 for a foreign `Origin`).
//!   On the WebSocket, the text message `stop T` does the same.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::Ordering;

use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Request, State as Extract};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{Next, from_fn_with_state};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};

use super::frame::{RayCaster, drive_json, gens_json, live_json, replay_json, stopping_json};
use super::page::{APP_JS, style_css};
use super::{Hub, Page, StopAction};

/// The page may run its own script and style only, connect to its own server only (its
/// WebSocket), show its own images, and may not be put in a frame.
const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; \
     connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// A fresh random token: 128 bits from the operating system's generator (through rand's
/// thread generator, a CSPRNG seeded by the OS), as 32 hex digits.
pub(super) fn new_token() -> String {
    use rand::RngExt;
    format!("{:032x}", rand::rng().random::<u128>())
}

/// What every request handler shares.
pub(super) struct State {
    token: String,
    html: String,
    css: String,
    /// With a loopback address, the `Host` values that name it (set once bound).
    hosts: Option<Vec<String>>,
    hub: Arc<Hub>,
    caster: Option<RayCaster>,
    on_stop: Option<StopAction>,
}

impl State {
    pub(super) fn new(token: String, page: Page, hub: Arc<Hub>, on_stop: Option<StopAction>) -> Self {
        let html = page.html(on_stop.is_some());
        Self { html, css: style_css(), hosts: None, caster: page.caster(), token, hub, on_stop }
    }
}

type Shared = Arc<State>;

/// Bind `addr` (here, so a bad address fails at once), then serve on a new thread until
/// `shutdown` fires or the process ends. Returns the bound address.
pub(super) fn spawn(
    addr: SocketAddr,
    mut state: State,
    shutdown: tokio::sync::oneshot::Receiver<()>,
) -> std::io::Result<SocketAddr> {
    let listener = std::net::TcpListener::bind(addr)?;
    listener.set_nonblocking(true)?;
    let bound = listener.local_addr()?;
    state.hosts = loopback_hosts(bound);
    let runtime = tokio::runtime::Builder::new_current_thread().enable_io().enable_time().build()?;
    let state = Arc::new(state);
    std::thread::Builder::new().name("view".into()).spawn(move || {
        runtime.block_on(async move {
            let Ok(listener) = tokio::net::TcpListener::from_std(listener) else { return };
            let app = Router::new()
                .route("/", get(index))
                .route("/ws", get(frames))
                .route("/stop", post(stop))
                .fallback(|| async { (StatusCode::NOT_FOUND, "not found\n") })
                .layer(from_fn_with_state(state.clone(), check_token))
                .route("/style.css", get(style))
                .route("/app.js", get(script))
                .route("/favicon.ico", get(|| async { StatusCode::NO_CONTENT }))
                .layer(from_fn_with_state(state.clone(), check_host))
                .layer(axum::middleware::map_response(secure_headers))
                .with_state(state);
            let _ = axum::serve(listener, app)
                .with_graceful_shutdown(async move {
                    let _ = shutdown.await;
                })
                .await;
        });
    })?;
    Ok(bound)
}

/// The `Host` values that name a loopback address `bound` (`None` for another address,
/// whose names the server cannot know): the address itself, and `localhost` with its port.
fn loopback_hosts(bound: SocketAddr) -> Option<Vec<String>> {
    bound.ip().is_loopback().then(|| {
        let port = bound.port();
        let mut hosts = vec![bound.to_string(), format!("localhost:{port}")];
        for other in [format!("127.0.0.1:{port}"), format!("[::1]:{port}")] {
            if !hosts.contains(&other) {
                hosts.push(other);
            }
        }
        hosts
    })
}

/// Bound to loopback, only requests for this server's own address: 403 for any other
/// `Host` (or none), which is what a page of another site gets whose name was pointed at
/// 127.0.0.1 to reach this server as its own origin (DNS rebinding).
async fn check_host(Extract(st): Extract<Shared>, req: Request, next: Next) -> Response {
    let Some(hosts) = &st.hosts else { return next.run(req).await };
    let host = req.headers().get(header::HOST).and_then(|h| h.to_str().ok());
    if host.is_some_and(|h| hosts.iter().any(|ok| ok.eq_ignore_ascii_case(h))) {
        next.run(req).await
    } else {
        (StatusCode::FORBIDDEN, format!("forbidden: the Host header is not this server's address ({})\n", hosts[0]))
            .into_response()
    }
}

/// The security headers of every answer (see the module documentation).
async fn secure_headers(mut res: Response) -> Response {
    let h = res.headers_mut();
    h.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(CONTENT_SECURITY_POLICY));
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    res
}

/// Equal tokens, compared in time that does not depend on where they differ.
fn same_token(given: &str, token: &str) -> bool {
    given.len() == token.len() && given.bytes().zip(token.bytes()).fold(0u8, |acc, (a, b)| acc | (a ^ b)) == 0
}

/// The `token` query parameter of a request.
fn token_of(req: &Request) -> Option<&str> {
    req.uri().query()?.split('&').find_map(|kv| kv.strip_prefix("token="))
}

/// Every request needs the token: 403 (and nothing done) without it.
async fn check_token(Extract(st): Extract<Shared>, req: Request, next: Next) -> Response {
    if token_of(&req).is_some_and(|t| same_token(t, &st.token)) {
        next.run(req).await
    } else {
        (StatusCode::FORBIDDEN, "forbidden: open the address with the token that yaks-rs printed (view: …/?token=…)\n")
            .into_response()
    }
}

/// Whether a request's `Origin`, if it has one, is the page's own: `http://` + its `Host`.
/// A browser sends `Origin` with every WebSocket upgrade and every POST, so a page of
/// another site gets a foreign origin here; programs (curl, tests) usually send none.
fn same_origin(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else { return true };
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    match (origin.to_str(), host) {
        (Ok(o), Some(h)) => o.strip_prefix("http://").is_some_and(|rest| rest.eq_ignore_ascii_case(h)),
        _ => false,
    }
}

async fn index(Extract(st): Extract<Shared>) -> Response {
    ([(header::CACHE_CONTROL, "no-store")], Html(st.html.clone())).into_response()
}

async fn style(Extract(st): Extract<Shared>) -> Response {
    ([(header::CONTENT_TYPE, "text/css; charset=utf-8"), (header::CACHE_CONTROL, "no-store")], st.css.clone())
        .into_response()
}

async fn script() -> Response {
    ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8"), (header::CACHE_CONTROL, "no-store")], APP_JS)
        .into_response()
}

async fn stop(Extract(st): Extract<Shared>, headers: HeaderMap) -> Response {
    if !same_origin(&headers) {
        return (StatusCode::FORBIDDEN, "forbidden: foreign origin\n").into_response();
    }
    match &st.on_stop {
        Some(action) => {
            action();
            (StatusCode::OK, "stopping\n").into_response()
        }
        None => (StatusCode::NOT_FOUND, "this command has no STOP\n").into_response(),
    }
}

async fn frames(Extract(st): Extract<Shared>, headers: HeaderMap, ws: WebSocketUpgrade) -> Response {
    if !same_origin(&headers) {
        return (StatusCode::FORBIDDEN, "forbidden: foreign origin\n").into_response();
    }
    ws.on_upgrade(move |socket| viewer(socket, st))
}

/// Counts a connected viewer for as long as it lives.
struct Watching(Arc<Hub>);

impl Watching {
    fn new(hub: &Arc<Hub>) -> Self {
        hub.viewers.fetch_add(1, Ordering::Relaxed);
        Self(hub.clone())
    }
}

impl Drop for Watching {
    fn drop(&mut self) {
        self.0.viewers.fetch_sub(1, Ordering::Relaxed);
    }
}

/// One page: send what there is, then each newer frame as it comes (a frame published while
/// the last one is still being sent replaces the one before: slow viewers skip frames).
async fn viewer(mut socket: WebSocket, st: Shared) {
    let _watching = Watching::new(&st.hub);
    let mut live = st.hub.live.subscribe();
    let mut drive = st.hub.drive.subscribe();
    let mut gens = st.hub.gens.subscribe();
    let mut champion = st.hub.champion.subscribe();
    // What was published before the page connected is news to it.
    live.mark_changed();
    drive.mark_changed();
    gens.mark_changed();
    champion.mark_changed();
    let caster = st.caster.as_ref();
    let stop_message = format!("stop {}", st.token);
    loop {
        let text = tokio::select! {
            r = live.changed() => {
                if r.is_err() { break }
                let now = live.borrow_and_update().clone();
                now.and_then(|r| live_json(&r, caster))
            }
            r = drive.changed() => {
                if r.is_err() { break }
                let now = *drive.borrow_and_update();
                now.map(|d| drive_json(&d))
            }
            r = gens.changed() => {
                if r.is_err() { break }
                let rows = gens.borrow_and_update().clone();
                (!rows.is_empty()).then(|| gens_json(&rows))
            }
            r = champion.changed() => {
                if r.is_err() { break }
                let c = champion.borrow_and_update().clone();
                c.map(|c| replay_json(&c.label, &c.frames, caster))
            }
            m = socket.recv() => match m {
                Some(Ok(Message::Text(t))) => {
                    match &st.on_stop {
                        Some(action) if same_token(t.as_str(), &stop_message) => {
                            action();
                            Some(stopping_json())
                        }
                        _ => None,
                    }
                }
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => None,
            },
        };
        if let Some(text) = text
            && socket.send(Message::Text(text.into())).await.is_err()
        {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_128_bits_and_differ() {
        let (a, b) = (new_token(), new_token());
        assert_eq!(a.len(), 32);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
        assert!(same_token(&a, &a.clone()));
        assert!(!same_token(&a, &b) && !same_token(&a, &a[..31]));
    }

    #[test]
    fn only_the_pages_own_origin_passes() {
        let mut h = HeaderMap::new();
        assert!(same_origin(&h), "no Origin: not a browser page");
        h.insert(header::HOST, "127.0.0.1:5000".parse().expect("host"));
        h.insert(header::ORIGIN, "http://127.0.0.1:5000".parse().expect("origin"));
        assert!(same_origin(&h));
        h.insert(header::ORIGIN, "http://evil.example".parse().expect("origin"));
        assert!(!same_origin(&h));
        h.insert(header::ORIGIN, "null".parse().expect("origin"));
        assert!(!same_origin(&h));
    }
}
