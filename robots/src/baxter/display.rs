//! Baxter's hardware without a generic capability (§6.8): halo lights, sonar LEDs, the face
//! screen and the torso fan, as one small trait both backends implement.

use crate::capability::RobotError;
use crate::sim::{DisplayState, SimPart};

/// Pixels for the face screen: 8-bit BGR, row major.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceImage {
    pub width: u32,
    pub height: u32,
    pub bgr: Vec<u8>,
}

/// The face screen's size.
pub const FACE_SIZE: (u32, u32) = (1024, 600);

/// A shipped face drawn for the screen: blank is black; happy, sad and neutral are two eyes and
/// a mouth that curves up, down or not at all.
pub fn shipped_face(name: &str) -> FaceImage {
    let (w, h) = FACE_SIZE;
    let mut bgr = vec![0u8; (3 * w * h) as usize];
    let curve = match name {
        "happy" => 1.0,
        "sad" => -1.0,
        "neutral" => 0.0,
        _ => return FaceImage { width: w, height: h, bgr },
    };
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64, y as f64);
            let eye = [(352.0, 220.0), (672.0, 220.0)].iter().any(|(ex, ey)| (fx - ex).hypot(fy - ey) < 40.0);
            let t = (fx - 512.0) / 220.0;
            let mouth = t.abs() <= 1.0 && (fy - (430.0 - curve * 60.0 * (1.0 - t * t))).abs() < 12.0;
            let i = (3 * (y * w + x)) as usize;
            let v = if eye || mouth { [40, 40, 40] } else { [230, 200, 120] };
            bgr[i..i + 3].copy_from_slice(&v);
        }
    }
    FaceImage { width: w, height: h, bgr }
}

pub trait Display: Send + Sync {
    fn set_halo(&self, red: Option<f64>, green: Option<f64>) -> Result<(), RobotError>;
    fn set_sonar_leds(&self, bits: u16) -> Result<(), RobotError>;
    fn set_sonar_enabled(&self, on: bool) -> Result<(), RobotError>;
    /// A shipped face (`happy`, `sad`, `neutral`, `blank`), an image file, or the wrist view:
    /// `what` names it, `image` carries the pixels of a file or frame (1024 × 600 BGR for a
    /// file), for backends that send them to a screen.
    fn show_face(&self, what: &str, image: Option<&FaceImage>) -> Result<(), RobotError>;
    /// `on`, `off` or `auto`, and a level in percent.
    fn set_fan(&self, mode: &str, level: Option<f64>) -> Result<(), RobotError>;
    fn state(&self) -> Result<DisplayState, RobotError>;
}

impl SimPart {
    fn display<R>(&self, f: impl FnOnce(&mut DisplayState) -> R) -> Result<R, RobotError> {
        let mut w = self
            .world()
            .lock()
            .map_err(|_| RobotError::Connection(format!("the simulator of `{}` stopped", self.config)))?;
        Ok(f(&mut w.display))
    }
}

impl Display for SimPart {
    fn set_halo(&self, red: Option<f64>, green: Option<f64>) -> Result<(), RobotError> {
        self.display(|d| {
            if let Some(r) = red {
                d.red_halo = r;
            }
            if let Some(g) = green {
                d.green_halo = g;
            }
        })
    }
    fn set_sonar_leds(&self, bits: u16) -> Result<(), RobotError> {
        self.display(|d| d.sonar_leds = bits)
    }
    fn set_sonar_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.display(|d| d.sonar_enabled = on)
    }
    fn show_face(&self, what: &str, _image: Option<&FaceImage>) -> Result<(), RobotError> {
        self.display(|d| d.face = what.to_string())
    }
    fn set_fan(&self, mode: &str, level: Option<f64>) -> Result<(), RobotError> {
        self.display(|d| {
            d.fan = mode.to_string();
            if let Some(l) = level {
                d.fan_level = l;
            }
        })
    }
    fn state(&self) -> Result<DisplayState, RobotError> {
        self.display(|d| d.clone())
    }
}
