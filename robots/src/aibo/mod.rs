//! Aibo: the 18 joints with their limits (degrees, §6.9), the posture tables and body heights
//! (§7.7), and the dog words (`words.rs`).

pub mod words;

pub use crate::capability::{AiboPose, AIBO_JOINTS};
pub use words::AiboPack;

/// Indices into an `AiboPose` (the order of `AIBO_JOINTS`).
pub const NECK: usize = 12;
pub const HEAD_PAN: usize = 13;
pub const HEAD_TILT: usize = 14;

/// Joint limits in degrees, in `AIBO_JOINTS` order (§6.9): every leg's J1, J2, J3, then neck,
/// head pan, head tilt, tail pan, tail tilt and mouth.
pub const LIMITS: [(f64, f64); 18] = {
    const LEG: [(f64, f64); 3] = [(-115.0, 130.0), (-10.0, 88.0), (-25.0, 122.0)];
    const REST: [(f64, f64); 6] =
        [(-80.0, 3.0), (-93.0, 93.0), (-20.0, 50.0), (-65.0, 65.0), (0.0, 63.0), (-58.0, -3.0)];
    let mut out = [(0.0, 0.0); 18];
    let mut i = 0;
    while i < 18 {
        out[i] = if i < 12 { LEG[i % 3] } else { REST[i - 12] };
        i += 1;
    }
    out
};

/// Legs J1, J2, J3 for all four legs, then neck, head pan, head tilt, tail pan, tail tilt,
/// mouth. These postures are ours (Ein's server kept its own): standing with the head level.
pub const STAND: AiboPose =
    [0.0, 10.0, 30.0, 0.0, 10.0, 30.0, 0.0, 10.0, 30.0, 0.0, 10.0, 30.0, 0.0, 0.0, 0.0, 0.0, 30.0, -10.0];
/// Hind legs folded under the body.
pub const SIT: AiboPose =
    [0.0, 10.0, 30.0, -60.0, 10.0, 110.0, -60.0, 10.0, 110.0, 0.0, 10.0, 30.0, 0.0, 0.0, 0.0, 0.0, 30.0, -10.0];
/// Legs stretched out, belly on the floor.
pub const LAY: AiboPose =
    [90.0, 10.0, 60.0, -90.0, 10.0, 60.0, -90.0, 10.0, 60.0, 90.0, 10.0, 60.0, 0.0, 0.0, 0.0, 0.0, 30.0, -10.0];

/// Body heights standing, sitting and lying (§7.7).
const HEIGHTS: [f64; 3] = [0.20, 0.14, 0.08];

/// The largest joint difference between two poses (degrees).
pub fn max_difference(a: &AiboPose, b: &AiboPose) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The body height of the posture nearest to `joints`.
pub fn posture_height(joints: &AiboPose) -> f64 {
    let d = [max_difference(joints, &STAND), max_difference(joints, &SIT), max_difference(joints, &LAY)];
    let mut best = 0;
    for k in 1..3 {
        if d[k] < d[best] {
            best = k;
        }
    }
    HEIGHTS[best]
}
