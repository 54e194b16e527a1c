//! Occluding edges of a depth frame: 4-neighbours whose depths differ by more than
//! max([`JUMP_SHARE`] z, [`MIN_JUMP_M`]) lie on two surfaces, one in front of the other (a
//! fraction of the depth, as a sensor's noise and quantisation grow with it). The depth step cuts
//! objects there ([`super::depth`]) and the crease step never compares normals across one
//! ([`super::crease`]).

/// Relative depth difference between 4-neighbours that is an occluding edge.
pub const JUMP_SHARE: f64 = 0.03;

/// The smallest depth difference between 4-neighbours that is an occluding edge, m.
pub const MIN_JUMP_M: f64 = 0.015;

/// The depth difference between neighbours at depth `z_m` that is an occluding edge, m.
pub fn jump_m(z_m: f64) -> f64 {
    (JUMP_SHARE * z_m).max(MIN_JUMP_M)
}
