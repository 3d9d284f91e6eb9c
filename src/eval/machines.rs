//! The robot programs of `back eval` that each show one robot doing something visible: two Baxter
//! arms carrying blocks at once, the PR2 at its table, the Aibo's walk and a drone's square.
//! Every goal comes from the seed; every figure is read from the simulator's truth.

use super::harness::{numbers, turn_error_deg, write_scene, Look, Rng, Sim, Solid, TableScene};
use super::{Figure, Outcome, Setup};
use back_robots::capability::AIBO_JOINTS;
use back_robots::sim::{PartModel, SimEvent};
use std::f64::consts::{PI, TAU};

const TWO_ARMS: &str = include_str!("../../examples/baxter_two_arms.back");
const PR2: &str = include_str!("../../examples/pr2_torso_head_arms.back");
const AIBO: &str = include_str!("../../examples/aibo_walk.back");
const DRONE: &str = include_str!("../../examples/drone_square.back");
const PR2_ROOM: &str = include_str!("../../robots/scenes/pr2_room.toml");
const ROOM: &str = include_str!("../../robots/scenes/room.toml");
const FLOOR: &str = include_str!("../../robots/scenes/floor.toml");

/// A shipped scene with its seed replaced by one drawn from `rng`.
fn reseeded(text: &str, rng: &mut Rng) -> String {
    let seed = rng.next_u64() % 1000;
    text.lines()
        .map(|l| if l.starts_with("seed = ") { format!("seed = {seed}") } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
}

fn wrap(name: &'static str, result: Result<Vec<Figure>, String>) -> Outcome {
    result.unwrap_or_else(|e| vec![Figure::broken(name, &e)]).into()
}

fn mm(a: [f64; 2], b: [f64; 2]) -> f64 {
    1e3 * (a[0] - b[0]).hypot(a[1] - b[1])
}

pub fn two_arms(setup: &Setup) -> Outcome {
    wrap("two-arms", measure_two_arms(setup))
}

fn measure_two_arms(setup: &Setup) -> Result<Vec<Figure>, String> {
    const NAME: &str = "two-arms";
    let mut rng = Rng::new(setup.seed, NAME);
    let mut jitter = |v: f64| v + rng.uniform(-0.03, 0.03);
    let from = [[jitter(0.55), jitter(0.35)], [jitter(0.55), jitter(-0.35)]];
    let to = [[jitter(0.70), jitter(0.12)], [jitter(0.70), jitter(-0.12)]];
    let blocks = ["leftBlock", "rightBlock"];
    let mut scene = TableScene::new("The two-arm program's scene", &mut rng);
    for (name, at) in blocks.iter().zip(from) {
        scene.object(name, Solid::Box([0.04, 0.04, 0.05]), at, 0.0, Look::Color([180, 180, 180]));
    }
    let path = scene.write(setup, "two_arms.toml")?;
    let mut sim = Sim::start("baxter", &path)?;
    let m = sim.machine("baxter_left")?;
    let mut params = String::new();
    for (side, k) in [("left", 0), ("right", 1)] {
        params.push_str(&format!(
            "{:.4} \"{side}FromX\" store {:.4} \"{side}FromY\" store {:.4} \"{side}ToX\" store {:.4} \"{side}ToY\" store ",
            from[k][0], from[k][1], to[k][0], to[k][1]
        ));
    }
    sim.run(m, "<eval>", &params, 1.0)?;
    sim.run(m, "examples/baxter_two_arms.back", TWO_ARMS, 300.0)?;

    let w = sim.world()?;
    let mut figures = vec![];
    for (k, name) in blocks.iter().enumerate() {
        let o = w.object(name).ok_or(format!("no {name}"))?;
        let err = mm([o.position[0], o.position[1]], to[k]);
        figures.push(Figure::at_most(NAME, &format!("{name} set down from its goal"), err, 10.0, " mm", 1));
    }
    // Each block is picked and released once, and both are in a hand at the same moment.
    let times = |picked: bool, name: &str| -> Vec<f64> {
        w.events
            .iter()
            .filter_map(|e| match e {
                SimEvent::Picked { time, object, .. } if picked && object == name => Some(*time),
                SimEvent::Released { time, object, .. } if !picked && object == name => Some(*time),
                _ => None,
            })
            .collect()
    };
    let (lp, lr, rp, rr) =
        (times(true, blocks[0]), times(false, blocks[0]), times(true, blocks[1]), times(false, blocks[1]));
    let once = [&lp, &lr, &rp, &rr].iter().all(|t| t.len() == 1);
    figures.push(Figure::check(
        NAME,
        "picks and releases per block",
        format!("{} {} / {} {}", lp.len(), lr.len(), rp.len(), rr.len()),
        "1 1 / 1 1",
        once,
    ));
    if once {
        let overlap = lr[0].min(rr[0]) - lp[0].max(rp[0]);
        figures.push(Figure::at_least(NAME, "both blocks held at once (commandOtherArm)", overlap, 0.5, " s", 1));
    }
    Ok(figures)
}

pub fn pr2(setup: &Setup) -> Outcome {
    wrap("pr2", measure_pr2(setup))
}

fn measure_pr2(setup: &Setup) -> Result<Vec<Figure>, String> {
    const NAME: &str = "pr2";
    let mut rng = Rng::new(setup.seed, NAME);
    let goal = [rng.uniform(0.3, 0.5), rng.uniform(-0.15, 0.15), rng.uniform(-0.2, 0.2)];
    let lift = rng.uniform(0.08, 0.2);
    let look = [0.7, rng.uniform(-0.2, 0.2), 0.72];
    let path = write_scene(setup, "pr2_room.toml", &reseeded(PR2_ROOM, &mut rng))?;
    let mut sim = Sim::start("pr2", &path)?;
    let base = sim.machine("pr2_base")?;
    let params = format!(
        "{:.4} \"baseX\" store {:.4} \"baseY\" store {:.4} \"baseYaw\" store {lift:.4} \"torsoLift\" store \
         \"{} {:.4} {}\" \"lookPoint\" store",
        goal[0], goal[1], goal[2], look[0], look[1], look[2]
    );
    sim.run(base, "<eval>", &params, 1.0)?;
    sim.run(base, "examples/pr2_torso_head_arms.back", PR2, 300.0)?;

    let (pose, head) = {
        let w = sim.world()?;
        let b = w.part_index("pr2_base").ok_or("no pr2_base")?;
        let p = w.world_pose(b).ok_or("the base has no pose")?;
        let v = p.translation.vector;
        let yaw = p.rotation.euler_angles().2;
        let head = w.parts.iter().find_map(|part| match &part.model {
            PartModel::Head(h) => Some((h.pan, h.tilt)),
            _ => None,
        });
        ([v.x, v.y, yaw], head.ok_or("no head")?)
    };
    let torso = sim.machine("pr2_torso")?;
    let lifted = sim.query_numbers(torso, "trueTorsoPosition")?[0];
    let axis = back_robots::pr2::head_pan_axis(lifted);
    let want_pan = (look[1] - axis[1]).atan2(look[0] - axis[0]);
    let want_tilt = (axis[2] - look[2]).atan2((look[0] - axis[0]).hypot(look[1] - axis[1]));
    let gaze = turn_error_deg(head.0, want_pan, TAU).max(turn_error_deg(head.1, want_tilt, TAU));
    let mut figures = vec![
        Figure::at_most(NAME, "base from its goal", mm([pose[0], pose[1]], [goal[0], goal[1]]), 5.0, " mm", 1),
        Figure::at_most(NAME, "base heading from its goal", turn_error_deg(pose[2], goal[2], TAU), 0.5, "°", 2),
        Figure::at_most(NAME, "torso lift from its goal", 1e3 * (lifted - lift).abs(), 5.0, " mm", 1),
        Figure::at_most(NAME, "head pan/tilt from the look-at point", gaze, 0.6, "°", 2),
    ];
    for arm in ["pr2_left_arm", "pr2_right_arm"] {
        let i = sim.machine(arm)?;
        let v = sim.query_numbers(i, "beeHome truePose")?;
        let want = [v[0], v[1], v[2] - 0.05];
        let err = 1e3 * (0..3).map(|k| (v[7 + k] - want[k]).powi(2)).sum::<f64>().sqrt();
        figures.push(Figure::at_most(NAME, &format!("{arm} from home − 5 cm"), err, 1.0, " mm", 2));
    }
    Ok(figures)
}

pub fn aibo(setup: &Setup) -> Outcome {
    wrap("aibo", measure_aibo(setup))
}

fn measure_aibo(setup: &Setup) -> Result<Vec<Figure>, String> {
    const NAME: &str = "aibo";
    let mut rng = Rng::new(setup.seed, NAME);
    let (first, turn, second) = (rng.uniform(0.5, 1.0), rng.uniform(PI / 2.0, PI), rng.uniform(0.3, 0.8));
    let pan = rng.uniform(-60.0, 60.0);
    let path = write_scene(setup, "room.toml", &reseeded(ROOM, &mut rng))?;
    let mut sim = Sim::start("aibo", &path)?;
    let m = sim.machine("aibo")?;
    let params = format!(
        "{first:.4} \"firstWalk\" store {turn:.4} \"turnBy\" store {second:.4} \"secondWalk\" store \
         {pan:.2} \"headPanDegrees\" store"
    );
    sim.run(m, "<eval>", &params, 1.0)?;
    sim.run(m, "examples/aibo_walk.back", AIBO, 300.0)?;
    let wall_range = sim.var(m, "aiboWallRange")?.as_f64().ok_or("`aiboWallRange` is not a number")?;
    let (x, y, yaw, head) = {
        let w = sim.world()?;
        let a = w
            .parts
            .iter()
            .find_map(|p| match &p.model {
                PartModel::Aibo(a) => Some(a),
                _ => None,
            })
            .ok_or("no Aibo in the world")?;
        let pan_joint = AIBO_JOINTS.iter().position(|j| *j == "HeadPan").ok_or("no HeadPan joint")?;
        (a.x, a.y, a.yaw, a.joints[pan_joint])
    };
    let want = [first + second * turn.cos(), second * turn.sin()];
    // room.toml's wall at x = 1.5; the far-snout IR starts 0.15 ahead of the body's origin.
    let wall = 1.5 - (first + 0.15);
    Ok(vec![
        Figure::at_most(NAME, "end of the walk from the dead-reckoned point", mm([x, y], want), 10.0, " mm", 1),
        Figure::at_most(NAME, "heading from the turn", turn_error_deg(yaw, turn, TAU), 1.0, "°", 2),
        Figure::at_most(
            NAME,
            "far-snout IR at the wall from the true distance",
            1e3 * (wall_range - wall).abs(),
            5.0,
            " mm",
            1,
        ),
        Figure::at_most(NAME, "head pan from its goal", (head - pan).abs(), 1.0, "°", 2),
    ])
}

pub fn drone(setup: &Setup) -> Outcome {
    wrap("drone", measure_drone(setup))
}

fn measure_drone(setup: &Setup) -> Result<Vec<Figure>, String> {
    const NAME: &str = "drone";
    let mut rng = Rng::new(setup.seed, NAME);
    let side = rng.uniform(0.3, 0.8);
    let path = write_scene(setup, "floor.toml", &reseeded(FLOOR, &mut rng))?;
    let mut sim = Sim::start("pidrone", &path)?;
    sim.trace()?;
    let m = sim.machine("pidrone")?;
    sim.run(m, "<eval>", &format!("{side:.4} \"squareSide\" store"), 1.0)?;
    sim.run(m, "examples/drone_square.back", DRONE, 300.0)?;
    let altitudes = numbers(&sim.var(m, "flightAltitudes")?).ok_or("`flightAltitudes` is not a list of numbers")?;
    let state = sim.query(m, "flightState")?.first().map(|v| v.repr()).unwrap_or_default();
    let w = sim.world()?;
    let trace = w.traces.first().ok_or("no flight trace")?;
    let height = trace.iter().map(|t| t.pose.translation.vector.z).fold(0.0, f64::max);
    let corners = [[side, 0.0], [side, side], [0.0, side], [0.0, 0.0]];
    // The closest pass by each corner at cruising height, in order.
    let mut from = 0;
    let mut worst: f64 = 0.0;
    for c in corners {
        let near = trace[from..]
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let p = t.pose.translation.vector;
                (k, mm([p.x, p.y], c).hypot(1e3 * (p.z - height)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .ok_or("the trace ends early")?;
        worst = worst.max(near.1);
        from += near.0 + 1;
    }
    let last = trace.last().ok_or("no trace")?.pose.translation.vector;
    let range_error = altitudes.iter().map(|a| 1e3 * (a - height).abs()).fold(0.0, f64::max);
    Ok(vec![
        Figure::at_most(NAME, &format!("worst corner miss, square of {:.0} cm", side * 100.0), worst, 15.0, " mm", 1),
        Figure::at_most(NAME, "range reading from the altitude at the corners", range_error, 10.0, " mm", 1),
        Figure::check(
            NAME,
            "ends on the floor, disarmed",
            format!("z {:.3} m, {state}", last.z),
            "z 0, \"DISARMED\"",
            last.z.abs() < 1e-6 && state == "\"DISARMED\"",
        ),
    ])
}
