//! Scene files (robots.md §3.4, world coordinates): the table, the floor, objects and walls a
//! simulated robot sees, touches and ranges against. Read with serde (unknown keys refused),
//! then checked; every message names the file and, where it can, the line.

use serde::Deserialize;
use std::fmt;
use toml::Spanned;

/// The shipped scenes (`robots/scenes/*.toml`), embedded in the binary.
pub const SCENES: &[(&str, &str)] = &[
    ("tabletop.toml", include_str!("../../scenes/tabletop.toml")),
    ("infinite_scan.toml", include_str!("../../scenes/infinite_scan.toml")),
    ("raster.toml", include_str!("../../scenes/raster.toml")),
    ("two_blocks.toml", include_str!("../../scenes/two_blocks.toml")),
    ("room.toml", include_str!("../../scenes/room.toml")),
    ("floor.toml", include_str!("../../scenes/floor.toml")),
    ("pr2_room.toml", include_str!("../../scenes/pr2_room.toml")),
    ("shiny_and_clear.toml", include_str!("../../scenes/shiny_and_clear.toml")),
    ("sink.toml", include_str!("../../scenes/sink.toml")),
];

/// Texture names a surface may use: the renderers know how to draw them (`magic_paper` is
/// vision.md §17.2's table albedo; the flat-colour renderer uses its base colour).
pub const TEXTURES: &[&str] = &["magic_paper"];

/// A table top: a horizontal rectangle at `surface_z`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub surface_z: f64,
    /// `[[x_lo, x_hi], [y_lo, y_hi]]`.
    pub extent: [[f64; 2]; 2],
    pub texture: Option<String>,
    pub color: Option<[u8; 3]>,
}

/// An unbounded horizontal plane at `z`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Floor {
    pub z: f64,
    pub texture: Option<String>,
    pub color: Option<[u8; 3]>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    Box,
    Cylinder,
}

/// An object resting on the highest surface below it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    pub name: String,
    pub shape: Shape,
    /// Box: x, y, z extents; cylinder: diameter, height (m).
    pub size: Vec<f64>,
    /// x, y, yaw.
    pub at: [f64; 3],
    pub color: Option<[u8; 3]>,
    pub texture: Option<String>,
    /// What the camera renderer draws in its place: one of the renderer's named objects (the
    /// vision renderer's Table 5.1 ten, `tile`, `dome`, `spoon`); the shape and size stay what the
    /// simulator touches, grasps and ranges against.
    pub look: Option<String>,
    #[serde(default)]
    pub graspable: bool,
}

impl SceneObject {
    /// The object's height (its z extent).
    pub fn height(&self) -> f64 {
        match self.shape {
            Shape::Box => self.size.get(2).copied().unwrap_or(0.0),
            Shape::Cylinder => self.size.get(1).copied().unwrap_or(0.0),
        }
    }
}

/// A vertical plane from `from` to `to` (x, y), standing on the floor, `height` tall.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub height: f64,
}

/// The overhead light (vision.md §17.4's panel, 1.2 m above the table): where it hangs, when the
/// scene moves it from over the origin.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// x, y of the panel's centre.
    pub over: [f64; 2],
}

/// Running water over part of the table (a sink's floor): a rippled sheet `depth` above the
/// table top over `extent`, its waves moving every frame. Only cameras see it (the vision
/// renderer refracts through it and draws the light's glints on it); the range sensor and the
/// grippers pass through.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Water {
    /// `[[x_lo, x_hi], [y_lo, y_hi]]`.
    pub extent: [[f64; 2]; 2],
    pub depth: f64,
    /// The waves' largest slope (0: still water).
    #[serde(default = "default_ripple")]
    pub ripple: f64,
}

fn default_ripple() -> f64 {
    0.15
}

/// A checked scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Seeds the simulator's RNG (ChaCha8, §7.1).
    pub seed: u64,
    pub table: Option<Table>,
    pub floor: Option<Floor>,
    pub objects: Vec<SceneObject>,
    pub walls: Vec<Wall>,
    pub light: Option<Light>,
    pub water: Option<Water>,
}

impl Scene {
    /// The height of the highest table or floor surface under (x, y), if any.
    pub fn support_height(&self, x: f64, y: f64) -> Option<f64> {
        let table = self.table.as_ref().filter(|t| {
            let [[x0, x1], [y0, y1]] = t.extent;
            (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
        });
        match (table.map(|t| t.surface_z), self.floor.as_ref().map(|f| f.z)) {
            (Some(t), Some(f)) => Some(t.max(f)),
            (t, f) => t.or(f),
        }
    }
}

/// A scene file that could not be read or does not hold together.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for SceneError {}

/// The file as written, with the position of each table for messages.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default = "default_seed")]
    seed: u64,
    table: Option<Spanned<Table>>,
    floor: Option<Spanned<Floor>>,
    #[serde(default)]
    object: Vec<Spanned<SceneObject>>,
    #[serde(default)]
    wall: Vec<Spanned<Wall>>,
    light: Option<Spanned<Light>>,
    water: Option<Spanned<Water>>,
}

fn default_seed() -> u64 {
    1
}

/// Reads and checks a scene; `file` names it in messages.
pub fn parse_scene(file: &str, text: &str) -> Result<Scene, SceneError> {
    let line_of = |offset: usize| text.get(..offset).map_or(1, |t| t.matches('\n').count() + 1);
    let raw: SceneFile = toml::from_str(text).map_err(|e| SceneError {
        file: file.into(),
        line: e.span().map(|s| line_of(s.start)),
        message: e.message().trim_end().to_string(),
    })?;
    let err = |span: std::ops::Range<usize>, message: String| SceneError {
        file: file.into(),
        line: Some(line_of(span.start)),
        message,
    };
    let table = match raw.table {
        Some(t) => {
            let span = t.span();
            let t = t.into_inner();
            let [[x0, x1], [y0, y1]] = t.extent;
            if ![t.surface_z, x0, x1, y0, y1].iter().all(|v| v.is_finite()) {
                return Err(err(span.clone(), "[table] surface_z and extent must be finite numbers".into()));
            }
            check_extent(t.extent).map_err(|m| err(span.clone(), format!("[table] {m}")))?;
            check_look(&t.texture, &t.color).map_err(|m| err(span.clone(), format!("[table] {m}")))?;
            Some(t)
        }
        None => None,
    };
    let floor = match raw.floor {
        Some(f) => {
            let span = f.span();
            let f = f.into_inner();
            if !f.z.is_finite() {
                return Err(err(span.clone(), "[floor] z must be a finite number".into()));
            }
            check_look(&f.texture, &f.color).map_err(|m| err(span.clone(), format!("[floor] {m}")))?;
            if let Some(t) = &table {
                if t.surface_z <= f.z {
                    return Err(err(
                        span,
                        format!("[floor] z = {} must be below the table top ({})", f.z, t.surface_z),
                    ));
                }
            }
            Some(f)
        }
        None => None,
    };
    let light = match raw.light {
        Some(l) => {
            let span = l.span();
            let l = l.into_inner();
            if !l.over.iter().all(|v| v.is_finite()) {
                return Err(err(span, format!("[light] over = [x, y] must be finite numbers, found {:?}", l.over)));
            }
            Some(l)
        }
        None => None,
    };
    let water = match raw.water {
        Some(w) => {
            let span = w.span();
            let w = w.into_inner();
            if table.is_none() {
                return Err(err(span, "[water] stands on the table: the scene needs a [table]".into()));
            }
            check_extent(w.extent).map_err(|m| err(span.clone(), format!("[water] {m}")))?;
            if !(w.depth > 0.0 && w.depth <= 0.5) {
                return Err(err(span, format!("[water] depth must be in (0, 0.5] m, found {}", w.depth)));
            }
            if !(0.0..=1.0).contains(&w.ripple) {
                return Err(err(
                    span,
                    format!("[water] ripple (the largest slope) must be in [0, 1], found {}", w.ripple),
                ));
            }
            Some(w)
        }
        None => None,
    };
    let mut scene = Scene { seed: raw.seed, table, floor, objects: vec![], walls: vec![], light, water };
    for o in raw.object {
        let span = o.span();
        let o = o.into_inner();
        let here = |m: String| err(span.clone(), format!("[[object]] `{}`: {m}", o.name));
        if o.name.is_empty() {
            return Err(err(span.clone(), "[[object]] needs a name".into()));
        }
        if scene.objects.iter().any(|p| p.name == o.name) {
            return Err(here("the name is used twice".into()));
        }
        let (want, form) = match o.shape {
            Shape::Box => (3, "size = [x, y, z]"),
            Shape::Cylinder => (2, "size = [diameter, height]"),
        };
        if o.size.len() != want || !o.size.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(here(
                format!("a {:?} needs {form} of positive numbers, found {:?}", o.shape, o.size).to_lowercase(),
            ));
        }
        if !o.at.iter().all(|v| v.is_finite()) {
            return Err(here(format!("at = [x, y, yaw] must be finite numbers, found {:?}", o.at)));
        }
        check_look(&o.texture, &o.color).map_err(here)?;
        if o.look.is_some() && (o.texture.is_some() || o.color.is_some()) {
            return Err(here("a look is drawn as itself: give look, or color or texture, not both".into()));
        }
        if o.look.as_deref().is_some_and(|l| l.is_empty() || !l.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        {
            return Err(here(format!("look = {:?} is not an object name", o.look.as_deref().unwrap_or(""))));
        }
        if scene.support_height(o.at[0], o.at[1]).is_none() {
            return Err(here(format!(
                "nothing is under ({}, {}): it is off the table and there is no floor",
                o.at[0], o.at[1]
            )));
        }
        scene.objects.push(o);
    }
    for w in raw.wall {
        let span = w.span();
        let w = w.into_inner();
        let finite = w.from.iter().chain(&w.to).chain([&w.height]).all(|v| v.is_finite());
        if !finite || w.height <= 0.0 || w.from == w.to {
            return Err(err(span, format!(
                "[[wall]] needs finite from and to that differ and a positive height, found from {:?}, to {:?}, height {}",
                w.from, w.to, w.height
            )));
        }
        scene.walls.push(w);
    }
    Ok(scene)
}

/// An extent `[[x_lo, x_hi], [y_lo, y_hi]]` has finite bounds, lo < hi.
fn check_extent(extent: [[f64; 2]; 2]) -> Result<(), String> {
    let [[x0, x1], [y0, y1]] = extent;
    if [x0, x1, y0, y1].iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1 {
        Ok(())
    } else {
        Err(format!("extent must be [[x_lo, x_hi], [y_lo, y_hi]] with lo < hi, found {extent:?}"))
    }
}

/// A surface is drawn with at most one of a colour and a known texture (neither: mid grey).
fn check_look(texture: &Option<String>, color: &Option<[u8; 3]>) -> Result<(), String> {
    if texture.is_some() && color.is_some() {
        return Err("give either color or texture, not both".into());
    }
    match texture {
        Some(t) if !TEXTURES.contains(&t.as_str()) => {
            Err(format!("unknown texture `{t}` (expected one of: {})", TEXTURES.join(", ")))
        }
        _ => Ok(()),
    }
}

/// Reads and checks the scene file at `path` (`--scene FILE`).
pub fn load_scene(path: &std::path::Path) -> Result<Scene, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: file.clone(),
        line: None,
        message: format!("cannot read the file: {e}"),
    })?;
    parse_scene(&file, &text)
}

/// A shipped scene by name: `tabletop`, `tabletop.toml` or `scenes/tabletop.toml`. `None` when
/// no shipped scene has that name.
pub fn shipped_scene(name: &str) -> Option<Result<Scene, SceneError>> {
    let base = name.strip_prefix("scenes/").unwrap_or(name);
    let base = base.strip_suffix(".toml").unwrap_or(base);
    SCENES
        .iter()
        .find(|(file, _)| file.strip_suffix(".toml") == Some(base))
        .map(|(file, text)| parse_scene(&format!("scenes/{file}"), text))
}
