//! The on-disk stream, version 1 (vision.md §5.3–5.4): `stream.json` (cameras and frames) with one
//! PNG per frame and optional masks. Loading reports every problem of a frame or camera and
//! skips only that item; problems with the whole index load nothing.

use super::{CameraId, Frame, FrameSource, Mask, Stream};
use crate::camera::{CameraModel, Iso3};
use crate::color::rgb_to_ycc_pixels;
use crate::error::{Result, VisionError};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::Value as Json;
use std::collections::BTreeMap;
use std::path::{Component, Path};
use std::sync::Arc;

const FORMAT: &str = "back-vision-stream";

/// One problem of a frame or camera; the item is skipped (a mask problem drops only the mask).
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    MissingImage {
        index: usize,
        path: String,
    },
    UndecodableImage {
        index: usize,
        path: String,
        reason: String,
    },
    SizeMismatch {
        index: usize,
        expected: (u32, u32),
        found: (u32, u32),
    },
    NonFinite {
        index: usize,
        field: String,
    },
    BadQuaternion {
        index: usize,
        norm: f64,
    },
    UnknownCamera {
        index: usize,
        camera: String,
    },
    BadPath {
        index: usize,
        path: String,
    },
    BadCamera {
        camera: String,
        reason: String,
    },
    MaskProblem {
        camera: String,
        reason: String,
    },
    /// A key the format does not know (ignored).
    UnknownKey {
        at: String,
        key: String,
    },
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::MissingImage { index, path } => write!(f, "frame {index}: image {path} is missing"),
            Problem::UndecodableImage { index, path, reason } => {
                write!(f, "frame {index}: {path} is not a PNG ({reason})")
            }
            Problem::SizeMismatch { index, expected, found } => write!(
                f,
                "frame {index}: the image is {} × {}, its camera is {} × {}",
                found.0, found.1, expected.0, expected.1
            ),
            Problem::NonFinite { index, field } => write!(f, "frame {index}: `{field}` is not a finite number"),
            Problem::BadQuaternion { index, norm } => write!(f, "frame {index}: a quaternion of length {norm}"),
            Problem::UnknownCamera { index, camera } => write!(f, "frame {index}: no camera `{camera}`"),
            Problem::BadPath { index, path } => {
                write!(f, "frame {index}: the path {path} is absolute or leaves the folder")
            }
            Problem::BadCamera { camera, reason } => write!(f, "camera `{camera}`: {reason}"),
            Problem::MaskProblem { camera, reason } => write!(f, "camera `{camera}`: mask not used ({reason})"),
            Problem::UnknownKey { at, key } => write!(f, "{at}: unknown key `{key}` ignored"),
        }
    }
}

impl Problem {
    /// Notes (unknown keys) do not cost anything and do not fail a strict load.
    pub fn is_note(&self) -> bool {
        matches!(self, Problem::UnknownKey { .. })
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Any problem (other than a note) is an error.
    pub strict: bool,
    /// Keep only the centred (rows, cols) of every frame (`Stream::crop`).
    pub crop: Option<(u32, u32)>,
}

/// A loaded stream and what was wrong with it.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub stream: Stream,
    pub problems: Vec<Problem>,
}

#[derive(Serialize)]
struct PoseOut {
    p: [f64; 3],
    q: [f64; 4],
}

fn pose_out(t: &Iso3) -> PoseOut {
    let v = t.translation.vector;
    let q = t.rotation.quaternion();
    PoseOut { p: [v.x, v.y, v.z], q: [q.i, q.j, q.k, q.w] }
}

#[derive(Serialize)]
struct CameraOut {
    width: u32,
    height: u32,
    mu: [f64; 2],
    kappa: [f64; 2],
    principal_point: [f64; 2],
    axis_permutation: [[i8; 2]; 2],
    hand_offset: PoseOut,
    #[serde(skip_serializing_if = "Option::is_none")]
    mask: Option<String>,
}

#[derive(Serialize)]
struct FrameOut {
    image: String,
    camera: String,
    t: f64,
    pose: PoseOut,
    #[serde(skip_serializing_if = "Option::is_none")]
    ee_pose: Option<PoseOut>,
}

#[derive(Serialize)]
struct IndexOut {
    format: &'static str,
    version: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    cameras: BTreeMap<String, CameraOut>,
    frames: Vec<FrameOut>,
}

/// A mask as an 8-bit grey image (255 usable).
fn mask_grey(m: &Mask, height: u32) -> Vec<u8> {
    let mut grey = vec![0u8; m.width as usize * height as usize];
    for (v, runs) in m.rows.iter().enumerate() {
        for &(a, b) in runs {
            for u in a..b {
                grey[v * m.width as usize + u as usize] = 255;
            }
        }
    }
    grey
}

fn write_png(path: &Path, width: u32, height: u32, bytes: &[u8], color: image::ExtendedColorType) -> Result<()> {
    use image::ImageEncoder;
    let file = std::fs::File::create(path).map_err(|e| VisionError::io(path, e))?;
    let enc = image::codecs::png::PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    );
    enc.write_image(bytes, width, height, color).map_err(|e| VisionError::io(path, e))
}

impl Stream {
    /// Writes the stream into `dir` (created if needed; it must be empty): the index, one PNG
    /// per frame from its original pixels (a loaded frame's file copied byte for byte), and the
    /// masks. Afterwards every frame's source is its saved file.
    pub fn save(&mut self, dir: &Path) -> Result<()> {
        if dir.exists() && std::fs::read_dir(dir).map_err(|e| VisionError::io(dir, e))?.next().is_some() {
            return Err(VisionError::DirectoryNotEmpty { path: dir.display().to_string() });
        }
        std::fs::create_dir_all(dir.join("images")).map_err(|e| VisionError::io(dir, e))?;
        let mut cameras = BTreeMap::new();
        for (id, c) in &self.cameras {
            let mask = match self.masks.get(id) {
                Some(m) => {
                    std::fs::create_dir_all(dir.join("masks")).map_err(|e| VisionError::io(dir, e))?;
                    let rel = format!("masks/{id}.png");
                    write_png(
                        &dir.join(&rel),
                        c.width,
                        c.height,
                        &mask_grey(m, c.height),
                        image::ExtendedColorType::L8,
                    )?;
                    Some(rel)
                }
                None => None,
            };
            cameras.insert(
                id.clone(),
                CameraOut {
                    width: c.width,
                    height: c.height,
                    mu: c.mu,
                    kappa: c.kappa,
                    principal_point: c.principal,
                    axis_permutation: c.perm,
                    hand_offset: pose_out(&c.hand_offset),
                    mask,
                },
            );
        }
        let names: Vec<String> = (0..self.frames.len()).map(|k| format!("images/{k:06}.png")).collect();
        let cams = &self.cameras;
        self.frames.par_iter().zip(&names).try_for_each(|(f, rel)| -> Result<()> {
            let path = dir.join(rel);
            match &f.source {
                FrameSource::File(src) => std::fs::copy(src, &path).map(|_| ()).map_err(|e| VisionError::io(src, e)),
                FrameSource::Rgb(rgb) => {
                    let c = cams
                        .get(&f.camera)
                        .ok_or_else(|| VisionError::UnknownCamera { index: 0, camera: f.camera.clone() })?;
                    write_png(&path, c.width, c.height, rgb, image::ExtendedColorType::Rgb8)
                }
            }
        })?;
        let frames = self
            .frames
            .iter()
            .zip(&names)
            .map(|(f, rel)| FrameOut {
                image: rel.clone(),
                camera: f.camera.clone(),
                t: f.t,
                pose: pose_out(&f.pose),
                ee_pose: f.ee_pose.as_ref().map(pose_out),
            })
            .collect();
        let index = IndexOut { format: FORMAT, version: 1, name: self.name.clone(), cameras, frames };
        let text = serde_json::to_string_pretty(&index).map_err(|e| VisionError::io(dir, e))?;
        std::fs::write(dir.join("stream.json"), text + "\n").map_err(|e| VisionError::io(dir, e))?;
        for (f, rel) in self.frames.iter_mut().zip(&names) {
            f.source = FrameSource::File(dir.join(rel));
        }
        Ok(())
    }

    /// Loads the stream in `dir` (§5.4).
    pub fn load(dir: &Path, options: LoadOptions) -> Result<Loaded> {
        let index_path = dir.join("stream.json");
        let text = std::fs::read_to_string(&index_path)
            .map_err(|e| VisionError::IndexMissing { path: index_path.display().to_string(), reason: e.to_string() })?;
        let json: Json = serde_json::from_str(&null_non_finite(&text))
            .map_err(|e| VisionError::IndexSyntax { line: e.line(), column: e.column() })?;
        let Some(obj) = json.as_object() else { return Err(VisionError::NotAStream) };
        if obj.get("format").and_then(Json::as_str) != Some(FORMAT) {
            return Err(VisionError::NotAStream);
        }
        match obj.get("version").and_then(Json::as_u64) {
            Some(1) => {}
            found => {
                return Err(VisionError::UnknownVersion { found: found.map_or(0, |v| v as i64), supported: vec![1] })
            }
        }
        let mut problems = vec![];
        notes(&mut problems, "the index", obj, &["format", "version", "name", "cameras", "frames"]);
        let mut stream = Stream::new();
        stream.name = obj.get("name").and_then(Json::as_str).map(str::to_string);
        for (id, c) in obj.get("cameras").and_then(Json::as_object).into_iter().flatten() {
            match camera_from(id, c, &mut problems) {
                Ok((cam, mask)) => {
                    if let Some(rel) = mask {
                        match load_mask(dir, &rel, &cam) {
                            Ok(m) => {
                                stream.masks.insert(id.clone(), m);
                            }
                            Err(reason) => problems.push(Problem::MaskProblem { camera: id.clone(), reason }),
                        }
                    }
                    stream.cameras.insert(id.clone(), cam);
                }
                Err(reason) => problems.push(Problem::BadCamera { camera: id.clone(), reason }),
            }
        }
        if stream.cameras.is_empty() {
            return Err(VisionError::NoCameras);
        }
        let entries: Vec<&Json> =
            obj.get("frames").and_then(Json::as_array).map(|a| a.iter().collect()).unwrap_or_default();
        let cams = &stream.cameras;
        let decoded: Vec<_> =
            entries.par_iter().enumerate().map(|(index, e)| frame_from(dir, index, e, cams)).collect();
        let mut frames = vec![];
        for d in decoded {
            match d {
                Ok((f, notes)) => {
                    frames.push(f);
                    problems.extend(notes);
                }
                Err(p) => problems.extend(p),
            }
        }
        // Stable: ties keep index order.
        frames.sort_by(|a, b| a.t.total_cmp(&b.t));
        stream.frames = frames;
        if let Some((rows, cols)) = options.crop {
            stream.crop(rows, cols)?;
        }
        if options.strict && problems.iter().any(|p| !p.is_note()) {
            return Err(VisionError::StreamInvalid {
                problems: problems.iter().filter(|p| !p.is_note()).map(ToString::to_string).collect(),
            });
        }
        Ok(Loaded { stream, problems })
    }
}

/// Bare `NaN`, `Infinity` and `-Infinity` outside strings become `null` (other tools write them).
fn null_non_finite(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_string = true;
        }
        let token = ["-Infinity", "Infinity", "NaN"].into_iter().find(|t| rest.starts_with(t));
        match token {
            Some(t) => {
                out.push_str("null");
                rest = &rest[t.len()..];
            }
            None => {
                out.push(c);
                rest = &rest[c.len_utf8()..];
            }
        }
    }
    out
}

/// Lists the keys of `obj` that are not in `known`.
fn notes(problems: &mut Vec<Problem>, at: &str, obj: &serde_json::Map<String, Json>, known: &[&str]) {
    for k in obj.keys().filter(|k| !known.contains(&k.as_str())) {
        problems.push(Problem::UnknownKey { at: at.to_string(), key: k.clone() });
    }
}

fn numbers<const N: usize>(v: Option<&Json>) -> Option<[f64; N]> {
    let a = v?.as_array()?;
    if a.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64()?;
    }
    Some(out)
}

/// A `{ "p", "q" }` pose: `Err(None)` when a number is missing or not finite, `Err(Some(norm))`
/// when |q| is outside 1 ± 1e-3 (inside it the quaternion is renormalised).
fn pose_from(v: Option<&Json>) -> std::result::Result<Iso3, Option<f64>> {
    let o = v.and_then(Json::as_object).ok_or(None)?;
    let p: [f64; 3] = numbers(o.get("p")).ok_or(None)?;
    let q: [f64; 4] = numbers(o.get("q")).ok_or(None)?;
    if !p.iter().chain(&q).all(|x| x.is_finite()) {
        return Err(None);
    }
    let quat = Quaternion::new(q[3], q[0], q[1], q[2]);
    let norm = quat.norm();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(Some(norm));
    }
    // A quaternion within 1e-6 of unit length is taken as it is, so a saved pose (whose
    // quaternion carries the rounding of the compositions that made it) loads back with the
    // same bits; one further off (up to 1e-3) is renormalised.
    let rotation = if (norm - 1.0).abs() <= 1e-6 {
        UnitQuaternion::new_unchecked(quat)
    } else {
        UnitQuaternion::from_quaternion(quat)
    };
    Ok(Iso3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation))
}

fn valid_id(id: &str) -> bool {
    (1..=64).contains(&id.len()) && id.bytes().all(|b| b.is_ascii_alphanumeric() || b"_.-".contains(&b))
}

/// A relative path that stays inside the folder.
fn safe_path(p: &str) -> bool {
    let path = Path::new(p);
    !p.is_empty()
        && !path.is_absolute()
        && path.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

fn camera_from(
    id: &str,
    v: &Json,
    problems: &mut Vec<Problem>,
) -> std::result::Result<(CameraModel, Option<String>), String> {
    if !valid_id(id) {
        return Err("a camera id is 1 to 64 of A-Z a-z 0-9 _ . -".into());
    }
    let o = v.as_object().ok_or("not an object")?;
    notes(
        problems,
        &format!("camera `{id}`"),
        o,
        &["width", "height", "mu", "kappa", "principal_point", "axis_permutation", "hand_offset", "mask"],
    );
    let size = |k: &str| o.get(k).and_then(Json::as_u64).filter(|v| *v <= u64::from(u32::MAX)).map(|v| v as u32);
    let (width, height) = (size("width").ok_or("width is missing")?, size("height").ok_or("height is missing")?);
    let mu = numbers(o.get("mu")).ok_or("mu is missing or not two numbers")?;
    let kappa = numbers(o.get("kappa")).ok_or("kappa is missing or not two numbers")?;
    let principal = numbers(o.get("principal_point")).ok_or("principal_point is missing or not two numbers")?;
    let perm_rows: [[f64; 2]; 2] = {
        let a = o
            .get("axis_permutation")
            .and_then(Json::as_array)
            .filter(|a| a.len() == 2)
            .ok_or("axis_permutation is missing")?;
        [
            numbers(a.first()).ok_or("axis_permutation is not 2 × 2")?,
            numbers(a.get(1)).ok_or("axis_permutation is not 2 × 2")?,
        ]
    };
    if perm_rows.iter().flatten().any(|v| v.fract() != 0.0 || v.abs() > 1.0) {
        return Err("axis_permutation entries must be -1, 0 or 1".into());
    }
    let perm = perm_rows.map(|r| r.map(|v| v as i8));
    let hand_offset = pose_from(o.get("hand_offset")).map_err(|_| "hand_offset is not a finite rigid pose")?;
    let mask = o.get("mask").and_then(Json::as_str).map(str::to_string);
    let cam = CameraModel { id: id.to_string(), width, height, mu, kappa, principal, perm, hand_offset };
    cam.validate().map_err(|e| match e {
        VisionError::BadCamera { reason, .. } => reason,
        other => other.to_string(),
    })?;
    Ok((cam, mask))
}

fn load_mask(dir: &Path, rel: &str, cam: &CameraModel) -> std::result::Result<Mask, String> {
    if !safe_path(rel) {
        return Err(format!("the path {rel} is absolute or leaves the folder"));
    }
    let img = image::open(dir.join(rel)).map_err(|e| format!("{rel}: {e}"))?;
    let grey = img.to_luma8();
    if grey.dimensions() != (cam.width, cam.height) {
        return Err(format!(
            "{rel} is {} × {}, the camera {} × {}",
            grey.width(),
            grey.height(),
            cam.width,
            cam.height
        ));
    }
    Mask::from_grey(cam.width, cam.height, grey.as_raw()).map_err(|e| e.to_string())
}

fn frame_from(
    dir: &Path,
    index: usize,
    v: &Json,
    cameras: &BTreeMap<CameraId, CameraModel>,
) -> std::result::Result<(Frame, Vec<Problem>), Vec<Problem>> {
    let one = |p: Problem| vec![p];
    let o = v.as_object().ok_or_else(|| one(Problem::NonFinite { index, field: "frame".into() }))?;
    let mut problems = vec![];
    notes(&mut problems, &format!("frame {index}"), o, &["image", "camera", "t", "pose", "ee_pose"]);
    let image = o.get("image").and_then(Json::as_str).unwrap_or("").to_string();
    if !safe_path(&image) {
        return Err(one(Problem::BadPath { index, path: image }));
    }
    let camera = o.get("camera").and_then(Json::as_str).unwrap_or("").to_string();
    let Some(cam) = cameras.get(&camera) else { return Err(one(Problem::UnknownCamera { index, camera })) };
    let t = o.get("t").and_then(Json::as_f64).filter(|t| t.is_finite());
    let Some(t) = t else { return Err(one(Problem::NonFinite { index, field: "t".into() })) };
    let pose_problem = |field: &str, e: Option<f64>| match e {
        Some(norm) => Problem::BadQuaternion { index, norm },
        None => Problem::NonFinite { index, field: field.into() },
    };
    let pose = pose_from(o.get("pose")).map_err(|e| one(pose_problem("pose", e)))?;
    // Optional, but when given (even as null) it must be a good pose.
    let ee_pose = match o.contains_key("ee_pose") {
        false => None,
        true => Some(pose_from(o.get("ee_pose")).map_err(|e| one(pose_problem("ee_pose", e)))?),
    };
    let path = dir.join(&image);
    let bytes = std::fs::read(&path).map_err(|_| one(Problem::MissingImage { index, path: image.clone() }))?;
    let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| one(Problem::UndecodableImage { index, path: image.clone(), reason: e.to_string() }))?;
    let found = (decoded.width(), decoded.height());
    if found != (cam.width, cam.height) {
        return Err(one(Problem::SizeMismatch { index, expected: (cam.width, cam.height), found }));
    }
    // Grey gives (Y, 128, 128), RGBA ignores alpha and 16-bit uses the high byte: all through RGB8.
    let rgb = decoded.to_rgb8();
    let ycc = rgb_to_ycc_pixels(rgb.as_raw());
    // Unknown keys are notes, not reasons to skip the frame.
    Ok((
        Frame {
            camera,
            t,
            pose,
            ee_pose,
            ycc: Arc::from(ycc),
            window: None,
            source: FrameSource::File(path),
            recorded_pose: None,
        },
        problems,
    ))
}
