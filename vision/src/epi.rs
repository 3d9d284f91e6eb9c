//! Epipolar-plane images and light slabs (vision.md §16): rows of frames stacked in time order,
//! and the rays through map cells binned by their slopes, where a point at height h_p on the
//! plane h traces a line of slope h − h_p (vertical when in focus).

use crate::camera::{FocalSurface, RayGeometry};
use crate::color::ycc_to_rgb;
use crate::error::{Result, VisionError};
use crate::grid::GridSpec;
use crate::render::{select_frames, Aperture, RenderSettings};
use crate::stream::Stream;
use image::{Rgb, RgbImage};

/// The image EPI of row `v`: one output row per selected frame (time order), the aperture's
/// columns of row v (masked pixels black).
pub fn image_epi(stream: &Stream, v: u32, settings: &RenderSettings) -> Result<RgbImage> {
    if stream.is_empty() {
        return Err(VisionError::EmptyStream);
    }
    let frames = select_frames(stream.len(), settings.stride, settings.cap);
    let first = &stream.frames[frames[0]];
    let cam = stream.cameras.get(&first.camera).ok_or(VisionError::EmptyStream)?;
    let ap = Aperture::new(cam, settings).ok_or_else(|| VisionError::InvalidArgument("an empty aperture".into()))?;
    if v >= cam.height {
        return Err(VisionError::InvalidArgument(format!("row {v} is outside the {}-row image", cam.height)));
    }
    let width = ap.cols.1 - ap.cols.0 + 1;
    let mut out = RgbImage::new(width, frames.len() as u32);
    for (row, &k) in frames.iter().enumerate() {
        let f = &stream.frames[k];
        let Some(c) = stream.cameras.get(&f.camera) else { continue };
        let runs = ap.runs(v, stream.masks.get(&f.camera));
        for (a, b) in runs {
            for u in a..b {
                let Some(i) = f.window(c).offset(u, v) else { continue };
                let ycc = [f.ycc[i], f.ycc[i + 1], f.ycc[i + 2]].map(f64::from);
                out.put_pixel(u - ap.cols.0, row as u32, Rgb(ycc_to_rgb(ycc)));
            }
        }
    }
    Ok(out)
}

/// Integer sums per (cell, bin, bin): n and the three channel sums.
struct Bins {
    bins: usize,
    sums: Vec<[u64; 4]>,
}

/// s_max of a camera's aperture: max(μx·max|â|, μy·max|b̂|).
fn slope_range(cam: &crate::camera::CameraModel, ap: &Aperture, ahat: &[f64], bhat: &[f64]) -> f64 {
    let a = (ap.cols.0..=ap.cols.1).map(|u| ahat[u as usize].abs()).fold(0.0, f64::max);
    let b = (ap.rows.0..=ap.rows.1).map(|v| bhat[v as usize].abs()).fold(0.0, f64::max);
    (cam.mu[0] * a).max(cam.mu[1] * b)
}

fn bin_of(s: f64, s_max: f64, bins: usize) -> usize {
    (((s + s_max) / (2.0 * s_max) * bins as f64).floor().max(0.0) as usize).min(bins - 1)
}

/// What to bin: the plane, the bins per slope axis, and whether both slopes are binned.
struct Binning {
    h: f64,
    bins: usize,
    two_d: bool,
}

/// Casts every usable ray of the selected frames onto the plane h and bins, for each cell that
/// `keep` selects (its slot index of `slots`), the ray's (s_x, s_y) bins.
fn accumulate(
    stream: &Stream,
    grid: &GridSpec,
    binning: Binning,
    settings: &RenderSettings,
    slots: usize,
    keep: &dyn Fn(u32, u32) -> Option<usize>,
) -> Result<Bins> {
    let Binning { h, bins, two_d } = binning;
    if stream.is_empty() {
        return Err(VisionError::EmptyStream);
    }
    if bins == 0 || bins > 4096 {
        return Err(VisionError::InvalidArgument(format!("{bins} bins: 1..=4096")));
    }
    let per = if two_d { bins * bins } else { bins };
    let mut out = Bins { bins, sums: vec![[0; 4]; slots * per] };
    let to_map = grid.anchor.inverse();
    // Per camera, once: the aperture, the undistortion tables and the slope range.
    let mut per_camera = std::collections::BTreeMap::new();
    for (id, cam) in &stream.cameras {
        if let Some(ap) = Aperture::new(cam, settings) {
            let (ahat, bhat) = cam.tables();
            let s_max = slope_range(cam, &ap, &ahat, &bhat);
            per_camera.insert(id.clone(), (ap, ahat, bhat, s_max));
        }
    }
    for &k in &select_frames(stream.len(), settings.stride, settings.cap) {
        let f = &stream.frames[k];
        let (Some(cam), Some((ap, ahat, bhat, s_max))) = (stream.cameras.get(&f.camera), per_camera.get(&f.camera))
        else {
            continue;
        };
        let (ap, s_max) = (*ap, *s_max);
        let g = RayGeometry::new(cam, &(to_map * f.pose));
        if g.origin.z <= h || g.tilt() > settings.max_tilt {
            continue;
        }
        for v in ap.rows.0..=ap.rows.1 {
            for (a, b) in ap.runs(v, stream.masks.get(&f.camera)) {
                for u in a..b {
                    let Some(p) = f.window(cam).offset(u, v) else { continue };
                    let Some(([x, y], _)) = g.hit(FocalSurface::Height(h), ahat[u as usize], bhat[v as usize]) else {
                        continue;
                    };
                    let Some((i, j)) = grid.cell_of(x, y) else { continue };
                    let Some(slot) = keep(i, j) else { continue };
                    let dz = g.origin.z - h;
                    let (sx, sy) = ((g.origin.x - x) / dz, (g.origin.y - y) / dz);
                    let (bx, by) = (bin_of(sx, s_max, bins), bin_of(sy, s_max, bins));
                    let idx = slot * per + if two_d { bx + bins * by } else { bx };
                    let e = &mut out.sums[idx];
                    e[0] += 1;
                    for c in 0..3 {
                        e[1 + c] += u64::from(f.ycc[p + c]);
                    }
                }
            }
        }
    }
    Ok(out)
}

fn mean_rgb(e: &[u64; 4]) -> [u8; 3] {
    if e[0] == 0 {
        return [0, 0, 0];
    }
    let n = e[0] as f64;
    ycc_to_rgb([e[1] as f64 / n, e[2] as f64 / n, e[3] as f64 / n])
}

/// The focal-plane EPI of map row j on the plane h: nx wide, `bins` tall; pixel (i, B − 1 − b)
/// is the mean of the rays through cell (i, j) with s_x in bin b.
pub fn focal_plane_epi(
    stream: &Stream,
    grid: &GridSpec,
    j: u32,
    h: f64,
    bins: usize,
    settings: &RenderSettings,
) -> Result<RgbImage> {
    if j >= grid.ny {
        return Err(VisionError::InvalidArgument(format!("map row {j} is outside the {}-row grid", grid.ny)));
    }
    let binning = Binning { h, bins, two_d: false };
    let acc = accumulate(stream, grid, binning, settings, grid.nx as usize, &|i, jj| (jj == j).then_some(i as usize))?;
    let mut out = RgbImage::new(grid.nx, bins as u32);
    for i in 0..grid.nx as usize {
        for b in 0..bins {
            out.put_pixel(i as u32, (bins - 1 - b) as u32, Rgb(mean_rgb(&acc.sums[i * bins + b])));
        }
    }
    Ok(out)
}

/// The light slab of the cells i0..=i1 × j0..=j1 on the plane h: each cell a B × B image of the
/// mean colour per (s_x, s_y) bin (columns s_x, rows B − 1 − s_y bin), laid out north-up.
pub fn light_slab(
    stream: &Stream,
    grid: &GridSpec,
    cells: (u32, u32, u32, u32),
    h: f64,
    bins: usize,
    settings: &RenderSettings,
    memory_limit: u64,
) -> Result<RgbImage> {
    let (i0, i1, j0, j1) = cells;
    if i0 > i1 || j0 > j1 || i1 >= grid.nx || j1 >= grid.ny {
        return Err(VisionError::InvalidArgument(format!(
            "cells {i0}..={i1} × {j0}..={j1} are not a rectangle on the grid"
        )));
    }
    let (cx, cy) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    let bytes = (cx * cy * bins * bins) as u64 * 32;
    if bytes > memory_limit {
        return Err(VisionError::MemoryLimit { bytes, limit: memory_limit });
    }
    let keep =
        |i: u32, j: u32| (i >= i0 && i <= i1 && j >= j0 && j <= j1).then(|| (i - i0) as usize + cx * (j - j0) as usize);
    let acc = accumulate(stream, grid, Binning { h, bins, two_d: true }, settings, cx * cy, &keep)?;
    let b = acc.bins;
    let mut out = RgbImage::new((cx * b) as u32, (cy * b) as u32);
    for cj in 0..cy {
        for ci in 0..cx {
            for by in 0..b {
                for bx in 0..b {
                    let e = &acc.sums[(ci + cx * cj) * b * b + bx + b * by];
                    let (px, py) = (ci * b + bx, (cy - 1 - cj) * b + (b - 1 - by));
                    out.put_pixel(px as u32, py as u32, Rgb(mean_rgb(e)));
                }
            }
        }
    }
    Ok(out)
}
