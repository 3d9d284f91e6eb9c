//! Streams of pose-annotated frames (vision.md §5): frames in time order, the camera models they
//! name, per-camera usability masks kept as per-row column intervals, pose interpolation, and
//! (in `format`) the on-disk folder of a JSON index and PNG frames.

mod format;
mod recorder;

pub use format::{LoadOptions, Loaded, Problem};
pub use recorder::{CameraFeed, FeedBatch, FeedImage, RecordStats, Recorder};

use crate::camera::{CameraModel, Iso3};
use crate::color::rgb_to_ycc_pixels;
use crate::error::{Result, VisionError};
use std::collections::BTreeMap;
use std::sync::Arc;

pub type CameraId = String;

/// Where a frame's pixels came from, so that saving never re-encodes from YCbCr (§4): the PNG
/// it was loaded from (copied byte for byte), or its original RGB.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameSource {
    File(std::path::PathBuf),
    Rgb(Arc<[u8]>),
}

/// The pixels a frame keeps: columns u0 … u0 + width − 1, rows v0 … v0 + height − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    pub u0: u32,
    pub v0: u32,
    pub width: u32,
    pub height: u32,
}

impl PixelRect {
    pub fn full(cam: &CameraModel) -> PixelRect {
        PixelRect { u0: 0, v0: 0, width: cam.width, height: cam.height }
    }

    /// The (Y, Cb, Cr) bytes of pixel (u, v) of the image, when the window kept it.
    pub fn offset(&self, u: u32, v: u32) -> Option<usize> {
        let inside = u >= self.u0 && v >= self.v0 && u < self.u0 + self.width && v < self.v0 + self.height;
        inside.then(|| ((v - self.v0) as usize * self.width as usize + (u - self.u0) as usize) * 3)
    }
}

/// One image with its camera pose: T_BC (and T_BE when known), pixels as interleaved
/// (Y, Cb, Cr) bytes, row-major, of the retained window.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub camera: CameraId,
    pub t: f64,
    pub pose: Iso3,
    pub ee_pose: Option<Iso3>,
    pub ycc: Arc<[u8]>,
    /// The retained pixels (the whole image unless the stream was cropped).
    pub window: Option<PixelRect>,
    pub source: FrameSource,
    /// The pose as recorded, kept while pose refinement (§15) has moved `pose`.
    pub recorded_pose: Option<Iso3>,
}

impl Frame {
    /// The retained window (the whole image of `cam` when not cropped).
    pub fn window(&self, cam: &CameraModel) -> PixelRect {
        self.window.unwrap_or_else(|| PixelRect::full(cam))
    }

    /// A frame from 8-bit RGB pixels (converted once, §4; the RGB is kept for saving).
    pub fn from_rgb(camera: &str, t: f64, pose: Iso3, ee_pose: Option<Iso3>, rgb: &[u8]) -> Frame {
        let ycc = rgb_to_ycc_pixels(rgb);
        Frame {
            camera: camera.into(),
            t,
            pose,
            ee_pose,
            ycc: ycc.into(),
            window: None,
            source: FrameSource::Rgb(rgb.into()),
            recorded_pose: None,
        }
    }

    /// A frame whose camera pose follows from the end-effector pose: T_BC = T_BE ∘ T_EC.
    pub fn from_ee_pose(camera: &CameraModel, t: f64, ee_pose: Iso3, rgb: &[u8]) -> Frame {
        Frame::from_rgb(&camera.id, t, ee_pose * camera.hand_offset, Some(ee_pose), rgb)
    }
}

/// The pose at time t from timestamped samples (§5.2): the samples j, j+1 around t, weights
/// α = (t − t_j)/(t_{j+1} − t_j) on position and slerp along the shorter arc on rotation. `None`
/// when t is outside the samples or the two are more than `max_gap` apart.
pub fn interpolate_pose(samples: &[(f64, Iso3)], t: f64, max_gap: f64) -> Option<Iso3> {
    interpolate_pose_with(samples, t, max_gap, false)
}

/// The same, or with Ein's swapped weights (`EinCompat`, §21.1): 1 − α in place of α.
pub fn interpolate_pose_with(samples: &[(f64, Iso3)], t: f64, max_gap: f64, swapped_weights: bool) -> Option<Iso3> {
    let j = samples.partition_point(|(ts, _)| *ts <= t);
    if j == 0 {
        return None;
    }
    let (t0, p0) = samples[j - 1];
    if t0 == t {
        return Some(p0);
    }
    let (t1, p1) = *samples.get(j)?;
    if t1 - t0 > max_gap {
        return None;
    }
    let a = (t - t0) / (t1 - t0);
    let a = if swapped_weights { 1.0 - a } else { a };
    let pos = p0.translation.vector * (1.0 - a) + p1.translation.vector * a;
    let (q0, mut q1) = (p0.rotation, p1.rotation);
    if q0.coords.dot(&q1.coords) < 0.0 {
        q1 = nalgebra::UnitQuaternion::new_unchecked(-q1.into_inner());
    }
    let rot = q0.try_slerp(&q1, a, 1e-12).unwrap_or(q0);
    Some(Iso3::from_parts(nalgebra::Translation3::from(pos), rot))
}

/// Which pixels of a camera are usable: per row, sorted half-open column intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    pub width: u32,
    pub rows: Vec<Vec<(u32, u32)>>,
}

impl Mask {
    /// From an 8-bit grey image of the camera's size: nonzero marks a usable pixel.
    pub fn from_grey(width: u32, height: u32, grey: &[u8]) -> Result<Mask> {
        if grey.len() != width as usize * height as usize {
            return Err(VisionError::InvalidArgument(format!(
                "a mask of {} bytes does not fit a {width} × {height} camera",
                grey.len()
            )));
        }
        let rows = grey
            .chunks_exact(width.max(1) as usize)
            .map(|row| {
                let mut runs = vec![];
                let mut start = None;
                for (u, &g) in row.iter().enumerate() {
                    match (g != 0, start) {
                        (true, None) => start = Some(u as u32),
                        (false, Some(s)) => {
                            runs.push((s, u as u32));
                            start = None;
                        }
                        _ => {}
                    }
                }
                if let Some(s) = start {
                    runs.push((s, width));
                }
                runs
            })
            .collect();
        Ok(Mask { width, rows })
    }

    /// The usable columns of row `v` inside [lo, hi) (the aperture window).
    pub fn runs_within(&self, v: u32, lo: u32, hi: u32) -> Vec<(u32, u32)> {
        self.rows
            .get(v as usize)
            .map(|runs| runs.iter().map(|&(a, b)| (a.max(lo), b.min(hi))).filter(|(a, b)| a < b).collect())
            .unwrap_or_default()
    }
}

/// Frames in time order, the cameras they name, and the cameras' masks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stream {
    pub name: Option<String>,
    pub frames: Vec<Frame>,
    pub cameras: BTreeMap<CameraId, CameraModel>,
    pub masks: BTreeMap<CameraId, Mask>,
}

impl Stream {
    pub fn new() -> Stream {
        Stream::default()
    }

    /// Defines (or replaces) a camera after validating it.
    pub fn add_camera(&mut self, camera: CameraModel) -> Result<()> {
        camera.validate()?;
        self.cameras.insert(camera.id.clone(), camera);
        Ok(())
    }

    /// Adds a frame in time order (after any frames with the same time). Its camera must be
    /// defined and its pixels must fit that camera.
    pub fn push(&mut self, frame: Frame) -> Result<()> {
        let index = self.frames.len();
        let Some(cam) = self.cameras.get(&frame.camera) else {
            return Err(VisionError::UnknownCamera { index, camera: frame.camera.clone() });
        };
        let w = frame.window(cam);
        if w.u0 + w.width > cam.width || w.v0 + w.height > cam.height {
            return Err(VisionError::InvalidArgument(format!(
                "frame {index}'s window lies outside camera `{}`",
                cam.id
            )));
        }
        let expected = w.width as usize * w.height as usize * 3;
        if frame.ycc.len() != expected {
            return Err(VisionError::InvalidArgument(format!(
                "frame {index} has {} bytes of pixels; camera `{}` needs {expected}",
                frame.ycc.len(),
                cam.id
            )));
        }
        if !frame.t.is_finite() {
            return Err(VisionError::InvalidArgument(format!("frame {index} has a non-finite time")));
        }
        let at = self.frames.partition_point(|f| f.t <= frame.t);
        self.frames.insert(at, frame);
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Keeps only the centred window of `rows` × `cols` (§7.2's centring) of every frame's pixels;
    /// irreversible (saving still writes the full original images).
    pub fn crop(&mut self, rows: u32, cols: u32) -> Result<()> {
        if rows == 0 || cols == 0 {
            return Err(VisionError::InvalidArgument(format!("a crop of {rows} × {cols}")));
        }
        let cameras = &self.cameras;
        for f in &mut self.frames {
            let Some(cam) = cameras.get(&f.camera) else { continue };
            let old = f.window(cam);
            let centred = |c: f64, size: u32, lo: u32, len: u32| -> (u32, u32) {
                let start = (c.round() as i64 - i64::from(size / 2)).max(i64::from(lo));
                let end = (start + i64::from(size)).min(i64::from(lo + len));
                (start as u32, (end - start).max(0) as u32)
            };
            let (u0, w) = centred(cam.principal[0], cols, old.u0, old.width);
            let (v0, h) = centred(cam.principal[1], rows, old.v0, old.height);
            let new = PixelRect { u0, v0, width: w, height: h };
            let mut ycc = Vec::with_capacity(w as usize * h as usize * 3);
            for v in v0..v0 + h {
                for u in u0..u0 + w {
                    if let Some(k) = old.offset(u, v) {
                        ycc.extend_from_slice(&f.ycc[k..k + 3]);
                    }
                }
            }
            f.ycc = ycc.into();
            f.window = Some(new);
        }
        Ok(())
    }

    /// The bytes of decoded pixels, masks and per-frame records (T10d).
    pub fn memory_bytes(&self) -> usize {
        let pixels: usize = self.frames.iter().map(|f| f.ycc.len()).sum();
        let masks: usize = self.masks.values().map(|m| m.rows.iter().map(|r| r.len() * 8 + 24).sum::<usize>()).sum();
        pixels + masks + self.frames.len() * std::mem::size_of::<Frame>()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}
