//! The glossy scene of vision.md §17.3–§17.6: the `tile`, `dome` and `spoon` (k_s = 0.6), the
//! panel's highlights on them, their true heights, the specular-fraction truth layer, and the
//! `frame_perturbation` scan option (§17.5, for T8). And the optics beyond §17.4 (the sink and
//! Fig. 5.6 programs): running water that refracts and glints differently every frame, clear
//! glass that shows the table through it, polished metal that mirrors the panel or the room,
//! and the panel moved by the scene.
#![allow(clippy::unwrap_used)]

use back_vision::camera::{CameraModel, Iso3, RayGeometry};
use back_vision::grid::GridSpec;
use back_vision::scene::{
    ee_pose, glossy_kinds, object_kind, object_kinds, under_gripper, FramePerturbation, GroundTruth, Placed, Quality,
    RgbImage, ScanOptions, ScanSpec, SceneSpec, Table, Water,
};
use back_vision::Stream;
use nalgebra::{Point3, Vector3};
use std::sync::OnceLock;

/// The camera centre's (x, y) offset from the EE's in a scan pose (yaw 0, straight down).
fn camera_offset(cam: &CameraModel) -> [f64; 2] {
    let c = (ee_pose(0.0, 0.0) * cam.hand_offset).translation.vector;
    [c.x, c.y]
}

/// The camera pose at scan height whose centre is straight above map (x, y).
fn camera_above(cam: &CameraModel, x: f64, y: f64) -> Iso3 {
    let [ox, oy] = camera_offset(cam);
    ee_pose(x - ox, y - oy) * cam.hand_offset
}

/// The map-frame ray through the centre of pixel (u, v), by the renderer's own ray model.
fn pixel_ray(cam: &CameraModel, t_mc: &Iso3, u: u32, v: u32) -> (Point3<f64>, Vector3<f64>) {
    let rays = RayGeometry::new(cam, t_mc);
    let d = rays.direction(
        cam.undistort(0, f64::from(u) - cam.principal[0]),
        cam.undistort(1, f64::from(v) - cam.principal[1]),
    );
    (rays.origin, d.normalize())
}

fn placed<'a>(scene: &'a SceneSpec, name: &str) -> &'a Placed {
    scene.objects.iter().find(|o| o.kind.name == name).unwrap()
}

/// Every pixel (u, v) with all three channels ≥ 240 (the panel's highlight saturates them; no
/// lit albedo of the scene reaches 240 in all channels on its own).
fn bright(img: &RgbImage, u: u32, v: u32) -> bool {
    let k = (v * img.width + u) as usize * 3;
    img.rgb[k..k + 3].iter().all(|c| *c >= 240)
}

/// The map points of the dome's bright pixels: each pixel-centre ray met with the dome's
/// sphere (centre 0.5 cm below the table, radius 4 cm, under the dome's centre), kept where the
/// point is on the cap (within the 3 cm cylinder).
fn dome_highlight(scene: &SceneSpec, cam: &CameraModel, t_mc: &Iso3) -> Vec<[f64; 2]> {
    let dome = placed(scene, "dome");
    let img = scene.render_frame(cam, t_mc, 0, Quality::Standard);
    let centre = Vector3::new(dome.x, dome.y, -0.005);
    let mut points = vec![];
    for v in 0..cam.height {
        for u in 0..cam.width {
            if under_gripper(cam, f64::from(u), f64::from(v)) || !bright(&img, u, v) {
                continue;
            }
            let (o, d) = pixel_ray(cam, t_mc, u, v);
            let q = o.coords - centre;
            let b = q.dot(&d);
            let disc = b * b - (q.norm_squared() - 0.04 * 0.04);
            if disc < 0.0 {
                continue;
            }
            let p = o + d * (-b - disc.sqrt());
            if (p.x - dome.x).hypot(p.y - dome.y) <= 0.03 {
                points.push([p.x, p.y]);
            }
        }
    }
    points
}

fn centroid(points: &[[f64; 2]]) -> [f64; 2] {
    let n = points.len() as f64;
    [points.iter().map(|p| p[0]).sum::<f64>() / n, points.iter().map(|p| p[1]).sum::<f64>() / n]
}

#[test]
fn the_glossy_kinds_are_named_but_not_among_the_ten() {
    assert_eq!(object_kinds().len(), 10);
    assert!(object_kinds().iter().all(|k| k.specular == 0.0));
    let names: Vec<String> = glossy_kinds().into_iter().map(|k| k.name).collect();
    assert_eq!(names, ["tile", "dome", "spoon"]);
    for name in ["tile", "dome", "spoon"] {
        let k = object_kind(name).unwrap();
        assert_eq!(k.specular, 0.6, "{name}");
        assert!(k.textured, "{name}");
        assert!(!object_kinds().iter().any(|o| o.name == name), "{name}");
    }
    let scene = SceneSpec::preset("glossy", 1).unwrap();
    assert_eq!(scene.objects.len(), 3);
    // Fixed poses: the seed does not move them.
    assert_eq!(scene.objects, SceneSpec::preset("glossy", 2).unwrap().objects);
    // Footprints do not overlap, and all lie within ±0.11 m (inside any CI spiral's view).
    for j in -70..=70 {
        for i in -70..=70 {
            let (x, y) = (f64::from(i) * 0.002, f64::from(j) * 0.002);
            assert!(scene.objects.iter().filter(|o| o.covers(x, y)).count() <= 1, "{x} {y}");
        }
    }
    for o in &scene.objects {
        assert!(o.x.abs() <= 0.07 && o.y.abs() <= 0.07, "{}", o.kind.name);
    }
    let err = SceneSpec::preset("shiny", 1).unwrap_err().to_string();
    assert!(err.contains("glossy"), "{err}");
}

#[test]
fn the_dome_shows_a_saturated_highlight_that_moves_with_the_camera() {
    let cam = CameraModel::ci_wrist();
    let scene = SceneSpec::preset("glossy", 3).unwrap();
    let dome = placed(&scene, "dome");
    let here = camera_above(&cam, dome.x, dome.y);
    let there = camera_above(&cam, dome.x + 0.03, dome.y);
    let (a, b) = (dome_highlight(&scene, &cam, &here), dome_highlight(&scene, &cam, &there));
    assert!(a.len() >= 3 && b.len() >= 3, "{} {}", a.len(), b.len());
    let (ca, cb) = (centroid(&a), centroid(&b));
    eprintln!("dome highlight: {} px at {ca:?}, then {} px at {cb:?}", a.len(), b.len());
    // On a convex mirror of radius R the highlight sits where the normal bisects the directions
    // to the camera and to the panel, so moving the camera by 3 cm at ~0.34 m turns the
    // bisector by ~2.5° and slides the highlight ~R·0.044 ≈ 1.8 mm the same way over the
    // surface, i.e. it does not stay on the same surface point as matte texture would.
    let dx = cb[0] - ca[0];
    assert!((0.0008..=0.003).contains(&dx), "highlight moved {dx} m along x");
    assert!((cb[1] - ca[1]).abs() < 0.001, "highlight moved {} m along y", cb[1] - ca[1]);
    // The highlight is near the top (the panel is nearly overhead), not on the rim.
    for p in a.iter().chain(&b) {
        assert!((p[0] - dome.x).hypot(p[1] - dome.y) < 0.012, "{p:?}");
    }
}

#[test]
fn the_flat_tile_mirrors_the_panel_as_a_window_that_slides_with_the_camera() {
    // The tile's behaviour: its top is a plane mirror at z = 0.5 cm, so a pixel on it is
    // saturated exactly when the pixel's ray, mirrored in the plane, reaches the panel. That is
    // the panel's image shrunk by 1 + k (k = (1.2 − h)/(camera height − h) ≈ 3.25), a window
    // of ≈ 4.7 × 14 cm over the tile that moves k/(1 + k) ≈ 0.76 times as far as the camera:
    // a large highlight, unlike the dome's few pixels. Pixels more than 1.5 cm inside (outside)
    // the panel after mirroring are bright (not bright); those near its edge are not judged.
    let cam = CameraModel::ci_wrist();
    let scene = SceneSpec::preset("glossy", 3).unwrap();
    let tile = placed(&scene, "tile");
    let (s, c) = tile.theta.sin_cos();
    let mut bright_sets = vec![];
    for cx in [tile.x - 0.015, tile.x + 0.015] {
        let t_mc = camera_above(&cam, cx, tile.y);
        let img = scene.render_frame(&cam, &t_mc, 0, Quality::Standard);
        let (mut inside, mut outside, mut lit) = (0, 0, vec![]);
        for v in 0..cam.height {
            for u in 0..cam.width {
                if under_gripper(&cam, f64::from(u), f64::from(v)) {
                    continue;
                }
                let (o, d) = pixel_ray(&cam, &t_mc, u, v);
                let p = o + d * ((0.005 - o.z) / d.z);
                let (dx, dy) = (p.x - tile.x, p.y - tile.y);
                let (x, y) = (c * dx + s * dy, -s * dx + c * dy);
                if x.abs() > 0.037 || y.abs() > 0.037 {
                    continue;
                }
                let q = p + Vector3::new(d.x, d.y, -d.z) * ((1.2 - 0.005) / -d.z);
                let margin = (0.1 - q.x.abs()).min(0.3 - q.y.abs());
                let is_bright = bright(&img, u, v);
                if margin > 0.015 {
                    inside += 1;
                    assert!(is_bright, "pixel {u} {v} mirrors the panel but is not bright");
                    lit.push((u, v));
                } else if margin < -0.015 {
                    outside += 1;
                    assert!(!is_bright, "pixel {u} {v} does not mirror the panel but is bright");
                }
            }
        }
        eprintln!("tile with the camera at x = {cx}: {inside} px in the panel's image, {outside} outside");
        assert!(inside >= 100 && outside >= 100, "{inside} {outside}");
        bright_sets.push(lit);
    }
    // The window moved: the same pixels are not all bright from both viewpoints.
    assert_ne!(bright_sets[0], bright_sets[1]);
}

#[test]
fn the_truth_holds_the_curved_tops_heights() {
    let scene = SceneSpec::preset("glossy", 1).unwrap();
    let grid = GridSpec::default_at(0.0);
    let truth = GroundTruth::at_grid(&scene, &grid);
    for (name, want) in [("dome", 0.035), ("spoon", 0.012), ("tile", 0.005)] {
        let o = placed(&scene, name);
        assert!((scene.height_at(o.x, o.y) - want).abs() < 1e-9, "{name}: {}", scene.height_at(o.x, o.y));
        let (i, j) = grid.cell_of(o.x, o.y).unwrap();
        let (x, y) = grid.cell_centre(i, j);
        assert!((x - o.x).abs() < 1e-12 && (y - o.y).abs() < 1e-12, "{name}: the pose is a cell centre");
        let k = grid.index(i, j);
        assert!((f64::from(truth.height[k]) - want).abs() < 1e-9, "{name}: {}", truth.height[k]);
        assert_eq!(truth.label[k] as usize, scene.objects.iter().position(|p| p.kind.name == name).unwrap() + 1);
    }
    // The cap is clipped to the cylinder (see `Shape::Dome`): just inside the 3 cm rim the top
    // is the sphere's, 3.5 − 4 + √(4² − r²) cm, and just outside it is the table.
    let dome = placed(&scene, "dome");
    let rim = scene.height_at(dome.x + 0.029_999, dome.y);
    assert!((rim - (-0.005 + (0.04f64.powi(2) - 0.029_999f64.powi(2)).sqrt())).abs() < 1e-12, "{rim}");
    assert_eq!(scene.height_at(dome.x + 0.0301, dome.y), 0.0);
    // The spoon's top falls off as an ellipsoid's: half-way along its 5 cm semi-axis (θ = 0.4).
    let spoon = placed(&scene, "spoon");
    let (s, c) = spoon.theta.sin_cos();
    let h = scene.height_at(spoon.x + 0.025 * c, spoon.y + 0.025 * s);
    assert!((h - 0.012 * 0.75f64.sqrt()).abs() < 1e-12, "{h}");
}

fn ci_scan(scene: &str) -> (Stream, GroundTruth) {
    let cam = CameraModel::ci_wrist();
    let scene = SceneSpec::preset(scene, 5).unwrap();
    scene.scan(&cam, &ScanSpec::parse("spiral 48").unwrap(), Quality::Fast, &GridSpec::default_at(0.0)).unwrap()
}

fn glossy_scan() -> &'static (Stream, GroundTruth) {
    static G: OnceLock<(Stream, GroundTruth)> = OnceLock::new();
    G.get_or_init(|| ci_scan("glossy"))
}

#[test]
fn the_specular_fraction_is_counted_on_glossy_cells_only() {
    let (_, truth) = glossy_scan();
    let cells = truth.grid.cells();
    assert_eq!(truth.specular.len(), cells);
    assert!(truth.specular.iter().all(|s| (0.0..=1.0).contains(s)));
    let scene = SceneSpec::preset("glossy", 5).unwrap();
    let label_of = |name: &str| scene.objects.iter().position(|o| o.kind.name == name).unwrap() as u16 + 1;
    let on = |name: &str| {
        let label = label_of(name);
        (0..cells).filter(move |&k| truth.label[k] == label).map(|k| truth.specular[k]).collect::<Vec<f32>>()
    };
    let dome_max = on("dome").into_iter().fold(0.0f32, f32::max);
    let dome_over = on("dome").into_iter().filter(|s| *s > 0.1).count();
    eprintln!(
        "specular: dome max {dome_max} ({dome_over} cells > 0.1), tile max {}, spoon max {}",
        on("tile").into_iter().fold(0.0f32, f32::max),
        on("spoon").into_iter().fold(0.0f32, f32::max)
    );
    assert!(dome_over > 0, "dome max {dome_max}");
    assert!(on("tile").iter().any(|s| *s > 0.0) && on("spoon").iter().any(|s| *s > 0.0));
    for k in 0..cells {
        if truth.label[k] == 0 {
            assert_eq!(truth.specular[k], 0.0, "table cell {k}");
        }
        if truth.visibility[k] == 0 {
            assert_eq!(truth.specular[k], 0.0, "unseen cell {k}");
        }
    }
    // The layer is written after visibility.
    let dir = std::env::temp_dir().join(format!("back-vision-glossy-truth-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    truth.save(&dir).unwrap();
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth/truth.json")).unwrap()).unwrap();
    let layers: Vec<&str> = index["layers"].as_array().unwrap().iter().map(|l| l.as_str().unwrap()).collect();
    assert_eq!(layers, ["albedo_r", "albedo_g", "albedo_b", "height", "label", "visibility", "specular"]);
    let bytes = std::fs::read(dir.join("truth/layers.bin")).unwrap();
    assert_eq!(bytes.len(), 4 * layers.len() * cells);
    let last: Vec<f32> =
        bytes[4 * 6 * cells..].chunks(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    assert_eq!(&last, &truth.specular);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_bare_table_has_no_specular_fraction() {
    let (_, truth) = ci_scan("flat");
    assert_eq!(truth.specular.len(), truth.grid.cells());
    assert!(truth.specular.iter().all(|s| *s == 0.0));
    // An all-zero layer is not written: matte truth keeps its six layers.
    let dir = std::env::temp_dir().join(format!("back-vision-flat-truth-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    truth.save(&dir).unwrap();
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth/truth.json")).unwrap()).unwrap();
    assert_eq!(index["layers"].as_array().unwrap().len(), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frame_perturbation_moves_the_annotated_poses_by_its_spread() {
    let cam = CameraModel::ci_wrist();
    let scene = SceneSpec::preset("flat", 8).unwrap();
    let scan = ScanSpec::parse("spiral 48").unwrap();
    let grid = GridSpec::default_at(0.0);
    let (plain, _) = scene.scan(&cam, &scan, Quality::Fast, &grid).unwrap();
    let (none, _, true_poses) = scene.scan_with(&cam, &scan, Quality::Fast, &grid, &ScanOptions::default()).unwrap();
    assert_eq!(none.frames.len(), 48);
    for (a, b) in plain.frames.iter().zip(&none.frames) {
        assert_eq!(a.pose.to_homogeneous(), b.pose.to_homogeneous());
        assert_eq!(a.ee_pose.unwrap().to_homogeneous(), b.ee_pose.unwrap().to_homogeneous());
        assert_eq!(a.ycc, b.ycc);
    }
    // The true camera poses are the path's EE poses through the hand offset.
    let path = scan.path(scene.seed).unwrap();
    assert_eq!(true_poses.len(), 48);
    for (t, [x, y]) in true_poses.iter().zip(&path) {
        let want = ee_pose(*x, *y) * cam.hand_offset;
        assert!((t.translation.vector - want.translation.vector).norm() < 1e-12);
    }
    let yaw_sd = 0.3f64.to_radians();
    let p = FramePerturbation { xy: 0.002, yaw: yaw_sd };
    let (moved, _, true_again) = scene
        .scan_with(&cam, &scan, Quality::Fast, &grid, &ScanOptions { perturbation: Some(p), ..ScanOptions::default() })
        .unwrap();
    assert_eq!(true_again, true_poses);
    let (mut sq_xy, mut sq_yaw) = (0.0, 0.0);
    for (a, b) in plain.frames.iter().zip(&moved.frames) {
        // Only the annotation changes: the images are the same.
        assert_eq!(a.ycc, b.ycc);
        let d = b.pose.translation.vector - a.pose.translation.vector;
        assert!(d.z.abs() < 1e-15, "no height error");
        sq_xy += d.x * d.x + d.y * d.y;
        let r = b.pose.rotation * a.pose.rotation.inverse();
        let axis = r.axis().map_or(Vector3::z(), |a| a.into_inner());
        assert!(axis.z.abs() > 1.0 - 1e-9, "a rotation about the vertical: {axis:?}");
        sq_yaw += r.angle().powi(2);
        // The EE annotation moves with the camera's.
        let ee = b.ee_pose.unwrap() * cam.hand_offset;
        assert!((ee.translation.vector - b.pose.translation.vector).norm() < 1e-12);
    }
    // RMS per map axis over the 48 frames (96 draws of N(0, 2²) mm): 2 mm ± ~0.15 mm.
    let rms_xy = (sq_xy / 96.0).sqrt();
    let rms_yaw = (sq_yaw / 48.0).sqrt();
    eprintln!("frame perturbation: RMS {rms_xy} m per axis, yaw {}°", rms_yaw.to_degrees());
    assert!((0.0013..=0.0027).contains(&rms_xy), "{rms_xy}");
    assert!((0.5 * yaw_sd..=1.5 * yaw_sd).contains(&rms_yaw), "{}", rms_yaw.to_degrees());
}

/// The 5 × 5 pixels around the principal point, which looks straight down at the map point
/// under the camera.
fn centre_pixels(scene: &SceneSpec, cam: &CameraModel, t_mc: &Iso3, frame: u64) -> Vec<[u8; 3]> {
    let img = scene.render_frame(cam, t_mc, frame, Quality::Fast);
    let (cu, cv) = (cam.principal[0] as u32, cam.principal[1] as u32);
    let mut out = vec![];
    for v in cv - 2..=cv + 2 {
        for u in cu - 2..=cu + 2 {
            let k = (v * img.width + u) as usize * 3;
            out.push([img.rgb[k], img.rgb[k + 1], img.rgb[k + 2]]);
        }
    }
    out
}

/// Their mean, channel by channel.
fn centre_mean(scene: &SceneSpec, cam: &CameraModel, t_mc: &Iso3, frame: u64) -> [f64; 3] {
    let px = centre_pixels(scene, cam, t_mc, frame);
    [0, 1, 2].map(|c| px.iter().map(|p| f64::from(p[c])).sum::<f64>() / px.len() as f64)
}

/// How many of them the panel's highlight saturates.
fn saturated(scene: &SceneSpec, cam: &CameraModel, t_mc: &Iso3) -> usize {
    centre_pixels(scene, cam, t_mc, 0).iter().filter(|p| p.iter().all(|c| *c >= 250)).count()
}

fn uniform_table(objects: Vec<Placed>) -> SceneSpec {
    let mut s = SceneSpec::new(Table::Uniform([200.0, 200.0, 200.0]), objects, 3);
    // The light far off to one side: no highlight reaches a camera over the origin.
    s.light = [5.0, 5.0];
    s
}

fn at_origin(name: &str) -> Placed {
    Placed { kind: object_kind(name).unwrap(), x: 0.0, y: 0.0, theta: 0.0 }
}

/// Frame 0's gain (§17.4: U[0.98, 1.02]), from the bare grey table's 200.
fn gain_of_frame_0(cam: &CameraModel, t_mc: &Iso3) -> f64 {
    let dry = centre_mean(&uniform_table(vec![]), cam, t_mc, 0);
    let gain = dry.iter().sum::<f64>() / 600.0;
    assert!((0.975..=1.025).contains(&gain), "{dry:?}");
    gain
}

fn assert_near(got: [f64; 3], want: f64, tolerance: f64) {
    assert!(got.iter().all(|g| (g - want).abs() <= tolerance), "{got:?} vs {want}");
}

#[test]
fn the_principal_pixel_looks_straight_down_at_the_point_under_the_camera() {
    let cam = CameraModel::ci_wrist();
    let t_mc = camera_above(&cam, 0.0, 0.0);
    let (o, d) = pixel_ray(&cam, &t_mc, cam.principal[0] as u32, cam.principal[1] as u32);
    let hit = o + d * (-o.z / d.z);
    assert!(hit.x.hypot(hit.y) < 0.002, "{hit}");
}

#[test]
fn still_water_keeps_95_percent_and_rippled_water_changes_every_frame_only_where_it_is() {
    let cam = CameraModel::ci_wrist();
    let t_mc = camera_above(&cam, 0.0, 0.0);
    let mut still = uniform_table(vec![]);
    still.water = Some(Water { extent: [[-0.05, 0.05], [-0.05, 0.05]], depth: 0.03, ripple: 0.0 });
    let gain = gain_of_frame_0(&cam, &t_mc);
    assert_near(centre_mean(&still, &cam, &t_mc, 0), 0.95 * 200.0 * gain, 1.5);

    // Rippled, on the textured table, under the light: frames differ where the water is.
    let mut sink = SceneSpec::new(Table::MagicPaper, vec![], 3);
    sink.water = Some(Water { extent: [[-0.05, 0.05], [-0.05, 0.05]], depth: 0.03, ripple: 0.15 });
    let (a, b) = (sink.render_frame(&cam, &t_mc, 0, Quality::Fast), sink.render_frame(&cam, &t_mc, 1, Quality::Fast));
    let (mut wet, mut dry) = ((0.0, 0u32), (0.0, 0u32));
    let mut glints = 0;
    for v in 0..cam.height {
        for u in 0..cam.width {
            let (o, d) = pixel_ray(&cam, &t_mc, u, v);
            let p = o + d * ((0.03 - o.z) / d.z);
            let k = (v * cam.width + u) as usize * 3;
            let diff: f64 =
                (0..3).map(|c| (f64::from(a.rgb[k + c]) - f64::from(b.rgb[k + c])).abs()).sum::<f64>() / 3.0;
            let inside = p.x.abs() < 0.045 && p.y.abs() < 0.045;
            let outside = p.x.abs() > 0.055 || p.y.abs() > 0.055;
            if inside {
                wet = (wet.0 + diff, wet.1 + 1);
                glints += usize::from(a.rgb[k..k + 3].iter().all(|c| *c >= 240));
            } else if outside && !under_gripper(&cam, f64::from(u), f64::from(v)) {
                dry = (dry.0 + diff, dry.1 + 1);
            }
        }
    }
    let (wet, dry) = (wet.0 / f64::from(wet.1), dry.0 / f64::from(dry.1));
    assert!(wet > 15.0, "under the water frames differ by {wet}");
    assert!(dry < 6.0, "outside it only the noise and gain differ: {dry}");
    assert!(glints > 20, "the light glints on the water: {glints} pixels");
}

#[test]
fn clear_glass_shows_the_table_through_it_and_polished_metal_mirrors_the_room_or_the_panel() {
    let cam = CameraModel::ci_wrist();
    let t_mc = camera_above(&cam, 0.0, 0.0);
    let gain = gain_of_frame_0(&cam, &t_mc);
    // Straight down through the glass block's flat top and bottom: the table, 92 % of it.
    assert_near(centre_mean(&uniform_table(vec![at_origin("glassBlock")]), &cam, &t_mc, 0), 0.92 * 200.0 * gain, 1.5);
    // The bowl's top mirrors straight up: the dim room (15 % of its grey, lit, plus 85 % of 50)…
    let bowl = uniform_table(vec![at_origin("steelBowl")]);
    assert_near(centre_mean(&bowl, &cam, &t_mc, 0), (0.15 * 150.0 + 0.85 * 50.0) * gain, 1.5);
    // …or, with the light hung over it, the panel's small mirror image, which saturates. The
    // glossy dome likewise shows the highlight only where the light hangs over it.
    for name in ["steelBowl", "dome"] {
        let away = uniform_table(vec![at_origin(name)]);
        let mut over = away.clone();
        over.light = [0.0, 0.0];
        assert_eq!(saturated(&away, &cam, &t_mc), 0, "{name}");
        assert!(saturated(&over, &cam, &t_mc) >= 2, "{name}");
    }
}
