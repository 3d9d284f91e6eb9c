//! The simulator (robots.md §7): scene files, the world and its clock, the per-part models
//! (arms, heads, base, torso, drones, the Aibo), ray casting, and the capability handles.

mod aibo;
mod build;
mod clock;
mod drone;
mod handles;
mod objects;
mod parts;
mod scene;
mod world;

pub use aibo::{AiboSim, GaitCommand, IR_LIMITS};
pub use build::{build, camera_model, home, thresholds};
pub use clock::{SimClock, DT, DT_NS};
pub use drone::DroneSim;
pub use handles::SimPart;
pub use objects::{cast_ray, SimObject};
pub use parts::{ArmKind, ArmSim, BaseSim, CameraSim, EeSim, GripperSim, HeadSim, RangeSim, TorsoSim};
pub use scene::{
    load_scene, parse_scene, shipped_scene, Floor, Scene, SceneError, SceneObject, Shape, Table, Wall, SCENES, TEXTURES,
};
pub use world::{DisplayState, FlatRenderer, Part, PartModel, RobotId, SimEvent, SimWorld, TraceSample};
