//! Calibration by sharpness search (vision.md §13): a grid search of one camera parameter for
//! the sharpest synthetic photograph of the table, refined by a parabola through the best
//! point's neighbours.

use crate::camera::{CameraModel, FocalSurface};
use crate::error::{Result, VisionError};
use crate::grid::{CellStats, GridSpec};
use crate::render::{render, NoProgress, RenderSettings};
use crate::stream::Stream;

/// The camera parameters a search can move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    MuX,
    MuY,
    KappaX,
    KappaY,
    CenterX,
    CenterY,
}

impl Param {
    pub fn parse(name: &str) -> Option<Param> {
        Some(match name {
            "muX" => Param::MuX,
            "muY" => Param::MuY,
            "kappaX" => Param::KappaX,
            "kappaY" => Param::KappaY,
            "centerX" => Param::CenterX,
            "centerY" => Param::CenterY,
            _ => return None,
        })
    }
}

/// M(p) of §13: the mean of var_Cb + var_Cr over the cells with n ≥ 40 (∞ when none has).
pub fn chroma_sharpness(cells: &[CellStats]) -> f64 {
    let (sum, n) = cells.iter().filter(|x| x.n >= 40).fold((0.0, 0u64), |(a, n), x| (a + x.var[1] + x.var[2], n + 1));
    if n == 0 {
        f64::INFINITY
    } else {
        sum / n as f64
    }
}

/// Sets one parameter of a camera; the principal point is given as Ein's centre, less the crop
/// corner.
pub fn set_param(cam: &mut CameraModel, p: Param, v: f64, crop: [f64; 2]) {
    match p {
        Param::MuX => cam.mu[0] = v,
        Param::MuY => cam.mu[1] = v,
        Param::KappaX => cam.kappa[0] = v,
        Param::KappaY => cam.kappa[1] = v,
        Param::CenterX => cam.principal[0] = v - crop[0],
        Param::CenterY => cam.principal[1] = v - crop[1],
    }
}

/// The grid search of §13 for `param` of `camera` on the stream's table photograph (h = 0):
/// (best value, M there). The stream and camera are not changed; the caller applies the value.
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    stream: &Stream,
    camera: &CameraModel,
    param: Param,
    crop: [f64; 2],
    [centre, step]: [f64; 2],
    steps: usize,
    grid: &GridSpec,
    settings: &RenderSettings,
    sigma2_min: f64,
) -> Result<(f64, f64)> {
    let mut trial = stream.clone();
    let mut objective = |v: f64| {
        let mut c = camera.clone();
        set_param(&mut c, param, v, crop);
        if c.validate().is_err() {
            return f64::INFINITY;
        }
        trial.cameras.insert(c.id.clone(), c);
        match render(&trial, grid, FocalSurface::Height(0.0), settings, &NoProgress) {
            Ok((map, _)) => {
                chroma_sharpness(&map.sums.iter().map(|x| CellStats::from_sums(x, sigma2_min)).collect::<Vec<_>>())
            }
            Err(_) => f64::INFINITY,
        }
    };
    grid_search(centre, step, steps, &mut objective)
}

/// p_i = centre + (i − ⌊S/2⌋)·step for i = 0 … S; the minimum of `objective` (ties: nearest the
/// centre, then smaller i), refined by the parabola through its neighbours when it is interior
/// (vertex within ±step/2, kept only if the objective is lower there). Returns (best, objective).
pub fn grid_search(centre: f64, step: f64, steps: usize, objective: &mut dyn FnMut(f64) -> f64) -> Result<(f64, f64)> {
    if !(centre.is_finite() && step.is_finite() && step > 0.0) || steps == 0 || steps > 10_000 {
        return Err(VisionError::InvalidArgument(format!(
            "a search needs a finite centre, a positive step and 1..=10000 steps, not {centre}, {step}, {steps}"
        )));
    }
    let half = (steps / 2) as f64;
    let points: Vec<f64> = (0..=steps).map(|i| centre + (i as f64 - half) * step).collect();
    let values: Vec<f64> = points.iter().map(|&p| objective(p)).collect();
    if values.iter().all(|v| !v.is_finite()) {
        return Err(VisionError::CalibrationNoData);
    }
    let best = (0..values.len())
        .min_by(|&a, &b| {
            values[a]
                .total_cmp(&values[b])
                .then(((a as f64 - half).abs()).total_cmp(&(b as f64 - half).abs()))
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    let (mut p, mut m) = (points[best], values[best]);
    if best > 0 && best < steps {
        let (a, b, c) = (values[best - 1], values[best], values[best + 1]);
        let den = a - 2.0 * b + c;
        if den > 0.0 && den.is_finite() {
            let offset = (0.5 * (a - c) / den).clamp(-0.5, 0.5) * step;
            let q = points[best] + offset;
            let mq = objective(q);
            if mq < m {
                (p, m) = (q, mq);
            }
        }
    }
    Ok((p, m))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_search_of_section_23_test_39() {
        // A parabola with its vertex 0.3 step right of grid point 5 of 0 … 10.
        let mut f = |x: f64| (x - 5.3).powi(2);
        let (best, _) = grid_search(5.0, 1.0, 10, &mut f).unwrap();
        assert!((best - 5.3).abs() < 0.01, "{best}");
        let mut flat = |_: f64| 1.0;
        assert_eq!(grid_search(5.0, 1.0, 10, &mut flat).unwrap().0, 5.0, "ties go to the centre");
        let mut none = |_: f64| f64::INFINITY;
        assert_eq!(grid_search(5.0, 1.0, 10, &mut none), Err(VisionError::CalibrationNoData));
        assert!(grid_search(5.0, 0.0, 10, &mut flat).is_err());
    }
}
