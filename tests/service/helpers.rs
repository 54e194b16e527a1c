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

/// One drawn object of the multi-object scene: a pixel is inside when its centre is.
#[derive(Clone, Copy, Debug)]
pub enum Shape {
    /// Pixels `[x0, x1) x [y0, y1)`.
    Rect { x0: u32, y0: u32, x1: u32, y1: u32 },
    /// Centre and radius, px.
    Disc { cx: f64, cy: f64, r: f64 },
}

impl Shape {
    pub fn contains(&self, x: u32, y: u32) -> bool {
        match *self {
            Shape::Rect { x0, y0, x1, y1 } => (x0..x1).contains(&x) && (y0..y1).contains(&y),
            Shape::Disc { cx, cy, r } => {
                let (dx, dy) = (f64::from(x) + 0.5 - cx, f64::from(y) + 0.5 - cy);
                dx * dx + dy * dy <= r * r
            }
        }
    }

    /// The centre of mass of its pixels' centres (exact for the rectangle, the centre for the disc
    /// to well under a pixel).
    pub fn centroid(&self) -> [f64; 2] {
        match *self {
            Shape::Rect { x0, y0, x1, y1 } => [f64::from(x0 + x1) / 2.0, f64::from(y0 + y1) / 2.0],
            Shape::Disc { cx, cy, .. } => [cx, cy],
        }
    }

    /// A pixel well inside it.
    pub fn inner_pixel(&self) -> (u32, u32) {
        let [x, y] = self.centroid();
        (x as u32, y as u32)
    }
}

/// Size of the multi-object scene, px.
pub const SCENE_WIDTH: u32 = 200;
pub const SCENE_HEIGHT: u32 = 150;
/// 60 x 40 = 2400 px: the largest object.
pub const LARGE_RECT: Shape = Shape::Rect {
    x0: 20,
    y0: 20,
    x1: 80,
    y1: 60,
};
/// Radius 22 px: about 1520 px, the second of the separated objects.
pub const DISC: Shape = Shape::Disc {
    cx: 145.0,
    cy: 45.0,
    r: 22.0,
};
/// 30 x 20 = 600 px: the smallest.
pub const SMALL_RECT: Shape = Shape::Rect {
    x0: 30,
    y0: 95,
    x1: 60,
    y1: 115,
};
/// 50 x 40 = 2000 px in the bottom-right corner, touching the right and bottom edges: second
/// largest of all, background under `border_objects=drop`.
pub const BORDER_RECT: Shape = Shape::Rect {
    x0: 150,
    y0: 110,
    x1: SCENE_WIDTH,
    y1: SCENE_HEIGHT,
};
/// The three separated objects, largest first: their ids when the border one is dropped.
pub const SEPARATED: [Shape; 3] = [LARGE_RECT, DISC, SMALL_RECT];
/// Every object by filled area, largest first: their ids when the border one is kept.
pub const ALL_BY_AREA: [Shape; 4] = [LARGE_RECT, BORDER_RECT, DISC, SMALL_RECT];

/// The scene's grey value at a pixel: bright (220) objects on a dark (30) table.
fn scene_value(shapes: &[Shape], x: u32, y: u32) -> u8 {
    if shapes.iter().any(|s| s.contains(x, y)) {
        220
    } else {
        30
    }
}

/// The four objects (three separated, one on the border) bright on a dark table, as a PNG.
pub fn scene_png() -> Vec<u8> {
    let shapes = ALL_BY_AREA;
    let image = GrayImage::from_fn(SCENE_WIDTH, SCENE_HEIGHT, |x, y| {
        Luma([scene_value(&shapes, x, y)])
    });
    encode(DynamicImage::ImageLuma8(image), ImageFormat::Png)
}

/// A flat grey picture of the scene's size (or any size): what the table alone looks like.
pub fn flat_png(width: u32, height: u32, value: u8) -> Vec<u8> {
    encode(
        DynamicImage::ImageLuma8(GrayImage::from_pixel(width, height, Luma([value]))),
        ImageFormat::Png,
    )
}

/// A label image of the scene's size: each shape painted with its value, 0 elsewhere.
pub fn label_png_8(labels: &[(Shape, u8)]) -> Vec<u8> {
    let image = GrayImage::from_fn(SCENE_WIDTH, SCENE_HEIGHT, |x, y| {
        Luma([labels.iter().find(|(s, _)| s.contains(x, y)).map_or(0, |l| l.1)])
    });
    encode(DynamicImage::ImageLuma8(image), ImageFormat::Png)
}

/// A 16-bit grey label image of the scene's size.
pub fn label_png_16(labels: &[(Shape, u16)]) -> Vec<u8> {
    let image = image::ImageBuffer::<Luma<u16>, Vec<u16>>::from_fn(SCENE_WIDTH, SCENE_HEIGHT, |x, y| {
        Luma([labels.iter().find(|(s, _)| s.contains(x, y)).map_or(0, |l| l.1)])
    });
    encode(DynamicImage::ImageLuma16(image), ImageFormat::Png)
}

/// A colour label image of the scene's size: each shape one RGB colour, black elsewhere.
pub fn label_png_rgb(labels: &[(Shape, [u8; 3])]) -> Vec<u8> {
    let image = image::RgbImage::from_fn(SCENE_WIDTH, SCENE_HEIGHT, |x, y| {
        image::Rgb(
            labels
                .iter()
                .find(|(s, _)| s.contains(x, y))
                .map_or([0; 3], |l| l.1),
        )
    });
    encode(DynamicImage::ImageRgb8(image), ImageFormat::Png)
}

/// A PNG multipart part.
pub fn png_part(bytes: Vec<u8>, name: &str) -> reqwest::multipart::Part {
    reqwest::multipart::Part::bytes(bytes)
        .file_name(name.to_string())
        .mime_str("image/png")
        .expect("mime")
}

/// POST a raw PNG body to `path`; the answer's status and its JSON body.
pub async fn post_png_json(t: &TestServer, path: &str, png: Vec<u8>) -> (u16, serde_json::Value) {
    let response = t
        .client
        .post(t.url(path))
        .header("content-type", "image/png")
        .body(png)
        .send()
        .await
        .expect("plan answers");
    let status = response.status().as_u16();
    (status, response.json().await.expect("a JSON body"))
}

/// POST a multipart form to `path`; the answer's status and its JSON body.
pub async fn post_form_json(
    t: &TestServer,
    path: &str,
    form: reqwest::multipart::Form,
) -> (u16, serde_json::Value) {
    let response = t
        .client
        .post(t.url(path))
        .multipart(form)
        .send()
        .await
        .expect("plan answers");
    let status = response.status().as_u16();
    (status, response.json().await.expect("a JSON body"))
}
