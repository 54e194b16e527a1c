//! What the fuzz targets check, in one place: the libFuzzer targets (`fuzz/fuzz_targets/*.rs`) and
//! the corpus replay on stable (`tests/fuzz_corpus.rs`) both include this file with `#[path]`.
//!
//! Each case function takes one input's bytes, runs the same code the service runs on them, and
//! panics only when an invariant breaks: a panic inside graspd, an error that is not an input
//! error, or an answer that is not well formed. Inputs the code rightly refuses are fine.

#![allow(dead_code)]

use graspd::cancel::Cancel;
use graspd::database::{GraspDatabase, SceneObject};
use graspd::decode::DecodeLimits;
use graspd::error::InputError;
use graspd::params::{BorderObjects, Objects, PlanParams, Polarity, Segmentation};
use graspd::pipeline::{Plan, PlanBytes, plan_bytes_cancellable};
use graspd::service::AppState;
use graspd::service::form::{params_object, query_and_format};
use graspd::service::plan::plan_params;
use graspd::service::problem::CODES;
use graspd::service::settings::Settings;
use std::sync::OnceLock;

/// Small images only, so that one input takes milliseconds: the fuzzer explores the decoders and
/// the stages' corner cases, not large pictures (size limits have their own tests).
pub const PLAN_LIMITS: DecodeLimits = DecodeLimits {
    max_side_px: 96,
    max_pixels: 96 * 96,
    max_alloc_bytes: 16 << 20,
};

/// Few triplets per plan, for the same reason.
pub const PLAN_MAX_TRIPLETS: usize = 2_000;

/// Parameters for a decode + plan input, chosen by its first byte: bit 0 Canny instead of Otsu,
/// bits 1-2 the polarity, bit 3 the image doubles as its own client mask (a label image: every
/// distinct value one object), bit 4 no blur, bit 5 border objects kept, bit 6 only the largest
/// object, bit 7 the image doubles as its own empty-scene background.
pub fn plan_case_params(options: u8) -> PlanParams {
    PlanParams {
        segmentation: if options & 1 == 0 {
            Segmentation::Otsu
        } else {
            Segmentation::Canny
        },
        polarity: match (options >> 1) & 3 {
            1 => Polarity::DarkObject,
            2 => Polarity::LightObject,
            _ => Polarity::Auto,
        },
        blur_sigma: if options & 0x10 == 0 { 1.4 } else { 0.0 },
        border_objects: if options & 0x20 == 0 {
            BorderObjects::Drop
        } else {
            BorderObjects::Keep
        },
        objects: if options & 0x40 == 0 {
            Objects::All
        } else {
            Objects::Largest
        },
        finger_radius_px: 2.0,
        min_area_px: Some(16.0),
        best: 3,
        max_rejected: 20,
        max_triplets: PLAN_MAX_TRIPLETS,
        ..PlanParams::default()
    }
}

/// Decode + plan: the first byte picks the parameters ([`plan_case_params`]), the rest is the image.
pub fn plan_case(data: &[u8]) {
    let Some((&options, image)) = data.split_first() else {
        return;
    };
    let params = plan_case_params(options);
    let parts = PlanBytes {
        image,
        mask: (options & 0x08 != 0).then_some(image),
        background: (options & 0x80 != 0).then_some(image),
    };
    match plan_bytes_cancellable(parts, &params, &PLAN_LIMITS, &Cancel::default()) {
        Ok(plan) => check_plan(&plan.expect("a flag nobody raises never cancels"), &params),
        Err(e) => assert!(
            matches!(
                e,
                InputError::EmptyImage
                    | InputError::UndecodableImage { .. }
                    | InputError::ImageTooLarge { .. }
            ),
            "decoding gave an error that is not about the image: {e:?}"
        ),
    }
}

/// A plan is well formed: sizes within the limits; objects by id, each with counts that add up,
/// `best` the top of `valid`, scores finite and sorted; the scene's totals the sums of the
/// objects', its `best` the top of theirs; and a database that serialises.
pub fn check_plan(plan: &Plan, params: &PlanParams) {
    let db: &GraspDatabase = &plan.database;
    assert_eq!(
        (db.image.width, db.image.height),
        plan.gray.dimensions(),
        "image size"
    );
    assert!(
        db.image.width <= PLAN_LIMITS.max_side_px
            && db.image.height <= PLAN_LIMITS.max_side_px
            && u64::from(db.image.width) * u64::from(db.image.height) <= PLAN_LIMITS.max_pixels,
        "an image over the limits was planned: {}x{}",
        db.image.width,
        db.image.height
    );
    assert_eq!(
        db.counts.objects_planned,
        db.objects.len(),
        "counts.objects_planned"
    );
    assert!(
        db.objects.len() <= params.max_objects && db.objects.len() <= db.counts.objects_found,
        "{} objects planned of {} found (max_objects {})",
        db.objects.len(),
        db.counts.objects_found,
        params.max_objects
    );
    if params.objects == Objects::Largest {
        assert!(db.objects.len() <= 1, "objects=largest plans at most one object");
    }
    assert!(
        db.objects.windows(2).all(|w| w[0].id < w[1].id),
        "objects are listed by id"
    );
    assert!(
        db.objects.iter().all(|o| o.id < db.counts.objects_found),
        "an object id is a rank among the objects found"
    );
    let (mut triplets, mut valid, mut rejected) = (0, 0, 0);
    for object in &db.objects {
        check_object(object, params);
        triplets += object.counts.triplets;
        valid += object.counts.valid;
        rejected += object.counts.rejected;
    }
    assert_eq!(
        (db.counts.triplets, db.counts.valid, db.counts.rejected),
        (triplets, valid, rejected),
        "the scene's counts are the sums of the objects'"
    );
    assert_eq!(
        db.best.len(),
        params.best.min(valid),
        "scene best has min(best, valid) entries"
    );
    let mut previous = f64::INFINITY;
    for b in &db.best {
        let object = db
            .object(b.object)
            .expect("a scene best grasp names a planned object");
        assert!(
            object.grasps.best.contains(&b.grasp),
            "scene best grasp {} is in object {}'s best",
            b.grasp.id,
            b.object
        );
        let score = b.grasp.quality().expect("a best grasp has a quality").score;
        assert!(score <= previous, "scene best is sorted by score, descending");
        previous = score;
    }
    let json = serde_json::to_vec(db).expect("the database serialises");
    assert!(!json.is_empty());
}

/// One object's plan: counts that add up, `best` the top of `valid`, scores finite and sorted.
fn check_object(object: &SceneObject, params: &PlanParams) {
    let grasps = &object.grasps;
    let counts = &object.counts;
    let id = object.id;
    assert_eq!(
        counts.valid_listed,
        grasps.valid.len(),
        "object {id}: counts.valid_listed"
    );
    if params.max_valid.is_none() {
        assert_eq!(counts.valid, grasps.valid.len(), "object {id}: counts.valid");
    }
    assert_eq!(
        counts.rejected_listed,
        grasps.rejected.len(),
        "object {id}: counts.rejected_listed"
    );
    assert!(
        grasps.rejected.len() <= params.max_rejected,
        "object {id}: rejected over max_rejected"
    );
    assert!(
        counts.rejected >= counts.rejected_listed,
        "object {id}: rejected total"
    );
    assert_eq!(
        counts.triplets,
        counts.valid + counts.rejected,
        "object {id}: every triplet searched is valid or rejected"
    );
    assert!(
        counts.triplets <= params.max_triplets,
        "object {id}: triplets over max_triplets"
    );
    assert_eq!(
        counts.regions,
        object.regions.len(),
        "object {id}: counts.regions"
    );
    assert_eq!(
        counts.segments,
        object.segments.len(),
        "object {id}: counts.segments"
    );
    let top = params.best.min(grasps.valid.len());
    assert_eq!(
        grasps.best.len(),
        top,
        "object {id}: best has min(best, valid) entries"
    );
    assert_eq!(
        grasps.best[..],
        grasps.valid[..top],
        "object {id}: best is the top of valid"
    );
    let mut previous = f64::INFINITY;
    for g in &grasps.valid {
        assert!(
            g.is_valid(),
            "object {id}: valid grasp {} is not force closure",
            g.id
        );
        assert_eq!(
            g.contacts.len(),
            3,
            "object {id}: grasp {} has three contacts",
            g.id
        );
        assert!(
            g.regions.iter().all(|&r| r < object.regions.len()),
            "object {id}: grasp {} names a region that does not exist",
            g.id
        );
        let quality = g.quality().expect("a valid grasp has a quality");
        assert!(
            quality.score.is_finite() && quality.epsilon_l1.is_finite(),
            "object {id}: grasp {} quality {quality:?}",
            g.id
        );
        assert!(
            quality.score <= previous,
            "object {id}: valid is sorted by score, descending"
        );
        previous = quality.score;
        for c in g.contacts.iter() {
            assert!(
                c.point.x.is_finite() && c.point.y.is_finite(),
                "object {id}: contact {:?} of grasp {}",
                c.point,
                g.id
            );
        }
    }
    for g in &grasps.rejected {
        assert!(
            !g.is_valid() && g.reason().is_some(),
            "object {id}: rejected grasp {}",
            g.id
        );
    }
}

/// A server's state with the default settings, made once (its metrics recorder is process-wide).
fn state() -> &'static AppState {
    static STATE: OnceLock<AppState> = OnceLock::new();
    STATE.get_or_init(|| AppState::new(Settings::default()))
}

/// Parameter parsing as `/v1/plan` does it. The input is the query string, then optionally a
/// newline and the bytes of the `params` part.
pub fn params_case(data: &[u8]) {
    let (query, json) = match data.iter().position(|&b| b == b'\n') {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    let query = String::from_utf8_lossy(query);
    let parsed = query_and_format(Some(&query), &["json", "png"]).and_then(|(pairs, format)| {
        let object = json.map(params_object).transpose()?;
        plan_params(state(), &pairs, object.as_ref()).map(|p| (p, format))
    });
    match parsed {
        Ok((params, format)) => {
            assert!(matches!(format, None | Some("json") | Some("png")), "{format:?}");
            check_params(&params);
        }
        Err(e) => {
            assert!(
                e.status.is_client_error(),
                "{} answered {}: {}",
                e.code,
                e.status,
                e.detail
            );
            let listed = CODES.iter().find(|(code, _, _)| *code == e.code);
            assert_eq!(
                listed.map(|&(_, status, _)| status),
                Some(e.status.as_u16()),
                "code {} is in the error table with its status",
                e.code
            );
            assert!(!e.detail.is_empty(), "{} has a detail", e.code);
        }
    }
}

/// Accepted parameters are inside their documented ranges (an independent restatement of the table
/// in `src/params/mod.rs`), and printing them as a query string parses back to the same values.
pub fn check_params(p: &PlanParams) {
    let within = |name: &str, x: f64, ok: bool| assert!(x.is_finite() && ok, "{name} = {x}");
    within(
        "finger_radius_px",
        p.finger_radius_px,
        p.finger_radius_px > 0.0 && p.finger_radius_px <= 1e4,
    );
    within("blur_sigma", p.blur_sigma, (0.0..=50.0).contains(&p.blur_sigma));
    within(
        "fit_tolerance_px",
        p.fit_tolerance_px,
        (0.1..=1000.0).contains(&p.fit_tolerance_px),
    );
    within(
        "merge_angle_deg",
        p.merge_angle_deg,
        (0.0..90.0).contains(&p.merge_angle_deg),
    );
    if let Some(area) = p.min_area_px {
        within("min_area_px", area, (1.0..=1e12).contains(&area));
    }
    within("friction", p.friction, p.friction > 0.0 && p.friction <= 100.0);
    if let Some(span) = p.max_hand_span_px {
        within("max_hand_span_px", span, span > 0.0 && span <= 1e6);
    }
    if let Some(length) = p.cone_length_px {
        within("cone_length_px", length, length > 0.0 && length <= 1e6);
    }
    if let Some(roi) = p.roi {
        assert!(roi.x0 < roi.x1 && roi.y0 < roi.y1, "roi {roi:?}");
    }
    assert!(p.best <= 10_000, "best = {}", p.best);
    assert!(
        (1..=100_000).contains(&p.max_objects),
        "max_objects = {}",
        p.max_objects
    );
    assert!(p.max_rejected <= 10_000_000, "max_rejected = {}", p.max_rejected);
    let ceiling = state().settings.max_triplets;
    assert!(
        (1..=ceiling).contains(&p.max_triplets),
        "max_triplets = {} (ceiling {ceiling})",
        p.max_triplets
    );

    let pairs = as_query_pairs(p);
    let again = PlanParams::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())))
        .unwrap_or_else(|e| panic!("the echoed parameters {pairs:?} do not parse: {e}"));
    assert_eq!(&again, p, "parameters survive printing and parsing");
}

/// The parameters as `name=value` text, the way a client copies them from a database's echo.
fn as_query_pairs(p: &PlanParams) -> Vec<(String, String)> {
    let echo = serde_json::to_value(p).expect("parameters serialise");
    let object = echo.as_object().expect("parameters serialise as an object");
    object
        .iter()
        .filter_map(|(name, value)| {
            let text = match value {
                serde_json::Value::Null => return None,
                // Rust's shortest round-trip formatting: parsing it gives the same f64 exactly.
                serde_json::Value::Number(n) if n.is_f64() => format!("{}", n.as_f64()?),
                serde_json::Value::Number(n) => n.to_string(),
                serde_json::Value::String(s) => s.clone(),
                serde_json::Value::Array(items) => {
                    items.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")
                }
                other => other.to_string(),
            };
            Some((name.clone(), text))
        })
        .collect()
}
