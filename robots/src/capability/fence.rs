//! The workspace box of a config (`[fence]`, robots.md §3.1): the limiter refuses a target
//! position outside it (§5.1 step 6) and names the side that was crossed.

use super::error::RobotError;

/// `x`, `y`, `z` = `[lo, hi]` in the config frame; an axis the config leaves out is unbounded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fence {
    pub x: Option<(f64, f64)>,
    pub y: Option<(f64, f64)>,
    pub z: Option<(f64, f64)>,
}

impl Fence {
    /// True when `p` lies inside every bounded axis (NaN does not): `check` without building
    /// its error, for the simulator's every tick.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        [(self.x, p[0]), (self.y, p[1]), (self.z, p[2])]
            .iter()
            .all(|(axis, v)| axis.is_none_or(|(lo, hi)| *v >= lo && *v <= hi))
    }

    /// Ok when every bounded axis holds `lo <= p <= hi`; otherwise the first crossed side,
    /// x before y before z, low before high.
    pub fn check(&self, config: &str, p: [f64; 3]) -> Result<(), RobotError> {
        for (name, axis, v) in [("x", self.x, p[0]), ("y", self.y, p[1]), ("z", self.z, p[2])] {
            let Some((lo, hi)) = axis else { continue };
            // NaN (which the finite-number check refuses first) fails here too, on the low side.
            let bound = if v < lo || v.is_nan() {
                format!("{name} ≥ {lo:.3}")
            } else if v > hi {
                format!("{name} ≤ {hi:.3}")
            } else {
                continue;
            };
            return Err(RobotError::OutsideFence { config: config.into(), target: p, bound });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BAXTER_LEFT: Fence = Fence { x: Some((-0.75, 1.20)), y: Some((-0.60, 1.30)), z: Some((-0.112, 0.90)) };

    #[test]
    fn inside_and_on_the_boundary_pass() {
        assert_eq!(BAXTER_LEFT.check("baxter_left", [0.334217, 0.75386, 0.0362593]), Ok(()));
        assert_eq!(BAXTER_LEFT.check("baxter_left", [1.20, -0.60, 0.90]), Ok(()));
    }

    #[test]
    fn a_crossed_side_is_named() {
        let e = BAXTER_LEFT.check("baxter_left", [1.334217, 0.75386, 0.0362593]).err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("target (1.334, 0.754, 0.036) is outside the fence of config `baxter_left` (x ≤ 1.200); target unchanged")
        );
        let e = BAXTER_LEFT.check("baxter_left", [0.0, 0.0, -0.2]).err().map(|e| e.to_string());
        assert!(e.is_some_and(|m| m.contains("(z ≥ -0.112)")));
        // A base fence has no z: any height passes.
        let base = Fence { x: Some((-5.0, 5.0)), y: Some((-5.0, 5.0)), z: None };
        assert_eq!(base.check("pr2_base", [1.0, 1.0, 100.0]), Ok(()));
    }

    #[test]
    fn nan_is_outside_every_bounded_axis() {
        // NaN fails `lo <= v <= hi` but neither strict test, so the check must refuse it itself.
        assert!(BAXTER_LEFT.check("baxter_left", [f64::NAN, 0.0, 0.0]).is_err());
    }
}
