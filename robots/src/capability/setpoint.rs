//! The speed-limited setpoint integrator of robots.md §4.3: once per tick the setpoint moves
//! toward the target by at most the allowed distance along the straight line and the allowed
//! angle along the slerp arc; when both rest errors fit in one step it lands on the target.

use nalgebra::{Isometry3, Translation3};

/// How fast a setpoint may move: the config maxima, scaled by the speed ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedLimits {
    /// m/s at ratio 1.
    pub max_speed: f64,
    /// rad/s at ratio 1.
    pub max_angular_speed: f64,
    /// `setSpeed`; it applies at once, also in the middle of a move.
    pub ratio: f64,
}

impl SpeedLimits {
    fn step_lengths(&self, dt: f64) -> (f64, f64) {
        let r = self.ratio.max(0.0);
        (self.max_speed * r * dt, self.max_angular_speed * r * dt)
    }
}

/// The setpoint one tick of `dt` seconds later.
pub fn step_setpoint(
    setpoint: &Isometry3<f64>,
    target: &Isometry3<f64>,
    limits: &SpeedLimits,
    dt: f64,
) -> Isometry3<f64> {
    let (max_d, max_a) = limits.step_lengths(dt);
    let dp = target.translation.vector - setpoint.translation.vector;
    let dist = dp.norm();
    let angle = setpoint.rotation.angle_to(&target.rotation);
    let position_fits = dist <= max_d;
    let angle_fits = angle <= max_a;
    if position_fits && angle_fits {
        return *target;
    }
    let translation = if position_fits {
        target.translation
    } else {
        Translation3::from(setpoint.translation.vector + dp * (max_d / dist))
    };
    let rotation = if angle_fits {
        target.rotation
    } else {
        // angle > max_a >= 0, so the fraction is in [0, 1); slerp takes the shorter arc.
        setpoint.rotation.slerp(&target.rotation, max_a / angle)
    };
    Isometry3::from_parts(translation, rotation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    const BAXTER: SpeedLimits = SpeedLimits { max_speed: 0.5, max_angular_speed: 1.5, ratio: 0.5 };

    #[test]
    fn a_ten_centimetre_move_at_a_quarter_metre_per_second() {
        // §10 test 9: 0.1 m at 0.25 m/s is within 0.03 m of the target after 28 ticks.
        let start = Isometry3::translation(0.3, 0.7, 0.0);
        let target = Isometry3::translation(0.4, 0.7, 0.0);
        let mut s = start;
        let mut ticks = 0;
        while (s.translation.vector - target.translation.vector).norm() > 0.03 + 1e-12 {
            s = step_setpoint(&s, &target, &BAXTER, 0.01);
            ticks += 1;
        }
        assert_eq!(ticks, 28);
        // … and lands on it exactly after 40, never overshooting.
        for _ in 0..12 {
            s = step_setpoint(&s, &target, &BAXTER, 0.01);
            assert!(s.translation.x <= 0.4 + 1e-15);
        }
        assert_eq!(s, target);
    }

    #[test]
    fn rotation_moves_along_the_arc_at_its_own_rate() {
        let start = Isometry3::identity();
        let target =
            Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3));
        let s = step_setpoint(&start, &target, &BAXTER, 0.01);
        assert!((s.rotation.angle() - 0.0075).abs() < 1e-12, "1.5 rad/s × 0.5 × 10 ms");
        assert_eq!(s.translation, target.translation, "no position error: the position is exact");
        // The shorter arc: a target given with its quaternion negated is the same rotation.
        let negated = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::new_unchecked(-target.rotation.into_inner()),
        );
        let t = step_setpoint(&start, &negated, &BAXTER, 0.01);
        assert!((t.rotation.angle() - 0.0075).abs() < 1e-12);
    }

    #[test]
    fn the_speed_ratio_scales_the_step_and_zero_holds_still() {
        let start = Isometry3::identity();
        let target = Isometry3::translation(1.0, 0.0, 0.0);
        let fast = SpeedLimits { ratio: 1.0, ..BAXTER };
        assert!((step_setpoint(&start, &target, &fast, 0.01).translation.x - 0.005).abs() < 1e-15);
        let still = SpeedLimits { ratio: 0.0, ..BAXTER };
        assert_eq!(step_setpoint(&start, &target, &still, 0.01), start);
    }
}
