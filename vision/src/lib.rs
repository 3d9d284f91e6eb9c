//! Light-field vision (vision.md): the camera model, colour, streams of pose-annotated frames,
//! the map grid, synthetic photographs, focus sweeps and depth, map images, the synthetic tabletop
//! renderer, and the Back words. Only `words` knows the VM.

pub mod calib;
pub mod camera;
pub mod color;
pub mod compat;
pub mod discrepancy;
pub mod epi;
pub mod error;
pub mod eval;
pub mod grid;
pub mod image_out;
pub mod labelling;
pub mod model;
pub mod poses;
pub mod progress_bar;
pub mod reflection;
pub mod render;
pub mod scene;
pub mod stream;
pub mod sweep;
pub mod words;

pub use camera::{CameraModel, FocalSurface, Iso3, RayGeometry};
pub use compat::EinCompat;
pub use error::{Result, VisionError};
pub use grid::{CellStats, GridSpec, StatsMap, SumsMap};
pub use render::{render, render_into, NoProgress, Progress, RenderReport, RenderSettings};
pub use scene::{GroundTruth, Quality, ScanSpec, SceneSpec};
pub use stream::{
    interpolate_pose, interpolate_pose_with, CameraFeed, FeedBatch, FeedImage, Frame, Mask, RecordStats, Stream,
};
pub use sweep::{planes, sweep, DepthRegisters, DepthRule, DepthSettings, MarginalWeight, SweepResult};
pub use words::{VisionConfig, VisionPack};
