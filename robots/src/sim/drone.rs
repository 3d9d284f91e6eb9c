//! The drone model (§6.6, §7.7): the flight state machine, EE motion only while flying, a
//! downward range ray and camera, and pidrone's re-zeroable `odom`.

use super::parts::{CameraSim, EeSim, RangeSim};
use super::scene::Scene;
use crate::capability::FlightState;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

#[derive(Clone, Debug)]
pub struct DroneSim {
    /// Poses in `odom`.
    pub ee: EeSim,
    pub state: FlightState,
    pub takeoff_height: f64,
    pub climb_rate: f64,
    pub descent_rate: f64,
    pub min_flight_height: f64,
    pub requires_arming: bool,
    pub range: RangeSim,
    pub camera: Option<CameraSim>,
    /// pidrone position hold (`piDroneToggleTransform`).
    pub position_hold: bool,
    /// `odom` in the world (moved by `piDroneResetTransform`).
    pub odom: Isometry3<f64>,
    /// EMERGENCY: the fall speed that reaches the floor in 0.3 s.
    pub fall_speed: f64,
}

impl DroneSim {
    /// The height of the ground below the drone, in `odom` z.
    pub fn ground_z(&self, scene: &Scene) -> f64 {
        let w = self.odom * self.ee.truth;
        let t = w.translation.vector;
        let g = scene.support_height(t.x, t.y).unwrap_or(0.0);
        g - self.odom.translation.vector.z
    }

    fn set_z(&mut self, z: f64) {
        let mut p = self.ee.truth;
        p.translation.vector.z = z;
        self.ee.truth = p;
        // Climbing and landing are not EE moves: the target follows.
        self.ee.target = p;
    }

    pub fn step(&mut self, dt: f64, _now: f64, scene: &Scene) {
        let ground = self.ground_z(scene);
        let z = self.ee.truth.translation.vector.z;
        match self.state {
            FlightState::Disarmed | FlightState::Armed => {}
            FlightState::TakingOff => {
                let goal = ground + self.takeoff_height;
                let step = self.climb_rate * dt;
                if (goal - z).abs() <= step {
                    self.set_z(goal);
                    self.state = FlightState::Flying;
                } else {
                    self.set_z(z + step * (goal - z).signum());
                }
            }
            FlightState::Flying => {
                if self.position_hold {
                    if let Some(s) = self.ee.next_setpoint(dt) {
                        self.ee.truth = s;
                    }
                } else {
                    self.ee.target = self.ee.truth;
                }
            }
            FlightState::Landing => {
                let step = self.descent_rate * dt;
                if z - ground <= step {
                    self.set_z(ground);
                    self.state = FlightState::Armed;
                } else {
                    self.set_z(z - step);
                }
            }
            FlightState::Emergency => {
                let step = self.fall_speed * dt;
                if z - ground <= step {
                    self.set_z(ground);
                } else {
                    self.set_z(z - step);
                }
            }
        }
    }

    /// pidrone: `odom` re-zeroed at the current x, y and yaw; poses keep their place in the world.
    pub fn reset_transform(&mut self) {
        let t = self.ee.truth.translation.vector;
        let yaw = self.ee.truth.rotation.euler_angles().2;
        let shift = Isometry3::from_parts(
            Translation3::new(t.x, t.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        self.odom *= shift;
        let inv = shift.inverse();
        self.ee.truth = inv * self.ee.truth;
        self.ee.target = inv * self.ee.target;
    }
}
