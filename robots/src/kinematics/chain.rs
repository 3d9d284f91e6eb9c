//! A serial chain: a fixed mount, then per joint a fixed origin and a motion about (or along) a
//! local axis, then a fixed tool frame. Forward kinematics and the geometric Jacobian.

use nalgebra::{Isometry3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};
use std::fmt;

/// How a joint moves: about its local axis (radians) or along it (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// One joint: the fixed transform from the previous frame to the joint frame, its axis in
/// that frame, and its limits (`lo <= q <= hi`; infinite for a continuous joint).
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub origin: Isometry3<f64>,
    pub axis: Unit<Vector3<f64>>,
    pub kind: JointKind,
    pub limits: (f64, f64),
}

impl Joint {
    pub fn revolute(name: &str, origin: Isometry3<f64>, axis: Vector3<f64>, limits: (f64, f64)) -> Joint {
        Joint { name: name.into(), origin, axis: Unit::new_normalize(axis), kind: JointKind::Revolute, limits }
    }

    pub fn continuous(name: &str, origin: Isometry3<f64>, axis: Vector3<f64>) -> Joint {
        Joint::revolute(name, origin, axis, (f64::NEG_INFINITY, f64::INFINITY))
    }

    /// The transform of the joint's own motion at position q.
    fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&self.axis, q))
            }
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(self.axis.into_inner() * q), UnitQuaternion::identity())
            }
        }
    }
}

/// A chain was given a joint vector it cannot use.
#[derive(Clone, Debug, PartialEq)]
pub enum KinematicsError {
    /// The chain has `expected` joints; `found` values were given.
    WrongJointCount { expected: usize, found: usize },
    /// A joint value is NaN or infinite.
    NotFinite { joint: String },
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KinematicsError::WrongJointCount { expected, found } => {
                write!(f, "the chain has {expected} joints, {found} values were given")
            }
            KinematicsError::NotFinite { joint } => write!(f, "joint `{joint}` is not a finite number"),
        }
    }
}

impl std::error::Error for KinematicsError {}

/// mount · Π (origin_i · motion_i(q_i)) · tool.
#[derive(Clone, Debug)]
pub struct Chain {
    pub mount: Isometry3<f64>,
    pub joints: Vec<Joint>,
    pub tool: Isometry3<f64>,
}

impl Chain {
    /// The chain with the limits of the joints named in `limits` replaced (a config's `[joints]`
    /// table tightening the hardware's).
    pub fn with_limits(mut self, limits: Option<&std::collections::BTreeMap<String, [f64; 2]>>) -> Chain {
        for joint in &mut self.joints {
            if let Some([lo, hi]) = limits.and_then(|l| l.get(&joint.name)) {
                joint.limits = (*lo, *hi);
            }
        }
        self
    }

    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.joints.iter().map(|j| j.limits).collect()
    }

    /// The same chain with `extra` appended to its tool frame (an EE point offset, a camera).
    pub fn with_tool(&self, extra: Isometry3<f64>) -> Chain {
        Chain { tool: self.tool * extra, ..self.clone() }
    }

    /// True when every value lies inside its joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof() && self.joints.iter().zip(q).all(|(j, &v)| v >= j.limits.0 && v <= j.limits.1)
    }

    /// `q` clamped into the joint limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            *v = v.clamp(j.limits.0, j.limits.1);
        }
    }

    /// `q` has one finite value per joint.
    pub(crate) fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::WrongJointCount { expected: self.dof(), found: q.len() });
        }
        if let Some((j, _)) = self.joints.iter().zip(q).find(|(_, v)| !v.is_finite()) {
            return Err(KinematicsError::NotFinite { joint: j.name.clone() });
        }
        Ok(())
    }

    /// The tool frame in the chain's base frame.
    pub fn forward(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check(q)?;
        Ok(self.forward_unchecked(q))
    }

    pub(crate) fn forward_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = self.mount;
        for (j, &v) in self.joints.iter().zip(q) {
            t = t * j.origin * j.motion(v);
        }
        t * self.tool
    }

    /// The tool frame and the geometric Jacobian (rows: linear velocity, then angular velocity,
    /// both in the base frame) at q.
    pub fn jacobian(&self, q: &[f64]) -> Result<(Isometry3<f64>, Matrix6xX<f64>), KinematicsError> {
        self.check(q)?;
        Ok(self.jacobian_unchecked(q))
    }

    pub(crate) fn jacobian_unchecked(&self, q: &[f64]) -> (Isometry3<f64>, Matrix6xX<f64>) {
        let mut t = self.mount;
        // Each joint's axis and position in the base frame.
        let mut axes: Vec<(Vector3<f64>, Vector3<f64>, JointKind)> = Vec::with_capacity(self.dof());
        for (j, &v) in self.joints.iter().zip(q) {
            t *= j.origin;
            axes.push((t.rotation * j.axis.into_inner(), t.translation.vector, j.kind));
            t *= j.motion(v);
        }
        let tip = t * self.tool;
        let p = tip.translation.vector;
        let mut jac = Matrix6xX::zeros(self.dof());
        for (c, (z, o, kind)) in axes.iter().enumerate() {
            let (lin, ang) = match kind {
                JointKind::Revolute => (z.cross(&(p - o)), *z),
                JointKind::Prismatic => (*z, Vector3::zeros()),
            };
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
        }
        (tip, jac)
    }
}
