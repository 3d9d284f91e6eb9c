//! Conversions between the language's seven-number pose `[px, py, pz, qx, qy, qz, qw]` and
//! nalgebra isometries, and URDF-style origins (xyz + fixed-axis rpy).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// A URDF `<origin xyz rpy>`: translation, then R = Rz(yaw)·Ry(pitch)·Rx(roll).
pub fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// `[px, py, pz, qx, qy, qz, qw]` as an isometry; the quaternion is normalised, and `None` when
/// it has zero length or a component is not finite.
pub fn isometry_from_pose(p: &[f64; 7]) -> Option<Isometry3<f64>> {
    if p.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let q = Quaternion::new(p[6], p[3], p[4], p[5]);
    if q.norm() == 0.0 {
        return None;
    }
    Some(Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), UnitQuaternion::from_quaternion(q)))
}

/// An isometry as `[px, py, pz, qx, qy, qz, qw]`.
pub fn pose_from_isometry(t: &Isometry3<f64>) -> [f64; 7] {
    let v: Vector3<f64> = t.translation.vector;
    let q = t.rotation.quaternion();
    [v.x, v.y, v.z, q.i, q.j, q.k, q.w]
}
