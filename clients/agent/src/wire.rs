//! The agent's own, tolerant view of the service's grasp database (docs/api.md, plus the 3-D
//! fields of `/v1/plan/stereo`): only the fields the agent acts on, unknown fields ignored, everything
//! the planar endpoint does not send optional, so the service can grow without breaking robots.

use serde::Deserialize;

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct GraspDatabase {
    #[serde(default)]
    pub api_version: Option<String>,
    /// The service's request id: the agent's plan id.
    #[serde(default)]
    pub request_id: Option<String>,
    #[serde(default)]
    pub grasps: Grasps,
    #[serde(default)]
    pub stereo: Option<serde_json::Value>,
    #[serde(default)]
    pub warnings: Vec<serde_json::Value>,
}

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct Grasps {
    /// The top grasps by score, best first.
    #[serde(default)]
    pub best: Vec<Grasp>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Grasp {
    pub id: u64,
    #[serde(default)]
    pub contacts: Vec<Contact>,
    #[serde(default)]
    pub quality: Option<Quality>,
    /// Unit vector towards the object in the left camera's optical frame (stereo only).
    #[serde(default)]
    pub approach: Option<[f64; 3]>,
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
        let text = r#"{"api_version":"1","request_id":"r1","image":{"width":4,"height":4},
            "grasps":{"valid":[],"rejected":[],"best":[{"id":3,"regions":[0,1,2],"force_closure":true,
            "contacts":[{"region":0,"point":[1.0,2.0],"inward_normal":[0,1],"beta_px":1.0,
            "independent_range_px":[0.0,2.0],"cone":{}}],"focus":null,
            "quality":{"epsilon_l1":0.1,"min_independent_range_px":2.0,"min_friction":0.2,"score":0.3},
            "reason":null}]},"future_field":{"x":1}}"#;
        let db: GraspDatabase = serde_json::from_str(text).expect("tolerant parse");
        assert_eq!(db.request_id.as_deref(), Some("r1"));
        assert_eq!(db.grasps.best[0].contacts[0].point_m, None);
        assert_eq!(db.grasps.best[0].approach, None);
    }

    #[test]
    fn stereo_fields_are_read_when_present() {
        let text = r#"{"grasps":{"best":[{"id":0,"approach":[0,0,1],"contacts":[
            {"point":[1,2],"point_m":[0.1,0.2,0.5],"normal":[1,0,0]}],"quality":null}]},
            "stereo":{"depth_m":0.5}}"#;
        let db: GraspDatabase = serde_json::from_str(text).expect("parse");
        let g = &db.grasps.best[0];
        assert_eq!(g.approach, Some([0.0, 0.0, 1.0]));
        assert_eq!(g.contacts[0].point_m, Some([0.1, 0.2, 0.5]));
        assert!(db.stereo.is_some());
    }

    #[test]
    fn database_with_no_grasps_section_is_empty_not_an_error() {
        let db: GraspDatabase = serde_json::from_str("{}").expect("parse");
        assert!(db.grasps.best.is_empty());
    }
}
