//! The shipped configs and sets of `robots/configs/`, embedded, and what `--robot NAME` names.

use std::collections::BTreeMap;

/// Every shipped config: `(name, text)`; the file is `configs/<name>.toml`.
pub const SHIPPED_CONFIGS: &[(&str, &str)] = &[
    ("baxter_left", include_str!("../../configs/baxter_left.toml")),
    ("baxter_right", include_str!("../../configs/baxter_right.toml")),
    ("aibo", include_str!("../../configs/aibo.toml")),
    ("pidrone", include_str!("../../configs/pidrone.toml")),
    ("ardrone", include_str!("../../configs/ardrone.toml")),
    ("pr2_base", include_str!("../../configs/pr2_base.toml")),
    ("pr2_head", include_str!("../../configs/pr2_head.toml")),
    ("pr2_left_arm", include_str!("../../configs/pr2_left_arm.toml")),
    ("pr2_right_arm", include_str!("../../configs/pr2_right_arm.toml")),
    ("pr2_torso", include_str!("../../configs/pr2_torso.toml")),
];

/// `configs/sets.toml`: set name = list of shipped config names.
pub const SETS_TOML: &str = include_str!("../../configs/sets.toml");

/// The text of a shipped config by name (`baxter_left`).
pub fn shipped_config(name: &str) -> Option<&'static str> {
    SHIPPED_CONFIGS.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The sets of `sets.toml`, in name order; empty if the file does not parse (a test pins that
/// it does).
pub fn robot_sets() -> BTreeMap<String, Vec<String>> {
    toml::from_str(SETS_TOML).unwrap_or_default()
}

/// The config names `--robot NAME` starts: a set of `sets.toml`, or one shipped config.
pub fn robot_set(name: &str) -> Option<Vec<String>> {
    if let Some(set) = robot_sets().remove(name) {
        return Some(set);
    }
    shipped_config(name).map(|_| vec![name.to_string()])
}

/// The `(file, text)` sources of `--robot NAME …` (shipped configs) and `--config FILE …` (read
/// from disk), in that order: what every command that loads configs starts from.
pub fn config_sources(robots: &[String], files: &[String]) -> Result<Vec<(String, String)>, String> {
    let mut sources = vec![];
    for name in robots {
        sources.extend(resolve_robot(name)?);
    }
    for file in files {
        let text = std::fs::read_to_string(file).map_err(|e| format!("{file}: cannot read the file: {e}"))?;
        sources.push((file.clone(), text));
    }
    Ok(sources)
}

/// The `(file, text)` sources of `--robot NAME`, files named `configs/<config>.toml`.
pub fn resolve_robot(name: &str) -> Result<Vec<(String, String)>, String> {
    let unknown = || {
        let mut names: Vec<String> = robot_sets().into_keys().collect();
        names.extend(SHIPPED_CONFIGS.iter().map(|(n, _)| n.to_string()));
        format!("unknown robot `{name}` (expected one of: {})", names.join(", "))
    };
    let configs = robot_set(name).ok_or_else(unknown)?;
    configs
        .iter()
        .map(|c| match shipped_config(c) {
            Some(text) => Ok((format!("configs/{c}.toml"), text.to_string())),
            None => Err(format!("configs/sets.toml: set `{name}` names `{c}`, which is not a shipped config")),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_and_single_configs() {
        assert_eq!(robot_set("baxter"), Some(vec!["baxter_left".to_string(), "baxter_right".to_string()]));
        assert_eq!(robot_set("pr2").map(|s| s.len()), Some(5));
        assert_eq!(robot_set("pr2_head"), Some(vec!["pr2_head".to_string()]));
        assert_eq!(robot_set("r2d2"), None);
        let Ok(sources) = resolve_robot("baxter") else { panic!("baxter resolves") };
        assert_eq!(sources[0].0, "configs/baxter_left.toml");
        let e = resolve_robot("r2d2").err().unwrap_or_default();
        assert!(e.starts_with("unknown robot `r2d2` (expected one of: baxter, pr2, baxter_left"), "{e}");
    }
}
