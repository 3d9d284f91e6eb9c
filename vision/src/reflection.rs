//! Reflection suppression (vision.md §12, Diss. §3.2.5): a second sweep that re-renders every
//! plane counting only the rays that disagree with (or, in Ein's mode, agree with) the first
//! sweep's map, and a per-cell choice between the two passes by the ML cost.

use crate::camera::FocalSurface;
use crate::error::Result;
use crate::grid::{CellStats, GridSpec, SumsMap};
use crate::render::{render_with, NoProgress, Progress, RayPlan, RenderSettings};
use crate::stream::Stream;
use crate::sweep::{plane_costs, sweep, DepthSettings, SweepResult};

/// The uniform alternative of a ray value (§21.6: 256 levels).
const UNIFORM: f64 = 1.0 / 256.0;

/// Which rays the second pass keeps (§12.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SuppressionMode {
    /// The dissertation: only planes strictly closer to the camera than the first pass's, and
    /// only rays *not* similar to the first map (the highlight's rays are the similar ones).
    #[default]
    Dissimilar,
    /// Ein's behaviour, for parity: planes at or above the first pass's, rays similar to it.
    Similar,
}

/// Which pass a cell's result came from.
pub const NO_RESULT: u8 = 0;
pub const FIRST_PASS: u8 = 1;
pub const SECOND_PASS: u8 = 2;

/// The result of a suppression sweep (§12.4).
#[derive(Clone, Debug)]
pub struct Suppression {
    /// The suppressed map: each cell the winning candidate's exact sums and height.
    pub map: SumsMap,
    /// Per cell: `FIRST_PASS`, `SECOND_PASS`, or `NO_RESULT` where pass 1 had none.
    pub winner: Vec<u8>,
    /// The cells won by pass 2.
    pub second_pass_cells: usize,
    /// The first pass (the plain ML sweep).
    pub first: SweepResult,
}

/// Per cell, what the ray test needs from the first pass: μ, 1/s², the threshold T(c) and h1.
#[derive(Clone, Copy)]
struct FirstPassCell {
    mean: [f64; 3],
    inv_var: [f64; 3],
    threshold: f64,
    height: f64,
}

impl FirstPassCell {
    /// Similar ⇔ P_point ≤ 0.5 ⇔ Σ_c (x_c − μ_c)²/s_c² ≤ T(c) (§12.2).
    #[inline]
    fn similar(&self, ycc: &[u8]) -> bool {
        let mut q = 0.0;
        for ((&x, mean), inv) in ycc.iter().zip(self.mean).zip(self.inv_var) {
            let d = f64::from(x) - mean;
            q += d * d * inv;
        }
        q <= self.threshold
    }
}

/// The two-pass sweep of §12 over `heights` (ascending).
pub fn suppress_reflections(
    stream: &Stream,
    grid: &GridSpec,
    heights: &[f64],
    render_settings: &RenderSettings,
    depth: DepthSettings,
    mode: SuppressionMode,
    progress: &dyn Progress,
) -> Result<Suppression> {
    let first = sweep(stream, grid, heights, render_settings, depth, false, &NoProgress)?;
    let plan = RayPlan::new(stream, grid, render_settings)?;
    let frames = plan.selected.len() as u64;
    progress.start("reflection suppression", frames * heights.len() as u64 * 2);
    progress.advance(frames * heights.len() as u64);
    let h1 = first.ml.height.clone().unwrap_or_default();
    let cells: Vec<Option<FirstPassCell>> = first
        .ml
        .sums
        .iter()
        .zip(&h1)
        .map(|(sums, &h)| {
            if h.is_nan() {
                return None;
            }
            let s = CellStats::from_sums(sums, depth.sigma2_min);
            let threshold = 2.0
                * s.var.iter().map(|&v| (1.0 / (UNIFORM * (2.0 * std::f64::consts::PI * v).sqrt())).ln()).sum::<f64>();
            // The map keeps heights as f32: take the plane itself, so "strictly above" is exact.
            let height = heights
                .iter()
                .copied()
                .min_by(|a, b| (a - f64::from(h)).abs().total_cmp(&(b - f64::from(h)).abs()))
                .unwrap_or(f64::from(h));
            Some(FirstPassCell { mean: s.mean, inv_var: s.var.map(|v| 1.0 / v), threshold, height })
        })
        .collect();
    let mut map = first.ml.clone();
    let mut best_cost = first.ml_cost.clone();
    let mut winner: Vec<u8> = cells.iter().map(|c| if c.is_some() { FIRST_PASS } else { NO_RESULT }).collect();
    for &h in heights {
        let keep = |_: &crate::render::PreparedFrame, ray: &crate::render::Ray| {
            let Some(Some(c)) = cells.get(ray.cell) else { return false };
            match mode {
                SuppressionMode::Dissimilar => h > c.height + 1e-9 && !c.similar(ray.ycc),
                SuppressionMode::Similar => h >= c.height - 1e-9 && c.similar(ray.ycc),
            }
        };
        let mut plane = SumsMap::new(grid.clone());
        render_with(&mut plane, &plan, stream, FocalSurface::Height(h), &NoProgress, &keep)?;
        let stats: Vec<CellStats> = plane.sums.iter().map(|s| CellStats::from_sums(s, depth.sigma2_min)).collect();
        let costs = plane_costs(grid, &depth, &stats);
        for k in 0..stats.len() {
            if winner[k] == NO_RESULT {
                continue;
            }
            // Eligible: n2 ≥ max(n_min, ⌈0.1·n1⌉); ties keep pass 1, then the lower plane.
            let n1 = first.ml.sums[k][0];
            if stats[k].n < depth.min_count.max(n1.div_ceil(10)) || costs[k] >= best_cost[k] {
                continue;
            }
            best_cost[k] = costs[k];
            map.sums[k] = plane.sums[k];
            if let Some(hs) = map.height.as_mut() {
                hs[k] = h as f32;
            }
            winner[k] = SECOND_PASS;
        }
        progress.advance(frames);
    }
    progress.finish();
    let second_pass_cells = winner.iter().filter(|&&w| w == SECOND_PASS).count();
    Ok(Suppression { map, winner, second_pass_cells, first })
}
