//! Point scans against line scans on reflective and transparent objects (Diss. Fig. 5.6): the
//! localization-and-picking program (`examples/localize_and_pick.back`) runs twice on the same
//! seeded trials under a light over the workspace, once with a point scan (about 40 frames with
//! the camera still) and once with a line scan (about 140 frames over 28 cm), its models captured
//! with that scan; the report gives each object's localization error, classification and picks.

use super::localize_pick::{
    mean_ci, run_trials, scene, trials, Body, Photography, Result5, Scan, Trial, MAP_EXTENT, NEVER_TALL, WORKSPACE,
};
use super::{harness::Rng, Figure, Outcome, Setup};

const NAME: &str = "point-vs-line";

/// The reflective objects (the glossy dome and spoon of vision.md §17.3, the polished bowl) and
/// the transparent ones (a glass puck and a glass block).
const REFLECTIVE: &[&str] = &["dome", "spoon", "steelBowl"];
const TRANSPARENT: &[&str] = &["glassPuck", "glassBlock"];

pub fn run(setup: &Setup) -> Outcome {
    measure(setup).unwrap_or_else(|e| vec![Figure::broken(NAME, &e)].into())
}

/// What one scan did to one object's trials.
struct Tally {
    errors: Vec<f64>,
    named: usize,
    picked: usize,
    clean: usize,
}

fn tally(body: &Body, trials: &[Trial], results: &[Result5]) -> Tally {
    let mine: Vec<(&Trial, &Result5)> = trials.iter().zip(results).filter(|(t, _)| t.target.0 == body.name).collect();
    let clean = |t: &Trial, r: &Result5| r.picked_target(&t.target) && body.fingers_clear(&t.target, r.x, r.y, r.theta);
    Tally {
        errors: mine.iter().map(|(t, r)| r.error_mm(&t.target)).collect(),
        named: mine.iter().filter(|(_, r)| r.named(body.name)).count(),
        picked: mine.iter().filter(|(_, r)| r.picked).count(),
        clean: mine.iter().filter(|(t, r)| clean(t, r)).count(),
    }
}

fn measure(setup: &Setup) -> Result<Outcome, String> {
    let mut rng = Rng::new(setup.seed, NAME);
    // The quick run: the glass puck, two trials, and scans of half the frames.
    let (names, per_object, point_scan, line_scan): (Vec<&str>, usize, Scan, Scan) = if setup.quick {
        (vec!["glassPuck"], 2, Scan::Point(20), Scan::Line(0.24))
    } else {
        (REFLECTIVE.iter().chain(TRANSPARENT).copied().collect(), 10, Scan::Point(40), Scan::Line(0.12))
    };
    let all: Vec<Body> = names.iter().map(|n| Body::named(n)).collect::<Result<_, _>>()?;
    let bodies: Vec<&Body> = all.iter().collect();
    let mut scene = scene(&mut rng, &bodies);
    scene.light(WORKSPACE);
    let trials = trials(&mut rng, &bodies, per_object, 0);
    // The objects are all under 4 cm: every photograph is focused on the table.
    let focused_on_table = |scan| Photography { scan, map_extent: MAP_EXTENT, tall_above: NEVER_TALL };
    let (point_scan, line_scan) = (focused_on_table(point_scan), focused_on_table(line_scan));
    let (point, point_events) =
        run_trials(setup, "point-vs-line, point scan", "point_vs_line.toml", &scene, &bodies, &trials, &point_scan)?;
    let (line, line_events) =
        run_trials(setup, "point-vs-line, line scan", "point_vs_line.toml", &scene, &bodies, &trials, &line_scan)?;

    let frames = |scan: &Scan| match scan {
        Scan::Point(n) => format!("{n} frames"),
        // This fraction of the arm's top speed, 0.5 m/s; the camera gives 30 frames a second.
        Scan::Line(speed) => format!("{:.0} cm/s, 30 frames a second,", 50.0 * speed),
        Scan::Spiral(..) => String::new(),
    };
    let mut report = format!(
        "Fig. 5.6 (simulated): point scan ({}, camera still) vs line scan ({} over 28 cm), light overhead\n\
         object     | kind        | error point (mm) | error line (mm) | named point | named line | picks point | picks line\n\
         ---------- | ----------- | ---------------- | --------------- | ----------- | ---------- | ----------- | ----------\n",
        frames(&point_scan.scan),
        frames(&line_scan.scan)
    );
    let (mut clean_point, mut clean_line, mut picked_point, mut picked_line) = (0, 0, 0, 0);
    let mut clear = (vec![], vec![]);
    for b in &bodies {
        let (p, l) = (tally(b, &trials, &point), tally(b, &trials, &line));
        let kind = if TRANSPARENT.contains(&b.name) { "transparent" } else { "reflective" };
        let ci = |v: &[f64]| {
            let (m, h) = mean_ci(v);
            format!("{m:.1} ± {h:.1}")
        };
        report.push_str(&format!(
            "{:<10} | {kind:<11} | {:<16} | {:<15} | {:>5}/{:<5} | {:>4}/{:<5} | {:>5}/{:<5} | {:>4}/{}\n",
            b.name,
            ci(&p.errors),
            ci(&l.errors),
            p.named,
            per_object,
            l.named,
            per_object,
            p.clean,
            per_object,
            l.clean,
            per_object
        ));
        clean_point += p.clean;
        clean_line += l.clean;
        picked_point += p.picked;
        picked_line += l.picked;
        if TRANSPARENT.contains(&b.name) {
            clear.0.extend(p.errors);
            clear.1.extend(l.errors);
        }
    }
    report.push_str(
        "(a pick counts when the simulator's gripper holds the object and neither open finger came down on it)\n",
    );
    let n = trials.len();
    let pct = |k: usize| 100.0 * k as f64 / n.max(1) as f64;
    let (clear_point, clear_line) = (mean_ci(&clear.0).0, mean_ci(&clear.1).0);
    let figures = vec![
        Figure::at_least(NAME, "line scan picks, reflective and transparent objects", pct(clean_line), 90.0, " %", 1)
            .dissertation("line beats point"),
        Figure::check(
            NAME,
            "line scan picks at least as many as point scan",
            format!("{clean_line} vs {clean_point} of {n}"),
            "≥",
            clean_line >= clean_point,
        ),
        Figure::check(
            NAME,
            "mean localization error on the transparent objects, line < point",
            format!("{clear_line:.1} mm < {clear_point:.1} mm"),
            "line lower",
            clear_line < clear_point,
        ),
        Figure::check(
            NAME,
            "picks the program saw = picks the simulator saw",
            format!("{picked_point} = {point_events}, {picked_line} = {line_events}"),
            "equal",
            picked_point == point_events && picked_line == line_events,
        ),
    ];
    Ok(Outcome { figures, report: Some(report) })
}
