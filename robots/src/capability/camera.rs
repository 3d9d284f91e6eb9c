//! `Camera`: one camera producing pose-annotated frames, and the `FrameRenderer` the simulator
//! draws them with (§1.1, §7.6).

use super::{Pose, RobotError, Stamped};
use std::sync::Arc;

/// The numbers of a config's `[camera]` (§3.1), in back-robots' own terms.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraModel {
    pub width: u32,
    pub height: u32,
    pub mu: [f64; 2],
    pub kappa: [f64; 2],
    pub center: [f64; 2],
    pub crop: [f64; 2],
    pub r: [[f64; 2]; 2],
}

impl CameraModel {
    /// The camera-frame ray through pixel (u, v) (§7.6), κ = 0 (undistorted).
    pub fn ray(&self, u: f64, v: f64) -> [f64; 3] {
        let a = u - (self.center[0] - self.crop[0]);
        let b = v - (self.center[1] - self.crop[1]);
        let (a, b) = (undistort(a, self.kappa[0]), undistort(b, self.kappa[1]));
        let (mx, my) = (self.mu[0] * a, self.mu[1] * b);
        [self.r[0][0] * mx + self.r[0][1] * my, self.r[1][0] * mx + self.r[1][1] * my, 1.0]
    }
}

impl CameraModel {
    /// The pixel (u, v) that a point in the camera frame projects to, the inverse of `ray`;
    /// `None` behind the camera. With κ ≠ 0 the cubic is inverted by Newton steps.
    pub fn pixel(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        if p[2] <= 0.0 {
            return None;
        }
        let (x, y) = (p[0] / p[2], p[1] / p[2]);
        let det = self.r[0][0] * self.r[1][1] - self.r[0][1] * self.r[1][0];
        if det == 0.0 {
            return None;
        }
        let mx = (self.r[1][1] * x - self.r[0][1] * y) / det;
        let my = (-self.r[1][0] * x + self.r[0][0] * y) / det;
        let a = distort(mx / self.mu[0], self.kappa[0]);
        let b = distort(my / self.mu[1], self.kappa[1]);
        Some([a + (self.center[0] - self.crop[0]), b + (self.center[1] - self.crop[1])])
    }
}

/// The inverse of `undistort`: the a with a (1 + κ a²) = target.
fn distort(target: f64, kappa: f64) -> f64 {
    let mut a = target;
    if kappa != 0.0 {
        for _ in 0..20 {
            let f = a * (1.0 + kappa * a * a) - target;
            let df = 1.0 + 3.0 * kappa * a * a;
            if df == 0.0 {
                break;
            }
            a -= f / df;
        }
    }
    a
}

/// Per-axis cubic undistortion, skipped when κ = 0.
fn undistort(a: f64, kappa: f64) -> f64 {
    if kappa == 0.0 {
        a
    } else {
        a * (1.0 + kappa * a * a)
    }
}

/// One pose-annotated frame: 8-bit BGR, row-major, poses in the config frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub stamp: f64,
    pub camera: String,
    pub width: u32,
    pub height: u32,
    pub bgr: Vec<u8>,
    pub camera_pose: Pose,
    pub ee_pose: Pose,
    pub model: CameraModel,
}

/// A box or cylinder as the renderer sees it, in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderObject {
    pub name: String,
    /// Centre of the base, and yaw.
    pub at: [f64; 3],
    pub yaw: f64,
    /// Box x, y, z extents; a cylinder's diameter is `size[0]`, height `size[2]`.
    pub size: [f64; 3],
    pub cylinder: bool,
    pub color: [u8; 3],
    /// A named object of the renderer to draw instead of the plain shape (a scene's `look`).
    pub look: Option<String>,
}

/// What the renderer draws: the table (or floor) plane and the objects on it.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderScene {
    pub surface_z: f64,
    /// x and y extents of the surface, when bounded.
    pub extent: Option<[[f64; 2]; 2]>,
    pub surface_color: [u8; 3],
    /// Whether the surface carries the scene's texture.
    pub textured: bool,
    pub objects: Vec<RenderObject>,
    pub seed: u64,
    /// Where the overhead light hangs (x, y), when the scene says; else over the origin.
    pub light: Option<[f64; 2]>,
    pub water: Option<WaterSurface>,
}

/// Running water over part of the surface (a sink): a rippled sheet `depth` above the surface
/// over `extent` (x and y), its waves as steep as `ripple` (the largest slope).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaterSurface {
    pub extent: [[f64; 2]; 2],
    pub depth: f64,
    pub ripple: f64,
}

/// Draws one frame of `scene` seen from `camera_pose` (world frame) with `model`: 8-bit BGR.
pub trait FrameRenderer: Send + Sync {
    fn render(&self, scene: &RenderScene, model: &CameraModel, camera_pose: &Pose) -> Vec<u8>;
}

impl CameraModel {
    /// The model of a camera that is not there: 0 × 0 pixels.
    pub fn none() -> CameraModel {
        CameraModel {
            width: 0,
            height: 0,
            mu: [0.0; 2],
            kappa: [0.0; 2],
            center: [0.0; 2],
            crop: [0.0; 2],
            r: [[1.0, 0.0], [0.0, 1.0]],
        }
    }
}

pub trait Camera: Send + Sync {
    fn model(&self) -> CameraModel;
    fn hand_offset(&self) -> Result<Pose, RobotError>;
    fn set_hand_offset(&self, offset: Pose) -> Result<(), RobotError>;
    /// Start (or stop) delivering frames; rendering happens only while someone subscribes.
    fn set_subscribed(&self, on: bool) -> Result<(), RobotError>;
    /// Frames produced since the last call, oldest first.
    fn take_frames(&self) -> Result<Vec<Arc<Frame>>, RobotError>;
    /// The newest frame, if any.
    fn latest(&self) -> Result<Option<Stamped<Arc<Frame>>>, RobotError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_inverts_ray() {
        let mut m = CameraModel {
            width: 640,
            height: 400,
            mu: [0.0024, 0.00245],
            kappa: [0.0, 0.0],
            center: [640.0, 400.0],
            crop: [320.0, 200.0],
            r: [[0.0, 1.0], [-1.0, 0.0]],
        };
        for kappa in [0.0, 1e-6] {
            m.kappa = [kappa, kappa];
            for (u, v) in [(0.0, 0.0), (320.0, 200.0), (639.0, 17.5)] {
                let r = m.ray(u, v);
                let p = m.pixel([r[0] * 0.3, r[1] * 0.3, 0.3]).expect("in front of the camera");
                assert!((p[0] - u).abs() < 1e-9 && (p[1] - v).abs() < 1e-9, "{kappa} {u} {v} {p:?}");
            }
        }
        assert_eq!(m.pixel([0.0, 0.0, -1.0]), None);
    }
}
