//! The Aibo model (§6.9, §7.7): joints tracking the last sent pose, a dead-reckoned body driven
//! by the gait, posture heights, three IR rays and the accelerometer.

use super::objects::{cast_ray, SimObject};
use super::scene::Scene;
use crate::aibo::{posture_height, HEAD_PAN, HEAD_TILT, NECK};
use crate::capability::{AiboPose, AiboRange};
use nalgebra::{Point3, Vector3};

/// A running gait command: walk or turn, its direction, and when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitCommand {
    pub turn: bool,
    pub direction: f64,
    pub until: f64,
}

#[derive(Clone, Debug)]
pub struct AiboSim {
    pub joints: AiboPose,
    pub sent: AiboPose,
    pub motors: bool,
    pub gait: Option<GaitCommand>,
    /// Body pose in `odom`: x, y, yaw.
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    pub joint_speed_deg_s: f64,
    pub walk_speed: f64,
    pub turn_speed: f64,
    pub ranges: [f64; 3],
    pub stamp: f64,
    pub floor_z: f64,
}

/// (min, max) of near snout, far snout and chest IR (m).
pub const IR_LIMITS: [(f64, f64); 3] = [(0.05, 0.5), (0.2, 1.5), (0.1, 0.9)];

impl AiboSim {
    pub fn height(&self) -> f64 {
        posture_height(&self.joints)
    }

    pub fn step(&mut self, dt: f64, now: f64) {
        self.stamp = now;
        if self.motors {
            let step = self.joint_speed_deg_s * dt;
            for (q, t) in self.joints.iter_mut().zip(self.sent.iter()) {
                let d = t - *q;
                *q = if d.abs() <= step { *t } else { *q + step * d.signum() };
            }
        }
        if let Some(g) = self.gait {
            // The last tick of a gait integrates only the time that is left of it.
            let t0 = now - dt;
            let span = (g.until - t0).clamp(0.0, dt);
            if g.turn {
                self.yaw += g.direction * self.turn_speed * span;
            } else {
                let (s, c) = self.yaw.sin_cos();
                self.x += g.direction * self.walk_speed * span * c;
                self.y += g.direction * self.walk_speed * span * s;
            }
            if now >= g.until - 1e-12 {
                self.gait = None;
            }
        }
    }

    /// A body-frame point and direction in `odom`.
    fn to_world(&self, p: Vector3<f64>, d: Vector3<f64>) -> (Point3<f64>, Vector3<f64>) {
        let (s, c) = self.yaw.sin_cos();
        let rot = |v: Vector3<f64>| Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z);
        let o = rot(p) + Vector3::new(self.x, self.y, self.floor_z);
        (Point3::from(o), rot(d).normalize())
    }

    /// The ray of one IR sensor: origin and direction in `odom`.
    pub fn ray(&self, sensor: AiboRange) -> (Point3<f64>, Vector3<f64>) {
        let h = self.height();
        match sensor {
            AiboRange::NearSnout | AiboRange::FarSnout => {
                let pan = self.joints[HEAD_PAN].to_radians();
                let pitch = (self.joints[NECK] + self.joints[HEAD_TILT]).to_radians();
                let dir = Vector3::new(pan.cos() * pitch.cos(), pan.sin() * pitch.cos(), -pitch.sin());
                let pivot = Vector3::new(0.10, 0.0, h + 0.02);
                self.to_world(pivot + dir * 0.05, dir)
            }
            AiboRange::Chest => {
                let a = 30f64.to_radians();
                self.to_world(Vector3::new(0.12, 0.0, 0.12), Vector3::new(a.cos(), 0.0, -a.sin()))
            }
        }
    }

    pub fn sample_sensors(&mut self, scene: &Scene, objects: &[SimObject]) {
        for (k, sensor) in [AiboRange::NearSnout, AiboRange::FarSnout, AiboRange::Chest].into_iter().enumerate() {
            let (o, d) = self.ray(sensor);
            let (lo, hi) = IR_LIMITS[k];
            self.ranges[k] = cast_ray(scene, objects, &o, &d).filter(|t| *t >= lo && *t <= hi).unwrap_or(hi);
        }
    }
}
