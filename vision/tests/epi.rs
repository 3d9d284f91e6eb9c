//! Epipolar-plane images and light slabs (vision.md §16; §23 tests 43 and 44).
#![allow(clippy::unwrap_used)]

use back_vision::camera::CameraModel;
use back_vision::epi::{focal_plane_epi, image_epi, light_slab};
use back_vision::grid::GridSpec;
use back_vision::render::RenderSettings;
use back_vision::scene::{Quality, ScanSpec, SceneSpec, Table};

fn striped_scan() -> back_vision::Stream {
    let scene = SceneSpec::new(Table::Striped { rgb: [150.0; 3], stripes: vec![(0.0, 0.001, [20.0; 3])] }, vec![], 4);
    scene
        .scan(&CameraModel::ci_wrist(), &ScanSpec::parse("line 48").unwrap(), Quality::Fast, &GridSpec::default_at(0.0))
        .unwrap()
        .0
}

/// The slope dx/ds of the dark stripe in a focal-plane EPI: per bin row, the darkness-weighted
/// centroid of x, fitted by least squares against the bin's slope.
fn stripe_slope(img: &image::RgbImage, grid: &GridSpec, s_max: f64) -> f64 {
    let bins = img.height() as usize;
    let (mut pts, mut ws) = (vec![], vec![]);
    for b in 0..bins {
        let row = (bins - 1 - b) as u32;
        let (mut sw, mut swx) = (0.0, 0.0);
        for i in 0..img.width() {
            let p = img.get_pixel(i, row).0;
            if p == [0, 0, 0] {
                continue;
            }
            // Only clearly dark cells: the rest of the row is the lit table with sensor noise.
            let dark = (150.0 - f64::from(p[1]) - 10.0).max(0.0);
            let (x, _) = grid.cell_centre(i, 0);
            sw += dark;
            swx += dark * x;
        }
        if sw > 10.0 {
            let s = -s_max + (b as f64 + 0.5) * 2.0 * s_max / bins as f64;
            pts.push((s, swx / sw));
            ws.push(sw);
        }
    }
    assert!(pts.len() >= 8, "{} bins see the stripe", pts.len());
    let n = pts.len() as f64;
    let (ms, mx) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let cov: f64 = pts.iter().map(|(s, x)| (s - ms) * (x - mx)).sum();
    let var: f64 = pts.iter().map(|(s, _)| (s - ms).powi(2)).sum();
    cov / var
}

#[test]
fn a_stripe_on_the_table_is_vertical_in_focus_and_slopes_by_the_plane_offset() {
    // §23 test 43.
    let stream = striped_scan();
    let grid = GridSpec::default_at(0.0);
    let settings = RenderSettings { aperture: [200, 320], ..RenderSettings::default() };
    // s_max of ci_wrist's full image: max(μx·160, μy·100).
    let s_max = (0.0048f64 * 160.0).max(0.0049 * 100.0);
    let (_, j) = grid.cell_of(0.0, 0.0).unwrap();
    let at = |h: f64| stripe_slope(&focal_plane_epi(&stream, &grid, j, h, 32, &settings).unwrap(), &grid, s_max);
    let (in_focus, above) = (at(0.0), at(0.05));
    assert!(in_focus.abs() <= 0.002, "slope {in_focus} at h = 0");
    assert!((above - 0.05).abs() <= 0.003, "slope {above} at h = 0.05");
}

#[test]
fn epi_and_slab_sizes() {
    // §23 test 44.
    let stream = striped_scan();
    let grid = GridSpec::default_at(0.0);
    let settings = RenderSettings { aperture: [200, 320], ..RenderSettings::default() };
    let epi = image_epi(&stream, 100, &settings).unwrap();
    assert_eq!(epi.dimensions(), (320, 48));
    let slab = light_slab(&stream, &grid, (120, 129, 120, 129), 0.0, 8, &settings, 1 << 30).unwrap();
    assert_eq!(slab.dimensions(), (80, 80));
    assert!(slab.pixels().any(|p| p.0 == [0, 0, 0]), "some bins see no ray: black");
    assert!(slab.pixels().any(|p| p.0 != [0, 0, 0]));
    assert!(
        light_slab(&stream, &grid, (0, 250, 0, 250), 0.0, 64, &settings, 1 << 20).is_err(),
        "past the memory limit"
    );
    assert!(matches!(image_epi(&back_vision::Stream::new(), 0, &settings), Err(back_vision::VisionError::EmptyStream)));
}
