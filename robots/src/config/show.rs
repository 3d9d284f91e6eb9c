//! `back config show`: a resolved config printed as TOML that reads back to the same config.

use super::kinds::RobotConfig;

/// The resolved config as TOML. Reading it back (and resolving it again) gives an equal
/// `Config`: every key is written, floats in Rust's shortest round-trip form.
pub fn show(cfg: &RobotConfig) -> String {
    match toml::to_string(&cfg.config) {
        Ok(text) => text,
        // Every value of the schema serialises; say so rather than panic if one ever does not.
        Err(e) => format!("# {}: cannot show the config: {e}\n", cfg.file),
    }
}
