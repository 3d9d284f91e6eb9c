//! Config files (robots.md §3): the serde schema, the defaults of each robot kind, validation
//! with file, line and key in every message, the shipped configs and sets.

mod defaults;
mod fields;
mod kinds;
mod schema;
mod shipped;
mod show;
mod validate;

pub use defaults::{default_topics, defaults};
pub use kinds::{kind_capabilities, Backend, Kind, Pr2Part, RobotConfig};
pub use schema::*;
pub use shipped::{config_sources, resolve_robot, robot_set, robot_sets, shipped_config, SETS_TOML, SHIPPED_CONFIGS};
pub use show::show;
pub use validate::{load_configs, ConfigError};
