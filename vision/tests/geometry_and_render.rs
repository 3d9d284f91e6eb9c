//! vision.md §23 tests 1-3, 5 (with T0's round trips), 11-17 on the camera model, the grid and
//! the render kernel, with frames built here (constant or hashed colours).
#![allow(clippy::unwrap_used)]

use back_vision::camera::{CameraModel, FocalSurface, Iso3, RayGeometry};
use back_vision::eval::uniform;
use back_vision::grid::{GridSpec, DEFAULT_MEMORY_LIMIT};
use back_vision::render::{render, render_into, CellMap, NoProgress, RenderSettings};
use back_vision::stream::{Frame, Mask, Stream};
use back_vision::{SumsMap, VisionError};
use nalgebra::{Translation3, UnitQuaternion, Vector3};

/// The crane orientation q = (0, 1, 0, 0).
fn crane() -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.0, 0.0, 1.0, 0.0))
}

fn ee_at(x: f64, y: f64, z: f64) -> Iso3 {
    Iso3::from_parts(Translation3::new(x, y, z), crane())
}

/// The camera in the map frame (M = B) for the EE pose.
fn geometry(cam: &CameraModel, ee: &Iso3) -> RayGeometry {
    RayGeometry::new(cam, &(ee * cam.hand_offset))
}

fn pixel_hit(cam: &CameraModel, g: &RayGeometry, surface: FocalSurface, u: f64, v: f64) -> [f64; 2] {
    let (ah, bh) = (cam.undistort(0, u - cam.principal[0]), cam.undistort(1, v - cam.principal[1]));
    g.hit(surface, ah, bh).unwrap().0
}

#[test]
fn the_worked_hits_of_section_3_4() {
    // §23 test 1.
    let cam = CameraModel::baxter_wrist();
    let g = geometry(&cam, &ee_at(0.0, 0.0, 0.3883));
    let grid = GridSpec::default_at(0.0);
    let o = g.origin;
    assert!((o.x + 0.03815).abs() < 1e-12 && (o.y - 0.01144).abs() < 1e-12 && (o.z - 0.37241).abs() < 1e-12);
    // (pixel, plane height, hit, cell)
    type Row = ((f64, f64), f64, [f64; 2], (u32, u32));
    let rows: [Row; 5] = [
        ((320.0, 200.0), 0.0, [-0.03815, 0.01144], (106, 131)),
        ((420.0, 200.0), 0.0, [-0.03815, -0.0779384], (106, 86)),
        ((320.0, 300.0), 0.0, [-0.1293904500, 0.01144], (60, 131)),
        ((420.0, 300.0), 0.0, [-0.1293904500, -0.0779384], (60, 86)),
        ((420.0, 300.0), 0.05, [-0.1171404500, -0.0659384], (66, 92)),
    ];
    for ((u, v), h, want, cell) in rows {
        let hit = pixel_hit(&cam, &g, FocalSurface::Height(h), u, v);
        let tol = if (u, v) == (320.0, 200.0) { 1e-12 } else { 1e-10 };
        assert!((hit[0] - want[0]).abs() < tol && (hit[1] - want[1]).abs() < tol, "{u} {v} {h}: {hit:?}");
        assert_eq!(grid.cell_of(hit[0], hit[1]), Some(cell), "{u} {v} {h}");
        // The kernel's cell map gives the same cell.
        let k = CellMap::new(&g, &grid, FocalSurface::Height(h));
        let (x, y) = k.at(u - 320.0, &k.row(v - 200.0));
        assert_eq!((x.floor() as u32, y.floor() as u32), cell);
    }
}

#[test]
fn a_tilted_camera_hits_where_section_3_4_says() {
    // §23 test 2.
    let cam = CameraModel::baxter_wrist();
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 5f64.to_radians()) * crane();
    let t_mc = Iso3::from_parts(Translation3::new(0.0, 0.0, 0.4), r);
    let g = RayGeometry::new(&cam, &t_mc);
    let (hit, t) = g.hit(FocalSurface::Height(0.0), 0.0, 0.0).unwrap();
    assert!(hit[0].abs() < 1e-9 && (hit[1] - 0.0349954654).abs() < 1e-9, "{hit:?}");
    assert!((t - 0.4015279350).abs() < 1e-9, "{t}");
    let (hit, _) = g.hit(FocalSurface::Height(0.0), 100.0, 0.0).unwrap();
    assert!(hit[0].abs() < 1e-9 && (hit[1] + 0.0597499482).abs() < 1e-9, "{hit:?}");
    assert!((g.tilt() - 5f64.to_radians()).abs() < 1e-12);
    // Used with the default 10° limit.
    let mut s = stream_of(&cam, vec![(t_mc, constant(&cam, [200, 150, 50]))]);
    s.frames[0].ee_pose = None;
    let (_, report) =
        render(&s, &GridSpec::default_at(0.0), FocalSurface::Height(0.0), &full(&cam), &NoProgress).unwrap();
    assert_eq!((report.frames_used, report.skipped_tilt), (1, 0));
}

#[test]
fn height_and_camera_depth_agree_for_a_straight_down_camera() {
    // §23 test 3.
    let cam = CameraModel::baxter_wrist();
    let g = geometry(&cam, &ee_at(0.0, 0.0, 0.3883));
    for v in 0..400 {
        for u in 0..640 {
            let (u, v) = (f64::from(u), f64::from(v));
            let a = pixel_hit(&cam, &g, FocalSurface::Height(0.05), u, v);
            let b = pixel_hit(&cam, &g, FocalSurface::CameraDepth(0.32241), u, v);
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12, "{u} {v}");
        }
    }
}

#[test]
fn round_trips_of_t0() {
    // §23 test 5: world → pixel → world ≤ 1e-9 m; pixel → world → pixel with κy = 8e-7 ≤ 1e-6 px
    // (10⁴ seeded poses, T0's own code).
    let (world, pixel) = back_vision::eval::round_trips(0);
    assert!(world <= 1e-9 && pixel <= 1e-6, "{world} m, {pixel} px");
}

#[test]
fn kernel_cells_are_the_floor_of_the_hit_away_from_boundaries() {
    // §23 test 5 / T0: the cell map against ⌊§3.4 hit⌋ for 8 seeded frames.
    let (bad, compared) = back_vision::eval::kernel_floor_mismatches(0);
    assert!(compared > 50_000 && bad == 0, "{bad} of {compared}");
}

/// A frame of one colour.
fn constant(cam: &CameraModel, rgb: [u8; 3]) -> Vec<u8> {
    rgb.repeat(cam.width as usize * cam.height as usize)
}

/// A frame of seeded colours.
fn hashed(cam: &CameraModel, seed: u64) -> Vec<u8> {
    (0..cam.width as u64 * cam.height as u64 * 3).map(|k| (uniform(seed * 7_919, k) * 256.0) as u8).collect()
}

fn stream_of(cam: &CameraModel, frames: Vec<(Iso3, Vec<u8>)>) -> Stream {
    let mut s = Stream::new();
    s.add_camera(cam.clone()).unwrap();
    for (k, (t_bc, rgb)) in frames.into_iter().enumerate() {
        s.push(Frame::from_rgb(&cam.id, k as f64 / 30.0, t_bc, None, &rgb)).unwrap();
    }
    s
}

/// The full image as the aperture.
fn full(cam: &CameraModel) -> RenderSettings {
    RenderSettings { aperture: [cam.height, cam.width], ..RenderSettings::default() }
}

#[test]
fn a_cell_past_the_u32_square_limit_stays_exact() {
    // §23 test 11: 0.1 mm pixels, 100 white frames on 1 cm cells.
    let mut cam = CameraModel::baxter_wrist();
    cam.id = "tiny".into();
    (cam.width, cam.height, cam.mu, cam.principal) = (64, 64, [2.7e-4, 2.7e-4], [32.0, 32.0]);
    let ee = ee_at(0.0, 0.0, 0.3883);
    let frames = (0..100).map(|_| (ee * cam.hand_offset, constant(&cam, [255, 255, 255]))).collect();
    let s = stream_of(&cam, frames);
    let grid = GridSpec::from_extent(0.01, [0.5, 0.5], [0.0; 3], 2, DEFAULT_MEMORY_LIMIT).unwrap();
    let (map, report) = render(&s, &grid, FocalSurface::Height(0.0), &full(&cam), &NoProgress).unwrap();
    assert_eq!((map.total_rays(), report.rays_in_map), (409_600, 409_600));
    assert!(map.sums.iter().all(|c| c[4] == 65_025 * c[0] && c[1] == 255 * c[0]));
    assert!(map.sums.iter().any(|c| c[0] > 66_051), "{:?}", map.sums.iter().map(|c| c[0]).max());
}

/// Eight seeded frames over the table.
fn seeded_stream(cam: &CameraModel) -> Stream {
    let frames = (0..8u64)
        .map(|k| {
            let ee = ee_at(uniform(k, 20) * 0.1 - 0.05, uniform(k, 21) * 0.1 - 0.05, 0.3883);
            (ee * cam.hand_offset, hashed(cam, k))
        })
        .collect();
    stream_of(cam, frames)
}

#[test]
fn sums_are_bit_identical_for_any_worker_count_and_frame_order() {
    // §23 test 12 (T1 on eight frames).
    let cam = CameraModel::ci_wrist();
    let s = seeded_stream(&cam);
    let grid = GridSpec::default_at(0.0);
    let settings = full(&cam);
    // One thread against 2, 3 and 8, and the frames forward, reversed and shuffled.
    assert_eq!(back_vision::eval::determinism(&s, &grid, &settings), (true, true));
}

#[test]
fn one_constant_frame_gives_its_colour_and_the_floor_variance() {
    // §23 test 13.
    let cam = CameraModel::baxter_wrist();
    let ee = ee_at(0.0, 0.0, 0.3883);
    let s = stream_of(&cam, vec![(ee * cam.hand_offset, constant(&cam, [200, 150, 50]))]);
    let grid = GridSpec::default_at(0.0);
    let settings = RenderSettings::default();
    let (map, report) = render(&s, &grid, FocalSurface::Height(0.0), &settings, &NoProgress).unwrap();
    // The reference count: aperture pixels whose §3.4 hit lies on the grid.
    let g = geometry(&cam, &ee);
    let mut expected = 0u64;
    for v in 25..=375 {
        for u in 145..=495 {
            let hit = pixel_hit(&cam, &g, FocalSurface::Height(0.0), f64::from(u), f64::from(v));
            expected += u64::from(grid.cell_of(hit[0], hit[1]).is_some());
        }
    }
    assert_eq!((map.total_rays(), report.rays_in_map, report.rays_cast), (expected, expected, 123_201));
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let c = map.stats(i, j, 10.0);
            if !c.is_empty() {
                assert_eq!((c.mean, c.var), ([154.0, 69.0, 161.0], [10.0; 3]), "cell {i} {j}");
            }
        }
    }
    assert_eq!(map.height.as_ref().unwrap()[0], 0.0);
}

#[test]
fn apertures_baffles_and_masks_decide_the_rays() {
    // §23 test 14.
    let cam = CameraModel::baxter_wrist();
    let ee = ee_at(0.0, 0.0, 0.3883);
    let s = stream_of(&cam, vec![(ee * cam.hand_offset, constant(&cam, [90, 90, 90]))]);
    // A coarse grid that holds every hit.
    let grid = GridSpec::from_extent(0.01, [1.0, 1.0], [0.0; 3], 2, DEFAULT_MEMORY_LIMIT).unwrap();
    let cast = |settings: &RenderSettings, s: &Stream| {
        render(s, &grid, FocalSurface::Height(0.0), settings, &NoProgress).unwrap().1
    };
    let r = cast(&full(&cam), &s);
    assert_eq!((r.rays_cast, r.rays_in_map), (256_000, 256_000));
    assert_eq!(cast(&RenderSettings::default(), &s).rays_cast, 123_201);
    let narrow = cast(&RenderSettings { aperture: [400, 4], ..RenderSettings::default() }, &s);
    assert_eq!(narrow.rays_cast, 1_600);
    let wide = cast(&RenderSettings { aperture: [400, 1000], ..RenderSettings::default() }, &s);
    assert_eq!(wide.rays_cast, 256_000);
    assert_eq!(wide.warnings.len(), 1, "{:?}", wide.warnings);
    let baffled = cast(&RenderSettings { baffle: [11, 11], ..RenderSettings::default() }, &s);
    assert_eq!(baffled.rays_cast, 123_201 - 121);
    let mut masked = s.clone();
    let grey: Vec<u8> = (0..400).flat_map(|_| (0..640u32).map(|u| if u < 320 { 0 } else { 255 })).collect();
    masked.masks.insert(cam.id.clone(), Mask::from_grey(640, 400, &grey).unwrap());
    let r = cast(&full(&cam), &masked);
    assert_eq!((r.rays_cast, r.rays_in_map), (128_000, 128_000));
}

#[test]
fn frames_far_away_above_the_plane_or_tilted_are_counted() {
    // §23 tests 15-17.
    let cam = CameraModel::ci_wrist();
    let grid = GridSpec::default_at(0.0);
    let frames: Vec<_> = (0..100).map(|k| (ee_at(0.0, 0.0, 0.3883) * cam.hand_offset, hashed(&cam, k))).collect();
    let s = stream_of(&cam, frames);
    let settings = RenderSettings { cap: 30, ..full(&cam) };
    let (_, r) = render(&s, &grid, FocalSurface::Height(0.0), &settings, &NoProgress).unwrap();
    assert_eq!((r.frames_selected, r.frames_used), (25, 25));

    let far = stream_of(&cam, vec![(ee_at(10.0, 0.0, 0.3883) * cam.hand_offset, hashed(&cam, 1)); 3]);
    let (map, r) = render(&far, &grid, FocalSurface::Height(0.0), &full(&cam), &NoProgress).unwrap();
    assert_eq!((r.rays_in_map, r.frames_missing_map, map.total_rays()), (0, 3, 0));
    assert!(r.warnings.iter().any(|w| w.starts_with("no ray of 3 frames hit the map")), "{:?}", r.warnings);

    let (_, r) = render(&s, &grid, FocalSurface::Height(1.0), &full(&cam), &NoProgress).unwrap();
    assert_eq!((r.skipped_not_in_front, r.frames_used), (100, 0));

    let r15 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 15f64.to_radians()) * crane();
    let tilted = stream_of(&cam, vec![(Iso3::from_parts(Translation3::new(0.0, 0.0, 0.37), r15), hashed(&cam, 2))]);
    let (_, r) = render(&tilted, &grid, FocalSurface::Height(0.0), &full(&cam), &NoProgress).unwrap();
    assert_eq!((r.skipped_tilt, r.frames_used), (1, 0));
    let lenient = RenderSettings { max_tilt: 20f64.to_radians(), ..full(&cam) };
    let (_, r) = render(&tilted, &grid, FocalSurface::Height(0.0), &lenient, &NoProgress).unwrap();
    assert_eq!((r.skipped_tilt, r.frames_used), (0, 1));

    let empty = Stream::new();
    assert_eq!(
        render(&empty, &grid, FocalSurface::Height(0.0), &full(&cam), &NoProgress).unwrap_err(),
        VisionError::EmptyStream
    );
    let mut map = SumsMap::new(grid.clone());
    assert!(matches!(
        render_into(&mut map, &s, FocalSurface::Height(f64::NAN), &full(&cam), &NoProgress),
        Err(VisionError::InvalidArgument(_))
    ));
}

#[test]
fn a_cropped_stream_renders_what_its_window_saw_in_less_memory() {
    // §5.1 crop, §7.2 clipping: cropping to the aperture changes no sum; a larger aperture is
    // clipped to the crop with a warning.
    let cam = CameraModel::baxter_wrist();
    let full_stream = seeded_stream(&cam);
    let mut cropped = full_stream.clone();
    cropped.crop(351, 351).unwrap();
    assert!(
        cropped.memory_bytes() * 2 < full_stream.memory_bytes(),
        "{} vs {}",
        cropped.memory_bytes(),
        full_stream.memory_bytes()
    );
    let grid = GridSpec::default_at(0.0);
    let settings = RenderSettings::default();
    let (a, _) = render(&full_stream, &grid, FocalSurface::Height(0.0), &settings, &NoProgress).unwrap();
    let (b, r) = render(&cropped, &grid, FocalSurface::Height(0.0), &settings, &NoProgress).unwrap();
    assert_eq!(a.sums, b.sums);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let (c, r) = render(&cropped, &grid, FocalSurface::Height(0.0), &full(&cam), &NoProgress).unwrap();
    assert_eq!(c.sums, a.sums, "the full aperture sees only the window");
    assert!(r.warnings.iter().any(|w| w.contains("cropped")), "{:?}", r.warnings);
}
