//! `Flight`: a multirotor's flight state machine (§6.6); position setpoints go through its
//! `EndEffector`.

use super::RobotError;
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlightState {
    Disarmed,
    Armed,
    TakingOff,
    Flying,
    Landing,
    Emergency,
}

impl FlightState {
    pub fn name(self) -> &'static str {
        match self {
            FlightState::Disarmed => "DISARMED",
            FlightState::Armed => "ARMED",
            FlightState::TakingOff => "TAKING_OFF",
            FlightState::Flying => "FLYING",
            FlightState::Landing => "LANDING",
            FlightState::Emergency => "EMERGENCY",
        }
    }
}

impl fmt::Display for FlightState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

pub trait Flight: Send + Sync {
    fn arm(&self) -> Result<(), RobotError>;
    fn disarm(&self) -> Result<(), RobotError>;
    fn takeoff(&self) -> Result<(), RobotError>;
    fn land(&self) -> Result<(), RobotError>;
    /// ardrone emergency: FLYING → EMERGENCY, EMERGENCY → DISARMED.
    fn reset(&self) -> Result<(), RobotError>;
    fn flight_state(&self) -> Result<FlightState, RobotError>;
    /// pidrone: re-zero `odom` at the current x, y, yaw.
    fn reset_transform(&self) -> Result<(), RobotError>;
    /// pidrone: position hold on/off; returns the new setting.
    fn toggle_transform(&self) -> Result<bool, RobotError>;
    fn position_hold(&self) -> Result<bool, RobotError>;
}
