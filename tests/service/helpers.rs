//! A real server on 127.0.0.1:0 for each test, a real HTTP client, and the test images.

use graspd::geometry::{Point2, point_in_polygon};
use graspd::service::settings::{ApiKey, Settings};
use graspd::service::{RunningServer, spawn};
use image::{DynamicImage, GrayImage, ImageFormat, Luma};
use std::io::Cursor;
use std::path::PathBuf;
use std::time::{Duration, Instant};

pub struct TestServer {
    pub server: RunningServer,
    pub client: reqwest::Client,
}

impl TestServer {
    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.server.addr)
    }

    pub async fn shutdown(self) {
        self.server.shutdown().await.expect("the server stops cleanly");
    }

    /// Bounded wait (10 s) until the server reports `running` plans running.
    pub async fn wait_for_running(&self, running: usize) {
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(10) {
            let health: serde_json::Value = self
                .client
                .get(self.url("/healthz"))
                .send()
                .await
                .expect("healthz answers")
                .json()
                .await
                .expect("healthz is JSON");
            if health["plans_running"] == running {
                return;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        panic!("the server did not reach {running} running plans within 10 s");
    }
}

/// Test settings: an ephemeral loopback port and small limits where tests probe them.
pub fn settings() -> Settings {
    Settings {
        bind: "127.0.0.1:0".parse().expect("address"),
        max_body_bytes: 4 * 1024 * 1024,
        max_concurrent_plans: 2,
        ..Settings::default()
    }
}

pub fn keyed_settings() -> Settings {
    Settings {
        api_keys: vec![
            ApiKey {
                cell: "cell-a".into(),
                key: "key-of-cell-a-0123456789".into(),
            },
            ApiKey {
                cell: "cell-b".into(),
                key: "key-of-cell-b-9876543210".into(),
            },
        ],
        ..settings()
    }
}

pub async fn start(settings: Settings) -> TestServer {
    let server = spawn(settings).await.expect("the server binds 127.0.0.1:0");
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(120))
        .build()
        .expect("client");
    TestServer { server, client }
}

pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

pub fn spoon_png() -> Vec<u8> {
    std::fs::read(data_dir().join("images/spoon.png")).expect("the spoon test image is in tests/data")
}

/// The spoon's ideal segmentation (0 or 255, drawn with it by `examples/test_images`).
pub fn spoon_mask_png() -> Vec<u8> {
    std::fs::read(data_dir().join("masks/spoon.png")).expect("the spoon's mask is in tests/data")
}

pub fn encode(image: DynamicImage, format: ImageFormat) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    image
        .write_to(&mut out, format)
        .expect("encoding to memory succeeds");
    out.into_inner()
}

/// A regular n-gon, white on black, `side` x `side` px.
pub fn polygon_png(n: usize, side: u32) -> Vec<u8> {
    let c = side as f64 / 2.0;
    let r = c * 0.9;
    let vertices: Vec<Point2> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Point2::new(c + r * a.cos(), c - r * a.sin())
        })
        .collect();
    let image = GrayImage::from_fn(side, side, |x, y| {
        let centre = Point2::new(x as f64 + 0.5, y as f64 + 0.5);
        Luma([if point_in_polygon(centre, &vertices) {
            255
        } else {
            0
        }])
    });
    encode(DynamicImage::ImageLuma8(image), ImageFormat::Png)
}

/// The slow plan of the overload, timeout and shutdown tests: a regular 90-gon, 900 x 900 px, which
/// with [`SLOW_PLAN`]'s parameters has 77 grasping regions and 73,150 triplets (about a second in
/// the test profile, a few hundred ms in release).
pub fn slow_png() -> Vec<u8> {
    static PNG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    PNG.get_or_init(|| polygon_png(90, 900)).clone()
}

/// Where to POST [`slow_png`]: fine polygon fitting for many regions, and the overlay as the answer
/// (the database of 47,000 valid grasps would be tens of MB of JSON).
pub const SLOW_PLAN: &str = "/v1/plan?format=png&merge_angle_deg=1&fit_tolerance_px=1&max_rejected=0";

/// Check a problem+json answer: status, content type, code, and the request id in both places.
pub async fn expect_problem(response: reqwest::Response, status: u16, code: &str) -> serde_json::Value {
    assert_eq!(response.status().as_u16(), status, "status for {code}");
    let content_type = response.headers()["content-type"]
        .to_str()
        .expect("ascii")
        .to_string();
    assert_eq!(
        content_type, "application/problem+json",
        "content type for {code}"
    );
    let header_id = response.headers()["x-request-id"]
        .to_str()
        .expect("ascii")
        .to_string();
    let body: serde_json::Value = response.json().await.expect("a problem body is JSON");
    assert_eq!(body["code"], code, "{body}");
    assert_eq!(body["status"], status);
    assert_eq!(body["request_id"], header_id.as_str());
    assert!(body["title"].is_string() && body["detail"].is_string(), "{body}");
    assert_eq!(body["type"], format!("https://graspd.dev/problems/{code}"));
    body
}
