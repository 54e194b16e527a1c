//! From the service's camera-frame grasp to the hand's base-frame motion: the hand-eye transform, the
//! assignment of the three contacts to fingers, and the grasp and pre-grasp poses.
//!
//! Points map as p_base = base_from_camera * p_camera, directions by its rotation alone.
//! Finger assignment for a thumb-and-two-fingers hand: the thumb takes the contact that opposes the
//! other two most, i.e. the i maximising -n_i . (n_j + n_k) over inward normals n (ties: the lower
//! contact index). The hand frame has z = approach (towards the object), x = from the thumb towards
//! the midpoint of the other two projected onto the plane normal to z, y = z x x; the finger on +y is
//! `index`, the other `middle`. The pre-grasp pose is the grasp pose moved back by the standoff:
//! t_pre = centre - standoff * approach, same orientation.
//!
//! A two-contact (parallel-jaw) grasp ([`place_pair`]): centre = the contacts' midpoint, closing
//! axis = unit contact 0 -> 1, hand frame z = approach, x = the closing axis made orthogonal to z,
//! y = z x x, the same pre-grasp rule, opening = the contacts' distance.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Finger {
    Thumb,
    Index,
    Middle,
}

/// One contact of the grasp, in the robot base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerContact {
    pub finger: Finger,
    /// Index of the contact in the service's grasp (0..3).
    pub contact_index: usize,
    pub point_base_m: Point3<f64>,
    /// Inward surface normal, unit.
    pub normal_base: Vector3<f64>,
}

/// A grasp placed in the base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspGeometry {
    /// Thumb, index, middle, in that order.
    pub fingers: [FingerContact; 3],
    pub centre_base_m: Point3<f64>,
    /// Unit approach direction in the base frame (towards the object).
    pub approach_base: Vector3<f64>,
    /// The hand frame at the grasp centre.
    pub base_from_grasp: Isometry3<f64>,
    /// The hand frame at the pre-grasp pose.
    pub base_from_pregrasp: Isometry3<f64>,
    /// Largest distance between two contacts, m.
    pub span_m: f64,
}

#[derive(Clone, Debug, Error, PartialEq)]
pub enum GeometryError {
    #[error("{what} is not finite")]
    NotFinite { what: &'static str },
    #[error("{what} has length {length:.6}; a unit vector is needed")]
    NotUnit { what: &'static str, length: f64 },
    #[error(
        "the contacts and the approach do not define a hand orientation (contacts collinear with the approach)"
    )]
    Degenerate,
}

/// Tolerated deviation of a service direction from unit length (it is then renormalised).
pub const UNIT_TOLERANCE: f64 = 1e-3;

fn unit(v: Vector3<f64>, what: &'static str) -> Result<Vector3<f64>, GeometryError> {
    if !v.iter().all(|c| c.is_finite()) {
        return Err(GeometryError::NotFinite { what });
    }
    let length = v.norm();
    if (length - 1.0).abs() > UNIT_TOLERANCE {
        return Err(GeometryError::NotUnit { what, length });
    }
    Ok(v / length)
}

/// Place a camera-frame grasp (three contacts with inward normals, an approach) in the base frame.
pub fn place_grasp(
    base_from_camera: &Isometry3<f64>,
    contacts_camera: &[(Point3<f64>, Vector3<f64>); 3],
    approach_camera: Vector3<f64>,
    standoff_m: f64,
) -> Result<GraspGeometry, GeometryError> {
    let mut points = [Point3::origin(); 3];
    let mut normals = [Vector3::zeros(); 3];
    for (i, (p, n)) in contacts_camera.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(GeometryError::NotFinite {
                what: "contact point",
            });
        }
        points[i] = base_from_camera * p;
        normals[i] = base_from_camera.rotation * unit(*n, "contact normal")?;
    }
    let approach = base_from_camera.rotation * unit(approach_camera, "approach")?;

    let thumb = (0..3)
        .map(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            (i, -normals[i].dot(&(normals[j] + normals[k])))
        })
        .fold((0usize, f64::NEG_INFINITY), |best, (i, s)| {
            if s > best.1 { (i, s) } else { best }
        })
        .0;
    let (a, b) = {
        let mut others = [(thumb + 1) % 3, (thumb + 2) % 3];
        others.sort_unstable();
        (others[0], others[1])
    };

    let centre = Point3::from((points[0].coords + points[1].coords + points[2].coords) / 3.0);
    let project = |v: Vector3<f64>| v - approach * approach.dot(&v);
    let towards_fingers = project((points[a].coords + points[b].coords) / 2.0 - points[thumb].coords);
    let x = if towards_fingers.norm() > 1e-9 {
        towards_fingers.normalize()
    } else {
        let along_normal = project(normals[thumb]);
        if along_normal.norm() <= 1e-9 {
            return Err(GeometryError::Degenerate);
        }
        along_normal.normalize()
    };
    let y = approach.cross(&x);
    let rotation =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            x, y, approach,
        ])));
    let side = |i: usize| (points[i] - centre).dot(&y);
    let (index, middle) = if side(b) > side(a) { (b, a) } else { (a, b) };

    let finger = |finger, i: usize| FingerContact {
        finger,
        contact_index: i,
        point_base_m: points[i],
        normal_base: normals[i],
    };
    let span_m = [(0, 1), (1, 2), (0, 2)]
        .iter()
        .map(|&(i, j)| (points[i] - points[j]).norm())
        .fold(0.0, f64::max);
    let pregrasp = centre - approach * standoff_m;
    Ok(GraspGeometry {
        fingers: [
            finger(Finger::Thumb, thumb),
            finger(Finger::Index, index),
            finger(Finger::Middle, middle),
        ],
        centre_base_m: centre,
        approach_base: approach,
        base_from_grasp: Isometry3::from_parts(Translation3::from(centre.coords), rotation),
        base_from_pregrasp: Isometry3::from_parts(Translation3::from(pregrasp.coords), rotation),
        span_m,
    })
}

/// One jaw's contact of a two-contact grasp, in the robot base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JawContact {
    /// Index of the contact in the service's grasp (0 or 1).
    pub contact_index: usize,
    pub point_base_m: Point3<f64>,
    /// Inward surface normal, unit.
    pub normal_base: Vector3<f64>,
}

/// A two-contact (parallel-jaw) grasp placed in the base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct JawGeometry {
    /// Contact 0, contact 1.
    pub jaws: [JawContact; 2],
    /// The contacts' midpoint.
    pub centre_base_m: Point3<f64>,
    /// Unit, from contact 0 towards contact 1.
    pub closing_axis_base: Vector3<f64>,
    /// Unit approach direction (towards the object).
    pub approach_base: Vector3<f64>,
    /// The hand frame at the grasp centre: z = approach, x = the closing axis made orthogonal to z.
    pub base_from_grasp: Isometry3<f64>,
    pub base_from_pregrasp: Isometry3<f64>,
    /// Distance between the contacts, m.
    pub opening_m: f64,
    /// The contacts' separation along the hand's x, the direction the jaws close in, m: what the
    /// jaws must open to and close to. Less than `opening_m` when the contact line tilts out of the
    /// plane across the approach (a box's bottom edge on one side, its top rim on the other, seen
    /// obliquely): the jaws' plates close horizontally whatever the heights of the contacts.
    pub width_m: f64,
}

/// Smallest component of the closing axis across the approach (sine of their angle) that still
/// defines the jaws' orientation.
pub const MIN_CLOSING_ACROSS_APPROACH: f64 = 1e-6;

/// Place a camera-frame two-contact grasp in the base frame: centre = the contacts' midpoint,
/// closing axis = unit contact 0 -> 1, hand frame z = approach, x = the closing axis made
/// orthogonal to z, y = z x x; pre-grasp = the grasp pose moved back by the standoff.
pub fn place_pair(
    base_from_camera: &Isometry3<f64>,
    contacts_camera: &[(Point3<f64>, Vector3<f64>); 2],
    approach_camera: Vector3<f64>,
    standoff_m: f64,
) -> Result<JawGeometry, GeometryError> {
    let mut jaws = [JawContact {
        contact_index: 0,
        point_base_m: Point3::origin(),
        normal_base: Vector3::zeros(),
    }; 2];
    for (i, (p, n)) in contacts_camera.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(GeometryError::NotFinite {
                what: "contact point",
            });
        }
        jaws[i] = JawContact {
            contact_index: i,
            point_base_m: base_from_camera * p,
            normal_base: base_from_camera.rotation * unit(*n, "contact normal")?,
        };
    }
    let approach = base_from_camera.rotation * unit(approach_camera, "approach")?;
    let line = jaws[1].point_base_m - jaws[0].point_base_m;
    let opening_m = line.norm();
    if opening_m <= 1e-9 {
        return Err(GeometryError::Degenerate);
    }
    let closing_axis = line / opening_m;
    let across = closing_axis - approach * approach.dot(&closing_axis);
    if across.norm() <= MIN_CLOSING_ACROSS_APPROACH {
        return Err(GeometryError::Degenerate);
    }
    let x = across.normalize();
    let width_m = line.dot(&x);
    let y = approach.cross(&x);
    let rotation =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            x, y, approach,
        ])));
    let centre = Point3::from((jaws[0].point_base_m.coords + jaws[1].point_base_m.coords) / 2.0);
    let pregrasp = centre - approach * standoff_m;
    Ok(JawGeometry {
        jaws,
        centre_base_m: centre,
        closing_axis_base: closing_axis,
        approach_base: approach,
        base_from_grasp: Isometry3::from_parts(Translation3::from(centre.coords), rotation),
        base_from_pregrasp: Isometry3::from_parts(Translation3::from(pregrasp.coords), rotation),
        opening_m,
        width_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A triangle grasp of a flat object seen from above: the camera looks down z, the approach is +z.
    fn triangle() -> [(Point3<f64>, Vector3<f64>); 3] {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        [
            (Point3::new(-0.03, 0.0, 0.5), Vector3::new(1.0, 0.0, 0.0)),
            (Point3::new(0.03, -0.02, 0.5), Vector3::new(-s, s, 0.0)),
            (Point3::new(0.03, 0.02, 0.5), Vector3::new(-s, -s, 0.0)),
        ]
    }

    #[test]
    fn contact_opposing_the_other_two_is_the_thumb() {
        let g = place_grasp(&Isometry3::identity(), &triangle(), Vector3::z(), 0.05).expect("grasp");
        assert_eq!(g.fingers[0].finger, Finger::Thumb);
        assert_eq!(g.fingers[0].contact_index, 0);
        // x points from the thumb (at -x) to the fingers, z = +z, so y = z x x = +y: index at y = +0.02.
        assert_eq!(g.fingers[1].contact_index, 2);
        assert!(
            (g.span_m - 0.06324555320336758).abs() < 1e-12,
            "span {}",
            g.span_m
        );
    }

    #[test]
    fn pregrasp_is_the_standoff_back_along_the_approach() {
        let g = place_grasp(&Isometry3::identity(), &triangle(), Vector3::z(), 0.05).expect("grasp");
        let back = g.centre_base_m - Point3::from(g.base_from_pregrasp.translation.vector);
        assert!((back - Vector3::new(0.0, 0.0, 0.05)).norm() < 1e-12);
    }

    #[test]
    fn approach_that_is_not_unit_is_refused() {
        let err = place_grasp(
            &Isometry3::identity(),
            &triangle(),
            Vector3::new(0.0, 0.0, 2.0),
            0.05,
        )
        .expect_err("length 2");
        assert_eq!(
            err,
            GeometryError::NotUnit {
                what: "approach",
                length: 2.0
            }
        );
    }

    #[test]
    fn nan_contact_is_refused() {
        let mut c = triangle();
        c[1].0.x = f64::NAN;
        assert!(place_grasp(&Isometry3::identity(), &c, Vector3::z(), 0.05).is_err());
    }

    /// A 6 cm block held across x, seen from above (approach +z), the closing axis tilted 10 deg
    /// up out of the table plane.
    fn pair() -> [(Point3<f64>, Vector3<f64>); 2] {
        let tilt = 10f64.to_radians();
        let half = Vector3::new(tilt.cos(), 0.0, tilt.sin()) * 0.03;
        let centre = Point3::new(0.1, 0.2, 0.5);
        [
            (centre - half, Vector3::new(1.0, 0.0, 0.0)),
            (centre + half, Vector3::new(-1.0, 0.0, 0.0)),
        ]
    }

    #[test]
    fn a_known_pair_gives_its_centre_axis_frame_and_opening() {
        // Base = camera turned half a turn about x and lifted 1 m (the camera looks down).
        let iso = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 1.0),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        );
        let g = place_pair(&iso, &pair(), Vector3::z(), 0.05).expect("pair");
        let tilt = 10f64.to_radians();
        assert!((g.opening_m - 0.06).abs() < 1e-12, "{}", g.opening_m);
        // Along the jaws' x: the contact line's part across the approach, 6 cm cos 10 deg.
        assert!((g.width_m - 0.06 * tilt.cos()).abs() < 1e-12, "{}", g.width_m);
        // Camera (0.1, 0.2, 0.5) -> base (0.1, -0.2, 0.5).
        assert!((g.centre_base_m - Point3::new(0.1, -0.2, 0.5)).norm() < 1e-12);
        assert!((g.closing_axis_base - Vector3::new(tilt.cos(), 0.0, -tilt.sin())).norm() < 1e-12);
        assert!((g.approach_base - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        let m = g.base_from_grasp.rotation.to_rotation_matrix().into_inner();
        // x: the closing axis without its part along the approach; y = z x x.
        assert!((m.column(0) - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12, "{m}");
        assert!((m.column(1) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12, "{m}");
        assert!((m.column(2) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12, "{m}");
        let pre = Point3::from(g.base_from_pregrasp.translation.vector);
        assert!((pre - Point3::new(0.1, -0.2, 0.55)).norm() < 1e-12, "{pre}");
        assert_eq!(g.base_from_pregrasp.rotation, g.base_from_grasp.rotation);
        assert_eq!(g.jaws.map(|j| j.contact_index), [0, 1]);
        assert!((g.jaws[1].normal_base - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn a_closing_axis_along_the_approach_or_coincident_contacts_are_degenerate() {
        let mut along = pair();
        along[0].0 = Point3::new(0.0, 0.0, 0.45);
        along[1].0 = Point3::new(0.0, 0.0, 0.55);
        let err = place_pair(&Isometry3::identity(), &along, Vector3::z(), 0.05).expect_err("along");
        assert_eq!(err, GeometryError::Degenerate);
        let mut same = pair();
        same[1].0 = same[0].0;
        let err = place_pair(&Isometry3::identity(), &same, Vector3::z(), 0.05).expect_err("same");
        assert_eq!(err, GeometryError::Degenerate);
        let mut long = pair();
        long[1].1 = Vector3::new(-2.0, 0.0, 0.0);
        let err = place_pair(&Isometry3::identity(), &long, Vector3::z(), 0.05).expect_err("normal");
        assert!(
            matches!(
                err,
                GeometryError::NotUnit {
                    what: "contact normal",
                    ..
                }
            ),
            "{err}"
        );
    }

    fn arb_isometry() -> impl Strategy<Value = Isometry3<f64>> {
        (
            prop::array::uniform3(-2.0..2.0f64),
            prop::array::uniform3(-3.1..3.1f64),
        )
            .prop_map(|(t, r)| {
                Isometry3::from_parts(
                    Translation3::new(t[0], t[1], t[2]),
                    UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
                )
            })
    }

    fn arb_grasp() -> impl Strategy<Value = [(Point3<f64>, Vector3<f64>); 3]> {
        prop::array::uniform3((prop::array::uniform3(-0.1..0.1f64), -3.1..3.1f64)).prop_map(|cs| {
            cs.map(|(p, angle)| {
                (
                    Point3::new(p[0], p[1], 0.5 + p[2]),
                    Vector3::new(angle.cos(), angle.sin(), 0.0),
                )
            })
        })
    }

    proptest! {
        #[test]
        fn hand_eye_transform_keeps_distances_and_the_hand_frame_is_a_rotation(
            iso in arb_isometry(), contacts in arb_grasp(), standoff in 0.0..0.2f64
        ) {
            let in_camera = place_grasp(&Isometry3::identity(), &contacts, Vector3::z(), standoff);
            let in_base = place_grasp(&iso, &contacts, Vector3::z(), standoff);
            if let (Ok(c), Ok(b)) = (in_camera, in_base) {
                prop_assert!((c.span_m - b.span_m).abs() < 1e-9, "span {} vs {}", c.span_m, b.span_m);
                let r = b.base_from_grasp.rotation.to_rotation_matrix();
                let m = r.matrix();
                prop_assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-9);
                prop_assert!((m.determinant() - 1.0).abs() < 1e-9);
                // The hand's z axis is the approach, mapped to the base.
                let z = m.column(2).into_owned();
                prop_assert!((z - iso.rotation * Vector3::z()).norm() < 1e-9);
                // Every contact, mapped back, is where the service put it (tolerance 1e-9 m).
                for f in &b.fingers {
                    let back = iso.inverse() * f.point_base_m;
                    prop_assert!((back - contacts[f.contact_index].0).norm() < 1e-9);
                }
                // Same assignment in both frames: assignment depends on geometry, not on the frame.
                for (fc, fb) in c.fingers.iter().zip(b.fingers.iter()) {
                    prop_assert_eq!(fc.contact_index, fb.contact_index);
                }
            }
        }

        #[test]
        fn finger_assignment_does_not_depend_on_the_order_of_the_contacts(
            contacts in arb_grasp(), rotate in 0usize..3
        ) {
            let permuted = [contacts[rotate % 3], contacts[(rotate + 1) % 3], contacts[(rotate + 2) % 3]];
            let a = place_grasp(&Isometry3::identity(), &contacts, Vector3::z(), 0.05);
            let b = place_grasp(&Isometry3::identity(), &permuted, Vector3::z(), 0.05);
            if let (Ok(a), Ok(b)) = (a, b) {
                // Ties in the thumb score or the side are measure-zero for random contacts; skip near-ties.
                let score = |g: &GraspGeometry| g.fingers.map(|f| f.point_base_m);
                let near_tie = {
                    let n: Vec<Vector3<f64>> = contacts.iter().map(|c| c.1).collect();
                    let s: Vec<f64> = (0..3).map(|i| -n[i].dot(&(n[(i + 1) % 3] + n[(i + 2) % 3]))).collect();
                    let mut sorted = s.clone();
                    sorted.sort_by(f64::total_cmp);
                    sorted[2] - sorted[1] < 1e-6
                };
                if !near_tie {
                    for (pa, pb) in score(&a).iter().zip(score(&b).iter()) {
                        prop_assert!((pa - pb).norm() < 1e-12);
                    }
                }
            }
        }

        #[test]
        fn a_pair_placed_in_any_base_keeps_its_opening_and_a_right_handed_frame(
            iso in arb_isometry(), contacts in arb_grasp(), standoff in 0.0..0.2f64
        ) {
            let two = [contacts[0], contacts[1]];
            if let Ok(g) = place_pair(&iso, &two, Vector3::z(), standoff) {
                prop_assert!((g.opening_m - (two[1].0 - two[0].0).norm()).abs() < 1e-9);
                let m = g.base_from_grasp.rotation.to_rotation_matrix().into_inner();
                prop_assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-9);
                prop_assert!((m.determinant() - 1.0).abs() < 1e-9);
                prop_assert!((m.column(2) - g.approach_base).norm() < 1e-9);
                // x lies in the plane of the closing axis and the approach, on the closing side.
                prop_assert!(m.column(0).dot(&g.closing_axis_base) > 0.0);
                prop_assert!(m.column(1).dot(&g.closing_axis_base).abs() < 1e-9);
                let back = g.centre_base_m - Point3::from(g.base_from_pregrasp.translation.vector);
                prop_assert!((back - g.approach_base * standoff).norm() < 1e-9);
            }
        }

        #[test]
        fn pregrasp_is_always_standoff_metres_behind_the_centre(
            iso in arb_isometry(), contacts in arb_grasp(), standoff in 0.0..0.2f64
        ) {
            if let Ok(g) = place_grasp(&iso, &contacts, Vector3::z(), standoff) {
                let back = g.centre_base_m - Point3::from(g.base_from_pregrasp.translation.vector);
                prop_assert!((back.norm() - standoff).abs() < 1e-9);
                prop_assert!(back.dot(&g.approach_base) >= -1e-12);
            }
        }
    }
}
