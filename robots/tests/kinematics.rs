//! The arm kinematics of robots.md §7.2: the Jacobian against finite differences, IK round
//! trips over the joint space, every shipped named pose reachable, and the failure cases.

use back_robots::kinematics::{
    isometry_from_pose, pose_from_isometry, solve, solve_from_seeds, Chain, IkParams, KinematicsError,
};
use back_robots::{baxter, pr2, Side};
use nalgebra::{Isometry3, Vector3};

fn chains() -> Vec<(&'static str, Chain, Vec<f64>)> {
    vec![
        ("baxter left", baxter::ee_chain(Side::Left, baxter::DEFAULT_HAND_TO_EE), baxter::NEUTRAL.to_vec()),
        ("baxter right", baxter::ee_chain(Side::Right, baxter::DEFAULT_HAND_TO_EE), baxter::NEUTRAL.to_vec()),
        ("pr2 left", pr2::arm_chain(Side::Left, 0.2), pr2::NEUTRAL.to_vec()),
        ("pr2 right", pr2::arm_chain(Side::Right, 0.2), pr2::NEUTRAL.to_vec()),
    ]
}

/// A deterministic joint vector inside the limits (continuous joints within ±π).
fn sample(chain: &Chain, k: u64) -> Vec<f64> {
    let mut s = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    chain
        .limits()
        .iter()
        .map(|&(lo, hi)| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (-3.0, 3.0) };
            // Stay a little inside the limits, where the Jacobian is not cut by a clamp.
            let m = 0.05 * (hi - lo);
            lo + m + u * (hi - lo - 2.0 * m)
        })
        .collect()
}

#[test]
fn the_jacobian_matches_finite_differences() {
    for (name, chain, _) in chains() {
        for k in 0..5 {
            let q = sample(&chain, k);
            let (tip, jac) = chain.jacobian(&q).expect("jacobian");
            for c in 0..chain.dof() {
                let h = 1e-6;
                let mut qp = q.clone();
                qp[c] += h;
                let tp = chain.forward(&qp).expect("fk");
                let dp = (tp.translation.vector - tip.translation.vector) / h;
                let dr = (tp.rotation * tip.rotation.inverse()).scaled_axis() / h;
                for r in 0..3 {
                    assert!((jac[(r, c)] - dp[r]).abs() < 1e-5, "{name} linear row {r} col {c}");
                    assert!((jac[(r + 3, c)] - dr[r]).abs() < 1e-5, "{name} angular row {r} col {c}");
                }
            }
        }
    }
}

#[test]
fn ik_recovers_poses_reached_by_forward_kinematics() {
    let params = IkParams::default();
    for (name, chain, neutral) in chains() {
        let mut solved = 0;
        for k in 0..40 {
            let q = sample(&chain, 100 + k);
            let target = chain.forward(&q).expect("fk");
            let Some(s) = solve_from_seeds(&chain, &target, None, &neutral, &params).expect("ik") else { continue };
            solved += 1;
            assert!(chain.within_limits(&s.joints), "{name}: solution outside the limits");
            let reached = chain.forward(&s.joints).expect("fk");
            let dp = (reached.translation.vector - target.translation.vector).norm();
            let da = (reached.rotation * target.rotation.inverse()).angle();
            assert!(dp < 1e-4 && da < 1e-3, "{name}: reached {dp} m, {da} rad off");
            assert!(s.position_error < 1e-4 && s.orientation_error < 1e-3);
        }
        // Every sampled pose is reachable by construction; the seeds must find nearly all.
        assert!(solved >= 38, "{name}: only {solved} of 40 reachable poses solved");
    }
}

#[test]
fn a_seed_at_the_answer_converges_at_once() {
    for (name, chain, _) in chains() {
        let q = sample(&chain, 7);
        let target = chain.forward(&q).expect("fk");
        let s = solve(&chain, &target, &q, &IkParams::default()).expect("ik").expect("converges");
        assert_eq!(s.iterations, 0, "{name}");
        assert_eq!(s.joints, q);
    }
}

/// The named poses of robots.md §3.3 (EE point poses in the config frame).
const BAXTER_LEFT_POSES: [(&str, [f64; 7]); 6] = [
    ("home", [0.334217, 0.75386, 0.0362593, -0.00125253, 0.999999, -0.000146851, 0.000236656]),
    ("crane1", [-0.0155901, 0.981296, 0.71078, 0.709046, -0.631526, -0.226613, -0.216967]),
    ("shrug", [0.0354772, 1.20633, 0.150562, -0.370521, 0.381345, 0.578528, 0.618544]),
    ("handing", [1.0858369, 0.0495844, 0.2052459, 0.5398360, -0.5294786, 0.4481372, -0.4768674]),
    ("calibration", [0.434176, 0.633423, 0.48341, 0.000177018, 1.0, -0.000352912, -0.000489087]),
    ("back_scanning", [-0.304942, 0.703968, 0.186738, 0.0, 1.0, 0.0, 0.0]),
];

const BAXTER_RIGHT_POSES: [(&str, [f64; 7]); 2] = [
    ("home", [0.525866, -0.710611, 0.0695764, -0.00122177, 0.999998, 0.00116169, -0.001101]),
    ("crane1", [0.0448714, -1.04476, 0.698522, 0.631511, 0.68929, -0.25435, 0.247748]),
];

fn reachable(chain: &Chain, neutral: &[f64], pose: &[f64; 7]) -> bool {
    let target = isometry_from_pose(pose).expect("a valid pose");
    solve_from_seeds(chain, &target, None, neutral, &IkParams::default()).expect("ik").is_some()
}

/// The config files' numbers (`0.7071068`) are used as written, not as 1/√2.
#[allow(clippy::approx_constant)]
#[test]
fn every_shipped_named_pose_has_an_ik_solution() {
    let left = baxter::ee_chain(Side::Left, baxter::DEFAULT_HAND_TO_EE);
    for (name, pose) in BAXTER_LEFT_POSES {
        assert!(reachable(&left, &baxter::NEUTRAL, &pose), "baxter_left {name} is unreachable");
    }
    let right = baxter::ee_chain(Side::Right, baxter::DEFAULT_HAND_TO_EE);
    for (name, pose) in BAXTER_RIGHT_POSES {
        assert!(reachable(&right, &baxter::NEUTRAL, &pose), "baxter_right {name} is unreachable");
    }
    // pr2_left_arm home (gripper pointing down) and its mirror, with the torso from 5 cm up to
    // the top of its travel.
    let home = [0.55, 0.2, 0.85, 0.0, 0.7071068, 0.0, 0.7071068];
    let mirrored = [0.55, -0.2, 0.85, 0.0, 0.7071068, 0.0, 0.7071068];
    for lift in [0.05, 0.15, pr2::TORSO_LIFT_RANGE.1] {
        assert!(reachable(&pr2::arm_chain(Side::Left, lift), &pr2::NEUTRAL, &home), "pr2 left home, lift {lift}");
        assert!(reachable(&pr2::arm_chain(Side::Right, lift), &pr2::NEUTRAL, &mirrored), "pr2 right home, lift {lift}");
    }
    // With the torso all the way down the rounded chain cannot reach home (the shoulder lift
    // would pass its -0.354 rad limit): the config check of a PR2 arm's named poses must use
    // a torso height, and this pins that it matters.
    let bottom = pr2::TORSO_LIFT_RANGE.0;
    assert!(!reachable(&pr2::arm_chain(Side::Left, bottom), &pr2::NEUTRAL, &home), "pr2 home at the lowest lift");
}

#[test]
fn the_right_arms_mirror_the_left() {
    let mirror = |t: &Isometry3<f64>| Vector3::new(t.translation.x, -t.translation.y, t.translation.z);
    let (bl, br) = (baxter::arm_chain(Side::Left), baxter::arm_chain(Side::Right));
    let (pl, pr) = (pr2::arm_chain(Side::Left, 0.1), pr2::arm_chain(Side::Right, 0.1));
    for k in 0..10 {
        // Mirroring negates the joints that turn about axes normal to the mirror's own normal.
        let q = sample(&bl, k);
        let qm: Vec<f64> = q.iter().enumerate().map(|(i, v)| if i % 2 == 0 { -v } else { *v }).collect();
        let (a, b) = (bl.forward(&q).expect("fk"), br.forward(&qm).expect("fk"));
        assert!((mirror(&a) - b.translation.vector).norm() < 1e-9, "baxter sample {k}");
        let q = sample(&pl, k);
        // PR2: pan and the rolls (z and x axes) change sign; lift and flex (y axes) do not.
        let qm: Vec<f64> = q.iter().enumerate().map(|(i, v)| if [0, 2, 4, 6].contains(&i) { -v } else { *v }).collect();
        let (a, b) = (pl.forward(&q).expect("fk"), pr.forward(&qm).expect("fk"));
        assert!((mirror(&a) - b.translation.vector).norm() < 1e-9, "pr2 sample {k}");
    }
}

#[test]
fn unreachable_targets_and_bad_joint_vectors_fail_cleanly() {
    let chain = baxter::ee_chain(Side::Left, baxter::DEFAULT_HAND_TO_EE);
    let far = isometry_from_pose(&[2.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).expect("pose");
    let r = solve_from_seeds(&chain, &far, None, &baxter::NEUTRAL, &IkParams::default()).expect("ik");
    assert!(r.is_none(), "a point 2.5 m away is out of reach");
    assert_eq!(chain.forward(&[0.0; 6]).err(), Some(KinematicsError::WrongJointCount { expected: 7, found: 6 }));
    let mut q = baxter::NEUTRAL.to_vec();
    q[3] = f64::NAN;
    assert!(matches!(chain.forward(&q), Err(KinematicsError::NotFinite { .. })));
    assert!(solve(&chain, &far, &q, &IkParams::default()).is_err());
    assert!(isometry_from_pose(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_none(), "a zero quaternion");
    assert!(isometry_from_pose(&[f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]).is_none());
}

#[test]
fn solving_is_deterministic_and_poses_round_trip() {
    let chain = pr2::arm_chain(Side::Left, 0.1);
    let target = chain.forward(&sample(&chain, 3)).expect("fk");
    let a = solve_from_seeds(&chain, &target, None, &pr2::NEUTRAL, &IkParams::default()).expect("ik");
    let b = solve_from_seeds(&chain, &target, None, &pr2::NEUTRAL, &IkParams::default()).expect("ik");
    assert_eq!(a, b);
    let p = pose_from_isometry(&target);
    let back = isometry_from_pose(&p).expect("pose");
    assert!((back.translation.vector - target.translation.vector).norm() < 1e-15);
    assert!((back.rotation.angle_to(&target.rotation)) < 1e-12);
}

#[test]
fn the_pr2_head_sits_on_the_torso_lift_link() {
    for lift in [pr2::TORSO_LIFT_RANGE.0, 0.2] {
        // The arm chains start at torso_lift_link; the pan joint is (−0.01707, 0, 0.38145) above it.
        let torso = pr2::arm_chain(Side::Left, lift).mount.translation.vector;
        let axis = Vector3::from(pr2::head_pan_axis(lift));
        assert!((torso + Vector3::new(-0.01707, 0.0, 0.38145) - axis).norm() < 1e-12, "lift {lift}");
    }
    let (pan, tilt) =
        back_robots::kinematics::look_at(&Vector3::from(baxter::HEAD_PAN_AXIS), &Vector3::new(0.6, 0.3, -0.1));
    assert!(pan > 0.0 && pan < baxter::HEAD_PAN_LIMITS.1 && tilt > 0.0, "a point on the left of the table");
}
