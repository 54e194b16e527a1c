//! The agent's own, tolerant view of the service's grasp database (docs/api.md, api_version "2",
//! plus the 3-D fields of `/v1/plan/stereo`): only the fields the agent acts on (the objects' ids
//! and outlines, the scene's `best` grasps, the warnings), unknown fields ignored, everything the
//! planar endpoint does not send optional, so the service can grow without breaking robots.

use serde::Deserialize;

/// The answer of `/v1/plan` and `/v1/plan/stereo` (api_version "2"): the objects planned and the
/// scene's `best` grasps across them, each naming its object.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct GraspDatabase {
    #[serde(default)]
    pub api_version: Option<String>,
    /// The service's request id: the agent's plan id.
    #[serde(default)]
    pub request_id: Option<String>,
    /// The objects planned (every one found, or the one under `at`).
    #[serde(default)]
    pub objects: Vec<SceneObject>,
    /// The top grasps across the objects by score, best first.
    #[serde(default)]
    pub best: Vec<Grasp>,
    #[serde(default)]
    pub stereo: Option<serde_json::Value>,
    /// The scene in 3-D (RGB-D and stereo answers): the support plane and each object's centroid,
    /// height and top plane. What `[scene] target_m` chooses from.
    #[serde(default)]
    pub scene: Option<Scene>,
    #[serde(default)]
    pub warnings: Vec<Warning>,
}

/// The answer's `scene` part. Every field optional: the agent reads what is there.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct Scene {
    /// The intrinsics the 3-D values were computed with.
    #[serde(default)]
    pub camera: Option<Intrinsics>,
    #[serde(default)]
    pub support_plane: Option<Plane>,
    #[serde(default)]
    pub objects: Vec<SceneObject3d>,
}

/// Pinhole intrinsics, px.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

/// A plane `normal . X = offset_m` in the camera's optical frame.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct Plane {
    #[serde(default)]
    pub normal: Option<[f64; 3]>,
    #[serde(default)]
    pub offset_m: Option<f64>,
    #[serde(default)]
    pub rms_m: Option<f64>,
    #[serde(default)]
    pub inliers: Option<u64>,
}

/// One object of the scene part, by the same `id` as in `objects`.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct SceneObject3d {
    pub id: u64,
    /// Centroid of its 3-D points in the camera's optical frame, m; None without depth on it.
    #[serde(default)]
    pub centroid_m: Option<[f64; 3]>,
    /// Height of its top above the support plane, m.
    #[serde(default)]
    pub height_m: Option<f64>,
    #[serde(default)]
    pub top_plane: Option<Plane>,
    #[serde(default)]
    pub depth_m: Option<f64>,
    #[serde(default)]
    pub metres_per_px: Option<f64>,
    #[serde(default)]
    pub major_axis_m: Option<f64>,
    #[serde(default)]
    pub minor_axis_m: Option<f64>,
    #[serde(default)]
    pub finger_radius_px: Option<f64>,
    #[serde(default)]
    pub pixels: Option<u64>,
    #[serde(default)]
    pub depth_pixels: Option<u64>,
    /// `depth_pixels / pixels`.
    #[serde(default)]
    pub coverage: Option<f64>,
}

impl GraspDatabase {
    /// Whether a warning with this code came back.
    pub fn warned(&self, code: &str) -> bool {
        self.warnings.iter().any(|w| w.code == code)
    }
}

/// What the agent reads of an object: its id and where it is in the image.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct SceneObject {
    /// Rank by area among every object found (0 = largest).
    pub id: u64,
    /// Centre of mass, px.
    #[serde(default)]
    pub centroid: Option<[f64; 2]>,
    /// `[x0, y0, x1, y1]`, pixel edges, x1 and y1 exclusive.
    #[serde(default)]
    pub bbox: Option<[u32; 4]>,
    #[serde(default)]
    pub contour: Contour,
}

/// The object's outline: the polygon's vertices, px.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct Contour {
    #[serde(default)]
    pub vertices: Vec<[f64; 2]>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Warning {
    pub code: String,
    #[serde(default)]
    pub message: Option<String>,
    /// The object it concerns, when it concerns one.
    #[serde(default)]
    pub object: Option<u64>,
}

/// A grasp of the scene's `best` list.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Grasp {
    /// The `id` of the object it grasps.
    pub object: u64,
    /// The grasp's id within its object's lists.
    pub id: u64,
    #[serde(default)]
    pub contacts: Vec<Contact>,
    #[serde(default)]
    pub quality: Option<Quality>,
    /// Unit vector towards the object in the left camera's optical frame (stereo only).
    #[serde(default)]
    pub approach: Option<[f64; 3]>,
    /// A two-contact grasp's jaws in the same frame (3-D answers with `fingers = 2`).
    #[serde(default)]
    pub jaws: Option<Jaws>,
}

/// Where a parallel jaw closes, camera optical frame: the service's view of the two contacts.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub struct Jaws {
    /// The contacts' midpoint, m.
    pub center_m: [f64; 3],
    /// Unit, contact 0 -> contact 1.
    pub closing_axis: [f64; 3],
    /// The contacts' distance, m.
    pub opening_m: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Contact {
    #[serde(default)]
    pub region: Option<u64>,
    /// Image point, px.
    pub point: [f64; 2],
    /// Contact point in the rectified left camera's optical frame, m (stereo only).
    #[serde(default)]
    pub point_m: Option<[f64; 3]>,
    /// Inward surface normal in the same frame (stereo only).
    #[serde(default)]
    pub normal: Option<[f64; 3]>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub struct Quality {
    pub epsilon_l1: f64,
    pub min_independent_range_px: f64,
    #[serde(default)]
    pub min_friction: Option<f64>,
    #[serde(default)]
    pub score: Option<f64>,
}

/// An RFC 9457 problem body; every field optional because proxies answer with anything.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct Problem {
    #[serde(default)]
    pub code: Option<String>,
    #[serde(default)]
    pub title: Option<String>,
    #[serde(default)]
    pub detail: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_database_without_3d_fields_parses() {
        let text = r#"{"api_version":"2","request_id":"r1","image":{"width":4,"height":4},
            "objects":[{"id":0,"area_px":9.0,"centroid":[1.5,2.5],"bbox":[0,1,3,4],
            "contour":{"vertices":[[0,1],[0,4],[3,4],[3,1]],"reflex":[false,false,false,false]},
            "grasps":{"valid":[],"best":[],"rejected":[]},"counts":{}}],
            "best":[{"object":0,"id":3,"regions":[0,1,2],"force_closure":true,
            "contacts":[{"region":0,"point":[1.0,2.0],"inward_normal":[0,1],"beta_px":1.0,
            "independent_range_px":[0.0,2.0],"cone":{}}],"focus":null,
            "quality":{"epsilon_l1":0.1,"min_independent_range_px":2.0,"min_friction":0.2,"score":0.3},
            "reason":null}],"warnings":[{"code":"roi_clipped","message":"m","object":0}],
            "future_field":{"x":1}}"#;
        let db: GraspDatabase = serde_json::from_str(text).expect("tolerant parse");
        assert_eq!(db.request_id.as_deref(), Some("r1"));
        assert_eq!(db.objects[0].contour.vertices.len(), 4);
        assert_eq!(db.objects[0].bbox, Some([0, 1, 3, 4]));
        assert_eq!((db.best[0].object, db.best[0].id), (0, 3));
        assert_eq!(db.best[0].contacts[0].point_m, None);
        assert_eq!(db.best[0].approach, None);
        assert!(db.warned("roi_clipped") && !db.warned("no_object_at"));
    }

    #[test]
    fn stereo_fields_are_read_when_present() {
        let text = r#"{"best":[{"object":1,"id":0,"approach":[0,0,1],"contacts":[
            {"point":[1,2],"point_m":[0.1,0.2,0.5],"normal":[1,0,0]}],"quality":null}],
            "stereo":{"depth_m":0.5}}"#;
        let db: GraspDatabase = serde_json::from_str(text).expect("parse");
        let g = &db.best[0];
        assert_eq!(g.approach, Some([0.0, 0.0, 1.0]));
        assert_eq!(g.contacts[0].point_m, Some([0.1, 0.2, 0.5]));
        assert!(db.stereo.is_some());
        assert_eq!(g.jaws, None);
        let pair = r#"{"object":0,"id":1,"contacts":[],"jaws":{"center_m":[0.1,0,0.5],
            "closing_axis":[1,0,0],"opening_m":0.06,"later":1}}"#;
        let g: Grasp = serde_json::from_str(pair).expect("jaws");
        assert_eq!(
            g.jaws,
            Some(Jaws {
                center_m: [0.1, 0.0, 0.5],
                closing_axis: [1.0, 0.0, 0.0],
                opening_m: 0.06
            })
        );
    }

    #[test]
    fn the_scene_part_is_read_with_every_field_optional() {
        let text = r#"{"scene":{"camera":{"fx":525,"fy":525,"cx":319.5,"cy":239.5},
            "support_plane":{"normal":[0,-0.6,-0.8],"offset_m":-0.9,"rms_m":0.001,"inliers":900},
            "objects":[{"id":0,"centroid_m":[0.01,0.02,0.8],"height_m":0.05,"top_plane":null,
            "depth_m":0.78,"metres_per_px":0.0015,"major_axis_m":0.1,"minor_axis_m":0.05,
            "finger_radius_px":4.0,"pixels":3000,"depth_pixels":2900,"coverage":0.97,"future":1},
            {"id":1,"centroid_m":null}]}}"#;
        let db: GraspDatabase = serde_json::from_str(text).expect("parse");
        let scene = db.scene.expect("scene part");
        assert_eq!(scene.camera.map(|c| c.fx), Some(525.0));
        assert_eq!(scene.support_plane.and_then(|p| p.inliers), Some(900));
        assert_eq!(scene.objects[0].centroid_m, Some([0.01, 0.02, 0.8]));
        assert_eq!(scene.objects[0].depth_pixels, Some(2900));
        assert_eq!(scene.objects[0].coverage, Some(0.97));
        assert_eq!(
            scene.objects[1],
            SceneObject3d {
                id: 1,
                ..SceneObject3d::default()
            }
        );
        let bare: GraspDatabase = serde_json::from_str(r#"{"scene":{}}"#).expect("parse");
        assert_eq!(bare.scene, Some(Scene::default()));
        assert_eq!(
            serde_json::from_str::<GraspDatabase>("{}").expect("parse").scene,
            None
        );
    }

    #[test]
    fn database_with_no_objects_or_best_is_empty_not_an_error() {
        let db: GraspDatabase = serde_json::from_str("{}").expect("parse");
        assert!(db.best.is_empty() && db.objects.is_empty());
    }

    #[test]
    fn a_scene_grasp_without_its_object_is_refused_rather_than_guessed() {
        let err = serde_json::from_str::<GraspDatabase>(r#"{"best":[{"id":0}]}"#).expect_err("no object");
        assert!(err.to_string().contains("object"), "{err}");
    }
}
