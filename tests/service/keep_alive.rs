//! A refused request must not leave a keep-alive client a dead connection: over ONE raw HTTP/1.1
//! connection (the most exact client: nothing is pooled, retried or reconnected behind the test's
//! back), a refusal whose unread body is small is followed by a valid request that succeeds; a
//! refusal whose body is not read off (too large, too slow, declared over the limit, waiting for
//! 100 Continue) says `Connection: close`, the server closes, and a new connection works.

use super::helpers::{keyed_settings, polygon_png, settings, start};
use graspd::service::keep_alive::{DRAIN_MAX_BYTES, DRAIN_TIME};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Longest any read of these tests waits.
const READ_LIMIT: Duration = Duration::from_secs(30);

const KEY: &str = "key-of-cell-a-0123456789";

struct Answer {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Answer {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    fn closes(&self) -> bool {
        self.header("connection")
            .is_some_and(|v| v.eq_ignore_ascii_case("close"))
    }

    fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).expect("a JSON body")
    }

    /// A refusal with `code` that keeps the connection (no `Connection: close`).
    fn assert_refused_keeping(&self, status: u16, code: &str) {
        assert_eq!(
            self.status,
            status,
            "{code}: {:?}",
            String::from_utf8_lossy(&self.body)
        );
        assert_eq!(self.json()["code"], code);
        assert!(!self.closes(), "{code}: the answer closes the connection");
    }

    /// A refusal with `code` that says `Connection: close`.
    fn assert_refused_closing(&self, status: u16, code: &str) {
        assert_eq!(
            self.status,
            status,
            "{code}: {:?}",
            String::from_utf8_lossy(&self.body)
        );
        assert_eq!(self.json()["code"], code);
        assert!(
            self.closes(),
            "{code}: no `Connection: close` on {:?}",
            self.headers
        );
    }
}

/// A client on one connection: what it has read past the last answer stays buffered.
struct Connection {
    stream: TcpStream,
    buffered: Vec<u8>,
}

impl Connection {
    async fn open(addr: std::net::SocketAddr) -> Self {
        let stream = TcpStream::connect(addr).await.expect("connects");
        Self {
            stream,
            buffered: Vec::new(),
        }
    }

    async fn send(&mut self, bytes: &[u8]) {
        self.stream
            .write_all(bytes)
            .await
            .expect("the request is written");
    }

    /// More bytes, or panic on end of stream or after [`READ_LIMIT`].
    async fn fill(&mut self, what: &str) {
        let mut chunk = [0u8; 16 * 1024];
        let n = tokio::time::timeout(READ_LIMIT, self.stream.read(&mut chunk))
            .await
            .unwrap_or_else(|_| panic!("{what}: nothing within {READ_LIMIT:?}"))
            .unwrap_or_else(|e| panic!("{what}: the connection failed: {e}"));
        assert!(
            n > 0,
            "{what}: the server closed the connection without an answer"
        );
        self.buffered.extend_from_slice(&chunk[..n]);
    }

    /// One answer (every answer of this server has a Content-Length).
    async fn answer(&mut self, what: &str) -> Answer {
        let head_end = loop {
            if let Some(i) = self.buffered.windows(4).position(|w| w == b"\r\n\r\n") {
                break i;
            }
            self.fill(what).await;
        };
        let head = String::from_utf8(self.buffered[..head_end].to_vec()).expect("an ASCII head");
        self.buffered.drain(..head_end + 4);
        let mut lines = head.split("\r\n");
        let status_line = lines.next().expect("a status line");
        assert!(status_line.starts_with("HTTP/1.1 "), "{what}: {status_line}");
        let status: u16 = status_line[9..12].parse().expect("a status code");
        let headers: Vec<(String, String)> = lines
            .map(|l| {
                let (k, v) = l.split_once(':').expect("a header line");
                (k.trim().to_ascii_lowercase(), v.trim().to_string())
            })
            .collect();
        let length: usize = headers
            .iter()
            .find(|(k, _)| k == "content-length")
            .unwrap_or_else(|| panic!("{what}: no Content-Length in {headers:?}"))
            .1
            .parse()
            .expect("a length");
        while self.buffered.len() < length {
            self.fill(what).await;
        }
        let body = self.buffered.drain(..length).collect();
        Answer {
            status,
            headers,
            body,
        }
    }

    /// The server closes the connection (end of stream, or a reset) within [`READ_LIMIT`], with
    /// nothing more sent.
    async fn assert_closed(&mut self, what: &str) {
        assert!(self.buffered.is_empty(), "{what}: bytes after the answer");
        let mut chunk = [0u8; 1024];
        let read = tokio::time::timeout(READ_LIMIT, self.stream.read(&mut chunk))
            .await
            .unwrap_or_else(|_| panic!("{what}: the connection stayed open after `Connection: close`"));
        assert!(
            matches!(read, Ok(0) | Err(_)),
            "{what}: more bytes after the answer"
        );
    }
}

/// A request with a Content-Length body.
fn request(method: &str, path: &str, headers: &[(&str, &str)], body: &[u8]) -> Vec<u8> {
    let mut out = format!("{method} {path} HTTP/1.1\r\nHost: test\r\n");
    for (k, v) in headers {
        out.push_str(&format!("{k}: {v}\r\n"));
    }
    out.push_str(&format!("Content-Length: {}\r\n\r\n", body.len()));
    let mut out = out.into_bytes();
    out.extend_from_slice(body);
    out
}

/// A valid `/v1/analyze` request (the square of docs/method.md section 5).
fn analyze(key: Option<&str>) -> Vec<u8> {
    let body = serde_json::json!({
        "contacts": [
            {"point": [-1.0, 0.0], "inward_normal": [1.0, 0.0]},
            {"point": [1.0, 0.0], "inward_normal": [-1.0, 0.0]},
            {"point": [0.0, 1.0], "inward_normal": [0.0, -1.0]}
        ],
        "mu": 0.5,
        "com": [0.0, 0.0],
        "rho": 1.0
    })
    .to_string();
    let auth = key.map(|k| format!("Bearer {k}"));
    let mut headers = vec![("Content-Type", "application/json")];
    if let Some(auth) = auth.as_deref() {
        headers.push(("Authorization", auth));
    }
    request("POST", "/v1/analyze", &headers, body.as_bytes())
}

/// The valid request succeeds on this connection.
async fn assert_valid_succeeds(c: &mut Connection, key: Option<&str>, after: &str) {
    c.send(&analyze(key)).await;
    let a = c.answer(&format!("the valid request after {after}")).await;
    assert_eq!(
        a.status,
        200,
        "after {after}: {:?}",
        String::from_utf8_lossy(&a.body)
    );
    assert_eq!(a.json()["force_closure"], true);
}

fn multipart(parts: &[(&str, &[u8])]) -> (String, Vec<u8>) {
    let boundary = "graspd-keep-alive-test";
    let mut body = Vec::new();
    for (name, data) in parts {
        body.extend_from_slice(
            format!("--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"; filename=\"{name}.png\"\r\nContent-Type: image/png\r\n\r\n").as_bytes(),
        );
        body.extend_from_slice(data);
        body.extend_from_slice(b"\r\n");
    }
    body.extend_from_slice(format!("--{boundary}--\r\n").as_bytes());
    (format!("multipart/form-data; boundary={boundary}"), body)
}

#[tokio::test]
async fn refusals_with_a_small_unread_body_keep_the_connection_usable() {
    let t = start(settings()).await;
    let mut c = Connection::open(t.server.addr).await;
    // Bodies bigger than hyper reads with the head: a smaller one would be read off by hyper
    // itself, and the connection kept without this server's help.
    let png = vec![0x55u8; 200 * 1024];
    let text = vec![b'x'; 200 * 1024];
    let big_png = vec![0x55u8; 200 * 1024];
    let small = polygon_png(6, 64);
    let (form_type, form) = multipart(&[("bogus", &small), ("image", &big_png)]);
    let refusals: Vec<(&str, Vec<u8>, u16, &str)> = vec![
        (
            "a wrong content type on /v1/plan",
            request("POST", "/v1/plan", &[("Content-Type", "text/plain")], &text),
            415,
            "unsupported_media_type",
        ),
        (
            "no content type on /v1/plan",
            request("POST", "/v1/plan", &[], &png),
            415,
            "unsupported_media_type",
        ),
        (
            "a bad query string on /v1/plan",
            request(
                "POST",
                "/v1/plan?format=gif",
                &[("Content-Type", "image/png")],
                &png,
            ),
            422,
            "invalid_parameter",
        ),
        (
            "a wrong content type on /v1/analyze",
            request("POST", "/v1/analyze", &[("Content-Type", "text/plain")], &text),
            415,
            "unsupported_media_type",
        ),
        (
            "a raw body on /v1/plan/stereo",
            request("POST", "/v1/plan/stereo", &[("Content-Type", "image/png")], &png),
            415,
            "unsupported_media_type",
        ),
        (
            "a raw body on /v1/disparity",
            request("POST", "/v1/disparity", &[("Content-Type", "image/png")], &png),
            415,
            "unsupported_media_type",
        ),
        (
            "a multipart form refused at its first part",
            request("POST", "/v1/plan", &[("Content-Type", &form_type)], &form),
            400,
            "unknown_part",
        ),
        (
            "a POST with a body to no endpoint",
            request("POST", "/v1/nowhere", &[("Content-Type", "image/png")], &png),
            404,
            "not_found",
        ),
        (
            "a POST with a body to a GET endpoint",
            request("POST", "/healthz", &[("Content-Type", "image/png")], &png),
            405,
            "method_not_allowed",
        ),
    ];
    for (what, bytes, status, code) in &refusals {
        c.send(bytes).await;
        c.answer(what).await.assert_refused_keeping(*status, code);
        assert_valid_succeeds(&mut c, None, what).await;
    }
    t.shutdown().await;
}

#[tokio::test]
async fn an_unauthorised_request_with_a_small_body_keeps_the_connection_usable() {
    let t = start(keyed_settings()).await;
    let mut c = Connection::open(t.server.addr).await;
    // More than hyper reads with the head: a body that small would be read off by hyper itself.
    let png = vec![0x55u8; 200 * 1024];
    let wrong = "Bearer not-a-key-of-this-server";
    for (what, headers) in [
        ("no key", vec![("Content-Type", "image/png")]),
        (
            "a wrong key",
            vec![("Content-Type", "image/png"), ("Authorization", wrong)],
        ),
    ] {
        c.send(&request("POST", "/v1/plan", &headers, &png)).await;
        let a = c.answer(what).await;
        a.assert_refused_keeping(401, "unauthorized");
        assert!(
            a.header("www-authenticate")
                .is_some_and(|v| v.starts_with("Bearer")),
            "{:?}",
            a.headers
        );
        assert_valid_succeeds(&mut c, Some(KEY), what).await;
    }
    t.shutdown().await;
}

/// A declared 10 GB body is refused from its head, not read: the answer comes while the client
/// has sent nothing of the body, says `Connection: close`, and the server closes.
#[tokio::test]
async fn a_declared_body_over_the_limit_is_refused_unread_with_connection_close() {
    let t = start(settings()).await;
    let head = "POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: image/png\r\n\
                Content-Length: 10000000000\r\n\r\n";
    let mut c = Connection::open(t.server.addr).await;
    c.send(head.as_bytes()).await;
    c.answer("a declared 10 GB body")
        .await
        .assert_refused_closing(413, "body_too_large");
    c.assert_closed("a declared 10 GB body").await;
    let mut again = Connection::open(t.server.addr).await;
    assert_valid_succeeds(&mut again, None, "reconnecting after a 413").await;

    // The same without a key on a keyed server: 401, and still not read.
    let keyed = start(keyed_settings()).await;
    let mut c = Connection::open(keyed.server.addr).await;
    c.send(head.as_bytes()).await;
    c.answer("a declared 10 GB body without a key")
        .await
        .assert_refused_closing(401, "unauthorized");
    c.assert_closed("a declared 10 GB body without a key").await;
    let mut again = Connection::open(keyed.server.addr).await;
    assert_valid_succeeds(&mut again, Some(KEY), "reconnecting after a 401").await;
    keyed.shutdown().await;
    t.shutdown().await;
}

/// An unread body over the drain budget (within `max_body_bytes`) is not read off: the refusal
/// says `Connection: close` and the server closes.
#[tokio::test]
async fn an_unread_body_over_the_drain_budget_gets_connection_close() {
    let t = start(settings()).await;
    let body = vec![b'x'; 2 * DRAIN_MAX_BYTES];
    assert!(
        body.len() < settings().max_body_bytes,
        "the test is about the budget, not the limit"
    );
    let bytes = request("POST", "/v1/plan", &[("Content-Type", "text/plain")], &body);
    let c = Connection::open(t.server.addr).await;
    let (read, mut write) = c.stream.into_split();
    // The server may stop reading (and close) before all of it is written.
    let writer = tokio::spawn(async move {
        let _ = write.write_all(&bytes).await;
        write
    });
    let mut c = Connection {
        stream: read
            .reunite(writer.await.expect("the writer"))
            .expect("the same stream"),
        buffered: Vec::new(),
    };
    c.answer("a 2 MiB body of a wrong type")
        .await
        .assert_refused_closing(415, "unsupported_media_type");
    c.assert_closed("a 2 MiB body of a wrong type").await;
    let mut again = Connection::open(t.server.addr).await;
    assert_valid_succeeds(&mut again, None, "reconnecting after a large refused body").await;
    t.shutdown().await;
}

/// An unread body that does not arrive is waited for at most the drain time: then the refusal
/// comes with `Connection: close`.
#[tokio::test]
async fn an_unread_body_that_stalls_gets_connection_close_after_the_drain_time() {
    let t = start(settings()).await;
    let head = "POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: text/plain\r\n\
                Content-Length: 1000\r\n\r\n0123456789";
    let mut c = Connection::open(t.server.addr).await;
    let sent = Instant::now();
    c.send(head.as_bytes()).await;
    c.answer("a stalled body of a wrong type")
        .await
        .assert_refused_closing(415, "unsupported_media_type");
    let waited = sent.elapsed();
    assert!(
        waited >= DRAIN_TIME && waited < DRAIN_TIME + Duration::from_secs(10),
        "answered after {waited:?} (drain time {DRAIN_TIME:?})"
    );
    c.assert_closed("a stalled body").await;
    t.shutdown().await;
}

/// A client that waits for `100 Continue` is refused at once, without a 100 and without its body
/// being asked for, and told the connection closes.
#[tokio::test]
async fn a_refusal_of_a_request_expecting_100_continue_closes_without_asking_for_the_body() {
    let t = start(settings()).await;
    let head = "POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: text/plain\r\n\
                Expect: 100-continue\r\nContent-Length: 1000\r\n\r\n";
    let mut c = Connection::open(t.server.addr).await;
    let sent = Instant::now();
    c.send(head.as_bytes()).await;
    c.answer("a refused request expecting 100 Continue")
        .await
        .assert_refused_closing(415, "unsupported_media_type");
    assert!(sent.elapsed() < DRAIN_TIME, "the refusal waited for the body");
    c.assert_closed("a refused request expecting 100 Continue").await;
    t.shutdown().await;
}
