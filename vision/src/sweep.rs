//! Focus sweeps and depth (vision.md §8): the plane lists, and the registers that fold each
//! plane's render, in ascending order, into the maximum-likelihood and the marginal depth maps.

use crate::camera::FocalSurface;
use crate::error::{finite, Result, VisionError};
use crate::grid::{CellStats, GridSpec, StatsMap, Sums, SumsMap};
use crate::render::{render_with, NoProgress, Progress, RayPlan, RenderReport, RenderSettings};
use crate::stream::Stream;

/// At most this many planes in one sweep.
pub const MAX_PLANES: usize = 1024;

/// h_k = h_low + k·Δ for k = 0 … K − 1, K = ⌊(h_high − h_low)/Δ + 1e-9⌋ + 1; each h_k from k.
pub fn planes(h_low: f64, h_high: f64, dh: f64) -> Result<Vec<f64>> {
    for (what, v) in [("the lowest height", h_low), ("the highest height", h_high), ("the step", dh)] {
        finite(what, v)?;
    }
    if dh <= 0.0 || h_high < h_low {
        return Err(VisionError::InvalidArgument(format!(
            "a sweep needs a positive step and h_high ≥ h_low, not {h_low} … {h_high} by {dh}"
        )));
    }
    let k = ((h_high - h_low) / dh + 1e-9).floor() + 1.0;
    if k > MAX_PLANES as f64 {
        return Err(VisionError::InvalidArgument(format!("the sweep has {k} planes, more than {MAX_PLANES}")));
    }
    Ok((0..k as usize).map(|k| h_low + k as f64 * dh).collect())
}

/// Ein's camera-depth list: z_k = z_top − k·Δz, K = round(Δ_total/Δz) + 1.
pub fn camera_depths(z_top: f64, total: f64, dz: f64) -> Result<Vec<f64>> {
    for (what, v) in [("the top depth", z_top), ("the depth range", total), ("the step", dz)] {
        finite(what, v)?;
    }
    if dz <= 0.0 || total < 0.0 {
        return Err(VisionError::InvalidArgument(format!(
            "a depth sweep needs a positive step and a non-negative range, not {total} by {dz}"
        )));
    }
    let k = (total / dz).round() + 1.0;
    if k > MAX_PLANES as f64 {
        return Err(VisionError::InvalidArgument(format!("the sweep has {k} planes, more than {MAX_PLANES}")));
    }
    Ok((0..k as usize).map(|k| z_top - k as f64 * dz).collect())
}

/// What the ML plane minimises per cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DepthRule {
    /// Σ over the patch and channels of var.
    #[default]
    VarianceSum,
    /// Σ over the patch and channels of ln var (the best per-ray Gaussian likelihood).
    LogVariance,
}

/// How the marginal weighs the planes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MarginalWeight {
    /// w_k = Π_c var_k,c^(−γ/2): the likelihood of γ average rays.
    Probability { gamma: f64 },
    /// Ein's w_k ∝ max(E_k, 1)^(−1/2).
    Ein,
}

impl Default for MarginalWeight {
    fn default() -> Self {
        MarginalWeight::Probability { gamma: 1.0 }
    }
}

/// The options of a depth computation (defaults of §18.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthSettings {
    pub rule: DepthRule,
    pub patch_half_width: u32,
    pub weight: MarginalWeight,
    /// n_min: sparser cells take no part.
    pub min_count: u64,
    pub sigma2_min: f64,
}

impl Default for DepthSettings {
    fn default() -> Self {
        DepthSettings {
            rule: DepthRule::default(),
            patch_half_width: 0,
            weight: MarginalWeight::default(),
            min_count: 20,
            sigma2_min: 10.0,
        }
    }
}

/// The ML cost of every cell of one plane's statistics (§8.2): the sum over the patch and the
/// channels of var (or ln var); ∞ where the cell or any in-map patch cell has n < n_min.
pub fn plane_costs(grid: &GridSpec, s: &DepthSettings, stats: &[CellStats]) -> Vec<f64> {
    let (nx, ny) = (i64::from(grid.nx), i64::from(grid.ny));
    let r = i64::from(s.patch_half_width);
    let mut costs = vec![f64::INFINITY; stats.len()];
    for j in 0..ny {
        for i in 0..nx {
            let k = (i + nx * j) as usize;
            if stats[k].n < s.min_count {
                continue;
            }
            let mut cost = 0.0;
            let mut dense = true;
            'patch: for dj in -r..=r {
                for di in -r..=r {
                    let (pi, pj) = (i + di, j + dj);
                    if pi < 0 || pj < 0 || pi >= nx || pj >= ny {
                        continue;
                    }
                    let p = &stats[(pi + nx * pj) as usize];
                    if p.n < s.min_count {
                        dense = false;
                        break 'patch;
                    }
                    cost += match s.rule {
                        DepthRule::VarianceSum => p.var.iter().sum::<f64>(),
                        DepthRule::LogVariance => p.var.iter().map(|v| v.ln()).sum::<f64>(),
                    };
                }
            }
            if dense {
                costs[k] = cost;
            }
        }
    }
    costs
}

/// The running registers of a sweep, one entry per cell.
#[derive(Clone, Debug)]
pub struct DepthRegisters {
    grid: GridSpec,
    settings: DepthSettings,
    // ML: the best cost so far, its plane's sums and height.
    best_cost: Vec<f64>,
    best_sums: Vec<Sums>,
    best_height: Vec<f64>,
    // Marginal, with weights kept relative to the largest log weight seen (`shift`).
    shift: Vec<f64>,
    w: Vec<f64>,
    wh: Vec<f64>,
    wmean: Vec<[f64; 3]>,
    wsecond: Vec<[f64; 3]>,
    n_sum: Vec<u64>,
    eligible: Vec<u32>,
    planes: Vec<f64>,
}

impl DepthRegisters {
    pub fn new(grid: &GridSpec, settings: DepthSettings) -> Result<DepthRegisters> {
        if !(settings.sigma2_min > 0.0 && settings.sigma2_min.is_finite()) {
            return Err(VisionError::InvalidArgument(format!("σ²_min must be positive, not {}", settings.sigma2_min)));
        }
        if let MarginalWeight::Probability { gamma } = settings.weight {
            finite("the marginal sharpness", gamma)?;
        }
        let n = grid.cells();
        Ok(DepthRegisters {
            grid: grid.clone(),
            settings,
            best_cost: vec![f64::INFINITY; n],
            best_sums: vec![[0; 8]; n],
            best_height: vec![f64::NAN; n],
            shift: vec![f64::NEG_INFINITY; n],
            w: vec![0.0; n],
            wh: vec![0.0; n],
            wmean: vec![[0.0; 3]; n],
            wsecond: vec![[0.0; 3]; n],
            n_sum: vec![0; n],
            eligible: vec![0; n],
            planes: vec![],
        })
    }

    /// Folds the render of the plane at height `h`; planes must come in ascending order.
    pub fn fold(&mut self, h: f64, map: &SumsMap) -> Result<()> {
        if map.grid.nx != self.grid.nx || map.grid.ny != self.grid.ny {
            return Err(VisionError::InvalidArgument("a plane of another grid size".into()));
        }
        if self.planes.last().is_some_and(|&last| h <= last) {
            return Err(VisionError::InvalidArgument(format!("planes must ascend; {h} came after a higher one")));
        }
        self.planes.push(h);
        let s = self.settings;
        let stats: Vec<CellStats> = map.sums.iter().map(|c| CellStats::from_sums(c, s.sigma2_min)).collect();
        let costs = plane_costs(&self.grid, &s, &stats);
        for (k, (cell, &cost)) in stats.iter().zip(&costs).enumerate() {
            if !cost.is_finite() {
                continue;
            }
            // Ties keep the lower plane: only a strictly smaller cost replaces it.
            if cost < self.best_cost[k] {
                self.best_cost[k] = cost;
                self.best_sums[k] = map.sums[k];
                self.best_height[k] = h;
            }
            let log_w = match s.weight {
                MarginalWeight::Probability { gamma } => -0.5 * gamma * cell.var.iter().map(|v| v.ln()).sum::<f64>(),
                MarginalWeight::Ein => -0.5 * cell.var.iter().sum::<f64>().max(1.0).ln(),
            };
            if log_w > self.shift[k] {
                let scale = (self.shift[k] - log_w).exp();
                self.shift[k] = log_w;
                self.w[k] *= scale;
                self.wh[k] *= scale;
                for c in 0..3 {
                    self.wmean[k][c] *= scale;
                    self.wsecond[k][c] *= scale;
                }
            }
            let w = (log_w - self.shift[k]).exp();
            self.w[k] += w;
            self.wh[k] += w * h;
            for c in 0..3 {
                self.wmean[k][c] += w * cell.mean[c];
                self.wsecond[k][c] += w * (cell.var[c] + cell.mean[c] * cell.mean[c]);
            }
            self.n_sum[k] += cell.n;
            self.eligible[k] += 1;
        }
        Ok(())
    }

    /// The ML cost of each cell's winning plane (∞ where none was eligible).
    pub fn ml_cost(&self) -> &[f64] {
        &self.best_cost
    }

    /// The maximum-likelihood map: each cell the winning plane's exact sums, height its plane
    /// (NaN, and empty, where no plane was eligible).
    pub fn ml(&self) -> SumsMap {
        SumsMap {
            grid: self.grid.clone(),
            sums: self.best_sums.clone(),
            height: Some(self.best_height.iter().map(|&h| h as f32).collect()),
        }
    }

    /// The marginal map (§8.3): probability-weighted height, mean and variance over the
    /// planes each cell was eligible on.
    pub fn marginal(&self) -> StatsMap {
        let mut cells = Vec::with_capacity(self.w.len());
        let mut height = Vec::with_capacity(self.w.len());
        for k in 0..self.w.len() {
            if self.eligible[k] == 0 || self.w[k].is_nan() || self.w[k] <= 0.0 {
                cells.push(CellStats::EMPTY);
                height.push(f32::NAN);
                continue;
            }
            let w = self.w[k];
            let mean = [0, 1, 2].map(|c| self.wmean[k][c] / w);
            let var = [0, 1, 2].map(|c| self.wsecond[k][c] / w - mean[c] * mean[c]);
            cells.push(CellStats { n: self.n_sum[k] / u64::from(self.eligible[k]), mean, var, raw_var: var });
            height.push((self.wh[k] / w) as f32);
        }
        StatsMap { grid: self.grid.clone(), cells, height: Some(height) }
    }

    /// The marginal height of cell k in full precision (tests and `lf.heightAt`).
    pub fn marginal_height(&self, k: usize) -> f64 {
        if self.eligible[k] == 0 {
            f64::NAN
        } else {
            self.wh[k] / self.w[k]
        }
    }

    pub fn planes(&self) -> &[f64] {
        &self.planes
    }
}

/// A finished sweep: its planes, the ML and marginal maps, each plane's report, and the planes
/// themselves when asked to keep them.
#[derive(Clone, Debug)]
pub struct SweepResult {
    pub planes: Vec<f64>,
    pub ml: SumsMap,
    pub marginal: StatsMap,
    pub reports: Vec<RenderReport>,
    pub stack: Option<Vec<SumsMap>>,
    /// The ML cost of each cell's winning plane (∞ where none was eligible).
    pub ml_cost: Vec<f64>,
}

/// Renders each plane of `heights` (ascending) and folds it into the depth registers.
pub fn sweep(
    stream: &Stream,
    grid: &GridSpec,
    heights: &[f64],
    render_settings: &RenderSettings,
    depth: DepthSettings,
    keep_stack: bool,
    progress: &dyn Progress,
) -> Result<SweepResult> {
    if stream.is_empty() {
        return Err(VisionError::EmptyStream);
    }
    let mut registers = DepthRegisters::new(grid, depth)?;
    let mut reports = vec![];
    let mut stack = keep_stack.then(Vec::new);
    // In frame-planes: each plane advances by the frames it selects.
    let plan = RayPlan::new(stream, grid, render_settings)?;
    let frames = plan.selected.len() as u64;
    progress.start("sweep", frames * heights.len() as u64);
    for &h in heights {
        let mut map = SumsMap::new(grid.clone());
        let report = render_with(&mut map, &plan, stream, FocalSurface::Height(h), &NoProgress, &|_, _| true)?;
        registers.fold(h, &map)?;
        reports.push(report);
        if let Some(s) = stack.as_mut() {
            s.push(map);
        }
        progress.advance(frames);
    }
    progress.finish();
    Ok(SweepResult {
        planes: heights.to_vec(),
        ml: registers.ml(),
        marginal: registers.marginal(),
        reports,
        stack,
        ml_cost: registers.ml_cost().to_vec(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A progress sink that records what it was told.
    #[derive(Default)]
    struct Counting(std::sync::Mutex<(u64, u64, bool)>);

    impl Progress for Counting {
        fn start(&self, _label: &str, total: u64) {
            self.0.lock().unwrap().0 = total;
        }
        fn advance(&self, n: u64) {
            self.0.lock().unwrap().1 += n;
        }
        fn finish(&self) {
            self.0.lock().unwrap().2 = true;
        }
    }

    #[test]
    fn a_sweep_reports_progress_in_frame_planes() {
        // §23 test 48: 3 planes of 40 frames.
        let cam = crate::camera::CameraModel::ci_wrist();
        let mut s = Stream::new();
        s.add_camera(cam.clone()).unwrap();
        let rgb = vec![128u8; 320 * 200 * 3];
        for k in 0..40 {
            let ee = crate::scene::ee_pose(0.0, 0.0);
            s.push(crate::stream::Frame::from_ee_pose(&cam, k as f64, ee, &rgb)).unwrap();
        }
        let p = Counting::default();
        let hs = planes(0.0, 0.02, 0.01).unwrap();
        sweep(&s, &GridSpec::default_at(0.0), &hs, &RenderSettings::default(), DepthSettings::default(), false, &p)
            .unwrap();
        assert_eq!(*p.0.lock().unwrap(), (120, 120, true));
    }

    #[test]
    fn plane_lists_of_section_23_test_18() {
        let p = planes(0.0, 0.12, 0.01).unwrap();
        assert_eq!(p.len(), 13);
        for (k, h) in p.iter().enumerate() {
            assert_eq!(h.to_bits(), (0.0 + k as f64 * 0.01).to_bits());
        }
        let z = camera_depths(0.3883, 0.12, 0.01).unwrap();
        assert_eq!(z.len(), 13);
        assert!((z[12] - 0.2683).abs() < 1e-15, "{}", z[12]);
        assert!(planes(0.0, 0.1, 0.0).is_err());
        assert!(planes(0.1, 0.0, 0.01).is_err());
        assert!(planes(0.0, 20.0, 0.01).is_err());
        assert!(planes(f64::NAN, 0.1, 0.01).is_err());
    }

    /// A one-cell grid and a cell whose rays are 128 + d for each (d, count), every channel.
    fn cell_of(rays: &[(i64, u64)]) -> (GridSpec, Sums) {
        let g = GridSpec::new(0.002, 1, 1, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let mut s = [0u64; 8];
        for &(d, count) in rays {
            let v = (128 + d) as u64;
            s[0] += count;
            for c in 0..3 {
                s[1 + c] += count * v;
                s[4 + c] += count * v * v;
            }
        }
        (g, s)
    }

    /// Variance 10: (60·9 + 10·16)/70.
    fn var10() -> (GridSpec, Sums) {
        cell_of(&[(-3, 30), (3, 30), (-4, 5), (4, 5)])
    }

    /// Variance 40: (90·36 + 40·49)/130.
    fn var40() -> (GridSpec, Sums) {
        cell_of(&[(-6, 45), (6, 45), (-7, 20), (7, 20)])
    }

    fn cell_with_var(var: f64) -> (GridSpec, Sums) {
        let d = var.sqrt() as i64;
        cell_of(&[(-d, 50), (d, 50)])
    }

    fn one(g: &GridSpec, s: Sums) -> SumsMap {
        SumsMap { grid: g.clone(), sums: vec![s], height: None }
    }

    #[test]
    fn ml_ties_keep_the_lower_plane_and_empty_cells_are_unknown() {
        let (g, s) = cell_with_var(16.0);
        let mut r = DepthRegisters::new(&g, DepthSettings::default()).unwrap();
        r.fold(0.0, &one(&g, s)).unwrap();
        r.fold(0.01, &one(&g, s)).unwrap();
        assert_eq!(r.ml().height.unwrap()[0], 0.0);
        let mut r = DepthRegisters::new(&g, DepthSettings::default()).unwrap();
        let sparse = [5, 5 * 128, 5 * 128, 5 * 128, 5 * 128 * 128, 5 * 128 * 128, 5 * 128 * 128, 0];
        r.fold(0.0, &one(&g, sparse)).unwrap();
        let ml = r.ml();
        assert!(ml.height.unwrap()[0].is_nan());
        assert_eq!(ml.sums[0][0], 0);
        assert!(r.marginal().cells[0].is_empty());
        assert!(r.fold(0.0, &one(&g, s)).is_err(), "planes must ascend");
    }

    #[test]
    fn marginal_weights_of_section_23_test_20() {
        let (g, s10) = var10();
        let (_, s40) = var40();
        let v = |s: &Sums| CellStats::from_sums(s, 10.0).var;
        assert_eq!((v(&s10), v(&s40)), ([10.0; 3], [40.0; 3]));
        for (weight, want) in [(MarginalWeight::default(), 0.01 / 9.0), (MarginalWeight::Ein, 0.01 / 3.0)] {
            let mut r = DepthRegisters::new(&g, DepthSettings { weight, ..DepthSettings::default() }).unwrap();
            r.fold(0.0, &one(&g, s10)).unwrap();
            r.fold(0.01, &one(&g, s40)).unwrap();
            assert!((r.marginal_height(0) - want).abs() < 1e-9, "{weight:?}: {}", r.marginal_height(0));
            let m = &r.marginal().cells[0];
            // Both planes have mean 128; the mixture variance is the weighted variance.
            let w0 = if weight == MarginalWeight::Ein { 2.0 / 3.0 } else { 8.0 / 9.0 };
            assert!((m.mean[0] - 128.0).abs() < 1e-9 && (m.var[0] - (w0 * 10.0 + (1.0 - w0) * 40.0)).abs() < 1e-9);
            assert_eq!(m.n, 100, "⌊(70 + 130) / 2⌋");
        }
    }
}
