//! The capability bundles of ros2 configs: a `Ros2Part` behind the same limiter chain as the
//! simulator's (§5.1), so no command reaches a topic unchecked.

use super::client::Ros2Link;
use super::participant::{RosNode, RosResult};
use crate::capability::{behind_limiters, Capability, EStop, Head, RobotHandles};
use crate::config::RobotConfig;
use std::sync::Arc;

/// The link (to pump every tick) and the handles of one ros2 config.
pub fn build(node: &RosNode, cfg: &RobotConfig, estop: &Arc<EStop>) -> RosResult<(Ros2Link, RobotHandles)> {
    let (link, part) = Ros2Link::new(node, cfg)?;
    let head = cfg.has(Capability::Head).then(|| Arc::new(part.clone()) as Arc<dyn Head>);
    Ok((link, behind_limiters(cfg, part, head, estop)))
}
