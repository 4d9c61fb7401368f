//! The HTTP and WebSocket server of the live view: axum on a current-thread tokio runtime,
//! on a thread of its own, so the command's code never runs on it nor waits for it.
//!
//! Routes, each behind the token check (403 without the token, whatever the path):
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
use axum::http::{HeaderMap, StatusCode, header};
use axum::middleware::{Next, from_fn_with_state};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};

use super::frame::{RayCaster, drive_json, gens_json, live_json, replay_json};
use super::{Hub, Page, StopAction};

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
    hub: Arc<Hub>,
    caster: Option<RayCaster>,
    on_stop: Option<StopAction>,
}

impl State {
    pub(super) fn new(token: String, page: Page, hub: Arc<Hub>, on_stop: Option<StopAction>) -> Self {
        Self { html: page.html(on_stop.is_some()), caster: page.caster(), token, hub, on_stop }
    }
}

type Shared = Arc<State>;

/// Bind `addr` (here, so a bad address fails at once), then serve on a new thread until
/// `shutdown` fires or the process ends. Returns the bound address.
pub(super) fn spawn(
    addr: SocketAddr,
    state: State,
    shutdown: tokio::sync::oneshot::Receiver<()>,
) -> std::io::Result<SocketAddr> {
    let listener = std::net::TcpListener::bind(addr)?;
    listener.set_nonblocking(true)?;
    let bound = listener.local_addr()?;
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
                let now = *live.borrow_and_update();
                now.map(|r| live_json(&r, caster))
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
                c.map(|c| replay_json(&c.label, &c.records, caster))
            }
            m = socket.recv() => match m {
                Some(Ok(Message::Text(t))) => {
                    match &st.on_stop {
                        Some(action) if same_token(t.as_str(), &stop_message) => {
                            action();
                            Some("{\"type\":\"stopping\"}".to_string())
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
