//! Baxter: the arm chains, head data, the display hardware (halo, sonar, face, fan) and the
//! Baxter-only words.

mod arm;
pub mod display;
pub mod words;

pub use arm::{arm_chain, ee_chain, DEFAULT_HAND_TO_EE, NEUTRAL};
pub use display::{shipped_face, Display, FaceImage, FACE_SIZE};
pub use words::BaxterPack;

/// `head_pan` turns about z at this point of `base` (robots.md §7.2) …
pub const HEAD_PAN_AXIS: [f64; 3] = [0.06, 0.0, 0.686];
/// … within ±π/2.
pub const HEAD_PAN_LIMITS: (f64, f64) = (-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
