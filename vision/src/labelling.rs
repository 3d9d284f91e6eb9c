//! Ray labelling (vision.md §14, Diss. §4.1): hard EM over the planes of a sweep. Each ray is
//! given to the one plane whose (leave-one-out) cell Gaussian explains it best, the planes are
//! re-rendered from their own rays, and each cell takes the plane most of its rays chose.

use crate::camera::FocalSurface;
use crate::error::{Result, VisionError};
use crate::grid::{CellStats, GridSpec, Sums, SumsMap, TOTAL_CELL_BYTES, WORKING_CELL_BYTES};
use crate::render::{render_with, NoProgress, PreparedFrame, Progress, Ray, RayPlan, RenderReport, RenderSettings};
use crate::stream::Stream;
use crate::sweep::{plane_costs, DepthSettings};
use rayon::prelude::*;

/// The label of a ray that no plane could take.
pub const UNASSIGNED: u8 = 255;

/// At most this many planes: labels are one byte and 255 means unassigned.
pub const MAX_LABEL_PLANES: usize = 254;

/// The options of §14.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelSettings {
    /// T: at most this many labelling iterations after the initial render.
    pub iterations: usize,
    /// Stop when fewer than this fraction of the rays change label.
    pub stop_fraction: f64,
    /// Score a ray against its cell without the ray itself.
    pub leave_one_out: bool,
    /// R: restart 0 starts from every frame; restarts 1 … R − 1 from a seeded random half.
    pub restarts: usize,
    pub seed: u64,
    /// Labels, stacks and working cells must fit in this many bytes.
    pub memory_limit: u64,
}

impl Default for LabelSettings {
    fn default() -> Self {
        LabelSettings {
            iterations: 5,
            stop_fraction: 0.005,
            leave_one_out: true,
            restarts: 1,
            seed: 1,
            memory_limit: crate::grid::DEFAULT_MEMORY_LIMIT,
        }
    }
}

/// One restart's result.
#[derive(Clone, Debug)]
pub struct LabelledMaps {
    /// The labelled stack M^t_k: plane k rendered from the rays labelled k.
    pub stacks: Vec<SumsMap>,
    /// Per cell, the mode plane's sums and its height (NaN where unobserved).
    pub map: SumsMap,
    /// Per cell: Σ_k n_k < n_min (nothing terminates there).
    pub unobserved: Vec<bool>,
    /// The labelling iterations run (≤ T).
    pub iterations: usize,
    /// The fraction of rays whose label changed, per iteration.
    pub changed: Vec<f64>,
    /// Per plane, the rays labelled with it in the last iteration; `unassigned` the rest.
    pub rays_per_plane: Vec<u64>,
    pub unassigned: u64,
}

/// The result of §14: restart 0's maps, every restart's maps, and the marginal depth.
#[derive(Clone, Debug)]
pub struct Labelling {
    pub planes: Vec<f64>,
    pub restarts: Vec<LabelledMaps>,
    /// Per cell, the mean of the mode heights over the restarts that observe it.
    pub marginal_height: Vec<f32>,
}

impl Labelling {
    /// Restart 0 (the one that starts from every frame).
    pub fn first(&self) -> &LabelledMaps {
        &self.restarts[0]
    }
}

/// The bytes labelling needs: one label byte per ray of the selected frames, two stacks of exact
/// totals, and one working accumulator per worker.
pub fn memory_needed(plan: &RayPlan, stream: &Stream, planes: usize) -> u64 {
    let rays: u64 = plan.selected.iter().map(|&i| plan.rays_per_frame(&stream.frames[i].camera)).sum();
    let cells = plan.grid.cells() as u64;
    let workers = rayon::current_num_threads().max(1) as u64;
    rays.saturating_add(cells.saturating_mul(TOTAL_CELL_BYTES * 2 * planes as u64 + WORKING_CELL_BYTES * workers))
}

/// The Gaussian log-likelihood of a ray under a cell's sums, less the ray itself when `minus`;
/// `None` when fewer than `n_min` rays remain.
#[inline]
fn score(sums: &Sums, ycc: &[u8], minus: bool, n_min: u64, sigma2_min: f64) -> Option<f64> {
    let mut s = *sums;
    if minus {
        // The ray was counted in this cell: taking it out is exact with integer sums.
        s[0] = s[0].checked_sub(1)?;
        for c in 0..3 {
            let x = u64::from(ycc[c]);
            s[1 + c] -= x;
            s[4 + c] -= x * x;
        }
    }
    if s[0] < n_min.max(1) {
        return None;
    }
    let stats = CellStats::from_sums(&s, sigma2_min);
    let mut total = 0.0;
    for ((&x, mean), var) in ycc.iter().zip(stats.mean).zip(stats.var) {
        let d = f64::from(x) - mean;
        total += (2.0 * std::f64::consts::PI * var).ln() + d * d / var;
    }
    Some(-0.5 * total)
}

/// A SplitMix64 step, for the restarts' random halves.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Labels the rays of the stream over `heights` (ascending) by hard EM (§14).
pub fn label_rays(
    stream: &Stream,
    grid: &GridSpec,
    heights: &[f64],
    render_settings: &RenderSettings,
    depth: DepthSettings,
    settings: LabelSettings,
    progress: &dyn Progress,
) -> Result<Labelling> {
    if heights.is_empty() || heights.len() > MAX_LABEL_PLANES {
        return Err(VisionError::InvalidArgument(format!(
            "ray labelling takes 1 … {MAX_LABEL_PLANES} planes, not {}",
            heights.len()
        )));
    }
    if heights.windows(2).any(|w| w[1] <= w[0]) {
        return Err(VisionError::InvalidArgument("the planes must ascend".into()));
    }
    if settings.restarts == 0 || !(settings.stop_fraction.is_finite() && settings.stop_fraction >= 0.0) {
        return Err(VisionError::InvalidArgument(
            "labelling needs at least one restart and a stop fraction ≥ 0".into(),
        ));
    }
    let plan = RayPlan::new(stream, grid, render_settings)?;
    let bytes = memory_needed(&plan, stream, heights.len());
    if bytes > settings.memory_limit {
        return Err(VisionError::MemoryLimit { bytes, limit: settings.memory_limit });
    }
    let frames = plan.selected.len() as u64;
    let k_planes = heights.len() as u64;
    let per_restart = k_planes * frames * (1 + 2 * settings.iterations as u64);
    progress.start("ray labelling", per_restart * settings.restarts as u64);
    let mut restarts = Vec::with_capacity(settings.restarts);
    for r in 0..settings.restarts {
        let mut report = RenderReport::default();
        // Per plane, each selected frame prepared for it (None where it is skipped there).
        let prepared: Vec<Vec<Option<PreparedFrame>>> = heights
            .iter()
            .map(|&h| {
                plan.selected
                    .iter()
                    .map(|&i| plan.prepare(stream, i, &stream.frames[i].pose, FocalSurface::Height(h), &mut report))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<_>>()?;
        let restart = run_restart(stream, &plan, heights, &prepared, depth, settings, r, progress, per_restart)?;
        restarts.push(restart);
    }
    progress.finish();
    let cells = grid.cells();
    let marginal_height = (0..cells)
        .map(|k| {
            let observed: Vec<f64> = restarts
                .iter()
                .filter(|m| !m.unobserved[k])
                .filter_map(|m| m.map.height.as_ref().map(|h| f64::from(h[k])))
                .collect();
            if observed.is_empty() {
                f32::NAN
            } else {
                (observed.iter().sum::<f64>() / observed.len() as f64) as f32
            }
        })
        .collect();
    Ok(Labelling { planes: heights.to_vec(), restarts, marginal_height })
}

#[allow(clippy::too_many_arguments)]
fn run_restart(
    stream: &Stream,
    plan: &RayPlan,
    heights: &[f64],
    prepared: &[Vec<Option<PreparedFrame>>],
    depth: DepthSettings,
    settings: LabelSettings,
    restart: usize,
    progress: &dyn Progress,
    budget: u64,
) -> Result<LabelledMaps> {
    let grid = &plan.grid;
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let frames = plan.selected.len();
    // Restart 0 starts from every frame, later ones from a seeded random half.
    let initial: Vec<bool> = (0..frames)
        .map(|f| {
            restart == 0
                || splitmix(settings.seed ^ splitmix(restart as u64) ^ (f as u64).wrapping_mul(0x2545_F491)) & 1 == 0
        })
        .collect();
    // Position of each stream index among the selected frames.
    let mut position = vec![usize::MAX; stream.len()];
    for (p, &i) in plan.selected.iter().enumerate() {
        position[i] = p;
    }
    let mut done = 0u64;
    // Iteration 0: ordinary renders (of the initial frames).
    let mut stacks = Vec::with_capacity(heights.len());
    for &h in heights {
        let mut map = SumsMap::new(grid.clone());
        let keep = |p: &PreparedFrame, _: &Ray| initial[position[p.index]];
        render_with(&mut map, plan, stream, FocalSurface::Height(h), &NoProgress, &keep)?;
        progress.advance(frames as u64);
        done += frames as u64;
        stacks.push(map);
    }
    let rays_of = |p: usize| plan.rays_per_frame(&stream.frames[plan.selected[p]].camera) as usize;
    let mut labels: Vec<Vec<u8>> = (0..frames).map(|p| vec![UNASSIGNED; rays_of(p)]).collect();
    let total_rays: u64 = labels.iter().map(|l| l.len() as u64).sum();
    let mut changed_history = vec![];
    let mut iterations = 0;
    for t in 1..=settings.iterations {
        iterations = t;
        // Labels from M^{t−1}, leaving each ray out of the cells it was counted in.
        let new: Vec<(Vec<u8>, u64)> = (0..frames)
            .into_par_iter()
            .map(|p| {
                let previous = &labels[p];
                let mut label = vec![UNASSIGNED; previous.len()];
                let mut best = vec![f64::NEG_INFINITY; previous.len()];
                for (k, plane) in prepared.iter().enumerate() {
                    let Some(frame) = &plane[p] else { continue };
                    let sums = &stacks[k].sums;
                    frame.for_each_ray(nx, ny, |ray| {
                        let o = ray.ordinal as usize;
                        let counted = if t == 1 { initial[p] } else { previous[o] as usize == k };
                        let minus = settings.leave_one_out && counted;
                        if let Some(s) = score(&sums[ray.cell], ray.ycc, minus, depth.min_count, depth.sigma2_min) {
                            // Ties keep the lower plane.
                            if s > best[o] {
                                best[o] = s;
                                label[o] = k as u8;
                            }
                        }
                    });
                }
                let changed = label.iter().zip(previous).filter(|(a, b)| a != b).count() as u64;
                (label, changed)
            })
            .collect();
        let changed: u64 = new.iter().map(|(_, c)| c).sum();
        labels = new.into_iter().map(|(l, _)| l).collect();
        progress.advance(frames as u64 * heights.len() as u64);
        done += frames as u64 * heights.len() as u64;
        // M^t: each plane from its own rays.
        for (k, &h) in heights.iter().enumerate() {
            let mut map = SumsMap::new(grid.clone());
            let keep = |p: &PreparedFrame, ray: &Ray| labels[position[p.index]][ray.ordinal as usize] as usize == k;
            render_with(&mut map, plan, stream, FocalSurface::Height(h), &NoProgress, &keep)?;
            stacks[k] = map;
        }
        progress.advance(frames as u64 * heights.len() as u64);
        done += frames as u64 * heights.len() as u64;
        let fraction = if total_rays == 0 { 0.0 } else { changed as f64 / total_rays as f64 };
        changed_history.push(fraction);
        if fraction < settings.stop_fraction {
            break;
        }
    }
    progress.advance(budget.saturating_sub(done));
    let mut rays_per_plane = vec![0u64; heights.len()];
    let mut unassigned = 0;
    for l in labels.iter().flatten() {
        match rays_per_plane.get_mut(*l as usize) {
            Some(c) => *c += 1,
            None => unassigned += 1,
        }
    }
    // Per cell, the plane with the most labelled rays (ties: lower cost E, then lower plane).
    let costs: Vec<Vec<f64>> = stacks
        .iter()
        .map(|m| {
            let stats: Vec<CellStats> = m.sums.iter().map(|s| CellStats::from_sums(s, depth.sigma2_min)).collect();
            plane_costs(grid, &depth, &stats)
        })
        .collect();
    let cells = grid.cells();
    let mut map = SumsMap::new(grid.clone());
    let mut height = vec![f32::NAN; cells];
    let mut unobserved = vec![false; cells];
    for c in 0..cells {
        let total: u64 = stacks.iter().map(|m| m.sums[c][0]).sum();
        if total < depth.min_count.max(1) {
            unobserved[c] = true;
            continue;
        }
        let mut best = 0;
        for k in 1..stacks.len() {
            let (n, nb) = (stacks[k].sums[c][0], stacks[best].sums[c][0]);
            if n > nb || (n == nb && costs[k][c] < costs[best][c]) {
                best = k;
            }
        }
        map.sums[c] = stacks[best].sums[c];
        height[c] = heights[best] as f32;
    }
    map.height = Some(height);
    Ok(LabelledMaps { stacks, map, unobserved, iterations, changed: changed_history, rays_per_plane, unassigned })
}
