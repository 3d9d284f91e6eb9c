//! The movement state machine of robots.md §4.5 (one `MovementTracker` per end effector, fed
//! every true-pose sample) and the "at the target" test of §4.4, with Ein's sign-insensitive
//! quaternion metric.

use nalgebra::Isometry3;
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MovementState {
    Armed,
    Moving,
    Hovering,
    Stopped,
    Blocked,
}

impl MovementState {
    /// The name `movementState` pushes.
    pub fn name(self) -> &'static str {
        match self {
            MovementState::Armed => "ARMED",
            MovementState::Moving => "MOVING",
            MovementState::Hovering => "HOVERING",
            MovementState::Stopped => "STOPPED",
            MovementState::Blocked => "BLOCKED",
        }
    }
}

impl fmt::Display for MovementState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The thresholds of §4.6 (m, rad, s); the defaults are the spec's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovementThresholds {
    pub armed: f64,
    pub moving: f64,
    pub hover: f64,
    pub moving_angle: f64,
    pub hover_angle: f64,
    pub stopped_window: f64,
}

impl Default for MovementThresholds {
    fn default() -> Self {
        MovementThresholds {
            armed: 0.05,
            moving: 0.02,
            hover: 0.003,
            moving_angle: 0.05,
            hover_angle: 0.01,
            stopped_window: 1.0,
        }
    }
}

/// §4.4: |p_true − p_target|² ≤ go² and Σᵢ (|q_true,i| − |q_target,i|)² ≤ angle², the angle
/// metric being Ein's component-wise one (so a negated quaternion is at the target).
pub fn at_target(true_pose: &Isometry3<f64>, target: &Isometry3<f64>, go_threshold: f64, angle_threshold: f64) -> bool {
    let dp2 = (true_pose.translation.vector - target.translation.vector).norm_squared();
    dp2 <= go_threshold * go_threshold && angle_metric(true_pose, target) <= angle_threshold
}

/// Ein's angle metric: √Σᵢ (|q_true,i| − |q_target,i|)², insensitive to the quaternion's sign.
pub fn angle_metric(true_pose: &Isometry3<f64>, target: &Isometry3<f64>) -> f64 {
    let (a, b) = (true_pose.rotation.coords, target.rotation.coords);
    a.iter().zip(b.iter()).map(|(x, y)| (x.abs() - y.abs()).powi(2)).sum::<f64>().sqrt()
}

/// The state, and the anchor A (pose and time of the last change) its rules measure from.
#[derive(Clone, Debug)]
pub struct MovementTracker {
    state: MovementState,
    anchor: Isometry3<f64>,
    anchor_time: f64,
    pub thresholds: MovementThresholds,
}

impl MovementTracker {
    /// A tracker in its start state, STOPPED, anchored at the first true pose.
    pub fn new(true_pose: Isometry3<f64>, now: f64, thresholds: MovementThresholds) -> MovementTracker {
        MovementTracker { state: MovementState::Stopped, anchor: true_pose, anchor_time: now, thresholds }
    }

    pub fn state(&self) -> MovementState {
        self.state
    }

    fn change(&mut self, state: MovementState, true_pose: &Isometry3<f64>, now: f64) {
        self.state = state;
        self.anchor = *true_pose;
        self.anchor_time = now;
    }

    /// `setMovementStateToMoving`, and every accepted target change (§4.1).
    pub fn set_moving(&mut self, true_pose: &Isometry3<f64>, now: f64) {
        self.change(MovementState::Moving, true_pose, now);
    }

    /// `waitForTugThenOpenGripper`: ARMED until the arm is pulled off its target.
    pub fn arm(&mut self, true_pose: &Isometry3<f64>, now: f64) {
        self.change(MovementState::Armed, true_pose, now);
    }

    /// One true-pose sample T against the target C, at time `now`: the rules of §4.5, checked
    /// top to bottom.
    pub fn update(&mut self, true_pose: &Isometry3<f64>, target: &Isometry3<f64>, now: f64) -> MovementState {
        let t = &self.thresholds;
        let d = (true_pose.translation.vector - self.anchor.translation.vector).norm();
        let delta = true_pose.rotation.angle_to(&self.anchor.rotation);
        let e = (true_pose.translation.vector - target.translation.vector).norm();
        let eps = true_pose.rotation.angle_to(&target.rotation);
        let on_target = e <= t.hover && eps <= t.hover_angle;
        if self.state == MovementState::Armed {
            if e > t.armed {
                self.change(MovementState::Moving, true_pose, now);
            }
        } else if d > t.moving || delta > t.moving_angle {
            self.change(MovementState::Moving, true_pose, now);
        } else if d > t.hover || delta > t.hover_angle {
            let s = if on_target { MovementState::Hovering } else { MovementState::Moving };
            self.change(s, true_pose, now);
        } else if now - self.anchor_time >= t.stopped_window {
            let s = if on_target { MovementState::Stopped } else { MovementState::Blocked };
            self.change(s, true_pose, now);
        }
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capability::{step_setpoint, SpeedLimits};
    use nalgebra::{Translation3, UnitQuaternion};

    const DT: f64 = 0.01;
    const LIMITS: SpeedLimits = SpeedLimits { max_speed: 0.5, max_angular_speed: 1.5, ratio: 0.5 };

    /// Drives a simulated point toward `target` (stopping at `block_x` if given), feeding the
    /// tracker every tick; returns the states seen, with the tick index.
    fn run(
        target: Isometry3<f64>,
        block_x: Option<f64>,
        ticks: usize,
    ) -> (MovementTracker, Vec<(usize, MovementState)>) {
        let mut pose = Isometry3::identity();
        let mut tr = MovementTracker::new(pose, 0.0, MovementThresholds::default());
        tr.set_moving(&pose, 0.0);
        let mut seen = vec![(0, tr.state())];
        for k in 1..=ticks {
            pose = step_setpoint(&pose, &target, &LIMITS, DT);
            if let Some(bx) = block_x {
                pose.translation.x = pose.translation.x.min(bx);
            }
            let s = tr.update(&pose, &target, k as f64 * DT);
            if seen.last().map(|l| l.1) != Some(s) {
                seen.push((k, s));
            }
        }
        (tr, seen)
    }

    #[test]
    fn a_move_ends_stopped_one_window_after_arriving() {
        let (tr, seen) = run(Isometry3::translation(0.1, 0.0, 0.0), None, 300);
        assert_eq!(tr.state(), MovementState::Stopped);
        // Re-anchored every 2 ticks on the way (5 mm > the 3 mm hover threshold, off target),
        // HOVERING on arrival at tick 40, STOPPED one stopped window (100 ticks) later.
        let want = vec![(0, MovementState::Moving), (40, MovementState::Hovering), (140, MovementState::Stopped)];
        assert_eq!(seen, want);
    }

    #[test]
    fn a_blocked_move_ends_blocked() {
        let (tr, _) = run(Isometry3::translation(0.1, 0.0, 0.0), Some(0.0), 300);
        assert_eq!(tr.state(), MovementState::Blocked, "0.1 m short of the target, never moving");
    }

    #[test]
    fn armed_waits_for_a_tug() {
        let here = Isometry3::identity();
        let mut tr = MovementTracker::new(here, 0.0, MovementThresholds::default());
        tr.arm(&here, 0.0);
        let nudged = Isometry3::translation(0.04, 0.0, 0.0);
        assert_eq!(tr.update(&nudged, &here, 5.0), MovementState::Armed, "4 cm is inside the 5 cm threshold");
        let pulled = Isometry3::translation(0.06, 0.0, 0.0);
        assert_eq!(tr.update(&pulled, &here, 5.1), MovementState::Moving);
    }

    #[test]
    fn a_small_drift_at_the_target_is_hovering() {
        let target = Isometry3::identity();
        let mut tr = MovementTracker::new(target, 0.0, MovementThresholds::default());
        // 5 mm: past the hover threshold, inside the moving one; 2 mm from the target.
        let drifted = Isometry3::translation(0.002, 0.0, 0.0);
        let mut tr2 = tr.clone();
        tr2.anchor = Isometry3::translation(-0.003, 0.0, 0.0);
        assert_eq!(tr2.update(&drifted, &target, 0.1), MovementState::Hovering);
        // Still, for a whole window: STOPPED.
        assert_eq!(tr.update(&target, &target, 1.0), MovementState::Stopped);
    }

    #[test]
    fn the_at_target_test_uses_eins_metric() {
        let q = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let t = Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), q);
        let negated = Isometry3::from_parts(t.translation, UnitQuaternion::new_unchecked(-q.into_inner()));
        assert!(at_target(&t, &negated, 0.03, 0.02), "a negated quaternion is at the target (§10 test 11)");
        let off = Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.031), q);
        assert!(!at_target(&off, &t, 0.03, 0.02));
        let near = Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.029), q);
        assert!(at_target(&near, &t, 0.03, 0.02));
    }
}
