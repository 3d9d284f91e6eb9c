//! The synthetic tabletop renderer (vision.md §17): a seeded, deterministic scene of a textured
//! table and the Table 5.1 objects, rendered through the same `CameraModel` as reconstruction,
//! with lighting, sub-pixel sampling, gain, noise and the gripper occluder; scans along the
//! spiral, line and point paths with noisy recorded poses; and per-cell ground truth.

use crate::camera::{CameraModel, Iso3, RayGeometry};
use crate::error::{Result, VisionError};
use crate::grid::GridSpec;
use crate::stream::{interpolate_pose, Frame, Mask, Stream};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// A hash step: SplitMix64's finaliser on the running state plus the next value.
fn mix(state: u64, v: u64) -> u64 {
    let mut z = state ^ v.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A pure function of its inputs: every random number of the renderer comes from here.
fn hash(values: &[u64]) -> u64 {
    values.iter().fold(0x005E_ED0F_BAC4_u64, |s, &v| mix(s, v))
}

/// A hash as a uniform number in [0, 1).
fn to_unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Uniform in [0, 1).
fn unit(values: &[u64]) -> f64 {
    to_unit(hash(values))
}

/// A standard normal by Box–Muller.
fn normal(values: &[u64]) -> f64 {
    let h = hash(values);
    let u1 = to_unit(mix(h, 1)).max(1e-300);
    let u2 = to_unit(mix(h, 2));
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// Purpose tags, so that no two uses share a stream of numbers.
mod tag {
    pub const VALUE_NOISE: u64 = 1;
    pub const SENSOR_NOISE: u64 = 2;
    pub const GAIN: u64 = 3;
    pub const PLACEMENT: u64 = 4;
    pub const POSE_NOISE: u64 = 5;
    pub const JITTER: u64 = 6;
}

fn smoothstep(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// RGB value noise in [−1, 1]³: lattice values from the hash, bilinear with smoothstep weights.
fn value_noise(seed: u64, salt: u64, x: f64, y: f64) -> [f64; 3] {
    let (fx, fy) = (x.floor(), y.floor());
    let (tx, ty) = (smoothstep(x - fx), smoothstep(y - fy));
    let (ix, iy) = (fx as i64, fy as i64);
    let at = |i: i64, j: i64, c: u64| unit(&[seed, tag::VALUE_NOISE, salt, i as u64, j as u64, c]) * 2.0 - 1.0;
    [0, 1, 2].map(|c| {
        let a = at(ix, iy, c) + (at(ix + 1, iy, c) - at(ix, iy, c)) * tx;
        let b = at(ix, iy + 1, c) + (at(ix + 1, iy + 1, c) - at(ix, iy + 1, c)) * tx;
        a + (b - a) * ty
    })
}

/// The table's albedo: "magic paper" (three coloured plane waves plus value noise, §17.2), or
/// one uniform colour.
#[derive(Clone, Debug, PartialEq)]
pub enum Table {
    MagicPaper,
    Uniform([f64; 3]),
    /// A uniform colour with painted stripes along y: (centre x, width, colour).
    Striped {
        rgb: [f64; 3],
        stripes: Vec<(f64, f64, [f64; 3])>,
    },
}

/// Textures are the same in every scan (a re-scan with another seed sees the same table and the
/// same objects; only placement, gain, noise and encoder errors follow the seed).
const TEXTURE_SEED: u64 = 0x7E57;

fn magic_paper(x: f64, y: f64) -> [f64; 3] {
    const BASE: [f64; 3] = [140.0, 128.0, 116.0];
    const LAMBDA: [f64; 3] = [0.0045, 0.007, 0.011];
    const PHI_DEG: [f64; 3] = [10.0, 70.0, 130.0];
    const PSI: [f64; 3] = [0.0, 1.0, 2.0];
    const C: [[f64; 3]; 3] = [[45.0, -10.0, -35.0], [-25.0, 40.0, -5.0], [-5.0, -20.0, 45.0]];
    let mut a = BASE;
    for k in 0..3 {
        let phi = PHI_DEG[k].to_radians();
        let s = (TAU * (x * phi.cos() + y * phi.sin()) / LAMBDA[k] + PSI[k]).sin();
        for c in 0..3 {
            a[c] += C[k][c] * s;
        }
    }
    let v = value_noise(TEXTURE_SEED, 0, x / 0.003, y / 0.003);
    [0, 1, 2].map(|c| (a[c] + 14.0 * v[c]).clamp(0.0, 255.0))
}

/// An object's footprint: boxes (x-extent, y-extent, centre offset) in its own frame, or a
/// vertical cylinder.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned boxes in the object frame: (x0, x1, y0, y1).
    Boxes(Vec<[f64; 4]>),
    Cylinder {
        radius: f64,
    },
}

/// One of the objects of §17.3.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectKind {
    pub name: String,
    pub shape: Shape,
    pub height: f64,
    pub rgb: [f64; 3],
    pub textured: bool,
}

fn centred_box(sx: f64, sy: f64) -> Shape {
    Shape::Boxes(vec![[-sx / 2.0, sx / 2.0, -sy / 2.0, sy / 2.0]])
}

/// The ten objects of §17.3 (Table 5.1's heights), in the table's order.
pub fn object_kinds() -> Vec<ObjectKind> {
    let o = |name: &str, shape, h: f64, rgb: [f64; 3], textured| ObjectKind {
        name: name.into(),
        shape,
        height: h,
        rgb,
        textured,
    };
    vec![
        o("banana", centred_box(0.12, 0.03), 0.036, [225.0, 200.0, 40.0], true),
        o("clampL", centred_box(0.09, 0.035), 0.035, [40.0, 60.0, 160.0], true),
        o("clampS", centred_box(0.06, 0.025), 0.019, [200.0, 90.0, 30.0], true),
        // An L: a 6 × 1.5 bar centred on the origin and a 1.5 × 4.5 bar rising from its +x end
        // (not symmetric under θ → −θ).
        o(
            "arch",
            Shape::Boxes(vec![[-0.03, 0.03, -0.0075, 0.0075], [0.015, 0.03, -0.0075, 0.0375]]),
            0.031,
            [120.0, 50.0, 150.0],
            true,
        ),
        o("duploY", centred_box(0.032, 0.032), 0.043, [230.0, 200.0, 30.0], true),
        o("duploTall", centred_box(0.032, 0.032), 0.12, [230.0, 200.0, 30.0], true),
        o("mustard", centred_box(0.095, 0.055), 0.193, [235.0, 190.0, 20.0], true),
        o("padlock", Shape::Cylinder { radius: 0.025 }, 0.029, [110.0, 115.0, 125.0], false),
        o("duckie", Shape::Cylinder { radius: 0.019 }, 0.042, [235.0, 205.0, 35.0], true),
        o("strawberry", Shape::Cylinder { radius: 0.022 }, 0.044, [200.0, 30.0, 40.0], true),
    ]
}

/// An object kind by name.
pub fn object_kind(name: &str) -> Option<ObjectKind> {
    object_kinds().into_iter().find(|k| k.name == name)
}

/// An object at (x, y, θ) in the map frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    pub kind: ObjectKind,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Placed {
    fn to_object(&self, p: &Point3<f64>) -> Point3<f64> {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (p.x - self.x, p.y - self.y);
        Point3::new(c * dx + s * dy, -s * dx + c * dy, p.z)
    }

    fn dir_to_object(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.theta.sin_cos();
        Vector3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z)
    }

    /// The nearest hit of the ray with this object: ray parameter, object-frame point, and
    /// the normal's z (1 on top, 0 on the sides).
    fn intersect(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, Point3<f64>, f64)> {
        let (oo, dd) = (self.to_object(o), self.dir_to_object(d));
        let h = self.kind.height;
        let mut best: Option<(f64, Point3<f64>, f64)> = None;
        let mut consider = |t: f64, nz: f64| {
            if t > 1e-9 && best.is_none_or(|b| t < b.0) {
                best = Some((t, oo + dd * t, nz));
            }
        };
        match &self.kind.shape {
            Shape::Boxes(boxes) => {
                for b in boxes {
                    if let Some((t, nz)) = slab(&oo, &dd, [b[0], b[1]], [b[2], b[3]], [0.0, h]) {
                        consider(t, nz);
                    }
                }
            }
            Shape::Cylinder { radius } => {
                let r = *radius;
                if dd.z != 0.0 {
                    let t = (h - oo.z) / dd.z;
                    let p = oo + dd * t;
                    if p.x * p.x + p.y * p.y <= r * r {
                        consider(t, 1.0);
                    }
                }
                let a = dd.x * dd.x + dd.y * dd.y;
                if a > 0.0 {
                    let b = 2.0 * (oo.x * dd.x + oo.y * dd.y);
                    let c = oo.x * oo.x + oo.y * oo.y - r * r;
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / (2.0 * a);
                        let z = oo.z + dd.z * t;
                        if (0.0..=h).contains(&z) {
                            consider(t, 0.0);
                        }
                    }
                }
            }
        }
        best
    }

    /// Whether the map-frame point (x, y) lies on the object's footprint.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let p = self.to_object(&Point3::new(x, y, 0.0));
        match &self.kind.shape {
            Shape::Boxes(boxes) => boxes.iter().any(|b| p.x >= b[0] && p.x <= b[1] && p.y >= b[2] && p.y <= b[3]),
            Shape::Cylinder { radius } => p.x * p.x + p.y * p.y <= radius * radius,
        }
    }

    /// The albedo at an object-frame surface point: the base colour with "waves" (two sine
    /// waves along colour directions, phases from the name) and value noise; tops use (x, y),
    /// sides (x + z, y + z).
    fn albedo(&self, p: &Point3<f64>, nz: f64) -> [f64; 3] {
        let k = &self.kind;
        if !k.textured {
            return k.rgb;
        }
        let (x, y) = if nz > 0.5 { (p.x, p.y) } else { (p.x + p.z, p.y + p.z) };
        let name = k.name.bytes().fold(0u64, |h, b| mix(h, u64::from(b)));
        let ph1 = unit(&[name, 1]) * TAU;
        let ph2 = unit(&[name, 2]) * TAU;
        let (a1, a2) = (20f64.to_radians(), 100f64.to_radians());
        let w1 = 30.0 * (TAU * (x * a1.cos() + y * a1.sin()) / 0.005 + ph1).sin();
        let w2 = 30.0 * (TAU * (x * a2.cos() + y * a2.sin()) / 0.008 + ph2).sin();
        let v = value_noise(TEXTURE_SEED, name, x / 0.003, y / 0.003);
        let d1 = [1.0, -0.5, -0.5];
        let d2 = [-0.5, 1.0, -0.5];
        [0, 1, 2].map(|c| (k.rgb[c] + w1 * d1[c] + w2 * d2[c] + 10.0 * v[c]).clamp(0.0, 255.0))
    }
}

/// The nearest entry of a ray into an axis-aligned box, and the entry face's normal z.
fn slab(o: &Point3<f64>, d: &Vector3<f64>, xs: [f64; 2], ys: [f64; 2], zs: [f64; 2]) -> Option<(f64, f64)> {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    let mut nz = 0.0;
    for (axis, [lo, hi]) in [xs, ys, zs].into_iter().enumerate() {
        let (oa, da) = (o[axis], d[axis]);
        if da == 0.0 {
            if oa < lo || oa > hi {
                return None;
            }
            continue;
        }
        let (mut a, mut b) = ((lo - oa) / da, (hi - oa) / da);
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        if a > t0 {
            t0 = a;
            nz = if axis == 2 { -da.signum() } else { 0.0 };
        }
        t1 = t1.min(b);
    }
    (t0 <= t1 && t0 > 1e-9).then_some((t0, nz))
}

/// Sub-samples per pixel side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quality {
    #[default]
    Fast,
    Standard,
    High,
}

impl Quality {
    fn samples(self) -> u32 {
        match self {
            Quality::Fast => 1,
            Quality::Standard => 2,
            Quality::High => 3,
        }
    }
}

/// A table with objects, and the seed every random number derives from.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSpec {
    pub table: Table,
    pub objects: Vec<Placed>,
    pub seed: u64,
}

/// An 8-bit RGB image, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// Whether pixel (u, v) lies under the gripper occluder (u < 0.1·width, v ≥ 0.8·height).
pub fn under_gripper(cam: &CameraModel, u: f64, v: f64) -> bool {
    u < 0.1 * f64::from(cam.width) && v >= 0.8 * f64::from(cam.height)
}

/// The usability mask of a synthetic camera: the gripper region dilated by 4 px is unusable.
pub fn gripper_mask(cam: &CameraModel) -> Result<Mask> {
    let (w, h) = (cam.width, cam.height);
    let grey: Vec<u8> = (0..h)
        .flat_map(|v| {
            (0..w).map(move |u| {
                let blocked = f64::from(u) < 0.1 * f64::from(w) + 4.0 && f64::from(v) >= 0.8 * f64::from(h) - 4.0;
                if blocked {
                    0
                } else {
                    255
                }
            })
        })
        .collect();
    Mask::from_grey(w, h, &grey)
}

impl SceneSpec {
    /// A preset: `flat` (the table alone), `calib` (the same, the calibration target), a single
    /// object's name (that object at the origin), or `objects10` (all ten, seeded apart).
    /// A box of `size` (x, y, height) standing on the table, or a cylinder of diameter size x.
    pub fn custom_object(name: &str, size: [f64; 3], cylinder: bool, rgb: [f64; 3], textured: bool) -> ObjectKind {
        let shape = if cylinder { Shape::Cylinder { radius: size[0] / 2.0 } } else { centred_box(size[0], size[1]) };
        ObjectKind { name: name.into(), shape, height: size[2], rgb, textured }
    }

    pub fn preset(name: &str, seed: u64) -> Result<SceneSpec> {
        let table = Table::MagicPaper;
        match name {
            "flat" | "calib" => Ok(SceneSpec { table, objects: vec![], seed }),
            "objects10" => Ok(SceneSpec { table, objects: scatter(&object_kinds(), seed), seed }),
            other => match object_kind(other) {
                Some(kind) => Ok(SceneSpec { table, objects: vec![Placed { kind, x: 0.0, y: 0.0, theta: 0.0 }], seed }),
                None => Err(VisionError::InvalidArgument(format!(
                    "unknown scene `{other}` (presets: flat, calib, objects10, or an object name)"
                ))),
            },
        }
    }

    /// The nearest surface along a map-frame ray: (t, albedo, normal z), the table at Z = 0.
    fn trace(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, [f64; 3], f64)> {
        let mut best: Option<(f64, [f64; 3], f64)> = None;
        if d.z < 0.0 && o.z > 0.0 {
            let t = -o.z / d.z;
            let p = o + d * t;
            let albedo = match &self.table {
                Table::MagicPaper => magic_paper(p.x, p.y),
                Table::Uniform(c) => *c,
                Table::Striped { rgb, stripes } => {
                    stripes.iter().find(|(x, w, _)| (p.x - x).abs() <= w / 2.0).map_or(*rgb, |(_, _, c)| *c)
                }
            };
            best = Some((t, albedo, 1.0));
        }
        for obj in &self.objects {
            if let Some((t, q, nz)) = obj.intersect(o, d) {
                if best.as_ref().is_none_or(|b| t < b.0) {
                    best = Some((t, obj.albedo(&q, nz), nz));
                }
            }
        }
        best
    }

    /// The radiance seen along a ray (light from straight above, no shadows).
    fn radiance(&self, o: &Point3<f64>, d: &Vector3<f64>) -> [f64; 3] {
        match self.trace(o, d) {
            Some((_, albedo, nz)) => albedo.map(|a| a * (0.35 + 0.65 * nz.max(0.0))),
            None => [0.0; 3],
        }
    }

    /// One frame seen by `cam` at camera pose `t_mc` (map frame = base frame here): sub-pixel
    /// samples through §3.2's ray model, a per-frame gain, sensor noise and the gripper.
    /// Parallel over rows; the bytes do not depend on the thread count.
    pub fn render_frame(&self, cam: &CameraModel, t_mc: &Iso3, frame: u64, quality: Quality) -> RgbImage {
        let s = quality.samples();
        let (w, h) = (cam.width as usize, cam.height as usize);
        let gain = 0.98 + 0.04 * unit(&[self.seed, tag::GAIN, frame]);
        // The reconstruction's own pixel → ray map (§3.2), built once per frame.
        let rays = RayGeometry::new(cam, t_mc);
        let origin = rays.origin;
        let mut rgb = vec![0u8; w * h * 3];
        rgb.par_chunks_mut(w * 3).enumerate().for_each(|(v, row)| {
            for u in 0..w {
                let noise = |c: u64| 2.0 * normal(&[self.seed, tag::SENSOR_NOISE, frame, (v * w + u) as u64, c]);
                let px = &mut row[u * 3..u * 3 + 3];
                if under_gripper(cam, u as f64, v as f64) {
                    for (c, (p, base)) in px.iter_mut().zip([35.0, 35.0, 38.0]).enumerate() {
                        *p = (base + noise(c as u64)).round().clamp(0.0, 255.0) as u8;
                    }
                    continue;
                }
                let mut sum = [0.0; 3];
                for sy in 0..s {
                    for sx in 0..s {
                        let uu = u as f64 + (f64::from(sx) + 0.5) / f64::from(s) - 0.5;
                        let vv = v as f64 + (f64::from(sy) + 0.5) / f64::from(s) - 0.5;
                        let d = rays.direction(
                            cam.undistort(0, uu - cam.principal[0]),
                            cam.undistort(1, vv - cam.principal[1]),
                        );
                        let r = self.radiance(&origin, &d);
                        for c in 0..3 {
                            sum[c] += r[c];
                        }
                    }
                }
                let n = f64::from(s * s);
                for c in 0..3 {
                    px[c] = (gain * sum[c] / n + noise(c as u64)).round().clamp(0.0, 255.0) as u8;
                }
            }
        });
        RgbImage { width: cam.width, height: cam.height, rgb }
    }

    /// The top-most surface height at a map point (0 on the bare table).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.objects.iter().filter(|o| o.covers(x, y)).map(|o| o.kind.height).fold(0.0, f64::max)
    }

    /// Scans the scene along `scan` with `cam` (§17.5) and returns the stream (with the gripper
    /// mask) and the ground truth on `grid`.
    pub fn scan(
        &self,
        cam: &CameraModel,
        scan: &ScanSpec,
        quality: Quality,
        grid: &GridSpec,
    ) -> Result<(Stream, GroundTruth)> {
        let path = scan.path(self.seed)?;
        let n = path.len();
        let duration = (n.max(1) - 1) as f64 / 30.0;
        // The true EE position at time t: moving along the path at constant speed, so that each
        // frame time is at its frame's position (a point scan steps between its jittered spots).
        let true_at = |t: f64| -> Iso3 {
            let fraction = if duration > 0.0 { ((t - 0.004) / duration).clamp(0.0, 1.0) } else { 0.0 };
            let [x, y] = scan.position_at(fraction, &path);
            ee_pose(x, y)
        };
        // Recorded samples every 0.01 s over the scan ± 0.05 s, with encoder noise.
        let mut samples = vec![];
        let (start, end) = (0.004 - 0.05, 0.004 + duration + 0.05);
        let count = ((end - start) / 0.01).round() as u64 + 1;
        for k in 0..count {
            let t = start + k as f64 * 0.01;
            let truth = true_at(t);
            let nz = |axis: u64| normal(&[self.seed, tag::POSE_NOISE, k, axis]);
            let p = truth.translation.vector + Vector3::new(nz(0), nz(1), nz(2)) * 0.0005;
            let wobble = UnitQuaternion::from_scaled_axis(Vector3::new(nz(3), nz(4), nz(5)) * 0.1f64.to_radians());
            samples.push((t, Iso3::from_parts(Translation3::from(p), wobble * truth.rotation)));
        }
        let mut stream = Stream::new();
        stream.add_camera(cam.clone())?;
        stream.masks.insert(cam.id.clone(), gripper_mask(cam)?);
        let mut true_cameras = Vec::with_capacity(n);
        for f in 0..n {
            let t = f as f64 / 30.0 + 0.004;
            let truth = true_at(t);
            true_cameras.push(truth * cam.hand_offset);
            let image = self.render_frame(cam, &(truth * cam.hand_offset), f as u64, quality);
            let Some(recorded) = interpolate_pose(&samples, t, 0.1) else {
                return Err(VisionError::InvalidArgument(format!("frame {f} at {t} s has no pose samples around it")));
            };
            stream.push(Frame::from_ee_pose(cam, t, recorded, &image.rgb))?;
        }
        let mut truth = GroundTruth::at_grid(self, grid);
        truth.count_visibility(self, cam, &true_cameras);
        Ok((stream, truth))
    }
}

/// A scene file (JSON): the table, the objects by name with their poses, and optionally a seed
/// (else the word's seed):
/// `{"table": "magic_paper" | {"uniform": [r, g, b]}, "objects": [{"name": "clampS", "x": 0.02,
/// "y": -0.03, "theta": 0.5}], "seed": 3}`.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    table: Option<serde_json::Value>,
    #[serde(default)]
    objects: Vec<ObjectEntry>,
    seed: Option<u64>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    name: String,
    x: f64,
    y: f64,
    #[serde(default)]
    theta: f64,
}

impl SceneSpec {
    /// A scene from the JSON text of a scene file.
    pub fn from_json(text: &str, seed: u64) -> Result<SceneSpec> {
        let bad = |m: String| VisionError::InvalidArgument(format!("scene file: {m}"));
        let f: SceneFile = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let table = match &f.table {
            None => Table::MagicPaper,
            Some(serde_json::Value::String(s)) if s == "magic_paper" => Table::MagicPaper,
            Some(v) => match v.get("uniform").and_then(|c| serde_json::from_value::<[f64; 3]>(c.clone()).ok()) {
                Some(c) if c.iter().all(|x| (0.0..=255.0).contains(x)) => Table::Uniform(c),
                _ => return Err(bad(format!("a table is \"magic_paper\" or {{\"uniform\": [r, g, b]}}, not {v}"))),
            },
        };
        let mut objects = vec![];
        for o in f.objects {
            let kind = object_kind(&o.name).ok_or_else(|| bad(format!("unknown object `{}`", o.name)))?;
            if ![o.x, o.y, o.theta].iter().all(|v| v.is_finite()) {
                return Err(bad(format!("object `{}` has a non-finite pose", o.name)));
            }
            objects.push(Placed { kind, x: o.x, y: o.y, theta: o.theta });
        }
        Ok(SceneSpec { table, objects, seed: f.seed.unwrap_or(seed) })
    }
}

impl ScanSpec {
    /// A scan from JSON: `{"spiral": {"frames": 64, "step": 0.01625}}`, `{"line": {"frames": 48,
    /// "length": 0.28}}` or `{"point": {"frames": 40, "jitter": 0.0003}}` (sizes optional).
    pub fn from_json(text: &str) -> Result<ScanSpec> {
        let bad = |m: String| VisionError::InvalidArgument(format!("scan file: {m}"));
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let obj = v.as_object().filter(|o| o.len() == 1).ok_or_else(|| bad("one of spiral, line or point".into()))?;
        let (kind, args) = obj.iter().next().ok_or_else(|| bad("empty".into()))?;
        let frames =
            args.get("frames").and_then(serde_json::Value::as_u64).ok_or_else(|| bad("`frames` is required".into()))?
                as usize;
        let num = |k: &str, d: f64| args.get(k).and_then(serde_json::Value::as_f64).unwrap_or(d);
        let spec = match kind.as_str() {
            "spiral" => ScanSpec::Spiral { frames, step: num("step", 0.01625) },
            "line" => ScanSpec::Line { frames, length: num("length", 0.28) },
            "point" => ScanSpec::Point { frames, jitter: num("jitter", 0.0003) },
            other => return Err(bad(format!("unknown scan `{other}`"))),
        };
        let ok = match spec {
            ScanSpec::Spiral { frames, step } => frames >= 2 && step > 0.0 && step.is_finite(),
            ScanSpec::Line { frames, length } => frames >= 2 && length > 0.0 && length.is_finite(),
            ScanSpec::Point { frames, jitter } => frames >= 1 && jitter >= 0.0 && jitter.is_finite(),
        };
        if !ok || frames > 100_000 {
            return Err(bad(format!("{spec:?} is not a usable scan")));
        }
        Ok(spec)
    }
}

/// The end-effector pose of a scan at (x, y): straight down from 0.3883 m, yaw 0.
pub fn ee_pose(x: f64, y: f64) -> Iso3 {
    let crane = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.0, 0.0, 1.0, 0.0));
    Iso3::from_parts(Translation3::new(x, y, 0.3883), crane)
}

/// Seeded non-overlapping poses for `kinds` within ±0.1 m (footprints ≥ 1.5 cm apart).
fn scatter(kinds: &[ObjectKind], seed: u64) -> Vec<Placed> {
    let radius = |k: &ObjectKind| match &k.shape {
        Shape::Cylinder { radius } => *radius,
        Shape::Boxes(b) => {
            b.iter().map(|b| b[0].abs().max(b[1].abs()).hypot(b[2].abs().max(b[3].abs()))).fold(0.0, f64::max)
        }
    };
    let mut placed: Vec<Placed> = vec![];
    for (i, k) in kinds.iter().enumerate() {
        for attempt in 0..10_000u64 {
            let r = |c: u64| unit(&[seed, tag::PLACEMENT, i as u64, attempt, c]);
            let (x, y, theta) = (r(0) * 0.24 - 0.12, r(1) * 0.24 - 0.12, r(2) * TAU - PI);
            let clear = placed.iter().all(|p| (p.x - x).hypot(p.y - y) >= radius(&p.kind) + radius(k) + 0.015);
            if clear || attempt == 9_999 {
                placed.push(Placed { kind: k.clone(), x, y, theta });
                break;
            }
        }
    }
    placed
}

/// A scan path (§17.5).
#[derive(Clone, Debug, PartialEq)]
pub enum ScanSpec {
    /// A square spiral from the origin: legs k = 0 … 33 of step·(⌊k/2⌋ + 1) along +x, +y, −x, −y.
    Spiral { frames: usize, step: f64 },
    /// Along x through the origin.
    Line { frames: usize, length: f64 },
    /// One spot, jittered.
    Point { frames: usize, jitter: f64 },
}

impl ScanSpec {
    /// `"spiral N"`, `"line N"` or `"point N"` with the default sizes.
    pub fn parse(text: &str) -> Result<ScanSpec> {
        let mut parts = text.split_whitespace();
        let (kind, n) = (parts.next().unwrap_or(""), parts.next().and_then(|n| n.parse::<usize>().ok()));
        match (kind, n, parts.next()) {
            ("spiral", Some(frames), None) if frames >= 2 => Ok(ScanSpec::Spiral { frames, step: 0.01625 }),
            ("line", Some(frames), None) if frames >= 2 => Ok(ScanSpec::Line { frames, length: 0.28 }),
            ("point", Some(frames), None) if frames >= 1 => Ok(ScanSpec::Point { frames, jitter: 0.0003 }),
            _ => Err(VisionError::InvalidArgument(format!(
                "a scan is \"spiral N\", \"line N\" or \"point N\" (N ≥ 2, or ≥ 1 for a point), not {text:?}"
            ))),
        }
    }

    /// The corners of the spiral or the line (a point scan has none).
    fn corners(&self) -> Vec<[f64; 2]> {
        match *self {
            ScanSpec::Spiral { step, .. } => {
                let mut corners = vec![[0.0, 0.0]];
                for k in 0..34usize {
                    let len = step * (k / 2 + 1) as f64;
                    let [x, y] = corners[k];
                    corners.push(match k % 4 {
                        0 => [x + len, y],
                        1 => [x, y + len],
                        2 => [x - len, y],
                        _ => [x, y - len],
                    });
                }
                corners
            }
            ScanSpec::Line { length, .. } => vec![[-length / 2.0, 0.0], [length / 2.0, 0.0]],
            ScanSpec::Point { .. } => vec![],
        }
    }

    /// The EE (x, y) at `fraction` of the scan: along the spiral or line at constant speed; a
    /// point scan moves straight between its frames' spots.
    pub fn position_at(&self, fraction: f64, frames: &[[f64; 2]]) -> [f64; 2] {
        let corners = self.corners();
        if corners.is_empty() {
            if frames.is_empty() {
                return [0.0, 0.0];
            }
            let f = fraction.clamp(0.0, 1.0) * (frames.len() - 1) as f64;
            let (k, a) = (f.floor() as usize, f - f.floor());
            let (p, q) = (frames[k], frames[(k + 1).min(frames.len() - 1)]);
            return [p[0] + (q[0] - p[0]) * a, p[1] + (q[1] - p[1]) * a];
        }
        let total: f64 = corners.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
        along(&corners, total * fraction.clamp(0.0, 1.0))
    }

    /// The EE (x, y) of every frame.
    pub fn path(&self, seed: u64) -> Result<Vec<[f64; 2]>> {
        match *self {
            ScanSpec::Spiral { frames, .. } => {
                Ok((0..frames).map(|f| self.position_at(f as f64 / (frames - 1).max(1) as f64, &[])).collect())
            }
            ScanSpec::Line { frames, length } => {
                Ok((0..frames).map(|f| [-length / 2.0 + length * f as f64 / (frames - 1).max(1) as f64, 0.0]).collect())
            }
            ScanSpec::Point { frames, jitter } => Ok((0..frames as u64)
                .map(|f| [jitter * normal(&[seed, tag::JITTER, f, 0]), jitter * normal(&[seed, tag::JITTER, f, 1])])
                .collect()),
        }
    }
}

/// The point at arc length s along a polyline.
fn along(corners: &[[f64; 2]], mut s: f64) -> [f64; 2] {
    for w in corners.windows(2) {
        let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if s <= len || len == 0.0 {
            let a = if len == 0.0 { 0.0 } else { s / len };
            return [w[0][0] + (w[1][0] - w[0][0]) * a, w[0][1] + (w[1][1] - w[0][1]) * a];
        }
        s -= len;
    }
    *corners.last().unwrap_or(&[0.0, 0.0])
}

/// Per-cell truth of a scene on a grid (§17.6): the top-most surface's height, the footprint
/// label (0 table, k object k) and the albedo (mean over 4 × 4 sub-samples), plus the objects.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundTruth {
    pub grid: GridSpec,
    pub height: Vec<f32>,
    pub label: Vec<u16>,
    pub albedo: Vec<[f32; 3]>,
    /// (name, x, y, θ, height).
    pub objects: Vec<(String, f64, f64, f64, f64)>,
    /// Per cell, the frames that saw its top-most surface point: inside the image, outside the
    /// gripper, unoccluded (empty until counted).
    pub visibility: Vec<u32>,
}

impl GroundTruth {
    pub fn at_grid(scene: &SceneSpec, grid: &GridSpec) -> GroundTruth {
        let n = grid.cells();
        let mut height = vec![0f32; n];
        let mut label = vec![0u16; n];
        let mut albedo = vec![[0f32; 3]; n];
        let down = Vector3::new(0.0, 0.0, -1.0);
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let k = grid.index(i, j);
                let (x, y) = grid.cell_centre(i, j);
                let p = grid.anchor * Point3::new(x, y, 0.0);
                let mut top = (0.0, 0u16);
                for (o, obj) in scene.objects.iter().enumerate() {
                    if obj.covers(p.x, p.y) && obj.kind.height > top.0 {
                        top = (obj.kind.height, o as u16 + 1);
                    }
                }
                height[k] = top.0 as f32;
                label[k] = top.1;
                let mut sum = [0.0; 3];
                for sy in 0..4 {
                    for sx in 0..4 {
                        let q = Point3::new(
                            p.x + (f64::from(sx) + 0.5) / 4.0 * grid.cell - grid.cell / 2.0,
                            p.y + (f64::from(sy) + 0.5) / 4.0 * grid.cell - grid.cell / 2.0,
                            10.0,
                        );
                        if let Some((_, a, _)) = scene.trace(&q, &down) {
                            for c in 0..3 {
                                sum[c] += a[c];
                            }
                        }
                    }
                }
                albedo[k] = sum.map(|s| (s / 16.0) as f32);
            }
        }
        let objects =
            scene.objects.iter().map(|o| (o.kind.name.to_string(), o.x, o.y, o.theta, o.kind.height)).collect();
        GroundTruth { grid: grid.clone(), height, label, albedo, objects, visibility: vec![] }
    }

    /// Counts, per cell, the camera poses (map frame) that see its top-most surface point.
    pub fn count_visibility(&mut self, scene: &SceneSpec, cam: &CameraModel, cameras: &[Iso3]) {
        let grid = &self.grid;
        let heights = &self.height;
        self.visibility = (0..grid.cells())
            .into_par_iter()
            .map(|k| {
                let (x, y) = grid.cell_centre(k as u32 % grid.nx, k as u32 / grid.nx);
                let p = grid.anchor * Point3::new(x, y, f64::from(heights[k]));
                cameras
                    .iter()
                    .filter(|t| {
                        let pc = t.inverse() * p;
                        let Some([u, v]) = cam.project(&pc.coords) else { return false };
                        let inside =
                            u >= -0.5 && v >= -0.5 && u < f64::from(cam.width) - 0.5 && v < f64::from(cam.height) - 0.5;
                        if !inside || under_gripper(cam, u, v) {
                            return false;
                        }
                        let o = Point3::from(t.translation.vector);
                        let d = p - o;
                        let dist = d.norm();
                        // Unoccluded: the first surface along the ray is the point itself.
                        scene.trace(&o, &(d / dist)).is_some_and(|(tt, _, _)| tt >= dist - 1e-6)
                    })
                    .count() as u32
            })
            .collect();
    }

    /// Writes `truth/truth.json` (grid, objects, layer names) and `truth/layers.bin`
    /// (little-endian f32 arrays in the listed order, cell order) under `dir`.
    pub fn save(&self, dir: &std::path::Path) -> Result<()> {
        let io = |e: std::io::Error| VisionError::io(dir, e);
        let t = dir.join("truth");
        std::fs::create_dir_all(&t).map_err(io)?;
        let a = self.grid.anchor.translation.vector;
        let q = self.grid.anchor.rotation.quaternion();
        let mut layers = vec!["albedo_r", "albedo_g", "albedo_b", "height", "label"];
        if !self.visibility.is_empty() {
            layers.push("visibility");
        }
        let index = serde_json::json!({
            "grid": { "cell": self.grid.cell, "nx": self.grid.nx, "ny": self.grid.ny,
                      "anchor": { "p": [a.x, a.y, a.z], "q": [q.i, q.j, q.k, q.w] } },
            "objects": self.objects.iter().map(|(n, x, y, th, h)| serde_json::json!({"name": n, "x": x, "y": y, "theta": th, "height": h})).collect::<Vec<_>>(),
            "layers": layers,
        });
        let text = serde_json::to_string_pretty(&index).map_err(|e| VisionError::InvalidArgument(e.to_string()))?;
        std::fs::write(t.join("truth.json"), text + "\n").map_err(io)?;
        let mut bytes = Vec::with_capacity(self.height.len() * 4 * layers.len());
        for c in 0..3 {
            bytes.extend(self.albedo.iter().flat_map(|a| a[c].to_le_bytes()));
        }
        bytes.extend(self.height.iter().flat_map(|h| h.to_le_bytes()));
        bytes.extend(self.label.iter().flat_map(|l| f32::from(*l).to_le_bytes()));
        bytes.extend(self.visibility.iter().flat_map(|v| (*v as f32).to_le_bytes()));
        std::fs::write(t.join("layers.bin"), bytes).map_err(io)
    }
}
