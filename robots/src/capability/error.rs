//! `RobotError`: every way a robot command can fail, worded as robots.md §5.5 says. The words
//! layer puts the word in backticks in front (`` `eeRange`: config `pr2_left_arm` has no range
//! capability ``).

use thiserror::Error;

/// A point for messages: three decimals, as the templates show.
fn point(p: &[f64; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3})", p[0], p[1], p[2])
}

/// A number as Back prints it in messages: `2`, `0.5`, `nan`, `inf`.
fn num(v: &f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if *v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        v.to_string()
    }
}

/// "a" or "an" before a robot kind.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum RobotError {
    #[error("config `{config}` has no {capability} capability")]
    NoCapability { config: String, capability: String },
    #[error("config `{config}` is {} {kind}, not {} {expected}", article(kind), article(expected))]
    WrongKind { config: String, kind: String, expected: String },
    /// `what` names the argument; `range` is written as in the word's docs, e.g. `(0, 1]`.
    #[error("{what} {} is outside {range}", num(value))]
    OutOfRange { what: String, value: f64, range: String },
    #[error("{what} is not finite ({})", num(value))]
    NotFinite { what: String, value: f64 },
    /// `bound` is the side that was crossed, e.g. `x ≤ 1.200`.
    #[error("target {} is outside the fence of config `{config}` ({bound}); target unchanged", point(target))]
    OutsideFence { config: String, target: [f64; 3], bound: String },
    #[error(
        "target {} is not reachable by `{config}` (no joint solution within limits); target unchanged",
        point(target)
    )]
    Unreachable { config: String, target: [f64; 3] },
    #[error("joint {joint} = {value:.3} is outside [{lo:.3}, {hi:.3}]")]
    JointLimit { joint: String, value: f64, lo: f64, hi: f64 },
    /// `detail` says what did not happen: `still moving after 30 s`.
    #[error("config `{config}` {detail}")]
    Timeout { config: String, detail: String },
    #[error("config `{config}` has no state on {topic} for {age:.1} s (limit {} s)", num(limit))]
    StaleState { config: String, topic: String, age: f64, limit: f64 },
    #[error("e-stop is engaged; run `estopReset` first")]
    EStop,
    /// `detail` names the state and the way out: `is not flying (state ARMED); run takeoff first`.
    #[error("config `{config}` {detail}")]
    BadState { config: String, detail: String },
    #[error("no machine named `{name}` in this process{}", if *ros2_off { ", and ROS 2 messaging is off" } else { "" })]
    NoMachine { name: String, ros2_off: bool },
    #[error("{0}")]
    Connection(String),
    #[error("{0}")]
    Config(String),
}

#[cfg(test)]
mod tests {
    use super::RobotError::*;

    /// The examples of robots.md §5.5, without the word prefix the words layer adds.
    #[test]
    fn the_templates_of_the_spec() {
        let cases = [
            (
                NoCapability { config: "pr2_left_arm".into(), capability: "range".into() },
                "config `pr2_left_arm` has no range capability",
            ),
            (
                WrongKind { config: "ardrone".into(), kind: "ardrone".into(), expected: "pidrone".into() },
                "config `ardrone` is an ardrone, not a pidrone",
            ),
            (
                WrongKind { config: "baxter_left".into(), kind: "baxter".into(), expected: "aibo".into() },
                "config `baxter_left` is a baxter, not an aibo",
            ),
            (OutOfRange { what: "speed ratio".into(), value: 2.0, range: "(0, 1]".into() }, "speed ratio 2 is outside (0, 1]"),
            (NotFinite { what: "pz".into(), value: f64::NAN }, "pz is not finite (nan)"),
            (
                OutsideFence { config: "baxter_left".into(), target: [1.334217, 0.75386, 0.0362593], bound: "x ≤ 1.200".into() },
                "target (1.334, 0.754, 0.036) is outside the fence of config `baxter_left` (x ≤ 1.200); target unchanged",
            ),
            (
                Unreachable { config: "baxter_left".into(), target: [1.15, 1.25, 0.85] },
                "target (1.150, 1.250, 0.850) is not reachable by `baxter_left` (no joint solution within limits); target unchanged",
            ),
            (
                JointLimit { joint: "left_s0".into(), value: 2.0, lo: -1.70168, hi: 1.70168 },
                "joint left_s0 = 2.000 is outside [-1.702, 1.702]",
            ),
            (Timeout { config: "baxter_left".into(), detail: "still moving after 30 s".into() }, "config `baxter_left` still moving after 30 s"),
            (
                StaleState { config: "baxter_left".into(), topic: "/robot/limb/left/endpoint_pose".into(), age: 0.7, limit: 0.5 },
                "config `baxter_left` has no state on /robot/limb/left/endpoint_pose for 0.7 s (limit 0.5 s)",
            ),
            (EStop, "e-stop is engaged; run `estopReset` first"),
            (
                BadState { config: "pidrone".into(), detail: "is not flying (state ARMED); run takeoff first".into() },
                "config `pidrone` is not flying (state ARMED); run takeoff first",
            ),
            (
                NoMachine { name: "pr2_head".into(), ros2_off: true },
                "no machine named `pr2_head` in this process, and ROS 2 messaging is off",
            ),
        ];
        for (e, want) in cases {
            assert_eq!(e.to_string(), want);
        }
    }
}
