//! `EinCompat` (vision.md §18.4, §21 items marked †): switches that reproduce Ein's behaviour
//! item by item, for parity tests against Ein's results. Every default is the corrected one.

use crate::discrepancy::{DiscrepancyMode, DiscrepancySettings};
use crate::error::Result;
use crate::reflection::SuppressionMode;
use crate::sweep::{DepthSettings, MarginalWeight};

/// Which of Ein's behaviours to reproduce.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EinCompat {
    /// §21.1: pose interpolation with Ein's swapped weights (α on the earlier sample).
    pub swapped_interpolation: bool,
    /// §21.17: camera-depth sweeps by Ein's floating-point loop, which loses the last plane.
    pub float_plane_loop: bool,
    /// §21.5: reflection suppression keeps the rays similar to the first map.
    pub similar_glare: bool,
    /// §21.13: the marginal weighs planes by 1/√E.
    pub ein_marginal: bool,
    /// §21.7: naive-Bayes change detection with s_Y = 94.
    pub ein_point: bool,
}

impl EinCompat {
    /// Every switch on.
    pub const ALL: EinCompat = EinCompat {
        swapped_interpolation: true,
        float_plane_loop: true,
        similar_glare: true,
        ein_marginal: true,
        ein_point: true,
    };

    /// The settings these switches govern, set to Ein's values where a switch is on and to the
    /// defaults where it is off.
    pub fn apply(&self, depth: &mut DepthSettings, change: &mut DiscrepancySettings, glare: &mut SuppressionMode) {
        depth.weight = if self.ein_marginal { MarginalWeight::Ein } else { DepthSettings::default().weight };
        let defaults = DiscrepancySettings::default();
        (change.mode, change.std_dev) = if self.ein_point {
            (DiscrepancyMode::Point, [94.0, defaults.std_dev[1]])
        } else {
            (defaults.mode, defaults.std_dev)
        };
        *glare = if self.similar_glare { SuppressionMode::Similar } else { SuppressionMode::default() };
    }

    /// The camera depths of an Ein-style sweep (§8.1): z_k = z_top − k·Δz with
    /// K = round(Δ_total/Δz) + 1, or under `float_plane_loop` Ein's loop
    /// `for (z = z_top; z >= z_top − total; z -= dz)`, whose rounding drops the last plane of
    /// (0.3883, 0.12, 0.01).
    pub fn camera_depths(&self, z_top: f64, total: f64, dz: f64) -> Result<Vec<f64>> {
        // The spec's list checks the arguments; Ein's loop gives at most as many planes.
        let planes = crate::sweep::camera_depths(z_top, total, dz)?;
        if !self.float_plane_loop {
            return Ok(planes);
        }
        let (mut z, mut out) = (z_top, Vec::with_capacity(planes.len()));
        while z >= z_top - total {
            out.push(z);
            z -= dz;
        }
        Ok(out)
    }
}
