//! The capabilities a config can have (robots.md §6.1), as names for messages and switches.

use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Capability {
    EndEffector,
    Arm,
    Gripper,
    Range,
    Camera,
    Head,
    Base,
    Torso,
    Gait,
    Flight,
    Sim,
}

impl Capability {
    pub const ALL: [Capability; 11] = [
        Capability::EndEffector,
        Capability::Arm,
        Capability::Gripper,
        Capability::Range,
        Capability::Camera,
        Capability::Head,
        Capability::Base,
        Capability::Torso,
        Capability::Gait,
        Capability::Flight,
        Capability::Sim,
    ];

    /// The key of `[capabilities]` and the word of "has no … capability".
    pub fn name(self) -> &'static str {
        match self {
            Capability::EndEffector => "end_effector",
            Capability::Arm => "arm",
            Capability::Gripper => "gripper",
            Capability::Range => "range",
            Capability::Camera => "camera",
            Capability::Head => "head",
            Capability::Base => "base",
            Capability::Torso => "torso",
            Capability::Gait => "gait",
            Capability::Flight => "flight",
            Capability::Sim => "sim",
        }
    }
}

impl fmt::Display for Capability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
