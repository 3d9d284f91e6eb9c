//! Damped-least-squares inverse kinematics (robots.md §7.2), and the seed order of the
//! limiter's reachability check (§5.1): the current joints, the neutral pose, then 16 fixed
//! pseudo-random seeds, the first converged solution winning.

use super::chain::{Chain, KinematicsError};
use nalgebra::{Isometry3, Matrix6, Vector6};
use std::f64::consts::PI;

/// The solver's constants; the defaults are the spec's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkParams {
    /// λ of Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e.
    pub damping: f64,
    pub max_iterations: usize,
    /// The largest change of any joint in one iteration (rad, or m for a prismatic joint).
    pub max_step: f64,
    /// Success: position error below this (m) …
    pub position_tolerance: f64,
    /// … and orientation error below this (rad).
    pub orientation_tolerance: f64,
}

impl Default for IkParams {
    fn default() -> Self {
        IkParams {
            damping: 0.05,
            max_iterations: 300,
            max_step: 0.2,
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
        }
    }
}

/// A converged solution: joints inside the limits, and how close the tool came.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    pub joints: Vec<f64>,
    pub iterations: usize,
    pub position_error: f64,
    pub orientation_error: f64,
}

/// The task-space error: position difference, then the rotation vector from the current to the
/// target orientation (both in the base frame); and their norms.
fn task_error(current: &Isometry3<f64>, target: &Isometry3<f64>) -> (Vector6<f64>, f64, f64) {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
    (e, dp.norm(), dr.norm())
}

/// One run of the solver from `seed` (clamped into the limits first). `Ok(None)` when it did not
/// converge within the iteration limit.
pub fn solve(
    chain: &Chain,
    target: &Isometry3<f64>,
    seed: &[f64],
    params: &IkParams,
) -> Result<Option<IkSolution>, KinematicsError> {
    chain.check(seed)?;
    let mut q = seed.to_vec();
    chain.clamp(&mut q);
    let lambda2 = params.damping * params.damping;
    for iteration in 0..=params.max_iterations {
        let (tip, jac) = chain.jacobian_unchecked(&q);
        let (e, position_error, orientation_error) = task_error(&tip, target);
        if position_error < params.position_tolerance && orientation_error < params.orientation_tolerance {
            return Ok(Some(IkSolution { joints: q, iterations: iteration, position_error, orientation_error }));
        }
        if iteration == params.max_iterations {
            break;
        }
        let jjt: Matrix6<f64> = &jac * jac.transpose() + Matrix6::identity() * lambda2;
        // J Jᵀ + λ² I is symmetric positive definite for λ > 0.
        let Some(chol) = jjt.cholesky() else { break };
        let mut dq = jac.transpose() * chol.solve(&e);
        let largest = dq.amax();
        if largest > params.max_step {
            dq *= params.max_step / largest;
        }
        for (v, d) in q.iter_mut().zip(dq.iter()) {
            *v += d;
        }
        chain.clamp(&mut q);
        if q.iter().any(|v| !v.is_finite()) {
            break;
        }
    }
    Ok(None)
}

/// SplitMix64: a fixed, portable sequence for the pseudo-random seeds.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The 16 fixed seeds of a chain: uniform inside each joint's limits (±π for a continuous
/// joint), from a constant generator state, so every run tries the same seeds.
pub fn fixed_seeds(chain: &Chain) -> Vec<Vec<f64>> {
    let mut state = 0x0B0C_5EED_u64;
    (0..16)
        .map(|_| {
            chain
                .joints
                .iter()
                .map(|j| {
                    let u = (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
                    let (lo, hi) = if j.limits.0.is_finite() && j.limits.1.is_finite() { j.limits } else { (-PI, PI) };
                    lo + u * (hi - lo)
                })
                .collect()
        })
        .collect()
}

/// The first solution found from `current` (when given), then `neutral`, then the fixed seeds.
pub fn solve_from_seeds(
    chain: &Chain,
    target: &Isometry3<f64>,
    current: Option<&[f64]>,
    neutral: &[f64],
    params: &IkParams,
) -> Result<Option<IkSolution>, KinematicsError> {
    let mut seeds: Vec<Vec<f64>> = current.map(|c| vec![c.to_vec()]).unwrap_or_default();
    seeds.push(neutral.to_vec());
    seeds.extend(fixed_seeds(chain));
    for seed in &seeds {
        if let Some(s) = solve(chain, target, seed, params)? {
            return Ok(Some(s));
        }
    }
    Ok(None)
}
