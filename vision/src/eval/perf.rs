//! The performance targets T10a–f of vision.md §19.1, timed side by side with the reference
//! kernel in the same run (full tier only; they gate only with `--strict-perf`).

use super::corpus::Setup;
use super::targets::reference_kernel;
use super::{Row, Status};
use crate::camera::{CameraModel, FocalSurface};
use crate::grid::SumsMap;
use crate::render::{render_with, NoProgress, RayPlan, RenderSettings};
use crate::scene::{ee_pose, Quality, ScanSpec};
use crate::stream::Stream;
use crate::sweep::{planes, sweep, DepthSettings};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// T10a's corpus: 1000 frames of `objects10` on a spiral, 640 × 400, `Fast` (synthesis is not
/// timed), built once per process and seed.
pub fn t10_corpus(setup: &Setup) -> Arc<Stream> {
    /// The corpora built so far, by seed.
    type Corpora = Mutex<Vec<(u64, Arc<Stream>)>>;
    static CACHE: OnceLock<Corpora> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(vec![]));
    let seed = setup.seed(1);
    if let Some((_, s)) = cache.lock().ok().and_then(|c| c.iter().find(|(k, _)| *k == seed).cloned()) {
        return s;
    }
    let cam = CameraModel::baxter_wrist();
    let spec = ScanSpec::Spiral { frames: 1000, step: 0.01625 };
    let stream = setup
        .preset("objects10", 1)
        .scan_frames(&cam, &spec, Quality::Fast, &crate::scene::ScanOptions::default())
        .map(|r| Arc::new(r.0))
        .unwrap_or_default();
    if let Ok(mut c) = cache.lock() {
        c.push((seed, stream.clone()));
    }
    stream
}

fn perf_row(id: &str, setup: &Setup, metric: &str, measured: String, target: &str, pass: bool) -> Row {
    Row { perf: true, ..Row::new(id, setup.tier, metric, measured, target, pass) }
}

/// The best of three timings of `f`, in seconds, and its last result.
fn timed<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = f();
    for _ in 0..2 {
        let t = Instant::now();
        last = f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, last)
}

pub fn t10(setup: &Setup) -> Vec<Row> {
    if setup.ci() {
        return ["T10a", "T10b", "T10c", "T10d", "T10e", "T10f"]
            .iter()
            .map(|id| super::Row::full_only(id, "performance (§19.1)"))
            .collect();
    }
    let workers = rayon::current_num_threads();
    let stream = t10_corpus(setup);
    let grid = setup.grid();
    let settings = RenderSettings::default();
    let mut rows = vec![];
    // T10a: one plane, against the reference kernel in the same run.
    let render_once = |stream: &Stream, settings: &RenderSettings| {
        let mut map = SumsMap::new(grid.clone());
        RayPlan::new(stream, &grid, settings)
            .and_then(|plan| render_with(&mut map, &plan, stream, FocalSurface::Height(0.0), &NoProgress, &|_, _| true))
            .map(|r| (map, r))
    };
    let (secs, result) = timed(|| render_once(&stream, &settings));
    let t = Instant::now();
    let (_, rays_ref) = reference_kernel(&stream, &grid, &settings, 0.0);
    let reference = t.elapsed().as_secs_f64();
    let rays = result.as_ref().map_or(0, |r| r.1.rays_cast);
    rows.push(perf_row(
        "T10a",
        setup,
        &format!("1 plane, {} frames × 351², {workers} workers", stream.len()),
        format!(
            "{secs:.3} s ({:.0} Mrays/s); reference {reference:.2} s ({:.0} Mrays/s)",
            rays as f64 / secs / 1e6,
            rays_ref as f64 / reference / 1e6
        ),
        "≤ 0.6 s",
        secs <= 0.6 && result.is_ok(),
    ));
    // T10b: a 13-plane sweep with ML and marginal.
    let hs = planes(0.0, 0.12, 0.01).unwrap_or_default();
    let t = Instant::now();
    let swept = sweep(&stream, &grid, &hs, &settings, DepthSettings::default(), false, &NoProgress);
    let secs = t.elapsed().as_secs_f64();
    rows.push(perf_row(
        "T10b",
        setup,
        "13-plane sweep, ML + marginal",
        format!("{secs:.2} s"),
        "≤ 8 s",
        secs <= 8.0 && swept.is_ok(),
    ));
    // T10c: 4000 full frames (the 1000 images shared four times, at their poses).
    let mut big = Stream::new();
    for cam in stream.cameras.values() {
        let _ = big.add_camera(cam.clone());
    }
    big.masks = stream.masks.clone();
    for k in 0..4 {
        for (i, f) in stream.frames.iter().enumerate() {
            let mut f = f.clone();
            f.t = (k * stream.len() + i) as f64;
            let _ = big.push(f);
        }
    }
    let full = RenderSettings { aperture: [400, 640], cap: 4000, ..RenderSettings::default() };
    let (secs, result) = timed(|| render_once(&big, &full));
    let rays = result.as_ref().map_or(0, |r| r.1.rays_cast);
    rows.push(perf_row(
        "T10c",
        setup,
        &format!("1 plane, {} frames × 640 × 400 ({:.2e} rays)", big.len(), rays as f64),
        format!("{secs:.2} s"),
        // vision.md §19.1 says 5 s; the vision issue asks for 1e9 rays in at most 4 s, and the
        // issue wins.
        "≤ 4 s",
        secs <= 4.0,
    ));
    // T10d: 4000 frames cropped to 351² (each its own copy, as loaded frames would be).
    drop(result);
    let mut cropped = big.clone();
    let bytes = cropped.crop(351, 351).map(|_| cropped.memory_bytes()).unwrap_or(usize::MAX);
    drop(cropped);
    rows.push(perf_row(
        "T10d",
        setup,
        "4000 frames cropped to 351² (memory_bytes)",
        format!("{:.3} GB", bytes as f64 / 1e9),
        "≤ 1.5 GB",
        (bytes as f64) <= 1.5e9,
    ));
    // T10e: the accumulators of T10a's render.
    let limit = (32 * workers as u64 + 64) * grid.cells() as u64 + (1 << 20);
    let used = render_once(&stream, &settings).map_or(u64::MAX, |r| r.1.accumulator_bytes);
    rows.push(perf_row(
        "T10e",
        setup,
        &format!("accumulator memory, {workers} workers"),
        format!("{:.1} MB", used as f64 / 1e6),
        &format!("≤ {:.1} MB", limit as f64 / 1e6),
        used <= limit,
    ));
    // T10f: one synthetic wrist frame.
    let cam = CameraModel::baxter_wrist();
    let scene = setup.preset("objects10", 1);
    let pose = ee_pose(0.0, 0.0) * cam.hand_offset;
    let (secs, _) = timed(|| scene.render_frame(&cam, &pose, 1, Quality::Fast));
    let mut row = perf_row(
        "T10f",
        setup,
        "synthetic 640 × 400 frame, Fast",
        format!("{:.1} ms", secs * 1e3),
        "≤ 33 ms (reported)",
        secs <= 0.033,
    );
    row.status = Status::Reported;
    rows.push(row);
    rows
}
