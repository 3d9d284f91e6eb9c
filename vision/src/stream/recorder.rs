//! Recording (vision.md §5.2): a camera feed hands over timestamped images and end-effector
//! poses; the recorder keeps the last 10 s of poses, interpolates each image's pose (or takes
//! the one it came with), and appends good frames to the stream, counting every image it drops.

use super::{interpolate_pose_with, Frame, Stream};
use crate::camera::{CameraModel, Iso3};
use std::collections::VecDeque;
use std::sync::Arc;

/// One image of a feed: its time, 8-bit RGB pixels, and its EE pose when the feed knows it.
#[derive(Clone, Debug, PartialEq)]
pub struct FeedImage {
    pub t: f64,
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
    pub ee_pose: Option<Iso3>,
}

/// What a feed has produced since it was last drained.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeedBatch {
    pub images: Vec<FeedImage>,
    /// (t, T_BE) samples on the images' clock.
    pub poses: Vec<(f64, Iso3)>,
}

/// A camera the host attaches (a robot's wrist camera, the synthetic renderer).
pub trait CameraFeed: Send + Sync {
    fn model(&self) -> CameraModel;
    fn drain(&self) -> FeedBatch;
    /// Recording started or stopped (a simulated camera renders only while someone records).
    fn set_active(&self, _on: bool) {}
}

/// What a recording kept and dropped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RecordStats {
    pub kept: usize,
    pub no_pose: usize,
    pub size_mismatch: usize,
    pub bad_pose: usize,
    pub pending_dropped: usize,
}

impl RecordStats {
    pub fn dropped(&self) -> usize {
        self.no_pose + self.size_mismatch + self.bad_pose + self.pending_dropped
    }
}

/// How long poses are kept, and the widest gap between two samples an image may fall into.
const KEEP_POSES_S: f64 = 10.0;
pub const DEFAULT_MAX_POSE_GAP: f64 = 0.1;

fn good_pose(p: &Iso3) -> bool {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    t.iter().chain(q.coords.iter()).all(|v| v.is_finite()) && (q.norm() - 1.0).abs() <= 1e-3
}

/// A recording in progress from one feed.
pub struct Recorder {
    feed: Arc<dyn CameraFeed>,
    camera: CameraModel,
    poses: VecDeque<(f64, Iso3)>,
    pending: Vec<FeedImage>,
    pub max_pose_gap: f64,
    /// Ein's swapped interpolation weights (`EinCompat`).
    pub swapped_weights: bool,
    pub stats: RecordStats,
}

impl Recorder {
    /// Starts recording from `feed` (its camera must be defined in the stream first).
    pub fn start(feed: Arc<dyn CameraFeed>) -> Recorder {
        let camera = feed.model();
        feed.set_active(true);
        Recorder {
            feed,
            camera,
            poses: VecDeque::new(),
            pending: vec![],
            max_pose_gap: DEFAULT_MAX_POSE_GAP,
            swapped_weights: false,
            stats: RecordStats::default(),
        }
    }

    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// Drains the feed and appends every image whose pose is known to `stream`.
    pub fn pump(&mut self, stream: &mut Stream) {
        let batch = self.feed.drain();
        for (t, p) in batch.poses {
            if t.is_finite() && good_pose(&p) {
                // Samples arrive in time order; one out of order is put in its place.
                let at = self.poses.partition_point(|(s, _)| *s <= t);
                self.poses.insert(at, (t, p));
            } else {
                self.stats.bad_pose += 1;
            }
        }
        if let Some(&(newest, _)) = self.poses.back() {
            while self.poses.front().is_some_and(|(t, _)| *t < newest - KEEP_POSES_S) {
                self.poses.pop_front();
            }
        }
        // One slice for every image's interpolation below.
        self.poses.make_contiguous();
        let mut images = std::mem::take(&mut self.pending);
        images.extend(batch.images);
        for image in images {
            self.take(image, stream);
        }
    }

    fn take(&mut self, image: FeedImage, stream: &mut Stream) {
        let cam = &self.camera;
        let expected = cam.width as usize * cam.height as usize * 3;
        if image.width != cam.width || image.height != cam.height || image.rgb.len() != expected {
            self.stats.size_mismatch += 1;
            return;
        }
        if !image.t.is_finite() {
            self.stats.bad_pose += 1;
            return;
        }
        let ee = match image.ee_pose {
            Some(p) if good_pose(&p) => p,
            Some(_) => {
                self.stats.bad_pose += 1;
                return;
            }
            None => {
                let newest = self.poses.back().map(|(t, _)| *t);
                let oldest = self.poses.front().map(|(t, _)| *t);
                match (oldest, newest) {
                    // Its poses have not arrived yet.
                    (_, None) => return self.pending.push(image),
                    (_, Some(n)) if image.t > n => return self.pending.push(image),
                    (Some(o), _) if image.t < o => {
                        self.stats.no_pose += 1;
                        return;
                    }
                    _ => {}
                }
                match interpolate_pose_with(self.poses.as_slices().0, image.t, self.max_pose_gap, self.swapped_weights)
                {
                    Some(p) => p,
                    None => {
                        self.stats.no_pose += 1;
                        return;
                    }
                }
            }
        };
        if stream.push(Frame::from_ee_pose(cam, image.t, ee, &image.rgb)).is_ok() {
            self.stats.kept += 1;
        } else {
            self.stats.size_mismatch += 1;
        }
    }

    /// Stops: drains the feed once more; images still waiting for poses are dropped.
    pub fn stop(mut self, stream: &mut Stream) -> RecordStats {
        self.pump(stream);
        self.stats.pending_dropped += self.pending.len();
        self.feed.set_active(false);
        self.stats
    }
}
