//! Kind, backend and PR2 part as enums, and `RobotConfig`: a resolved config and its capabilities (§6.1).

use super::schema::{Capabilities, Config};
use crate::capability::{Capability, Fence};
use crate::side::Side;
use std::fmt;

/// The robot kinds of §3.1, in the order the spec lists them (messages list them in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Baxter,
    Aibo,
    Pidrone,
    Ardrone,
    Pr2,
}

impl Kind {
    pub const ALL: [Kind; 5] = [Kind::Baxter, Kind::Aibo, Kind::Pidrone, Kind::Ardrone, Kind::Pr2];

    /// The spelling of `kind = "…"` and of `robotType`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Baxter => "baxter",
            Kind::Aibo => "aibo",
            Kind::Pidrone => "pidrone",
            Kind::Ardrone => "ardrone",
            Kind::Pr2 => "pr2",
        }
    }

    pub fn parse(s: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == s)
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which backend implements a config's capabilities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    Sim,
    Ros2,
}

impl Backend {
    pub const ALL: [Backend; 2] = [Backend::Sim, Backend::Ros2];

    pub fn name(self) -> &'static str {
        match self {
            Backend::Sim => "sim",
            Backend::Ros2 => "ros2",
        }
    }

    pub fn parse(s: &str) -> Option<Backend> {
        Backend::ALL.into_iter().find(|b| b.name() == s)
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The part of the PR2 one machine drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pr2Part {
    Base,
    Head,
    LeftArm,
    RightArm,
    Torso,
}

impl Pr2Part {
    pub const ALL: [Pr2Part; 5] = [Pr2Part::Base, Pr2Part::Head, Pr2Part::LeftArm, Pr2Part::RightArm, Pr2Part::Torso];

    pub fn name(self) -> &'static str {
        match self {
            Pr2Part::Base => "base",
            Pr2Part::Head => "head",
            Pr2Part::LeftArm => "left_arm",
            Pr2Part::RightArm => "right_arm",
            Pr2Part::Torso => "torso",
        }
    }

    pub fn parse(s: &str) -> Option<Pr2Part> {
        Pr2Part::ALL.into_iter().find(|p| p.name() == s)
    }

    /// The arm's side; `None` for the parts that are not arms.
    pub fn side(self) -> Option<Side> {
        match self {
            Pr2Part::LeftArm => Some(Side::Left),
            Pr2Part::RightArm => Some(Side::Right),
            _ => None,
        }
    }
}

impl fmt::Display for Pr2Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The capabilities of §6.1 for a kind (and PR2 part), before `[capabilities]` switches any off;
/// `Sim` is not here because it depends on the backend, not the kind.
pub fn kind_capabilities(kind: Kind, part: Option<Pr2Part>) -> &'static [Capability] {
    use Capability::*;
    match (kind, part) {
        (Kind::Baxter, _) => &[EndEffector, Arm, Gripper, Range, Camera, Head],
        (Kind::Aibo, _) => &[Gait],
        (Kind::Pidrone | Kind::Ardrone, _) => &[EndEffector, Range, Camera, Flight],
        (Kind::Pr2, Some(Pr2Part::Base)) => &[EndEffector, Base],
        (Kind::Pr2, Some(Pr2Part::Head)) => &[Head],
        (Kind::Pr2, Some(Pr2Part::LeftArm | Pr2Part::RightArm)) => &[EndEffector, Arm, Gripper, Camera],
        (Kind::Pr2, Some(Pr2Part::Torso)) => &[Torso],
        // A PR2 config without a part never validates; it has nothing.
        (Kind::Pr2, None) => &[],
    }
}

/// The `[capabilities]` switch of `c`; `None` for `Sim`, which has no switch.
pub(crate) fn capability_switch(caps: &Capabilities, c: Capability) -> Option<bool> {
    match c {
        Capability::EndEffector => caps.end_effector,
        Capability::Arm => caps.arm,
        Capability::Gripper => caps.gripper,
        Capability::Range => caps.range,
        Capability::Camera => caps.camera,
        Capability::Head => caps.head,
        Capability::Base => caps.base,
        Capability::Torso => caps.torso,
        Capability::Gait => caps.gait,
        Capability::Flight => caps.flight,
        Capability::Sim => None,
    }
}

/// The field of `[capabilities]` for `c`; `None` for `Sim`.
pub(crate) fn capability_switch_mut(caps: &mut Capabilities, c: Capability) -> Option<&mut Option<bool>> {
    Some(match c {
        Capability::EndEffector => &mut caps.end_effector,
        Capability::Arm => &mut caps.arm,
        Capability::Gripper => &mut caps.gripper,
        Capability::Range => &mut caps.range,
        Capability::Camera => &mut caps.camera,
        Capability::Head => &mut caps.head,
        Capability::Base => &mut caps.base,
        Capability::Torso => &mut caps.torso,
        Capability::Gait => &mut caps.gait,
        Capability::Flight => &mut caps.flight,
        Capability::Sim => return None,
    })
}

/// A config that passed validation, with every key its kind uses filled in from the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotConfig {
    /// The resolved config: every key of its kind is `Some`, quaternions are normalised, and the
    /// backend and scene overrides of the command line are applied.
    pub config: Config,
    /// The file it came from, as messages name it (`configs/baxter_left.toml`).
    pub file: String,
    pub kind: Kind,
    pub backend: Backend,
    /// Baxter's `side`, or the side of a PR2 arm's `part`.
    pub side: Option<Side>,
    pub part: Option<Pr2Part>,
}

impl RobotConfig {
    /// The machine name.
    pub fn name(&self) -> &str {
        &self.config.name
    }

    /// Whether the config has capability `c`: the kind's capabilities of §6.1 less those
    /// `[capabilities]` switches off; `Sim` exactly when the backend is the simulator.
    pub fn has(&self, c: Capability) -> bool {
        if c == Capability::Sim {
            return self.backend == Backend::Sim;
        }
        kind_capabilities(self.kind, self.part).contains(&c)
            && self.config.capabilities.as_ref().and_then(|caps| capability_switch(caps, c)) != Some(false)
    }

    /// The workspace box; an axis the config has no bound for (the PR2 base's z) is unbounded.
    pub fn fence(&self) -> Fence {
        let pair = |r: Option<[f64; 2]>| r.map(|[lo, hi]| (lo, hi));
        match &self.config.fence {
            Some(f) => Fence { x: pair(f.x), y: pair(f.y), z: pair(f.z) },
            None => Fence { x: None, y: None, z: None },
        }
    }

    /// "baxter", "pr2 left_arm": the kind (and part) as messages describe a config.
    pub fn description(&self) -> String {
        describe(self.kind, self.part)
    }
}

/// "baxter", "pr2 left_arm".
pub(crate) fn describe(kind: Kind, part: Option<Pr2Part>) -> String {
    match part {
        Some(p) => format!("{kind} {p}"),
        None => kind.name().to_string(),
    }
}

/// "a" or "an" before a word.
pub(crate) fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for k in Kind::ALL {
            assert_eq!(Kind::parse(k.name()), Some(k));
        }
        for b in Backend::ALL {
            assert_eq!(Backend::parse(b.name()), Some(b));
        }
        for p in Pr2Part::ALL {
            assert_eq!(Pr2Part::parse(p.name()), Some(p));
        }
        assert_eq!(Kind::parse("baxtor"), None);
        assert_eq!(Pr2Part::RightArm.side(), Some(Side::Right));
        assert_eq!(Pr2Part::Torso.side(), None);
    }

    #[test]
    fn the_capability_table_of_the_spec() {
        assert!(kind_capabilities(Kind::Baxter, None).contains(&Capability::Head));
        assert!(!kind_capabilities(Kind::Pr2, Some(Pr2Part::LeftArm)).contains(&Capability::Range));
        assert_eq!(kind_capabilities(Kind::Aibo, None), &[Capability::Gait]);
        assert!(kind_capabilities(Kind::Ardrone, None).contains(&Capability::Flight));
    }
}
