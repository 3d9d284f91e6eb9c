//! Putting a robot process together: the builtin table with every robot pack, the scene the
//! configs name (a file on disk, else a shipped scene), and a session from `--robot` names.

use super::session::{MachineSetup, RobotSession};
use super::RobotWords;
use crate::config::{load_configs, resolve_robot, Backend, RobotConfig};
use crate::sim::{load_scene, shipped_scene, Scene};
use back_lang::{Builtins, Registry, RegistryError, WordPack};
use std::path::Path;
use std::sync::Arc;

/// The robot packs, in installation order: the generic words, then one pack per robot kind.
pub fn packs() -> Vec<(&'static str, Box<dyn WordPack>)> {
    vec![
        ("robots", Box::new(RobotWords)),
        ("baxter", Box::new(crate::baxter::BaxterPack)),
        ("aibo", Box::new(crate::aibo::AiboPack)),
        ("drone", Box::new(crate::drone::DronePack)),
    ]
}

/// Installs every robot pack into `registry`.
pub fn install_all(registry: &mut Registry) -> Result<(), RegistryError> {
    for (name, p) in packs() {
        registry.install(name, p.as_ref())?;
    }
    Ok(())
}

/// Core words plus every robot pack (for tests of this crate).
pub fn robot_builtins() -> Result<Arc<Builtins>, RegistryError> {
    let mut r = Registry::new();
    install_all(&mut r)?;
    r.finish()
}

/// The scene of a set of configs: `name` if given, else the first config's `sim.scene`. A file
/// on disk wins; otherwise the shipped scene of that file name.
pub fn scene_for(configs: &[RobotConfig], name: Option<&str>) -> Result<Scene, String> {
    let from_cfg = configs.iter().find_map(|c| c.config.sim.as_ref().and_then(|s| s.scene.clone()));
    let name = name.map(str::to_string).or(from_cfg).unwrap_or_else(|| "scenes/tabletop.toml".into());
    if Path::new(&name).is_file() {
        return load_scene(Path::new(&name)).map_err(|e| e.to_string());
    }
    match shipped_scene(&name) {
        Some(r) => r.map_err(|e| e.to_string()),
        None => Err(format!("scene `{name}`: no such file, and no shipped scene has that name")),
    }
}

/// A session for `--robot NAME` (shipped configs) with an optional scene, for tests and tools.
pub fn session_for_robot(
    builtins: Arc<Builtins>,
    robot: &str,
    scene: Option<&str>,
    setup: MachineSetup,
) -> Result<RobotSession, String> {
    let sources = resolve_robot(robot)?;
    let configs = load_configs(&sources, Some(Backend::Sim), scene.map(str::to_string))
        .map_err(|errs| errs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))?;
    let scene = scene_for(&configs, scene)?;
    RobotSession::new(builtins, &configs, scene, setup).map_err(|e| e.to_string())
}
