//! The renderer's optics beyond vision.md §17.4 (the sink and Fig. 5.6 programs): running water
//! that refracts and glints differently every frame, clear glass that shows the table through
//! it, and polished metal that mirrors the panel or the room; and the panel moved by the scene.
#![allow(clippy::unwrap_used)]

use back_vision::camera::{CameraModel, Iso3, RayGeometry};
use back_vision::scene::{ee_pose, object_kind, Placed, Quality, SceneSpec, Table, Water};
use nalgebra::{Point3, Vector3};

/// The camera pose at scan height whose centre is straight above map (x, y).
fn camera_above(cam: &CameraModel, x: f64, y: f64) -> Iso3 {
    let c = (ee_pose(0.0, 0.0) * cam.hand_offset).translation.vector;
    ee_pose(x - c.x, y - c.y) * cam.hand_offset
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
            } else if outside && !back_vision::scene::under_gripper(&cam, f64::from(u), f64::from(v)) {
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
