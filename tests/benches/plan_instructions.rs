//! The library side of `tests/benches/instructions.sh`: writes the load test's input (the test
//! image tests/data/images/hammer.png, 640x480) to `PLAN_PNG_OUT` when set, then plans it `PLAN_COUNT`
//! times (default 0) with `max_valid=0` when `PLAN_COMPACT` is set, the defaults otherwise
//! (decode and plan, as `/v1/plan` does), and also writes the response's JSON when `PLAN_JSON` is
//! set.
//!
//! Run under callgrind at two counts, the difference divided by the count difference is the
//! library's instructions per plan, free of start-up; the script does the same for the server.

mod images;

use graspd::decode::DecodeLimits;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;

fn main() {
    let png = images::png(&images::test_image_on_canvas("hammer", 640, 480));
    if let Some(path) = std::env::var_os("PLAN_PNG_OUT") {
        std::fs::write(&path, &png).expect("the PNG is written");
    }
    let count: usize = std::env::var("PLAN_COUNT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let params = if std::env::var_os("PLAN_COMPACT").is_some() {
        PlanParams {
            max_valid: Some(0),
            ..PlanParams::default()
        }
    } else {
        PlanParams::default()
    };
    let limits = DecodeLimits::default();
    let json = std::env::var_os("PLAN_JSON").is_some();
    let mut bytes = 0;
    for _ in 0..count {
        let plan = plan_bytes(&png, None, &params, &limits).expect("the input plans");
        if json {
            bytes += graspd::database::database_json(&plan.database, &[])
                .expect("serialises")
                .len();
        }
        std::hint::black_box(plan.database.counts.valid);
    }
    if let Some(each) = bytes.checked_div(count) {
        println!("planned {count} times; {each} JSON bytes each");
    }
}
