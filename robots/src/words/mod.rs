//! Binds capabilities to Back words: one declarative table per capability (name, stack effect,
//! what it needs, one-line doc), from which registration and `help` are generated; the machine
//! state natives share; the waits; and the scheduler that runs robot machines with the sim.

mod arm;
mod end_effector;
mod head;
mod machines;
mod paths;
#[cfg(feature = "ros2")]
mod serve;
mod session;
mod setup;
mod sim;
mod state;
mod wait;

pub use session::{prelude, Event, MachineSetup, RobotSession, SessionError};
pub use setup::{install_all, packs, robot_builtins, scene_for, session_for_robot};
pub use state::{MachineStatus, RemoteStatus, RobotMachine, RobotRef, Shared};
pub use wait::Wait;

/// Starts one of the robot waits with a timeout (robot packs use it).
pub fn start_wait(ctx: &mut Ctx, wait: Wait, timeout: f64) -> Result<(), RuntimeError> {
    wait::start(ctx, wait, timeout, 0.0, 0.0)
}

use crate::capability::{Capability, Pose, RobotError};
use crate::config::Kind;
use crate::kinematics::{isometry_from_pose, pose_from_isometry};
use back_lang::{Ctx, Registry, RegistryError, RuntimeError, Value, WordPack};
use std::rc::Rc;

/// What a word needs of its machine's config.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Needs {
    /// Any robot machine.
    Robot,
    Cap(Capability),
    /// A capability, on one robot kind.
    KindCap(Kind, Capability),
    /// One robot kind.
    Kind(Kind),
}

/// One row of a word table.
#[derive(Clone, Copy)]
pub struct RobotWord {
    pub name: &'static str,
    pub effect: &'static str,
    pub needs: Needs,
    pub doc: &'static str,
    pub f: fn(&mut Ctx, &RobotRef) -> Result<(), RuntimeError>,
}

/// Shorthand for a table row.
pub const fn w(
    name: &'static str,
    effect: &'static str,
    needs: Needs,
    doc: &'static str,
    f: fn(&mut Ctx, &RobotRef) -> Result<(), RuntimeError>,
) -> RobotWord {
    RobotWord { name, effect, needs, doc, f }
}

/// The help text: the doc, then what the word needs.
fn full_doc(word: &RobotWord) -> String {
    let needs = match word.needs {
        Needs::Robot => "any robot config".to_string(),
        Needs::Cap(c) => format!("needs the {c} capability"),
        Needs::KindCap(k, c) => format!("{} only; needs the {c} capability", k.name()),
        Needs::Kind(k) => format!("{} only", k.name()),
    };
    format!("{} ({needs})", word.doc)
}

/// Registers a table: each native finds its machine's robot state, checks what the word needs,
/// then runs the row's function.
pub fn register_table(registry: &mut Registry, table: &'static [RobotWord]) -> Result<(), RegistryError> {
    for word in table {
        registry.word(word.name, word.effect).doc(&full_doc(word)).native(move |ctx| {
            let robot = robot_of(ctx)?;
            check_needs(ctx, &robot, word.needs)?;
            (word.f)(ctx, &robot)
        })?;
    }
    Ok(())
}

/// The robot state of the running machine, or the error for a machine without a config.
pub fn robot_of(ctx: &mut Ctx) -> Result<RobotRef, RuntimeError> {
    match ctx.ext::<RobotRef>() {
        Some(r) => Ok(r.clone()),
        None => Err(ctx.error("this machine has no robot config (start `back` with --robot or --config)")),
    }
}

fn check_needs(ctx: &Ctx, robot: &RobotRef, needs: Needs) -> Result<(), RuntimeError> {
    let r = robot.borrow();
    let cfg = &r.handles.config;
    let wrong_kind = |expected: Kind| {
        fail(
            ctx,
            RobotError::WrongKind {
                config: cfg.name().into(),
                kind: cfg.kind.name().into(),
                expected: expected.name().into(),
            },
        )
    };
    let no_cap = |c: Capability| {
        fail(ctx, RobotError::NoCapability { config: cfg.name().into(), capability: capability_words(c).into() })
    };
    match needs {
        Needs::Robot => Ok(()),
        Needs::Cap(c) => {
            if r.handles.has(c) {
                Ok(())
            } else {
                Err(no_cap(c))
            }
        }
        Needs::KindCap(k, c) => {
            if cfg.kind != k {
                Err(wrong_kind(k))
            } else if !r.handles.has(c) {
                Err(no_cap(c))
            } else {
                Ok(())
            }
        }
        Needs::Kind(k) => {
            if cfg.kind == k {
                Ok(())
            } else {
                Err(wrong_kind(k))
            }
        }
    }
}

/// The capability as "has no … capability" words it.
fn capability_words(c: Capability) -> &'static str {
    match c {
        Capability::EndEffector => "end-effector",
        Capability::Base => "mobile base",
        other => other.name(),
    }
}

/// `` `W`: MESSAGE `` for a robot error.
pub fn fail(ctx: &Ctx, e: RobotError) -> RuntimeError {
    ctx.error(e)
}

/// A language pose as an isometry; `what` names the argument in the error.
pub fn to_pose(ctx: &Ctx, p: &[f64; 7]) -> Result<Pose, RuntimeError> {
    for (name, v) in ["px", "py", "pz", "qx", "qy", "qz", "qw"].iter().zip(p) {
        if !v.is_finite() {
            return Err(fail(ctx, RobotError::NotFinite { what: name.to_string(), value: *v }));
        }
    }
    let len = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
    if len < 0.5 {
        return Err(fail(
            ctx,
            RobotError::OutOfRange {
                what: "quaternion length".into(),
                value: len,
                range: "[0.5, …) (it is normalised)".into(),
            },
        ));
    }
    isometry_from_pose(p).ok_or_else(|| ctx.error("not a pose"))
}

pub fn pose_value(p: &Pose) -> Value {
    Value::EePose(Rc::new(pose_from_isometry(p)))
}

/// `RobotWords`: the generic robot words of every config (robots.md §6.2–§6.7, §6.10).
pub struct RobotWords;

impl WordPack for RobotWords {
    fn install(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        for t in generic_tables() {
            register_table(registry, t)?;
        }
        paths::install_pure(registry)?;
        registry.word(wait::POLL_WORD, "( start deadline a b code -- )").doc(wait::POLL_DOC).native(wait::poll)?;
        Ok(())
    }
}

/// The tables of `RobotWords`.
pub fn generic_tables() -> Vec<&'static [RobotWord]> {
    vec![machines::WORDS, end_effector::WORDS, arm::WORDS, head::WORDS, sim::WORDS, paths::WORDS]
}
