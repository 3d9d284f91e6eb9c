//! Render speed (vision.md §19, T10a's workload at a chosen size): one plane of N frames ×
//! 351² aperture onto the 251² map, with this crate's kernel (exact u32 cells, every core) next
//! to a straightforward reference kernel (f64 per-cell accumulators, one thread), both on the
//! same synthetic frames in the same run. Synthesis is not timed.
//!
//! `cargo run --release -p back-vision --example render_speed [-- FRAMES]` (default 200)

use back_vision::camera::{CameraModel, FocalSurface, RayGeometry};
use back_vision::grid::GridSpec;
use back_vision::render::{render, Aperture, NoProgress, RenderSettings};
use back_vision::scene::{Quality, ScanSpec, SceneSpec};
use std::time::Instant;

/// The reference: per pixel, the §3.4 hit in f64, its cell, seven f64 sums; one thread.
fn reference(stream: &back_vision::Stream, grid: &GridSpec, settings: &RenderSettings) -> (Vec<[f64; 7]>, u64) {
    let mut cells = vec![[0.0f64; 7]; grid.cells()];
    let mut rays = 0u64;
    for f in &stream.frames {
        let cam = &stream.cameras[&f.camera];
        let Some(ap) = Aperture::new(cam, settings) else { continue };
        let g = RayGeometry::new(cam, &(grid.anchor.inverse() * f.pose));
        let (ahat, bhat) = cam.tables();
        for v in ap.rows.0..=ap.rows.1 {
            for (a, b) in ap.runs(v, stream.masks.get(&f.camera)) {
                for u in a..b {
                    rays += 1;
                    let Some(([x, y], _)) = g.hit(FocalSurface::Height(0.0), ahat[u as usize], bhat[v as usize]) else {
                        continue;
                    };
                    let Some((i, j)) = grid.cell_of(x, y) else { continue };
                    let k = f.window(cam).offset(u, v).unwrap_or(0);
                    let c = &mut cells[grid.index(i, j)];
                    c[0] += 1.0;
                    for ch in 0..3 {
                        let p = f64::from(f.ycc[k + ch]);
                        c[1 + ch] += p;
                        c[4 + ch] += p * p;
                    }
                }
            }
        }
    }
    (cells, rays)
}

fn main() {
    let frames: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let cam = CameraModel::baxter_wrist();
    let grid = GridSpec::default_at(0.0);
    eprintln!("synthesising {frames} frames of 640 × 400 (not timed) …");
    let scene = SceneSpec::preset("objects10", 1).expect("a preset");
    let spec = ScanSpec::parse(&format!("spiral {frames}")).expect("a scan");
    let (stream, _) = scene.scan(&cam, &spec, Quality::Fast, &grid).expect("a scan");
    let settings = RenderSettings::default();

    let t = Instant::now();
    let (map, report) = render(&stream, &grid, FocalSurface::Height(0.0), &settings, &NoProgress).expect("a render");
    let fast = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (cells, rays) = reference(&stream, &grid, &settings);
    let slow = t.elapsed().as_secs_f64();

    // The two agree on every count (the kernels differ only in cells within 1e-9 of a boundary).
    let differ = map.sums.iter().zip(&cells).filter(|(a, b)| a[0] as f64 != b[0]).count();
    let mrays = |secs: f64| report.rays_cast as f64 / secs / 1e6;
    let per_1000 = |secs: f64| secs * 1000.0 / frames as f64;
    println!(
        "{frames} frames × 351² aperture → 251² map, {} rays ({} on the map); {} workers",
        report.rays_cast,
        report.rays_in_map,
        rayon::current_num_threads()
    );
    println!("{:<34} {:>9} {:>11} {:>22}", "kernel", "seconds", "Mrays/s", "1000 frames (T10a ≤ 0.6 s)");
    println!("{:<34} {:>9.3} {:>11.1} {:>22.3}", "exact u32 cells, all workers", fast, mrays(fast), per_1000(fast));
    println!("{:<34} {:>9.3} {:>11.1} {:>22.3}", "reference f64 cells, one thread", slow, mrays(slow), per_1000(slow));
    println!(
        "speed-up {:.1}×; cells whose counts differ: {differ} of {} (boundary cases); reference rays {rays}",
        slow / fast,
        grid.cells()
    );
}
