//! The Baxter arm chain of robots.md §7.2, from the Baxter URDF that Ein ships: a mount on the
//! torso, seven joints about their local z, the hand; the EE point sits `hand_to_ee` above it.

use crate::kinematics::{origin, Chain, Joint};
use crate::side::Side;
use nalgebra::{Isometry3, Vector3};
use std::f64::consts::FRAC_PI_2;

/// The neutral joint pose (s0, s1, e0, e1, w0, w1, w2), the second IK seed.
pub const NEUTRAL: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

/// The EE point relative to the `<side>_hand` frame (config key `end_effector.hand_to_ee`).
pub const DEFAULT_HAND_TO_EE: [f64; 3] = [0.0, 0.0, 0.028838];

/// One row of the URDF table: the joint's suffix, its origin (xyz, rpy) and limits.
type JointRow = (&'static str, [f64; 3], [f64; 3], (f64, f64));

/// The joints in chain order. Numbers are the URDF's own, so `1.5708` and `0.7854` stay as
/// written there rather than becoming π/2 and π/4.
#[allow(clippy::approx_constant)]
const JOINTS: [JointRow; 7] = [
    ("s0", [0.055695, 0.0, 0.011038], [0.0, 0.0, 0.0], (-1.70168, 1.70168)),
    ("s1", [0.069, 0.0, 0.27035], [-FRAC_PI_2, 0.0, 0.0], (-2.147, 1.047)),
    ("e0", [0.102, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2], (-3.05418, 3.05418)),
    ("e1", [0.069, 0.0, 0.26242], [-FRAC_PI_2, -FRAC_PI_2, 0.0], (-0.05, 2.618)),
    ("w0", [0.10359, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2], (-3.059, 3.059)),
    ("w1", [0.01, 0.0, 0.2707], [-FRAC_PI_2, -FRAC_PI_2, 0.0], (-1.5708, 2.094)),
    ("w2", [0.115975, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2], (-3.059, 3.059)),
];

/// From `base` to the `<side>_hand` frame. The right arm's mount has y and yaw negated.
#[allow(clippy::approx_constant)]
pub fn arm_chain(side: Side) -> Chain {
    let s = side.sign();
    let mount = origin([0.024645, s * 0.219645, 0.118588], [0.0, 0.0, s * 0.7854]);
    let joints = JOINTS
        .iter()
        .map(|(name, xyz, rpy, limits)| {
            Joint::revolute(&format!("{}_{name}", side.name()), origin(*xyz, *rpy), Vector3::z(), *limits)
        })
        .collect();
    Chain { mount, joints, tool: origin([0.0, 0.0, 0.11355], [0.0; 3]) }
}

/// From `base` to the EE point, `hand_to_ee` in the hand frame.
pub fn ee_chain(side: Side, hand_to_ee: [f64; 3]) -> Chain {
    arm_chain(side).with_tool(Isometry3::translation(hand_to_ee[0], hand_to_ee[1], hand_to_ee[2]))
}
