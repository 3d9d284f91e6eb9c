//! Pose maths (§6.10) with nalgebra: Hamilton products, (x, y, z, w) quaternions, f64 throughout.
//! A pose is `[px, py, pz, qx, qy, qz, qw]`; every function normalises its input quaternions and
//! returns `None` for a zero quaternion.

use nalgebra::{Quaternion, Vector3};

fn quat(p: &[f64; 7]) -> Option<Quaternion<f64>> {
    let q = Quaternion::new(p[6], p[3], p[4], p[5]);
    let n = q.norm();
    if n == 0.0 || !n.is_finite() {
        return None;
    }
    Some(q / n)
}

fn normalized(q: Quaternion<f64>) -> Option<Quaternion<f64>> {
    let n = q.norm();
    if n == 0.0 || !n.is_finite() {
        return None;
    }
    Some(q / n)
}

/// R(q)·v = q ⊗ (v, 0) ⊗ conj(q), for a unit q.
fn rotate(q: &Quaternion<f64>, v: Vector3<f64>) -> Vector3<f64> {
    let r = q * Quaternion::from_imag(v) * q.conjugate();
    r.imag()
}

fn pack(p: Vector3<f64>, q: Quaternion<f64>) -> [f64; 7] {
    [p.x, p.y, p.z, q.i, q.j, q.k, q.w]
}

fn pos(p: &[f64; 7]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// `a` expressed in the frame `f`.
pub fn relative_to(a: &[f64; 7], f: &[f64; 7]) -> Option<[f64; 7]> {
    let (qa, qf) = (quat(a)?, quat(f)?);
    let qfc = qf.conjugate();
    let p = rotate(&qfc, pos(a) - pos(f));
    Some(pack(p, normalized(qfc * qa)?))
}

/// The relative pose `r` applied in the frame `b`.
pub fn apply_relative(r: &[f64; 7], b: &[f64; 7]) -> Option<[f64; 7]> {
    let (qr, qb) = (quat(r)?, quat(b)?);
    let p = pos(b) + rotate(&qb, pos(r));
    Some(pack(p, normalized(qb * qr)?))
}

/// q' = norm(q̂ ⊗ Rx(yaw) ⊗ Ry(pitch) ⊗ Rz(roll)): Ein's naming, rotations about the pose's own axes.
pub fn rpy_on_q(p: &[f64; 7], roll: f64, pitch: f64, yaw: f64) -> Option<[f64; 7]> {
    let q = quat(p)?;
    let half = |t: f64| ((t / 2.0).sin(), (t / 2.0).cos());
    let (sx, cx) = half(yaw);
    let (sy, cy) = half(pitch);
    let (sz, cz) = half(roll);
    let rx = Quaternion::new(cx, sx, 0.0, 0.0);
    let ry = Quaternion::new(cy, 0.0, sy, 0.0);
    let rz = Quaternion::new(cz, 0.0, 0.0, sz);
    Some(pack(pos(p), normalized(q * rx * ry * rz)?))
}
