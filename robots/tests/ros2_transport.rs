//! §10 tests 55 and 56: participants stay on loopback and domains do not hear each other.
#![cfg(feature = "ros2")]

use back_robots::config::Network;
use back_robots::ros2::{drain, test_domain, NetworkChoice, RosNode, StringMsg};
use std::collections::HashSet;
use std::net::{IpAddr, Ipv4Addr};
use std::path::Path;
use std::time::{Duration, Instant};

#[test]
fn loopback_is_the_default_and_limits_the_participant_to_127_0_0_1() {
    assert_eq!(NetworkChoice::from_config(None), NetworkChoice::Loopback);
    let named = Network::Named("loopback".into());
    assert_eq!(NetworkChoice::from_config(Some(&named)), NetworkChoice::Loopback);
    assert_eq!(NetworkChoice::Loopback.only_networks(), Some(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)]));
    // Every card only when a config writes it.
    assert_eq!(NetworkChoice::from_config(Some(&Network::Named("all".into()))).only_networks(), None);
    let listed = Network::Addresses(vec!["10.0.0.5".into()]);
    assert_eq!(
        NetworkChoice::from_config(Some(&listed)).only_networks(),
        Some(vec![IpAddr::V4(Ipv4Addr::new(10, 0, 0, 5))])
    );
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).expect("a source folder").flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_source_makes_a_participant_except_the_participant_module() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = vec![];
    for dir in ["src", "lang/src", "robots/src", "vision/src", "stdlib/src", "tests", "robots/tests"] {
        sources(&root.join(dir), &mut files);
    }
    // Spelled in two pieces so this file does not match itself.
    let (ctx_new, builder_new) = (["Context", "::new("].concat(), ["DomainParticipant", "Builder::new("].concat());
    for f in &files {
        let text = std::fs::read_to_string(f).expect("readable");
        assert!(!text.contains(&ctx_new), "{} calls {ctx_new}: it multicasts on every card", f.display());
        if !f.ends_with("ros2/participant.rs") {
            assert!(!text.contains(&builder_new), "{} builds a participant outside ros2/participant.rs", f.display());
        }
    }
    assert!(files.iter().any(|f| f.ends_with("ros2/participant.rs")));
}

#[test]
fn test_domains_do_not_repeat_in_a_run() {
    let ids: Vec<u16> = (0..200).map(|_| test_domain()).collect();
    assert_eq!(ids.iter().collect::<HashSet<_>>().len(), 200);
    assert!(ids.iter().all(|&d| (10..210).contains(&d)));
}

#[test]
fn a_sample_on_one_domain_is_not_heard_on_the_next() {
    let d = test_domain();
    let topic = "/back/isolation/program";
    let sender = RosNode::new(d, &NetworkChoice::Loopback).expect("participant");
    let same = RosNode::new(d, &NetworkChoice::Loopback).expect("participant");
    let next = RosNode::new(d + 1, &NetworkChoice::Loopback).expect("participant");
    let p = sender.publisher::<StringMsg>(topic, 32).expect("publisher");
    let heard = same.subscription::<StringMsg>(topic, true).expect("subscription");
    let other = next.subscription::<StringMsg>(topic, true).expect("subscription");
    let end = Instant::now() + Duration::from_secs(10);
    let mut got = vec![];
    // Volatile QoS loses samples sent before a match: send until the same domain hears one.
    while got.is_empty() && Instant::now() < end {
        p.publish(StringMsg { data: "xUp".into() }).expect("publish");
        std::thread::sleep(Duration::from_millis(200));
        got = drain(&heard, topic).0;
    }
    assert_eq!(got.first().map(|m| m.data.as_str()), Some("xUp"));
    std::thread::sleep(Duration::from_millis(300));
    assert!(drain(&other, topic).0.is_empty(), "domain {} heard domain {d}", d + 1);
}
