//! The localization-and-picking program (`examples/localize_and_pick.back`, Table 5.1): the
//! Table 5.1 objects, each drawn by the vision renderer (`look`) on a simulated box or cylinder
//! of its footprint, are localized by synthetic photography and servoing at seeded poses, alone
//! and with two others around them, and picked; every estimate and pick is checked against the
//! simulator's truth, and a report in Table 5.1's columns is printed.

use super::harness::{turn_error_deg, Look, Rng, Sim, Solid, TableScene};
use super::{Figure, Outcome, Setup};
use back_lang::Value;
use back_robots::sim::{SimEvent, SimObject};
use std::f64::consts::PI;

const NAME: &str = "table-5.1";
const PROGRAM: &str = include_str!("../../examples/localize_and_pick.back");
/// Trial poses lie within this of the workspace's middle.
const SPREAD: f64 = 0.04;

/// An object the picking programs use, as the simulator holds it: the footprint the fingers
/// close on (for the `arch`, its long bar), and its height, which is its look's (filled in from
/// the renderer).
pub struct Body {
    pub name: &'static str,
    pub cylinder: bool,
    /// Box x, y, height; a cylinder's diameter in x (and y), height.
    pub size: [f64; 3],
}

/// Name, cylinder, footprint (box x, y; a cylinder's diameter twice): Table 5.1's ten first, in
/// its order, then the objects of the point-versus-line-scan and sink programs.
const FOOTPRINTS: &[(&str, bool, [f64; 2])] = &[
    ("banana", false, [0.12, 0.03]),
    ("clampL", false, [0.09, 0.035]),
    ("clampS", false, [0.06, 0.025]),
    ("arch", false, [0.06, 0.015]),
    ("duploY", false, [0.032, 0.032]),
    ("duploTall", false, [0.032, 0.032]),
    ("mustard", false, [0.095, 0.055]),
    ("padlock", true, [0.05, 0.05]),
    ("duckie", true, [0.038, 0.038]),
    ("strawberry", true, [0.044, 0.044]),
    ("dome", true, [0.06, 0.06]),
    ("spoon", false, [0.10, 0.03]),
    ("steelBowl", true, [0.06, 0.06]),
    ("glassPuck", true, [0.06, 0.06]),
    ("glassBlock", false, [0.04, 0.04]),
    ("fork", false, [0.18, 0.025]),
];

/// How many of `FOOTPRINTS` are Table 5.1's.
const TABLE_5_1_OBJECTS: usize = 10;

impl Body {
    /// The object of that name, as tall as the renderer draws it.
    pub fn named(name: &str) -> Result<Body, String> {
        let &(name, cylinder, [x, y]) =
            FOOTPRINTS.iter().find(|f| f.0 == name).ok_or(format!("no picking body for `{name}`"))?;
        let h = back_vision::scene::object_kind(name).ok_or(format!("no renderer object {name}"))?.height;
        Ok(Body { name, cylinder, size: [x, y, h] })
    }

    /// The Table 5.1 objects.
    fn table_5_1() -> Result<Vec<Body>, String> {
        FOOTPRINTS[..TABLE_5_1_OBJECTS].iter().map(|f| Body::named(f.0)).collect()
    }

    /// The turn that maps the footprint onto itself: π for a box, π/2 for a square.
    pub fn symmetry(&self) -> f64 {
        if (self.size[0] - self.size[1]).abs() < 1e-9 {
            PI / 2.0
        } else {
            PI
        }
    }

    /// Half the diagonal of the footprint: the radius that holds it.
    fn bound(&self) -> f64 {
        if self.cylinder {
            self.size[0] / 2.0
        } else {
            self.size[0].hypot(self.size[1]) / 2.0
        }
    }

    /// The object as the simulator holds it, resting on the table at `pose`.
    fn resting_at(&self, pose: &Pose) -> SimObject {
        SimObject {
            name: self.name.into(),
            cylinder: self.cylinder,
            size: self.size,
            position: [pose.1, pose.2, 0.0],
            yaw: pose.3,
            color: [0; 3],
            look: None,
            graspable: true,
            carried_by: None,
        }
    }

    /// Whether the open fingers come down clear of the object at `truth` when the program
    /// grasps at (x, y) with the hand turned by θ: the fingers close along the found pose's y
    /// axis, each finger a pad `FINGER` wide (across the closing axis) and thick (along it) whose
    /// inner face is half the gripper's opening from the grasp point. The simulator's grasp rule
    /// (robots.md §7.4) does not look at the fingers on the way down, so it forgives errors up to
    /// the object's radius; a finger that lands on a glass puck does not pick it.
    pub fn fingers_clear(&self, truth: &Pose, x: f64, y: f64, theta: f64) -> bool {
        let object = self.resting_at(truth);
        let (along, across) = ([-theta.sin(), theta.cos()], [theta.cos(), theta.sin()]);
        let steps = 8;
        [-1.0, 1.0].iter().all(|side| {
            (0..=steps).all(|i| {
                (0..=steps).all(|j| {
                    let a = side * (GRIPPER_OPENING / 2.0 + FINGER[1] * f64::from(i) / f64::from(steps));
                    let c = FINGER[0] * (f64::from(j) / f64::from(steps) - 0.5);
                    !object.footprint_contains(x + a * along[0] + c * across[0], y + a * along[1] + c * across[1], 0.0)
                })
            })
        })
    }
}

/// Baxter's gripper fully open (robots/configs: `max_opening_m`), and a finger pad's width
/// across the closing axis and thickness along it.
const GRIPPER_OPENING: f64 = 0.07;
const FINGER: [f64; 2] = [0.02, 0.01];

/// A placement: object, x, y, yaw.
#[derive(Clone)]
pub struct Pose(pub &'static str, pub f64, pub f64, pub f64);

pub struct Trial {
    pub target: Pose,
    pub clutter: Vec<Pose>,
}

pub fn run(setup: &Setup) -> Outcome {
    measure(setup).unwrap_or_else(|e| vec![Figure::broken(NAME, &e)].into())
}

/// The objects at their parking places, away from the workspace, each drawn as itself.
pub fn scene(rng: &mut Rng, bodies: &[&Body]) -> TableScene {
    let mut scene = TableScene::new("The localization-and-picking program's scene: the objects parked", rng);
    for (k, b) in bodies.iter().enumerate() {
        let solid = if b.cylinder { Solid::Cylinder(b.size[0], b.size[2]) } else { Solid::Box(b.size) };
        scene.object(b.name, solid, [0.1 + 0.14 * k as f64, 0.8], 0.0, Look::Named(b.name));
    }
    scene
}

/// The trials of every object: `plain` alone and `cluttered` with two others around it.
pub fn trials(rng: &mut Rng, bodies: &[&Body], plain: usize, cluttered: usize) -> Vec<Trial> {
    let mut out = vec![];
    for (k, b) in bodies.iter().enumerate() {
        for t in 0..plain + cluttered {
            let at = |rng: &mut Rng| rng.uniform(-SPREAD, SPREAD);
            let target = Pose(b.name, WORKSPACE[0] + at(rng), WORKSPACE[1] + at(rng), rng.uniform(-PI, PI));
            let mut clutter = vec![];
            if t >= plain && bodies.len() > 1 {
                let first = rng.uniform(-PI, PI);
                for (n, turn) in [0.0, PI + rng.uniform(-PI / 4.0, PI / 4.0)].into_iter().enumerate() {
                    let o = bodies[(k + 1 + n) % bodies.len()];
                    if o.name == b.name {
                        continue;
                    }
                    let d = b.bound() + o.bound() + 0.01;
                    let dir = first + turn;
                    clutter.push(Pose(
                        o.name,
                        target.1 + d * dir.cos(),
                        target.2 + d * dir.sin(),
                        rng.uniform(-PI, PI),
                    ));
                }
            }
            out.push(Trial { target, clutter });
        }
    }
    out
}

fn pose_text(p: &Pose) -> String {
    format!("\"{}\" {:.5} {:.5} {:.5}", p.0, p.1, p.2, p.3)
}

/// One row of the program's `trialResults`: ( name x y θ objectsInView classifiedAs picked ).
pub struct Result5 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub classified: String,
    /// Whether the program says its grasp held something.
    pub picked: bool,
    /// What the simulator saw that grasp lift (filled in by `run_trials`).
    pub lifted: Option<String>,
}

impl Result5 {
    /// The distance (mm) from the found position to the truth.
    pub fn error_mm(&self, truth: &Pose) -> f64 {
        1e3 * (self.x - truth.1).hypot(self.y - truth.2)
    }

    /// Whether the grasp lifted the target itself (among others it may close on a neighbour).
    pub fn picked_target(&self, truth: &Pose) -> bool {
        self.picked && self.lifted.as_deref() == Some(truth.0)
    }

    /// Whether the classification named the object (any of its configurations).
    pub fn named(&self, name: &str) -> bool {
        self.classified.split('#').next() == Some(name)
    }
}

fn parse_results(v: &Value) -> Option<Vec<Result5>> {
    v.as_list()?
        .elems
        .iter()
        .map(|r| {
            let e = &r.as_list()?.elems;
            Some(Result5 {
                x: e.get(1)?.as_f64()?,
                y: e.get(2)?.as_f64()?,
                theta: e.get(3)?.as_f64()?,
                classified: e.get(5)?.as_str()?.to_string(),
                picked: e.get(6)?.as_f64()? != 0.0,
                lifted: None,
            })
        })
        .collect()
}

/// The mean and the half-width of its 95 % interval (1.96 standard errors).
pub fn mean_ci(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n.max(1.0);
    let var = if v.len() > 1 { v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, 1.96 * (var / n.max(1.0)).sqrt())
}

/// How a run of the program scans: the spiral's turns and step, a point scan of so many frames,
/// or a 28 cm line scan at this fraction of the arm's top speed (0.12: about 130 frames, what
/// the arm's acceleration leaves of 140).
pub enum Scan {
    Spiral(u32, f64),
    Point(u32),
    Line(f64),
}

/// The side of a trial's photograph the program uses unless told (`mapExtent`).
pub const MAP_EXTENT: f64 = 0.16;

/// How the program photographs: the scan, the photograph's side, and the height above which an
/// object is photographed with every cell at its most likely depth (`tallAbove`).
pub struct Photography {
    pub scan: Scan,
    pub map_extent: f64,
    pub tall_above: f64,
}

/// Table 5.1's: objects over 6 cm (`duploTall`, `mustard`) are photographed all in focus.
const TALL_ABOVE: f64 = 0.06;
/// `tallAbove` for programs whose objects are all low: every photograph focused on the table
/// (the depth sweep reads a glass puck's highlights, mirrored from the light 1.2 m up, as tall).
pub const NEVER_TALL: f64 = 1.0;

/// Runs `examples/localize_and_pick.back` for `program` on `scene` (written as `file`) with these
/// objects and trials and the scan: each trial's result and the picks the simulator saw.
#[allow(clippy::too_many_arguments)]
pub fn run_trials(
    setup: &Setup,
    program: &str,
    file: &str,
    scene: &TableScene,
    bodies: &[&Body],
    trials: &[Trial],
    photography: &Photography,
) -> Result<(Vec<Result5>, usize), String> {
    let path = scene.write(setup, file)?;
    let mut sim = Sim::start("baxter_left", &path)?;
    let m = sim.machine("baxter_left")?;
    let objects: String = bodies.iter().map(|b| format!("\"{}\" ", b.name)).collect();
    let list: String = trials
        .iter()
        .map(|t| {
            let clutter: String = t.clutter.iter().map(|c| format!("( {} ) ", pose_text(c))).collect();
            format!("( {} ( {clutter}) ) ", pose_text(&t.target))
        })
        .collect();
    let Photography { scan, map_extent, tall_above } = photography;
    let scan = match scan {
        Scan::Spiral(turns, step) => format!("{turns} \"scanTurns\" store {step} \"scanStep\" store"),
        Scan::Point(frames) => format!("\"point\" \"scanKind\" store {frames} \"pointFrames\" store"),
        Scan::Line(speed) => format!("\"line\" \"scanKind\" store {speed} \"lineSpeed\" store"),
    };
    let params = format!(
        "( {objects}) \"objectNames\" store ( {list}) \"trials\" store {} \"workspaceX\" store {} \"workspaceY\" store {scan} {map_extent} \"mapExtent\" store {tall_above} \"tallAbove\" store",
        WORKSPACE[0], WORKSPACE[1]
    );
    // Kept beside the scene, so that the same trials can be run by hand:
    // `back --robot baxter_left --scene scenes/FILE --fast params-PROGRAM.back examples/localize_and_pick.back`.
    let params_path = setup.out.join(format!("params-{}.back", file_stem(program)));
    std::fs::write(&params_path, &params).map_err(|e| format!("cannot write {}: {e}", params_path.display()))?;
    sim.run(m, "<eval>", &params, 5.0)?;
    let total = trials.len() as u64;
    let mut told = 0;
    let mut watch = |sim: &Sim| {
        if let Some(done) = sim.var(m, "trialsDone").ok().and_then(|v| v.as_f64()).map(|d| d as u64) {
            if done != told {
                told = done;
                setup.tell_progress(program, done, total);
            }
        }
    };
    // A trial takes seconds to a minute of wall time, on a machine shared with other work.
    let limit = 600.0 + 120.0 * total as f64;
    sim.run_watched(m, "examples/localize_and_pick.back", PROGRAM, limit, &mut watch)?;
    let mut results = parse_results(&sim.var(m, "trialResults")?).ok_or("`trialResults` is not a list of results")?;
    if results.len() != trials.len() {
        return Err(format!("{} results for {} trials", results.len(), trials.len()));
    }
    let lifts: Vec<String> = sim
        .world()?
        .events
        .iter()
        .filter_map(|e| match e {
            SimEvent::Picked { object, .. } => Some(object.clone()),
            _ => None,
        })
        .collect();
    let picked_events = lifts.len();
    // A trial grasps once, so the simulator's picks, in order, are those of the trials whose
    // program says it picked (when the two counts differ, the callers' check fails anyway).
    for (r, lift) in results.iter_mut().filter(|r| r.picked).zip(lifts) {
        r.lifted = Some(lift);
    }
    write_trial_record(setup, program, bodies, trials, &results)?;
    Ok((results, picked_events))
}

/// `trials-PROGRAM.csv` in the output folder: every trial's truth, what the program found and
/// did, and its errors, so that a long run's outliers can be looked at without running it again.
fn write_trial_record(
    setup: &Setup,
    program: &str,
    bodies: &[&Body],
    trials: &[Trial],
    results: &[Result5],
) -> Result<(), String> {
    let mut csv = String::from(
        "object,others,true_x,true_y,true_theta,found_x,found_y,found_theta,error_mm,yaw_error_deg,classified,picked,lifted\n",
    );
    for (t, r) in trials.iter().zip(results) {
        // A cylinder's yaw means nothing; an outline's counts modulo its symmetry.
        let yaw = bodies
            .iter()
            .find(|b| b.name == t.target.0 && !b.cylinder)
            .map_or(String::new(), |b| format!("{:.1}", turn_error_deg(r.theta, t.target.3, b.symmetry())));
        csv.push_str(&format!(
            "{},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.2},{yaw},{},{},{}\n",
            t.target.0,
            t.clutter.len(),
            t.target.1,
            t.target.2,
            t.target.3,
            r.x,
            r.y,
            r.theta,
            r.error_mm(&t.target),
            r.classified,
            u8::from(r.picked),
            r.lifted.as_deref().unwrap_or("")
        ));
    }
    let path = setup.out.join(format!("trials-{}.csv", file_stem(program)));
    std::fs::write(&path, csv).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// A program's name as part of a file name.
fn file_stem(program: &str) -> String {
    program.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' { c } else { '-' }).collect()
}

/// Where the trials happen.
pub const WORKSPACE: [f64; 2] = [0.6, 0.3];

fn measure(setup: &Setup) -> Result<Outcome, String> {
    let mut rng = Rng::new(setup.seed, NAME);
    // The quick run: three objects, one trial alone and one among the other two, and shorter
    // scans (two turns of 2 cm steps instead of three of 1.5 cm).
    let (names, plain, cluttered, error_target, scan): (&[&str], usize, usize, f64, Scan) = if setup.quick {
        (&["clampS", "strawberry", "duploY"], 1, 1, 3.0, Scan::Spiral(2, 0.02))
    } else {
        (&[], 25, 5, 2.0, Scan::Spiral(3, 0.015))
    };
    let all = Body::table_5_1()?;
    let bodies: Vec<&Body> = all.iter().filter(|b| names.is_empty() || names.contains(&b.name)).collect();
    let scene = scene(&mut rng, &bodies);
    let trials = trials(&mut rng, &bodies, plain, cluttered);
    let photography = Photography { scan, map_extent: MAP_EXTENT, tall_above: TALL_ABOVE };
    let (results, picked_events) = run_trials(setup, NAME, "table_5_1.toml", &scene, &bodies, &trials, &photography)?;

    let mut report = String::from(
        "Table 5.1 (simulated): localization by synthetic photography and servoing, and picking\n\
         object     | height  | error mean ± 95 % (mm) | yaw error (°) | detection | pick   | clutter pick\n\
         ---------- | ------- | ---------------------- | ------------- | --------- | ------ | ------------\n",
    );
    let mut figures = vec![];
    // Localization is measured on the trials alone (the table's 25 per object, as in the
    // dissertation); the clutter trials are there for the clutter pick, and their localization
    // is reported beside it.
    let (mut all_errors, mut clutter_errors, mut picks, mut clutter_picks, mut detections) = (vec![], vec![], 0, 0, 0);
    let (mut worst_yaw, mut worst_clutter_yaw): (f64, f64) = (0.0, 0.0);
    for b in &bodies {
        let mine: Vec<(&Trial, &Result5)> = trials.iter().zip(&results).filter(|(t, _)| t.target.0 == b.name).collect();
        let (alone, among): (Vec<_>, Vec<_>) = mine.iter().partition(|(t, _)| t.clutter.is_empty());
        let errors_of =
            |set: &[&(&Trial, &Result5)]| set.iter().map(|(t, r)| r.error_mm(&t.target)).collect::<Vec<f64>>();
        // Modulo the outline's symmetry: a half turn (a quarter for a square), which the
        // fingers do not mind either.
        let yaw_of = |set: &[&(&Trial, &Result5)]| {
            set.iter().map(|(t, r)| turn_error_deg(r.theta, t.target.3, b.symmetry())).collect::<Vec<f64>>()
        };
        let (errors, yaw) = (errors_of(&alone), yaw_of(&alone));
        clutter_errors.extend(errors_of(&among));
        if !b.cylinder {
            worst_clutter_yaw = yaw_of(&among).into_iter().fold(worst_clutter_yaw, f64::max);
        }
        let (mean, ci) = mean_ci(&errors);
        // Detection is classification of the object alone (the best model of all names it).
        let detected = alone.iter().filter(|(_, r)| r.named(b.name)).count();
        let picked = alone.iter().filter(|(t, r)| r.picked_target(&t.target)).count();
        let picked_clutter = among.iter().filter(|(t, r)| r.picked_target(&t.target)).count();
        let yaw_shown = if b.cylinder {
            "— (cylinder)".to_string()
        } else {
            worst_yaw = yaw.iter().copied().fold(worst_yaw, f64::max);
            format!("{:.1}", mean_ci(&yaw).0)
        };
        report.push_str(&format!(
            "{:<10} | {:>4.1} cm | {:>6.2} ± {:<13.2} | {:<13} | {:>3}/{:<5} | {:>3}/{:<4} | {:>3}/{}\n",
            b.name,
            100.0 * b.size[2],
            mean,
            ci,
            yaw_shown,
            detected,
            plain,
            picked,
            plain,
            picked_clutter,
            cluttered
        ));
        all_errors.extend(errors);
        picks += picked;
        clutter_picks += picked_clutter;
        detections += detected;
    }
    let n = bodies.len();
    let (mean, _) = mean_ci(&all_errors);
    let mut sorted = all_errors.clone();
    sorted.sort_by(f64::total_cmp);
    let p95 = sorted.get(((sorted.len() as f64 * 0.95).ceil() as usize).saturating_sub(1)).copied().unwrap_or(f64::NAN);
    figures.push(
        Figure::at_most(
            NAME,
            &format!("mean localization error, {} trials alone", all_errors.len()),
            mean,
            error_target,
            " mm",
            2,
        )
        .dissertation("about 2 mm"),
    );
    figures.push(Figure::reported(NAME, "95th percentile localization error", format!("{p95:.2} mm")));
    figures.push(Figure::at_most(
        NAME,
        "worst yaw error, modulo the outline's symmetry (not cylinders)",
        worst_yaw,
        10.0,
        "°",
        1,
    ));
    if !clutter_errors.is_empty() {
        let (clutter_mean, _) = mean_ci(&clutter_errors);
        let near = clutter_errors.iter().filter(|e| **e <= 5.0).count();
        figures.push(Figure::reported(
            NAME,
            &format!("in clutter: mean localization error, {} trials", clutter_errors.len()),
            format!("{clutter_mean:.2} mm"),
        ));
        figures.push(Figure::reported(
            NAME,
            "in clutter: found within 5 mm (vision.md T5c: 45 of 50)",
            format!("{near} of {}", clutter_errors.len()),
        ));
        figures.push(Figure::reported(
            NAME,
            "in clutter: worst yaw error (not cylinders)",
            format!("{worst_clutter_yaw:.1}°"),
        ));
    }
    let pct = |k: usize, of: usize| 100.0 * k as f64 / of.max(1) as f64;
    figures.push(Figure::at_least(
        NAME,
        "detection (classified right, alone)",
        pct(detections, n * plain),
        90.0,
        " %",
        1,
    ));
    figures.push(Figure::at_least(NAME, "pick accuracy", pct(picks, n * plain), 90.0, " %", 1));
    figures.push(Figure::at_least(NAME, "clutter pick accuracy", pct(clutter_picks, n * cluttered), 80.0, " %", 1));
    let reported_picks = results.iter().filter(|r| r.picked).count();
    figures.push(Figure::check(
        NAME,
        "picks the program saw = picks the simulator saw",
        format!("{reported_picks} = {picked_events}"),
        "equal",
        reported_picks == picked_events,
    ));
    Ok(Outcome { figures, report: Some(report) })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_fingers_clear_a_centred_puck_and_land_on_one_found_a_centimetre_off_along_the_closing_axis() {
        let puck = Body::named("glassPuck").unwrap();
        let truth = Pose("glassPuck", 0.6, 0.3, 0.0);
        assert!(puck.fingers_clear(&truth, 0.6, 0.3, 0.0));
        // θ = 0: the fingers close along y.
        assert!(!puck.fingers_clear(&truth, 0.6, 0.31, 0.0));
        assert!(puck.fingers_clear(&truth, 0.61, 0.3, 0.0), "a centimetre across the closing axis is forgiven");
        // Turned a quarter, the fingers close along x.
        assert!(!puck.fingers_clear(&truth, 0.61, 0.3, PI / 2.0));
        // A spoon 3 cm across leaves 2 cm either side.
        let spoon = Body::named("spoon").unwrap();
        let at = Pose("spoon", 0.6, 0.3, 0.4);
        assert!(spoon.fingers_clear(&at, 0.6 - 0.015 * 0.4f64.sin(), 0.3 + 0.015 * 0.4f64.cos(), 0.4));
        assert!(!spoon.fingers_clear(&at, 0.6 - 0.025 * 0.4f64.sin(), 0.3 + 0.025 * 0.4f64.cos(), 0.4));
        // Found turned a quarter, the fingers come down on its 10 cm length.
        assert!(!spoon.fingers_clear(&at, 0.6, 0.3, 0.4 + PI / 2.0));
    }
}
