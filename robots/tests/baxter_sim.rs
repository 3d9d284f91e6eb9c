//! Acceptance tests of robots.md §10 on a simulated Baxter (stepped clock, `baxter_left`,
//! `tabletop.toml` unless a test says otherwise).
#![allow(clippy::unwrap_used)]

mod common;
use common::*;

const HOME: [f64; 7] = [0.334217, 0.75386, 0.0362593, -0.00125253, 0.999999, -0.000146851, 0.000236656];

#[test]
fn step_moves_change_one_axis_by_the_grid() {
    let mut s = session("baxter_left", None);
    assert!(run(&mut s, 0, "0.01 setGridSize xUp currentPose truePose", 0.0).is_empty());
    let st = stack(&s, 0);
    let (target, truth) = (pose(&st[0]), pose(&st[1]));
    assert!((target[0] - (HOME[0] + 0.01)).abs() < 1e-9, "{target:?}");
    for k in 1..3 {
        assert!((target[k] - HOME[k]).abs() < 1e-9);
    }
    assert!((truth[0] - HOME[0]).abs() < 1e-9, "the true pose has not moved yet");
}

#[test]
fn the_wait_of_a_ten_centimetre_move_ends_at_0_28_s() {
    let mut s = session("baxter_left", None);
    let t0 = s.time();
    let errs = run(&mut s, 0, "0.1 setGridSize xUp waitUntilAtCurrentPosition simTime", 5.0);
    assert!(errs.is_empty(), "{errs:?}");
    let t = num(stack(&s, 0).last().unwrap()) - t0;
    assert!((t - 0.28).abs() < 0.005, "{t}");
}
