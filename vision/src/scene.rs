//! The synthetic tabletop renderer (vision.md §17): a seeded, deterministic scene of a textured
//! table and the Table 5.1 objects, rendered through the same `CameraModel` as reconstruction,
//! with lighting, sub-pixel sampling, gain, noise and the gripper occluder; scans along the
//! spiral, line and point paths with noisy recorded poses; and per-cell ground truth.

use crate::camera::{CameraModel, Iso3, RayGeometry};
use crate::error::{Result, VisionError};
use crate::grid::GridSpec;
use crate::stream::{interpolate_pose, Frame, Mask, Stream};
use nalgebra::{Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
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
    hash_on(0x005E_ED0F_BAC4_u64, values)
}

/// The hash continued from a state: `hash(a ++ b) = hash_on(hash(a), b)`, so a prefix shared by
/// several numbers (a lattice corner's three channels, a pixel's three noises) is mixed once.
fn hash_on(state: u64, values: &[u64]) -> u64 {
    values.iter().fold(state, |s, &v| mix(s, v))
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
    normal_of(hash(values))
}

/// The standard normal of a hash.
fn normal_of(h: u64) -> f64 {
    let u1 = to_unit(mix(h, 1)).max(1e-300);
    let u2 = to_unit(mix(h, 2));
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// 2¹⁶ standard normals by Box–Muller, made once from the hash and scaled to mean 0 and
/// variance 1 exactly; the sensor noise picks them by its hash's bits. A pixel's noise is
/// rounded into 8 bits, so 65 536 values are far finer than it can show, and drawing three of them
/// costs one hash instead of three logarithms and cosines (the renderer's costliest part was
/// the noise of every pixel of every frame).
fn normals() -> &'static [f32] {
    static NORMALS: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    NORMALS.get_or_init(|| {
        let pairs = 1u64 << 15;
        let raw: Vec<f64> = (0..pairs)
            .flat_map(|i| {
                let h = hash(&[tag::SENSOR_NOISE, i]);
                let r = (-2.0 * to_unit(mix(h, 1)).max(1e-300).ln()).sqrt();
                let (s, c) = (TAU * to_unit(mix(h, 2))).sin_cos();
                [r * c, r * s]
            })
            .collect();
        let n = raw.len() as f64;
        let mean = raw.iter().sum::<f64>() / n;
        let sd = (raw.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        raw.iter().map(|x| ((x - mean) / sd) as f32).collect()
    })
}

/// A pixel's sensor noise, σ = 2 per channel: three normals picked by 16 bits each of the
/// pixel's hash.
fn sensor_noise(pixel: u64) -> [f64; 3] {
    let table = normals();
    let pick = |shift: u32| 2.0 * f64::from(table[((pixel >> shift) & 0xFFFF) as usize]);
    [pick(0), pick(16), pick(32)]
}

/// Purpose tags, so that no two uses share a stream of numbers.
mod tag {
    pub const VALUE_NOISE: u64 = 1;
    pub const SENSOR_NOISE: u64 = 2;
    pub const GAIN: u64 = 3;
    pub const PLACEMENT: u64 = 4;
    pub const POSE_NOISE: u64 = 5;
    pub const JITTER: u64 = 6;
    pub const FRAME_PERTURBATION: u64 = 7;
    pub const WATER: u64 = 8;
}

fn smoothstep(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// RGB value noise in [−1, 1]³: lattice values from the hash, bilinear with smoothstep weights.
fn value_noise(seed: u64, salt: u64, x: f64, y: f64) -> [f64; 3] {
    let (fx, fy) = (x.floor(), y.floor());
    let (tx, ty) = (smoothstep(x - fx), smoothstep(y - fy));
    let (ix, iy) = (fx as i64, fy as i64);
    let table = (seed == TEXTURE_SEED && salt == 0).then(table_lattice);
    let corner = |i: i64, j: i64| table.and_then(|t| t.at(i, j)).unwrap_or_else(|| lattice_value(seed, salt, i, j));
    let (c00, c10, c01, c11) = (corner(ix, iy), corner(ix + 1, iy), corner(ix, iy + 1), corner(ix + 1, iy + 1));
    [0, 1, 2].map(|c| {
        let a = c00[c] + (c10[c] - c00[c]) * tx;
        let b = c01[c] + (c11[c] - c01[c]) * tx;
        a + (b - a) * ty
    })
}

/// A lattice corner's three channel values, from one shared prefix of the hash.
fn lattice_value(seed: u64, salt: u64, i: i64, j: i64) -> [f64; 3] {
    let prefix = hash(&[seed, tag::VALUE_NOISE, salt, i as u64, j as u64]);
    [0u64, 1, 2].map(|c| to_unit(mix(prefix, c)) * 2.0 - 1.0)
}

/// The table texture's lattice values, worked out a tile at a time when a ray first lands there:
/// the same numbers as `lattice_value`, looked up instead of hashed for every sample of every
/// frame. The tiles cover |x|, |y| ≤ 3 m (the sim's tables and floors); beyond, the hash is used.
struct Lattice {
    tiles: Vec<std::sync::OnceLock<Box<[[f64; 3]]>>>,
}

impl Lattice {
    /// Lattice points per tile side, and tiles per side of the covered square.
    const TILE: i64 = 64;
    const TILES: i64 = 32;
    const HALF: i64 = Self::TILE * Self::TILES / 2;

    fn at(&self, i: i64, j: i64) -> Option<[f64; 3]> {
        let side = Self::TILE * Self::TILES;
        let (a, b) = (i + Self::HALF, j + Self::HALF);
        if !(0..side).contains(&a) || !(0..side).contains(&b) {
            return None;
        }
        let (ta, tb) = (a / Self::TILE, b / Self::TILE);
        let tile = self.tiles.get((tb * Self::TILES + ta) as usize)?.get_or_init(|| {
            let (i0, j0) = (ta * Self::TILE - Self::HALF, tb * Self::TILE - Self::HALF);
            (0..Self::TILE)
                .flat_map(|dj| (0..Self::TILE).map(move |di| lattice_value(TEXTURE_SEED, 0, i0 + di, j0 + dj)))
                .collect()
        });
        tile.get(((b % Self::TILE) * Self::TILE + a % Self::TILE) as usize).copied()
    }
}

fn table_lattice() -> &'static Lattice {
    static LATTICE: std::sync::OnceLock<Lattice> = std::sync::OnceLock::new();
    LATTICE.get_or_init(|| Lattice {
        tiles: (0..Lattice::TILES * Lattice::TILES).map(|_| std::sync::OnceLock::new()).collect(),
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

/// sin(2π·u/λ + ψ), with the whole periods taken out first: the same wave, but the sine sees a
/// small argument (libm's fast path, and no rounding of a phase of hundreds of radians).
fn wave(u: f64, lambda: f64, psi: f64) -> f64 {
    let cycles = u / lambda;
    sin_near_zero(TAU * (cycles - cycles.round()) + psi)
}

/// sin x for x within a few turns of 0 by its Taylor series on [−π/2, π/2] (to x²¹: under 10⁻¹⁵ off), after
/// folding x there: three of them for every sample of the table, where libm's sine with its
/// rounding-mode guard was a fifth of the renderer's time.
fn sin_near_zero(x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    // Into [−π, π], then onto [−π/2, π/2] by sin(π − x) = sin x.
    let x = x - TAU * (x / TAU).round();
    let x = if x > FRAC_PI_2 {
        PI - x
    } else if x < -FRAC_PI_2 {
        -PI - x
    } else {
        x
    };
    let x2 = x * x;
    // Horner over the odd terms: x (1 − x²/(2·3) (1 − x²/(4·5) (1 − …))).
    let mut sum = 1.0;
    for k in (1..=10).rev() {
        let (a, b) = (f64::from(2 * k), f64::from(2 * k + 1));
        sum = 1.0 - x2 / (a * b) * sum;
    }
    x * sum
}

fn magic_paper(x: f64, y: f64) -> [f64; 3] {
    const BASE: [f64; 3] = [140.0, 128.0, 116.0];
    const LAMBDA: [f64; 3] = [0.0045, 0.007, 0.011];
    const PHI_DEG: [f64; 3] = [10.0, 70.0, 130.0];
    const PSI: [f64; 3] = [0.0, 1.0, 2.0];
    const C: [[f64; 3]; 3] = [[45.0, -10.0, -35.0], [-25.0, 40.0, -5.0], [-5.0, -20.0, 45.0]];
    // The wave directions (cos φ, sin φ), computed once.
    static DIRECTIONS: std::sync::OnceLock<[(f64, f64); 3]> = std::sync::OnceLock::new();
    let directions = DIRECTIONS.get_or_init(|| PHI_DEG.map(|d| (d.to_radians().cos(), d.to_radians().sin())));
    let mut a = BASE;
    for k in 0..3 {
        let (cos_phi, sin_phi) = directions[k];
        let s = wave(x * cos_phi + y * sin_phi, LAMBDA[k], PSI[k]);
        for c in 0..3 {
            a[c] += C[k][c] * s;
        }
    }
    let v = value_noise(TEXTURE_SEED, 0, x / 0.003, y / 0.003);
    [0, 1, 2].map(|c| (a[c] + 14.0 * v[c]).clamp(0.0, 255.0))
}

/// An object's solid: boxes (x-extent, y-extent, centre offset) in its own frame, a vertical
/// cylinder, or one of the curved glossy solids of §17.3. Every solid stands on the table
/// (z = 0) and its top-most point is at the kind's `height`.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned boxes in the object frame: (x0, x1, y0, y1).
    Boxes(Vec<[f64; 4]>),
    Cylinder {
        radius: f64,
    },
    /// The `dome`: a vertical cylinder of `radius` capped by the sphere of `sphere_radius`
    /// whose top is at the kind's height, i.e. the solid cylinder ∩ ball. §17.3's dome
    /// (cylinder r 3 × 2 with a cap of sphere radius 4 and cap height 1.5) is not exactly
    /// consistent: the cap cut at z = 2 has base radius √(4² − 2.5²) ≈ 3.12 > 3. Clipping the
    /// cap to the cylinder's radius (the reading taken here) makes the wall rise to
    /// z = 3.5 − 4 + √(4² − 3²) ≈ 2.146 cm at the rim and keeps the footprint a 3 cm disc.
    Dome {
        radius: f64,
        sphere_radius: f64,
    },
    /// The upper half of an ellipsoid with these semi-axes (x, y, z) resting on the table; the
    /// z semi-axis is the height.
    HalfEllipsoid {
        semi: [f64; 3],
    },
}

impl Shape {
    /// The radius of a vertical cylinder about the object's origin that holds the footprint.
    fn bound(&self) -> f64 {
        match self {
            // A box's farthest corner: its largest |x| with its largest |y|.
            Shape::Boxes(boxes) => boxes
                .iter()
                .map(|b| {
                    let (x, y) = (b[0].abs().max(b[1].abs()), b[2].abs().max(b[3].abs()));
                    (x * x + y * y).sqrt()
                })
                .fold(0.0, f64::max),
            Shape::Cylinder { radius } | Shape::Dome { radius, .. } => *radius,
            Shape::HalfEllipsoid { semi } => semi[0].max(semi[1]),
        }
    }
}

/// One of the objects of §17.3.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectKind {
    pub name: String,
    pub shape: Shape,
    pub height: f64,
    pub rgb: [f64; 3],
    pub textured: bool,
    /// The specular coefficient k_s of §17.4 (0 = matte: no highlight).
    pub specular: f64,
    /// What light does at the surface beyond §17.4's diffuse shading and highlight.
    pub optics: Optics,
}

/// How a surface treats light beyond §17.4 (not in vision.md; the objects of the sink and of the
/// point-versus-line-scan program, Diss. Fig. 5.6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Optics {
    /// §17.4: diffuse albedo, plus the panel's highlight where k_s > 0.
    #[default]
    Opaque,
    /// Polished metal: 15 % diffuse albedo and 85 % the mirror image of the scene (the table and
    /// objects around it, the panel, and a dim room of radiance 50 elsewhere).
    Mirror,
    /// Clear glass of index 1.5 on a convex solid: rays refract in, cross the solid and refract
    /// out (or reflect inside), keeping 92 % of their light; where it touches the table the
    /// table is seen through the bottom; its top shows the panel's highlight (k_s).
    Glass,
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
        specular: 0.0,
        optics: Optics::Opaque,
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

/// The k_s of the glossy objects (§17.3).
const GLOSSY_KS: f64 = 0.6;

/// The glossy objects of preset `glossy` (§17.3, k_s = 0.6): `tile`, `dome` and `spoon`. They
/// are kept apart from `object_kinds`, which is Table 5.1's ten; all three are textured with
/// waves so that depth from focus has something to focus on.
pub fn glossy_kinds() -> Vec<ObjectKind> {
    let o = |name: &str, shape, h: f64, rgb: [f64; 3]| ObjectKind {
        name: name.into(),
        shape,
        height: h,
        rgb,
        textured: true,
        specular: GLOSSY_KS,
        optics: Optics::Opaque,
    };
    vec![
        o("tile", centred_box(0.08, 0.08), 0.005, [90.0, 140.0, 200.0]),
        o("dome", Shape::Dome { radius: 0.03, sphere_radius: 0.04 }, 0.035, [200.0, 200.0, 210.0]),
        o("spoon", Shape::HalfEllipsoid { semi: [0.05, 0.015, 0.012] }, 0.012, [190.0, 190.0, 195.0]),
    ]
}

/// The objects of the sink (not in vision.md): `fork`, a shiny steel fork 18 cm long lying
/// flat, its handle 1.2 cm wide, its head 2.5 cm wide with four tines; 1.5 cm tall where it
/// curves up.
pub fn sink_kinds() -> Vec<ObjectKind> {
    let mut fork = vec![[-0.09, 0.02, -0.006, 0.006], [0.02, 0.05, -0.0125, 0.0125]];
    fork.extend([-0.0105, -0.0035, 0.0035, 0.0105].map(|c| [0.05, 0.09, c - 0.002, c + 0.002]));
    vec![ObjectKind {
        name: "fork".into(),
        shape: Shape::Boxes(fork),
        height: 0.015,
        rgb: [165.0, 168.0, 178.0],
        textured: true,
        specular: GLOSSY_KS,
        optics: Optics::Opaque,
    }]
}

/// The reflective and transparent objects of the point-versus-line-scan program (Diss. Fig. 5.6;
/// not in vision.md): `steelBowl`, an upturned polished bowl (the dome's solid, a mirror),
/// `glassPuck`, a clear cylinder 6 cm across and 3 cm tall, and `glassBlock`, a clear block
/// 4 × 4 × 3 cm.
pub fn clear_and_mirror_kinds() -> Vec<ObjectKind> {
    vec![
        ObjectKind {
            name: "steelBowl".into(),
            shape: Shape::Dome { radius: 0.03, sphere_radius: 0.04 },
            height: 0.035,
            rgb: [150.0, 150.0, 155.0],
            textured: false,
            specular: 0.0,
            optics: Optics::Mirror,
        },
        ObjectKind {
            name: "glassPuck".into(),
            shape: Shape::Cylinder { radius: 0.03 },
            height: 0.03,
            rgb: [0.0; 3],
            textured: false,
            specular: GLOSSY_KS,
            optics: Optics::Glass,
        },
        ObjectKind {
            name: "glassBlock".into(),
            shape: centred_box(0.04, 0.04),
            height: 0.03,
            rgb: [0.0; 3],
            textured: false,
            specular: GLOSSY_KS,
            optics: Optics::Glass,
        },
    ]
}

/// Every object the renderer draws by name: Table 5.1's ten, the glossy three, the mirror and
/// the glass, and the sink's fork.
pub fn named_kinds() -> Vec<ObjectKind> {
    object_kinds().into_iter().chain(glossy_kinds()).chain(clear_and_mirror_kinds()).chain(sink_kinds()).collect()
}

/// An object kind by name: one of the ten of Table 5.1, a glossy, mirror or glass one, or the
/// sink's fork.
pub fn object_kind(name: &str) -> Option<ObjectKind> {
    named_kinds().into_iter().find(|k| k.name == name)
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

    /// Whether a ray of a frame may meet the object: rays leave the camera along
    /// D = A·(â, b̂, 1) with â in `a` and b̂ in `b`, so in the coordinates q = A⁻¹(p − origin)
    /// they fill the pyramid q.z > 0, a₀ ≤ q.x/q.z ≤ a₁, b₀ ≤ q.y/q.z ≤ b₁. A box around the
    /// object all of whose corners lie outside one face of the pyramid lies outside it.
    /// `inverse` is A⁻¹.
    fn may_be_seen(&self, rays: &RayGeometry, inverse: &Matrix3<f64>, a: [f64; 2], b: [f64; 2]) -> bool {
        let r = self.kind.shape.bound() * (1.0 + 1e-6) + 1e-6;
        let (z0, z1) = (-1e-6, self.kind.height * (1.0 + 1e-6) + 1e-6);
        let corners: Vec<Vector3<f64>> = [(-r, -r, z0), (r, -r, z0), (-r, r, z0), (r, r, z0)]
            .into_iter()
            .flat_map(|(dx, dy, z)| [(dx, dy, z), (dx, dy, z1)])
            .map(|(dx, dy, z)| inverse * (Point3::new(self.x + dx, self.y + dy, z) - rays.origin))
            .collect();
        // Each corner's side of the five faces (negative: outside), counted only when clearly so.
        let sides: Vec<[bool; 5]> = corners
            .iter()
            .map(|q| {
                let tolerance = -1e-9 * (q.x.abs() + q.y.abs() + q.z.abs());
                [q.z, q.x - a[0] * q.z, a[1] * q.z - q.x, q.y - b[0] * q.z, b[1] * q.z - q.y].map(|f| f < tolerance)
            })
            .collect();
        !(0..5).any(|face| sides.iter().all(|outside| outside[face]))
    }

    fn dir_to_object(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.theta.sin_cos();
        Vector3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z)
    }

    /// The map-frame point of an object-frame point.
    fn object_to_map(&self, p: &Point3<f64>) -> Point3<f64> {
        let (s, c) = self.theta.sin_cos();
        Point3::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y, p.z)
    }

    /// The map-frame direction of an object-frame vector.
    fn dir_from_object(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.theta.sin_cos();
        Vector3::new(c * d.x - s * d.y, s * d.x + c * d.y, d.z)
    }

    /// The nearest hit of the ray with this object: ray parameter, object-frame point, and
    /// the object-frame unit normal there (z is 1 on flat tops and 0 on vertical sides; yaw
    /// leaves z unchanged, so it is the map-frame normal's z too).
    /// Whether a downward ray surely passes the object: its stretch between the object's top and
    /// the table stays farther from the object's vertical axis than the footprint reaches (a
    /// cheap test that spares most rays the exact intersection; it never rules out a hit).
    fn missed(&self, o: &Point3<f64>, d: &Vector3<f64>) -> bool {
        if d.z >= 0.0 {
            return false;
        }
        let (t0, t1) = (((self.kind.height - o.z) / d.z).max(0.0), (-o.z / d.z).max(0.0));
        let (ax, ay) = (o.x + d.x * t0 - self.x, o.y + d.y * t0 - self.y);
        let (bx, by) = (o.x + d.x * t1 - self.x, o.y + d.y * t1 - self.y);
        let (ex, ey) = (bx - ax, by - ay);
        let len2 = ex * ex + ey * ey;
        let s = if len2 > 0.0 { (-(ax * ex + ay * ey) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let (cx, cy) = (ax + ex * s, ay + ey * s);
        let r = self.kind.shape.bound() * (1.0 + 1e-9) + 1e-9;
        cx * cx + cy * cy > r * r
    }

    fn intersect(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, Point3<f64>, Vector3<f64>)> {
        let (oo, dd) = (self.to_object(o), self.dir_to_object(d));
        let h = self.kind.height;
        let mut best: Option<(f64, Point3<f64>, Vector3<f64>)> = None;
        let mut consider = |t: f64, n: Vector3<f64>| {
            if t > 1e-9 && best.is_none_or(|b| t < b.0) {
                best = Some((t, oo + dd * t, n));
            }
        };
        match &self.kind.shape {
            Shape::Boxes(boxes) => {
                for b in boxes {
                    if let Some((t, n)) = slab(&oo, &dd, [b[0], b[1]], [b[2], b[3]], [0.0, h]) {
                        consider(t, n);
                    }
                }
            }
            Shape::Cylinder { radius } => {
                let r = *radius;
                if dd.z != 0.0 {
                    let t = (h - oo.z) / dd.z;
                    let p = oo + dd * t;
                    if p.x * p.x + p.y * p.y <= r * r {
                        consider(t, Vector3::z());
                    }
                }
                let a = dd.x * dd.x + dd.y * dd.y;
                if a > 0.0 {
                    let b = 2.0 * (oo.x * dd.x + oo.y * dd.y);
                    let c = oo.x * oo.x + oo.y * oo.y - r * r;
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / (2.0 * a);
                        let p = oo + dd * t;
                        if (0.0..=h).contains(&p.z) {
                            consider(t, Vector3::new(p.x / r, p.y / r, 0.0));
                        }
                    }
                }
            }
            Shape::Dome { radius, sphere_radius } => {
                // A convex solid (cylinder ∩ slab ∩ ball): the ray enters it where it has
                // entered all three, and the normal is the last-entered part's.
                let centre = Vector3::new(0.0, 0.0, h - sphere_radius);
                let parts = [
                    vertical_cylinder_span(&oo, &dd, *radius),
                    z_span(&oo, &dd, 0.0, h),
                    ellipsoid_span(&oo, &dd, centre, [*sphere_radius; 3]),
                ];
                if let Some((t, part)) = convex_entry(&parts) {
                    let p = oo + dd * t;
                    let n = match part {
                        0 => Vector3::new(p.x, p.y, 0.0) / *radius,
                        1 => Vector3::new(0.0, 0.0, -dd.z.signum()),
                        _ => (p.coords - centre) / *sphere_radius,
                    };
                    consider(t, n);
                }
            }
            Shape::HalfEllipsoid { semi } => {
                let parts = [z_span(&oo, &dd, 0.0, h), ellipsoid_span(&oo, &dd, Vector3::zeros(), *semi)];
                if let Some((t, part)) = convex_entry(&parts) {
                    let p = oo + dd * t;
                    let n = match part {
                        0 => Vector3::new(0.0, 0.0, -dd.z.signum()),
                        _ => Vector3::new(
                            p.x / (semi[0] * semi[0]),
                            p.y / (semi[1] * semi[1]),
                            p.z / (semi[2] * semi[2]),
                        )
                        .normalize(),
                    };
                    consider(t, n);
                }
            }
        }
        best
    }

    /// Where a ray inside the (convex) solid leaves it: ray parameter, the object-frame outward
    /// normal there, and whether it leaves through the bottom (onto the table). Boxes use their
    /// first box.
    fn exit(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, Vector3<f64>, bool)> {
        let h = self.kind.height;
        // The solid is the intersection of up to three convex parts; a part a shape lacks is the
        // whole of space, which a ray never leaves.
        let everywhere = (Some([f64::NEG_INFINITY, f64::INFINITY]), Face::Flat);
        let (second, third) = match &self.kind.shape {
            Shape::Boxes(boxes) => {
                let b = boxes.first()?;
                ((axis_span(o.x, d.x, b[0], b[1]), Face::EndX), (axis_span(o.y, d.y, b[2], b[3]), Face::EndY))
            }
            Shape::Cylinder { radius } => ((vertical_cylinder_span(o, d, *radius), Face::Wall), everywhere),
            Shape::Dome { radius, sphere_radius } => {
                let centre = Vector3::new(0.0, 0.0, h - sphere_radius);
                (
                    (vertical_cylinder_span(o, d, *radius), Face::Wall),
                    (ellipsoid_span(o, d, centre, [*sphere_radius; 3]), Face::Cap(centre, [*sphere_radius; 3])),
                )
            }
            Shape::HalfEllipsoid { semi } => {
                ((ellipsoid_span(o, d, Vector3::zeros(), *semi), Face::Cap(Vector3::zeros(), *semi)), everywhere)
            }
        };
        let (mut t, mut face) = (f64::INFINITY, Face::Flat);
        for (span, part) in [(z_span(o, d, 0.0, h), Face::Flat), second, third] {
            let [_, b] = span?;
            if b < t {
                (t, face) = (b, part);
            }
        }
        if !t.is_finite() || t < 0.0 {
            return None;
        }
        let p = o + d * t;
        let n = match face {
            Face::Flat => Vector3::new(0.0, 0.0, d.z.signum()),
            Face::EndX => Vector3::new(d.x.signum(), 0.0, 0.0),
            Face::EndY => Vector3::new(0.0, d.y.signum(), 0.0),
            Face::Wall => Vector3::new(p.x, p.y, 0.0).normalize(),
            Face::Cap(c, semi) => {
                (p.coords - c).component_div(&Vector3::from(semi).component_mul(&Vector3::from(semi))).normalize()
            }
        };
        Some((t, n, matches!(face, Face::Flat) && d.z < 0.0))
    }

    /// Whether the map-frame point (x, y) lies on the object's footprint.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        self.top_at(x, y).is_some()
    }

    /// The height of the object's top surface above the map-frame point (x, y), or `None` off
    /// its footprint (flat tops give the kind's height; the curved glossy solids their surface).
    pub fn top_at(&self, x: f64, y: f64) -> Option<f64> {
        let p = self.to_object(&Point3::new(x, y, 0.0));
        let h = self.kind.height;
        match &self.kind.shape {
            Shape::Boxes(boxes) => {
                boxes.iter().any(|b| p.x >= b[0] && p.x <= b[1] && p.y >= b[2] && p.y <= b[3]).then_some(h)
            }
            Shape::Cylinder { radius } => (p.x * p.x + p.y * p.y <= radius * radius).then_some(h),
            Shape::Dome { radius, sphere_radius } => {
                let r2 = p.x * p.x + p.y * p.y;
                (r2 <= radius * radius).then(|| h - sphere_radius + (sphere_radius * sphere_radius - r2).sqrt())
            }
            Shape::HalfEllipsoid { semi } => {
                let q = (p.x / semi[0]).powi(2) + (p.y / semi[1]).powi(2);
                (q <= 1.0).then(|| semi[2] * (1.0 - q).sqrt())
            }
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
        // The directions (cos φ, sin φ) of the two waves, 20° and 100°, computed once.
        static WAVES: std::sync::OnceLock<[(f64, f64); 2]> = std::sync::OnceLock::new();
        let [(c1, s1), (c2, s2)] =
            *WAVES.get_or_init(|| [20f64, 100.0].map(|d| (d.to_radians().cos(), d.to_radians().sin())));
        let w1 = 30.0 * wave(x * c1 + y * s1, 0.005, ph1);
        let w2 = 30.0 * wave(x * c2 + y * s2, 0.008, ph2);
        let v = value_noise(TEXTURE_SEED, name, x / 0.003, y / 0.003);
        let d1 = [1.0, -0.5, -0.5];
        let d2 = [-0.5, 1.0, -0.5];
        [0, 1, 2].map(|c| (k.rgb[c] + w1 * d1[c] + w2 * d2[c] + 10.0 * v[c]).clamp(0.0, 255.0))
    }
}

/// The nearest entry of a ray into an axis-aligned box, and the entry face's outward normal.
fn slab(o: &Point3<f64>, d: &Vector3<f64>, xs: [f64; 2], ys: [f64; 2], zs: [f64; 2]) -> Option<(f64, Vector3<f64>)> {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    let mut n = Vector3::zeros();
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
            n = Vector3::zeros();
            n[axis] = -da.signum();
        }
        t1 = t1.min(b);
    }
    (t0 <= t1 && t0 > 1e-9).then_some((t0, n))
}

/// The ray-parameter interval inside the infinite vertical cylinder x² + y² ≤ r² (`None` when
/// the ray misses it).
fn vertical_cylinder_span(o: &Point3<f64>, d: &Vector3<f64>, r: f64) -> Option<[f64; 2]> {
    let a = d.x * d.x + d.y * d.y;
    let c = o.x * o.x + o.y * o.y - r * r;
    if a == 0.0 {
        return (c <= 0.0).then_some([f64::NEG_INFINITY, f64::INFINITY]);
    }
    let b = 2.0 * (o.x * d.x + o.y * d.y);
    let disc = b * b - 4.0 * a * c;
    (disc >= 0.0).then(|| [(-b - disc.sqrt()) / (2.0 * a), (-b + disc.sqrt()) / (2.0 * a)])
}

/// The ray-parameter interval inside the slab z0 ≤ z ≤ z1.
fn z_span(o: &Point3<f64>, d: &Vector3<f64>, z0: f64, z1: f64) -> Option<[f64; 2]> {
    if d.z == 0.0 {
        return (z0..=z1).contains(&o.z).then_some([f64::NEG_INFINITY, f64::INFINITY]);
    }
    let (a, b) = ((z0 - o.z) / d.z, (z1 - o.z) / d.z);
    Some([a.min(b), a.max(b)])
}

/// The ray-parameter interval inside the axis-aligned ellipsoid with this centre and these
/// semi-axes (a sphere when they are equal), solved as a unit sphere in scaled coordinates.
fn ellipsoid_span(o: &Point3<f64>, d: &Vector3<f64>, centre: Vector3<f64>, semi: [f64; 3]) -> Option<[f64; 2]> {
    let q = (o.coords - centre).component_div(&Vector3::from(semi));
    let e = d.component_div(&Vector3::from(semi));
    let a = e.norm_squared();
    if a == 0.0 {
        return None;
    }
    let b = 2.0 * q.dot(&e);
    let c = q.norm_squared() - 1.0;
    let disc = b * b - 4.0 * a * c;
    (disc >= 0.0).then(|| [(-b - disc.sqrt()) / (2.0 * a), (-b + disc.sqrt()) / (2.0 * a)])
}

/// The entry of a ray into the intersection of convex parts given by their intervals: the
/// latest entry, if it is in front and before the earliest exit, and which part it belongs to.
fn convex_entry(parts: &[Option<[f64; 2]>]) -> Option<(f64, usize)> {
    let (mut t0, mut t1, mut which) = (f64::NEG_INFINITY, f64::INFINITY, 0);
    for (k, part) in parts.iter().enumerate() {
        let [a, b] = (*part)?;
        if a > t0 {
            t0 = a;
            which = k;
        }
        t1 = t1.min(b);
    }
    (t0 <= t1 && t0 > 1e-9).then_some((t0, which))
}

/// The first surface along a ray: ray parameter, albedo, map-frame unit normal, k_s, and the
/// object hit (`None`: the table).
struct Hit {
    t: f64,
    albedo: [f64; 3],
    normal: Vector3<f64>,
    specular: f64,
    object: Option<usize>,
}

/// Light kept by a mirror's reflection and through glass; glass's index; the dim room a mirror
/// shows where it mirrors neither the panel nor the table.
const MIRROR_KEEPS: f64 = 0.85;
const GLASS_KEEPS: f64 = 0.92;
const GLASS_INDEX: f64 = 1.5;
const ROOM_RADIANCE: f64 = 50.0;
/// How many mirror and glass interactions one ray follows before it takes the room's radiance.
const MAX_BOUNCES: u32 = 4;

/// Snell's law at a surface of unit normal `n` facing the incoming ray `d` (unit), from index
/// ratio `eta` = n₁ / n₂; `None` past the critical angle (total internal reflection).
fn refract(d: &Vector3<f64>, n: &Vector3<f64>, eta: f64) -> Option<Vector3<f64>> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| d * eta + n * (eta * cos_i - k.sqrt()))
}

/// The mirror image of the direction `d` about the unit normal `n`.
fn reflect(d: &Vector3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
    d - n * (2.0 * d.dot(n))
}

/// Which part of a convex solid a ray leaves it through: the top or bottom, a box's x or y end,
/// the vertical wall of a cylinder, or an ellipsoid (centre, semi-axes) capping it.
#[derive(Clone, Copy)]
enum Face {
    Flat,
    EndX,
    EndY,
    Wall,
    Cap(Vector3<f64>, [f64; 3]),
}

/// The ray-parameter interval inside the slab lo ≤ o + d·t ≤ hi along one axis.
fn axis_span(o: f64, d: f64, lo: f64, hi: f64) -> Option<[f64; 2]> {
    if d == 0.0 {
        return (lo..=hi).contains(&o).then_some([f64::NEG_INFINITY, f64::INFINITY]);
    }
    let (a, b) = ((lo - o) / d, (hi - o) / d);
    Some([a.min(b), a.max(b)])
}

/// The light panel of §17.4: the rectangle at Z = 1.2 m (map frame) centred over the origin,
/// 0.2 m along x by 0.6 m along y, of radiance 400.
const PANEL_Z: f64 = 1.2;
const PANEL_HALF: [f64; 2] = [0.1, 0.3];
const PANEL_RADIANCE: f64 = 400.0;

/// Whether the mirror image of the ray direction `d` about the unit normal `n` at `p` reaches
/// the panel. The panel is never shadowed (the renderer casts no shadows, §17.4).
fn mirror_hits_panel(p: &Point3<f64>, d: &Vector3<f64>, n: &Vector3<f64>, centre: [f64; 2]) -> bool {
    hits_panel(p, &reflect(d, n), centre)
}

/// Whether the ray from `p` along `r` reaches the panel centred over `centre`.
fn hits_panel(p: &Point3<f64>, r: &Vector3<f64>, centre: [f64; 2]) -> bool {
    if r.z <= 0.0 {
        return false;
    }
    let q = p + r * ((PANEL_Z - p.z) / r.z);
    (q.x - centre[0]).abs() <= PANEL_HALF[0] && (q.y - centre[1]).abs() <= PANEL_HALF[1]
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

/// A table with objects, the light over it, running water if any, and the seed every random
/// number derives from.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSpec {
    pub table: Table,
    pub objects: Vec<Placed>,
    pub seed: u64,
    /// The centre (x, y) of §17.4's light panel, which hangs at Z = 1.2 m; §17.4 puts it over
    /// the origin.
    pub light: [f64; 2],
    pub water: Option<Water>,
}

/// Running water over part of the table (a sink's floor seen through it; not in vision.md): the
/// plane Z = `depth` over `extent`, rippled by four travelling waves whose steepest combined
/// slope is `ripple`. A ray through the surface is refracted (index 1.33) and keeps 95 % of its
/// light, and where its mirror image reaches the panel the surface shows a glint of k_s = 0.6,
/// as the glossy objects do. The waves move about 8 mm, a third to a whole wavelength, from one
/// frame to the next (frames are 1/30 s apart), so glints and distortions change every frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Water {
    pub extent: [[f64; 2]; 2],
    pub depth: f64,
    pub ripple: f64,
}

/// Water's refractive index, the light a ray keeps through the surface, and its glint's k_s.
const WATER_INDEX: f64 = 1.33;
const WATER_TRANSMISSION: f64 = 0.95;
const WATER_KS: f64 = 0.6;
/// The waves' phase speed (m/s) and the time between frames (s).
const WAVE_SPEED: f64 = 0.25;
const FRAME_DT: f64 = 1.0 / 30.0;

impl Water {
    /// Whether (x, y) lies over the water.
    fn covers(&self, x: f64, y: f64) -> bool {
        let [[x0, x1], [y0, y1]] = self.extent;
        (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
    }

    /// The surface in frame `frame`: four waves of wavelengths 8 to 30 mm in seeded directions,
    /// each a quarter of the steepest slope, moved on by the frame's time (drawn once a frame,
    /// not once a ray).
    fn at_frame(&self, seed: u64, frame: u64) -> WaterFrame<'_> {
        let t = frame as f64 * FRAME_DT;
        let waves = [0u64, 1, 2, 3].map(|k| {
            let lambda = 0.008 + 0.022 * unit(&[seed, tag::WATER, k, 0]);
            let (uy, ux) = (TAU * unit(&[seed, tag::WATER, k, 1])).sin_cos();
            let phase = TAU * unit(&[seed, tag::WATER, k, 2]) - TAU * WAVE_SPEED * t / lambda;
            Wave { k: TAU / lambda, dir: [ux, uy], phase }
        });
        WaterFrame { water: self, waves }
    }
}

/// One travelling wave at one frame: slope ∝ cos(k·(x·dir) + phase).
#[derive(Clone, Copy)]
struct Wave {
    k: f64,
    dir: [f64; 2],
    phase: f64,
}

/// The water as one frame sees it.
struct WaterFrame<'a> {
    water: &'a Water,
    waves: [Wave; 4],
}

impl WaterFrame<'_> {
    /// The surface's upward unit normal at (x, y).
    fn normal(&self, x: f64, y: f64) -> Vector3<f64> {
        let (mut gx, mut gy) = (0.0, 0.0);
        for w in &self.waves {
            let slope = 0.25 * self.water.ripple * (w.k * (x * w.dir[0] + y * w.dir[1]) + w.phase).cos();
            gx += slope * w.dir[0];
            gy += slope * w.dir[1];
        }
        Vector3::new(-gx, -gy, 1.0).normalize()
    }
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
    /// A scene with §17.4's light over the origin and no water.
    pub fn new(table: Table, objects: Vec<Placed>, seed: u64) -> SceneSpec {
        SceneSpec { table, objects, seed, light: [0.0, 0.0], water: None }
    }

    /// A matte box of `size` (x, y, height) standing on the table, or a cylinder of diameter
    /// size x.
    pub fn custom_object(name: &str, size: [f64; 3], cylinder: bool, rgb: [f64; 3], textured: bool) -> ObjectKind {
        let shape = if cylinder { Shape::Cylinder { radius: size[0] / 2.0 } } else { centred_box(size[0], size[1]) };
        ObjectKind { name: name.into(), shape, height: size[2], rgb, textured, specular: 0.0, optics: Optics::Opaque }
    }

    /// A preset: `flat` (the table alone), `calib` (the same, the calibration target), a single
    /// object's name (that object at the origin), `objects10` (all ten, seeded apart) or
    /// `glossy` (the tile, dome and spoon at fixed poses near the origin, §17.3).
    pub fn preset(name: &str, seed: u64) -> Result<SceneSpec> {
        let table = Table::MagicPaper;
        match name {
            "flat" | "calib" => Ok(SceneSpec::new(table, vec![], seed)),
            "objects10" => Ok(SceneSpec::new(table, scatter(&object_kinds(), seed), seed)),
            "glossy" => Ok(SceneSpec::new(table, glossy_placement(), seed)),
            "clutter5" => {
                // Five of the ten, chosen by the seed, placed like objects10.
                let mut kinds = object_kinds();
                kinds.sort_by(|a, b| {
                    let key = |k: &ObjectKind| {
                        unit(&[
                            seed,
                            tag::PLACEMENT,
                            99,
                            k.name.len() as u64,
                            k.name.as_bytes()[0].into(),
                            k.height.to_bits(),
                        ])
                    };
                    key(a).total_cmp(&key(b))
                });
                kinds.truncate(5);
                Ok(SceneSpec::new(table, scatter(&kinds, seed), seed))
            }
            other => match object_kind(other) {
                Some(kind) => Ok(SceneSpec::new(table, vec![Placed { kind, x: 0.0, y: 0.0, theta: 0.0 }], seed)),
                None => Err(VisionError::InvalidArgument(format!(
                    "unknown scene `{other}` (presets: flat, calib, objects10, clutter5, glossy, or an object name)"
                ))),
            },
        }
    }

    /// The nearest surface along a map-frame ray, the table at Z = 0.
    fn trace(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<Hit> {
        // The nearest surface first; its albedo (the costly part) only for it.
        let mut table_t = (d.z < 0.0 && o.z > 0.0).then(|| -o.z / d.z);
        let mut nearest: Option<(f64, Point3<f64>, Vector3<f64>, usize)> = None;
        for (k, obj) in self.objects.iter().enumerate() {
            if obj.missed(o, d) {
                continue;
            }
            if let Some((t, q, n)) = obj.intersect(o, d) {
                let closer = nearest.as_ref().map_or(table_t.is_none_or(|tt| t < tt), |b| t < b.0);
                if closer {
                    nearest = Some((t, q, n, k));
                    table_t = None;
                }
            }
        }
        if let Some((t, q, n, k)) = nearest {
            let obj = &self.objects[k];
            let normal = obj.dir_from_object(&n);
            return Some(Hit { t, albedo: obj.albedo(&q, n.z), normal, specular: obj.kind.specular, object: Some(k) });
        }
        let t = table_t?;
        let p = o + d * t;
        Some(Hit { t, albedo: self.table_albedo(p.x, p.y), normal: Vector3::z(), specular: 0.0, object: None })
    }

    /// The table's albedo at (x, y).
    fn table_albedo(&self, x: f64, y: f64) -> [f64; 3] {
        match &self.table {
            Table::MagicPaper => magic_paper(x, y),
            Table::Uniform(c) => *c,
            Table::Striped { rgb, stripes } => {
                stripes.iter().find(|(sx, w, _)| (x - sx).abs() <= w / 2.0).map_or(*rgb, |(_, _, c)| *c)
            }
        }
    }

    /// The radiance seen along a ray through the frame's water, if any: through the water
    /// first where the ray meets its surface before anything else.
    fn radiance(&self, o: &Point3<f64>, d: &Vector3<f64>, water: Option<&WaterFrame>) -> [f64; 3] {
        if let Some(w) = water.filter(|w| d.z < 0.0 && o.z > w.water.depth) {
            let t = (w.water.depth - o.z) / d.z;
            let p = o + d * t;
            if w.water.covers(p.x, p.y) {
                // Only an object taller than the water can be met before its surface.
                if self.objects.iter().any(|obj| obj.kind.height > w.water.depth) {
                    if let Some(hit) = self.trace(o, d).filter(|hit| hit.t < t) {
                        return self.shade_hit(o, d, &hit, 0);
                    }
                }
                let n = w.normal(p.x, p.y);
                let glint = if mirror_hits_panel(&p, d, &n, self.light) { WATER_KS * PANEL_RADIANCE } else { 0.0 };
                // Into the denser water there is no total reflection.
                let into = refract(&d.normalize(), &n, 1.0 / WATER_INDEX).unwrap_or(*d);
                return self.shade(&p, &into).map(|l| WATER_TRANSMISSION * l + glint);
            }
        }
        self.shade(o, d)
    }

    /// The radiance of the first surface along a ray (light from straight above, no shadows),
    /// plus k_s times the panel's radiance where a glossy surface mirrors the panel (§17.4); a
    /// mirror or glass object passes the ray on.
    fn shade(&self, o: &Point3<f64>, d: &Vector3<f64>) -> [f64; 3] {
        self.shade_bounced(o, d, 0)
    }

    fn shade_bounced(&self, o: &Point3<f64>, d: &Vector3<f64>, bounces: u32) -> [f64; 3] {
        match self.trace(o, d) {
            Some(hit) => self.shade_hit(o, d, &hit, bounces),
            // Only a ray a mirror or glass sent upwards gets here: the panel, or the room.
            None if bounces > 0 && d.z > 0.0 => [self.sky(o, d); 3],
            None => [0.0; 3],
        }
    }

    /// The radiance of `hit`, the first surface along the ray from `o` along `d`.
    fn shade_hit(&self, o: &Point3<f64>, d: &Vector3<f64>, hit: &Hit, bounces: u32) -> [f64; 3] {
        let p = o + d * hit.t;
        let lit = hit.albedo.map(|a| a * (0.35 + 0.65 * hit.normal.z.max(0.0)));
        // Matte surfaces skip the mirror ray altogether, so their radiance is exactly what it
        // was before glossy objects existed.
        let highlight = if hit.specular > 0.0 && mirror_hits_panel(&p, d, &hit.normal, self.light) {
            hit.specular * PANEL_RADIANCE
        } else {
            0.0
        };
        match hit.object.map(|k| (k, self.objects[k].kind.optics)) {
            None | Some((_, Optics::Opaque)) => lit.map(|l| l + highlight),
            Some((_, Optics::Mirror)) => {
                let r = reflect(&d.normalize(), &hit.normal);
                let seen = self.follow(&p, &r, bounces);
                [0, 1, 2].map(|c| 0.15 * lit[c] + MIRROR_KEEPS * seen[c])
            }
            Some((k, Optics::Glass)) => {
                self.through_glass(k, &p, d, &hit.normal, bounces).map(|l| GLASS_KEEPS * l + highlight)
            }
        }
    }

    /// What a ray leaving a mirror or glass sees, or the room once it has bounced too often.
    fn follow(&self, p: &Point3<f64>, d: &Vector3<f64>, bounces: u32) -> [f64; 3] {
        if bounces + 1 >= MAX_BOUNCES {
            return [ROOM_RADIANCE; 3];
        }
        // Off the surface a little, so the ray does not meet it again at t ≈ 0.
        self.shade_bounced(&(p + d * 1e-7), d, bounces + 1)
    }

    /// What an upward ray that meets nothing sees: the panel's radiance, or the dim room.
    fn sky(&self, o: &Point3<f64>, d: &Vector3<f64>) -> f64 {
        if hits_panel(o, d, self.light) {
            PANEL_RADIANCE
        } else {
            ROOM_RADIANCE
        }
    }

    /// The light a ray entering glass object `k` at `p` (map-frame unit normal `n`) brings back:
    /// refracted in, across the solid (reflected inside past the critical angle), and out, or
    /// the table through the bottom.
    fn through_glass(&self, k: usize, p: &Point3<f64>, d: &Vector3<f64>, n: &Vector3<f64>, bounces: u32) -> [f64; 3] {
        let obj = &self.objects[k];
        let Some(inside) = refract(&d.normalize(), n, 1.0 / GLASS_INDEX) else { return [ROOM_RADIANCE; 3] };
        let (mut q, mut dir) = (obj.to_object(p), obj.dir_to_object(&inside));
        for _ in 0..MAX_BOUNCES {
            let Some((t, out_normal, bottom)) = obj.exit(&q, &dir) else { break };
            q += dir * t;
            let at = obj.object_to_map(&q);
            if bottom {
                return self.table_albedo(at.x, at.y);
            }
            // Leaving: the normal facing the ray inside is −outward.
            match refract(&dir, &-out_normal, GLASS_INDEX) {
                Some(out) => return self.follow(&at, &obj.dir_from_object(&out), bounces),
                None => {
                    dir = reflect(&dir, &out_normal);
                    q += dir * 1e-9;
                }
            }
        }
        [ROOM_RADIANCE; 3]
    }

    /// One frame seen by `cam` at camera pose `t_mc` (map frame = base frame here): sub-pixel
    /// samples through §3.2's ray model, a per-frame gain, sensor noise and the gripper.
    /// Parallel over rows; the bytes do not depend on the thread count.
    pub fn render_frame(&self, cam: &CameraModel, t_mc: &Iso3, frame: u64, quality: Quality) -> RgbImage {
        let s = quality.samples();
        let (w, h) = (cam.width as usize, cam.height as usize);
        let gain = 0.98 + 0.04 * unit(&[self.seed, tag::GAIN, frame]);
        // The reconstruction's own pixel → ray map (§3.2) and the water, once per frame.
        let rays = RayGeometry::new(cam, t_mc);
        let water = self.water.as_ref().map(|w| w.at_frame(self.seed, frame));
        let origin = rays.origin;
        // â and b̂ of every sub-sample column and row, each computed as the pixel loop would.
        let at = |p: usize, k: u32| p as f64 + (f64::from(k) + 0.5) / f64::from(s) - 0.5;
        let ahat: Vec<Vec<f64>> =
            (0..s).map(|sx| (0..w).map(|u| cam.undistort(0, at(u, sx) - cam.principal[0])).collect()).collect();
        let bhat: Vec<Vec<f64>> =
            (0..s).map(|sy| (0..h).map(|v| cam.undistort(1, at(v, sy) - cam.principal[1])).collect()).collect();
        let seen;
        let scene = match self.seen_from(&rays, &ahat, &bhat) {
            Some(s) => {
                seen = s;
                &seen
            }
            None => self,
        };
        let mut rgb = vec![0u8; w * h * 3];
        rgb.par_chunks_mut(w * 3).enumerate().for_each(|(v, row)| {
            for u in 0..w {
                let pixel = hash(&[self.seed, tag::SENSOR_NOISE, frame, (v * w + u) as u64]);
                let noise = sensor_noise(pixel);
                let px = &mut row[u * 3..u * 3 + 3];
                if under_gripper(cam, u as f64, v as f64) {
                    for (c, (p, base)) in px.iter_mut().zip([35.0, 35.0, 38.0]).enumerate() {
                        *p = (base + noise[c]).round().clamp(0.0, 255.0) as u8;
                    }
                    continue;
                }
                let mut sum = [0.0; 3];
                for b in &bhat {
                    for a in &ahat {
                        let d = rays.direction(a[u], b[v]);
                        let r = scene.radiance(&origin, &d, water.as_ref());
                        for c in 0..3 {
                            sum[c] += r[c];
                        }
                    }
                }
                let n = f64::from(s * s);
                for c in 0..3 {
                    px[c] = (gain * sum[c] / n + noise[c]).round().clamp(0.0, 255.0) as u8;
                }
            }
        });
        RgbImage { width: cam.width, height: cam.height, rgb }
    }

    /// The scene without the objects no ray of the frame can meet (every object is tested
    /// against every ray, so a parked object out of view would cost as much as one in it);
    /// `None` when nothing is left out, or when a mirror, glass or water sends rays where the
    /// camera does not look.
    fn seen_from(&self, rays: &RayGeometry, ahat: &[Vec<f64>], bhat: &[Vec<f64>]) -> Option<SceneSpec> {
        if self.water.is_some() || self.objects.iter().any(|o| o.kind.optics != Optics::Opaque) {
            return None;
        }
        let range = |v: &[Vec<f64>]| {
            v.iter().flatten().fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &x| [lo.min(x), hi.max(x)])
        };
        let (a, b) = (range(ahat), range(bhat));
        let inverse = rays.a.try_inverse()?;
        let objects: Vec<Placed> =
            self.objects.iter().filter(|o| o.may_be_seen(rays, &inverse, a, b)).cloned().collect();
        (objects.len() < self.objects.len()).then(|| SceneSpec {
            table: self.table.clone(),
            objects,
            seed: self.seed,
            light: self.light,
            water: None,
        })
    }

    /// The top-most surface height at a map point (0 on the bare table).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.objects.iter().filter_map(|o| o.top_at(x, y)).fold(0.0, f64::max)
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
        let (stream, truth, _) = self.scan_with(cam, scan, quality, grid, &ScanOptions::default())?;
        Ok((stream, truth))
    }

    /// [`SceneSpec::scan`] with §17.5's `frame_perturbation`: each frame's annotated camera pose
    /// (and its EE pose, kept consistent through the hand offset) gets an independent error on
    /// top of the encoder noise, seeded by the scene's seed. `None` is exactly `scan`. Also
    /// returns the true camera pose of every frame (map frame), which the images were rendered
    /// at, so that pose estimation can be scored.
    pub fn scan_with(
        &self,
        cam: &CameraModel,
        scan: &ScanSpec,
        quality: Quality,
        grid: &GridSpec,
        options: &ScanOptions,
    ) -> Result<(Stream, GroundTruth, Vec<Iso3>)> {
        let (stream, true_cameras) = self.scan_frames(cam, scan, quality, options)?;
        let mut truth = GroundTruth::at_grid(self, grid);
        truth.count_visibility(self, cam, &true_cameras);
        Ok((stream, truth, true_cameras))
    }

    /// The frames of [`SceneSpec::scan_with`] and their true camera poses, without the ground
    /// truth (for scans that only need their photographs).
    pub fn scan_frames(
        &self,
        cam: &CameraModel,
        scan: &ScanSpec,
        quality: Quality,
        options: &ScanOptions,
    ) -> Result<(Stream, Vec<Iso3>)> {
        let perturbation = options.perturbation;
        let turn = Iso3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), options.rotation),
        );
        let path = scan.path(self.seed)?;
        let n = path.len();
        let duration = (n.max(1) - 1) as f64 / 30.0;
        // The true EE position at time t: moving along the path at constant speed, so that each
        // frame time is at its frame's position (a point scan steps between its jittered spots).
        let true_at = |t: f64| -> Iso3 {
            let fraction = if duration > 0.0 { ((t - 0.004) / duration).clamp(0.0, 1.0) } else { 0.0 };
            let [x, y] = scan.position_at(fraction, &path);
            turn * ee_pose(x, y)
        };
        // Recorded samples every 0.01 s over the scan ± 0.05 s, with encoder noise.
        let mut samples = vec![];
        let noise = if options.exact_poses { 0.0 } else { 1.0 };
        let (start, end) = (0.004 - 0.05, 0.004 + duration + 0.05);
        let count = ((end - start) / 0.01).round() as u64 + 1;
        for k in 0..count {
            let t = start + k as f64 * 0.01;
            let truth = true_at(t);
            let nz = |axis: u64| normal(&[self.seed, tag::POSE_NOISE, k, axis]);
            let p = truth.translation.vector + Vector3::new(nz(0), nz(1), nz(2)) * (0.0005 * noise);
            let wobble =
                UnitQuaternion::from_scaled_axis(Vector3::new(nz(3), nz(4), nz(5)) * (0.1f64.to_radians() * noise));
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
            let mut frame = Frame::from_ee_pose(cam, t, recorded, &image.rgb);
            if let Some(p) = perturbation {
                frame.pose = p.apply(self.seed, f as u64, &frame.pose);
                frame.ee_pose = Some(frame.pose * cam.hand_offset.inverse());
            }
            stream.push(frame)?;
        }
        Ok((stream, true_cameras))
    }
}

/// How a synthetic scan departs from §17.5's plain path.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScanOptions {
    /// Per-frame errors of the annotated poses (T8).
    pub perturbation: Option<FramePerturbation>,
    /// The whole scan (path and camera yaw) turned by this angle (radians) about the vertical
    /// through the origin: the same scene seen from other viewpoints (T6b's rotated re-scan).
    pub rotation: f64,
    /// Record the true poses, without §17.5's encoder noise: a diagnostic that tells what that
    /// noise costs a target from what its algorithm costs (the eval's `--exact-poses`).
    pub exact_poses: bool,
}

/// §17.5's `frame_perturbation`: independent per-frame errors of the annotated camera poses,
/// the base shake that encoders miss and that pose re-estimation (§15, T8) must undo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FramePerturbation {
    /// Standard deviation (m) of the error along each of map x and y.
    pub xy: f64,
    /// Standard deviation (rad) of the yaw error about the vertical through the camera centre.
    pub yaw: f64,
}

impl FramePerturbation {
    /// Frame `frame`'s perturbed camera pose: a draw of N(0, xy²) on x and y and N(0, yaw²) on
    /// yaw, a pure function of (seed, frame). The yaw turns the camera about the vertical through
    /// its own centre, so it leaves the centre where the translation error put it.
    pub fn apply(&self, seed: u64, frame: u64, pose: &Iso3) -> Iso3 {
        let z = |axis: u64| normal(&[seed, tag::FRAME_PERTURBATION, frame, axis]);
        let shift = Vector3::new(self.xy * z(0), self.xy * z(1), 0.0);
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw * z(2));
        Iso3::from_parts(Translation3::from(pose.translation.vector + shift), yaw * pose.rotation)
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
        Ok(SceneSpec::new(table, objects, f.seed.unwrap_or(seed)))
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
    let radius = |k: &ObjectKind| k.shape.bound();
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

/// The fixed poses of preset `glossy`: the tile, dome and spoon apart from one another and
/// within ±0.11 m of the origin, where even a short CI spiral sees them from many directions.
fn glossy_placement() -> Vec<Placed> {
    let poses = [("tile", -0.05, 0.04, 0.3), ("dome", 0.05, 0.03, 0.0), ("spoon", 0.0, -0.05, 0.4)];
    glossy_kinds()
        .into_iter()
        .filter_map(|kind| {
            let &(_, x, y, theta) = poses.iter().find(|p| p.0 == kind.name)?;
            Some(Placed { kind, x, y, theta })
        })
        .collect()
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
/// label (0 table, k object k) and the albedo (mean over 4 × 4 sub-samples), plus the objects;
/// once a scan's cameras are counted, the visibility and the specular fraction.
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
    /// Per cell, the fraction of the frames that saw its top-most surface point whose mirror ray
    /// there (the ray from the camera reflected about the surface normal) reaches the panel of
    /// §17.4; 0 on matte surfaces and on cells no frame saw (empty until counted).
    pub specular: Vec<f32>,
}

impl GroundTruth {
    pub fn at_grid(scene: &SceneSpec, grid: &GridSpec) -> GroundTruth {
        let down = Vector3::new(0.0, 0.0, -1.0);
        // Per cell, in parallel (each cell is a pure function of the scene): height, label, albedo.
        let cells: Vec<(f32, u16, [f32; 3])> = (0..grid.cells())
            .into_par_iter()
            .map(|k| {
                let (x, y) = grid.cell_centre(k as u32 % grid.nx, k as u32 / grid.nx);
                let p = grid.anchor * Point3::new(x, y, 0.0);
                let mut top = (0.0, 0u16);
                for (o, obj) in scene.objects.iter().enumerate() {
                    if let Some(h) = obj.top_at(p.x, p.y).filter(|h| *h > top.0) {
                        top = (h, o as u16 + 1);
                    }
                }
                let mut sum = [0.0; 3];
                for sy in 0..4 {
                    for sx in 0..4 {
                        let q = Point3::new(
                            p.x + (f64::from(sx) + 0.5) / 4.0 * grid.cell - grid.cell / 2.0,
                            p.y + (f64::from(sy) + 0.5) / 4.0 * grid.cell - grid.cell / 2.0,
                            10.0,
                        );
                        if let Some(hit) = scene.trace(&q, &down) {
                            for (s, a) in sum.iter_mut().zip(hit.albedo) {
                                *s += a;
                            }
                        }
                    }
                }
                (top.0 as f32, top.1, sum.map(|s| (s / 16.0) as f32))
            })
            .collect();
        let height = cells.iter().map(|c| c.0).collect();
        let label = cells.iter().map(|c| c.1).collect();
        let albedo = cells.iter().map(|c| c.2).collect();
        let objects =
            scene.objects.iter().map(|o| (o.kind.name.to_string(), o.x, o.y, o.theta, o.kind.height)).collect();
        GroundTruth { grid: grid.clone(), height, label, albedo, objects, visibility: vec![], specular: vec![] }
    }

    /// Counts, per cell, the camera poses (map frame) that see its top-most surface point, and
    /// the fraction of those whose mirror ray there reaches the panel (§17.6).
    pub fn count_visibility(&mut self, scene: &SceneSpec, cam: &CameraModel, cameras: &[Iso3]) {
        let grid = &self.grid;
        let heights = &self.height;
        let down = Vector3::new(0.0, 0.0, -1.0);
        let (visibility, specular): (Vec<u32>, Vec<f32>) = (0..grid.cells())
            .into_par_iter()
            .map(|k| {
                let (x, y) = grid.cell_centre(k as u32 % grid.nx, k as u32 / grid.nx);
                let p = grid.anchor * Point3::new(x, y, f64::from(heights[k]));
                // The surface at the cell centre, seen from straight above (as the albedo is):
                // its normal and k_s decide the mirror rays.
                let top = scene.trace(&Point3::new(p.x, p.y, 10.0), &down).filter(|hit| hit.specular > 0.0);
                let (mut seen, mut mirrored) = (0u32, 0u32);
                for t in cameras {
                    let pc = t.inverse() * p;
                    let Some([u, v]) = cam.project(&pc.coords) else { continue };
                    let inside =
                        u >= -0.5 && v >= -0.5 && u < f64::from(cam.width) - 0.5 && v < f64::from(cam.height) - 0.5;
                    if !inside || under_gripper(cam, u, v) {
                        continue;
                    }
                    let o = Point3::from(t.translation.vector);
                    let d = p - o;
                    let dist = d.norm();
                    // Unoccluded: the first surface along the ray is the point itself.
                    if !scene.trace(&o, &(d / dist)).is_some_and(|hit| hit.t >= dist - 1e-6) {
                        continue;
                    }
                    seen += 1;
                    if top.as_ref().is_some_and(|hit| mirror_hits_panel(&p, &(d / dist), &hit.normal, scene.light)) {
                        mirrored += 1;
                    }
                }
                let fraction = if seen > 0 { mirrored as f32 / seen as f32 } else { 0.0 };
                (seen, fraction)
            })
            .unzip();
        self.visibility = visibility;
        self.specular = specular;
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
        // A matte scene's all-zero specular layer is left out, so its truth keeps the layers it
        // had before glossy surfaces existed; readers take a missing layer as 0.
        let specular = self.specular.iter().any(|s| *s != 0.0);
        if specular {
            layers.push("specular");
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
        if specular {
            bytes.extend(self.specular.iter().flat_map(|s| s.to_le_bytes()));
        }
        std::fs::write(t.join("layers.bin"), bytes).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lattice_holds_the_hashed_values_on_tile_edges_and_beyond_its_square() {
        let lattice = table_lattice();
        let edge = Lattice::HALF;
        for (i, j) in [(0, 0), (-1, -1), (63, 64), (-64, -65), (200, -333), (edge - 1, -edge), (-edge, edge - 1)] {
            assert_eq!(lattice.at(i, j), Some(lattice_value(TEXTURE_SEED, 0, i, j)), "({i}, {j})");
        }
        assert_eq!(lattice.at(edge, 0), None);
        assert_eq!(lattice.at(0, -edge - 1), None);
    }

    #[test]
    fn a_frame_leaves_out_only_the_objects_none_of_its_rays_can_meet() {
        let cam = CameraModel::baxter_wrist();
        let t_mc = ee_pose(0.0, 0.0) * cam.hand_offset;
        let place = |name: &str, x: f64, y: f64| Placed {
            kind: object_kind(name).expect("a Table 5.1 object"),
            x,
            y,
            theta: 0.3,
        };
        let near = vec![place("duploTall", 0.0, 0.0)];
        // The camera sees the table over x −0.22 … 0.144, y −0.274 … 0.297: one object far off,
        // one just beyond the edge, and bananas across two edges.
        let mut all = near.clone();
        all.extend([place("mustard", 0.8, 0.0), place("padlock", 0.0, -0.32), place("banana", 0.16, 0.0)]);
        all.push(place("banana", 0.0, 0.31));
        let scene = |objects: Vec<Placed>| SceneSpec::new(Table::MagicPaper, objects, 3);
        let full = scene(all.clone());
        let rays = RayGeometry::new(&cam, &t_mc);
        let (ahat, bhat) = cam.tables();
        let seen = full.seen_from(&rays, &[ahat], &[bhat]).expect("the far objects are left out");
        let names: Vec<&str> = seen.objects.iter().map(|o| o.kind.name.as_str()).collect();
        assert_eq!(names, ["duploTall", "banana", "banana"]);
        // What is left out changes no pixel.
        let pixels = |s: &SceneSpec| s.render_frame(&cam, &t_mc, 0, Quality::Fast).rgb;
        let kept = scene(all.into_iter().filter(|o| o.kind.name != "mustard" && o.kind.name != "padlock").collect());
        assert_eq!(pixels(&full), pixels(&kept));
        assert_ne!(pixels(&full), pixels(&scene(near)), "the bananas at the edges are in view");
    }

    #[test]
    fn the_table_sine_is_libms_to_the_last_digits() {
        let worst = (-3000..=3000)
            .map(|k| f64::from(k) * 0.00314159 + 0.37)
            .map(|x| (sin_near_zero(x) - x.sin()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 2e-15, "{worst}");
        assert_eq!(sin_near_zero(0.0), 0.0);
    }

    #[test]
    fn the_sensor_noise_is_normal_with_sigma_two_and_its_channels_are_independent() {
        let n = 200_000u64;
        let draws: Vec<[f64; 3]> = (0..n).map(|p| sensor_noise(hash(&[1, tag::SENSOR_NOISE, 0, p]))).collect();
        for c in 0..3 {
            let mean = draws.iter().map(|d| d[c]).sum::<f64>() / n as f64;
            let var = draws.iter().map(|d| (d[c] - mean).powi(2)).sum::<f64>() / n as f64;
            let beyond = draws.iter().filter(|d| (d[c] - mean).abs() > 2.0 * 1.96).count() as f64 / n as f64;
            assert!(mean.abs() < 0.02, "channel {c}: mean {mean}");
            assert!((var.sqrt() - 2.0).abs() < 0.02, "channel {c}: σ {}", var.sqrt());
            assert!((beyond - 0.05).abs() < 0.003, "channel {c}: {beyond} beyond 1.96 σ");
        }
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let r = draws.iter().map(|d| d[a] * d[b]).sum::<f64>() / n as f64 / 4.0;
            assert!(r.abs() < 0.01, "channels {a}, {b}: correlation {r}");
        }
    }
}
