//! The map grid and its accumulators (vision.md §6): `GridSpec` (odd sizes, anchored in the base
//! frame, checked against the limits before any allocation), `SumsMap` (exact integer sums per
//! cell), the cell statistics computed from them on demand, and (in `file`) map files.

mod file;

pub use file::{MapFile, ModelExtras};

use crate::camera::Iso3;
use crate::error::{finite, Result, VisionError};
use nalgebra::{Translation3, UnitQuaternion};

/// 2 GiB: the default memory limit (§18.4).
pub const DEFAULT_MEMORY_LIMIT: u64 = 2 << 30;

/// Bytes per cell of a worker's working accumulator (`[u32; 8]`) and of the totals (`[u64; 8]`).
pub const WORKING_CELL_BYTES: u64 = 32;
pub const TOTAL_CELL_BYTES: u64 = 64;

/// A metric grid of nx × ny square cells (both odd), centred on the anchor T_BM.
#[derive(Clone, Debug, PartialEq)]
pub struct GridSpec {
    pub cell: f64,
    pub nx: u32,
    pub ny: u32,
    pub anchor: Iso3,
}

/// n rounded up to the next odd number.
pub fn odd_up(n: u32) -> u32 {
    if n.is_multiple_of(2) {
        n.saturating_add(1)
    } else {
        n
    }
}

impl GridSpec {
    /// A grid of `cell` metres, nx × ny cells (odd), at `anchor`. Checked against the limits
    /// (including the bytes a render with `workers` workers would need) before anything is
    /// allocated.
    pub fn new(cell: f64, nx: u64, ny: u64, anchor: Iso3, workers: u64, memory_limit: u64) -> Result<GridSpec> {
        finite("the cell size", cell)?;
        if !(1e-4..=1.0).contains(&cell) {
            return Err(VisionError::InvalidArgument(format!("the cell size {cell} m is outside [1e-4, 1] m")));
        }
        if nx.is_multiple_of(2) || ny.is_multiple_of(2) {
            return Err(VisionError::InvalidArgument(format!("grid sizes must be odd, not {nx} × {ny}")));
        }
        let cells = nx.saturating_mul(ny);
        let bytes = cells.saturating_mul(WORKING_CELL_BYTES.saturating_mul(workers.max(1)) + TOTAL_CELL_BYTES);
        if nx > 16385 || ny > 16385 || cells > 1 << 24 || bytes > memory_limit {
            return Err(VisionError::GridTooLarge { cells, bytes, limit: memory_limit });
        }
        let t = anchor.translation.vector;
        if !t.iter().chain(anchor.rotation.coords.iter()).all(|v| v.is_finite()) {
            return Err(VisionError::InvalidArgument("the grid anchor is not a finite pose".into()));
        }
        Ok(GridSpec { cell, nx: nx as u32, ny: ny as u32, anchor })
    }

    /// The number of cells along an extent: max(1, round(E / cell)), made odd.
    pub fn cells_for_extent(extent: f64, cell: f64) -> Result<u64> {
        finite("the extent", extent)?;
        finite("the cell size", cell)?;
        if !(extent > 0.0 && cell > 0.0) {
            return Err(VisionError::InvalidArgument(format!(
                "a grid needs a positive extent and cell size, not {extent} and {cell}"
            )));
        }
        let n = (extent / cell).round().max(1.0);
        if n > 1e15 {
            return Ok(u64::MAX);
        }
        let n = n as u64;
        Ok(if n.is_multiple_of(2) { n + 1 } else { n })
    }

    /// A grid covering `extent` (x, y) metres with cells of `cell`, anchored at `(cx, cy, table_z)`
    /// with yaw 0.
    pub fn from_extent(
        cell: f64,
        extent: [f64; 2],
        centre: [f64; 3],
        workers: u64,
        memory_limit: u64,
    ) -> Result<GridSpec> {
        for (what, v) in [("cx", centre[0]), ("cy", centre[1]), ("the table height", centre[2])] {
            finite(what, v)?;
        }
        let (nx, ny) = (Self::cells_for_extent(extent[0], cell)?, Self::cells_for_extent(extent[1], cell)?);
        let anchor = Iso3::from_parts(Translation3::new(centre[0], centre[1], centre[2]), UnitQuaternion::identity());
        GridSpec::new(cell, nx, ny, anchor, workers, memory_limit)
    }

    /// The default grid: 2 mm, 251 × 251, at (0, 0, table_z).
    pub fn default_at(table_z: f64) -> GridSpec {
        let anchor = Iso3::from_parts(Translation3::new(0.0, 0.0, table_z), UnitQuaternion::identity());
        GridSpec { cell: 0.002, nx: 251, ny: 251, anchor }
    }

    pub fn cells(&self) -> usize {
        self.nx as usize * self.ny as usize
    }

    /// (x_c, y_c): the centre cell.
    pub fn centre_cell(&self) -> (f64, f64) {
        (f64::from((self.nx - 1) / 2), f64::from((self.ny - 1) / 2))
    }

    /// The cell (i, j) of a map-frame point, if it lies on the grid (nearest centre, ties up).
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(u32, u32)> {
        let (xc, yc) = self.centre_cell();
        let i = (x / self.cell + xc + 0.5).floor();
        let j = (y / self.cell + yc + 0.5).floor();
        (i >= 0.0 && j >= 0.0 && i < f64::from(self.nx) && j < f64::from(self.ny)).then_some((i as u32, j as u32))
    }

    /// The map-frame centre of cell (i, j).
    pub fn cell_centre(&self, i: u32, j: u32) -> (f64, f64) {
        let (xc, yc) = self.centre_cell();
        ((f64::from(i) - xc) * self.cell, (f64::from(j) - yc) * self.cell)
    }

    /// The linear index i + nx·j.
    pub fn index(&self, i: u32, j: u32) -> usize {
        i as usize + self.nx as usize * j as usize
    }
}

/// Slot order of the accumulators: n, S_Y, S_Cb, S_Cr, Q_Y, Q_Cb, Q_Cr, 0.
pub type Sums = [u64; 8];

/// Exact per-cell sums on a grid, with an optional height layer (metres above the table).
#[derive(Clone, Debug, PartialEq)]
pub struct SumsMap {
    pub grid: GridSpec,
    pub sums: Vec<Sums>,
    pub height: Option<Vec<f32>>,
}

impl SumsMap {
    pub fn new(grid: GridSpec) -> SumsMap {
        let n = grid.cells();
        SumsMap { grid, sums: vec![[0; 8]; n], height: None }
    }

    /// Slot-wise integer addition of another map's sums (same grid size).
    pub fn add(&mut self, other: &[Sums]) {
        for (a, b) in self.sums.iter_mut().zip(other) {
            for k in 0..7 {
                a[k] += b[k];
            }
        }
    }

    pub fn total_rays(&self) -> u64 {
        self.sums.iter().map(|s| s[0]).sum()
    }

    /// The statistics of cell (i, j).
    pub fn stats(&self, i: u32, j: u32, sigma2_min: f64) -> CellStats {
        CellStats::from_sums(&self.sums[self.grid.index(i, j)], sigma2_min)
    }
}

/// Finished per-cell statistics on a grid (predicted, marginal and model maps), with an optional
/// height layer.
#[derive(Clone, Debug, PartialEq)]
pub struct StatsMap {
    pub grid: GridSpec,
    pub cells: Vec<CellStats>,
    pub height: Option<Vec<f32>>,
}

impl StatsMap {
    /// The statistics of every cell of a sums map.
    pub fn from_sums(map: &SumsMap, sigma2_min: f64) -> StatsMap {
        StatsMap {
            grid: map.grid.clone(),
            cells: map.sums.iter().map(|s| CellStats::from_sums(s, sigma2_min)).collect(),
            height: map.height.clone(),
        }
    }
}

/// A cell's Gaussian per channel (§6.3); `var` is floored at σ²_min.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellStats {
    pub n: u64,
    pub mean: [f64; 3],
    pub var: [f64; 3],
    /// (n·Q − S²)/n² before the floor.
    pub raw_var: [f64; 3],
}

impl CellStats {
    /// mean = S/n; raw variance (n·Q − S²)/n² with the numerator exact in u128; an empty cell
    /// has mean and variance NaN.
    pub fn from_sums(s: &Sums, sigma2_min: f64) -> CellStats {
        let n = s[0];
        if n == 0 {
            return CellStats { n, mean: [f64::NAN; 3], var: [f64::NAN; 3], raw_var: [f64::NAN; 3] };
        }
        let nf = n as f64;
        let mut mean = [0.0; 3];
        let mut raw = [0.0; 3];
        for c in 0..3 {
            let (sum, sq) = (u128::from(s[1 + c]), u128::from(s[4 + c]));
            mean[c] = s[1 + c] as f64 / nf;
            // n·Q ≥ S² for any set of values (Cauchy–Schwarz), so this never underflows.
            let num = (u128::from(n) * sq).saturating_sub(sum * sum);
            raw[c] = num as f64 / (nf * nf);
        }
        CellStats { n, mean, var: raw.map(|r| r.max(sigma2_min)), raw_var: raw }
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// An empty cell.
    pub const EMPTY: CellStats = CellStats { n: 0, mean: [f64::NAN; 3], var: [f64::NAN; 3], raw_var: [f64::NAN; 3] };
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn sums_of(values: &[u64]) -> Sums {
        let mut s = [0u64; 8];
        for &v in values {
            s[0] += 1;
            s[1] += v;
            s[4] += v * v;
        }
        s
    }

    #[test]
    fn statistics_of_section_23_test_10() {
        let c = CellStats::from_sums(&sums_of(&[10, 20, 30, 40]), 10.0);
        assert_eq!((c.mean[0], c.var[0]), (25.0, 125.0));
        let c = CellStats::from_sums(&sums_of(&[100, 100]), 10.0);
        assert_eq!((c.raw_var[0], c.var[0]), (0.0, 10.0));
        let n = 1_000_000u64;
        let s = [n, 255 * n, 0, 0, 65025 * n, 0, 0, 0];
        let c = CellStats::from_sums(&s, 10.0);
        assert_eq!((c.mean[0], c.raw_var[0], c.var[0]), (255.0, 0.0, 10.0));
        assert!(CellStats::from_sums(&[0; 8], 10.0).is_empty());
    }

    #[test]
    fn grid_sizing_of_section_23_test_8() {
        assert_eq!(GridSpec::cells_for_extent(0.5, 0.002), Ok(251));
        assert_eq!(GridSpec::cells_for_extent(0.3, 0.0025), Ok(121));
        assert_eq!(GridSpec::cells_for_extent(0.001, 0.002), Ok(1));
        assert_eq!(odd_up(100), 101);
    }

    #[test]
    fn absurd_grids_are_refused_before_allocating() {
        let e = GridSpec::from_extent(1e-4, [100.0, 100.0], [0.0; 3], 2, DEFAULT_MEMORY_LIMIT).unwrap_err();
        match &e {
            VisionError::GridTooLarge { cells, limit, .. } => {
                assert_eq!((*cells, *limit), (1_000_002_000_001, 2 << 30))
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("1000002000001"), "{e}");
        assert!(matches!(
            GridSpec::from_extent(0.0, [0.5, 0.5], [0.0; 3], 2, DEFAULT_MEMORY_LIMIT),
            Err(VisionError::InvalidArgument(_))
        ));
        assert!(matches!(
            GridSpec::from_extent(0.002, [f64::NAN, 0.5], [0.0; 3], 2, DEFAULT_MEMORY_LIMIT),
            Err(VisionError::InvalidArgument(_))
        ));
        let g = GridSpec::from_extent(0.002, [0.5, 0.5], [0.0; 3], 2, DEFAULT_MEMORY_LIMIT).unwrap();
        assert_eq!((g.nx, g.ny), (251, 251));
    }

    #[test]
    fn cells_are_nearest_centre_with_ties_up() {
        let g = GridSpec::default_at(0.0);
        assert_eq!(g.cell_of(0.0, 0.0), Some((125, 125)));
        assert_eq!(g.cell_of(0.001, -0.001), Some((126, 125)));
        assert_eq!(g.cell_of(-0.03815, 0.01144), Some((106, 131)));
        assert_eq!(g.cell_of(1.0, 0.0), None);
        assert_eq!(g.cell_centre(126, 124), (0.002, -0.002));
    }
}
