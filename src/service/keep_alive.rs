//! Keep-alive after an answer sent before its request body was read.
//!
//! Many refusals are decided from the head alone (401, a declared body over the limit, a content
//! type or query string the endpoint does not take, 404, 405), and some half-way through the body
//! (a multipart part the endpoint does not take). hyper then answers without `Connection: close`
//! and closes the connection afterwards, because the unread rest of the body is still on it: a
//! keep-alive client (httpx's pool, reqwest) sends its *next* request on that connection and gets
//! "server disconnected" instead of an answer. A robot cell that retries on a pooled client would
//! see a refusal turn into a failure of the following, valid request.
//!
//! So every answer whose body was left unread goes through [`keep_alive`]: a small rest is read off
//! and thrown away (at most [`DRAIN_MAX_BYTES`], and `max_body_bytes`, within [`DRAIN_TIME`]), and
//! the connection stays usable, which is what a client that pools connections expects; anything
//! else (more than that, slower than that, a 413 or a 408, `Expect: 100-continue`, a broken body)
//! is answered with `Connection: close`, so the client knows to open a new connection instead of
//! finding out on its next request. Never an unbounded read: a refused 10 GB body is not read.

use axum::body::Body;
use axum::extract::Request;
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::Response;
use http_body_util::BodyExt;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

/// Most bytes of an unread body read off to keep its connection. A refusal's body is thrown
/// away: reading a large one would spend the server's time and bandwidth on nothing (and let an
/// unauthenticated client make it do so), while a reconnect costs a client on the robot's network
/// about a millisecond. 1 MiB covers the small bodies (JSON, a thumbnail, a mistyped request)
/// for which reconnecting would be the larger cost.
pub const DRAIN_MAX_BYTES: usize = 1024 * 1024;

/// Longest the answer to a refused request waits for its unread body. The answer is held until
/// the body is read, so this bounds how much later a refusal arrives, and how long a client that
/// trickles its body can hold the connection after being refused.
pub const DRAIN_TIME: Duration = Duration::from_secs(1);

/// What became of a request body by the time its answer was ready.
enum Left {
    /// Still held by someone (the handler moved it somewhere that outlives it).
    Held,
    /// Read to its end: the connection is clean.
    Ended,
    /// Reading it failed (broken framing, connection error): it cannot be read off.
    Broken,
    /// Dropped before its end: the rest is on the connection.
    Unread(Body),
}

/// A request body that tells [`keep_alive`] how far it was read.
struct Watched {
    inner: Option<Body>,
    left: Arc<Mutex<Left>>,
}

impl Watched {
    fn settle(&self, left: Left) {
        if let Ok(mut slot) = self.left.lock()
            && matches!(*slot, Left::Held)
        {
            *slot = left;
        }
    }
}

impl http_body::Body for Watched {
    type Data = axum::body::Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Self::Data>, Self::Error>>> {
        let Some(inner) = self.inner.as_mut() else {
            return Poll::Ready(None);
        };
        let polled = Pin::new(inner).poll_frame(cx);
        match &polled {
            Poll::Ready(None) => self.settle(Left::Ended),
            Poll::Ready(Some(Err(_))) => self.settle(Left::Broken),
            _ => {}
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.inner.as_ref().is_none_or(http_body::Body::is_end_stream)
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner
            .as_ref()
            .map_or_else(|| http_body::SizeHint::with_exact(0), http_body::Body::size_hint)
    }
}

impl Drop for Watched {
    fn drop(&mut self) {
        let Some(inner) = self.inner.take() else {
            return;
        };
        if http_body::Body::is_end_stream(&inner) {
            self.settle(Left::Ended);
        } else {
            self.settle(Left::Unread(inner));
        }
    }
}

/// Whether the client waits for `100 Continue` before sending its body.
fn expects_continue(request: &Request) -> bool {
    request
        .headers()
        .get(header::EXPECT)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.trim().eq_ignore_ascii_case("100-continue"))
}

/// Read `body` to its end, throwing it away; false if it is over `budget` bytes or breaks.
async fn drain(mut body: Body, budget: usize) -> bool {
    if http_body::Body::size_hint(&body).lower() > budget as u64 {
        return false;
    }
    let mut read = 0usize;
    while let Some(frame) = body.frame().await {
        let Ok(frame) = frame else {
            return false;
        };
        if let Ok(data) = frame.into_data() {
            read += data.len();
            if read > budget {
                return false;
            }
        }
    }
    true
}

/// Every request: its body watched, and after the answer an unread rest read off (bounded) or
/// the answer marked `Connection: close`.
pub(super) async fn keep_alive(max_body_bytes: usize, request: Request, next: Next) -> Response {
    let continue_expected = expects_continue(&request);
    let left = Arc::new(Mutex::new(Left::Held));
    let request = request.map(|inner| {
        Body::new(Watched {
            inner: Some(inner),
            left: left.clone(),
        })
    });
    let mut response = next.run(request).await;
    let left = left
        .lock()
        .map(|mut slot| std::mem::replace(&mut *slot, Left::Held))
        .unwrap_or(Left::Broken);
    let status = response.status();
    let clean = match left {
        Left::Ended => true,
        Left::Held | Left::Broken => false,
        // A body refused for its size or its slowness is not read after all; a client waiting for
        // 100 Continue has not sent it, and asking for it now would only spend its upload.
        Left::Unread(_)
            if continue_expected
                || status == StatusCode::PAYLOAD_TOO_LARGE
                || status == StatusCode::REQUEST_TIMEOUT =>
        {
            false
        }
        Left::Unread(rest) => {
            let budget = DRAIN_MAX_BYTES.min(max_body_bytes);
            tokio::time::timeout(DRAIN_TIME, drain(rest, budget))
                .await
                .unwrap_or(false)
        }
    };
    if !clean {
        response
            .headers_mut()
            .insert(header::CONNECTION, HeaderValue::from_static("close"));
    }
    response
}
