//! The on-disk stream (vision.md §5.3–5.4): §23 tests 17 and 21–27 — round trips, and every
//! per-frame and whole-index problem, on real files in a scratch folder.
#![allow(clippy::unwrap_used)]

use back_vision::camera::CameraModel;
use back_vision::grid::GridSpec;
use back_vision::scene::{Quality, ScanSpec, SceneSpec};
use back_vision::stream::{LoadOptions, Problem};
use back_vision::{Stream, VisionError};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("back-vision-streams-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Ten synthetic 640 × 400 frames, saved into `dir`.
fn saved(dir: &Path) -> Stream {
    let scene = SceneSpec::preset("flat", 3).unwrap();
    let (mut s, _) = scene
        .scan(
            &CameraModel::baxter_wrist(),
            &ScanSpec::parse("line 10").unwrap(),
            Quality::Fast,
            &GridSpec::default_at(0.0),
        )
        .unwrap();
    s.save(dir).unwrap();
    s
}

fn load(dir: &Path) -> back_vision::stream::Loaded {
    Stream::load(dir, LoadOptions::default()).unwrap()
}

fn edit_index(dir: &Path, f: impl FnOnce(String) -> String) {
    let p = dir.join("stream.json");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, f(text)).unwrap();
}

#[test]
fn a_saved_stream_loads_back_identically_and_saves_the_same_pngs() {
    // §23 test 21.
    let d = scratch("roundtrip");
    let original = saved(&d);
    let l = load(&d);
    assert_eq!(l.problems, []);
    assert_eq!(l.stream.len(), 10);
    assert_eq!(l.stream.cameras, original.cameras);
    assert_eq!(l.stream.masks, original.masks, "the gripper mask comes back");
    for (a, b) in l.stream.frames.iter().zip(&original.frames) {
        assert_eq!(a.t.to_bits(), b.t.to_bits());
        assert_eq!(a.pose, b.pose);
        assert_eq!(a.ee_pose, b.ee_pose);
        assert_eq!(a.ycc, b.ycc);
    }
    let again = scratch("roundtrip-again");
    let mut reloaded = l.stream;
    reloaded.save(&again).unwrap();
    for k in 0..10 {
        let name = format!("images/{k:06}.png");
        assert_eq!(std::fs::read(d.join(&name)).unwrap(), std::fs::read(again.join(&name)).unwrap(), "{name}");
    }
    // Saving into a folder that is not empty is refused.
    assert!(matches!(reloaded.save(&again), Err(VisionError::DirectoryNotEmpty { .. })));
}

#[test]
fn an_empty_stream_saves_a_valid_index() {
    // §23 test 17 (saving).
    let d = scratch("empty");
    let mut s = Stream::new();
    s.add_camera(CameraModel::ci_wrist()).unwrap();
    s.save(&d).unwrap();
    let l = load(&d);
    assert_eq!((l.stream.len(), l.problems.len()), (0, 0));
}

#[test]
fn a_missing_or_wrong_sized_image_costs_only_its_frame() {
    // §23 tests 22 and 23.
    let d = scratch("missing");
    saved(&d);
    std::fs::remove_file(d.join("images/000003.png")).unwrap();
    let small = image::RgbImage::new(320, 200);
    small.save(d.join("images/000005.png")).unwrap();
    let l = load(&d);
    assert_eq!(l.stream.len(), 8);
    assert_eq!(
        l.problems,
        [
            Problem::MissingImage { index: 3, path: "images/000003.png".into() },
            Problem::SizeMismatch { index: 5, expected: (640, 400), found: (320, 200) },
        ]
    );
    assert!(matches!(
        Stream::load(&d, LoadOptions { strict: true, ..LoadOptions::default() }),
        Err(VisionError::StreamInvalid { .. })
    ));
}

#[test]
fn non_finite_numbers_and_bad_poses_cost_only_their_frames() {
    // §23 tests 24 and 26.
    let d = scratch("numbers");
    saved(&d);
    edit_index(&d, |text| {
        let mut frames: Vec<String> = text.split("\"image\"").map(str::to_string).collect();
        // frames[k + 1] is frame k's text.
        frames[3] = regex_replace(
            &frames[3],
            "\"pose\": {\n        \"p\": [\n          ",
            "\"pose\": {\n        \"p\": [\n          NaN, ",
        );
        frames[5] = regex_replace(&frames[5], "\"t\": ", "\"t\": null, \"was\": ");
        frames[1] = regex_replace(&frames[1], "\"t\": ", "\"extra\": 1, \"t\": ");
        frames.join("\"image\"")
    });
    let l = load(&d);
    assert_eq!(l.stream.len(), 8, "{:?}", l.problems);
    let non_finite: Vec<usize> = l
        .problems
        .iter()
        .filter_map(|p| match p {
            Problem::NonFinite { index, .. } => Some(*index),
            _ => None,
        })
        .collect();
    assert_eq!(non_finite, [2, 4], "{:?}", l.problems);
    // An unknown key is a note on a frame that loads.
    assert!(l.problems.iter().any(|p| matches!(p, Problem::UnknownKey { key, .. } if key == "extra")));

    let d = scratch("quaternions");
    saved(&d);
    let mut index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("stream.json")).unwrap()).unwrap();
    let frames = index["frames"].as_array_mut().unwrap();
    let q = frames[1]["pose"]["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() * 1.0005).collect::<Vec<_>>();
    frames[1]["pose"]["q"] = serde_json::json!(q);
    let q2 = frames[2]["pose"]["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() * 2.0).collect::<Vec<_>>();
    frames[2]["pose"]["q"] = serde_json::json!(q2);
    frames[3]["image"] = serde_json::json!("../x.png");
    frames[4]["camera"] = serde_json::json!("nowhere");
    std::fs::write(d.join("stream.json"), serde_json::to_string_pretty(&index).unwrap()).unwrap();
    image::GrayImage::new(320, 200).save(d.join("masks/baxter_wrist.png")).unwrap();
    let l = load(&d);
    assert_eq!(l.stream.len(), 7, "{:?}", l.problems);
    assert!(l.stream.masks.is_empty(), "the stream loads without the mask");
    let kinds: Vec<String> =
        l.problems.iter().map(|p| format!("{p:?}").split([' ', '{']).next().unwrap().to_string()).collect();
    assert_eq!(kinds, ["MaskProblem", "BadQuaternion", "BadPath", "UnknownCamera"], "{:?}", l.problems);
    // Frame 1's quaternion was renormalised.
    let f1 = l.stream.frames.iter().find(|f| (f.t - 1.0 / 30.0 - 0.004).abs() < 1e-9).unwrap();
    assert!((f1.pose.rotation.quaternion().norm() - 1.0).abs() < 1e-12);
}

/// Replaces the first occurrence of `from` (plain text).
fn regex_replace(s: &str, from: &str, to: &str) -> String {
    assert!(s.contains(from), "{from:?} not in {s:?}");
    s.replacen(from, to, 1)
}

#[test]
fn whole_index_problems_load_nothing() {
    // §23 test 25.
    let d = scratch("index");
    saved(&d);
    edit_index(&d, |t| t.replacen("\"version\": 1", "\"version\": 2", 1));
    assert!(matches!(load_err(&d), VisionError::UnknownVersion { found: 2, .. }));
    edit_index(&d, |t| t.replacen("\"version\": 2", "\"version\": 1", 1).replacen("back-vision-stream", "x", 1));
    assert!(matches!(load_err(&d), VisionError::NotAStream));
    edit_index(&d, |t| t[..t.len() / 2].to_string());
    assert!(matches!(load_err(&d), VisionError::IndexSyntax { line, column } if line > 1 && column > 0));
    std::fs::remove_file(d.join("stream.json")).unwrap();
    assert!(matches!(load_err(&d), VisionError::IndexMissing { .. }));
}

fn load_err(d: &Path) -> VisionError {
    Stream::load(d, LoadOptions::default()).err().unwrap()
}

#[test]
fn frames_load_in_time_order_with_ties_in_index_order() {
    // §23 test 27.
    let d = scratch("order");
    saved(&d);
    let mut index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("stream.json")).unwrap()).unwrap();
    let frames = index["frames"].as_array_mut().unwrap();
    frames.truncate(4);
    for (k, t) in [3.0, 1.0, 2.0, 1.0].iter().enumerate() {
        frames[k]["t"] = serde_json::json!(t);
        frames[k]["pose"]["p"][0] = serde_json::json!(k as f64);
    }
    std::fs::write(d.join("stream.json"), serde_json::to_string_pretty(&index).unwrap()).unwrap();
    let l = load(&d);
    let order: Vec<f64> = l.stream.frames.iter().map(|f| f.pose.translation.x).collect();
    assert_eq!(order, [1.0, 3.0, 2.0, 0.0]);
}
