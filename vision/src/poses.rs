//! Camera-pose re-estimation (vision.md §15, Diss. §4.2): each frame's in-plane offset
//! (δx, δy, δψ) against the dominant plane, by coordinate grid searches that maximise the
//! likelihood of its rays under the other frames' photograph, with a gauge fix per sweep.

use crate::camera::{FocalSurface, Iso3};
use crate::error::{finite, Result, VisionError};
use crate::grid::{CellStats, GridSpec, Sums};
use crate::render::{PreparedFrame, Progress, RayPlan, RenderReport, RenderSettings};
use crate::stream::Stream;
use crate::sweep::DepthSettings;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// ln U of the uniform alternative (256 levels, §21.6).
const LN_UNIFORM: f64 = -5.545_177_444_479_562;

/// The options of §15.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineSettings {
    pub sweeps: usize,
    pub seed: u64,
    /// The prior's σ on (δx, δy), metres, and on δψ, radians.
    pub sigma_xy: f64,
    pub sigma_yaw: f64,
    /// Rays are taken every this many pixels in u and v.
    pub subsample: u32,
}

impl Default for RefineSettings {
    fn default() -> Self {
        RefineSettings { sweeps: 3, seed: 1, sigma_xy: 0.002, sigma_yaw: 0.5f64.to_radians(), subsample: 3 }
    }
}

/// What a refinement did.
#[derive(Clone, Debug, PartialEq)]
pub struct Refinement {
    /// The dominant plane's height.
    pub plane: f64,
    /// (stream index, δx, δy, δψ) of every refined frame, gauge-fixed, from its recorded pose.
    pub deltas: Vec<(usize, [f64; 3])>,
    /// RMS of the translation offsets, metres, and of the yaw offsets, radians.
    pub rms_xy: f64,
    pub rms_yaw: f64,
}

/// A frame's camera pose (base frame) at offset δ from `recorded`: the camera centre moved by
/// (δx, δy) in the map plane and the camera turned by δψ about the map's vertical through it.
pub fn offset_pose(recorded: &Iso3, anchor: &Iso3, delta: [f64; 3]) -> Iso3 {
    let t_mc = anchor.inverse() * recorded;
    let centre = t_mc.translation.vector + Vector3::new(delta[0], delta[1], 0.0);
    let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), delta[2]) * t_mc.rotation;
    anchor * Iso3::from_parts(Translation3::from(centre), turned)
}

/// The offset δ of `pose` from `recorded` (the inverse of `offset_pose` for in-plane moves).
pub fn pose_offset(recorded: &Iso3, pose: &Iso3, anchor: &Iso3) -> [f64; 3] {
    let (a, b) = (anchor.inverse() * recorded, anchor.inverse() * pose);
    let d = b.translation.vector - a.translation.vector;
    let turn = b.rotation * a.rotation.inverse();
    let yaw = turn.scaled_axis().z;
    [d.x, d.y, yaw]
}

/// The per-cell Gaussian a ray is scored against (`None` for cells with n < n_min).
#[derive(Clone, Copy)]
struct CellModel {
    mean: [f64; 3],
    var: [f64; 3],
}

fn cell_model(s: &Sums, depth: &DepthSettings) -> Option<CellModel> {
    if s[0] < depth.min_count.max(1) {
        return None;
    }
    let st = CellStats::from_sums(s, depth.sigma2_min);
    Some(CellModel { mean: st.mean, var: st.var })
}

/// A ray's log-likelihood at the continuous hit (x, y) in cell units: the cell Gaussians'
/// means and variances interpolated bilinearly between the four nearest cell centres, so that
/// the objective moves smoothly with sub-cell pose changes (a 2 mm cell is 8 steps of the fine
/// search); the nearest cell's alone where a neighbour is thin; 3·ln U where that one is too.
fn log_likelihood(models: &[Option<CellModel>], nx: usize, ny: usize, x: f64, y: f64, ycc: &[u8]) -> f64 {
    let uniform = 3.0 * LN_UNIFORM;
    if !(x >= 0.0 && y >= 0.0 && x < nx as f64 && y < ny as f64) {
        return uniform;
    }
    let nearest = models[x as usize + nx * y as usize];
    let (fx, fy) = (x - 0.5, y - 0.5);
    let (i0, j0) = (fx.floor(), fy.floor());
    let (wx, wy) = (fx - i0, fy - j0);
    let mut mean = [0.0; 3];
    let mut var = [0.0; 3];
    let mut whole = i0 >= 0.0 && j0 >= 0.0 && i0 + 1.0 < nx as f64 && j0 + 1.0 < ny as f64;
    if whole {
        let (i0, j0) = (i0 as usize, j0 as usize);
        for (di, dj, w) in
            [(0, 0, (1.0 - wx) * (1.0 - wy)), (1, 0, wx * (1.0 - wy)), (0, 1, (1.0 - wx) * wy), (1, 1, wx * wy)]
        {
            let Some(m) = models[i0 + di + nx * (j0 + dj)] else {
                whole = false;
                break;
            };
            for c in 0..3 {
                mean[c] += w * m.mean[c];
                var[c] += w * m.var[c];
            }
        }
    }
    if !whole {
        let Some(m) = nearest else { return uniform };
        (mean, var) = (m.mean, m.var);
    }
    let mut total = 0.0;
    for c in 0..3 {
        let e = f64::from(ycc[c]) - mean[c];
        total += (2.0 * std::f64::consts::PI * var[c]).ln() + e * e / var[c];
    }
    -0.5 * total
}

/// Adds or removes a frame's rays on the plane and refreshes the Gaussians of the cells it
/// touched.
fn splat(
    sums: &mut [Sums],
    models: &mut [Option<CellModel>],
    p: &PreparedFrame,
    nx: usize,
    ny: usize,
    add: bool,
    depth: &DepthSettings,
) {
    let mut touched = vec![];
    p.for_each_ray(nx, ny, |ray| {
        touched.push(ray.cell);
        let s = &mut sums[ray.cell];
        let x = ray.ycc;
        let d = [1u64, u64::from(x[0]), u64::from(x[1]), u64::from(x[2])];
        let q =
            [u64::from(x[0]) * u64::from(x[0]), u64::from(x[1]) * u64::from(x[1]), u64::from(x[2]) * u64::from(x[2])];
        for (slot, v) in s.iter_mut().zip(d.iter().chain(&q)) {
            if add {
                *slot += v;
            } else {
                *slot -= v;
            }
        }
    });
    touched.sort_unstable();
    touched.dedup();
    for c in touched {
        models[c] = cell_model(&sums[c], depth);
    }
}

/// The height whose plane wins the ML depth for the most cells of a sweep over `heights`
/// (ties: the lower plane).
pub fn dominant_plane(
    stream: &Stream,
    grid: &GridSpec,
    heights: &[f64],
    render_settings: &RenderSettings,
    depth: DepthSettings,
) -> Result<f64> {
    let result = crate::sweep::sweep(stream, grid, heights, render_settings, depth, false, &crate::render::NoProgress)?;
    let mut votes = vec![0usize; heights.len()];
    for h in result.ml.height.iter().flatten().filter(|h| !h.is_nan()) {
        if let Some(k) = heights.iter().position(|&p| (p as f32) == *h) {
            votes[k] += 1;
        }
    }
    let best = (0..heights.len()).fold(0, |b, k| if votes[k] > votes[b] { k } else { b });
    heights.get(best).copied().ok_or_else(|| VisionError::InvalidArgument("a sweep needs planes".into()))
}

/// Re-estimates the in-plane pose of every selected frame against the plane at `plane` (§15)
/// and moves the stream's poses; the recorded poses are kept for `reset_poses`.
pub fn refine_poses(
    stream: &mut Stream,
    grid: &GridSpec,
    plane: f64,
    render_settings: &RenderSettings,
    depth: DepthSettings,
    settings: RefineSettings,
    progress: &dyn Progress,
) -> Result<Refinement> {
    finite("the plane height", plane)?;
    for (what, v) in [("σ_xy", settings.sigma_xy), ("σ_ψ", settings.sigma_yaw)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(VisionError::InvalidArgument(format!("{what} must be positive, not {v}")));
        }
    }
    let plan = RayPlan::new(stream, grid, render_settings)?;
    let surface = FocalSurface::Height(plane);
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let anchor = grid.anchor;
    let frames = plan.selected.clone();
    let recorded: Vec<Iso3> =
        frames.iter().map(|&i| stream.frames[i].recorded_pose.unwrap_or(stream.frames[i].pose)).collect();
    let mut delta: Vec<[f64; 3]> =
        frames.iter().zip(&recorded).map(|(&i, r)| pose_offset(r, &stream.frames[i].pose, &anchor)).collect();
    let step = settings.subsample.max(1);
    progress.start("pose refinement", (frames.len() * settings.sweeps) as u64);
    for sweep in 0..settings.sweeps {
        let view: &Stream = stream;
        let mut report = RenderReport::default();
        let pose_of = |f: usize, d: [f64; 3]| offset_pose(&recorded[f], &anchor, d);
        // Exact sums at the plane from every selected frame at its current pose.
        let mut sums: Vec<Sums> = vec![[0; 8]; grid.cells()];
        let mut models: Vec<Option<CellModel>> = vec![None; grid.cells()];
        for (f, &i) in frames.iter().enumerate() {
            if let Some(p) = plan.prepare(view, i, &pose_of(f, delta[f]), surface, &mut report)? {
                splat(&mut sums, &mut models, &p, nx, ny, true, &depth);
            }
        }
        let mut order: Vec<usize> = (0..frames.len()).collect();
        shuffle(&mut order, settings.seed.wrapping_add(sweep as u64));
        for &f in &order {
            let i = frames[f];
            let Some(current) = plan.prepare(view, i, &pose_of(f, delta[f]), surface, &mut report)? else {
                progress.advance(1);
                continue;
            };
            splat(&mut sums, &mut models, &current, nx, ny, false, &depth);
            let objective = |d: [f64; 3]| -> f64 {
                let mut skipped = RenderReport::default();
                let Ok(Some(p)) = plan.prepare(view, i, &pose_of(f, d), surface, &mut skipped) else {
                    return f64::NEG_INFINITY;
                };
                let mut total = 0.0;
                p.for_each_sampled_ray(step, |x, y, ycc| total += log_likelihood(&models, nx, ny, x, y, ycc));
                let prior = 0.5 * (d[0] * d[0] + d[1] * d[1]) / (settings.sigma_xy * settings.sigma_xy)
                    + 0.5 * d[2] * d[2] / (settings.sigma_yaw * settings.sigma_yaw);
                total - prior
            };
            let mut best = delta[f];
            // (δx, δy) on 17 × 17 of 0.25 mm, δψ on 11 of 0.1°, (δx, δy) on 9 × 9 of 0.0625 mm.
            best = search(&objective, best, |c, a, b| [c[0] + a * 0.00025, c[1] + b * 0.00025, c[2]], 8, 8);
            best = search(&objective, best, |c, a, _| [c[0], c[1], c[2] + a * 0.1f64.to_radians()], 5, 0);
            best = search(&objective, best, |c, a, b| [c[0] + a * 0.0000625, c[1] + b * 0.0000625, c[2]], 4, 4);
            delta[f] = best;
            if let Some(p) = plan.prepare(view, i, &pose_of(f, best), surface, &mut report)? {
                splat(&mut sums, &mut models, &p, nx, ny, true, &depth);
            }
            progress.advance(1);
        }
        // Gauge fix: a motion of all frames together is not observable against a plane.
        remove_common_motion(&map_centres(&recorded, &anchor), &mut delta);
    }
    progress.finish();
    for (f, &i) in frames.iter().enumerate() {
        let frame = &mut stream.frames[i];
        frame.recorded_pose = Some(recorded[f]);
        frame.pose = offset_pose(&recorded[f], &anchor, delta[f]);
    }
    let n = delta.len().max(1) as f64;
    let rms_xy = (delta.iter().map(|d| d[0] * d[0] + d[1] * d[1]).sum::<f64>() / n).sqrt();
    let rms_yaw = (delta.iter().map(|d| d[2] * d[2]).sum::<f64>() / n).sqrt();
    Ok(Refinement { plane, deltas: frames.iter().copied().zip(delta).collect(), rms_xy, rms_yaw })
}

/// The common rigid motion of offsets δ_i of frames centred at c_i: the turn θ = mean δψ about
/// the map's origin and the shift t = mean(c_i + δ_i − R(θ)·c_i) that best explain the moved
/// centres (§15's gauge fix; subtracting only the mean δ would leave a common turn of the
/// frames' centres without the matching turn of their yaws).
fn common_motion(centres: &[[f64; 2]], delta: &[[f64; 3]]) -> (f64, [f64; 2]) {
    let n = delta.len().max(1) as f64;
    let theta = delta.iter().map(|d| d[2]).sum::<f64>() / n;
    let (s, c) = theta.sin_cos();
    let mut t = [0.0; 2];
    for (p, d) in centres.iter().zip(delta) {
        t[0] += p[0] + d[0] - (c * p[0] - s * p[1]);
        t[1] += p[1] + d[1] - (s * p[0] + c * p[1]);
    }
    (theta, [t[0] / n, t[1] / n])
}

/// The (x, y) of camera centres in the map frame.
fn map_centres(poses: &[Iso3], anchor: &Iso3) -> Vec<[f64; 2]> {
    poses
        .iter()
        .map(|p| {
            let c = (anchor.inverse() * p).translation.vector;
            [c.x, c.y]
        })
        .collect()
}

/// Takes the common rigid motion out of the offsets: each moved centre c_i + δ_i is mapped back
/// by R(θ)⁻¹(· − t), each yaw less θ.
pub fn remove_common_motion(centres: &[[f64; 2]], delta: &mut [[f64; 3]]) {
    let (theta, t) = common_motion(centres, delta);
    let (s, c) = theta.sin_cos();
    for (p, d) in centres.iter().zip(delta.iter_mut()) {
        let (x, y) = (p[0] + d[0] - t[0], p[1] + d[1] - t[1]);
        let (bx, by) = (c * x + s * y, -s * x + c * y);
        *d = [bx - p[0], by - p[1], d[2] - theta];
    }
}

/// Puts every refined frame back at its recorded pose, bit-exactly; returns how many moved.
pub fn reset_poses(stream: &mut Stream) -> usize {
    let mut moved = 0;
    for frame in &mut stream.frames {
        if let Some(recorded) = frame.recorded_pose.take() {
            frame.pose = recorded;
            moved += 1;
        }
    }
    moved
}

/// The best of a (2·ra + 1) × (2·rb + 1) grid of candidates around `centre` (evaluated in
/// parallel; ties keep the earlier candidate in grid order, the centre first).
fn search(
    objective: &(dyn Fn([f64; 3]) -> f64 + Sync),
    centre: [f64; 3],
    at: impl Fn([f64; 3], f64, f64) -> [f64; 3] + Sync,
    ra: i32,
    rb: i32,
) -> [f64; 3] {
    let mut candidates = vec![centre];
    for b in -rb..=rb {
        for a in -ra..=ra {
            if a != 0 || b != 0 {
                candidates.push(at(centre, f64::from(a), f64::from(b)));
            }
        }
    }
    let scores: Vec<f64> = candidates.par_iter().map(|&d| objective(d)).collect();
    let mut best = 0;
    for k in 1..scores.len() {
        if scores[k] > scores[best] {
            best = k;
        }
    }
    candidates[best]
}

/// A seeded Fisher–Yates shuffle (SplitMix64).
fn shuffle(order: &mut [usize], seed: u64) {
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    for k in (1..order.len()).rev() {
        let j = (next() % (k as u64 + 1)) as usize;
        order.swap(k, j);
    }
}

/// The gauge-fixed RMS translation error of poses against true poses (both base frame): the
/// common rigid motion of the errors (see `remove_common_motion`) is removed first, as the
/// refinement cannot see it.
pub fn gauge_fixed_rms(poses: &[Iso3], truth: &[Iso3], anchor: &Iso3) -> f64 {
    let mut errors: Vec<[f64; 3]> = poses.iter().zip(truth).map(|(p, t)| pose_offset(t, p, anchor)).collect();
    remove_common_motion(&map_centres(truth, anchor), &mut errors);
    let n = errors.len().max(1) as f64;
    (errors.iter().map(|e| e[0] * e[0] + e[1] * e[1]).sum::<f64>() / n).sqrt()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn offsets_round_trip() {
        let anchor = GridSpec::default_at(0.0).anchor;
        let recorded = crate::scene::ee_pose(0.01, -0.02) * crate::camera::CameraModel::baxter_wrist().hand_offset;
        let d = [0.0015, -0.001, 0.3f64.to_radians()];
        let moved = offset_pose(&recorded, &anchor, d);
        let back = pose_offset(&recorded, &moved, &anchor);
        for c in 0..3 {
            assert!((back[c] - d[c]).abs() < 1e-12, "{back:?}");
        }
        // The camera centre moves by exactly (δx, δy) and not in height.
        let (a, b) = (anchor.inverse() * recorded, anchor.inverse() * moved);
        assert!((b.translation.vector.z - a.translation.vector.z).abs() < 1e-15);
    }

    #[test]
    fn a_common_turn_and_shift_is_taken_out_exactly() {
        let centres = [[0.1, 0.0], [0.0, 0.05], [-0.02, -0.07], [0.03, 0.03]];
        let (theta, t) = (0.004f64, [0.001, -0.002]);
        let (s, c) = theta.sin_cos();
        let mut delta: Vec<[f64; 3]> = centres
            .iter()
            .map(|p| [c * p[0] - s * p[1] + t[0] - p[0], s * p[0] + c * p[1] + t[1] - p[1], theta])
            .collect();
        delta[2][0] += 0.0005;
        remove_common_motion(&centres, &mut delta);
        // Only frame 2's own move is left (less its share of the common motion).
        assert!(delta[2][0] > 0.0003, "{delta:?}");
        for (k, d) in delta.iter().enumerate().filter(|(k, _)| *k != 2) {
            assert!(d[0].abs() < 0.0002 && d[1].abs() < 0.0002 && d[2].abs() < 1e-12, "{k}: {d:?}");
        }
    }

    #[test]
    fn shuffles_are_seeded_permutations() {
        let mut a: Vec<usize> = (0..20).collect();
        let mut b = a.clone();
        shuffle(&mut a, 3);
        shuffle(&mut b, 3);
        assert_eq!(a, b);
        let mut sorted = a.clone();
        sorted.sort();
        assert_eq!(sorted, (0..20).collect::<Vec<_>>());
        assert_ne!(a, (0..20).collect::<Vec<_>>());
    }
}
