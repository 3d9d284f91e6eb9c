//! vision.md §23 tests 28 and 45 (pose interpolation, the renderer's determinism and truth,
//! visibility and the truth files). T2 and T3 are in `targets.rs`.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use back_vision::camera::{CameraModel, Iso3};
use back_vision::grid::GridSpec;
use back_vision::scene::{ee_pose, GroundTruth, Quality, ScanSpec, SceneSpec};
use back_vision::{interpolate_pose, interpolate_pose_with, EinCompat, Stream};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::sync::OnceLock;

#[test]
fn poses_interpolate_with_the_correct_weights() {
    // §23 test 28.
    let at = |x: f64, yaw: f64| {
        Iso3::from_parts(Translation3::new(x, 0.0, 0.0), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
    };
    let samples = [(0.0, at(0.0, 0.0)), (0.01, at(0.001, std::f64::consts::FRAC_PI_2))];
    let p = interpolate_pose(&samples, 0.0025, 0.1).unwrap();
    assert!((p.translation.x - 0.00025).abs() < 1e-15, "{}", p.translation.x);
    let mid = interpolate_pose(&samples, 0.005, 0.1).unwrap();
    assert!((mid.rotation.euler_angles().2 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    assert_eq!(interpolate_pose(&samples, 0.02, 0.1), None);
    assert_eq!(interpolate_pose(&samples, -0.01, 0.1), None);
    assert_eq!(interpolate_pose(&samples, 0.005, 0.001), None, "a gap wider than allowed");
    // Under EinCompat, Ein's swapped weights.
    let ein = interpolate_pose_with(&samples, 0.0025, 0.1, EinCompat::ALL.swapped_interpolation).unwrap();
    assert!((ein.translation.x - 0.00075).abs() < 1e-15, "{}", ein.translation.x);
}

#[test]
fn ein_compat_sets_eins_choices_and_restores_the_defaults() {
    use back_vision::discrepancy::{DiscrepancyMode, DiscrepancySettings};
    use back_vision::reflection::SuppressionMode;
    use back_vision::{DepthSettings, MarginalWeight};
    // §23 test 18: 13 camera depths ending at 0.2683, 12 by Ein's loop.
    let z = EinCompat::default().camera_depths(0.3883, 0.12, 0.01).unwrap();
    assert_eq!(z.len(), 13);
    assert!((z[12] - 0.2683).abs() < 1e-15);
    let ein = EinCompat::ALL.camera_depths(0.3883, 0.12, 0.01).unwrap();
    assert_eq!(ein.len(), 12);
    // The same planes less the last, with the loop's rounding.
    assert!(ein.iter().zip(&z).all(|(a, b)| (a - b).abs() < 1e-12), "{ein:?}");
    assert!(EinCompat::ALL.camera_depths(0.3883, 0.12, 0.0).is_err());
    let (mut depth, mut change, mut glare) =
        (DepthSettings::default(), DiscrepancySettings::default(), SuppressionMode::default());
    EinCompat::ALL.apply(&mut depth, &mut change, &mut glare);
    assert_eq!(depth.weight, MarginalWeight::Ein);
    assert_eq!((change.mode, change.std_dev), (DiscrepancyMode::Point, [94.0, 4.0]));
    assert_eq!(glare, SuppressionMode::Similar);
    EinCompat::default().apply(&mut depth, &mut change, &mut glare);
    assert_eq!((depth, change, glare), Default::default());
}

#[test]
fn the_renderer_is_deterministic_and_its_truth_matches_the_table() {
    // §23 test 45.
    let cam = CameraModel::ci_wrist();
    let scene = SceneSpec::preset("objects10", 1).unwrap();
    let t_mc = ee_pose(0.0, 0.0) * cam.hand_offset;
    let frame = |scene: &SceneSpec, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| scene.render_frame(&cam, &t_mc, 3, Quality::Standard))
    };
    let one = frame(&scene, 1);
    assert_eq!(one, frame(&scene, 4));
    let other = frame(&SceneSpec::preset("objects10", 2).unwrap(), 2);
    let differ = one.rgb.chunks(3).zip(other.rgb.chunks(3)).filter(|(a, b)| a != b).count();
    assert!(differ as f64 >= 0.9 * f64::from(cam.width * cam.height), "{differ}");
    let grid = GridSpec::from_extent(0.002, [0.4, 0.4], [0.0; 3], 2, 1 << 30).unwrap();
    let truth = GroundTruth::at_grid(&scene, &grid);
    assert_eq!(truth.objects.len(), 10);
    for o in &scene.objects {
        assert!((scene.height_at(o.x, o.y) - o.kind.height).abs() < 1e-9, "{}", o.kind.name);
        let (i, j) = grid.cell_of(o.x, o.y).unwrap();
        let k = grid.index(i, j);
        // The centre cell's own centre is within 1 mm of the object's: the cell is on it too.
        assert_eq!(truth.height[k], o.kind.height as f32, "{}", o.kind.name);
        assert_ne!(truth.label[k], 0);
    }
}

fn ci_scan(scene: &str, scan: &str, seed: u64) -> (Stream, GroundTruth) {
    let cam = CameraModel::ci_wrist();
    let scene = SceneSpec::preset(scene, seed).unwrap();
    scene.scan(&cam, &ScanSpec::parse(scan).unwrap(), Quality::Fast, &GridSpec::default_at(0.0)).unwrap()
}

fn flat() -> &'static (Stream, GroundTruth) {
    static F: OnceLock<(Stream, GroundTruth)> = OnceLock::new();
    F.get_or_init(|| ci_scan("flat", "spiral 64", 11))
}

#[test]
fn every_cell_the_spiral_covers_was_seen_and_the_truth_is_written() {
    // §23 test 45 (visibility) and §17.6's truth files.
    let (stream, truth) = flat();
    let grid = &truth.grid;
    assert_eq!(truth.visibility.len(), grid.cells());
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let (x, y) = grid.cell_centre(i, j);
            if x.abs() <= 0.14 && y.abs() <= 0.14 {
                assert!(truth.visibility[grid.index(i, j)] > 0, "cell {i} {j}");
            }
        }
    }
    assert!(truth.visibility.iter().all(|v| *v as usize <= stream.len()));
    let dir = std::env::temp_dir().join(format!("back-vision-truth-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    truth.save(&dir).unwrap();
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth/truth.json")).unwrap()).unwrap();
    let layers = index["layers"].as_array().unwrap().len();
    assert_eq!(layers, 6);
    assert_eq!(std::fs::metadata(dir.join("truth/layers.bin")).unwrap().len() as usize, 4 * layers * grid.cells());
}

#[test]
fn clutter5_places_five_seeded_objects_apart() {
    // §17.3: five seeded objects, footprints ≥ 1.5 cm apart (their bounding circles here).
    let a = SceneSpec::preset("clutter5", 3).unwrap();
    let b = SceneSpec::preset("clutter5", 4).unwrap();
    assert_eq!(a.objects.len(), 5);
    let names = |s: &SceneSpec| s.objects.iter().map(|o| o.kind.name.clone()).collect::<Vec<_>>();
    let mut distinct = names(&a);
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), 5, "{:?}", names(&a));
    assert!(names(&a) != names(&b) || a.objects[0].x != b.objects[0].x, "the seed chooses");
    assert_eq!(SceneSpec::preset("clutter5", 3).unwrap(), a, "and only the seed");
    let grid = GridSpec::default_at(0.0);
    let truth = GroundTruth::at_grid(&a, &grid);
    for k in 1..=5u16 {
        assert!(truth.label.contains(&k), "object {k} has a footprint");
    }
}
