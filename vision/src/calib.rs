//! Calibration by sharpness search (vision.md §13): a grid search of one camera parameter for
//! the sharpest synthetic photograph of the table, refined by a parabola through the best
//! point's neighbours.

use crate::error::{Result, VisionError};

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
