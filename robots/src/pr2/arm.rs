//! The PR2 arm chain of robots.md §7.2 (rounded from the public `pr2_description`): from
//! `base_link` (at floor level) through the torso lift, seven joints, to
//! `<s>_gripper_tool_frame`, whose approach axis is its +x.

use crate::kinematics::{origin, Chain, Joint};
use crate::side::Side;
use nalgebra::{Isometry3, Vector3};

/// The neutral joint pose (pan, lift, upper-arm roll, elbow flex, forearm roll, wrist flex,
/// wrist roll), the second IK seed.
pub const NEUTRAL: [f64; 7] = [0.0, 0.5, 0.0, -1.2, 0.0, -0.8, 0.0];

/// `torso_lift_joint` travel (m). Another machine (`pr2_torso`) drives it, so an arm chain is
/// built for the lift it has at the moment.
pub const TORSO_LIFT_RANGE: (f64, f64) = (0.0115, 0.305);

/// From `base_link` to the gripper tool frame with the torso lifted by `lift` metres.
pub fn arm_chain(side: Side, lift: f64) -> Chain {
    let s = side.sign();
    let p = if side == Side::Left { "l" } else { "r" };
    let zero = [0.0; 3];
    let mirrored = |(lo, hi): (f64, f64)| if side == Side::Left { (lo, hi) } else { (-hi, -lo) };
    let joints = vec![
        Joint::revolute(
            &format!("{p}_shoulder_pan_joint"),
            origin([0.0, s * 0.188, 0.0], zero),
            Vector3::z(),
            mirrored((-0.565, 2.135)),
        ),
        Joint::revolute(
            &format!("{p}_shoulder_lift_joint"),
            origin([0.1, 0.0, 0.0], zero),
            Vector3::y(),
            (-0.354, 1.296),
        ),
        Joint::revolute(
            &format!("{p}_upper_arm_roll_joint"),
            Isometry3::identity(),
            Vector3::x(),
            mirrored((-0.65, 3.75)),
        ),
        Joint::revolute(&format!("{p}_elbow_flex_joint"), origin([0.4, 0.0, 0.0], zero), Vector3::y(), (-2.121, -0.15)),
        Joint::continuous(&format!("{p}_forearm_roll_joint"), Isometry3::identity(), Vector3::x()),
        Joint::revolute(&format!("{p}_wrist_flex_joint"), origin([0.321, 0.0, 0.0], zero), Vector3::y(), (-2.0, -0.1)),
        Joint::continuous(&format!("{p}_wrist_roll_joint"), Isometry3::identity(), Vector3::x()),
    ];
    Chain { mount: origin([-0.05, 0.0, 0.739675 + lift], zero), joints, tool: origin([0.18, 0.0, 0.0], zero) }
}
