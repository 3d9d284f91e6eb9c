//! The only place a DDS participant is made (robots.md §8.1): loopback unless a config says
//! otherwise, one node per process with its spinner on a thread, the QoS profiles of §8.1 and
//! the per-test domain ids.

use super::msgs::RosMessage;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, Subscription};
use rustdds::DomainParticipantBuilder;
use std::net::{IpAddr, Ipv4Addr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Which network cards DDS may use: `[ros2] network` of a config.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NetworkChoice {
    /// 127.0.0.1 only (the default for sims and tests).
    Loopback,
    /// Every card, with multicast discovery: only when a config asks for it.
    All,
    /// These IPv4 addresses.
    Addresses(Vec<Ipv4Addr>),
}

impl NetworkChoice {
    /// The `[ros2] network` value of a validated config (`None` is the loopback default).
    pub fn from_config(n: Option<&crate::config::Network>) -> NetworkChoice {
        use crate::config::Network;
        match n {
            Some(Network::Named(s)) if s == "all" => NetworkChoice::All,
            Some(Network::Addresses(a)) => NetworkChoice::Addresses(a.iter().filter_map(|s| s.parse().ok()).collect()),
            _ => NetworkChoice::Loopback,
        }
    }

    /// The addresses the participant is limited to (`None`: every card).
    pub fn only_networks(&self) -> Option<Vec<IpAddr>> {
        match self {
            NetworkChoice::Loopback => Some(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)]),
            NetworkChoice::All => None,
            NetworkChoice::Addresses(a) => Some(a.iter().map(|&a| IpAddr::V4(a)).collect()),
        }
    }
}

/// The participant builder for a domain and network choice (a unit test checks the loopback
/// filter on it).
pub fn participant_builder(domain: u16, network: &NetworkChoice) -> DomainParticipantBuilder {
    let b = DomainParticipantBuilder::new(domain);
    match network.only_networks() {
        Some(nets) => b.with_only_networks(nets),
        None => b,
    }
}

/// A domain id no other test of this run uses: 10 + (pid + counter) mod 200 (§8.1).
pub fn test_domain() -> u16 {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::SeqCst);
    10 + ((std::process::id().wrapping_add(n)) % 200) as u16
}

/// This process's node (`back_<pid>`), shared by the machine topics, the robot backends and
/// `sendProgram`'s route; its spinner runs on a thread until the last handle is dropped.
#[derive(Clone)]
pub struct RosNode {
    node: Arc<Mutex<Node>>,
    domain: u16,
}

/// Why a topic, publisher or subscription could not be made.
pub type RosResult<T> = Result<T, String>;

impl RosNode {
    /// The participant and node for `domain` on `network`, with the spinner started.
    pub fn new(domain: u16, network: &NetworkChoice) -> RosResult<RosNode> {
        let dp = participant_builder(domain, network)
            .build()
            .map_err(|e| format!("cannot start a DDS participant on domain {domain}: {e:?}"))?;
        let ctx = Context::from_domain_participant(dp).map_err(|e| format!("cannot start ROS 2: {e:?}"))?;
        let name = format!("back_{}", std::process::id());
        let mut node = ctx
            .new_node(
                NodeName::new("/", &name).map_err(|e| format!("node name `{name}`: {e:?}"))?,
                NodeOptions::new().enable_rosout(false),
            )
            .map_err(|e| format!("cannot make node `{name}`: {e:?}"))?;
        let spinner = node.spinner().map_err(|e| format!("cannot spin node `{name}`: {e:?}"))?;
        std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                // A spinner error only ends graph bookkeeping; the topics keep working.
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| format!("cannot start the ROS 2 spinner: {e}"))?;
        Ok(RosNode { node: Arc::new(Mutex::new(node)), domain })
    }

    pub fn domain(&self) -> u16 {
        self.domain
    }

    fn with<T>(&self, f: impl FnOnce(&mut Node) -> RosResult<T>) -> RosResult<T> {
        let mut node = self.node.lock().map_err(|_| "the ROS 2 node is poisoned".to_string())?;
        f(&mut node)
    }

    /// A publisher on `topic` (`/a/b`), reliable and volatile, keeping the last `depth` samples.
    pub fn publisher<M: RosMessage>(&self, topic: &str, depth: usize) -> RosResult<Publisher<M>> {
        let qos = QosProfile::publisher_default()
            .reliability_reliable(WhenFull::DEFAULT)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth });
        self.with(|n| {
            let t = n.create_topic(&ros_name(topic)?, type_name::<M>(), &qos).map_err(|e| topic_error(topic, e))?;
            n.create_publisher(&t, None).map_err(|e| topic_error(topic, e))
        })
    }

    /// A subscription on `topic`: reliable (programs, commands, the e-stop) or best-effort
    /// keep-last 10 (sensor and state streams), so it matches any writer.
    pub fn subscription<M: RosMessage>(&self, topic: &str, reliable: bool) -> RosResult<Subscription<M>> {
        let qos = if reliable {
            QosProfile::subscription_default().reliability_reliable(WhenFull::DEFAULT)
        } else {
            QosProfile::subscription_default().reliability_best_effort()
        }
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: if reliable { 32 } else { 10 } });
        self.with(|n| {
            let t = n.create_topic(&ros_name(topic)?, type_name::<M>(), &qos).map_err(|e| topic_error(topic, e))?;
            n.create_subscription(&t, None).map_err(|e| topic_error(topic, e))
        })
    }

    /// How many readers match `publisher`.
    pub fn subscribers<M: RosMessage>(&self, publisher: &Publisher<M>) -> usize {
        self.node.lock().map(|n| publisher.get_subscription_count(&n)).unwrap_or(0)
    }

    /// How many writers match `subscription`.
    pub fn publishers<M: RosMessage>(&self, subscription: &Subscription<M>) -> usize {
        self.node.lock().map(|n| subscription.get_publisher_count(&n)).unwrap_or(0)
    }

    /// Waits up to `limit` for a reader to match `publisher`; whether one did.
    pub fn wait_for_subscriber<M: RosMessage>(&self, publisher: &Publisher<M>, limit: Duration) -> bool {
        let end = Instant::now() + limit;
        loop {
            if self.subscribers(publisher) > 0 {
                return true;
            }
            if Instant::now() >= end {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for RosNode {
    fn drop(&mut self) {
        if Arc::strong_count(&self.node) == 1 {
            if let Ok(n) = self.node.lock() {
                n.stop_spinner();
            }
        }
    }
}

fn type_name<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::PACKAGE, M::NAME)
}

fn topic_error(topic: &str, e: impl std::fmt::Debug) -> String {
    format!("topic {topic}: {e:?}")
}

/// `/a/b/c` as a ROS name (namespace `/a/b`, base `c`).
pub fn ros_name(topic: &str) -> RosResult<Name> {
    let (ns, base) = topic.rsplit_once('/').ok_or_else(|| format!("topic `{topic}` must start with `/`"))?;
    let ns = if ns.is_empty() { "/" } else { ns };
    Name::new(ns, base).map_err(|e| format!("`{topic}` is not a valid ROS 2 topic name: {e:?}"))
}
