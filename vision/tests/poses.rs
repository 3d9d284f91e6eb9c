//! vision.md §23 test 42: camera-pose re-estimation finds one frame's in-plane error, leaves the
//! others where they are, and `reset_poses` puts back the recorded poses bit-exactly.
#![allow(clippy::unwrap_used)]

use back_vision::camera::CameraModel;
use back_vision::grid::GridSpec;
use back_vision::poses::{offset_pose, pose_offset, refine_poses, reset_poses, RefineSettings};
use back_vision::render::{NoProgress, RenderSettings};
use back_vision::scene::{ee_pose, Quality, ScanSpec, SceneSpec};
use back_vision::sweep::DepthSettings;
use back_vision::VisionError;

#[test]
fn one_misplaced_frame_is_found_and_the_others_stay() {
    let cam = CameraModel::ci_wrist();
    let grid = GridSpec::default_at(0.0);
    let scan = ScanSpec::parse("spiral 32").unwrap();
    let scene = SceneSpec::preset("flat", 5).unwrap();
    let (mut stream, _) = scene.scan(&cam, &scan, Quality::Fast, &grid).unwrap();
    // Exact poses: each frame is rendered at its path point.
    let truth: Vec<_> = scan.path(5).unwrap().iter().map(|&[x, y]| ee_pose(x, y) * cam.hand_offset).collect();
    for (f, t) in stream.frames.iter_mut().zip(&truth) {
        f.pose = *t;
    }
    let wrong = [0.0015, -0.001, 0.3f64.to_radians()];
    stream.frames[7].pose = offset_pose(&truth[7], &grid.anchor, wrong);
    let given: Vec<_> = stream.frames.iter().map(|f| f.pose).collect();
    let settings = RenderSettings { aperture: [200, 320], ..RenderSettings::default() };
    let once = RefineSettings { sweeps: 1, ..RefineSettings::default() };
    let r = refine_poses(&mut stream, &grid, 0.0, &settings, DepthSettings::default(), once, &NoProgress).unwrap();
    assert_eq!(r.deltas.len(), 32);
    for (f, frame) in stream.frames.iter().enumerate() {
        let e = pose_offset(&truth[f], &frame.pose, &grid.anchor);
        let moved = pose_offset(&given[f], &frame.pose, &grid.anchor);
        if f == 7 {
            println!("frame 7: error after {:.3} mm, {:.3} mm, {:.3}°", e[0] * 1e3, e[1] * 1e3, e[2].to_degrees());
            assert!(e[0].hypot(e[1]) <= 0.00025 && e[2].abs() <= 0.1f64.to_radians(), "{e:?}");
        } else {
            assert!(moved[0].hypot(moved[1]) <= 0.00025, "frame {f} moved {moved:?}");
        }
    }
    // The recorded poses come back bit-exactly.
    assert_eq!(reset_poses(&mut stream), 32);
    for (f, frame) in stream.frames.iter().enumerate() {
        assert_eq!(frame.pose, given[f]);
        assert!(frame.recorded_pose.is_none());
    }
    assert_eq!(reset_poses(&mut stream), 0);
}

#[test]
fn refinement_needs_frames_and_sane_priors() {
    let grid = GridSpec::default_at(0.0);
    let mut empty = back_vision::Stream::new();
    let s = RenderSettings::default();
    let d = DepthSettings::default();
    let r = refine_poses(&mut empty, &grid, 0.0, &s, d, RefineSettings::default(), &NoProgress);
    assert!(matches!(r, Err(VisionError::EmptyStream)));
    let bad = RefineSettings { sigma_xy: 0.0, ..RefineSettings::default() };
    assert!(matches!(
        refine_poses(&mut empty, &grid, 0.0, &s, d, bad, &NoProgress),
        Err(VisionError::InvalidArgument(_))
    ));
    assert!(refine_poses(&mut empty, &grid, f64::NAN, &s, d, RefineSettings::default(), &NoProgress).is_err());
}
