//! Render speed (vision.md §19, T10a's workload at a chosen size): one plane of N frames ×
//! 351² aperture onto the 251² map, with this crate's kernel (exact u32 cells, every core) next
//! to a straightforward reference kernel (f64 per-cell accumulators, one thread), both on the
//! same synthetic frames in the same run. Synthesis is not timed.
//!
//! `cargo run --release -p back-vision --example render_speed [-- FRAMES]` (default 200)

use back_vision::camera::{CameraModel, FocalSurface};
use back_vision::grid::GridSpec;
use back_vision::render::{render, NoProgress, RenderSettings};
use back_vision::scene::{Quality, ScanOptions, ScanSpec, SceneSpec};
use std::time::Instant;

fn main() {
    let frames: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let cam = CameraModel::baxter_wrist();
    let grid = GridSpec::default_at(0.0);
    eprintln!("synthesising {frames} frames of 640 × 400 (not timed) …");
    let scene = SceneSpec::preset("objects10", 1).expect("a preset");
    let spec = ScanSpec::parse(&format!("spiral {frames}")).expect("a scan");
    let (stream, _) = scene.scan_frames(&cam, &spec, Quality::Fast, &ScanOptions::default()).expect("a scan");
    let settings = RenderSettings::default();

    let t = Instant::now();
    let (map, report) = render(&stream, &grid, FocalSurface::Height(0.0), &settings, &NoProgress).expect("a render");
    let fast = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (cells, rays) = back_vision::eval::reference_kernel(&stream, &grid, &settings, 0.0);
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
