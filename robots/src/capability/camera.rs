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
}

/// Draws one frame of `scene` seen from `camera_pose` (world frame) with `model`: 8-bit BGR.
pub trait FrameRenderer: Send + Sync {
    fn render(&self, scene: &RenderScene, model: &CameraModel, camera_pose: &Pose) -> Vec<u8>;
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
