//! The accuracy targets T0–T9 of vision.md §22, each measured on its tier's corpora.

use super::corpus::{uniform, Scan, Setup};
use super::{Row, Status, Tier};
use crate::calib::{calibrate, Param};
use crate::camera::{CameraModel, FocalSurface, Iso3, RayGeometry};
use crate::discrepancy::{change_probability, discrepancy, DiscrepancyMode, DiscrepancySettings};
use crate::grid::{CellStats, GridSpec, StatsMap, SumsMap};
use crate::labelling::{label_rays, LabelSettings};
use crate::model::{capture, classify, localize, wrap, ModelSettings, ObjectModel};
use crate::poses::{gauge_fixed_rms, refine_poses, RefineSettings};
use crate::reflection::{suppress_reflections, SuppressionMode};
use crate::render::{render, CellMap, NoProgress, RenderSettings};
use crate::scene::{ee_pose, FramePerturbation, ScanOptions, SceneSpec};
use crate::stream::Stream;
use crate::sweep::{planes, sweep, DepthSettings};
use crate::GroundTruth;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

/// The ten Table 5.1 objects.
const TEN: [&str; 10] =
    ["banana", "clampL", "clampS", "arch", "duploY", "duploTall", "mustard", "padlock", "duckie", "strawberry"];

fn mm(v: f64) -> String {
    format!("{:.2} mm", v * 1e3)
}

fn pct(v: f64) -> String {
    format!("{:.1} %", v * 100.0)
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn stats_of(map: &SumsMap) -> StatsMap {
    StatsMap::from_sums(map, DepthSettings::default().sigma2_min)
}

/// The real-valued YCbCr of an RGB albedo (§4's forward transform without rounding).
fn ycc(a: [f32; 3]) -> [f64; 3] {
    let (r, g, b) = (f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
    let y = 0.299 * r + 0.587 * g + 0.114 * b;
    [y, 128.0 + 0.564 * (b - y), 128.0 + 0.713 * (r - y)]
}

/// Cells within `band` cells (along the grid axes) of a footprint edge.
fn near_edge(truth: &GroundTruth, band: i64) -> Vec<bool> {
    let g = &truth.grid;
    let (nx, ny) = (i64::from(g.nx), i64::from(g.ny));
    (0..g.cells())
        .map(|k| {
            let (i, j) = ((k as i64) % nx, (k as i64) / nx);
            let l = truth.label[k];
            (-band..=band).any(|d| {
                [(i + d, j), (i, j + d)]
                    .iter()
                    .any(|&(a, b)| a >= 0 && b >= 0 && a < nx && b < ny && truth.label[(a + nx * b) as usize] != l)
            })
        })
        .collect()
}

/// Cells whose centre lies in the square the spiral covers (±0.14 m).
fn covered(grid: &GridSpec) -> Vec<bool> {
    (0..grid.cells())
        .map(|k| {
            let (x, y) = grid.cell_centre(k as u32 % grid.nx, k as u32 / grid.nx);
            x.abs() <= 0.14 && y.abs() <= 0.14
        })
        .collect()
}

/// M(h) of T2: the mean of var_Cb + var_Cr over `cells`.
fn chroma_m(map: &SumsMap, cells: &[usize]) -> f64 {
    cells
        .iter()
        .map(|&k| {
            let c = CellStats::from_sums(&map.sums[k], DepthSettings::default().sigma2_min);
            c.var[1] + c.var[2]
        })
        .sum::<f64>()
        / cells.len().max(1) as f64
}

// ---------------------------------------------------------------------------------------- T0

/// A seeded camera pose over the table: tilt ≤ 10°, any yaw.
pub fn random_pose(seed: u64) -> Iso3 {
    let yaw = uniform(seed, 1) * std::f64::consts::TAU;
    let tilt = uniform(seed, 2) * 10f64.to_radians();
    let dir = uniform(seed, 3) * std::f64::consts::TAU;
    let axis = nalgebra::Unit::new_normalize(Vector3::new(dir.cos(), dir.sin(), 0.0));
    let r = UnitQuaternion::from_axis_angle(&axis, tilt)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * ee_pose(0.0, 0.0).rotation;
    Iso3::from_parts(
        Translation3::new(uniform(seed, 4) * 0.2 - 0.1, uniform(seed, 5) * 0.2 - 0.1, 0.3 + uniform(seed, 6) * 0.1),
        r,
    )
}

/// The §3.4 hit of pixel (u, v) on `surface`.
pub fn pixel_hit(cam: &CameraModel, g: &RayGeometry, surface: FocalSurface, u: f64, v: f64) -> Option<[f64; 2]> {
    let (ah, bh) = (cam.undistort(0, u - cam.principal[0]), cam.undistort(1, v - cam.principal[1]));
    g.hit(surface, ah, bh).map(|h| h.0)
}

/// The worst round-trip errors over 10⁴ seeded (pixel, h, pose): world → pixel → world (m) and
/// pixel → world → pixel (px), with κy = 8e-7.
pub fn round_trips(seed: u64) -> (f64, f64) {
    let mut cam = CameraModel::baxter_wrist();
    cam.kappa = [0.0, 8e-7];
    let (mut world, mut pixel) = (0f64, 0f64);
    for k in 0..10_000u64 {
        let s = seed.wrapping_add(k);
        let t_mc = random_pose(s);
        let g = RayGeometry::new(&cam, &t_mc);
        let (u, v) = (uniform(s, 7) * 639.0, uniform(s, 8) * 399.0);
        let h = uniform(s, 9) * 0.2;
        let surface = FocalSurface::Height(h);
        let Some(hit) = pixel_hit(&cam, &g, surface, u, v) else {
            return (f64::INFINITY, f64::INFINITY);
        };
        let p_c = t_mc.inverse() * Point3::new(hit[0], hit[1], h);
        let Some(px) = cam.project(&p_c.coords) else { return (f64::INFINITY, f64::INFINITY) };
        pixel = pixel.max((px[0] - u).abs()).max((px[1] - v).abs());
        let Some(back) = pixel_hit(&cam, &g, surface, px[0], px[1]) else { return (f64::INFINITY, f64::INFINITY) };
        world = world.max((back[0] - hit[0]).abs()).max((back[1] - hit[1]).abs());
    }
    (world, pixel)
}

/// Pixels of 8 seeded frames whose kernel cell differs from ⌊§3.4 hit⌋, away (> 1e-9 cell) from
/// cell boundaries; and the pixels compared.
pub fn kernel_floor_mismatches(seed: u64) -> (usize, usize) {
    let cam = CameraModel::baxter_wrist();
    let grid = GridSpec::default_at(0.0);
    let (xc, yc) = grid.centre_cell();
    let (mut bad, mut compared) = (0, 0);
    for f in 0..8u64 {
        let g = RayGeometry::new(&cam, &random_pose(seed.wrapping_add(100 + f)));
        let h = uniform(seed.wrapping_add(f), 11) * 0.2;
        let k = CellMap::new(&g, &grid, FocalSurface::Height(h));
        for v in (0..400).step_by(7) {
            let row = k.row(f64::from(v) - 200.0);
            for u in (0..640).step_by(5) {
                let (x, y) = k.at(f64::from(u) - 320.0, &row);
                let Some(hit) = pixel_hit(&cam, &g, FocalSurface::Height(h), f64::from(u), f64::from(v)) else {
                    bad += 1;
                    continue;
                };
                let (rx, ry) = (hit[0] / grid.cell + xc + 0.5, hit[1] / grid.cell + yc + 0.5);
                let near = |a: f64| (a - a.round()).abs() <= 1e-9;
                if !near(rx) && !near(ry) {
                    compared += 1;
                    bad += usize::from((x.floor(), y.floor()) != (rx.floor(), ry.floor()));
                }
            }
        }
    }
    (bad, compared)
}

/// The straightforward reference kernel (f64 per-cell sums, one thread, the §3.4 hit per pixel):
/// (Σn, ΣY, ΣCb, ΣCr, ΣY², ΣCb², ΣCr²) per cell, and the rays cast.
pub fn reference_kernel(stream: &Stream, grid: &GridSpec, settings: &RenderSettings, h: f64) -> (Vec<[f64; 7]>, u64) {
    let mut cells = vec![[0.0f64; 7]; grid.cells()];
    let mut rays = 0u64;
    for &i in &crate::render::select_frames(stream.len(), settings.stride, settings.cap) {
        let f = &stream.frames[i];
        let Some(cam) = stream.cameras.get(&f.camera) else { continue };
        let Some(ap) = crate::render::Aperture::new(cam, settings) else { continue };
        let g = RayGeometry::new(cam, &(grid.anchor.inverse() * f.pose));
        let (ahat, bhat) = cam.tables();
        let win = f.window(cam);
        for v in ap.rows.0..=ap.rows.1 {
            for (a, b) in ap.runs(v, stream.masks.get(&f.camera)) {
                for u in a..b {
                    let Some(k) = win.offset(u, v) else { continue };
                    rays += 1;
                    let Some(([x, y], _)) = g.hit(FocalSurface::Height(h), ahat[u as usize], bhat[v as usize]) else {
                        continue;
                    };
                    let Some((ci, cj)) = grid.cell_of(x, y) else { continue };
                    let c = &mut cells[grid.index(ci, cj)];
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

/// Cells whose sums differ between the kernel and the reference.
pub fn kernel_reference_mismatches(stream: &Stream, grid: &GridSpec, settings: &RenderSettings) -> usize {
    let Ok((map, _)) = render(stream, grid, FocalSurface::Height(0.0), settings, &NoProgress) else {
        return usize::MAX;
    };
    let (cells, _) = reference_kernel(stream, grid, settings, 0.0);
    map.sums.iter().zip(&cells).filter(|(a, b)| (0..7).any(|k| a[k] as f64 != b[k])).count()
}

pub fn t0(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let (world, pixel) = round_trips(setup.seed(0));
    let (floor_bad, compared) = kernel_floor_mismatches(setup.seed(0));
    let scan = setup.scan(&setup.preset("objects10", 3), "spiral 8", &ScanOptions::default());
    let kernel_bad = kernel_reference_mismatches(&scan.stream, &setup.grid(), &setup.render());
    vec![
        Row::new("T0", tier, "world→pixel→world, 10⁴ poses", format!("{world:.1e} m"), "≤ 1e-9 m", world <= 1e-9),
        Row::new("T0", tier, "pixel→world→pixel, κy 8e-7", format!("{pixel:.1e} px"), "≤ 1e-6 px", pixel <= 1e-6),
        Row::new(
            "T0",
            tier,
            "kernel vs scalar reference, 8 frames",
            format!("{kernel_bad} cells differ"),
            "identical",
            kernel_bad == 0,
        ),
        Row::new(
            "T0",
            tier,
            "kernel vs ⌊§3.4 hit⌋ off boundaries",
            format!("{floor_bad} of {compared} differ"),
            "identical",
            floor_bad == 0 && compared > 0,
        ),
    ]
}

// ---------------------------------------------------------------------------------------- T1

/// The stream with its frames in another order (the frame times decide the order, so pixels and
/// poses move between times).
pub fn reordered(stream: &Stream, order: &[usize]) -> Stream {
    let mut other = Stream::new();
    for cam in stream.cameras.values() {
        let _ = other.add_camera(cam.clone());
    }
    other.masks = stream.masks.clone();
    for (k, &i) in order.iter().enumerate() {
        let mut f = stream.frames[i].clone();
        f.t = k as f64;
        let _ = other.push(f);
    }
    other
}

/// Whether renders with 1, 2, 3 and 8 workers and with the frames forward, reversed and
/// shuffled all give the same u64 sums: (worker counts agree, orders agree).
pub fn determinism(stream: &Stream, grid: &GridSpec, settings: &RenderSettings) -> (bool, bool) {
    // Every frame, whatever the cap, so that any order sees the same frames.
    let settings = &RenderSettings { cap: stream.len().max(1), ..settings.clone() };
    let run = |s: &Stream, threads: usize| -> Option<SumsMap> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().ok()?;
        pool.install(|| render(s, grid, FocalSurface::Height(0.0), settings, &NoProgress).ok().map(|r| r.0))
    };
    let Some(reference) = run(stream, 1) else { return (false, false) };
    let workers = [2, 3, 8].iter().all(|&t| run(stream, t).is_some_and(|m| m.sums == reference.sums));
    let n = stream.len();
    let forward: Vec<usize> = (0..n).collect();
    let reversed: Vec<usize> = (0..n).rev().collect();
    let mut shuffled = forward.clone();
    for k in (1..n).rev() {
        shuffled.swap(k, (uniform(7, k as u64) * (k + 1) as f64) as usize);
    }
    let orders = [forward, reversed, shuffled]
        .iter()
        .all(|o| run(&reordered(stream, o), 3).is_some_and(|m| m.sums == reference.sums));
    (workers, orders)
}

pub fn t1(setup: &Setup) -> Vec<Row> {
    let stream = if setup.ci() {
        std::sync::Arc::new(setup.frames(&setup.preset("flat", 11), "spiral 64", setup.quality()))
    } else {
        super::perf::t10_corpus(setup)
    };
    let (workers, orders) = determinism(&stream, &setup.grid(), &setup.render());
    let data = format!("{} frames", stream.len());
    vec![
        Row::new(
            "T1",
            setup.tier,
            &format!("sums, 1/2/3/8 workers, {data}"),
            verdict(workers),
            "bit-identical",
            workers,
        ),
        Row::new("T1", setup.tier, "sums, forward/reversed/shuffled frames", verdict(orders), "bit-identical", orders),
    ]
}

fn verdict(same: bool) -> String {
    if same { "identical" } else { "differ" }.into()
}

// ---------------------------------------------------------------------------------------- T2

pub fn t2(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let (scene, frames, step) = setup.pick(("flat", "spiral 64", 0.002), ("objects10", "spiral 600", 0.001));
    let scan = setup.scan(&setup.preset(scene, 11), frames, &ScanOptions::default());
    let grid = setup.grid();
    let hs = planes(-0.03, 0.03, step).unwrap_or_default();
    let Ok(r) = sweep(&scan.stream, &grid, &hs, &setup.render(), DepthSettings::default(), true, &NoProgress) else {
        return vec![Row::new("T2", tier, "focus sweep", "failed".into(), "runs", false)];
    };
    let stack = r.stack.unwrap_or_default();
    // Footprints and 1 cm around them are left out.
    let edge = near_edge(&scan.truth, 5);
    let dense: Vec<usize> = (0..grid.cells())
        .filter(|&k| scan.truth.label[k] == 0 && !edge[k] && stack.iter().all(|m| m.sums[k][0] > 50))
        .collect();
    let m: Vec<f64> = stack.iter().map(|map| chroma_m(map, &dense)).collect();
    let best = (0..m.len()).min_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap_or(0);
    let argmin = hs.get(best).copied().unwrap_or(f64::NAN);
    let bad = (1..m.len()).filter(|&k| if k <= best { m[k] > m[k - 1] * 1.01 } else { m[k] < m[k - 1] * 0.99 }).count();
    let at_zero = hs.iter().position(|h| h.abs() < 1e-12).and_then(|k| stack.get(k));
    let psnr = at_zero.map_or(f64::NAN, |map| {
        let (mut se, mut n) = (0.0, 0.0);
        for &k in &dense {
            let c = CellStats::from_sums(&map.sums[k], 10.0);
            let want = ycc(scan.truth.albedo[k]);
            for (m, w) in c.mean.iter().zip(want) {
                se += (m - w).powi(2);
                n += 1.0;
            }
        }
        10.0 * (255.0f64.powi(2) / (se / n)).log10()
    });
    let min_psnr = setup.pick(26.0, 30.0);
    vec![
        Row::new(
            "T2",
            tier,
            &format!("argmin of M(h), {} cells", dense.len()),
            mm(argmin),
            &format!("within ±{}", mm(step)),
            argmin.abs() <= step + 1e-12 && dense.len() > 1000,
        ),
        Row::new("T2", tier, "M(h) unimodal (1 % deviations)", format!("{bad} deviations"), "0", bad == 0),
        Row::new(
            "T2",
            tier,
            "PSNR at h = 0 vs albedo",
            format!("{psnr:.1} dB"),
            &format!("≥ {min_psnr} dB"),
            psnr >= min_psnr,
        ),
    ]
}

// ---------------------------------------------------------------------------------------- T3

/// Per-cell depth errors on the object tops and the table of one scan, away from footprint
/// edges (1 cm) and textureless tops: ([(ML, marginal)] on tops, the same on the table).
type Errors = (Vec<(f64, f64)>, Vec<(f64, f64)>);

fn depth_errors(scan: &Scan, ml: &[f32], marginal: &[f32]) -> Errors {
    let truth = &scan.truth;
    let edge = near_edge(truth, 5);
    let inside = covered(&truth.grid);
    let textureless: Vec<u16> = truth
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| crate::scene::object_kind(&o.0).is_some_and(|k| !k.textured))
        .map(|(k, _)| k as u16 + 1)
        .collect();
    let (mut top, mut table) = (vec![], vec![]);
    for k in 0..truth.grid.cells() {
        if !inside[k] || edge[k] || ml[k].is_nan() || textureless.contains(&truth.label[k]) {
            continue;
        }
        let h = f64::from(truth.height[k]);
        let e = ((f64::from(ml[k]) - h).abs(), (f64::from(marginal[k]) - h).abs());
        if truth.label[k] == 0 { &mut table } else { &mut top }.push(e);
    }
    (top, table)
}

pub fn t3(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let (scenes, frames, top_h): (Vec<SceneSpec>, _, _) = if setup.ci() {
        (["clampS", "arch", "strawberry"].iter().map(|n| setup.preset(n, 5)).collect(), "spiral 96", 0.05)
    } else {
        (vec![setup.preset("objects10", 5)], "spiral 600", 0.195)
    };
    let hs = planes(0.0, top_h, 0.005).unwrap_or_default();
    let (mut top, mut table) = (vec![], vec![]);
    for scene in &scenes {
        let scan = setup.scan(scene, frames, &ScanOptions::default());
        let Ok(r) =
            sweep(&scan.stream, &setup.grid(), &hs, &setup.render(), DepthSettings::default(), false, &NoProgress)
        else {
            continue;
        };
        let (ml, marginal) = (r.ml.height.unwrap_or_default(), r.marginal.height.unwrap_or_default());
        let (t, b) = depth_errors(&scan, &ml, &marginal);
        top.extend(t);
        table.extend(b);
    }
    let mut all_ml: Vec<f64> = top.iter().chain(&table).map(|e| e.0).collect();
    let mut all_marginal: Vec<f64> = top.iter().chain(&table).map(|e| e.1).collect();
    let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let rms_ratio = rms(&all_marginal) / rms(&all_ml);
    let top_ok = top.iter().filter(|e| e.0 <= 0.01).count() as f64 / top.len().max(1) as f64;
    let table_ok = table.iter().filter(|e| e.0 <= 0.005).count() as f64 / table.len().max(1) as f64;
    let (ml_median, marginal_median) = (median(&mut all_ml), median(&mut all_marginal));
    let (top_target, table_target, m_median) = setup.pick((0.85, 0.95, 0.005), (0.90, 0.98, 0.004));
    let m_ratio = setup.pick(1.1, 1.0);
    let data = format!("{} top, {} table cells", top.len(), table.len());
    vec![
        Row::new("T3", tier, &format!("ML median error, {data}"), mm(ml_median), "≤ 5 mm", ml_median <= 0.005),
        Row::new(
            "T3",
            tier,
            "ML top within ±1 cm",
            pct(top_ok),
            &format!("≥ {}", pct(top_target)),
            top_ok >= top_target,
        ),
        Row::new(
            "T3",
            tier,
            "ML table within ±5 mm",
            pct(table_ok),
            &format!("≥ {}", pct(table_target)),
            table_ok >= table_target,
        ),
        Row::new(
            "T3m",
            tier,
            "marginal median error (γ = 1)",
            mm(marginal_median),
            &format!("≤ {}", mm(m_median)),
            marginal_median <= m_median,
        ),
        Row::new(
            "T3m",
            tier,
            "marginal RMS / ML RMS",
            format!("{rms_ratio:.2}"),
            &format!("≤ {m_ratio}"),
            rms_ratio <= m_ratio,
        ),
    ]
}

// ---------------------------------------------------------------------------------------- T4, T5

/// How a photograph of T4 and T5 is focused.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Focus {
    /// The table plane, h = 0 (the default of §22).
    Table,
    /// Every cell at its maximum-likelihood plane of 0 … `top` by 5 mm (§22's "ML-depth models
    /// and scenes": a tall object's top is in focus, so its place does not drift with the
    /// viewpoints that saw it).
    MlDepth { top: f64 },
}

/// A photograph from a scan of `scene`: the tier's camera and aperture; at the full tier from
/// `Fast` frames (T4 and T5 take many scans; see their metric text). Kept per process, so the
/// targets that scan the same scene (T4 and T5 share their captures and trials) render it once.
fn photograph(setup: &Setup, scene: &SceneSpec, frames: &str, focus: Focus) -> std::sync::Arc<StatsMap> {
    type Photos = std::sync::Mutex<Vec<(String, std::sync::Arc<StatsMap>)>>;
    static CACHE: std::sync::OnceLock<Photos> = std::sync::OnceLock::new();
    let key = format!("{:?}|{}|{focus:?}|{scene:?}|{frames}", setup.tier, setup.exact_poses);
    let cache = CACHE.get_or_init(|| std::sync::Mutex::new(vec![]));
    if let Some((_, p)) = cache.lock().ok().and_then(|c| c.iter().find(|(k, _)| *k == key).cloned()) {
        return p;
    }
    let grid = setup.grid();
    let quality = setup.pick(setup.quality(), crate::scene::Quality::Fast);
    let stream = setup.frames(scene, frames, quality);
    let photo = match focus {
        Focus::Table => render(&stream, &grid, FocalSurface::Height(0.0), &setup.render(), &NoProgress)
            .map(|(map, _)| stats_of(&map)),
        Focus::MlDepth { top } => planes(0.0, top, 0.005).and_then(|hs| {
            sweep(&stream, &grid, &hs, &setup.render(), DepthSettings::default(), false, &NoProgress)
                .map(|r| stats_of(&r.ml))
        }),
    }
    .unwrap_or_else(|_| StatsMap::from_sums(&SumsMap::new(grid), 10.0));
    let photo = std::sync::Arc::new(photo);
    if let Ok(mut c) = cache.lock() {
        c.push((key, photo.clone()));
    }
    photo
}

/// The photographs of T4 and T5: the bare table, object `name` alone at the origin, and trial k
/// of it at its seeded pose (the same scene in both targets).
fn background_photo(setup: &Setup, frames: &str, focus: Focus) -> std::sync::Arc<StatsMap> {
    photograph(setup, &setup.preset("flat", 100), frames, focus)
}

fn alone_photo(setup: &Setup, name: &str, frames: &str, focus: Focus) -> std::sync::Arc<StatsMap> {
    photograph(setup, &setup.scene(&[(name, 0.0, 0.0, 0.0)], 101 + name_index(name)), frames, focus)
}

/// Trial k of `name`: its pose and photograph.
fn trial_photo(
    setup: &Setup,
    name: &str,
    k: u64,
    frames: &str,
    focus: Focus,
) -> ((f64, f64, f64), std::sync::Arc<StatsMap>) {
    let n = name_index(name);
    let (x, y, theta) = trial_pose(setup.seed(400 + n), k);
    ((x, y, theta), photograph(setup, &setup.scene(&[(name, x, y, theta)], 200 + 10 * n + k), frames, focus))
}

/// The model of `name` captured alone at the origin (refinement off), on photographs focused by
/// `focus`.
fn captured_model(setup: &Setup, name: &str, frames: &str, focus: Focus) -> Option<ObjectModel> {
    let background = background_photo(setup, frames, focus);
    let alone = alone_photo(setup, name, frames, focus);
    let plain = ModelSettings { refine: false, ..ModelSettings::default() };
    capture(name, &alone, &background, &density_against(&alone, &background), &plain).ok()
}

/// A pose (x, y, θ) in the map plane.
type PlanePose = (f64, f64, f64);

/// Trial k of `name` searched for with `model`: the true pose, and the estimated origin and yaw
/// (`None` when the search failed).
fn locate_trial(
    setup: &Setup,
    model: &ObjectModel,
    k: u64,
    frames: &str,
    focus: Focus,
    refine: bool,
) -> (PlanePose, Option<PlanePose>) {
    let background = background_photo(setup, frames, focus);
    let (truth, scene) = trial_photo(setup, &model.name, k, frames, focus);
    let d = density_against(&scene, &background);
    let settings = ModelSettings { refine, ..ModelSettings::default() };
    let found = localize(model, &scene, &background, &d, &settings, &DiscrepancySettings::default()).ok().map(|l| {
        let (ox, oy) = origin_of(model, l.x, l.y, l.theta);
        (ox, oy, l.theta)
    });
    (truth, found)
}

/// The translation errors of `trials` localizations of `name` (refinement off) on photographs
/// focused by `focus`.
fn localization_errors(setup: &Setup, name: &str, trials: u64, frames: &str, focus: Focus) -> Vec<f64> {
    let Some(model) = captured_model(setup, name, frames, focus) else {
        return vec![f64::INFINITY; trials as usize];
    };
    (0..trials)
        .map(|k| match locate_trial(setup, &model, k, frames, focus, false) {
            ((x, y, _), Some((ox, oy, _))) => (ox - x).hypot(oy - y),
            (_, None) => f64::INFINITY,
        })
        .collect()
}

fn name_index(name: &str) -> u64 {
    TEN.iter().position(|n| *n == name).unwrap_or(TEN.len()) as u64
}

fn density_against(observed: &StatsMap, background: &StatsMap) -> Vec<f64> {
    discrepancy(observed, background, &DiscrepancySettings::default()).map(|d| d.density).unwrap_or_default()
}

/// An object's estimated origin from a located model: the model's pose less its capture offset.
fn origin_of(model: &ObjectModel, x: f64, y: f64, theta: f64) -> (f64, f64) {
    let [cx, cy, _] = model.capture_pose;
    let (s, c) = theta.sin_cos();
    (x - (c * cx - s * cy), y - (s * cx + c * cy))
}

/// Whether a kind's footprint is a cylinder (its yaw is not observable).
fn is_cylinder(name: &str) -> bool {
    crate::scene::object_kind(name).is_some_and(|k| matches!(k.shape, crate::scene::Shape::Cylinder { .. }))
}

/// Seeded trial poses: x, y ~ U(±0.08), θ ~ U(±π).
fn trial_pose(seed: u64, k: u64) -> (f64, f64, f64) {
    (
        uniform(seed, 3 * k) * 0.16 - 0.08,
        uniform(seed, 3 * k + 1) * 0.16 - 0.08,
        (uniform(seed, 3 * k + 2) * 2.0 - 1.0) * std::f64::consts::PI,
    )
}

pub fn t4(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let names: Vec<&str> = setup.pick(vec!["clampS", "arch", "strawberry"], TEN.to_vec());
    let (trials, frames) = setup.pick((4u64, "spiral 64"), (2u64, "spiral 200"));
    // At the full tier: fewer trials and `Fast` frames (see the metric text), so that the tier
    // stays near its half hour.
    // (object, error) per trial; §22 groups the objects ≤ 4.5 cm tall, duploTall and mustard.
    let mut errors: Vec<(&str, f64)> = vec![];
    let mut refined_errors: Vec<(&str, f64)> = vec![];
    let mut yaw_worst = 0f64;
    let mut arch_sign = true;
    let short = |name: &str| crate::scene::object_kind(name).is_some_and(|k| k.height <= 0.045 + 1e-9);
    for name in &names {
        let Some(model) = captured_model(setup, name, frames, Focus::Table) else {
            errors.push((name, f64::INFINITY));
            continue;
        };
        for k in 0..trials {
            for (refine, out) in [(false, &mut errors), (true, &mut refined_errors)] {
                if refine && setup.ci() {
                    continue;
                }
                let ((x, y, theta), Some((ox, oy, found_theta))) =
                    locate_trial(setup, &model, k, frames, Focus::Table, refine)
                else {
                    out.push((name, f64::INFINITY));
                    continue;
                };
                out.push((name, (ox - x).hypot(oy - y)));
                if !refine && !is_cylinder(name) && short(name) {
                    let yaw = wrap(found_theta - theta).abs();
                    // A box looks the same turned by π; the arch does not.
                    let yaw = if *name == "arch" { yaw } else { yaw.min(std::f64::consts::PI - yaw) };
                    yaw_worst = yaw_worst.max(yaw);
                    if *name == "arch" && yaw > std::f64::consts::FRAC_PI_2 {
                        arch_sign = false;
                    }
                }
            }
        }
    }
    let of = |v: &[(&str, f64)], keep: &dyn Fn(&str) -> bool| {
        v.iter().filter(|e| keep(e.0)).map(|e| e.1).collect::<Vec<_>>()
    };
    let small = of(&errors, &short);
    let m = mean(&small);
    let mut sorted = small.clone();
    let p95 = {
        sorted.sort_by(f64::total_cmp);
        sorted.get(((sorted.len() as f64 * 0.95).ceil() as usize).saturating_sub(1)).copied().unwrap_or(f64::NAN)
    };
    let data = format!("objects ≤ 4.5 cm, {} trials each, {frames}", trials);
    let mut rows = vec![
        Row::new(
            "T4",
            tier,
            &format!("mean translation error, {data}"),
            mm(m),
            setup.pick("≤ 2 mm", "≤ 1.5 mm"),
            m <= setup.pick(0.002, 0.0015),
        ),
        Row::new(
            "T4",
            tier,
            "worst yaw error (objects ≤ 4.5 cm, not cylinders)",
            format!("{:.1}°", yaw_worst.to_degrees()),
            "≤ 5°",
            yaw_worst <= 5f64.to_radians(),
        ),
        Row::new("T4", tier, "arch θ sign right in every trial", verdict_sign(arch_sign), "all", arch_sign),
    ];
    if !setup.ci() {
        rows.push(Row::new("T4", tier, "p95 translation error, objects ≤ 4.5 cm", mm(p95), "≤ 3 mm", p95 <= 0.003));
        for (name, limit) in [("duploTall", 0.004), ("mustard", 0.007)] {
            let e = mean(&of(&errors, &|n| n == name));
            rows.push(Row::new(
                "T4",
                tier,
                &format!("{name} mean error at h = 0"),
                mm(e),
                &format!("≤ {}", mm(limit)),
                e <= limit,
            ));
        }
        let e = mean(&localization_errors(setup, "duploTall", trials, frames, Focus::MlDepth { top: 0.125 }));
        rows.push(Row::new(
            "T4",
            tier,
            "duploTall mean error, ML-depth models and scenes (planes 0 … 0.125)",
            mm(e),
            "≤ 2 mm",
            e <= 0.002,
        ));
    }
    if setup.ci() {
        rows.push(Row::full_only("T4s", "mean error with refinement"));
    } else {
        let r = mean(&of(&refined_errors, &short));
        let mut row = Row::new(
            "T4s",
            tier,
            "mean error with refinement, objects ≤ 4.5 cm",
            mm(r),
            "≤ 0.7 mm (stretch)",
            r <= 0.0007,
        );
        if row.status == Status::Fail {
            row.status = Status::Stretch;
        }
        rows.push(row);
    }
    rows
}

fn verdict_sign(right: bool) -> String {
    if right { "right" } else { "wrong in some" }.into()
}

pub fn t5(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let mut rows = vec![];
    // T5: classification of isolated objects.
    let names: Vec<&str> = setup.pick(vec!["clampS", "arch", "duploY", "duckie"], TEN.to_vec());
    let (trials, frames) = setup.pick((3u64, "spiral 64"), (1u64, "spiral 200"));
    let background = background_photo(setup, frames, Focus::Table);
    let plain = ModelSettings { refine: false, ..ModelSettings::default() };
    let models: Vec<ObjectModel> =
        names.iter().filter_map(|name| captured_model(setup, name, frames, Focus::Table)).collect();
    let refs: Vec<&ObjectModel> = models.iter().collect();
    let mut right = 0;
    let mut total: usize = 0;
    for name in &names {
        for k in 0..trials {
            let (_, scene) = trial_photo(setup, name, k, frames, Focus::Table);
            let d = density_against(&scene, &background);
            total += 1;
            if let Ok(Some((i, _))) = classify(&refs, &scene, &background, &d, &plain, &DiscrepancySettings::default())
            {
                right += usize::from(refs[i].name == *name);
            }
        }
    }
    let need = setup.pick(total, (total * 99).div_ceil(100));
    rows.push(Row::new(
        "T5",
        tier,
        &format!("correct name, {} models × {trials}, {frames}", names.len()),
        format!("{right}/{total}"),
        &format!("≥ {need}/{total}"),
        right >= need && total > 0,
    ));
    if setup.ci() {
        rows.push(Row::full_only("T5c", "clutter5 queries located within 5 mm"));
    } else {
        // T5c: each object of ten clutter5 scenes looked for by name, D = 20 000.
        let deep = ModelSettings { search_depth: 20_000, ..plain };
        let (mut found, mut asked) = (0, 0);
        for scene_k in 0..10 {
            let scene = setup.preset("clutter5", 600 + scene_k);
            let observed = photograph(setup, &scene, frames, Focus::Table);
            let d = density_against(&observed, &background);
            for o in &scene.objects {
                let Some(model) = models.iter().find(|m| m.name == o.kind.name) else { continue };
                asked += 1;
                if let Ok(l) = localize(model, &observed, &background, &d, &deep, &DiscrepancySettings::default()) {
                    let (ox, oy) = origin_of(model, l.x, l.y, l.theta);
                    found += usize::from((ox - o.x).hypot(oy - o.y) <= 0.005);
                }
            }
        }
        rows.push(Row::new(
            "T5c",
            tier,
            &format!("clutter5 queries located within 5 mm, {frames}"),
            format!("{found}/{asked}"),
            "≥ 45/50",
            found >= 45 && asked == 50,
        ));
    }
    rows.extend(t5d(setup));
    rows.extend(t5n(tier));
    rows
}

/// T5d: false positives of a bare-table re-scan against its background, and the IoU of
/// {D > 0.5} with the footprint of one added object.
fn t5d(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let frames = setup.pick("spiral 48", "spiral 200");
    let grid = setup.grid();
    let observe = |scene: &SceneSpec| {
        let scan = setup.scan(scene, frames, &ScanOptions::default());
        let map = render(&scan.stream, &grid, FocalSurface::Height(0.0), &setup.render(), &NoProgress)
            .map(|r| stats_of(&r.0))
            .unwrap_or_else(|_| StatsMap::from_sums(&SumsMap::new(grid.clone()), 10.0));
        (map, scan.truth.label)
    };
    let (background, _) = observe(&setup.preset("flat", 7));
    let (again, _) = observe(&setup.preset("flat", 8));
    let settings = DiscrepancySettings::default();
    let inside = covered(&grid);
    let Ok(d) = discrepancy(&again, &background, &settings) else { return vec![] };
    let valid = (0..grid.cells()).filter(|&k| inside[k] && d.valid[k]).count();
    let fp = (0..grid.cells()).filter(|&k| inside[k] && d.valid[k] && d.density[k] > 0.5).count();
    let rate = fp as f64 / valid.max(1) as f64;
    // Objects whose mean chroma differs from the table's by ≥ 20 DN.
    let names: Vec<&str> = setup.pick(vec!["clampS", "strawberry"], vec!["clampS", "strawberry", "banana"]);
    let mut ious = vec![];
    for name in &names {
        let (with, label) = observe(&setup.preset(name, 9));
        let Ok(d) = discrepancy(&with, &background, &settings) else { continue };
        let (mut both, mut either) = (0, 0);
        for (x, l) in d.density.iter().zip(&label) {
            let c = *x > 0.5;
            both += usize::from(c && *l != 0);
            either += usize::from(c || *l != 0);
        }
        ious.push(both as f64 / either.max(1) as f64);
    }
    let worst = ious.iter().copied().fold(f64::INFINITY, f64::min);
    vec![
        Row::new(
            "T5d",
            tier,
            &format!("false-positive cells, {valid} valid"),
            format!("{:.3} %", rate * 100.0),
            "≤ 0.1 %",
            rate <= 0.001 && valid > 0,
        ),
        Row::new(
            "T5d",
            tier,
            &format!("worst IoU of D > 0.5 with the footprint ({})", names.join(", ")),
            format!("{worst:.2}"),
            "≥ 0.85",
            worst >= 0.85,
        ),
    ]
}

/// T5n: the §10.2 table.
fn t5n(tier: Tier) -> Vec<Row> {
    let cell = |mean: [f64; 3]| CellStats { n: 50, mean, var: [10.0; 3], raw_var: [10.0; 3] };
    let mu = cell([128.0; 3]);
    let point = DiscrepancySettings { mode: DiscrepancyMode::Point, ..DiscrepancySettings::default() };
    let noisy = DiscrepancySettings::default();
    let table = [
        ([128.0, 128.0, 128.0], 0.000240262, 0.0211323),
        ([128.0, 128.0, 143.0], 0.213780, 0.957212),
        ([188.0, 128.0, 128.0], 0.213780, 0.988843),
    ];
    let mut worst = 0f64;
    for (x, p, n) in table {
        worst = worst.max((change_probability(&cell(x), &mu, &point) - p).abs());
        worst = worst.max((change_probability(&cell(x), &mu, &noisy) - n).abs());
    }
    let single = cell([128.0, 128.0, 143.0]);
    let (p, n) = (change_probability(&single, &mu, &point), change_probability(&single, &mu, &noisy));
    vec![
        Row::new("T5n", tier, "§10.2 Point and NoisyOr values", format!("worst {worst:.1e}"), "±1e-6", worst <= 1e-6),
        Row::new(
            "T5n",
            tier,
            "single-channel row: Point, NoisyOr",
            format!("{p:.3}, {n:.3}"),
            "< 0.5, ≥ 0.9",
            p < 0.5 && n >= 0.9,
        ),
    ]
}

// ---------------------------------------------------------------------------------------- T6

/// Mean YCbCr distance of the cells' means to the true albedo over `cells` (cells without a
/// result are skipped).
fn colour_error(map: &SumsMap, truth: &GroundTruth, cells: &[usize]) -> f64 {
    let errors: Vec<f64> = cells
        .iter()
        .filter(|&&k| map.sums[k][0] > 0)
        .map(|&k| {
            let c = CellStats::from_sums(&map.sums[k], 10.0);
            let want = ycc(truth.albedo[k]);
            (0..3).map(|ch| (c.mean[ch] - want[ch]).powi(2)).sum::<f64>().sqrt()
        })
        .collect();
    mean(&errors)
}

pub fn t6(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let frames = setup.pick("spiral 96", "spiral 600");
    let scene = setup.preset("glossy", 21);
    let scan = setup.scan(&scene, frames, &ScanOptions::default());
    let rotated = setup.scan(&scene, frames, &ScanOptions { rotation: 45f64.to_radians(), ..ScanOptions::default() });
    let grid = setup.grid();
    let hs = planes(0.0, 0.06, 0.005).unwrap_or_default();
    let depth = DepthSettings::default();
    let truth = &scan.truth;
    let index_of = |name: &str| truth.objects.iter().position(|o| o.0 == name).map(|k| k as u16 + 1);
    let (dome, spoon, tile) = (index_of("dome"), index_of("spoon"), index_of("tile"));
    let ok = |k: usize| !truth.specular.is_empty() && truth.visibility.get(k).is_some_and(|&v| v > 0);
    let specular = |k: usize| truth.specular.get(k).is_some_and(|&s| s >= 0.1);
    let curved: Vec<usize> =
        (0..grid.cells()).filter(|&k| ok(k) && specular(k) && [dome, spoon].contains(&Some(truth.label[k]))).collect();
    let flat_glossy: Vec<usize> =
        (0..grid.cells()).filter(|&k| ok(k) && specular(k) && Some(truth.label[k]) == tile).collect();
    let matte: Vec<usize> = (0..grid.cells()).filter(|&k| ok(k) && !specular(k)).collect();
    let run = |s: &Scan, mode| suppress_reflections(&s.stream, &grid, &hs, &setup.render(), depth, mode, &NoProgress);
    let (Ok(dis), Ok(sim)) = (run(&scan, SuppressionMode::Dissimilar), run(&scan, SuppressionMode::Similar)) else {
        return vec![Row::new("T6", tier, "reflection suppression", "failed".into(), "runs", false)];
    };
    let single = &dis.first.ml;
    let ratio = |m: &SumsMap, cells: &[usize]| colour_error(m, truth, cells) / colour_error(single, truth, cells);
    let (a_curved, a_matte) = (ratio(&dis.map, &curved), ratio(&dis.map, &matte));
    let (b_tile, b_curved) = (ratio(&sim.map, &flat_glossy), ratio(&sim.map, &curved));
    let a_tile = ratio(&dis.map, &flat_glossy);
    // False discrepancy: the scan against its 45°-turned re-scan, single pass vs `Similar`.
    let false_area = |first: &SumsMap, second: &SumsMap| {
        discrepancy(&stats_of(second), &stats_of(first), &DiscrepancySettings::default())
            .map_or(usize::MAX, |d| d.count_above(0.5))
    };
    let (area, counts) = match run(&rotated, SuppressionMode::Similar) {
        Ok(again) => {
            let plain = false_area(single, &again.first.ml);
            let suppressed = false_area(&sim.map, &again.map);
            (suppressed as f64 / plain.max(1) as f64, format!(" ({suppressed} vs {plain} cells)"))
        }
        Err(_) => (f64::INFINITY, String::new()),
    };
    let (t_a, t_b) = setup.pick((0.7, 0.7), (0.5, 0.5));
    let data = format!("{} curved, {} tile, {} matte cells", curved.len(), flat_glossy.len(), matte.len());
    let cells_ok = !curved.is_empty() && !flat_glossy.is_empty();
    let reported = |id: &str, what: &str, v: f64| Row {
        status: Status::Reported,
        ..Row::new(id, tier, what, format!("{v:.2}"), "—", true)
    };
    vec![
        Row::new(
            "T6a",
            tier,
            &format!("Dissimilar: dome + spoon error ratio, {data}"),
            format!("{a_curved:.2}"),
            &format!("≤ {t_a}"),
            a_curved <= t_a && cells_ok,
        ),
        Row::new("T6a", tier, "Dissimilar: matte-cell error ratio", format!("{a_matte:.2}"), "≤ 1.1", a_matte <= 1.1),
        reported("T6a", "Dissimilar: tile error ratio", a_tile),
        Row::new(
            "T6b",
            tier,
            "Similar: tile error ratio",
            format!("{b_tile:.2}"),
            &format!("≤ {t_b}"),
            b_tile <= t_b && cells_ok,
        ),
        reported("T6b", "Similar: dome + spoon error ratio", b_curved),
        Row::new(
            "T6b",
            tier,
            "Similar: false discrepancy vs 45° re-scan",
            format!("{area:.2}{counts}"),
            &format!("≤ {t_b}"),
            area <= t_b,
        ),
    ]
}

// ---------------------------------------------------------------------------------------- T7

pub fn t7(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let mut truth_cam = setup.camera();
    if !setup.ci() {
        truth_cam.kappa[1] = 6e-7;
    }
    // A spiral, not §22's line scan: with the wrist camera's mount (image rows along −x) a line
    // along x moves no ray between frames along μx's axis, so μx cannot be recovered from it.
    let frames = setup.pick("spiral 48", "spiral 143");
    let scan = setup.scan_with(&setup.preset("calib", 5), frames, &ScanOptions::default(), &truth_cam);
    let mut stream = scan.stream;
    let grid = setup.grid();
    let settings = RenderSettings { aperture: [truth_cam.height, truth_cam.width], ..RenderSettings::default() };
    // Only μ starts off (4 % high); κy is searched afterwards from the preset's centre 8e-7.
    let mut cam = truth_cam.clone();
    cam.mu = [cam.mu[0] * 1.04, cam.mu[1] * 1.04];
    let search = |cam: &mut CameraModel, stream: &mut Stream, param: Param, centre: f64, step: f64, steps: usize| {
        if let Ok((best, _)) = calibrate(stream, cam, param, [0.0, 0.0], [centre, step], steps, &grid, &settings, 10.0)
        {
            crate::calib::set_param(cam, param, best, [0.0, 0.0]);
            stream.cameras.insert(cam.id.clone(), cam.clone());
        }
    };
    stream.cameras.insert(cam.id.clone(), cam.clone());
    for param in [Param::MuX, Param::MuY, Param::MuX] {
        let centre = if param == Param::MuX { cam.mu[0] } else { cam.mu[1] };
        search(&mut cam, &mut stream, param, centre, centre * 0.0025, 32);
    }
    let ex = cam.mu[0] / truth_cam.mu[0] - 1.0;
    let ey = cam.mu[1] / truth_cam.mu[1] - 1.0;
    let mut rows = vec![Row::new(
        "T7",
        tier,
        &format!("calibrateFullMus from +4 %, {frames}"),
        format!("μx {:+.2} %, μy {:+.2} %", ex * 100.0, ey * 100.0),
        "within ±0.25 %",
        ex.abs() <= 0.0025 + 1e-9 && ey.abs() <= 0.0025 + 1e-9,
    )];
    if setup.ci() {
        rows.push(Row::full_only("T7", "κy by calibrateFullKappas"));
    } else {
        search(&mut cam, &mut stream, Param::KappaY, 8e-7, 1e-7, 16);
        let e = cam.kappa[1] - 6e-7;
        rows.push(Row::new(
            "T7",
            tier,
            "κy by calibrateFullKappas (truth 6e-7)",
            format!("{:.2e}", cam.kappa[1]),
            "within ±1e-7",
            e.abs() <= 1e-7 + 1e-12,
        ));
    }
    rows
}

// ---------------------------------------------------------------------------------------- T8

pub fn t8(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let frames = setup.pick("spiral 48", "spiral 200");
    let scene = setup.scene(&[("clampS", 0.04, 0.03, 0.4), ("padlock", -0.05, -0.04, 0.0)], 31);
    let shake = ScanOptions {
        perturbation: Some(FramePerturbation { xy: 0.002, yaw: 0.3f64.to_radians() }),
        ..ScanOptions::default()
    };
    let mut perturbed = setup.scan(&scene, frames, &shake);
    let steady = setup.scan(&scene, frames, &ScanOptions::default());
    let grid = setup.grid();
    let settings = setup.render();
    let poses = |s: &Stream| s.frames.iter().map(|f| f.pose).collect::<Vec<_>>();
    let before = gauge_fixed_rms(&poses(&perturbed.stream), &perturbed.true_poses, &grid.anchor);
    let photo = |s: &Stream, h: f64| render(s, &grid, FocalSurface::Height(h), &settings, &NoProgress).map(|r| r.0);
    let Ok(shaken_top) = photo(&perturbed.stream, 0.019) else { return vec![] };
    let refined = refine_poses(
        &mut perturbed.stream,
        &grid,
        0.0,
        &settings,
        DepthSettings::default(),
        RefineSettings::default(),
        &NoProgress,
    );
    if refined.is_err() {
        return vec![Row::new("T8", tier, "pose refinement", "failed".into(), "runs", false)];
    }
    let after = gauge_fixed_rms(&poses(&perturbed.stream), &perturbed.true_poses, &grid.anchor);
    let reduced = 1.0 - after / before;
    let (Ok(fixed0), Ok(steady0), Ok(fixed_top)) =
        (photo(&perturbed.stream, 0.0), photo(&steady.stream, 0.0), photo(&perturbed.stream, 0.019))
    else {
        return vec![];
    };
    let dense: Vec<usize> = (0..grid.cells())
        .filter(|&k| perturbed.truth.label[k] == 0 && fixed0.sums[k][0] > 50 && steady0.sums[k][0] > 50)
        .collect();
    let m_ratio = chroma_m(&fixed0, &dense) / chroma_m(&steady0, &dense);
    // The same frames at the poses they were rendered at: the sharpest photograph there is.
    let mut exact = steady.stream.clone();
    for (f, t) in exact.frames.iter_mut().zip(&steady.true_poses) {
        f.pose = *t;
    }
    let exact_ratio = photo(&exact, 0.0).map_or(f64::NAN, |m| chroma_m(&fixed0, &dense) / chroma_m(&m, &dense));
    let clamp_top: Vec<usize> = (0..grid.cells())
        .filter(|&k| perturbed.truth.label[k] == 1 && shaken_top.sums[k][0] > 20 && fixed_top.sums[k][0] > 20)
        .collect();
    let (top_before, top_after) = (chroma_m(&shaken_top, &clamp_top), chroma_m(&fixed_top, &clamp_top));
    let target = setup.pick(0.4, 0.5);
    vec![
        Row::new(
            "T8",
            tier,
            &format!("gauge-fixed RMS error {} → {}, {frames}", mm(before), mm(after)),
            format!("reduced {}", pct(reduced)),
            &format!("≥ {}", pct(target)),
            reduced >= target,
        ),
        // "Within 20 %" of the unperturbed stream, read as no more than 20 % blurrier: the
        // recorded poses of the synthetic scans are themselves off by about 2 mm (§17.5's
        // encoder noise, interpolated at the scan's speed), so a refined stream can be sharper.
        Row::new("T8", tier, "M(0) refined / unperturbed", format!("{m_ratio:.2}"), "≤ 1.2", m_ratio <= 1.2),
        Row {
            status: Status::Reported,
            ..Row::new("T8", tier, "M(0) refined / rendered-at poses", format!("{exact_ratio:.2}"), "—", true)
        },
        Row::new(
            "T8",
            tier,
            "M(0.019) over the clampS top",
            format!("{top_before:.1} → {top_after:.1}"),
            "lower",
            top_after < top_before && !clamp_top.is_empty(),
        ),
    ]
}

// ---------------------------------------------------------------------------------------- T9

pub fn t9(setup: &Setup) -> Vec<Row> {
    let tier = setup.tier;
    let grid = setup.grid();
    let (scene, frames, top) = if setup.ci() {
        (setup.preset("duckie", 41), "spiral 64", 0.05)
    } else {
        (setup.scene(&[("duckie", 0.0, 0.0, 0.0), ("duploTall", 0.06, -0.05, 0.3)], 41), "spiral 600", 0.125)
    };
    let scan = setup.scan(&scene, frames, &ScanOptions::default());
    let hs = planes(0.0, top, 0.005).unwrap_or_default();
    let depth = DepthSettings::default();
    let settings = LabelSettings::default();
    let (Ok(ml), Ok(labelled)) = (
        sweep(&scan.stream, &grid, &hs, &setup.render(), depth, false, &NoProgress),
        label_rays(&scan.stream, &grid, &hs, &setup.render(), depth, settings, &NoProgress),
    ) else {
        return vec![Row::new("T9", tier, "ray labelling", "failed".into(), "runs", false)];
    };
    let first = labelled.first();
    let band = near_edge(&scan.truth, 5);
    let (mlh, lh) = (ml.ml.height.unwrap_or_default(), first.map.height.clone().unwrap_or_default());
    let cells: Vec<usize> = (0..grid.cells()).filter(|&k| band[k] && !mlh[k].is_nan() && !lh[k].is_nan()).collect();
    let err = |h: &[f32]| {
        mean(&cells.iter().map(|&k| (f64::from(h[k]) - f64::from(scan.truth.height[k])).abs()).collect::<Vec<_>>())
    };
    let (e_ml, e_label) = (err(&mlh), err(&lh));
    let stopped = first.changed.last().is_some_and(|&c| c < settings.stop_fraction);
    let mut rows = vec![];
    if setup.ci() {
        rows.push(Row::new(
            "T9",
            tier,
            &format!("edge-band |Δh|, {} cells: labelling vs ML", cells.len()),
            format!("{} vs {}", mm(e_label), mm(e_ml)),
            "≤ ML",
            e_label <= e_ml && !cells.is_empty(),
        ));
    } else {
        let reduced = 1.0 - e_label / e_ml;
        rows.push(Row::new(
            "T9",
            tier,
            &format!("edge-band |Δh| {} → {}", mm(e_ml), mm(e_label)),
            format!("reduced {}", pct(reduced)),
            "≥ 30 %",
            reduced >= 0.3,
        ));
    }
    rows.push(Row::new(
        "T9",
        tier,
        "labelling stops (changed < 0.5 %)",
        format!("after {} of {} iterations", first.iterations, settings.iterations),
        "within T",
        stopped,
    ));
    if setup.ci() {
        rows.push(Row::full_only("T9", "unobserved mask IoU, line scan past duploTall"));
    } else {
        // A line scan along y = 0 past `duploTall` at (0, 0.12): the cells it hides.
        let scene = setup.scene(&[("duploTall", 0.0, 0.12, 0.0)], 42);
        let line = setup.scan(&scene, "line 143", &ScanOptions::default());
        // The whole image as the aperture, as §17.6's visibility counts every pixel.
        let whole = RenderSettings { aperture: [setup.camera().height, setup.camera().width], ..setup.render() };
        let iou = label_rays(&line.stream, &grid, &hs, &whole, depth, settings, &NoProgress).map_or(0.0, |l| {
            let u = &l.first().unobserved;
            let hidden: Vec<bool> = (0..grid.cells())
                .map(|k| line.truth.label[k] == 0 && line.truth.visibility.get(k).is_some_and(|&v| v == 0))
                .collect();
            let both = (0..grid.cells()).filter(|&k| u[k] && hidden[k]).count();
            let either = (0..grid.cells()).filter(|&k| u[k] || hidden[k]).count();
            both as f64 / either.max(1) as f64
        });
        rows.push(Row::new(
            "T9",
            tier,
            "unobserved mask IoU, line scan past duploTall",
            format!("{iou:.2}"),
            "≥ 0.7",
            iou >= 0.7,
        ));
    }
    rows
}
