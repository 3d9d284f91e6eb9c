//! Object models and localization (vision.md §11): capturing a discrepant crop as a model,
//! the pose convention, candidate search by correlating rotated model densities with the
//! scene's discrepancy density, scoring by the log-likelihood ratio of model against prediction,
//! parabolic refinement, classification, composition of predicted objects, and greedy inference.

use crate::discrepancy::{change_probability, ln_normal, DiscrepancySettings, LnNormal3};
use crate::error::{Result, VisionError};
use crate::grid::{CellStats, GridSpec, StatsMap};
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use std::f64::consts::TAU;
use std::sync::Arc;

/// A model: a crop of an observed map, its support weights (the crop of the discrepancy
/// density), and where its centre cell was in the map when it was captured.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectModel {
    pub name: String,
    /// The crop, on a grid of the crop's size (its anchor is the capture anchor).
    pub map: StatsMap,
    pub density: Vec<f64>,
    /// (x, y, θ) of the crop's centre cell in the map frame at capture.
    pub capture_pose: [f64; 3],
}

/// The options of §11 (defaults of §18.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSettings {
    /// τ_s: support threshold on the density.
    pub support_threshold: f64,
    pub orientations: usize,
    /// D: candidates scored.
    pub search_depth: usize,
    pub min_coverage: f64,
    pub refine: bool,
    /// 0 ranks by correlation only, 1 by the score.
    pub classification_mode: u8,
    pub min_count: u64,
    pub sigma2_min: f64,
    /// Width in cells of the ring just outside a model's support where the model says its
    /// object is not (the surround it was captured with); 0 scores the support alone (§11.3).
    pub surround: u32,
    /// How many hypotheses refinement starts from: the best-scored candidate of each of this
    /// many orientations (best first); the best refined pose wins. 1 refines the best candidate
    /// alone (§11.3 step 6). More finds a sharp peak between two grid orientations that a broad
    /// hump elsewhere outscores on the grid.
    pub refine_candidates: usize,
    /// σ_h (metres) of the height term (`HeightTerm`), for models and photographs that carry
    /// heights (ML-depth maps, §8.2); 0 scores colour alone (§11.3).
    pub height_sigma: f64,
}

impl Default for ModelSettings {
    fn default() -> Self {
        ModelSettings {
            support_threshold: 0.5,
            orientations: 37,
            search_depth: 3000,
            min_coverage: 0.5,
            refine: true,
            classification_mode: 1,
            min_count: 20,
            sigma2_min: 10.0,
            surround: 0,
            refine_candidates: 1,
            height_sigma: 0.0,
        }
    }
}

/// A scored pose (x, y, θ) in the map frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Located {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub score: f64,
}

impl Located {
    pub const NONE: Located = Located { x: 0.0, y: 0.0, theta: 0.0, score: f64::NEG_INFINITY };
}

/// The observed and predicted maps (and a density, when given) hold one value per cell of the
/// observed grid.
fn scene_consistent(observed: &StatsMap, predicted: &StatsMap, density: Option<&[f64]>) -> bool {
    let n = observed.grid.cells();
    observed.cells.len() == n && predicted.cells.len() == n && density.is_none_or(|d| d.len() == n)
}

impl ObjectModel {
    /// The object it is a configuration of: its name before any `#k` (§11.1).
    pub fn label(&self) -> &str {
        self.name.split('#').next().unwrap_or_default()
    }

    /// Its crop, support weights and grid agree in size.
    fn consistent(&self) -> bool {
        self.density.len() == self.map.cells.len() && self.map.cells.len() == self.map.grid.cells()
    }
}

/// Captures the support {D > τ_s, predicted n > 0}, padded by 5 cm, clipped, made odd (§11.1).
pub fn capture(
    name: &str,
    observed: &StatsMap,
    predicted: &StatsMap,
    density: &[f64],
    settings: &ModelSettings,
) -> Result<ObjectModel> {
    let g = &observed.grid;
    if !scene_consistent(observed, predicted, Some(density)) {
        return Err(VisionError::InvalidArgument("the maps of a capture must share one grid".into()));
    }
    let (nx, ny) = (g.nx as i64, g.ny as i64);
    let mut bbox: Option<(i64, i64, i64, i64)> = None;
    for j in 0..ny {
        for i in 0..nx {
            let k = (i + nx * j) as usize;
            if density[k] > settings.support_threshold && predicted.cells[k].n > 0 {
                bbox = Some(match bbox {
                    None => (i, i, j, j),
                    Some((a, b, c, d)) => (a.min(i), b.max(i), c.min(j), d.max(j)),
                });
            }
        }
    }
    let Some((i0, i1, j0, j1)) = bbox else { return Err(VisionError::NoDiscrepancy) };
    let pad = (0.05 / g.cell).ceil() as i64;
    let odd = |lo: i64, hi: i64, n: i64| {
        let (mut lo, mut hi) = ((lo - pad).max(0), (hi + pad).min(n - 1));
        if (hi - lo + 1) % 2 == 0 {
            if hi < n - 1 {
                hi += 1;
            } else if lo > 0 {
                lo -= 1;
            }
        }
        (lo, hi)
    };
    let ((i0, i1), (j0, j1)) = (odd(i0, i1, nx), odd(j0, j1, ny));
    let (w, h) = ((i1 - i0 + 1) as u64, (j1 - j0 + 1) as u64);
    let crop_grid = GridSpec::new(g.cell, w, h, g.anchor, 1, u64::MAX)?;
    let mut cells = Vec::with_capacity((w * h) as usize);
    let mut dens = Vec::with_capacity((w * h) as usize);
    for j in j0..=j1 {
        for i in i0..=i1 {
            let k = (i + nx * j) as usize;
            cells.push(observed.cells[k]);
            dens.push(density[k]);
        }
    }
    let (cx, cy) = g.cell_centre(((i0 + i1) / 2) as u32, ((j0 + j1) / 2) as u32);
    let height = observed.height.as_ref().map(|layer| {
        (j0..=j1).flat_map(|j| (i0..=i1).map(move |i| (i, j))).map(|(i, j)| layer[(i + nx * j) as usize]).collect()
    });
    Ok(ObjectModel {
        name: name.to_string(),
        map: StatsMap { grid: crop_grid, cells, height },
        density: dens,
        capture_pose: [cx, cy, 0.0],
    })
}

/// Bilinear sampling of a model at a model-frame point (metres): the four neighbour indices
/// and weights, or `None` off the model.
fn neighbours(m: &ObjectModel, qx: f64, qy: f64) -> Option<[(usize, f64); 4]> {
    let g = &m.map.grid;
    let (ac, bc) = g.centre_cell();
    let (fa, fb) = (qx / g.cell + ac, qy / g.cell + bc);
    let (a0, b0) = (fa.floor(), fb.floor());
    if a0 < 0.0 || b0 < 0.0 || a0 + 1.0 >= f64::from(g.nx) || b0 + 1.0 >= f64::from(g.ny) {
        return None;
    }
    let (ta, tb) = (fa - a0, fb - b0);
    let (a, b) = (a0 as u32, b0 as u32);
    Some([
        (g.index(a, b), (1.0 - ta) * (1.0 - tb)),
        (g.index(a + 1, b), ta * (1.0 - tb)),
        (g.index(a, b + 1), (1.0 - ta) * tb),
        (g.index(a + 1, b + 1), ta * tb),
    ])
}

/// The bilinear mix of one value per model cell over a point's four neighbours.
fn mix(nb: &[(usize, f64); 4], values: &[f64]) -> f64 {
    nb.iter().map(|(k, w)| w * values[*k]).sum()
}

fn support_at(m: &ObjectModel, qx: f64, qy: f64) -> f64 {
    neighbours(m, qx, qy).map_or(0.0, |nb| mix(&nb, &m.density))
}

/// The model's bilinear mean and variance at q when all four neighbours have n ≥ `min_n`.
fn sample(m: &ObjectModel, qx: f64, qy: f64, min_n: u64) -> Option<(CellStats, u64)> {
    let nb = neighbours(m, qx, qy)?;
    if nb.iter().any(|(k, _)| m.map.cells[*k].n < min_n.max(1)) {
        return None;
    }
    let mut mean = [0.0; 3];
    let mut var = [0.0; 3];
    for (k, w) in nb {
        let c = &m.map.cells[k];
        for ch in 0..3 {
            mean[ch] += w * c.mean[ch];
            var[ch] += w * c.var[ch];
        }
    }
    let n = nb.iter().map(|(k, _)| m.map.cells[*k].n).min().unwrap_or(0);
    Some((CellStats { n, mean, var, raw_var: var }, n))
}

/// The model-frame point of map point (px, py) for the model at (x, y, θ): R(−θ)(p − (x, y)).
fn to_model(px: f64, py: f64, x: f64, y: f64, theta: f64) -> (f64, f64) {
    let (s, c) = theta.sin_cos();
    let (dx, dy) = (px - x, py - y);
    (c * dx + s * dy, -s * dx + c * dy)
}

/// The half-size (cells) of the square that holds the model rotated any way.
fn reach(m: &ObjectModel) -> i64 {
    let g = &m.map.grid;
    (std::f64::consts::SQRT_2 * f64::from(g.nx.max(g.ny)) / 2.0).ceil() as i64
}

/// The score of the model at (x, y, θ) (§11.3 step 4): Σ over supported, covered cells of
/// ln N(observed; model) − ln N(observed; predicted), less what the surround ring's occupied
/// cells cost (`ModelSettings::surround`); −∞ below the minimum coverage.
pub fn score(
    m: &ObjectModel,
    observed: &StatsMap,
    predicted: &StatsMap,
    [x, y, theta]: [f64; 3],
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> f64 {
    score_prepared(m, &Prepared::new(m, observed, settings), observed, predicted, [x, y, theta], settings, change)
}

/// What scoring derives once from a model and a photograph, whatever the pose: the model's
/// grown support (`grown_support`), its measured heights and the photograph's height term.
struct Prepared<'m> {
    grown: Option<Vec<f64>>,
    heights: Option<&'m [f32]>,
    height_term: Option<HeightTerm>,
}

impl<'m> Prepared<'m> {
    fn new(m: &'m ObjectModel, observed: &StatsMap, settings: &ModelSettings) -> Prepared<'m> {
        Prepared {
            grown: grown_support(m, settings.surround),
            heights: measured_heights(m, settings),
            height_term: HeightTerm::new(observed, settings),
        }
    }
}

/// `score` with what a search prepares once.
fn score_prepared(
    m: &ObjectModel,
    prep: &Prepared,
    observed: &StatsMap,
    predicted: &StatsMap,
    [x, y, theta]: [f64; 3],
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> f64 {
    let g = &observed.grid;
    if !scene_consistent(observed, predicted, None) || !m.consistent() || ![x, y, theta].iter().all(|v| v.is_finite()) {
        return f64::NEG_INFINITY;
    }
    let (xc, yc) = g.centre_cell();
    let r = reach(m);
    let (ci, cj) = ((x / g.cell + xc).round() as i64, (y / g.cell + yc).round() as i64);
    let rows = (cj - r).max(0)..=(cj + r).min(g.ny as i64 - 1);
    let (mut supported, mut ring) = (vec![], vec![]);
    for j in rows {
        for i in (ci - r).max(0)..=(ci + r).min(g.nx as i64 - 1) {
            let (px, py) = g.cell_centre(i as u32, j as u32);
            let (qx, qy) = to_model(px, py, x, y, theta);
            let k = (i + g.nx as i64 * j) as usize;
            match place(m, prep, qx, qy, settings) {
                Place::Support(gaussian, h) => supported.push((k, gaussian, h)),
                Place::Ring => ring.push(k),
                Place::Outside => {}
            }
        }
    }
    let terms = |k: usize| cell_terms(observed, predicted, k, settings, change);
    tally(supported.into_iter(), ring.into_iter(), observed, terms, settings, prep.height_term.as_ref())
}

/// Where a model-frame point falls for scoring.
enum Place {
    /// On the support, with the model's Gaussian there (variances floored at σ²_min) and its
    /// height there when the height term is on and all four neighbours know theirs.
    Support(LnNormal3, Option<f64>),
    /// In the surround ring: off the support, within `surround` cells of it.
    Ring,
    Outside,
}

fn place(m: &ObjectModel, prep: &Prepared, qx: f64, qy: f64, settings: &ModelSettings) -> Place {
    let Some(nb) = neighbours(m, qx, qy) else { return Place::Outside };
    if mix(&nb, &m.density) > settings.support_threshold {
        return match sample(m, qx, qy, settings.min_count) {
            Some((model, _)) => Place::Support(
                LnNormal3::new(model.mean, model.var.map(|v| v.max(settings.sigma2_min))),
                prep.heights.and_then(|layer| model_height(layer, &nb)),
            ),
            None => Place::Outside,
        };
    }
    match &prep.grown {
        Some(grown) if mix(&nb, grown) > settings.support_threshold => Place::Ring,
        _ => Place::Outside,
    }
}

/// The model's height layer when the height term is on and the layer was measured: a layer of
/// one height is the plane of a focused render (§7), which says nothing of the object's shape.
fn measured_heights<'m>(m: &'m ObjectModel, settings: &ModelSettings) -> Option<&'m [f32]> {
    let layer = m.map.height.as_deref().filter(|_| settings.height_sigma > 0.0)?;
    let mut known = layer.iter().filter(|h| h.is_finite());
    let first = known.next()?;
    known.any(|h| h != first).then_some(layer)
}

/// The bilinear height of a model's layer over a point's neighbours, when all four are known.
fn model_height(layer: &[f32], nb: &[(usize, f64); 4]) -> Option<f64> {
    let mut h = 0.0;
    for (k, w) in nb {
        let v = f64::from(*layer.get(*k)?);
        if !v.is_finite() {
            return None;
        }
        h += w * v;
    }
    Some(h)
}

/// The model's support density grown by `cells` (each cell the largest density within that
/// many cells of it), whose points over τ_s off the support are the surround ring; `None` for 0.
fn grown_support(m: &ObjectModel, cells: u32) -> Option<Vec<f64>> {
    if cells == 0 {
        return None;
    }
    let (nx, ny) = (i64::from(m.map.grid.nx), i64::from(m.map.grid.ny));
    let r = i64::from(cells);
    let disk: Vec<(i64, i64)> = (-r..=r)
        .flat_map(|dj| (-r..=r).map(move |di| (di, dj)))
        .filter(|(di, dj)| di * di + dj * dj <= r * r)
        .collect();
    Some(
        (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                disk.iter()
                    .filter_map(|(di, dj)| {
                        let (a, b) = (i + di, j + dj);
                        (a >= 0 && b >= 0 && a < nx && b < ny).then(|| m.density[(a + nx * b) as usize])
                    })
                    .fold(0.0, f64::max)
            })
            .collect(),
    )
}

/// The model turned by one of the search's orientations, sampled at whole-cell offsets: the
/// supported offsets (di, dj) and the model's Gaussian (and height) there, and the surround
/// ring's offsets (a candidate sits on a cell centre, so every candidate of that orientation
/// shares these).
struct TurnedModel {
    offsets: Vec<(i64, i64, LnNormal3, Option<f64>)>,
    ring: Vec<(i64, i64)>,
}

impl TurnedModel {
    fn new(m: &ObjectModel, prep: &Prepared, theta: f64, cell: f64, settings: &ModelSettings) -> TurnedModel {
        let r = reach(m);
        let (mut offsets, mut ring) = (vec![], vec![]);
        for dj in -r..=r {
            for di in -r..=r {
                let (qx, qy) = to_model(di as f64 * cell, dj as f64 * cell, 0.0, 0.0, theta);
                match place(m, prep, qx, qy, settings) {
                    Place::Support(gaussian, h) => offsets.push((di, dj, gaussian, h)),
                    Place::Ring => ring.push((di, dj)),
                    Place::Outside => {}
                }
            }
        }
        TurnedModel { offsets, ring }
    }
}

/// Per scene cell, what scoring needs whatever the model.
#[derive(Clone, Copy, Debug)]
struct CellTerms {
    /// Σ_ch ln N(observed; predicted), `None` where observed or predicted is thinner than n_min.
    background: Option<f64>,
    /// What the cell costs a model whose surround ring it is in: nothing unless it has changed
    /// (change probability over τ_s); then how much better than the prediction the cell is
    /// explained by a Gaussian at its own mean (variance floored at σ²_min), the most any other
    /// object there could explain it by, and which the model, saying its object is not there,
    /// gives up.
    occupied: f64,
    /// The observed height, when the height term is on and it is known.
    height: Option<f64>,
}

fn scene_terms(
    observed: &StatsMap,
    predicted: &StatsMap,
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> Vec<CellTerms> {
    (0..observed.cells.len()).into_par_iter().map(|k| cell_terms(observed, predicted, k, settings, change)).collect()
}

/// The terms of cell `k` of the observed and predicted maps.
fn cell_terms(
    observed: &StatsMap,
    predicted: &StatsMap,
    k: usize,
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> CellTerms {
    let (o, p) = (&observed.cells[k], &predicted.cells[k]);
    let height = observed
        .height
        .as_ref()
        .filter(|_| settings.height_sigma > 0.0)
        .and_then(|l| l.get(k))
        .map(|h| f64::from(*h))
        .filter(|h| h.is_finite());
    let background = background_term(o, p, settings, change);
    let occupied = match background {
        Some(b) if settings.surround > 0 && change_probability(o, p, change) > settings.support_threshold => {
            let own: f64 = o.var.iter().map(|v| -0.5 * (TAU * v.max(settings.sigma2_min)).ln()).sum();
            (own - b).max(0.0)
        }
        _ => 0.0,
    };
    CellTerms { background, occupied, height }
}

/// Σ_ch ln N(observed; predicted) of one cell, `None` where either is thinner than n_min.
fn background_term(
    o: &CellStats,
    p: &CellStats,
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> Option<f64> {
    (o.n >= settings.min_count && p.n >= settings.min_count).then(|| {
        change.predicted_variance(p).into_iter().enumerate().map(|(ch, s2)| ln_normal(o.mean[ch], p.mean[ch], s2)).sum()
    })
}

/// The height term of a score. The ML depth of a textureless or occluded cell is any plane of
/// the sweep, and the prediction (the empty workspace photographed so) knows no better, so the
/// prediction's side is uniform over the heights the photograph holds (width H), and the
/// model's side a mixture that allows for such outliers: a supported cell adds
/// ln((1 − ε)·N(h_o; h_M, σ_h²) + ε/H) − ln(1/H), between ln ε (a top where the photograph
/// holds something else) and about ln(H/(σ_h·√(2π))) (heights agree).
struct HeightTerm {
    /// (1 − ε)·H/(σ_h·√(2π)).
    peak: f64,
    two_var: f64,
}

/// ε: the share of cells whose measured height says nothing.
const HEIGHT_OUTLIERS: f64 = 0.1;

impl HeightTerm {
    /// `None` when the term is off or the photograph has no heights (or all at one height).
    fn new(observed: &StatsMap, settings: &ModelSettings) -> Option<HeightTerm> {
        let sigma = settings.height_sigma;
        let layer = observed.height.as_ref().filter(|_| sigma > 0.0)?;
        let (lo, hi) = layer
            .iter()
            .map(|h| f64::from(*h))
            .filter(|h| h.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| (lo.min(h), hi.max(h)));
        let span = hi - lo;
        (span > 0.0).then(|| HeightTerm {
            peak: (1.0 - HEIGHT_OUTLIERS) * span / (sigma * TAU.sqrt()),
            two_var: 2.0 * sigma * sigma,
        })
    }

    /// The term of one cell, observed height `ho`, model height `hm`.
    fn at(&self, ho: f64, hm: f64) -> f64 {
        (self.peak * (-(ho - hm).powi(2) / self.two_var).exp() + HEIGHT_OUTLIERS).ln()
    }
}

/// The score of §11.3 from the model's Gaussians (and heights) over its supported in-map cells,
/// its surround ring's in-map cells and each cell's terms: Σ over covered cells of
/// ln N(observed; model) − background (plus the height term where both heights are known),
/// less Σ over the ring of what its occupied cells cost; −∞ below the minimum coverage.
fn tally(
    supported: impl Iterator<Item = (usize, LnNormal3, Option<f64>)>,
    ring: impl Iterator<Item = usize>,
    observed: &StatsMap,
    terms: impl Fn(usize) -> CellTerms,
    settings: &ModelSettings,
    height_term: Option<&HeightTerm>,
) -> f64 {
    let (mut total, mut support, mut covered) = (0.0, 0u64, 0u64);
    for (k, gaussian, model_h) in supported {
        support += 1;
        let t = terms(k);
        let Some(b) = t.background else { continue };
        covered += 1;
        let o = &observed.cells[k];
        for ch in 0..3 {
            total += gaussian.at(ch, o.mean[ch]);
        }
        total -= b;
        if let (Some(h), Some(hm), Some(ho)) = (height_term, model_h, t.height) {
            total += h.at(ho, hm);
        }
    }
    if support == 0 || (covered as f64) < settings.min_coverage * support as f64 {
        return f64::NEG_INFINITY;
    }
    total - ring.map(|k| terms(k).occupied).sum::<f64>()
}

/// `score` at the centre of cell (ci, cj) with a turned model: the same sum, from the shared
/// samples.
fn score_on_cell(
    t: &TurnedModel,
    observed: &StatsMap,
    terms: &[CellTerms],
    ci: i64,
    cj: i64,
    settings: &ModelSettings,
    height: Option<&HeightTerm>,
) -> f64 {
    let g = &observed.grid;
    let (nx, ny) = (i64::from(g.nx), i64::from(g.ny));
    let in_map = move |di: i64, dj: i64| {
        let (i, j) = (ci + di, cj + dj);
        (i >= 0 && j >= 0 && i < nx && j < ny).then_some((i + nx * j) as usize)
    };
    let supported = t.offsets.iter().filter_map(|&(di, dj, gaussian, h)| in_map(di, dj).map(|k| (k, gaussian, h)));
    let ring = t.ring.iter().filter_map(|&(di, dj)| in_map(di, dj));
    tally(supported, ring, observed, |k| terms[k], settings, height)
}

/// One candidate: correlation, orientation index, cell.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    c: f64,
    o: usize,
    i: u32,
    j: u32,
}

/// The model's density rotated by θ as a sparse kernel of (di, dj, weight) in cells.
fn kernel(m: &ObjectModel, theta: f64, cell: f64) -> Vec<(i64, i64, f64)> {
    let r = reach(m);
    let (s, c) = (-theta).sin_cos();
    let mut k = vec![];
    for dj in -r..=r {
        for di in -r..=r {
            let (ox, oy) = (di as f64 * cell, dj as f64 * cell);
            // R(−θ)·offset.
            let (qx, qy) = (c * ox - s * oy, s * ox + c * oy);
            let w = support_at(m, qx, qy);
            if w > 1e-12 {
                k.push((di, dj, w));
            }
        }
    }
    k
}

/// A 2-D FFT of one size, forward and inverse (rows, then columns).
struct Fft2 {
    w: usize,
    h: usize,
    row: (Arc<dyn rustfft::Fft<f64>>, Arc<dyn rustfft::Fft<f64>>),
    col: (Arc<dyn rustfft::Fft<f64>>, Arc<dyn rustfft::Fft<f64>>),
}

impl Fft2 {
    fn new(w: usize, h: usize) -> Fft2 {
        let mut p = rustfft::FftPlanner::new();
        Fft2 {
            w,
            h,
            row: (p.plan_fft_forward(w), p.plan_fft_inverse(w)),
            col: (p.plan_fft_forward(h), p.plan_fft_inverse(h)),
        }
    }

    fn run(&self, data: &mut [Complex<f64>], inverse: bool) {
        let (row, col) = if inverse { (&self.row.1, &self.col.1) } else { (&self.row.0, &self.col.0) };
        for r in data.chunks_exact_mut(self.w) {
            row.process(r);
        }
        let mut column = vec![Complex::new(0.0, 0.0); self.h];
        for x in 0..self.w {
            for (y, c) in column.iter_mut().enumerate() {
                *c = data[x + self.w * y];
            }
            col.process(&mut column);
            for (y, c) in column.iter().enumerate() {
                data[x + self.w * y] = *c;
            }
        }
    }
}

/// Candidates (§11.3 steps 1–3): all (i, j, o) whose correlation
/// C_o(i, j) = Σ K_o(offset)·D((i, j) + offset) exceeds 1e-4·Σ D_model², best first (ties by o,
/// j, i). The correlation is computed by FFT over a zero-padded map (no wrap-around: the padding
/// is at least the kernel's reach).
fn candidates(m: &ObjectModel, density: &[f64], grid: &GridSpec, settings: &ModelSettings) -> Vec<Candidate> {
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let floor = 1e-4 * m.density.iter().map(|d| d * d).sum::<f64>();
    let r = reach(m) as usize;
    let (w, h) = (nx + r + 1, ny + r + 1);
    let fft = Fft2::new(w, h);
    let mut scene = vec![Complex::new(0.0, 0.0); w * h];
    for j in 0..ny {
        for i in 0..nx {
            scene[i + w * j].re = density[i + nx * j];
        }
    }
    fft.run(&mut scene, false);
    let n = settings.orientations.max(1);
    let scale = 1.0 / (w * h) as f64;
    let mut all: Vec<Candidate> = (0..n)
        .into_par_iter()
        .flat_map_iter(|o| {
            let theta = TAU * o as f64 / n as f64;
            let mut k = vec![Complex::new(0.0, 0.0); w * h];
            for (di, dj, wt) in kernel(m, theta, grid.cell) {
                let (a, b) = (di.rem_euclid(w as i64) as usize, dj.rem_euclid(h as i64) as usize);
                k[a + w * b].re += wt;
            }
            fft.run(&mut k, false);
            // Cross-correlation: IFFT(F_D · conj(F_K)).
            for (kk, s) in k.iter_mut().zip(&scene) {
                *kk = s * kk.conj();
            }
            fft.run(&mut k, true);
            (0..ny)
                .flat_map(move |j| (0..nx).map(move |i| (i, j)))
                .filter_map(|(i, j)| {
                    let c = k[i + w * j].re * scale;
                    (c > floor).then_some(Candidate { c, o, i: i as u32, j: j as u32 })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    // A total order (ties by o, j, i), so selecting the best D before sorting them gives the
    // same list as sorting everything.
    let order =
        |a: &Candidate, b: &Candidate| b.c.total_cmp(&a.c).then(a.o.cmp(&b.o)).then(a.j.cmp(&b.j)).then(a.i.cmp(&b.i));
    if all.len() > settings.search_depth && settings.search_depth > 0 {
        all.select_nth_unstable_by(settings.search_depth - 1, order);
    }
    all.truncate(settings.search_depth);
    all.sort_by(order);
    all
}

/// The parabola vertex offset (in steps) through scores at −1, 0, +1, clamped to ±½; `None`
/// unless the denominator is negative.
pub fn parabola_offset(minus: f64, zero: f64, plus: f64) -> Option<f64> {
    let den = minus - 2.0 * zero + plus;
    (den < 0.0 && den.is_finite()).then(|| ((minus - plus) / (2.0 * den)).clamp(-0.5, 0.5))
}

/// The best pose of one model in the observed scene (§11.4): `Located::NONE` without candidates.
pub fn localize(
    m: &ObjectModel,
    observed: &StatsMap,
    predicted: &StatsMap,
    density: &[f64],
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> Result<Located> {
    let g = &observed.grid;
    if !scene_consistent(observed, predicted, Some(density)) {
        return Err(VisionError::InvalidArgument("the scene's maps must share one grid".into()));
    }
    if !m.consistent() {
        return Err(VisionError::InvalidArgument(format!("model `{}` is inconsistent", m.name)));
    }
    if (m.map.grid.cell - g.cell).abs() > 1e-9 {
        return Err(VisionError::ModelCellSizeMismatch { model: m.map.grid.cell, scene: g.cell });
    }
    let cands = candidates(m, density, g, settings);
    let orientations = settings.orientations.max(1);
    let n = orientations as f64;
    let pose = |c: &Candidate| {
        let (x, y) = g.cell_centre(c.i, c.j);
        (x, y, TAU * c.o as f64 / n)
    };
    if settings.classification_mode == 0 {
        return Ok(cands.first().map_or(Located::NONE, |c| {
            let (x, y, theta) = pose(c);
            Located { x, y, theta: wrap(theta), score: c.c }
        }));
    }
    let prep = Prepared::new(m, observed, settings);
    let score_at = |x: f64, y: f64, t: f64| score_prepared(m, &prep, observed, predicted, [x, y, t], settings, change);
    let turned: Vec<TurnedModel> = (0..orientations)
        .into_par_iter()
        .map(|o| TurnedModel::new(m, &prep, TAU * o as f64 / n, g.cell, settings))
        .collect();
    let terms = scene_terms(observed, predicted, settings, change);
    let scored: Vec<(usize, Located)> = cands
        .par_iter()
        .map(|c| {
            let (x, y, theta) = pose(c);
            let score = score_on_cell(
                &turned[c.o],
                observed,
                &terms,
                i64::from(c.i),
                i64::from(c.j),
                settings,
                prep.height_term.as_ref(),
            );
            (c.o, Located { x, y, theta, score })
        })
        .collect();
    let starts = refinement_starts(&scored, orientations, settings.refine_candidates.max(1));
    let refine = |grid_best: Located| {
        if !settings.refine || !grid_best.score.is_finite() {
            return grid_best;
        }
        let (dx, dt) = (g.cell, TAU / n);
        let mut refined = grid_best;
        let along =
            |f: &dyn Fn(f64) -> f64, step: f64| parabola_offset(f(-step), grid_best.score, f(step)).map(|o| o * step);
        if let Some(o) = along(&|d| score_at(grid_best.x + d, grid_best.y, grid_best.theta), dx) {
            refined.x += o;
        }
        if let Some(o) = along(&|d| score_at(grid_best.x, grid_best.y + d, grid_best.theta), dx) {
            refined.y += o;
        }
        if let Some(o) = along(&|d| score_at(grid_best.x, grid_best.y, grid_best.theta + d), dt) {
            refined.theta += o;
        }
        refined.score = score_at(refined.x, refined.y, refined.theta);
        if refined.score >= grid_best.score {
            refined
        } else {
            grid_best
        }
    };
    let refined: Vec<Located> = starts.par_iter().map(|&l| refine(l)).collect();
    // The first best in start order wins ties; no start (no candidate) is NONE.
    let mut best = refined.into_iter().reduce(|a, l| if l.score > a.score { l } else { a }).unwrap_or(Located::NONE);
    best.theta = wrap(best.theta);
    Ok(best)
}

/// Where refinement starts: the best-scored candidate of each orientation (the first in candidate
/// order among equals), the `k` best of those, best first (ties by candidate order). With k = 1
/// that is the best candidate, the first best in candidate order.
fn refinement_starts(scored: &[(usize, Located)], orientations: usize, k: usize) -> Vec<Located> {
    let mut per_orientation: Vec<Option<(usize, Located)>> = vec![None; orientations];
    for (rank, &(o, l)) in scored.iter().enumerate() {
        let slot = &mut per_orientation[o];
        if slot.is_none_or(|(_, b)| l.score > b.score) {
            *slot = Some((rank, l));
        }
    }
    let mut starts: Vec<(usize, Located)> = per_orientation.into_iter().flatten().collect();
    starts.sort_by(|(ra, a), (rb, b)| b.score.total_cmp(&a.score).then(ra.cmp(rb)));
    starts.into_iter().take(k).map(|(_, l)| l).collect()
}

/// The best of `models` (by name order, ties keep the first) localized in the scene (§11.4):
/// its index and pose, `None` without models.
pub fn classify(
    models: &[&ObjectModel],
    observed: &StatsMap,
    predicted: &StatsMap,
    density: &[f64],
    settings: &ModelSettings,
    change: &DiscrepancySettings,
) -> Result<Option<(usize, Located)>> {
    let mut order: Vec<usize> = (0..models.len()).collect();
    order.sort_by(|a, b| models[*a].name.cmp(&models[*b].name));
    let mut best: Option<(usize, Located)> = None;
    for k in order {
        let l = localize(models[k], observed, predicted, density, settings, change)?;
        if best.as_ref().is_none_or(|(_, b)| l.score > b.score) {
            best = Some((k, l));
        }
    }
    Ok(best)
}

/// θ wrapped to (−π, π].
pub fn wrap(theta: f64) -> f64 {
    let t = theta.rem_euclid(TAU);
    if t > std::f64::consts::PI {
        t - TAU
    } else {
        t
    }
}

/// A predicted object: a model placed at a pose, with its score when it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedModel {
    pub model: usize,
    pub pose: Located,
}

/// Calls `paint(k, qx, qy)` for every cell k of `grid` that model `m` placed at `pose` covers
/// (§11.5: the rotated model's support density over τ_s there), with the cell's model-frame
/// position.
fn for_each_covered(
    grid: &GridSpec,
    m: &ObjectModel,
    pose: &Located,
    settings: &ModelSettings,
    mut paint: impl FnMut(usize, f64, f64),
) {
    let (xc, yc) = grid.centre_cell();
    let r = reach(m);
    let (ci, cj) = ((pose.x / grid.cell + xc).round() as i64, (pose.y / grid.cell + yc).round() as i64);
    for j in (cj - r).max(0)..=(cj + r).min(grid.ny as i64 - 1) {
        for i in (ci - r).max(0)..=(ci + r).min(grid.nx as i64 - 1) {
            let (px, py) = grid.cell_centre(i as u32, j as u32);
            let (qx, qy) = to_model(px, py, pose.x, pose.y, pose.theta);
            if support_at(m, qx, qy) > settings.support_threshold {
                paint((i + grid.nx as i64 * j) as usize, qx, qy);
            }
        }
    }
}

/// Paints the placed models over `base` (§11.5), the first found on top.
pub fn compose(base: &StatsMap, models: &[ObjectModel], placed: &[PlacedModel], settings: &ModelSettings) -> StatsMap {
    let mut out = base.clone();
    for p in placed.iter().rev() {
        let Some(m) = models.get(p.model) else { continue };
        for_each_covered(&base.grid, m, &p.pose, settings, |k, qx, qy| {
            if let Some((cell, _)) = sample(m, qx, qy, 1) {
                out.cells[k] = cell;
                if let (Some(layer), Some(mh)) = (out.height.as_mut(), m.map.height.as_ref()) {
                    if let Some(nb) = neighbours(m, qx, qy) {
                        layer[k] = nb.iter().map(|(kk, w)| w * f64::from(mh[*kk])).sum::<f64>() as f32;
                    }
                }
            }
        });
    }
    out
}

/// The scene as a search sees it once objects are placed: the cells a placed object covers are
/// left out (observed n = 0, so uncovered in every score, and density 0, so no candidate is
/// drawn from them). Objects are opaque and do not pass through each other, so
/// a cell one object explains is not evidence for another; without this the same object is
/// found again on top of itself wherever its model's floored variances fit the observation a
/// little better than the regularised variances of the painted prediction (a tall object on
/// depth photographs was placed three times in the same spot and its neighbours never).
pub fn without_placed(
    observed: &mut StatsMap,
    density: &mut [f64],
    models: &[ObjectModel],
    placed: &[PlacedModel],
    settings: &ModelSettings,
) {
    let StatsMap { grid, cells, .. } = observed;
    for p in placed {
        let Some(m) = models.get(p.model) else { continue };
        for_each_covered(grid, m, &p.pose, settings, |k, _, _| {
            cells[k].n = 0;
            if let Some(d) = density.get_mut(k) {
                *d = 0.0;
            }
        });
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn fft_correlation_equals_the_direct_sum() {
        let mix = |k: u64| ((k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) % 1000) as f64 / 1000.0;
        let crop = GridSpec::new(0.002, 5, 3, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let cells = vec![CellStats { n: 30, mean: [128.0; 3], var: [10.0; 3], raw_var: [10.0; 3] }; 15];
        let model = ObjectModel {
            name: "m".into(),
            map: StatsMap { grid: crop, cells, height: None },
            density: (0..15).map(|k| 0.5 + mix(k)).collect(),
            capture_pose: [0.0; 3],
        };
        let grid = GridSpec::new(0.002, 21, 17, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let density: Vec<f64> = (0..grid.cells() as u64).map(|k| mix(k + 99)).collect();
        let settings = ModelSettings { orientations: 5, search_depth: usize::MAX, ..ModelSettings::default() };
        let found = candidates(&model, &density, &grid, &settings);
        assert!(found.len() > 100);
        for c in found.iter().step_by(37) {
            let k = kernel(&model, TAU * c.o as f64 / 5.0, grid.cell);
            let direct: f64 = k
                .iter()
                .filter_map(|&(di, dj, w)| {
                    let (a, b) = (c.i as i64 + di, c.j as i64 + dj);
                    (a >= 0 && b >= 0 && a < 21 && b < 17).then(|| w * density[(a + 21 * b) as usize])
                })
                .sum();
            assert!((c.c - direct).abs() <= 1e-9 * direct.abs().max(1.0), "{} vs {direct}", c.c);
        }
    }

    #[test]
    fn a_pose_mostly_over_sparse_cells_scores_minus_infinity() {
        // §23 test 36: with ≥ 60 % of the support over cells the observed map barely saw, the
        // coverage is below one half.
        let anchor = GridSpec::default_at(0.0).anchor;
        let dense = CellStats { n: 50, mean: [128.0; 3], var: [10.0; 3], raw_var: [10.0; 3] };
        let crop = GridSpec::new(0.002, 11, 11, anchor, 1, u64::MAX).unwrap();
        let model = ObjectModel {
            name: "m".into(),
            map: StatsMap { grid: crop, cells: vec![dense; 121], height: None },
            density: vec![1.0; 121],
            capture_pose: [0.0; 3],
        };
        let grid = GridSpec::new(0.002, 31, 31, anchor, 1, u64::MAX).unwrap();
        let predicted = StatsMap { grid: grid.clone(), cells: vec![dense; grid.cells()], height: None };
        let settings = ModelSettings::default();
        let change = DiscrepancySettings::default();
        let mut observed = predicted.clone();
        assert!(score(&model, &observed, &predicted, [0.0; 3], &settings, &change).is_finite());
        // Make the observed cells with x < +0.004 m (about 70 % of the model's support) sparse.
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                if grid.cell_centre(i, j).0 < 0.004 {
                    observed.cells[grid.index(i, j)].n = 5;
                }
            }
        }
        assert_eq!(score(&model, &observed, &predicted, [0.0; 3], &settings, &change), f64::NEG_INFINITY);
    }

    /// A cell seen 50 times, grey at `mean`.
    fn grey(mean: f64) -> CellStats {
        CellStats { n: 50, mean: [mean; 3], var: [10.0; 3], raw_var: [10.0; 3] }
    }

    /// A dark table of nx × ny 2 mm cells (the prediction) and its observation with the shades
    /// `paint(x, y)` gives painted on (discrepancy density 1 there).
    fn painted_table(
        nx: u64,
        ny: u64,
        paint: impl Fn(f64, f64) -> Option<f64>,
    ) -> (GridSpec, StatsMap, StatsMap, Vec<f64>) {
        let grid = GridSpec::new(0.002, nx, ny, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let predicted = StatsMap { grid: grid.clone(), cells: vec![grey(60.0); grid.cells()], height: None };
        let mut observed = predicted.clone();
        let mut density = vec![0.0; grid.cells()];
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let (x, y) = grid.cell_centre(i, j);
                if let Some(shade) = paint(x, y) {
                    observed.cells[grid.index(i, j)] = grey(shade);
                    density[grid.index(i, j)] = 1.0;
                }
            }
        }
        (grid, predicted, observed, density)
    }

    /// A model captured on a 13 × 13 crop of dark table (shade 60, no support) with a bright
    /// rectangle (shade 200, density 1) over the columns `cols` and rows `rows`.
    fn bright_model(name: &str, cols: std::ops::Range<usize>, rows: std::ops::Range<usize>) -> ObjectModel {
        let crop = GridSpec::new(0.002, 13, 13, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let inside = |k: usize| cols.contains(&(k % 13)) && rows.contains(&(k / 13));
        ObjectModel {
            name: name.into(),
            map: StatsMap {
                grid: crop.clone(),
                cells: (0..crop.cells()).map(|k| grey(if inside(k) { 200.0 } else { 60.0 })).collect(),
                height: None,
            },
            density: (0..crop.cells()).map(|k| if inside(k) { 1.0 } else { 0.0 }).collect(),
            capture_pose: [0.0; 3],
        }
    }

    #[test]
    fn a_placed_object_takes_its_cells_out_of_the_next_search() {
        // Two equal bright squares on a dark table: the first search finds one; with it placed,
        // the search finds the other and cannot put a second copy on the first.
        let crop = GridSpec::new(0.002, 7, 7, GridSpec::default_at(0.0).anchor, 1, u64::MAX).unwrap();
        let model = ObjectModel {
            name: "square".into(),
            map: StatsMap { grid: crop, cells: vec![grey(200.0); 49], height: None },
            density: vec![1.0; 49],
            capture_pose: [0.0; 3],
        };
        let (grid, predicted, observed, density) = painted_table(41, 21, |x, y| {
            (y.abs() < 0.007 && ((x + 0.02).abs() < 0.007 || (x - 0.02).abs() < 0.007)).then_some(200.0)
        });
        let (settings, change) =
            (ModelSettings { orientations: 4, ..ModelSettings::default() }, DiscrepancySettings::default());
        let first = localize(&model, &observed, &predicted, &density, &settings, &change).unwrap();
        assert!(first.score > 0.0 && (first.x.abs() - 0.02).abs() < 0.002 && first.y.abs() < 0.002, "{first:?}");
        let placed = [PlacedModel { model: 0, pose: first }];
        let models = [model];
        let (mut left, mut left_density) = (observed.clone(), density.clone());
        without_placed(&mut left, &mut left_density, &models, &placed, &settings);
        let second = localize(&models[0], &left, &predicted, &left_density, &settings, &change).unwrap();
        assert!(second.score > 0.0 && (second.x + first.x).abs() < 0.002, "the other square: {first:?} {second:?}");
        let again = score(&models[0], &left, &predicted, [first.x, first.y, first.theta], &settings, &change);
        assert_eq!(again, f64::NEG_INFINITY, "no cell under the first is left to explain");
        let kept = |first_side: bool| {
            (0..grid.cells())
                .filter(|&k| {
                    let (x, _) = grid.cell_centre(k as u32 % grid.nx, k as u32 / grid.nx);
                    left_density[k] > 0.0 && ((x * first.x) > 0.0) == first_side
                })
                .count()
        };
        assert_eq!(kept(false), 49, "the other square keeps all its density");
        assert!(kept(true) < 49 - 20, "the first one's is gone but for its rim: {}", kept(true));
    }

    #[test]
    fn the_surround_ring_keeps_a_small_model_out_of_a_larger_object_of_its_colour() {
        // A small bright square (a little off the model's shade) and a large one of exactly the
        // model's shade: on the support alone the model fits best inside the large one; with a
        // surround ring, the large square around it says the model's object is not there.
        let model = bright_model("square", 3..10, 3..10);
        let (_, predicted, observed, density) = painted_table(61, 31, |x, y| {
            if (x + 0.03).abs() < 0.007 && y.abs() < 0.007 {
                Some(190.0)
            } else {
                ((x - 0.03).abs() < 0.015 && y.abs() < 0.015).then_some(200.0)
            }
        });
        let change = DiscrepancySettings::default();
        let found = |surround: u32| {
            let settings = ModelSettings { orientations: 4, surround, ..ModelSettings::default() };
            localize(&model, &observed, &predicted, &density, &settings, &change).unwrap()
        };
        let alone = found(0);
        assert!((alone.x - 0.03).abs() < 0.01, "on the support alone, inside the large square: {alone:?}");
        let ringed = found(3);
        assert!((ringed.x + 0.03).abs() < 0.002 && ringed.y.abs() < 0.002, "on the small square: {ringed:?}");
        // The search's shared samples and the direct score agree on the ring too.
        let settings = ModelSettings { orientations: 4, surround: 3, refine: false, ..ModelSettings::default() };
        let grid_pose = localize(&model, &observed, &predicted, &density, &settings, &change).unwrap();
        let direct =
            score(&model, &observed, &predicted, [grid_pose.x, grid_pose.y, grid_pose.theta], &settings, &change);
        assert!((grid_pose.score - direct).abs() < 1e-6 * direct.abs(), "{grid_pose:?} {direct}");
        // On its own square the ring is all table, so it costs nothing.
        let settings = ModelSettings { surround: 3, ..ModelSettings::default() };
        let at_home = score(&model, &observed, &predicted, [-0.03, 0.0, 0.0], &settings, &change);
        let plain = score(&model, &observed, &predicted, [-0.03, 0.0, 0.0], &ModelSettings::default(), &change);
        assert!(at_home.is_finite() && (at_home - plain).abs() < 1e-9, "{at_home} {plain}");
    }

    #[test]
    fn refining_every_orientations_best_finds_a_peak_between_grid_orientations() {
        // A bar turned half a grid step (22.5° of 8 orientations) and a dimmer bar lying along a
        // grid orientation: on the grid the dim one wins, but refined from its own orientations'
        // best cells the turned bar scores more.
        let model = bright_model("bar", 2..11, 5..8);
        let turn = TAU / 16.0;
        let (_, predicted, observed, density) = painted_table(61, 31, |x, y| {
            let (u, v) = to_model(x, y, -0.03, 0.0, turn);
            if u.abs() < 0.009 && v.abs() < 0.003 {
                Some(200.0)
            } else {
                ((x - 0.03).abs() < 0.003 && y.abs() < 0.009).then_some(185.0)
            }
        });
        let change = DiscrepancySettings::default();
        let found = |refine_candidates: usize| {
            let settings = ModelSettings { orientations: 8, refine_candidates, ..ModelSettings::default() };
            localize(&model, &observed, &predicted, &density, &settings, &change).unwrap()
        };
        let settings = ModelSettings { orientations: 8, ..ModelSettings::default() };
        let at = |pose: [f64; 3]| score(&model, &observed, &predicted, pose, &settings, &change);
        let (turned, on_grid, dim) = (at([-0.03, 0.0, turn]), at([-0.03, 0.0, 0.0]), at([0.03, 0.0, TAU / 4.0]));
        assert!(on_grid < dim && dim < turned, "the premise: {on_grid} < {dim} < {turned}");
        let (one, all) = (found(1), found(8));
        assert!((one.x - 0.03).abs() < 0.002, "the best grid candidate alone refines on the dim bar: {one:?}");
        assert!(
            (all.x + 0.03).abs() < 0.001
                && all.y.abs() < 0.001
                && (wrap(all.theta - turn) % std::f64::consts::PI).abs() < 0.02,
            "every orientation's best refined: the turned bar {all:?}"
        );
    }

    #[test]
    fn the_height_term_puts_a_tall_model_on_the_tall_one_of_two_look_alikes() {
        // Two bright squares: a flat print of exactly the model's shade and a 10 cm block a
        // shade off it (0.1 DN), on a textureless table whose ML depth is any plane. Colour alone
        // prefers the print; with the model's heights, the block.
        let mut model = bright_model("block", 3..10, 3..10);
        model.map.height = Some(model.density.iter().map(|&d| if d > 0.0 { 0.1 } else { 0.0 }).collect());
        let (grid, predicted, mut observed, density) = painted_table(61, 31, |x, y| {
            if (x + 0.03).abs() < 0.007 && y.abs() < 0.007 {
                Some(200.0)
            } else {
                ((x - 0.03).abs() < 0.007 && y.abs() < 0.007).then_some(199.9)
            }
        });
        observed.height = Some(
            (0..grid.cells())
                .map(|k| {
                    let (x, _) = grid.cell_centre(k as u32 % grid.nx, k as u32 / grid.nx);
                    match density[k] > 0.0 {
                        true if x > 0.0 => 0.1,
                        true => 0.0,
                        false => (k * 7919 % 41) as f32 * 0.005,
                    }
                })
                .collect(),
        );
        let change = DiscrepancySettings::default();
        let found = |height_sigma: f64| {
            let settings = ModelSettings { orientations: 4, height_sigma, ..ModelSettings::default() };
            localize(&model, &observed, &predicted, &density, &settings, &change).unwrap()
        };
        let flat = found(0.0);
        assert!((flat.x + 0.03).abs() < 0.002 && flat.y.abs() < 0.002, "colour alone: the print {flat:?}");
        let tall = found(0.01);
        assert!((tall.x - 0.03).abs() < 0.002 && tall.y.abs() < 0.002, "with heights: the block {tall:?}");
        // The search's shared samples and the direct score agree on the height term.
        let settings = ModelSettings { orientations: 4, height_sigma: 0.01, refine: false, ..ModelSettings::default() };
        let grid_pose = localize(&model, &observed, &predicted, &density, &settings, &change).unwrap();
        let direct =
            score(&model, &observed, &predicted, [grid_pose.x, grid_pose.y, grid_pose.theta], &settings, &change);
        assert!((grid_pose.score - direct).abs() < 1e-6 * direct.abs(), "{grid_pose:?} {direct}");
        // Off without heights in the photograph, or with a model whose layer is one height (the
        // plane of a focused render, not a measurement).
        let colour = score(&model, &observed, &predicted, [0.03, 0.0, 0.0], &ModelSettings::default(), &change);
        let mut plane = model.clone();
        plane.map.height = Some(vec![0.0; plane.density.len()]);
        let on_plane = score(&plane, &observed, &predicted, [0.03, 0.0, 0.0], &settings, &change);
        observed.height = None;
        let off = score(&model, &observed, &predicted, [0.03, 0.0, 0.0], &settings, &change);
        for s in [off, on_plane] {
            assert!(s.is_finite() && (s - colour).abs() < 1e-9, "{s} {colour}");
        }
    }

    #[test]
    fn the_parabola_of_section_23_test_37() {
        assert!((parabola_offset(-2.0, 3.0, 1.0).unwrap() - 0.2143).abs() < 1e-4);
        assert_eq!(parabola_offset(1.0, 0.0, 1.0), None, "a non-negative denominator");
        assert!((wrap(3.5 * std::f64::consts::PI) + 0.5 * std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(wrap(std::f64::consts::PI), std::f64::consts::PI);
    }
}
