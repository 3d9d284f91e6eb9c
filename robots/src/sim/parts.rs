//! The per-part models of the simulator (§7.2–§7.7): the shared end-effector integrator, arms
//! with their joint model, gripper, range ray and camera; heads, the PR2 base and torso.

use crate::capability::{
    step_setpoint, CameraModel, ControlMode, Dof, Fence, Frame, MovementThresholds, MovementTracker, Pose, SpeedLimits,
};
use crate::kinematics::{solve, solve_from_seeds, Chain, IkParams};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// The pose-controlled frame every arm, base and drone has (§4.1, §4.3, §4.5).
#[derive(Clone, Debug)]
pub struct EeSim {
    pub target: Pose,
    pub truth: Pose,
    pub speed: SpeedLimits,
    pub tracker: MovementTracker,
    pub zero_g: bool,
    pub commands: bool,
    /// `simBlock`: the part is held where it is.
    pub blocked: bool,
    pub dof: Dof,
    pub stamp: f64,
}

impl EeSim {
    pub fn new(pose: Pose, speed: SpeedLimits, thresholds: MovementThresholds, dof: Dof, zero_g: bool) -> EeSim {
        EeSim {
            target: pose,
            truth: pose,
            speed,
            tracker: MovementTracker::new(pose, 0.0, thresholds),
            zero_g,
            commands: true,
            blocked: false,
            dof,
            stamp: 0.0,
        }
    }

    pub fn set_target(&mut self, pose: Pose, now: f64) {
        self.target = pose;
        self.tracker.set_moving(&self.truth, now);
    }

    /// The setpoint one tick on, or `None` when the part must not move this tick.
    pub fn next_setpoint(&mut self, dt: f64) -> Option<Pose> {
        if self.zero_g {
            self.target = self.truth;
            return None;
        }
        if self.blocked || !self.commands {
            return None;
        }
        Some(step_setpoint(&self.truth, &self.target, &self.speed, dt))
    }

    pub fn sample(&mut self, now: f64) {
        self.stamp = now;
        self.tracker.update(&self.truth, &self.target, now);
    }
}

/// The reachability solve of §5.1 for a chain at `joints`.
pub fn seeded_ik(chain: &Chain, joints: &[f64], neutral: &[f64], pose: &Pose) -> Option<Vec<f64>> {
    solve_from_seeds(chain, pose, Some(joints), neutral, &IkParams::default()).ok().flatten().map(|s| s.joints)
}

/// Which arm model: it decides the approach axis and the chain's dependence on the torso.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmKind {
    /// Approach along the EE's +z; fingers close along its y.
    Baxter,
    /// Approach along the tool frame's +x; fingers close along its y.
    Pr2,
}

#[derive(Clone, Debug)]
pub struct GripperSim {
    pub position: f64,
    pub command: f64,
    pub moving: bool,
    pub gripping: bool,
    pub force: f64,
    pub max_opening_m: f64,
    pub finger_length_m: f64,
    pub stroke_time_s: f64,
    pub stamp: f64,
    /// The object held, by index.
    pub holding: Option<usize>,
}

impl GripperSim {
    pub fn new(max_opening_m: f64, finger_length_m: f64, stroke_time_s: f64) -> GripperSim {
        GripperSim {
            position: 100.0,
            command: 100.0,
            moving: false,
            gripping: false,
            force: 50.0,
            max_opening_m,
            finger_length_m,
            stroke_time_s,
            stamp: 0.0,
            holding: None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct RangeSim {
    pub offset: [f64; 3],
    pub min_range: f64,
    pub max_range: f64,
    pub noise_sigma: f64,
    pub reading: Option<f64>,
    pub stamp: f64,
}

#[derive(Clone, Debug)]
pub struct CameraSim {
    pub name: String,
    pub model: CameraModel,
    pub hand_offset: Pose,
    pub rate_hz: f64,
    pub subscribed: bool,
    pub next_due: f64,
    pub pending: Vec<Arc<Frame>>,
    pub latest: Option<Arc<Frame>>,
}

/// One simulated arm: the end effector, its joints and the tools on it.
#[derive(Clone, Debug)]
pub struct ArmSim {
    pub ee: EeSim,
    pub kind: ArmKind,
    pub chain: Chain,
    pub neutral: Vec<f64>,
    pub joints: Vec<f64>,
    pub joint_target: Vec<f64>,
    /// rad/s per joint at speed ratio 1.
    pub joint_speeds: Vec<f64>,
    pub mode: ControlMode,
    /// PR2: the torso lift the chain was built for.
    pub lift: f64,
    pub side: crate::Side,
    pub hand_to_ee: [f64; 3],
    pub gripper: Option<GripperSim>,
    pub range: Option<RangeSim>,
    pub camera: Option<CameraSim>,
    /// Consecutive ticks without an IK solution for the setpoint.
    pub ik_failures: u64,
    /// The joints the limiter's reachability check found for the last target it passed, and
    /// that target.
    pub target_solution: Option<(Pose, Vec<f64>)>,
    /// Set while the arm goes to `target` in joint space because the straight line to it left
    /// the reachable workspace.
    pub detour: Option<Pose>,
    /// The last setpoint no seed solved, so a stuck arm does not repeat the full solve.
    pub failed_setpoint: Option<Pose>,
    /// The config's fence: a detour stops (and the arm turns BLOCKED) rather than leave it.
    pub fence: Fence,
}

impl ArmSim {
    /// The local axis the tool points along.
    pub fn approach(&self) -> Vector3<f64> {
        match self.kind {
            ArmKind::Baxter => Vector3::z(),
            ArmKind::Pr2 => Vector3::x(),
        }
    }

    /// §5.1: the first solution from the current joints, the neutral pose, then the fixed seeds.
    pub fn solve_ik(&self, pose: &Pose) -> Option<Vec<f64>> {
        seeded_ik(&self.chain, &self.joints, &self.neutral, pose)
    }

    /// One tick of motion (§4.3, §7.2): Pose mode follows the setpoint through the IK seeded
    /// with the last joints (fallback seeds on failure); Joints mode integrates the joints.
    pub fn step(&mut self, dt: f64) {
        match self.mode {
            ControlMode::Pose => {
                let Some(setpoint) = self.ee.next_setpoint(dt) else { return };
                if setpoint == self.ee.truth {
                    return;
                }
                if self.detour == Some(self.ee.target) {
                    self.detour_step(dt);
                    return;
                }
                self.detour = None;
                if self.failed_setpoint == Some(setpoint) {
                    self.ik_failures += 1;
                    return;
                }
                let params = IkParams::default();
                let from = |seed: &[f64]| solve(&self.chain, &setpoint, seed, &params).ok().flatten().map(|s| s.joints);
                match from(&self.joints).or_else(|| self.solve_ik(&setpoint)) {
                    Some(q) => {
                        self.joints = q;
                        self.ee.truth = setpoint;
                        self.ik_failures = 0;
                    }
                    // The straight line left the workspace, but the target has a solution: go
                    // there in joint space, as a real arm's joint controller would.
                    None if self.target_solution.as_ref().is_some_and(|(t, _)| *t == self.ee.target) => {
                        self.detour = Some(self.ee.target);
                        self.detour_step(dt);
                    }
                    // Unreachable: the arm stops where it is; the tracker turns BLOCKED.
                    None => {
                        self.failed_setpoint = Some(setpoint);
                        self.ik_failures += 1;
                    }
                }
            }
            ControlMode::Joints => {
                if self.ee.zero_g {
                    self.joint_target = self.joints.clone();
                    self.ee.target = self.ee.truth;
                    return;
                }
                if self.ee.blocked || !self.ee.commands {
                    return;
                }
                let goal = self.joint_target.clone();
                let before = self.joints.clone();
                self.step_joints_toward(&goal, dt);
                match self.chain.forward(&self.joints) {
                    // The path between two joint targets inside the fence can leave it: stop there.
                    Ok(p) if self.fence.contains(p.translation.vector.into()) => self.ee.truth = p,
                    _ => self.joints = before,
                }
                if let Ok(p) = self.chain.forward(&self.joint_target) {
                    self.ee.target = p;
                }
            }
        }
    }

    /// Each joint one tick of its speed limit closer to `goal`.
    fn step_joints_toward(&mut self, goal: &[f64], dt: f64) {
        let r = self.ee.speed.ratio;
        for ((q, t), v) in self.joints.iter_mut().zip(goal).zip(&self.joint_speeds) {
            let step = v * r * dt;
            let d = t - *q;
            *q = if d.abs() <= step { *t } else { *q + step * d.signum() };
        }
    }

    /// One tick of a joint-space detour to the target's solution; the true pose follows the
    /// joints, and lands on the target with them.
    fn detour_step(&mut self, dt: f64) {
        let Some((_, goal)) = self.target_solution.clone() else { return };
        let before = self.joints.clone();
        self.step_joints_toward(&goal, dt);
        let pose = if self.joints == goal { Ok(self.ee.target) } else { self.chain.forward(&self.joints) };
        match pose {
            Ok(p) if self.fence.contains(p.translation.vector.into()) => {
                self.ee.truth = p;
                self.ik_failures = 0;
                if self.joints == goal {
                    self.detour = None;
                }
            }
            _ => {
                self.joints = before;
                self.ik_failures += 1;
            }
        }
    }

    /// The fingertip centre g = EE point + approach · finger length (§7.4), in the config frame.
    pub fn grasp_point(&self, finger_length: f64) -> Vector3<f64> {
        self.ee.truth.translation.vector + self.ee.truth.rotation * (self.approach() * finger_length)
    }

    /// The closing axis of the fingers (EE y), in the config frame.
    pub fn closing_axis(&self) -> Vector3<f64> {
        self.ee.truth.rotation * Vector3::y()
    }
}

/// A head: pan (and tilt) joints moving toward their targets (§7.7).
#[derive(Clone, Debug)]
pub struct HeadSim {
    pub pan: f64,
    pub tilt: f64,
    pub target_pan: f64,
    pub target_tilt: f64,
    pub pan_limits: (f64, f64),
    pub tilt_limits: Option<(f64, f64)>,
    pub max_speed: f64,
    /// `setHeadPanTargetSpeed`'s fraction.
    pub speed_fraction: f64,
    pub nod_time_s: f64,
    pub nod_until: f64,
}

impl HeadSim {
    pub fn step(&mut self, dt: f64, now: f64) {
        let step = self.max_speed * self.speed_fraction * dt;
        for (q, t) in [(&mut self.pan, self.target_pan), (&mut self.tilt, self.target_tilt)] {
            let d = t - *q;
            *q = if d.abs() <= step { t } else { *q + step * d.signum() };
        }
        if self.nod_until <= now {
            self.nod_until = 0.0;
        }
    }
}

/// The PR2 base: a planar end effector in `odom`, driven by its pose target or a twist.
#[derive(Clone, Debug)]
pub struct BaseSim {
    pub ee: EeSim,
    /// Active twist (base frame) and when it expires.
    pub twist: Option<(crate::capability::Twist, f64)>,
    pub twist_timeout_s: f64,
    pub max_twist: (f64, f64),
}

impl BaseSim {
    pub fn step(&mut self, dt: f64, now: f64) {
        if let Some((tw, until)) = self.twist {
            // The tick that ends at the expiry still drives (only the time left of the twist),
            // so a 0.5 s twist moves for exactly 0.5 s.
            let span = (until - (now - dt)).clamp(0.0, dt);
            if span > 1e-12 && !self.ee.blocked && self.ee.commands && !self.ee.zero_g {
                let yaw = self.ee.truth.rotation.euler_angles().2;
                let (s, c) = yaw.sin_cos();
                let v = Vector3::new(c * tw.vx - s * tw.vy, s * tw.vx + c * tw.vy, 0.0);
                let p = self.ee.truth.translation.vector + v * span;
                let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw + tw.wz * span);
                let z = self.ee.truth.translation.vector.z;
                self.ee.truth = Isometry3::from_parts(Translation3::new(p.x, p.y, z), q);
            }
            // While a twist drives the base its target follows, so nothing snaps back.
            self.ee.target = self.ee.truth;
            if now >= until - 1e-9 {
                self.twist = None;
            }
        } else if let Some(s) = self.ee.next_setpoint(dt) {
            self.ee.truth = s;
        }
    }
}

/// The PR2 torso lift.
#[derive(Clone, Debug)]
pub struct TorsoSim {
    pub position: f64,
    pub target: f64,
    pub limits: (f64, f64),
    pub max_speed: f64,
}

impl TorsoSim {
    pub fn step(&mut self, dt: f64) {
        let step = self.max_speed * dt;
        let d = self.target - self.position;
        self.position = if d.abs() <= step { self.target } else { self.position + step * d.signum() };
    }
}
