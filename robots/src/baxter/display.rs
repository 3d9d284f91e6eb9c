//! Baxter's hardware without a generic capability (§6.8): halo lights, sonar LEDs, the face
//! screen and the torso fan, as one small trait both backends implement.

use crate::capability::RobotError;
use crate::sim::{DisplayState, SimPart};

pub trait Display: Send + Sync {
    fn set_halo(&self, red: Option<f64>, green: Option<f64>) -> Result<(), RobotError>;
    fn set_sonar_leds(&self, bits: u16) -> Result<(), RobotError>;
    fn set_sonar_enabled(&self, on: bool) -> Result<(), RobotError>;
    /// A shipped face (`happy`, `sad`, `neutral`, `blank`), an image file, or the wrist view.
    fn show_face(&self, what: &str) -> Result<(), RobotError>;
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
    fn show_face(&self, what: &str) -> Result<(), RobotError> {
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
