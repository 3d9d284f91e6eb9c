//! The values capabilities exchange: poses, stamped samples, joint and sensor states.

use nalgebra::Isometry3;

/// A pose in the config frame.
pub type Pose = Isometry3<f64>;

/// A sample and the machine-clock time it was taken.
#[derive(Clone, Debug, PartialEq)]
pub struct Stamped<T> {
    pub stamp: f64,
    pub value: T,
}

/// The degrees of freedom an end effector may change (§4.2): arms all six, a base x, y and yaw,
/// a drone x, y, z and yaw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    Full,
    Planar,
    Flying,
}

impl Dof {
    /// The words of "moves only in …".
    pub fn describe(self) -> &'static str {
        match self {
            Dof::Full => "x, y, z and every rotation",
            Dof::Planar => "x, y and yaw",
            Dof::Flying => "x, y, z and yaw",
        }
    }
}

/// §4.1: arms follow a Cartesian target (`Pose`) or a joint target (`Joints`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlMode {
    Pose,
    Joints,
}

#[derive(Clone, Debug, PartialEq)]
pub struct JointState {
    pub names: Vec<String>,
    pub positions: Vec<f64>,
}

/// A gripper sample; `position` in percent open.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripperState {
    pub position: f64,
    pub moving: bool,
    pub gripping: bool,
}

/// A range sample: the distance, or `None` when nothing is within the sensor's range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeReading {
    pub range: Option<f64>,
}
