//! The grasp database as compact JSON, byte for byte what `serde_json::to_vec` writes, with the
//! grasp lists written by hand: they are nearly all of the bytes (about 77,000 numbers
//! for a large plan), and serde's per-field machinery (key escaping, the compound state, one
//! write call per token) costs more than formatting the numbers themselves.
//!
//! Every other field goes through serde_json, in the derive's order, so the only
//! hand-written part is [`write_grasps`]. Numbers use the crates serde_json uses: zmij's
//! shortest round-trip form for finite f64 (`null` otherwise, as serde_json does) and itoa for
//! integers. Tests compare the bytes with serde_json's on the golden databases, a stereo database,
//! an empty one and random grasps with non-finite numbers, so a field added to a type without
//! adding it here fails them.

use super::{GraspDatabase, SceneObject};
use crate::geometry::{Vec2, Vec3};
use crate::grasps::{Grasp, GraspContact, GraspLists, Quality};
use serde::Serialize;

/// `db` as serde_json would write it, followed (inside the same object) by `extra` fields in
/// order, as `#[serde(flatten)]` of the database followed by those fields would.
pub fn database_json(db: &GraspDatabase, extra: &[(&str, &dyn ErasedField)]) -> serde_json::Result<Vec<u8>> {
    // A grasp with its three contacts and cones is about 550 bytes; the rest is small.
    let grasps: usize = db
        .objects
        .iter()
        .map(|o| o.grasps.valid.len() + o.grasps.best.len() + o.grasps.rejected.len())
        .sum::<usize>()
        + db.best.len();
    let mut out = Vec::with_capacity(16384 + 4096 * db.objects.len() + 600 * grasps);
    out.push(b'{');
    field(&mut out, "api_version", &db.api_version, true)?;
    if let Some(id) = &db.request_id {
        field(&mut out, "request_id", id, false)?;
    }
    field(&mut out, "image", &db.image, false)?;
    field(&mut out, "params", &db.params, false)?;
    key(&mut out, "objects", false);
    out.push(b'[');
    for (i, o) in db.objects.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        object(&mut out, o)?;
    }
    out.push(b']');
    key(&mut out, "best", false);
    let mut w = Writer::new(&mut out);
    w.out.push(b'[');
    for (i, b) in db.best.iter().enumerate() {
        if i > 0 {
            w.out.push(b',');
        }
        // Regions are numbered per object: their normals' memo is too.
        w.normals.clear();
        w.grasp(&b.grasp, Some(b.object));
    }
    w.out.push(b']');
    field(&mut out, "counts", &db.counts, false)?;
    field(&mut out, "timings_ms", &db.timings_ms, false)?;
    field(&mut out, "warnings", &db.warnings, false)?;
    if let Some(scene) = &db.scene {
        field(&mut out, "scene", scene, false)?;
    }
    for (name, value) in extra {
        key(&mut out, name, false);
        value.write_json(&mut out)?;
    }
    out.push(b'}');
    Ok(out)
}

/// One object, in the derive's field order, its grasp lists by hand.
fn object(out: &mut Vec<u8>, o: &SceneObject) -> serde_json::Result<()> {
    out.push(b'{');
    field(out, "id", &o.id, true)?;
    if let Some(label) = &o.label {
        field(out, "label", label, false)?;
    }
    // The features are flattened: their own fields, written as one object minus its braces.
    let features = serde_json::to_vec(&o.features)?;
    out.push(b',');
    out.extend_from_slice(&features[1..features.len() - 1]);
    field(out, "torque_scale_px", &o.torque_scale_px, false)?;
    field(out, "contour", &o.contour, false)?;
    field(out, "segments", &o.segments, false)?;
    field(out, "regions", &o.regions, false)?;
    field(out, "excluded_segments", &o.excluded_segments, false)?;
    key(out, "grasps", false);
    write_grasps(out, &o.grasps);
    field(out, "counts", &o.counts, false)?;
    out.push(b'}');
    Ok(())
}

/// A value serde_json can append to a buffer (so that `extra` fields of different types fit one slice).
pub trait ErasedField {
    fn write_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()>;
}

impl<T: Serialize> ErasedField for T {
    fn write_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
        serde_json::to_writer(out, self)
    }
}

fn field(out: &mut Vec<u8>, name: &str, value: &impl Serialize, first: bool) -> serde_json::Result<()> {
    key(out, name, first);
    serde_json::to_writer(&mut *out, value)
}

/// `"name":` after a comma unless first. Field names are plain ASCII identifiers: nothing to escape.
fn key(out: &mut Vec<u8>, name: &str, first: bool) {
    if !first {
        out.push(b',');
    }
    out.push(b'"');
    out.extend_from_slice(name.as_bytes());
    out.extend_from_slice(b"\":");
}

/// `{"valid":[...],"best":[...],"rejected":[...]}`.
pub fn write_grasps(out: &mut Vec<u8>, lists: &GraspLists) {
    let mut w = Writer::new(out);
    w.out.extend_from_slice(b"{\"valid\":");
    w.list(&lists.valid);
    w.out.extend_from_slice(b",\"best\":");
    w.list(&lists.best);
    w.out.extend_from_slice(b",\"rejected\":");
    w.list(&lists.rejected);
    w.out.push(b'}');
}

/// Where the text of some numbers already sits in the output, keyed by their bits: formatting is a
/// pure function of the bits, so equal bits may copy those bytes instead of formatting again.
#[derive(Clone, Copy)]
struct Memo {
    bits: [u64; 2],
    start: usize,
    end: usize,
}

/// The grasp-list writer and its memos: the normal of each region (the same for every contact on
/// it), the cones' half-angle (atan(mu), the same everywhere), and within a contact its point,
/// which is also its cone's apex. A fifth of a contact's numbers are copies then.
struct Writer<'a> {
    out: &'a mut Vec<u8>,
    normals: Vec<Option<Memo>>,
    half_angle: Option<Memo>,
}

impl<'a> Writer<'a> {
    fn new(out: &'a mut Vec<u8>) -> Self {
        Self {
            out,
            normals: Vec::new(),
            half_angle: None,
        }
    }

    fn list(&mut self, grasps: &[Grasp]) {
        self.out.push(b'[');
        for (i, g) in grasps.iter().enumerate() {
            if i > 0 {
                self.out.push(b',');
            }
            self.grasp(g, None);
        }
        self.out.push(b']');
    }

    /// A grasp; with `object`, that field first (a scene-level entry).
    fn grasp(&mut self, g: &Grasp, object: Option<usize>) {
        let out = &mut *self.out;
        if let Some(id) = object {
            out.extend_from_slice(b"{\"object\":");
            int(out, id);
            out.extend_from_slice(b",\"id\":");
        } else {
            out.extend_from_slice(b"{\"id\":");
        }
        int(out, g.id);
        out.extend_from_slice(b",\"regions\":[");
        for (i, r) in g.regions.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            int(out, *r);
        }
        out.extend_from_slice(if g.is_valid() {
            b"],\"force_closure\":true,\"contacts\":["
        } else {
            b"],\"force_closure\":false,\"contacts\":["
        });
        for (i, c) in g.contacts.iter().enumerate() {
            if i > 0 {
                self.out.push(b',');
            }
            self.contact(c, g.independent_range_px(i));
        }
        let out = &mut *self.out;
        out.extend_from_slice(b"],\"focus\":");
        match g.focus() {
            Some(p) => vec2(out, p),
            None => out.extend_from_slice(b"null"),
        }
        out.extend_from_slice(b",\"quality\":");
        match g.quality() {
            Some(q) => quality(out, q),
            None => out.extend_from_slice(b"null"),
        }
        out.extend_from_slice(b",\"reason\":");
        match g.reason() {
            Some(reason) => {
                out.push(b'"');
                out.extend_from_slice(reason.as_str().as_bytes());
                out.push(b'"');
            }
            None => out.extend_from_slice(b"null"),
        }
        if let Some(a) = g.approach {
            out.extend_from_slice(b",\"approach\":");
            vec3(out, &a);
        }
        if let Some(j) = &g.jaws {
            out.extend_from_slice(b",\"jaws\":{\"center_m\":");
            vec3(out, &j.center_m.coords);
            out.extend_from_slice(b",\"closing_axis\":");
            vec3(out, &j.closing_axis);
            out.extend_from_slice(b",\"opening_m\":");
            float(out, j.opening_m);
            out.push(b'}');
        }
        out.push(b'}');
    }

    fn contact(&mut self, c: &GraspContact, independent_range_px: Option<[f64; 2]>) {
        let out = &mut *self.out;
        out.extend_from_slice(b"{\"region\":");
        int(out, c.region);
        out.extend_from_slice(b",\"point\":");
        let point = memo_vec2(out, c.point, None);
        out.extend_from_slice(b",\"inward_normal\":");
        if self.normals.len() <= c.region {
            self.normals.resize(c.region + 1, None);
        }
        self.normals[c.region] = Some(memo_vec2(out, c.inward_normal, self.normals[c.region]));
        out.extend_from_slice(b",\"beta_px\":");
        float(out, c.beta_px);
        out.extend_from_slice(b",\"independent_range_px\":");
        match independent_range_px {
            Some([lo, hi]) => {
                out.push(b'[');
                float(out, lo);
                out.push(b',');
                float(out, hi);
                out.push(b']');
            }
            None => out.extend_from_slice(b"null"),
        }
        out.extend_from_slice(b",\"cone\":{\"apex\":");
        memo_vec2(out, c.cone.apex, Some(point));
        out.extend_from_slice(b",\"left\":");
        vec2(out, c.cone.left);
        out.extend_from_slice(b",\"right\":");
        vec2(out, c.cone.right);
        out.extend_from_slice(b",\"half_angle_rad\":");
        self.half_angle = Some(memo_float(out, c.cone.half_angle_rad, self.half_angle));
        out.push(b'}');
        if let Some(p) = c.point_m {
            out.extend_from_slice(b",\"point_m\":");
            vec3(out, &p.coords);
        }
        if let Some(n) = c.normal {
            out.extend_from_slice(b",\"normal\":");
            vec3(out, &n);
        }
        out.push(b'}');
    }
}

/// `v` as `[x,y]`, copied from `memo` when its bits match; returns where the text now is.
fn memo_vec2(out: &mut Vec<u8>, v: Vec2, memo: Option<Memo>) -> Memo {
    memoised(out, [v.x.to_bits(), v.y.to_bits()], memo, |out| vec2(out, v))
}

/// `x`, copied from `memo` when its bits match; returns where the text now is.
fn memo_float(out: &mut Vec<u8>, x: f64, memo: Option<Memo>) -> Memo {
    memoised(out, [x.to_bits(), 0], memo, |out| float(out, x))
}

fn memoised(out: &mut Vec<u8>, bits: [u64; 2], memo: Option<Memo>, write: impl FnOnce(&mut Vec<u8>)) -> Memo {
    let start = out.len();
    match memo {
        Some(m) if m.bits == bits => out.extend_from_within(m.start..m.end),
        _ => write(out),
    }
    Memo {
        bits,
        start,
        end: out.len(),
    }
}

fn quality(out: &mut Vec<u8>, q: &Quality) {
    out.extend_from_slice(b"{\"epsilon_l1\":");
    let epsilon = memo_float(out, q.epsilon_l1, None);
    out.extend_from_slice(b",\"min_independent_range_px\":");
    let range = memo_float(out, q.min_independent_range_px, None);
    out.extend_from_slice(b",\"min_friction\":");
    match q.min_friction {
        Some(mu) => float(out, mu),
        None => out.extend_from_slice(b"null"),
    }
    // The score is one of the two (per `rank_by`).
    out.extend_from_slice(b",\"score\":");
    let bits = [q.score.to_bits(), 0];
    let same = [epsilon, range].into_iter().find(|m| m.bits == bits);
    memo_float(out, q.score, same);
    out.push(b'}');
}

fn vec2(out: &mut Vec<u8>, v: Vec2) {
    out.push(b'[');
    float(out, v.x);
    out.push(b',');
    float(out, v.y);
    out.push(b']');
}

/// A point's coordinates or a vector as `[x,y,z]` (nalgebra's serde form).
fn vec3(out: &mut Vec<u8>, v: &Vec3) {
    out.push(b'[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        float(out, *x);
    }
    out.push(b']');
}

fn float(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        out.extend_from_slice(zmij::Buffer::new().format_finite(x).as_bytes());
    } else {
        out.extend_from_slice(b"null");
    }
}

fn int(out: &mut Vec<u8>, n: usize) {
    out.extend_from_slice(itoa::Buffer::new().format(n).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cones::FrictionCone;
    use crate::database::{ImageInfo, Warning};
    use crate::grasps::GraspLists;
    use crate::grasps::Verdict;
    use crate::params::PlanParams;
    use crate::search::Rejection;
    use proptest::prelude::*;

    fn contact(region: usize, x: f64, stereo: bool) -> GraspContact {
        GraspContact {
            region,
            point: Vec2::new(x, -x * 0.5),
            inward_normal: Vec2::new(0.6, -0.8),
            beta_px: x.abs(),
            cone: FrictionCone {
                // The planner's apex is the contact point (the memo path); other contacts differ.
                apex: if region == 0 {
                    Vec2::new(x, -x * 0.5)
                } else {
                    Vec2::new(x, 1e-300)
                },
                left: Vec2::new(-0.0, 1e21),
                right: Vec2::new(123456789.125, 5e-324),
                half_angle_rad: 0.4636476090008061,
            },
            point_m: stereo.then_some(crate::geometry::Point3::new(0.1, -0.2, 1.5)),
            normal: (stereo && region == 1).then_some(Vec3::new(0.0, 0.0, -1.0)),
        }
    }

    /// Even ids have three fingers, odd ones two (with a jaw pose in 3-D).
    fn grasp(id: usize, x: f64, valid: bool, stereo: bool) -> Grasp {
        let fingers = if id.is_multiple_of(2) { 3 } else { 2 };
        let verdict = if valid {
            Verdict::Valid {
                focus: Vec2::new(x * 3.0, 7.0),
                quality: Quality {
                    epsilon_l1: x / 7.0,
                    min_independent_range_px: 2.5,
                    min_friction: (!id.is_multiple_of(3)).then_some(1e-10),
                    score: x / 7.0,
                },
                independent_range_px: (0..fingers)
                    .map(|r| {
                        let x = x + r as f64;
                        [x - 1.0, x + 1.0]
                    })
                    .collect(),
            }
        } else {
            Verdict::Rejected(Rejection::ALL[id % Rejection::ALL.len()])
        };
        Grasp {
            id,
            regions: [id, id + 1, id + 20][..fingers].to_vec(),
            contacts: (0..fingers).map(|r| contact(r, x + r as f64, stereo)).collect(),
            verdict,
            approach: stereo.then_some(Vec3::new(0.0, 0.1, -0.99)),
            jaws: (stereo && fingers == 2).then_some(crate::grasps::JawPose {
                center_m: crate::geometry::Point3::new(0.1, -0.2, 1.5),
                closing_axis: Vec3::new(0.6, 0.0, -0.8),
                opening_m: 0.0425,
            }),
        }
    }

    fn database(xs: &[f64], stereo: bool) -> GraspDatabase {
        let mut db = GraspDatabase::empty(
            ImageInfo {
                width: 640,
                height: 480,
            },
            PlanParams::default(),
            vec![Warning::new("test_warning", "a \"quoted\" message\n")],
        );
        // Two objects, the grasps dealt between them; the second one has a client label.
        for id in 0..2usize {
            let mut grasps = GraspLists::default();
            for (i, &x) in xs.iter().enumerate().filter(|(i, _)| i % 2 == id) {
                let g = grasp(i, x, i % 4 != 3, stereo);
                if g.is_valid() {
                    grasps.valid.push(g);
                } else {
                    grasps.rejected.push(g);
                }
            }
            grasps.best = grasps.valid.iter().take(2).cloned().collect();
            db.objects.push(SceneObject {
                id,
                label: (id == 1).then_some(7),
                features: crate::contour::ObjectFeatures {
                    area_px: 120.5,
                    centroid: Vec2::new(10.0 + id as f64, -0.0),
                    orientation_rad: f64::NAN,
                    major_axis_px: 30.0,
                    minor_axis_px: 4.25,
                    bbox: [1, 2, 30, 40],
                },
                torque_scale_px: 15.0,
                contour: Default::default(),
                segments: Vec::new(),
                regions: Vec::new(),
                excluded_segments: Vec::new(),
                grasps,
                counts: Default::default(),
            });
        }
        db.best = crate::database::scene_best(&db.objects, 3);
        db
    }

    fn same_bytes(db: &GraspDatabase) -> Result<(), TestCaseError> {
        let fast = database_json(db, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let serde = serde_json::to_vec(db).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(String::from_utf8_lossy(&fast), String::from_utf8_lossy(&serde));
        Ok(())
    }

    #[test]
    fn rejection_names_are_the_serde_names() {
        for reason in Rejection::ALL {
            assert_eq!(
                serde_json::to_string(&reason).unwrap(),
                format!("\"{}\"", reason.as_str())
            );
        }
    }

    #[test]
    fn an_empty_database_and_one_with_a_request_id_are_written_as_serde_writes_them() {
        let mut db = database(&[], false);
        same_bytes(&db).unwrap();
        db.request_id = Some("req-\u{e9}\"1\"".to_string());
        same_bytes(&db).unwrap();
    }

    #[test]
    fn non_finite_numbers_are_null_as_in_serde_json() {
        let db = database(
            &[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 1.0, 0.1],
            false,
        );
        same_bytes(&db).unwrap();
        let text = String::from_utf8(database_json(&db, &[]).unwrap()).unwrap();
        assert!(text.contains("\"beta_px\":null"), "NaN and inf as null");
    }

    #[test]
    fn stereo_fields_and_extra_fields_follow_the_flattened_serde_layout() {
        #[derive(Serialize)]
        struct WithExtra<'a> {
            #[serde(flatten)]
            database: &'a GraspDatabase,
            stereo: [f64; 2],
            note: &'a str,
        }
        let db = database(&[3.5, -2.25, 1e-7], true);
        let extra = WithExtra {
            database: &db,
            stereo: [0.5, f64::NAN],
            note: "x",
        };
        let fast = database_json(&db, &[("stereo", &extra.stereo), ("note", &extra.note)]).unwrap();
        assert_eq!(
            String::from_utf8(fast).unwrap(),
            serde_json::to_string(&extra).unwrap()
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

        #[test]
        fn random_grasp_lists_are_written_byte_for_byte_as_serde_writes_them(
            xs in prop::collection::vec(
                prop_oneof![any::<f64>(), -1e6f64..1e6, Just(0.0), Just(f64::MIN_POSITIVE)],
                0..40,
            ),
            stereo in any::<bool>(),
        ) {
            same_bytes(&database(&xs, stereo))?;
        }
    }
}
