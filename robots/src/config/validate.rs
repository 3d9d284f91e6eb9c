//! Reading and checking configs (robots.md §3.2 rules 1–8), every message with file, line and key.

use super::defaults::{defaults, hardware_joints, hardware_maxima, hardware_ranges};
use super::fields::{section, Section};
use super::kinds::{article, describe, Backend, Kind, Pr2Part, RobotConfig};
use super::schema::*;
use crate::capability::RobotError;
use crate::kinematics::{isometry_from_pose, solve_from_seeds, Chain, IkParams};
use crate::side::Side;
use crate::{baxter, pr2};
use std::fmt;
use toml::de::{DeString, DeTable, DeValue};
use toml::Spanned;

/// One problem with one config file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// The file as messages name it.
    pub file: String,
    /// The line of the key the problem is about, where the file has that key.
    pub line: Option<usize>,
    /// The dotted key (`end_effector.max_speed`), where the problem is about one.
    pub key: Option<String>,
    /// The whole one-line message, file and line included.
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ConfigError {}

fn config_error(file: &str, line: Option<usize>, key: Option<String>, message: impl fmt::Display) -> ConfigError {
    let message = match line {
        Some(l) => format!("{file}:{l}: {message}"),
        None => format!("{file}: {message}"),
    };
    ConfigError { file: file.into(), line, key, message }
}

/// `` `name` `` at the top level, `` `[end_effector] max_speed` `` in a section.
fn key_name(path: &[&str]) -> String {
    match path.split_last() {
        None => String::new(),
        Some((k, [])) => format!("`{k}`"),
        Some((k, init)) => format!("`[{}] {k}`", init.join(".")),
    }
}

/// `` `[end_effector] max_speed = 5.0` ``.
fn assignment(path: &[&str], value: impl fmt::Display) -> String {
    match path.split_last() {
        None => String::new(),
        Some((k, [])) => format!("`{k} = {value}`"),
        Some((k, init)) => format!("`[{}] {k} = {value}`", init.join(".")),
    }
}

/// A pair as configs write it: `[1.2, -0.75]`.
fn pair(r: [f64; 2]) -> String {
    format!("[{:?}, {:?}]", r[0], r[1])
}

fn get<'t, 'a>(table: &'t DeTable<'a>, key: &str) -> Option<(&'t Spanned<DeString<'a>>, &'t Spanned<DeValue<'a>>)> {
    table.iter().find(|(k, _)| k.get_ref().as_ref() == key)
}

/// One file: its name, its text and the parsed document with the position of every key.
struct Source<'a> {
    file: &'a str,
    text: &'a str,
    doc: DeTable<'a>,
}

impl<'a> Source<'a> {
    fn line_at(&self, offset: usize) -> usize {
        self.text.get(..offset).map_or(1, |t| t.matches('\n').count() + 1)
    }

    fn entry(&self, path: &[&str]) -> Option<(&Spanned<DeString<'a>>, &Spanned<DeValue<'a>>)> {
        let (last, init) = path.split_last()?;
        let mut table = &self.doc;
        for k in init {
            match get(table, k)?.1.get_ref() {
                DeValue::Table(t) => table = t,
                _ => return None,
            }
        }
        get(table, last)
    }

    /// The line of the key at `path`, when the file writes it.
    fn line(&self, path: &[&str]) -> Option<usize> {
        self.entry(path).map(|(k, _)| self.line_at(k.span().start))
    }

    fn error(&self, path: &[&str], message: impl fmt::Display) -> ConfigError {
        config_error(self.file, self.line(path), Some(path.join(".")), message)
    }

    /// An error about `path` placed at the first of `lines` the file has (a default pose that
    /// falls outside a fence the file sets is reported at the fence).
    fn error_near(&self, path: &[&str], lines: &[&[&str]], message: impl fmt::Display) -> ConfigError {
        let line = lines.iter().find_map(|p| self.line(p));
        config_error(self.file, line, Some(path.join(".")), message)
    }
}

/// The key path of the value at byte `offset` (innermost key first found), for serde's errors.
fn path_at(table: &DeTable<'_>, offset: usize) -> Vec<String> {
    for (k, v) in table.iter() {
        if let DeValue::Table(t) = v.get_ref() {
            let inner = path_at(t, offset);
            if !inner.is_empty() {
                return std::iter::once(k.get_ref().to_string()).chain(inner).collect();
            }
        }
        if k.span().contains(&offset) || v.span().contains(&offset) || v.span().start == offset {
            return vec![k.get_ref().to_string()];
        }
    }
    vec![]
}

/// Serde's "expected" in the words of §3.2 ("a number", "a table").
fn expected_words(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" => "a non-negative integer".into(),
        "i8" | "i16" | "i32" | "i64" => "an integer".into(),
        "a sequence" => "an array".into(),
        "a map" => "a table".into(),
        e if e.starts_with("struct ") => "a table".into(),
        e => match e.strip_prefix("an array of length ") {
            Some(n) => format!("an array of {n} items"),
            None => e.into(),
        },
    }
}

/// Serde's "found" part: `string "x"` → "a string", ``floating point `1.5` `` → "1.5".
fn found_words(found: &str) -> String {
    if found.starts_with("string") {
        return "a string".into();
    }
    if let (Some(a), Some(b)) = (found.find('`'), found.rfind('`')) {
        if a < b {
            return found[a + 1..b].to_string();
        }
    }
    match found {
        "sequence" => "an array".into(),
        "map" => "a table".into(),
        f => f.into(),
    }
}

/// A serde error of the schema, as "`[end_effector] max_speed` must be a number, found a
/// string" at the line of the key (§3.2 rule 3).
fn schema_error(src: &Source<'_>, e: &toml::de::Error) -> ConfigError {
    let raw = e.message().trim_end().to_string();
    let Some(span) = e.span() else { return config_error(src.file, None, None, raw) };
    let path_owned = path_at(&src.doc, span.start);
    let path: Vec<&str> = path_owned.iter().map(String::as_str).collect();
    if path.is_empty() {
        return config_error(src.file, Some(src.line_at(span.start)), None, raw);
    }
    // An item inside an array has a span of its own, inside the key's value.
    let inside = src.entry(&path).is_some_and(|(_, v)| v.span() != span);
    let key = key_name(&path);
    let text = if let Some(rest) = raw.strip_prefix("invalid type: ").or_else(|| raw.strip_prefix("invalid value: ")) {
        match rest.split_once(", expected ") {
            Some((found, expected)) if inside => {
                format!("{key}: each item must be {}, found {}", expected_words(expected), found_words(found))
            }
            Some((found, expected)) => {
                format!("{key} must be {}, found {}", expected_words(expected), found_words(found))
            }
            None => format!("{key}: {rest}"),
        }
    } else if let Some(rest) = raw.strip_prefix("invalid length ") {
        match rest.split_once(", expected ") {
            Some((n, expected)) => format!("{key} must be {}, found {n}", expected_words(expected)),
            None => format!("{key}: {raw}"),
        }
    } else if raw.contains("untagged enum Network") {
        format!("{key} must be \"loopback\", \"all\" or a list of addresses")
    } else {
        format!("{key}: {raw}")
    };
    src.error(&path, text)
}

/// Rule 2: every key of the file is a key of the schema.
fn unknown_keys<'t>(src: &Source<'_>, table: &'t DeTable<'_>, here: &[&'t str], errs: &mut Vec<ConfigError>) {
    let Section::Struct(fields) = section(here) else { return };
    for (k, v) in table.iter() {
        let name = k.get_ref().as_ref();
        if !fields.contains(&name) {
            let place = if here.is_empty() { String::new() } else { format!(" in [{}]", here.join(".")) };
            let msg = format!("unknown key `{name}`{place} (expected one of: {})", fields.join(", "));
            errs.push(config_error(src.file, Some(src.line_at(k.span().start)), Some(join(here, name)), msg));
            continue;
        }
        if let DeValue::Table(t) = v.get_ref() {
            let inner: Vec<&str> = here.iter().copied().chain([name]).collect();
            unknown_keys(src, t, &inner, errs);
        }
    }
}

fn join(path: &[&str], key: &str) -> String {
    path.iter().copied().chain([key]).collect::<Vec<_>>().join(".")
}

/// Keys a file may set that have no default (so are absent from a resolved config unless set).
fn optional_without_default(path: &[&str]) -> bool {
    matches!(
        path,
        ["other_arm"]
            | ["sim", "seed"]
            | ["end_effector", "crane1" | "shrug" | "handing" | "calibration" | "back_scanning"]
    )
}

/// What the config is, for messages: kind, part and side.
struct What {
    kind: Kind,
    part: Option<Pr2Part>,
    side: Option<Side>,
}

impl What {
    /// "a baxter config", "a pr2 head config", "an aibo config".
    fn a_config(&self) -> String {
        let d = describe(self.kind, self.part);
        format!("{} {d} config", article(&d))
    }
}

/// Keys the schema knows but this kind does not use: `[flight]` on a Baxter, `[head] tilt` on a
/// Baxter, `[fence] z` on the PR2 base, a capability the kind lacks, a topic or joint it has not.
fn inapplicable_keys<'t>(
    src: &Source<'_>,
    user: &'t DeTable<'_>,
    dflt: &toml::Table,
    here: &[&'t str],
    what: &What,
    errs: &mut Vec<ConfigError>,
) {
    for (k, v) in user.iter() {
        let name = k.get_ref().as_ref();
        let full: Vec<&str> = here.iter().copied().chain([name]).collect();
        let line = Some(src.line_at(k.span().start));
        let key = Some(full.join("."));
        if optional_without_default(&full) {
            continue;
        }
        if here == ["joints"] {
            let joints = hardware_joints(what.kind, what.side, what.part);
            if !joints.iter().any(|(j, _)| j == name) {
                let names: Vec<&str> = joints.iter().map(|(j, _)| j.as_str()).collect();
                let msg = format!("unknown joint `{name}` in [joints] (expected one of: {})", names.join(", "));
                errs.push(config_error(src.file, line, key, msg));
            }
            continue;
        }
        match dflt.get(name) {
            Some(toml::Value::Table(d)) => {
                if let DeValue::Table(t) = v.get_ref() {
                    inapplicable_keys(src, t, d, &full, what, errs);
                }
            }
            Some(_) => {}
            None if here == ["ros2", "topics"] => {
                let names: Vec<&str> = dflt.keys().map(String::as_str).collect();
                let msg = format!("unknown key `{name}` in [ros2.topics] (expected one of: {})", names.join(", "));
                errs.push(config_error(src.file, line, key, msg));
            }
            None if here == ["capabilities"] => {
                let msg = format!("{}: {} has no {name} capability", key_name(&full), what.a_config());
                errs.push(config_error(src.file, line, key, msg));
            }
            None => {
                let shown = if here.is_empty() && matches!(v.get_ref(), DeValue::Table(_)) {
                    format!("`[{name}]`")
                } else {
                    key_name(&full)
                };
                let msg = format!("{shown} does not apply to {}", what.a_config());
                errs.push(config_error(src.file, line, key, msg));
            }
        }
    }
}

/// Deep merge: the file's keys over the defaults, tables merged key by key.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

fn to_table(config: &Config) -> Result<toml::Table, String> {
    match toml::Value::try_from(config) {
        Ok(toml::Value::Table(t)) => Ok(t),
        Ok(_) => Err("a config is not a table".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Rule 5's "numbers finite": every float of the resolved config, reported once per key.
fn non_finite(src: &Source<'_>, table: &toml::Table, path: &mut Vec<String>, errs: &mut Vec<ConfigError>) {
    fn bad(v: &toml::Value) -> Option<f64> {
        match v {
            toml::Value::Float(f) if !f.is_finite() => Some(*f),
            toml::Value::Array(a) => a.iter().find_map(bad),
            _ => None,
        }
    }
    for (k, v) in table {
        path.push(k.clone());
        if let toml::Value::Table(t) = v {
            non_finite(src, t, path, errs);
        } else if let Some(f) = bad(v) {
            let p: Vec<&str> = path.iter().map(String::as_str).collect();
            // As TOML writes them: nan, inf, -inf.
            let shown = if f.is_nan() { "nan".to_string() } else { format!("{f}").to_lowercase() };
            errs.push(src.error(&p, format!("{} must be finite, found {shown}", key_name(&p))));
        }
        path.pop();
    }
}

/// Machine names and `other_arm`: `[a-z][a-z0-9_]*`.
fn valid_name(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// Rule 7: `/`-separated names of `[A-Za-z0-9_]`, starting with `/`.
fn valid_topic(s: &str) -> bool {
    match s.strip_prefix('/') {
        Some(rest) => {
            rest.split('/').all(|seg| !seg.is_empty() && seg.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        }
        None => false,
    }
}

/// The value checks of rule 5 on a resolved config.
struct Checks<'s, 'a> {
    src: &'s Source<'a>,
    errs: Vec<ConfigError>,
}

impl Checks<'_, '_> {
    /// `ok(v)` must hold for a finite `v` (non-finite values have their own message).
    fn num(&mut self, path: &[&str], v: Option<f64>, ok: impl Fn(f64) -> bool, want: &str) {
        if let Some(v) = v {
            if v.is_finite() && !ok(v) {
                self.errs.push(self.src.error(path, format!("{} must be {want}", assignment(path, format!("{v:?}")))));
            }
        }
    }

    fn positive(&mut self, path: &[&str], v: Option<f64>) {
        self.num(path, v, |v| v > 0.0, "positive");
    }

    fn non_negative(&mut self, path: &[&str], v: Option<f64>) {
        self.num(path, v, |v| v >= 0.0, "zero or more");
    }

    fn each_positive(&mut self, path: &[&str], v: Option<&[f64]>) {
        if let Some(v) = v {
            if v.iter().all(|x| x.is_finite()) && !v.iter().all(|x| *x > 0.0) {
                self.errs.push(self.src.error(path, format!("{} must hold positive numbers", key_name(path))));
            }
        }
    }

    /// `[lo, hi]` with lo < hi; `true` when it is a usable range.
    fn range(&mut self, path: &[&str], r: Option<[f64; 2]>) -> bool {
        let Some(r) = r else { return false };
        if !(r[0].is_finite() && r[1].is_finite()) {
            return false;
        }
        if r[0] >= r[1] {
            self.errs.push(self.src.error(path, format!("{} must have lo < hi", assignment(path, pair(r)))));
            return false;
        }
        true
    }

    /// A range that may tighten the hardware travel `[lo, hi]` but not widen it.
    fn within(&mut self, path: &[&str], r: Option<[f64; 2]>, hw: (f64, f64), what: &str) {
        if self.range(path, r) {
            if let Some(r) = r {
                if r[0] < hw.0 || r[1] > hw.1 {
                    self.errs.push(self.src.error(
                        path,
                        format!(
                            "{} is outside the hardware limits {} ({what} may only be tightened)",
                            assignment(path, pair(r)),
                            pair([hw.0, hw.1])
                        ),
                    ));
                }
            }
        }
    }

    fn one_of(&mut self, path: &[&str], v: Option<&str>, what: &str, choices: &[&str]) {
        if let Some(v) = v {
            if !choices.contains(&v) {
                self.errs.push(
                    self.src.error(path, format!("unknown {what} `{v}` (expected one of: {})", choices.join(", "))),
                );
            }
        }
    }

    fn all(&mut self, c: &Config, what: &What) {
        if !valid_name(&c.name) {
            let msg = format!("{} must match [a-z][a-z0-9_]*", assignment(&["name"], format!("{:?}", c.name)));
            self.errs.push(self.src.error(&["name"], msg));
        }
        if let Some(o) = &c.other_arm {
            if !valid_name(o) {
                let msg = format!("{} must match [a-z][a-z0-9_]*", assignment(&["other_arm"], format!("{o:?}")));
                self.errs.push(self.src.error(&["other_arm"], msg));
            }
        }
        if let Some(ee) = &c.end_effector {
            let in_unit = |v: f64| v > 0.0 && v <= 1.0;
            self.num(&["end_effector", "grid_size"], ee.grid_size, in_unit, "in (0, 1]");
            self.num(&["end_effector", "speed_ratio"], ee.speed_ratio, in_unit, "in (0, 1]");
            self.positive(&["end_effector", "max_speed"], ee.max_speed);
            self.positive(&["end_effector", "max_angular_speed"], ee.max_angular_speed);
            self.positive(&["end_effector", "wait_timeout_s"], ee.wait_timeout_s);
        }
        if let Some(f) = &c.fence {
            self.range(&["fence", "x"], f.x);
            self.range(&["fence", "y"], f.y);
            self.range(&["fence", "z"], f.z);
        }
        if let Some(joints) = &c.joints {
            let hw = hardware_joints(what.kind, what.side, what.part);
            for (name, r) in joints {
                if let Some((_, limits)) = hw.iter().find(|(j, _)| j == name) {
                    self.within(&["joints", name], Some(*r), *limits, "joint limits");
                }
            }
        }
        if let Some(t) = &c.table {
            if let (Some(lo), Some(hi)) = (t.min_height, t.max_height) {
                self.num(&["table", "max_height"], Some(hi), |hi| !lo.is_finite() || hi > lo, "above min_height");
            }
            if let Some(n) = t.heights {
                if n < 2 {
                    let msg = format!("{} must be at least 2", assignment(&["table", "heights"], n));
                    self.errs.push(self.src.error(&["table", "heights"], msg));
                }
            }
        }
        if let Some(g) = &c.gripper {
            self.positive(&["gripper", "max_opening_m"], g.max_opening_m);
            self.non_negative(&["gripper", "finger_length_m"], g.finger_length_m);
            self.positive(&["gripper", "stroke_time_s"], g.stroke_time_s);
            self.one_of(&["gripper", "native_unit"], g.native_unit.as_deref(), "gripper unit", &["percent", "metres"]);
        }
        if let Some(r) = &c.range {
            self.non_negative(&["range", "min_range"], r.min_range);
            if let (Some(lo), Some(hi)) = (r.min_range, r.max_range) {
                self.num(&["range", "max_range"], Some(hi), |hi| !lo.is_finite() || hi > lo, "above min_range");
            }
            self.non_negative(&["range", "noise_sigma"], r.noise_sigma);
            self.positive(&["range", "rate_hz"], r.rate_hz);
        }
        if let Some(cam) = &c.camera {
            for (key, v) in [("width", cam.width), ("height", cam.height)] {
                if v == Some(0) {
                    let msg = format!("{} must be positive", assignment(&["camera", key], 0));
                    self.errs.push(self.src.error(&["camera", key], msg));
                }
            }
            self.each_positive(&["camera", "mu"], cam.mu.as_ref().map(|m| &m[..]));
            if let Some(crop) = cam.crop {
                if crop.iter().all(|v| v.is_finite()) && crop.iter().any(|v| *v < 0.0) {
                    let msg = format!("{} must hold numbers of zero or more", key_name(&["camera", "crop"]));
                    self.errs.push(self.src.error(&["camera", "crop"], msg));
                }
            }
            self.positive(&["camera", "rate_hz"], cam.rate_hz);
        }
        for (section, key, lo, hi) in hardware_ranges(what.kind, what.part) {
            let r = match (section, key) {
                ("head", "pan") => c.head.as_ref().and_then(|h| h.pan),
                ("head", "tilt") => c.head.as_ref().and_then(|h| h.tilt),
                ("torso", "range") => c.torso.as_ref().and_then(|t| t.range),
                _ => None,
            };
            self.within(&[section, key], r, (lo, hi), "the travel");
        }
        if let Some(h) = &c.head {
            self.positive(&["head", "max_speed"], h.max_speed);
            self.positive(&["head", "grid_size"], h.grid_size);
            self.positive(&["head", "nod_time_s"], h.nod_time_s);
        }
        if let Some(b) = &c.base {
            self.positive(&["base", "twist_timeout_s"], b.twist_timeout_s);
        }
        if let Some(t) = &c.torso {
            self.positive(&["torso", "max_speed"], t.max_speed);
            self.positive(&["torso", "grid_size"], t.grid_size);
        }
        if let Some(f) = &c.flight {
            self.positive(&["flight", "takeoff_height"], f.takeoff_height);
            self.positive(&["flight", "climb_rate"], f.climb_rate);
            self.positive(&["flight", "descent_rate"], f.descent_rate);
            self.non_negative(&["flight", "min_flight_height"], f.min_flight_height);
            if let (Some(lo), Some(h)) = (f.min_flight_height, f.takeoff_height) {
                self.num(
                    &["flight", "takeoff_height"],
                    Some(h),
                    |h| !lo.is_finite() || h > lo,
                    "above min_flight_height",
                );
            }
            if let (Some(h), Some([_, top])) = (f.takeoff_height, c.fence.as_ref().and_then(|f| f.z)) {
                self.num(&["flight", "takeoff_height"], Some(h), |h| !top.is_finite() || h <= top, "inside the fence");
            }
        }
        if let Some(a) = &c.aibo {
            self.positive(&["aibo", "pose_grid_deg"], a.pose_grid_deg);
            self.positive(&["aibo", "joint_speed_deg_s"], a.joint_speed_deg_s);
            self.positive(&["aibo", "walk_s_per_m"], a.walk_s_per_m);
            self.positive(&["aibo", "turn_s_per_rev"], a.turn_s_per_rev);
        }
        for m in hardware_maxima(what.kind, what.part) {
            let v = match (m.section, m.key) {
                ("end_effector", "max_speed") => c.end_effector.as_ref().and_then(|e| e.max_speed),
                ("end_effector", "max_angular_speed") => c.end_effector.as_ref().and_then(|e| e.max_angular_speed),
                ("head", "max_speed") => c.head.as_ref().and_then(|h| h.max_speed),
                ("torso", "max_speed") => c.torso.as_ref().and_then(|t| t.max_speed),
                ("aibo", "joint_speed_deg_s") => c.aibo.as_ref().and_then(|a| a.joint_speed_deg_s),
                _ => None,
            };
            if let Some(v) = v.filter(|v| v.is_finite() && *v > m.limit) {
                let path = [m.section, m.key];
                let msg = format!(
                    "{} exceeds the {} hardware limit {:?} {}",
                    assignment(&path, format!("{v:?}")),
                    describe(what.kind, what.part),
                    m.limit,
                    m.unit
                );
                self.errs.push(self.src.error(&path, msg));
            }
        }
        if let Some(m) = &c.movement {
            let keys = [
                ("w1_go_thresh", m.w1_go_thresh),
                ("w1_angle_thresh", m.w1_angle_thresh),
                ("armed_threshold", m.armed_threshold),
                ("moving_threshold", m.moving_threshold),
                ("hover_threshold", m.hover_threshold),
                ("moving_angle_threshold", m.moving_angle_threshold),
                ("hover_angle_threshold", m.hover_angle_threshold),
                ("stopped_window_s", m.stopped_window_s),
            ];
            for (k, v) in keys {
                self.positive(&["movement", k], v);
            }
        }
        if let Some(t) = &c.timeouts {
            let keys = [
                ("come_to_stop_s", t.come_to_stop_s),
                ("come_to_hover_s", t.come_to_hover_s),
                ("gripper_still_s", t.gripper_still_s),
                ("gripper_wait_s", t.gripper_wait_s),
                ("head_wait_s", t.head_wait_s),
                ("torso_wait_s", t.torso_wait_s),
                ("takeoff_wait_s", t.takeoff_wait_s),
                ("land_wait_s", t.land_wait_s),
                ("machine_idle_s", t.machine_idle_s),
                ("fresh_state_s", t.fresh_state_s),
            ];
            for (k, v) in keys {
                self.positive(&["timeouts", k], v);
            }
        }
        if let Some(s) = &c.sim {
            if s.scene.as_deref() == Some("") {
                self.errs.push(self.src.error(&["sim", "scene"], "`[sim] scene` must name a scene file"));
            }
            let qualities = ["fast", "standard", "high"];
            self.one_of(&["sim", "render_quality"], s.render_quality.as_deref(), "render quality", &qualities);
        }
        if let Some(r) = &c.ros2 {
            if let Some(d) = r.domain_id {
                // DDS maps a domain to UDP ports; 232 is the largest id that fits (RTPS 9.6.1.1).
                if d > 232 {
                    let msg = format!("{} must be at most 232", assignment(&["ros2", "domain_id"], d));
                    self.errs.push(self.src.error(&["ros2", "domain_id"], msg));
                }
            }
            self.positive(&["ros2", "state_timeout_s"], r.state_timeout_s);
            self.positive(&["ros2", "command_rate_hz"], r.command_rate_hz);
            let path = ["ros2", "network"];
            match &r.network {
                Some(Network::Named(n)) if n != "loopback" && n != "all" => {
                    let msg = format!(
                        "{} must be \"loopback\", \"all\" or a list of addresses",
                        assignment(&path, format!("{n:?}"))
                    );
                    self.errs.push(self.src.error(&path, msg));
                }
                Some(Network::Addresses(a)) => {
                    if a.is_empty() {
                        self.errs.push(self.src.error(&path, "`[ros2] network` must list at least one address"));
                    }
                    for addr in a.iter().filter(|a| a.parse::<std::net::Ipv4Addr>().is_err()) {
                        let msg = format!("`[ros2] network`: `{addr}` is not an IPv4 address");
                        self.errs.push(self.src.error(&path, msg));
                    }
                }
                _ => {}
            }
            for (key, topic) in r.topics.iter().flatten() {
                if !valid_topic(topic) {
                    let path = ["ros2", "topics", key.as_str()];
                    let msg = format!(
                        "{} is not a valid ROS 2 topic name (`/` separated names of A-Z, a-z, 0-9 and _)",
                        assignment(&path, format!("{topic:?}"))
                    );
                    self.errs.push(self.src.error(&path, msg));
                }
            }
        }
    }
}

/// The named poses of a resolved config, with their keys.
fn named_poses(ee: &EndEffectorConfig) -> [(&'static str, Option<PoseArray>); 6] {
    [
        ("home", ee.home),
        ("crane1", ee.crane1),
        ("shrug", ee.shrug),
        ("handing", ee.handing),
        ("calibration", ee.calibration),
        ("back_scanning", ee.back_scanning),
    ]
}

fn named_poses_mut(ee: &mut EndEffectorConfig) -> [(&'static str, &mut Option<PoseArray>); 6] {
    [
        ("home", &mut ee.home),
        ("crane1", &mut ee.crane1),
        ("shrug", &mut ee.shrug),
        ("handing", &mut ee.handing),
        ("calibration", &mut ee.calibration),
        ("back_scanning", &mut ee.back_scanning),
    ]
}

/// Normalises the quaternion of a pose in place; `false` when it has zero length. A quaternion
/// already of unit length (within 1e-12) is left as it is, so that a shown config, read back,
/// gives bit-identical numbers (dividing by a norm of 1 ± 1 ulp could change the last bit).
fn normalise(p: &mut PoseArray) -> bool {
    let n = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
    if !n.is_finite() {
        // Not finite: the finite-number check reports it.
        return true;
    }
    if n == 0.0 {
        return false;
    }
    if (n - 1.0).abs() > 1e-12 {
        for q in &mut p[3..] {
            *q /= n;
        }
    }
    true
}

/// The torso lifts at which a PR2 arm's named poses are checked for reachability, lowest
/// first. The arm cannot know the torso height (another machine drives it), and at the lowest
/// lift (0.0115 m) the shipped home is out of reach (robots/tests/kinematics.rs pins that), so
/// a pose passes when the arm reaches it with the torso 5 cm up or higher.
const PR2_CHECK_LIFTS: [f64; 3] = [0.05, 0.15, 0.305];

/// The chains with which rule 6 checks reachability (several for a PR2 arm, one per lift).
fn ik_chains(c: &Config, what: &What) -> Vec<(Chain, &'static [f64])> {
    let tighten = |chain: Chain| chain.with_limits(c.joints.as_ref());
    match (what.kind, what.side) {
        (Kind::Baxter, Some(side)) => {
            let hand_to_ee = c.end_effector.as_ref().and_then(|e| e.hand_to_ee).unwrap_or(baxter::DEFAULT_HAND_TO_EE);
            vec![(tighten(baxter::ee_chain(side, hand_to_ee)), &baxter::NEUTRAL[..])]
        }
        (Kind::Pr2, Some(side)) => {
            PR2_CHECK_LIFTS.iter().map(|lift| (tighten(pr2::arm_chain(side, *lift)), &pr2::NEUTRAL[..])).collect()
        }
        _ => vec![],
    }
}

fn reachable(chains: &[(Chain, &[f64])], pose: &PoseArray) -> bool {
    let Some(target) = isometry_from_pose(pose) else { return false };
    chains.iter().any(|(chain, neutral)| {
        matches!(solve_from_seeds(chain, &target, None, neutral, &IkParams::default()), Ok(Some(_)))
    })
}

/// Where the cross-config checks (rule 8) point: the lines of the keys they compare.
struct Loaded {
    config: RobotConfig,
    name_line: Option<usize>,
    scene_line: Option<usize>,
    domain_line: Option<usize>,
}

/// Rules 1–7 for one file.
fn load_one(
    file: &str,
    text: &str,
    backend_override: Option<Backend>,
    scene_override: Option<&str>,
) -> Result<Loaded, Vec<ConfigError>> {
    // Rule 1: syntax, at file:line:col.
    let doc = match DeTable::parse(text) {
        Ok(d) => d.into_inner(),
        Err(e) => {
            let (line, col) = match e.span() {
                Some(s) => {
                    let before = text.get(..s.start).unwrap_or("");
                    let line = before.matches('\n').count() + 1;
                    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                    (line, col)
                }
                None => (1, 1),
            };
            let message = format!("{file}:{line}:{col}: {}", e.message().trim_end());
            return Err(vec![ConfigError { file: file.into(), line: Some(line), key: None, message }]);
        }
    };
    let src = Source { file, text, doc };

    // Rules 2 and 3: unknown and missing keys, then the types (serde stops at its first error).
    let mut errs = vec![];
    unknown_keys(&src, &src.doc, &[], &mut errs);
    for key in ["name", "kind", "backend"] {
        if get(&src.doc, key).is_none() {
            errs.push(config_error(file, None, Some(key.into()), format!("missing field `{key}`")));
        }
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let mut user: Config = toml::from_str(text).map_err(|e| vec![schema_error(&src, &e)])?;

    // Rule 4: the values of kind, backend, side and part.
    let kind = Kind::parse(&user.kind);
    if kind.is_none() {
        let names: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
        let msg = format!("unknown robot kind `{}` (expected one of: {})", user.kind, names.join(", "));
        errs.push(src.error(&["kind"], msg));
    }
    let backend = Backend::parse(&user.backend);
    if backend.is_none() {
        let names: Vec<&str> = Backend::ALL.iter().map(|b| b.name()).collect();
        errs.push(src.error(
            &["backend"],
            format!("unknown backend `{}` (expected one of: {})", user.backend, names.join(", ")),
        ));
    }
    let side = match user.side.as_deref() {
        Some("left") => Some(Side::Left),
        Some("right") => Some(Side::Right),
        Some(s) => {
            errs.push(src.error(&["side"], format!("unknown side `{s}` (expected one of: left, right)")));
            None
        }
        None => None,
    };
    let part = match user.part.as_deref() {
        Some(p) => {
            let parsed = Pr2Part::parse(p);
            if parsed.is_none() {
                let names: Vec<&str> = Pr2Part::ALL.iter().map(|p| p.name()).collect();
                errs.push(
                    src.error(&["part"], format!("unknown PR2 part `{p}` (expected one of: {})", names.join(", "))),
                );
            }
            parsed
        }
        None => None,
    };
    let (Some(kind), Some(backend)) = (kind, backend) else { return Err(errs) };
    match kind {
        Kind::Baxter if user.side.is_none() => {
            errs.push(config_error(
                file,
                None,
                Some("side".into()),
                "missing field `side` (a baxter config names its arm: left or right)",
            ));
        }
        Kind::Pr2 if user.part.is_none() => {
            errs.push(config_error(
                file,
                None,
                Some("part".into()),
                "missing field `part` (a pr2 config names its part: base, head, left_arm, right_arm or torso)",
            ));
        }
        _ => {}
    }
    if kind != Kind::Baxter && user.side.is_some() {
        let why = if kind == Kind::Pr2 { " (PR2 arms take their side from `part`)" } else { "" };
        errs.push(
            src.error(&["side"], format!("`side` does not apply to {} {kind} config{why}", article(kind.name()))),
        );
    }
    if kind != Kind::Pr2 && user.part.is_some() {
        errs.push(src.error(&["part"], format!("`part` does not apply to {} {kind} config", article(kind.name()))));
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let side = if kind == Kind::Pr2 { part.and_then(Pr2Part::side) } else { side };
    let what = What { kind, part, side };
    let Some(dflt) = defaults(kind, side, part) else { return Err(errs) };

    // Keys of the schema that this kind does not use.
    let internal =
        |e: String| vec![config_error(file, None, None, format!("internal error resolving the config: {e}"))];
    let mut resolved = to_table(&dflt).map_err(internal)?;
    inapplicable_keys(&src, &src.doc, &resolved, &[], &what, &mut errs);
    if !errs.is_empty() {
        return Err(errs);
    }

    // Merge the file over the defaults; the command line's overrides win over both.
    let backend = backend_override.unwrap_or(backend);
    user.backend = backend.name().into();
    merge(&mut resolved, to_table(&user).map_err(internal)?);
    non_finite(&src, &resolved, &mut vec![], &mut errs);
    let mut config: Config =
        toml::Value::Table(resolved).try_into().map_err(|e: toml::de::Error| internal(e.to_string()))?;
    if let (Some(scene), Some(sim)) = (scene_override, config.sim.as_mut()) {
        sim.scene = Some(scene.into());
    }

    // Quaternions: non-zero length, normalised.
    let mut zero = vec![];
    if let Some(ee) = config.end_effector.as_mut() {
        for (key, pose) in named_poses_mut(ee) {
            if let Some(p) = pose.as_mut() {
                if !normalise(p) {
                    zero.push(["end_effector", key]);
                }
            }
        }
    }
    if let Some(p) = config.camera.as_mut().and_then(|c| c.hand_offset.as_mut()) {
        if !normalise(p) {
            zero.push(["camera", "hand_offset"]);
        }
    }
    for path in zero {
        errs.push(src.error(&path, format!("{} has a quaternion of zero length", key_name(&path))));
    }

    // Rule 5: the values.
    let mut checks = Checks { src: &src, errs };
    checks.all(&config, &what);
    let mut errs = checks.errs;

    let robot = RobotConfig { config, file: file.into(), kind, backend, side, part };

    // Rule 6: named poses inside the fence and reachable. Only on an otherwise valid config:
    // a bad fence or joint limit already has its own message.
    if errs.is_empty() {
        let fence = robot.fence();
        let chains = ik_chains(&robot.config, &what);
        if let Some(ee) = &robot.config.end_effector {
            for (key, pose) in named_poses(ee) {
                let Some(p) = pose else { continue };
                let path = ["end_effector", key];
                let point = format!("({:.3}, {:.3}, {:.3})", p[0], p[1], p[2]);
                if let Err(e) = fence.check(robot.name(), [p[0], p[1], p[2]]) {
                    let bound = match e {
                        RobotError::OutsideFence { bound, .. } => bound,
                        other => other.to_string(),
                    };
                    let msg = format!("{} {point} is outside the fence ({bound})", key_name(&path));
                    errs.push(src.error_near(&path, &[&path, &["fence"], &["end_effector"]], msg));
                } else if !chains.is_empty() && !reachable(&chains, &p) {
                    let msg = format!(
                        "{} {point} is not reachable by `{}` (no joint solution within the joint limits)",
                        key_name(&path),
                        robot.name()
                    );
                    errs.push(src.error_near(&path, &[&path, &["joints"], &["end_effector"]], msg));
                }
            }
        }
    }

    // Rule 7: a ros2 config needs the feature.
    if robot.backend == Backend::Ros2 && !cfg!(feature = "ros2") {
        // The spec's wording has no colon after the file name.
        let message = format!("{file} needs `back` built with the `ros2` feature");
        errs.push(ConfigError { file: file.into(), line: None, key: Some("backend".into()), message });
    }

    if !errs.is_empty() {
        return Err(errs);
    }
    Ok(Loaded {
        name_line: src.line(&["name"]),
        scene_line: src.line(&["sim", "scene"]),
        domain_line: src.line(&["ros2", "domain_id"]),
        config: robot,
    })
}

/// Reads, resolves and checks configs (`sources` are `(file name for messages, text)`), with
/// the command line's `--backend` and `--scene` applied to every one. All problems of all files
/// come back together; no machine may start unless this is `Ok`.
pub fn load_configs(
    sources: &[(String, String)],
    backend_override: Option<Backend>,
    scene_override: Option<String>,
) -> Result<Vec<RobotConfig>, Vec<ConfigError>> {
    let mut errs = vec![];
    let mut loaded: Vec<Loaded> = vec![];
    for (file, text) in sources {
        match load_one(file, text, backend_override, scene_override.as_deref()) {
            Ok(l) => loaded.push(l),
            Err(e) => errs.extend(e),
        }
    }
    // Rule 8: names unique, one scene for every sim config, one domain for every ros2 config.
    for (i, l) in loaded.iter().enumerate() {
        let c = &l.config;
        let earlier = &loaded[..i];
        if let Some(first) = earlier.iter().find(|e| e.config.name() == c.name()) {
            let msg = format!(
                "{} is already the name of the config in {} (machine names must be unique)",
                assignment(&["name"], format!("{:?}", c.name())),
                first.config.file
            );
            errs.push(config_error(&c.file, l.name_line, Some("name".into()), msg));
        }
        let scene = |r: &RobotConfig| r.config.sim.as_ref().and_then(|s| s.scene.clone()).unwrap_or_default();
        if c.backend == Backend::Sim {
            if let Some(first) = earlier.iter().find(|e| e.config.backend == Backend::Sim) {
                if scene(&first.config) != scene(c) {
                    let msg = format!(
                        "{} differs from scene {:?} of {} (all sim configs share one scene)",
                        assignment(&["sim", "scene"], format!("{:?}", scene(c))),
                        scene(&first.config),
                        first.config.file
                    );
                    errs.push(config_error(&c.file, l.scene_line, Some("sim.scene".into()), msg));
                }
            }
        }
        let domain = |r: &RobotConfig| r.config.ros2.as_ref().and_then(|r| r.domain_id).unwrap_or(0);
        if c.backend == Backend::Ros2 {
            if let Some(first) = earlier.iter().find(|e| e.config.backend == Backend::Ros2) {
                if domain(&first.config) != domain(c) {
                    let msg = format!(
                        "{} differs from domain {} of {} (all ros2 configs share one domain)",
                        assignment(&["ros2", "domain_id"], domain(c)),
                        domain(&first.config),
                        first.config.file
                    );
                    errs.push(config_error(&c.file, l.domain_line, Some("ros2.domain_id".into()), msg));
                }
            }
        }
    }
    if errs.is_empty() {
        Ok(loaded.into_iter().map(|l| l.config).collect())
    } else {
        Err(errs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_and_machine_names() {
        assert!(valid_topic("/robot/limb/left/target_pose"));
        assert!(!valid_topic("robot/limb"));
        assert!(!valid_topic("/robot//limb"));
        assert!(!valid_topic("/robot/limb/"));
        assert!(!valid_topic("/robot/li-mb"));
        assert!(valid_name("baxter_left") && valid_name("a1"));
        assert!(!valid_name("Baxter") && !valid_name("1a") && !valid_name(""));
    }

    /// The config files' 0.7071068 is used as written, not as 1/√2.
    #[allow(clippy::approx_constant)]
    #[test]
    fn a_unit_quaternion_is_left_bit_for_bit() {
        let mut p = [0.0, 0.0, 0.0, 0.0, 0.7071068, 0.0, 0.7071068];
        assert!(normalise(&mut p));
        let once = p;
        assert!(normalise(&mut p));
        assert_eq!(p, once);
        assert!(!normalise(&mut [0.0; 7]));
    }

    #[test]
    fn serde_words() {
        assert_eq!(expected_words("f64"), "a number");
        assert_eq!(expected_words("an array of length 7"), "an array of 7 items");
        assert_eq!(found_words("string \"x\""), "a string");
        assert_eq!(found_words("floating point `1.5`"), "1.5");
    }
}
