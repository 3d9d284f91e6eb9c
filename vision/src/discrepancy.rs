//! Change detection (vision.md §10): the predicted map (the background resampled onto the
//! observed grid), the per-cell probability of change (naive Bayes `Point`, `NoisyOr`, `Dot`) with
//! regularised predicted deviations, the blurred discrepancy density, and its summaries.

use crate::error::{Result, VisionError};
use crate::grid::{CellStats, GridSpec, StatsMap};
use nalgebra::Point3;

/// U: the uniform density over 256 levels.
const UNIFORM: f64 = 1.0 / 256.0;

/// How the per-channel evidence combines (§10.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DiscrepancyMode {
    /// Naive Bayes over the three channels.
    Point,
    /// Independent per-channel indicators: P = 1 − Π (1 − p_c²).
    #[default]
    NoisyOr,
    /// As Point, with the observed cell's variance added (the overlap of the two Gaussians).
    Dot,
}

impl DiscrepancyMode {
    /// 0 Point, 1 NoisyOr, 2 Dot (`sceneDiscrepancyMode`).
    pub fn number(self) -> i64 {
        match self {
            DiscrepancyMode::Point => 0,
            DiscrepancyMode::NoisyOr => 1,
            DiscrepancyMode::Dot => 2,
        }
    }
}

/// The predicted standard deviation per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Regularisation {
    /// s = (s_Y, s_C, s_C) for every cell (the uncertainty of a cell mean under lighting change).
    Replace,
    /// s² = var + r².
    Additive,
    /// s² = var.
    Own,
}

/// The options of §10 (defaults of §18.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscrepancySettings {
    pub mode: DiscrepancyMode,
    pub regularisation: Regularisation,
    /// (s_Y, s_C).
    pub std_dev: [f64; 2],
    pub min_count: u64,
}

impl Default for DiscrepancySettings {
    fn default() -> Self {
        DiscrepancySettings {
            mode: DiscrepancyMode::NoisyOr,
            regularisation: Regularisation::Replace,
            std_dev: [16.0, 4.0],
            min_count: 20,
        }
    }
}

/// ln N(x; μ, s²).
pub(crate) fn ln_normal(x: f64, mu: f64, s2: f64) -> f64 {
    -(x - mu) * (x - mu) / (2.0 * s2) - 0.5 * (std::f64::consts::TAU * s2).ln()
}

/// ln N(x; μ, s²) per colour channel with the parts that do not depend on x worked out once
/// (a model's cell is scored at every candidate of a search): the same numbers as `ln_normal`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LnNormal3 {
    mean: [f64; 3],
    two_var: [f64; 3],
    half_ln: [f64; 3],
}

impl LnNormal3 {
    pub(crate) fn new(mean: [f64; 3], var: [f64; 3]) -> LnNormal3 {
        LnNormal3 {
            mean,
            two_var: var.map(|s2| 2.0 * s2),
            half_ln: var.map(|s2| 0.5 * (std::f64::consts::TAU * s2).ln()),
        }
    }

    /// ln N(x; μ, s²) of channel `ch`.
    pub(crate) fn at(&self, ch: usize, x: f64) -> f64 {
        let mu = self.mean[ch];
        -(x - mu) * (x - mu) / self.two_var[ch] - self.half_ln[ch]
    }
}

impl DiscrepancySettings {
    /// s² per channel of a predicted cell: the regularised variance of §10.2 (also the
    /// prediction's side of a model's score, §11.3).
    pub fn predicted_variance(&self, predicted: &CellStats) -> [f64; 3] {
        let r = [self.std_dev[0], self.std_dev[1], self.std_dev[1]];
        [0, 1, 2].map(|c| match self.regularisation {
            Regularisation::Replace => r[c] * r[c],
            Regularisation::Additive => predicted.var[c] + r[c] * r[c],
            Regularisation::Own => predicted.var[c],
        })
    }
}

/// The probability that the observed cell differs from the predicted one (§10.2).
pub fn change_probability(observed: &CellStats, predicted: &CellStats, settings: &DiscrepancySettings) -> f64 {
    let s2 = settings.predicted_variance(predicted);
    let ln_l = [0, 1, 2].map(|c| {
        let extra = if settings.mode == DiscrepancyMode::Dot { observed.var[c] } else { 0.0 };
        ln_normal(observed.mean[c], predicted.mean[c], s2[c] + extra)
    });
    let ln_u = UNIFORM.ln();
    match settings.mode {
        DiscrepancyMode::Point | DiscrepancyMode::Dot => 1.0 / (1.0 + (ln_l.iter().sum::<f64>() - 3.0 * ln_u).exp()),
        DiscrepancyMode::NoisyOr => {
            // p_c = U / (L_c + U) = 1 / (1 + exp(ln L_c − ln U)).
            let keep: f64 = ln_l.iter().map(|l| 1.0 - (1.0 / (1.0 + (l - ln_u).exp())).powi(2)).product();
            1.0 - keep
        }
    }
}

/// The background resampled onto `grid`: copied when the grids are the same; otherwise each
/// cell centre samples the background's mean and variance bilinearly, with n the smallest of
/// the four neighbours' (empty when one is empty or off the map).
pub fn resample(background: &StatsMap, grid: &GridSpec) -> StatsMap {
    let g = &background.grid;
    if g == grid {
        return background.clone();
    }
    let to_bg = g.anchor.inverse() * grid.anchor;
    let (bxc, byc) = g.centre_cell();
    let mut cells = Vec::with_capacity(grid.cells());
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let (x, y) = grid.cell_centre(i, j);
            let q = to_bg * Point3::new(x, y, 0.0);
            let (fx, fy) = (q.x / g.cell + bxc, q.y / g.cell + byc);
            let (i0, j0) = (fx.floor(), fy.floor());
            let (tx, ty) = (fx - i0, fy - j0);
            let at = |di: f64, dj: f64| -> Option<&CellStats> {
                let (a, b) = (i0 + di, j0 + dj);
                if a < 0.0 || b < 0.0 || a >= f64::from(g.nx) || b >= f64::from(g.ny) {
                    return None;
                }
                background.cells.get(g.index(a as u32, b as u32)).filter(|c| !c.is_empty())
            };
            let cell = match (at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)) {
                (Some(a), Some(b), Some(c), Some(d)) => {
                    let mix = |f: fn(&CellStats) -> [f64; 3]| {
                        let (fa, fb, fc, fd) = (f(a), f(b), f(c), f(d));
                        [0, 1, 2].map(|k| {
                            let lo = fa[k] + (fb[k] - fa[k]) * tx;
                            let hi = fc[k] + (fd[k] - fc[k]) * tx;
                            lo + (hi - lo) * ty
                        })
                    };
                    let var = mix(|c| c.var);
                    CellStats { n: a.n.min(b.n).min(c.n).min(d.n), mean: mix(|c| c.mean), var, raw_var: var }
                }
                _ => CellStats::EMPTY,
            };
            cells.push(cell);
        }
    }
    StatsMap { grid: grid.clone(), cells, height: None }
}

/// The separable Gaussian of σ = 2 cells, radius 6, normalised over its 13 taps.
fn kernel() -> [f64; 13] {
    let raw: [f64; 13] = std::array::from_fn(|k| (-((k as f64 - 6.0).powi(2)) / 8.0).exp());
    let sum: f64 = raw.iter().sum();
    raw.map(|v| v / sum)
}

/// D = G * m: the blur, zero outside the map, no renormalisation at the borders.
pub fn density(grid: &GridSpec, magnitude: &[f64]) -> Vec<f64> {
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    // A magnitude of another size is read as zero where it falls short.
    let m: Vec<f64> = (0..nx * ny).map(|k| magnitude.get(k).copied().unwrap_or(0.0)).collect();
    let rows = blur(&m, nx, ny, 1, nx);
    blur(&rows, nx, ny, nx, ny)
}

/// One pass of the 13-tap kernel along an axis of `len` cells whose neighbours are `stride`
/// apart in the row-major nx × ny values.
fn blur(values: &[f64], nx: usize, ny: usize, stride: usize, len: usize) -> Vec<f64> {
    let g = kernel();
    (0..nx * ny)
        .map(|k| {
            // Position along the axis: the column for rows (stride 1), the row for columns.
            let at = (k / stride) % len;
            g.iter()
                .enumerate()
                .filter_map(|(t, w)| {
                    let p = at as i64 + t as i64 - 6;
                    (p >= 0 && (p as usize) < len).then(|| w * values[k - at * stride + p as usize * stride])
                })
                .sum()
        })
        .collect()
}

/// The discrepancy between an observed and a predicted map on the same grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Discrepancy {
    pub grid: GridSpec,
    /// P per cell (0 for invalid cells).
    pub magnitude: Vec<f64>,
    /// Both maps have n ≥ n_min there.
    pub valid: Vec<bool>,
    pub density: Vec<f64>,
}

impl Discrepancy {
    /// Cells with D > t.
    pub fn count_above(&self, t: f64) -> usize {
        self.density.iter().filter(|d| **d > t).count()
    }

    /// Σ D.
    pub fn total(&self) -> f64 {
        self.density.iter().sum()
    }
}

/// Magnitude, validity and density of `observed` against `predicted`.
pub fn discrepancy(observed: &StatsMap, predicted: &StatsMap, settings: &DiscrepancySettings) -> Result<Discrepancy> {
    if observed.grid.nx != predicted.grid.nx
        || observed.grid.ny != predicted.grid.ny
        || observed.cells.len() != observed.grid.cells()
        || predicted.cells.len() != predicted.grid.cells()
    {
        return Err(VisionError::InvalidArgument("the predicted map is on another grid".into()));
    }
    let valid: Vec<bool> = observed
        .cells
        .iter()
        .zip(&predicted.cells)
        .map(|(o, p)| o.n >= settings.min_count && p.n >= settings.min_count)
        .collect();
    let magnitude: Vec<f64> = observed
        .cells
        .iter()
        .zip(&predicted.cells)
        .zip(&valid)
        .map(|((o, p), v)| if *v { change_probability(o, p, settings) } else { 0.0 })
        .collect();
    let density = density(&observed.grid, &magnitude);
    Ok(Discrepancy { grid: observed.grid.clone(), magnitude, valid, density })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn cell(mean: [f64; 3], var: f64) -> CellStats {
        CellStats { n: 50, mean, var: [var; 3], raw_var: [var; 3] }
    }

    #[test]
    fn the_reference_values_of_section_10_2() {
        // §23 test 30.
        let mu = cell([128.0; 3], 10.0);
        let point = DiscrepancySettings { mode: DiscrepancyMode::Point, ..DiscrepancySettings::default() };
        let noisy = DiscrepancySettings::default();
        for (x, p, n) in [
            ([128.0, 128.0, 128.0], 0.000240262, 0.0211323),
            ([128.0, 128.0, 143.0], 0.213780, 0.957212),
            ([188.0, 128.0, 128.0], 0.213780, 0.988843),
        ] {
            let o = cell(x, 10.0);
            assert!((change_probability(&o, &mu, &point) - p).abs() < 1e-6, "{x:?} point");
            assert!((change_probability(&o, &mu, &noisy) - n).abs() < 1e-6, "{x:?} noisy-or");
        }
        let dot = DiscrepancySettings { mode: DiscrepancyMode::Dot, ..DiscrepancySettings::default() };
        let p = change_probability(&cell([128.0, 128.0, 143.0], 10.0), &mu, &dot);
        assert!((p - 0.0292568).abs() < 1e-6, "{p}");
    }

    #[test]
    fn the_density_of_one_cell() {
        // §23 test 31.
        let g = kernel();
        assert!((g[6] - 0.1996756275).abs() < 1e-10 && (g[5] - 0.1762131228).abs() < 1e-10);
        let grid = GridSpec::new(0.002, 51, 51, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let mut m = vec![0.0; grid.cells()];
        m[grid.index(25, 25)] = 1.0;
        let d = density(&grid, &m);
        assert!((d[grid.index(25, 25)] - 0.0398703562).abs() < 1e-9);
        assert!((d.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut m = vec![0.0; grid.cells()];
        m[grid.index(0, 0)] = 1.0;
        assert!((density(&grid, &m).iter().sum::<f64>() - 0.3598054028).abs() < 1e-9);
    }

    #[test]
    fn sparse_cells_are_invalid_with_magnitude_zero() {
        let grid = GridSpec::new(0.002, 1, 1, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let obs =
            StatsMap { grid: grid.clone(), cells: vec![CellStats { n: 5, ..cell([250.0; 3], 10.0) }], height: None };
        let pred = StatsMap { grid, cells: vec![cell([0.0; 3], 10.0)], height: None };
        let d = discrepancy(&obs, &pred, &DiscrepancySettings::default()).unwrap();
        assert_eq!((d.valid[0], d.magnitude[0]), (false, 0.0));
    }
}

#[cfg(test)]
mod ln_normal_tests {
    use super::*;

    #[test]
    fn the_worked_out_gaussian_gives_the_same_numbers_as_ln_normal() {
        let g = LnNormal3::new([10.0, 128.5, 250.0], [16.0, 0.37, 900.0]);
        for (ch, x) in [(0, 3.0), (1, 128.0), (2, 10.0), (0, 10.0)] {
            let (mu, s2) = ([10.0, 128.5, 250.0][ch], [16.0, 0.37, 900.0][ch]);
            assert_eq!(g.at(ch, x).to_bits(), ln_normal(x, mu, s2).to_bits());
        }
    }
}
