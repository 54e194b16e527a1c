//! A server that nobody scrapes keeps a bounded heap: the Prometheus exporter holds every histogram
//! sample until it is drained, and the server drains them itself every `METRICS_UPKEEP` (without it
//! the RSS grows with every plan: BENCHMARKS.md, "Soak"). Its own test binary, because it counts the heap with a
//! global allocator.

use graspd::service::settings::Settings;
use graspd::service::{METRICS_UPKEEP, spawn};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};
use std::time::Duration;

/// The system allocator, counting the bytes live at any moment.
struct Counting;

static LIVE_BYTES: AtomicIsize = AtomicIsize::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            LIVE_BYTES.fetch_add(layout.size() as isize, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: `p` came from `alloc` above with this layout.
        unsafe { System.dealloc(p, layout) };
        LIVE_BYTES.fetch_sub(layout.size() as isize, Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn live_bytes() -> isize {
    LIVE_BYTES.load(Ordering::Relaxed)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn histogram_samples_are_drained_without_a_scrape_of_metrics() {
    let server = spawn(Settings {
        bind: "127.0.0.1:0".parse().expect("address"),
        ..Settings::default()
    })
    .await
    .expect("the server binds 127.0.0.1:0");
    // Let the first upkeep tick (immediate) and the startup allocations pass.
    tokio::time::sleep(Duration::from_millis(200)).await;

    let samples = 100_000;
    let before = live_bytes();
    for i in 0..samples {
        metrics::histogram!("graspd_http_request_duration_seconds", "route" => "/upkeep-test")
            .record(f64::from(i) * 1e-6);
    }
    let held = live_bytes() - before;
    // 24 bytes a sample (value and instant): the test means something only if they are held.
    assert!(
        held > 1_000_000,
        "{samples} samples hold {held} bytes until drained; expected about 2.4 MB"
    );

    let wait = METRICS_UPKEEP + Duration::from_secs(2);
    tokio::time::sleep(wait).await;
    // The drained blocks are freed through crossbeam-epoch once other threads record again, as a
    // server's own traffic does: a little of that (5,000 samples, about 80 KB until the next drain).
    for i in 0..5_000 {
        metrics::histogram!("graspd_http_request_duration_seconds", "route" => "/upkeep-test")
            .record(f64::from(i) * 1e-6);
    }
    let left = live_bytes() - before;
    assert!(
        left < 300_000,
        "{left} bytes still held {} s after recording {samples} samples (held {held})",
        wait.as_secs()
    );
    server.shutdown().await.expect("the server stops");
}
