//! The evaluation's corpora (vision.md §22): per tier the camera, quality and aperture, and
//! synthetic scans whose seeds follow the run's seed.

use super::Tier;
use crate::camera::{CameraModel, Iso3};
use crate::grid::GridSpec;
use crate::render::RenderSettings;
use crate::scene::{Placed, Quality, ScanOptions, ScanSpec, SceneSpec, Table};
use crate::stream::Stream;
use crate::GroundTruth;

/// A tier and a seed: everything a target needs to build its data.
#[derive(Clone, Debug)]
pub struct Setup {
    pub tier: Tier,
    pub seed: u64,
    /// Scans record their true poses (`--exact-poses`, a diagnostic; see `ScanOptions`).
    pub exact_poses: bool,
}

/// A scan and what it saw.
pub struct Scan {
    pub stream: Stream,
    pub truth: GroundTruth,
    /// The camera poses the images were rendered at.
    pub true_poses: Vec<Iso3>,
}

impl Setup {
    pub fn new(tier: Tier, seed: u64) -> Setup {
        Setup { tier, seed, exact_poses: false }
    }

    pub fn ci(&self) -> bool {
        self.tier == Tier::Ci
    }

    /// `ci` at the CI tier, else `full`.
    pub fn pick<T>(&self, ci: T, full: T) -> T {
        if self.ci() {
            ci
        } else {
            full
        }
    }

    /// A corpus seed: the target's fixed seed, moved by the run's seed (0 keeps the defaults).
    pub fn seed(&self, base: u64) -> u64 {
        base.wrapping_add(self.seed.wrapping_mul(7919))
    }

    /// `ci_wrist` / `baxter_wrist`.
    pub fn camera(&self) -> CameraModel {
        self.pick(CameraModel::ci_wrist(), CameraModel::baxter_wrist())
    }

    /// `Fast` / `Standard`.
    pub fn quality(&self) -> Quality {
        self.pick(Quality::Fast, Quality::Standard)
    }

    /// The full 320 × 200 image at CI; 351 × 351 at full.
    pub fn render(&self) -> RenderSettings {
        RenderSettings { aperture: self.pick([200, 320], [351, 351]), ..RenderSettings::default() }
    }

    pub fn grid(&self) -> GridSpec {
        GridSpec::default_at(0.0)
    }

    /// A scan of `scene` along `scan` ("spiral 64", …).
    pub fn scan(&self, scene: &SceneSpec, scan: &str, options: &ScanOptions) -> Scan {
        self.scan_with(scene, scan, options, &self.camera())
    }

    /// The same with another camera (T7's mis-calibrated one).
    pub fn scan_with(&self, scene: &SceneSpec, scan: &str, options: &ScanOptions, cam: &CameraModel) -> Scan {
        match scene.scan_with(cam, &self.spec(scan), self.quality(), &self.grid(), &self.options(options)) {
            Ok((stream, truth, true_poses)) => Scan { stream, truth, true_poses },
            Err(_) => {
                Scan { stream: Stream::new(), truth: GroundTruth::at_grid(scene, &self.grid()), true_poses: vec![] }
            }
        }
    }

    /// Only the frames of a plain scan, at quality `q`, with the tier's camera (T4 and T5
    /// photograph `Fast` frames at both tiers and need no ground truth).
    pub fn frames(&self, scene: &SceneSpec, scan: &str, q: Quality) -> Stream {
        let options = self.options(&ScanOptions::default());
        scene.scan_frames(&self.camera(), &self.spec(scan), q, &options).map(|(s, _)| s).unwrap_or_default()
    }

    fn spec(&self, scan: &str) -> ScanSpec {
        ScanSpec::parse(scan).unwrap_or(ScanSpec::Spiral { frames: 2, step: 0.01625 })
    }

    /// `options`, with this setup's `exact_poses`.
    fn options(&self, options: &ScanOptions) -> ScanOptions {
        ScanOptions { exact_poses: options.exact_poses || self.exact_poses, ..*options }
    }

    /// A preset scene with the corpus seed for `base`.
    pub fn preset(&self, name: &str, base: u64) -> SceneSpec {
        SceneSpec::preset(name, self.seed(base)).unwrap_or(SceneSpec::new(Table::MagicPaper, vec![], 0))
    }

    /// The magic-paper table with objects at poses, seeded.
    pub fn scene(&self, objects: &[(&str, f64, f64, f64)], base: u64) -> SceneSpec {
        let objects = objects
            .iter()
            .filter_map(|&(name, x, y, theta)| crate::scene::object_kind(name).map(|kind| Placed { kind, x, y, theta }))
            .collect();
        SceneSpec::new(Table::MagicPaper, objects, self.seed(base))
    }
}

/// A SplitMix64 uniform in [0, 1) of (seed, k), for trial poses.
pub fn uniform(seed: u64, k: u64) -> f64 {
    let mut z = seed.wrapping_mul(1_000_003).wrapping_add(k).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
