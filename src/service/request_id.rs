//! Request ids, through tower-http's layers as axum's examples use them: `SetRequestIdLayer` keeps
//! the client's `X-Request-Id` or makes one ([`NewRequestId`], 32 hex digits) and puts it in the
//! request's extensions, `PropagateRequestIdLayer` puts it on every response, errors included.
//!
//! Written here because tower-http cannot: `SetRequestIdLayer` keeps any incoming id as is, so
//! [`drop_insane`] first removes one that is not 1 to 128 characters of A-Z a-z 0-9 - _ . :.

use axum::extract::Request;
use axum::http::HeaderValue;
use tower_http::request_id::{MakeRequestId, RequestId};

/// The header of the id, in requests and responses.
pub const HEADER: &str = "x-request-id";

/// Longest id taken from a client, characters.
pub const MAX_LENGTH: usize = 128;

/// Whether a client's id is kept: 1 to [`MAX_LENGTH`] characters of A-Z a-z 0-9 - _ . : (an id
/// is written into log lines, databases and error bodies, so it must be short plain text).
pub fn is_sane(id: &[u8]) -> bool {
    !id.is_empty()
        && id.len() <= MAX_LENGTH
        && id
            .iter()
            .all(|b| b.is_ascii_alphanumeric() || b"-_.:".contains(b))
}

/// Remove every `X-Request-Id` of a request whose first one is not [sane](is_sane), so that
/// `SetRequestIdLayer` makes a new one.
pub fn drop_insane(mut request: Request) -> Request {
    if request
        .headers()
        .get(HEADER)
        .is_some_and(|id| !is_sane(id.as_bytes()))
    {
        request.headers_mut().remove(HEADER);
    }
    request
}

/// New ids: a random (version 4) UUID as 32 lower-case hex digits, without hyphens.
#[derive(Clone, Copy, Debug, Default)]
pub struct NewRequestId;

impl MakeRequestId for NewRequestId {
    fn make_request_id<B>(&mut self, _request: &axum::http::Request<B>) -> Option<RequestId> {
        let id = uuid::Uuid::new_v4().simple().to_string();
        HeaderValue::from_str(&id).ok().map(RequestId::new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sane_ids_are_short_plain_text() {
        assert!(is_sane(b"cell-7.frame-0042"));
        assert!(is_sane(b"a:b_c"));
        assert!(is_sane(&[b'x'; MAX_LENGTH]));
        assert!(!is_sane(b""));
        assert!(!is_sane(&[b'x'; MAX_LENGTH + 1]));
        assert!(!is_sane(b"two words"));
        assert!(!is_sane(b"semi;colon"));
        assert!(!is_sane("caf\u{e9}".as_bytes()));
    }

    #[test]
    fn an_insane_id_is_removed_and_a_sane_one_kept() {
        let with = |id: &[u8]| {
            let request = Request::builder()
                .header(HEADER, HeaderValue::from_bytes(id).expect("a header value"))
                .body(axum::body::Body::empty())
                .expect("a request");
            drop_insane(request).headers().get(HEADER).cloned()
        };
        assert_eq!(
            with(b"probe-1").as_ref().map(HeaderValue::as_bytes),
            Some(&b"probe-1"[..])
        );
        assert_eq!(with(b"no spaces please"), None);
        assert_eq!(with(&[0xe9]), None);
    }

    #[test]
    fn new_ids_are_32_hex_digits_and_differ() {
        let request = Request::new(axum::body::Body::empty());
        let mut ids = (0..3).map(|_| {
            let id = NewRequestId.make_request_id(&request).expect("an id");
            id.header_value().to_str().expect("ASCII").to_string()
        });
        let (a, b, c) = (ids.next().unwrap(), ids.next().unwrap(), ids.next().unwrap());
        for id in [&a, &b, &c] {
            assert_eq!(id.len(), 32, "{id}");
            assert!(
                id.bytes()
                    .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase()),
                "{id}"
            );
        }
        assert!(a != b && b != c && a != c);
    }
}
