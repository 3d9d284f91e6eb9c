//! `RangeSensor`: one ranging ray fixed to the end effector or body (§1.1, §7.5).

use super::{RangeReading, RobotError, Stamped};

pub trait RangeSensor: Send + Sync {
    fn reading(&self) -> Result<Stamped<RangeReading>, RobotError>;
    /// The value `eeRange` pushes when nothing is in range (65.535).
    fn out_of_range_value(&self) -> f64;
}
