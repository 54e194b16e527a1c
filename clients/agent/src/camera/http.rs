//! Network cameras: PNG snapshots fetched over HTTP, either one URL per camera (both fetched at once)
//! or one side-by-side camera. The capture time is when the requests went out: a snapshot camera
//! exposes on request, so that is closer to the exposure than the arrival of the bytes.

use super::{Frame, FrameError, FrameImages, FrameSource, Pacer, pngs};
use crate::BoxFuture;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

#[derive(Clone, Debug)]
pub enum SnapshotUrls {
    Pair { left: String, right: String },
    SideBySide(String),
}

#[derive(Debug)]
pub struct HttpSource {
    urls: SnapshotUrls,
    client: reqwest::Client,
    pacer: Pacer,
    next_seq: u64,
}

impl HttpSource {
    pub fn new(urls: SnapshotUrls, rate_hz: f64, timeout_ms: u64) -> Result<Self, FrameError> {
        let client = reqwest::Client::builder()
            .timeout(Duration::from_millis(timeout_ms))
            .build()
            .map_err(|e| FrameError::Unavailable {
                source_name: "http".into(),
                detail: e.to_string(),
            })?;
        Ok(Self {
            urls,
            client,
            pacer: Pacer::new(rate_hz),
            next_seq: 0,
        })
    }

    async fn fetch(&self, url: &str) -> Result<Vec<u8>, FrameError> {
        let unavailable = |detail: String| FrameError::Unavailable {
            source_name: format!("http {url}"),
            detail,
        };
        let response = self
            .client
            .get(url)
            .send()
            .await
            .map_err(|e| unavailable(e.to_string()))?;
        let status = response.status();
        if !status.is_success() {
            return Err(unavailable(format!("HTTP {status}")));
        }
        let bytes = response.bytes().await.map_err(|e| unavailable(e.to_string()))?;
        Ok(bytes.to_vec())
    }
}

impl FrameSource for HttpSource {
    fn next_frame(&mut self) -> BoxFuture<'_, Result<Frame, FrameError>> {
        Box::pin(async move {
            self.pacer.tick().await;
            let captured_at = SystemTime::now();
            let captured_mono = Instant::now();
            let (left_png, right_png, width_px, height_px, origin) = match &self.urls {
                SnapshotUrls::Pair { left, right } => {
                    let (l, r) = tokio::join!(self.fetch(left), self.fetch(right));
                    let (l, r) = (l?, r?);
                    let malformed = |detail: String| FrameError::Malformed {
                        origin: left.clone(),
                        detail,
                    };
                    let (lw, lh) = pngs::png_size(&l).map_err(malformed)?;
                    let (rw, rh) = pngs::png_size(&r).map_err(|d| FrameError::Malformed {
                        origin: right.clone(),
                        detail: d,
                    })?;
                    if (lw, lh) != (rw, rh) {
                        return Err(FrameError::Malformed {
                            origin: left.clone(),
                            detail: format!("left is {lw} x {lh} px, right {rw} x {rh} px"),
                        });
                    }
                    (l, r, lw, lh, left.clone())
                }
                SnapshotUrls::SideBySide(url) => {
                    let bytes = self.fetch(url).await?;
                    let (l, r, w, h) =
                        pngs::split_side_by_side(&bytes).map_err(|detail| FrameError::Malformed {
                            origin: url.clone(),
                            detail,
                        })?;
                    (l, r, w, h, url.clone())
                }
            };
            let seq = self.next_seq;
            self.next_seq += 1;
            Ok(Frame {
                seq,
                captured_at,
                captured_mono,
                images: FrameImages::Stereo {
                    left_png: Arc::new(left_png),
                    right_png: Arc::new(right_png),
                },
                width_px,
                height_px,
                origin,
            })
        })
    }

    fn describe(&self) -> String {
        match &self.urls {
            SnapshotUrls::Pair { left, right } => format!("http snapshots {left} + {right}"),
            SnapshotUrls::SideBySide(url) => format!("http side-by-side snapshots {url}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::Router;
    use axum::routing::get;

    async fn cameras() -> std::net::SocketAddr {
        let left = pngs::encode_gray8(3, 2, &[1; 6]).expect("png");
        let right = pngs::encode_gray8(3, 2, &[2; 6]).expect("png");
        let wide = pngs::encode_gray8(4, 2, &[3; 8]).expect("png");
        let sbs = pngs::encode_gray8(6, 2, &[4; 12]).expect("png");
        let app = Router::new()
            .route("/left.png", get(move || async move { left.clone() }))
            .route("/right.png", get(move || async move { right.clone() }))
            .route("/wide.png", get(move || async move { wide.clone() }))
            .route("/sbs.png", get(move || async move { sbs.clone() }))
            .route("/text", get(|| async { "not a picture" }));
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let addr = listener.local_addr().expect("addr");
        tokio::spawn(async move { axum::serve(listener, app).await });
        addr
    }

    #[tokio::test]
    async fn two_snapshot_urls_make_one_frame() {
        let addr = cameras().await;
        let urls = SnapshotUrls::Pair {
            left: format!("http://{addr}/left.png"),
            right: format!("http://{addr}/right.png"),
        };
        let mut source = HttpSource::new(urls, 100.0, 2000).expect("source");
        let a = source.next_frame().await.expect("frame");
        let b = source.next_frame().await.expect("frame");
        assert_eq!((a.width_px, a.height_px, a.seq, b.seq), (3, 2, 0, 1));
        assert!(b.captured_mono > a.captured_mono);
    }

    #[tokio::test]
    async fn side_by_side_snapshot_is_split() {
        let addr = cameras().await;
        let mut source = HttpSource::new(
            SnapshotUrls::SideBySide(format!("http://{addr}/sbs.png")),
            100.0,
            2000,
        )
        .expect("source");
        let f = source.next_frame().await.expect("frame");
        assert_eq!((f.width_px, f.height_px), (3, 2));
    }

    #[tokio::test]
    async fn snapshot_that_is_not_png_or_missing_is_an_error() {
        let addr = cameras().await;
        let urls = SnapshotUrls::Pair {
            left: format!("http://{addr}/text"),
            right: format!("http://{addr}/right.png"),
        };
        let mut source = HttpSource::new(urls, 100.0, 2000).expect("source");
        assert!(matches!(
            source.next_frame().await,
            Err(FrameError::Malformed { .. })
        ));
        let urls = SnapshotUrls::Pair {
            left: format!("http://{addr}/nothing.png"),
            right: format!("http://{addr}/right.png"),
        };
        let mut source = HttpSource::new(urls, 100.0, 2000).expect("source");
        let err = source.next_frame().await.expect_err("404");
        assert!(err.to_string().contains("404"), "{err}");
        let urls = SnapshotUrls::Pair {
            left: format!("http://{addr}/left.png"),
            right: format!("http://{addr}/wide.png"),
        };
        let mut source = HttpSource::new(urls, 100.0, 2000).expect("source");
        let err = source.next_frame().await.expect_err("sizes differ");
        assert!(err.to_string().contains("right 4 x 2 px"), "{err}");
    }
}
