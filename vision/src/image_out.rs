//! The map images (vision.md §9): north-up top-down views nx wide and ny tall (PNG column i,
//! row ny − 1 − j), empty or unknown cells black: mean colour, variance, depth (colormap and
//! raw 16-bit), and ray counts. Each image is built in memory and written as PNG.

use crate::color::{colormap, ycc_to_rgb};
use crate::error::{Result, VisionError};
use crate::grid::{CellStats, GridSpec};
use image::{ImageBuffer, Luma, Rgb, RgbImage};
use std::path::Path;

/// An RGB image of the grid with `colour(cell index)` per cell (`None` is black).
fn map_image(grid: &GridSpec, colour: impl Fn(usize) -> Option<[u8; 3]>) -> RgbImage {
    let (nx, ny) = (grid.nx, grid.ny);
    ImageBuffer::from_fn(nx, ny, |col, row| {
        let j = ny - 1 - row;
        Rgb(colour(grid.index(col, j)).unwrap_or([0, 0, 0]))
    })
}

/// A grey image of the grid with `value(cell index)` per cell.
fn grey_image(grid: &GridSpec, value: impl Fn(usize) -> u8) -> ImageBuffer<Luma<u8>, Vec<u8>> {
    let (nx, ny) = (grid.nx, grid.ny);
    ImageBuffer::from_fn(nx, ny, |col, row| Luma([value(grid.index(col, ny - 1 - row))]))
}

/// Glare mask: grey 64 where pass 1 won, 255 where pass 2 won, black without a result.
pub fn glare_mask_image(grid: &GridSpec, winner: &[u8]) -> ImageBuffer<Luma<u8>, Vec<u8>> {
    grey_image(grid, |k| match winner.get(k) {
        Some(&crate::reflection::FIRST_PASS) => 64,
        Some(&crate::reflection::SECOND_PASS) => 255,
        _ => 0,
    })
}

/// Unobserved: 255 where unobserved, else 0.
pub fn unobserved_image(grid: &GridSpec, unobserved: &[bool]) -> ImageBuffer<Luma<u8>, Vec<u8>> {
    grey_image(grid, |k| if unobserved.get(k).copied().unwrap_or(false) { 255 } else { 0 })
}

/// Mean colour: each non-empty cell's (Y, Cb, Cr) mean shown through §4's inverse.
pub fn mean_image(grid: &GridSpec, cells: &[CellStats]) -> RgbImage {
    map_image(grid, |k| cells.get(k).filter(|c| !c.is_empty()).map(|c| ycc_to_rgb(c.mean)))
}

/// The variance position t of V = var_Y + var_Cb + var_Cr on the log scale from 3σ²_min to
/// 12288.
pub fn variance_t(v: f64, sigma2_min: f64) -> f64 {
    let lo = (3.0 * sigma2_min).log10();
    (v.log10() - lo) / (12288f64.log10() - lo)
}

/// Variance: V through the colormap.
pub fn variance_image(grid: &GridSpec, cells: &[CellStats], sigma2_min: f64) -> RgbImage {
    map_image(grid, |k| {
        cells.get(k).filter(|c| !c.is_empty()).map(|c| colormap(variance_t(c.var.iter().sum(), sigma2_min)))
    })
}

/// Depth: t = (h − lo)/(hi − lo) over the sweep's range (0.5 for a single plane); NaN is black.
pub fn depth_image(grid: &GridSpec, height: &[f32], lo: f64, hi: f64) -> RgbImage {
    map_image(grid, |k| {
        let h = f64::from(*height.get(k)?);
        if h.is_nan() {
            return None;
        }
        let t = if hi > lo { (h - lo) / (hi - lo) } else { 0.5 };
        Some(colormap(t))
    })
}

/// Raw depth: 16-bit grey round(10⁴·(h + 1)) clamped to 0..=65534; 65535 is unknown.
pub fn depth_raw_image(grid: &GridSpec, height: &[f32]) -> ImageBuffer<Luma<u16>, Vec<u16>> {
    let (nx, ny) = (grid.nx, grid.ny);
    ImageBuffer::from_fn(nx, ny, |col, row| {
        let h = height.get(grid.index(col, ny - 1 - row)).map_or(f64::NAN, |h| f64::from(*h));
        Luma([if h.is_nan() { 65535 } else { (1e4 * (h + 1.0)).round().clamp(0.0, 65534.0) as u16 }])
    })
}

/// Counts: t = log10(1 + n)/log10(1 + n_max).
pub fn counts_image(grid: &GridSpec, counts: &[u64]) -> RgbImage {
    let max = counts.iter().copied().max().unwrap_or(0);
    map_image(grid, |k| {
        let n = *counts.get(k)?;
        (n > 0).then(|| colormap(((1 + n) as f64).log10() / ((1 + max) as f64).log10()))
    })
}

/// Discrepancy density: 8-bit grey round(255·clamp(D, 0, 1)).
pub fn density_image(grid: &GridSpec, density: &[f64]) -> ImageBuffer<Luma<u8>, Vec<u8>> {
    grey_image(grid, |k| {
        let d = density.get(k).copied().unwrap_or(0.0);
        (255.0 * if d.is_nan() { 0.0 } else { d.clamp(0.0, 1.0) } + 0.5).floor() as u8
    })
}

/// A height map measured point by point (a raster of range readings): `rows[j][i]` is the
/// height at column i (west to east) of row j (south to north), drawn north up through the
/// colormap with t = (h − lo)/(hi − lo), NaN black; each reading is a square of `scale` pixels.
pub fn height_rows_image(rows: &[Vec<f64>], lo: f64, hi: f64, scale: u32) -> RgbImage {
    let ny = rows.len() as u32;
    let nx = rows.iter().map(Vec::len).max().unwrap_or(0) as u32;
    ImageBuffer::from_fn(nx * scale, ny * scale, |x, y| {
        let (i, j) = ((x / scale) as usize, (ny - 1 - y / scale) as usize);
        let h = rows[j].get(i).copied().unwrap_or(f64::NAN);
        Rgb(if h.is_nan() { [0, 0, 0] } else { colormap((h - lo) / (hi - lo)) })
    })
}

/// Writes an image as PNG, naming the file in the error.
pub fn save_png<P, C>(image: &ImageBuffer<P, C>, path: &Path) -> Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    image.save_with_format(path, image::ImageFormat::Png).map_err(|e| VisionError::io(path, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn grid(nx: u64, ny: u64) -> GridSpec {
        GridSpec::new(0.002, nx, ny, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap()
    }

    #[test]
    fn maps_are_north_up() {
        // §23 test 44: a bright cell at (nx − 1, ny − 1) is the top-right pixel.
        let g = grid(5, 3);
        let mut cells = vec![CellStats::EMPTY; g.cells()];
        cells[g.index(4, 2)] = CellStats { n: 30, mean: [255.0, 128.0, 128.0], var: [10.0; 3], raw_var: [0.0; 3] };
        let img = mean_image(&g, &cells);
        assert_eq!(img.dimensions(), (5, 3));
        assert_eq!(img.get_pixel(4, 0).0, [255, 255, 255]);
        assert_eq!(img.get_pixel(0, 2).0, [0, 0, 0]);
        assert_eq!(img.pixels().filter(|p| p.0 != [0, 0, 0]).count(), 1);
    }

    #[test]
    fn variance_depth_and_count_scales() {
        assert!((variance_t(300.0, 10.0) - 0.3828).abs() < 1e-4);
        let g = grid(3, 1);
        let d = depth_image(&g, &[0.0, f32::NAN, 0.12], 0.0, 0.12);
        assert_eq!(
            [d.get_pixel(0, 0).0, d.get_pixel(1, 0).0, d.get_pixel(2, 0).0],
            [[68, 1, 84], [0, 0, 0], [253, 231, 37]]
        );
        let one = depth_image(&g, &[0.05, 0.05, 0.05], 0.05, 0.05);
        assert_eq!(one.get_pixel(0, 0).0, [33, 145, 140], "a single plane is t = 0.5");
        let raw = depth_raw_image(&g, &[0.0, f32::NAN, -2.0]);
        assert_eq!([raw.get_pixel(0, 0).0[0], raw.get_pixel(1, 0).0[0], raw.get_pixel(2, 0).0[0]], [10000, 65535, 0]);
        let c = counts_image(&g, &[0, 9, 99]);
        assert_eq!([c.get_pixel(0, 0).0, c.get_pixel(2, 0).0], [[0, 0, 0], [253, 231, 37]]);
        assert_eq!(c.get_pixel(1, 0).0, colormap(0.5));
    }
}
