//! The camera model (vision.md §3): intrinsics and hand offset, per-axis cubic undistortion,
//! pixel → ray, projection, the two focal surfaces, and frame tilt.

use crate::error::{Result, VisionError};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

pub type Iso3 = Isometry3<f64>;

/// One camera: size, magnification, distortion, principal point, the signed permutation from
/// pixel axes to camera axes, and the camera's pose in the end-effector frame (T_EC).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraModel {
    pub id: String,
    pub width: u32,
    pub height: u32,
    /// (μx, μy): metres per pixel per metre of depth.
    pub mu: [f64; 2],
    /// (κx, κy): per-axis cubic distortion.
    pub kappa: [f64; 2],
    /// (c_u, c_v) in pixels.
    pub principal: [f64; 2],
    /// [[p00, p01], [p10, p11]].
    pub perm: [[i8; 2]; 2],
    pub hand_offset: Iso3,
}

/// The wrist cameras' hand offset of §3.1: p = (0.03815, 0.01144, 0.01589), q = identity.
fn wrist_offset() -> Iso3 {
    Isometry3::from_parts(Translation3::new(0.03815, 0.01144, 0.01589), UnitQuaternion::identity())
}

impl CameraModel {
    /// Baxter's wrist camera, 640 × 400.
    pub fn baxter_wrist() -> CameraModel {
        CameraModel {
            id: "baxter_wrist".into(),
            width: 640,
            height: 400,
            mu: [0.0024, 0.00245],
            kappa: [0.0, 0.0],
            principal: [320.0, 200.0],
            perm: [[0, 1], [-1, 0]],
            hand_offset: wrist_offset(),
        }
    }

    /// The half-size wrist camera of the CI corpora, 320 × 200: Baxter's with pixels twice as
    /// large.
    pub fn ci_wrist() -> CameraModel {
        CameraModel {
            id: "ci_wrist".into(),
            width: 320,
            height: 200,
            mu: [0.0048, 0.0049],
            principal: [160.0, 100.0],
            ..CameraModel::baxter_wrist()
        }
    }

    /// A preset by name (`baxter_wrist`, `ci_wrist`).
    pub fn preset(name: &str) -> Option<CameraModel> {
        match name {
            "baxter_wrist" => Some(CameraModel::baxter_wrist()),
            "ci_wrist" => Some(CameraModel::ci_wrist()),
            _ => None,
        }
    }

    /// §3.1's validation: sizes, μ, principal point, permutation, hand offset, and κ small
    /// enough that the distortion stays monotonic over the image.
    pub fn validate(&self) -> Result<()> {
        let bad = |reason: String| Err(VisionError::BadCamera { camera: self.id.clone(), reason });
        for (name, n) in [("width", self.width), ("height", self.height)] {
            if !(1..=16384).contains(&n) {
                return bad(format!("{name} {n} is outside 1..=16384"));
            }
        }
        for (axis, m) in ["x", "y"].iter().zip(self.mu) {
            if !(m.is_finite() && m > 0.0 && m <= 0.1) {
                return bad(format!("mu{axis} = {m} is outside (0, 0.1]"));
            }
        }
        if !self.principal.iter().all(|c| c.is_finite()) {
            return bad("the principal point is not finite".into());
        }
        let p = self.perm;
        let det = i32::from(p[0][0]) * i32::from(p[1][1]) - i32::from(p[0][1]) * i32::from(p[1][0]);
        // A signed permutation: entries in {−1, 0, 1}, determinant ±1, and orthogonal (one
        // nonzero per row and column), as projection's use of the transpose needs.
        let one_per_row = p.iter().all(|r| r.iter().filter(|v| **v != 0).count() == 1);
        let one_per_col = (0..2).all(|c| p.iter().filter(|r| r[c] != 0).count() == 1);
        if p.iter().flatten().any(|v| !(-1..=1).contains(v)) || det.abs() != 1 || !one_per_row || !one_per_col {
            return bad(format!("the axis permutation {p:?} is not a signed permutation"));
        }
        let t = self.hand_offset.translation.vector;
        let q = self.hand_offset.rotation.quaternion();
        if !t.iter().chain(q.coords.iter()).all(|v| v.is_finite()) || (q.norm() - 1.0).abs() > 1e-6 {
            return bad("the hand offset is not a finite rigid pose".into());
        }
        let a_max = [
            (0.0 - self.principal[0]).abs().max((f64::from(self.width) - 1.0 - self.principal[0]).abs()),
            (0.0 - self.principal[1]).abs().max((f64::from(self.height) - 1.0 - self.principal[1]).abs()),
        ];
        for ((axis, k), a) in ["x", "y"].iter().zip(self.kappa).zip(a_max) {
            if !k.is_finite() {
                return bad(format!("kappa{axis} is not finite"));
            }
            if k < 0.0 && 3.0 * k.abs() * a * a >= 1.0 {
                return bad(format!("kappa{axis} = {k} makes the distortion fold over inside the image"));
            }
        }
        Ok(())
    }

    /// â of pixel offset `a` on axis 0 (x) or 1 (y): the real root of â + κâ³ = a.
    pub fn undistort(&self, axis: usize, a: f64) -> f64 {
        undistort(a, self.kappa[axis])
    }

    /// The undistorted offsets of every pixel centre: `ahat[u]` and `bhat[v]`.
    pub fn tables(&self) -> (Vec<f64>, Vec<f64>) {
        let ahat = (0..self.width).map(|u| self.undistort(0, f64::from(u) - self.principal[0])).collect();
        let bhat = (0..self.height).map(|v| self.undistort(1, f64::from(v) - self.principal[1])).collect();
        (ahat, bhat)
    }

    /// P of §3.4: d_C = P·(â, b̂, 1).
    pub fn intrinsic_matrix(&self) -> Matrix3<f64> {
        let [[p00, p01], [p10, p11]] = self.perm.map(|r| r.map(f64::from));
        let [mx, my] = self.mu;
        Matrix3::new(p00 * mx, p01 * my, 0.0, p10 * mx, p11 * my, 0.0, 0.0, 0.0, 1.0)
    }

    /// The camera-frame direction (unit z) through the real pixel (u, v).
    pub fn direction(&self, u: f64, v: f64) -> Vector3<f64> {
        let ah = self.undistort(0, u - self.principal[0]);
        let bh = self.undistort(1, v - self.principal[1]);
        self.intrinsic_matrix() * Vector3::new(ah, bh, 1.0)
    }

    /// The real pixel a camera-frame point projects to (§3.3); `None` unless it is in front.
    pub fn project(&self, p: &Vector3<f64>) -> Option<[f64; 2]> {
        // NaN depths are not in front either.
        if p.z.is_nan() || p.z <= 0.0 {
            return None;
        }
        let (x, y) = (p.x / p.z, p.y / p.z);
        // perm is orthogonal: (μx â, μy b̂) = permᵀ·(x', y').
        let [[p00, p01], [p10, p11]] = self.perm.map(|r| r.map(f64::from));
        let ah = (p00 * x + p10 * y) / self.mu[0];
        let bh = (p01 * x + p11 * y) / self.mu[1];
        let a = ah * (1.0 + self.kappa[0] * ah * ah);
        let b = bh * (1.0 + self.kappa[1] * bh * bh);
        Some([a + self.principal[0], b + self.principal[1]])
    }
}

/// Newton from â = a until |Δ| < 1e-12 or 20 iterations; κ = 0 gives a exactly.
fn undistort(a: f64, kappa: f64) -> f64 {
    if kappa == 0.0 {
        return a;
    }
    let mut x = a;
    for _ in 0..20 {
        let f = x + kappa * x * x * x - a;
        let d = 1.0 + 3.0 * kappa * x * x;
        if d == 0.0 || !d.is_finite() {
            break;
        }
        let step = f / d;
        x -= step;
        if step.abs() < 1e-12 {
            break;
        }
    }
    x
}

/// Where a render casts each ray (§3.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FocalSurface {
    /// The plane Z_M = h (metres above the table).
    Height(f64),
    /// Ein's plane at camera-frame depth z, perpendicular to each camera's optical axis.
    CameraDepth(f64),
}

/// One frame's camera in the map frame: its centre and A = R_MC·P (so D = A·(â, b̂, 1)).
#[derive(Clone, Copy, Debug)]
pub struct RayGeometry {
    pub origin: Point3<f64>,
    pub a: Matrix3<f64>,
}

impl RayGeometry {
    /// For a camera at `t_mc` (camera pose in the map frame).
    pub fn new(camera: &CameraModel, t_mc: &Iso3) -> RayGeometry {
        RayGeometry {
            origin: Point3::from(t_mc.translation.vector),
            a: t_mc.rotation.to_rotation_matrix().matrix() * camera.intrinsic_matrix(),
        }
    }

    /// The map-frame direction D of undistorted offsets (â, b̂).
    pub fn direction(&self, ah: f64, bh: f64) -> Vector3<f64> {
        self.a * Vector3::new(ah, bh, 1.0)
    }

    /// The map-frame (x, y) where the ray (â, b̂) meets the surface, and the ray parameter t
    /// (camera-frame depth); `None` when the ray does not reach a `Height` plane in front.
    pub fn hit(&self, surface: FocalSurface, ah: f64, bh: f64) -> Option<([f64; 2], f64)> {
        let d = self.direction(ah, bh);
        let o = self.origin;
        match surface {
            FocalSurface::Height(h) => {
                let t = (h - o.z) / d.z;
                (t > 0.0 && t.is_finite()).then(|| ([o.x + t * d.x, o.y + t * d.y], t))
            }
            FocalSurface::CameraDepth(z) => Some(([o.x + z * d.x, o.y + z * d.y], z)),
        }
    }

    /// Tilt (§3.5): the angle between the optical axis and −Z_M.
    pub fn tilt(&self) -> f64 {
        let axis = self.a * Vector3::new(0.0, 0.0, 1.0);
        (-axis.z / axis.norm()).clamp(-1.0, 1.0).acos()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn undistortion_of_section_23_test_4() {
        let ah = undistort(300.0, 8e-7);
        assert!((ah - 282.04986651378).abs() < 1e-9, "{ah}");
        assert!((ah + 8e-7 * ah.powi(3) - 300.0).abs() < 1e-9);
        assert_eq!(undistort(300.0, 0.0), 300.0);
    }

    #[test]
    fn validation_refuses_what_section_23_test_7_lists() {
        assert!(CameraModel::baxter_wrist().validate().is_ok());
        assert!(CameraModel::ci_wrist().validate().is_ok());
        let mut c = CameraModel::baxter_wrist();
        c.mu[0] = 0.0;
        assert!(matches!(c.validate(), Err(VisionError::BadCamera { .. })));
        let mut c = CameraModel::baxter_wrist();
        c.perm = [[1, 1], [0, 1]];
        assert!(matches!(c.validate(), Err(VisionError::BadCamera { .. })));
        let mut c = CameraModel::baxter_wrist();
        c.kappa[0] = -1e-5;
        assert!(matches!(c.validate(), Err(VisionError::BadCamera { .. })));
        c.kappa[0] = -1e-6;
        assert!(c.validate().is_ok());
    }

    #[test]
    fn projection_inverts_the_ray_and_refuses_points_behind() {
        let mut c = CameraModel::baxter_wrist();
        c.kappa = [0.0, 8e-7];
        for (u, v) in [(0.0, 0.0), (320.0, 200.0), (639.0, 17.25), (100.5, 399.0)] {
            let d = c.direction(u, v);
            let px = c.project(&(d * 0.3)).unwrap_or([f64::NAN; 2]);
            assert!((px[0] - u).abs() < 1e-6 && (px[1] - v).abs() < 1e-6, "{u} {v} {px:?}");
        }
        assert_eq!(c.project(&Vector3::new(0.0, 0.0, -1.0)), None);
        assert_eq!(c.project(&Vector3::new(0.1, 0.0, 0.0)), None);
    }
}
