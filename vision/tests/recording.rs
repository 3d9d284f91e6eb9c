//! Recording from a camera feed (vision.md §5.2, §23 test 29) through the words
//! `activateSensorStreaming`, `deactivateSensorStreaming` and `lf.recordStats`, with a feed that
//! hands over a scripted batch of images and pose samples.
#![allow(clippy::unwrap_used)]

use back_lang::{builtins_with, Value, Vm};
use back_vision::camera::{CameraModel, Iso3};
use back_vision::{CameraFeed, FeedBatch, FeedImage, VisionConfig, VisionPack};
use nalgebra::{Translation3, UnitQuaternion};
use std::sync::{Arc, Mutex};

/// A feed whose next drain returns what the test put in it.
struct ScriptedFeed {
    model: CameraModel,
    next: Mutex<Vec<FeedBatch>>,
    active: Mutex<Vec<bool>>,
}

impl CameraFeed for ScriptedFeed {
    fn model(&self) -> CameraModel {
        self.model.clone()
    }
    fn drain(&self) -> FeedBatch {
        self.next.lock().unwrap().pop().unwrap_or_default()
    }
    fn set_active(&self, on: bool) {
        self.active.lock().unwrap().push(on);
    }
}

fn small_camera() -> CameraModel {
    let mut c = CameraModel::ci_wrist();
    (c.id, c.width, c.height, c.principal) = ("wrist".into(), 8, 8, [4.0, 4.0]);
    c
}

fn image(t: f64, size: u32) -> FeedImage {
    FeedImage { t, width: size, height: size, rgb: vec![100; (size * size * 3) as usize], ee_pose: None }
}

fn pose_at(x: f64) -> Iso3 {
    Iso3::from_parts(Translation3::new(x, 0.0, 0.3883), UnitQuaternion::identity())
}

#[test]
fn a_recording_keeps_the_frames_whose_pose_is_known_and_counts_the_rest() {
    let cam = small_camera();
    // Pose samples every 0.01 s over 0 … 0.95 s, except a 0.3 s gap between 0.35 and 0.65.
    let poses: Vec<(f64, Iso3)> = (0..=95)
        .map(|k| k as f64 * 0.01)
        .filter(|t| !(*t > 0.35 + 1e-9 && *t < 0.65 - 1e-9))
        .map(|t| (t, pose_at(t)))
        .collect();
    let mut images: Vec<FeedImage> =
        (0..13).flat_map(|k| [image(0.01 + 0.01 * k as f64, 8), image(0.71 + 0.01 * k as f64, 8)]).collect();
    images.push(image(0.25, 8));
    images.push(image(0.5, 8)); // in the gap
    images.push(image(0.99, 8)); // after the last pose: pending, then dropped at stop
    images.push(image(0.2, 4)); // the wrong size
    assert_eq!(images.len(), 30);
    let feed = Arc::new(ScriptedFeed {
        model: cam.clone(),
        next: Mutex::new(vec![FeedBatch { images, poses }]),
        active: Mutex::new(vec![]),
    });
    let pack = VisionPack::new(VisionConfig::default());
    pack.attach_feed("wrist", feed.clone());
    let b = builtins_with(&[("vision", &pack)]).unwrap();
    let mut vm = Vm::new(b, "rec");
    vm.run("<t>", "\"wrist\" lf.setCamera activateSensorStreaming").unwrap();
    assert_eq!(*feed.active.lock().unwrap(), [true]);
    pack.pump();
    vm.run("<t>", "deactivateSensorStreaming lf.recordStats streamImageBufferSize").unwrap();
    let st: Vec<String> = vm.data_stack().iter().map(Value::repr).collect();
    assert_eq!(st, ["27", "3", "27"]);
    assert_eq!(*feed.active.lock().unwrap(), [true, false]);
    vm.clear_stacks();
    let e = vm.run("<t>", "deactivateSensorStreaming").unwrap_err();
    assert!(e.render().contains("not recording"), "{}", e.render());
    vm.clear_stacks();
    let e = vm.run("<t>", "\"baxter_wrist\" lf.setCamera activateSensorStreaming").unwrap_err();
    assert!(e.render().contains("not a feed"), "{}", e.render());
}
