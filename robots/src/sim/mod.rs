//! The simulator (robots.md §7). Built so far: scene files (§3.4); the world, clock and part
//! models arrive with the robots issue.

mod scene;

pub use scene::{
    load_scene, parse_scene, shipped_scene, Floor, Scene, SceneError, SceneObject, Shape, Table, Wall, SCENES, TEXTURES,
};
