//! Rendering a synthetic photograph (vision.md §7): frame selection, the angular aperture,
//! baffle and mask, the per-frame pixel → cell map K, and the splat kernel with exact integer
//! accumulators, parallel over frame chunks and bit-identical for any thread count or order.

use crate::camera::{CameraModel, FocalSurface, Iso3, RayGeometry};
use crate::error::{Result, VisionError};
use crate::grid::{GridSpec, Sums, SumsMap};
use crate::stream::{Frame, Mask, Stream};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;

/// A cell's squares overflow u32 after this many rays of value 255: a worker's working cell
/// is spilled into its exact u64 totals when its count reaches it (§6.2).
pub const MAX_WORKING_RAYS: u32 = 66_051;

/// How a render reports progress, in frames (× planes for sweeps).
pub trait Progress: Sync {
    fn start(&self, _label: &str, _total: u64) {}
    fn advance(&self, _n: u64) {}
    fn finish(&self) {}
}

/// Progress that goes nowhere.
pub struct NoProgress;
impl Progress for NoProgress {}

/// The render options of §7 (defaults of §18.4).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Angular aperture (rows, columns) in pixels.
    pub aperture: [u32; 2],
    /// Central baffle (rows, columns); 0 × 0 is off.
    pub baffle: [u32; 2],
    pub stride: usize,
    /// At most this many frames are used.
    pub cap: usize,
    /// Frames tilted more than this (radians) are skipped.
    pub max_tilt: f64,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings { aperture: [351, 351], baffle: [0, 0], stride: 1, cap: 1000, max_tilt: 10f64.to_radians() }
    }
}

/// What a render did (§7.4).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderReport {
    pub frames_selected: usize,
    pub frames_used: usize,
    pub skipped_tilt: usize,
    pub skipped_not_in_front: usize,
    /// Used frames none of whose rays landed on the map.
    pub frames_missing_map: usize,
    pub rays_cast: u64,
    pub rays_in_map: u64,
    /// The bytes of the accumulators the render allocated: the workers' u32 cells and spills
    /// and the u64 totals (T10e).
    pub accumulator_bytes: u64,
    /// Things a word prints (an aperture clipped to the image, no ray on the map).
    pub warnings: Vec<String>,
}

impl RenderReport {
    fn add(&mut self, o: &RenderReport) {
        self.frames_used += o.frames_used;
        self.skipped_tilt += o.skipped_tilt;
        self.skipped_not_in_front += o.skipped_not_in_front;
        self.frames_missing_map += o.frames_missing_map;
        self.rays_cast += o.rays_cast;
        self.rays_in_map += o.rays_in_map;
    }
}

/// The frames a render takes: 0, s, 2s, … with s = max(stride, ⌈N / cap⌉).
pub fn select_frames(n: usize, stride: usize, cap: usize) -> Vec<usize> {
    if n == 0 {
        return vec![];
    }
    let s = stride.max(1).max(n.div_ceil(cap.max(1)));
    (0..n).step_by(s).collect()
}

/// The pixel window of a camera's aperture: inclusive columns and rows, and the baffle's (empty
/// when off).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Aperture {
    pub cols: (u32, u32),
    pub rows: (u32, u32),
    pub baffle_cols: Option<(u32, u32)>,
    pub baffle_rows: Option<(u32, u32)>,
    pub clipped: bool,
}

/// A window of `size` pixels centred on round(c), clipped to 0..limit: (first, last, clipped).
fn window(c: f64, size: u32, limit: u32) -> Option<(u32, u32, bool)> {
    if size == 0 || limit == 0 {
        return None;
    }
    let lo = c.round() as i64 - i64::from(size / 2);
    let hi = lo + i64::from(size) - 1;
    let (clo, chi) = (lo.max(0), hi.min(i64::from(limit) - 1));
    (clo <= chi).then_some((clo as u32, chi as u32, clo != lo || chi != hi))
}

impl Aperture {
    pub fn new(camera: &CameraModel, settings: &RenderSettings) -> Option<Aperture> {
        let [ar, ac] = settings.aperture;
        let (c0, c1, cc) = window(camera.principal[0], ac, camera.width)?;
        let (r0, r1, rc) = window(camera.principal[1], ar, camera.height)?;
        let [br, bc] = settings.baffle;
        let baffle = |c: f64, size: u32, limit: u32| window(c, size, limit).map(|(a, b, _)| (a, b));
        Some(Aperture {
            cols: (c0, c1),
            rows: (r0, r1),
            baffle_cols: baffle(camera.principal[0], bc, camera.width),
            baffle_rows: baffle(camera.principal[1], br, camera.height),
            clipped: cc || rc,
        })
    }

    /// The usable half-open column runs of row v: the aperture's columns, less the baffle on
    /// its rows, less the mask's unusable pixels.
    pub fn runs(&self, v: u32, mask: Option<&Mask>) -> Vec<(u32, u32)> {
        if v < self.rows.0 || v > self.rows.1 {
            return vec![];
        }
        let (lo, hi) = (self.cols.0, self.cols.1 + 1);
        let mut runs = match mask {
            Some(m) => m.runs_within(v, lo, hi),
            None => vec![(lo, hi)],
        };
        if let (Some((b0, b1)), Some((r0, r1))) = (self.baffle_cols, self.baffle_rows) {
            if v >= r0 && v <= r1 {
                runs = runs
                    .into_iter()
                    .flat_map(|(a, b)| {
                        [(a, b.min(b0)), (a.max(b1 + 1), b)].into_iter().filter(|(x, y)| x < y).collect::<Vec<_>>()
                    })
                    .collect();
            }
        }
        runs
    }

    /// (â, b̂) of the four corner pixels.
    fn corners(&self, ahat: &[f64], bhat: &[f64]) -> [(f64, f64); 4] {
        let (u0, u1, v0, v1) = (self.cols.0 as usize, self.cols.1 as usize, self.rows.0 as usize, self.rows.1 as usize);
        [(ahat[u0], bhat[v0]), (ahat[u1], bhat[v0]), (ahat[u0], bhat[v1]), (ahat[u1], bhat[v1])]
    }
}

/// The pixel → shifted-cell-unit map of one frame on one surface (§7.3): (X_num, Y_num, den) =
/// K·(â, b̂, 1), X = X_num / den = x / cell + x_c + 0.5 and likewise Y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellMap {
    pub k: Matrix3<f64>,
}

impl CellMap {
    /// K for a frame whose camera geometry in the map frame is `g`.
    pub fn new(g: &RayGeometry, grid: &GridSpec, surface: FocalSurface) -> CellMap {
        let (xc, yc) = grid.centre_cell();
        let o = g.origin;
        let (ax, ay, az) = (g.a.row(0).transpose(), g.a.row(1).transpose(), g.a.row(2).transpose());
        let e3 = Vector3::new(0.0, 0.0, 1.0);
        let (kx, ky, kd) = match surface {
            FocalSurface::Height(h) => (
                (az * o.x + ax * (h - o.z)) / grid.cell + az * (xc + 0.5),
                (az * o.y + ay * (h - o.z)) / grid.cell + az * (yc + 0.5),
                az,
            ),
            FocalSurface::CameraDepth(z) => (
                ax * (z / grid.cell) + e3 * (o.x / grid.cell + xc + 0.5),
                ay * (z / grid.cell) + e3 * (o.y / grid.cell + yc + 0.5),
                e3,
            ),
        };
        CellMap { k: Matrix3::from_rows(&[kx.transpose(), ky.transpose(), kd.transpose()]) }
    }

    /// The row terms for b̂: (X_num, Y_num, den) of â = 0. Every kernel evaluates a pixel as
    /// k_0·â + row (one multiply and one add per term), so all give the same bits.
    #[inline]
    pub fn row(&self, bh: f64) -> [f64; 3] {
        let k = &self.k;
        [k[(0, 1)] * bh + k[(0, 2)], k[(1, 1)] * bh + k[(1, 2)], k[(2, 1)] * bh + k[(2, 2)]]
    }

    /// The (X, Y) of a pixel in shifted cell units.
    #[inline]
    pub fn at(&self, ah: f64, row: &[f64; 3]) -> (f64, f64) {
        let k = &self.k;
        let r = 1.0 / (k[(2, 0)] * ah + row[2]);
        ((k[(0, 0)] * ah + row[0]) * r, (k[(1, 0)] * ah + row[1]) * r)
    }
}

/// A camera's pixel tables for a render: the undistortion tables, the aperture, and the usable
/// column runs of each aperture row (aperture, baffle and mask), from row `aperture.rows.0`.
pub struct CameraPlan {
    ahat: Vec<f64>,
    bhat: Vec<f64>,
    aperture: Aperture,
    runs: Vec<Vec<(u32, u32)>>,
}

/// What every render of a stream on a grid shares, whatever the surface: the per-camera tables
/// and the frame selection. Built once per render or per sweep, labelling or refinement pass.
pub struct RayPlan {
    pub grid: GridSpec,
    pub settings: RenderSettings,
    cameras: BTreeMap<String, Arc<CameraPlan>>,
    /// The selected frames (§7.1).
    pub selected: Vec<usize>,
    /// Aperture warnings, once per plan.
    pub warnings: Vec<String>,
}

impl RayPlan {
    pub fn new(stream: &Stream, grid: &GridSpec, settings: &RenderSettings) -> Result<RayPlan> {
        if stream.is_empty() {
            return Err(VisionError::EmptyStream);
        }
        let mut warnings = vec![];
        let mut cameras = BTreeMap::new();
        for (id, cam) in &stream.cameras {
            let Some(aperture) = Aperture::new(cam, settings) else { continue };
            if aperture.clipped {
                warnings.push(format!(
                    "the aperture of {} × {} is clipped to camera `{id}` ({} × {})",
                    settings.aperture[0], settings.aperture[1], cam.width, cam.height
                ));
            }
            let runs = (aperture.rows.0..=aperture.rows.1).map(|v| aperture.runs(v, stream.masks.get(id))).collect();
            let (ahat, bhat) = cam.tables();
            cameras.insert(id.clone(), Arc::new(CameraPlan { ahat, bhat, aperture, runs }));
        }
        let selected = select_frames(stream.len(), settings.stride, settings.cap);
        Ok(RayPlan { grid: grid.clone(), settings: settings.clone(), cameras, selected, warnings })
    }

    /// Frame `index` of the stream at camera pose `pose` (base frame) ready to splat onto
    /// `surface`, or `None` (counted in `report`) when the tilt or the surface rules it out.
    pub fn prepare<'a>(
        &self,
        stream: &'a Stream,
        index: usize,
        pose: &Iso3,
        surface: FocalSurface,
        report: &mut RenderReport,
    ) -> Result<Option<PreparedFrame<'a>>> {
        let frame = &stream.frames[index];
        let (Some(cam), Some(plan)) = (stream.cameras.get(&frame.camera), self.cameras.get(&frame.camera)) else {
            return Err(VisionError::UnknownCamera { index, camera: frame.camera.clone() });
        };
        let ap = &plan.aperture;
        let win = frame.window(cam);
        let inside = ap.cols.0 >= win.u0
            && ap.cols.1 < win.u0 + win.width
            && ap.rows.0 >= win.v0
            && ap.rows.1 < win.v0 + win.height;
        if !inside && !report.warnings.iter().any(|w| w.starts_with("the aperture is larger than the cropped")) {
            report.warnings.push("the aperture is larger than the cropped frames: it is clipped to them".into());
        }
        let t_mc = self.grid.anchor.inverse() * pose;
        let g = RayGeometry::new(cam, &t_mc);
        if g.tilt() > self.settings.max_tilt + 1e-12 {
            report.skipped_tilt += 1;
            return Ok(None);
        }
        if let FocalSurface::Height(h) = surface {
            let in_front =
                g.origin.z > h && ap.corners(&plan.ahat, &plan.bhat).iter().all(|&(a, b)| g.direction(a, b).z < 0.0);
            if !in_front {
                report.skipped_not_in_front += 1;
                return Ok(None);
            }
        }
        Ok(Some(PreparedFrame {
            index,
            frame,
            map: CellMap::new(&g, &self.grid, surface),
            plan: plan.clone(),
            window: win,
            height: g.origin.z,
        }))
    }

    /// The selected frames at their stream poses, prepared for `surface`.
    pub fn prepare_selected<'a>(
        &self,
        stream: &'a Stream,
        surface: FocalSurface,
        report: &mut RenderReport,
    ) -> Result<Vec<PreparedFrame<'a>>> {
        let mut prepared = Vec::with_capacity(self.selected.len());
        for &index in &self.selected {
            if let Some(p) = self.prepare(stream, index, &stream.frames[index].pose, surface, report)? {
                prepared.push(p);
            }
        }
        Ok(prepared)
    }

    /// The number of usable rays each frame of camera `camera` casts (its ray ordinals are
    /// 0 … this − 1), before cropping.
    pub fn rays_per_frame(&self, camera: &str) -> u64 {
        self.cameras.get(camera).map_or(0, |p| p.runs.iter().flatten().map(|&(a, b)| u64::from(b - a)).sum())
    }
}

/// A frame ready to splat: its cell map and where its rays come from.
pub struct PreparedFrame<'a> {
    /// The frame's index in the stream.
    pub index: usize,
    frame: &'a Frame,
    map: CellMap,
    plan: Arc<CameraPlan>,
    window: crate::stream::PixelRect,
    /// The camera's height above the table (M frame), for `CameraDepth`'s height layer.
    height: f64,
}

/// One ray that lands on the map: its ordinal among the frame's cast rays (the same on every
/// surface), its pixel, its cell and its YCbCr bytes.
#[derive(Clone, Copy)]
pub struct Ray<'p> {
    pub ordinal: u32,
    pub u: u32,
    pub v: u32,
    pub cell: usize,
    pub ycc: &'p [u8],
}

impl PreparedFrame<'_> {
    /// Calls `visit` for every ray that lands on an nx × ny map; returns (cast, landed).
    #[inline]
    pub fn for_each_ray(&self, nx: usize, ny: usize, mut visit: impl FnMut(Ray)) -> (u64, u64) {
        let (nxf, nyf) = (nx as f64, ny as f64);
        let plan = &*self.plan;
        let mut cast = 0u64;
        let mut landed = 0u64;
        let mut ordinal = 0u32;
        let w = &self.window;
        let (k00, k10, k20) = (self.map.k[(0, 0)], self.map.k[(1, 0)], self.map.k[(2, 0)]);
        for v in plan.aperture.rows.0..=plan.aperture.rows.1 {
            let runs = &plan.runs[(v - plan.aperture.rows.0) as usize];
            if v < w.v0 || v >= w.v0 + w.height {
                continue;
            }
            let row = self.map.row(plan.bhat[v as usize]);
            let row_start = (v - w.v0) as usize * w.width as usize * 3;
            let line = &self.frame.ycc[row_start..row_start + w.width as usize * 3];
            for &(a, b) in runs {
                let (a, b) = (a.max(w.u0), b.min(w.u0 + w.width));
                if a >= b {
                    continue;
                }
                cast += u64::from(b - a);
                // The same arithmetic as `CellMap::at`, with the matrix entries in registers and
                // the pixels walked without index checks.
                let ahat = &plan.ahat[a as usize..b as usize];
                let pixels = line[(a - w.u0) as usize * 3..(b - w.u0) as usize * 3].chunks_exact(3);
                for ((&ah, px), u) in ahat.iter().zip(pixels).zip(a..b) {
                    let this = ordinal;
                    ordinal += 1;
                    let r = 1.0 / (k20 * ah + row[2]);
                    let (x, y) = ((k00 * ah + row[0]) * r, (k10 * ah + row[1]) * r);
                    let (i, j) = (x.floor(), y.floor());
                    if !(i >= 0.0 && j >= 0.0 && i < nxf && j < nyf) {
                        continue;
                    }
                    landed += 1;
                    visit(Ray { ordinal: this, u, v, cell: i as usize + nx * j as usize, ycc: px });
                }
            }
        }
        (cast, landed)
    }
}

impl PreparedFrame<'_> {
    /// Calls `visit` for every usable ray whose pixel has u and v divisible by `step`, with its
    /// hit in cell units (cell (i, j) spans [i, i + 1) × [j, j + 1)) and its YCbCr bytes (pose
    /// refinement's subsampled rays, which interpolate between cells). Kept apart from
    /// `for_each_ray`, whose contiguous inner loop is the render kernel's hot path.
    pub fn for_each_sampled_ray(&self, step: u32, mut visit: impl FnMut(f64, f64, &[u8])) {
        let step = step.max(1);
        let plan = &*self.plan;
        let w = &self.window;
        for v in plan.aperture.rows.0..=plan.aperture.rows.1 {
            if v % step != 0 || v < w.v0 || v >= w.v0 + w.height {
                continue;
            }
            let row = self.map.row(plan.bhat[v as usize]);
            let row_start = (v - w.v0) as usize * w.width as usize * 3;
            for &(a, b) in &plan.runs[(v - plan.aperture.rows.0) as usize] {
                let (a, b) = (a.max(w.u0), b.min(w.u0 + w.width));
                for u in (a.next_multiple_of(step)..b).step_by(step as usize) {
                    let (x, y) = self.map.at(plan.ahat[u as usize], &row);
                    let k = row_start + (u - w.u0) as usize * 3;
                    visit(x, y, &self.frame.ycc[k..k + 3]);
                }
            }
        }
    }
}

/// A worker's private accumulators: compact u32 cells and the exact sums of cells it spilled.
struct Worker {
    cells: Vec<[u32; 8]>,
    spilled: Vec<(usize, Sums)>,
    report: RenderReport,
}

impl Worker {
    fn new(n: usize) -> Worker {
        Worker { cells: vec![[0; 8]; n], spilled: vec![], report: RenderReport::default() }
    }

    fn splat<F: Fn(&PreparedFrame, &Ray) -> bool>(&mut self, p: &PreparedFrame, nx: usize, ny: usize, keep: &F) {
        let cells = &mut self.cells;
        let spilled = &mut self.spilled;
        let (cast, landed) = p.for_each_ray(nx, ny, |ray| {
            if !keep(p, &ray) {
                return;
            }
            let Some(c) = cells.get_mut(ray.cell) else { return };
            let px = ray.ycc;
            let (yy, cb, cr) = (u32::from(px[0]), u32::from(px[1]), u32::from(px[2]));
            c[0] += 1;
            c[1] += yy;
            c[2] += cb;
            c[3] += cr;
            c[4] += yy * yy;
            c[5] += cb * cb;
            c[6] += cr * cr;
            if c[0] == MAX_WORKING_RAYS {
                let mut s = [0u64; 8];
                for (t, w) in s.iter_mut().zip(c.iter()) {
                    *t = u64::from(*w);
                }
                spilled.push((ray.cell, s));
                *c = [0; 8];
            }
        });
        self.report.rays_cast += cast;
        self.report.rays_in_map += landed;
        self.report.frames_used += 1;
        if landed == 0 {
            self.report.frames_missing_map += 1;
        }
    }
}

/// Clears `map` and renders the stream's selected frames onto `surface`.
pub fn render(
    stream: &Stream,
    grid: &GridSpec,
    surface: FocalSurface,
    settings: &RenderSettings,
    progress: &dyn Progress,
) -> Result<(SumsMap, RenderReport)> {
    let mut map = SumsMap::new(grid.clone());
    let report = render_into(&mut map, stream, surface, settings, progress)?;
    Ok((map, report))
}

/// Adds a render of the stream onto `map` (Ein's "NoRecalcAll").
pub fn render_into(
    map: &mut SumsMap,
    stream: &Stream,
    surface: FocalSurface,
    settings: &RenderSettings,
    progress: &dyn Progress,
) -> Result<RenderReport> {
    let plan = RayPlan::new(stream, &map.grid, settings)?;
    render_with(map, &plan, stream, surface, progress, &|_, _| true)
}

/// Renders `surface` from a plan, counting only the rays `keep` accepts (the reflection and
/// labelling passes filter rays; a plain render keeps them all).
pub fn render_with<F: Fn(&PreparedFrame, &Ray) -> bool + Sync>(
    map: &mut SumsMap,
    plan: &RayPlan,
    stream: &Stream,
    surface: FocalSurface,
    progress: &dyn Progress,
    keep: &F,
) -> Result<RenderReport> {
    check_surface(surface)?;
    let grid = plan.grid.clone();
    if map.grid.nx != grid.nx || map.grid.ny != grid.ny {
        return Err(VisionError::InvalidArgument("a map of another grid size".into()));
    }
    let mut report = RenderReport {
        frames_selected: plan.selected.len(),
        warnings: plan.warnings.clone(),
        ..RenderReport::default()
    };
    let prepared = plan.prepare_selected(stream, surface, &mut report)?;
    // In frames: the skipped ones count as done at once.
    progress.start("render", plan.selected.len() as u64);
    progress.advance((plan.selected.len() - prepared.len()) as u64);
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let workers = rayon::current_num_threads().max(1).min(prepared.len().max(1));
    let chunk = prepared.len().div_ceil(workers).max(1);
    let results: Vec<Worker> = prepared
        .par_chunks(chunk)
        .map(|frames| {
            let mut w = Worker::new(grid.cells());
            for p in frames {
                w.splat(p, nx, ny, keep);
                progress.advance(1);
            }
            w
        })
        .collect();
    progress.finish();
    let working: usize = results
        .iter()
        .map(|w| {
            w.cells.capacity() * std::mem::size_of::<[u32; 8]>()
                + w.spilled.capacity() * std::mem::size_of::<(usize, Sums)>()
        })
        .sum();
    report.accumulator_bytes = (working + map.sums.capacity() * std::mem::size_of::<Sums>()) as u64;
    for w in &results {
        for (t, c) in map.sums.iter_mut().zip(&w.cells) {
            for k in 0..7 {
                t[k] += u64::from(c[k]);
            }
        }
        for (k, s) in &w.spilled {
            for (t, v) in map.sums[*k].iter_mut().zip(s) {
                *t += v;
            }
        }
        report.add(&w.report);
    }
    let layer = match surface {
        FocalSurface::Height(h) => Some(h),
        FocalSurface::CameraDepth(z) if !prepared.is_empty() => {
            Some(prepared.iter().map(|p| p.height).sum::<f64>() / prepared.len() as f64 - z)
        }
        FocalSurface::CameraDepth(_) => None,
    };
    if let Some(h) = layer {
        map.height = Some(vec![h as f32; grid.cells()]);
    }
    if report.rays_in_map == 0 {
        let c = grid.anchor.translation.vector;
        report.warnings.push(format!(
            "no ray of {} frames hit the map (grid centred at ({:.3}, {:.3}, {:.3}))",
            report.frames_selected, c.x, c.y, c.z
        ));
    }
    Ok(report)
}

/// A surface a render can use: a finite height or a positive camera depth.
fn check_surface(surface: FocalSurface) -> Result<()> {
    match surface {
        FocalSurface::Height(h) if !h.is_finite() => {
            Err(VisionError::InvalidArgument(format!("the plane height must be finite, not {h}")))
        }
        FocalSurface::CameraDepth(z) if !(z.is_finite() && z > 0.0) => {
            Err(VisionError::InvalidArgument(format!("the camera depth must be positive, not {z}")))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn stride_and_cap() {
        let s = select_frames(100, 1, 30);
        assert_eq!(s.len(), 25);
        assert_eq!((s[0], s[1], s[24]), (0, 4, 96));
        assert_eq!(select_frames(10, 3, 1000), [0, 3, 6, 9]);
        assert!(select_frames(0, 1, 10).is_empty());
    }

    #[test]
    fn apertures_of_section_7_2() {
        let cam = CameraModel::baxter_wrist();
        let ap = |r, c| Aperture::new(&cam, &RenderSettings { aperture: [r, c], ..RenderSettings::default() });
        let a = ap(351, 351).unwrap();
        assert_eq!((a.cols, a.rows, a.clipped), ((145, 495), (25, 375), false));
        assert_eq!(ap(400, 640).unwrap().cols, (0, 639));
        assert_eq!(ap(400, 4).unwrap().cols, (318, 321));
        let wide = ap(400, 1000).unwrap();
        assert_eq!((wide.cols, wide.clipped), ((0, 639), true));
    }
}
