//! A fork under moving reflections: the sink's floor seen through running water whose glints
//! and ripples change every frame (the vision renderer's water), a light overhead, and a shiny
//! fork at seeded poses on the floor; the localization-and-picking program
//! (`examples/localize_and_pick.back`) finds it by synthetic photography and servoing and picks
//! it, trial after trial.

use super::harness::{turn_error_deg, Rng};
use super::localize_pick::{mean_ci, run_trials, scene, trials, Body, Photography, Scan, NEVER_TALL, WORKSPACE};
use super::{Figure, Outcome, Setup};

const NAME: &str = "fork";

/// The sink: 30 cm square around the workspace, the water 4 cm deep.
const SINK_HALF: f64 = 0.15;
const WATER_DEPTH: f64 = 0.04;
const RIPPLE: f64 = 0.15;
/// The mean localization error the run must stay under (mm).
const ERROR_TARGET: f64 = 5.0;
/// The photographs are wider than Table 5.1's: the fork is 18 cm long.
const FORK_MAP: f64 = 0.26;

pub fn run(setup: &Setup) -> Outcome {
    measure(setup).unwrap_or_else(|e| vec![Figure::broken(NAME, &e)].into())
}

fn measure(setup: &Setup) -> Result<Outcome, String> {
    let mut rng = Rng::new(setup.seed, NAME);
    // The water's refraction and glints cost accuracy: the target is looser than Table 5.1's.
    let (count, scan) = if setup.quick { (1, Scan::Spiral(2, 0.02)) } else { (50, Scan::Spiral(3, 0.015)) };
    let fork = Body::named("fork")?;
    let bodies = [&fork];
    let mut scene = scene(&mut rng, &bodies);
    let [x, y] = WORKSPACE;
    scene.light(WORKSPACE).water([[x - SINK_HALF, x + SINK_HALF], [y - SINK_HALF, y + SINK_HALF]], WATER_DEPTH, RIPPLE);
    let trials = trials(&mut rng, &bodies, count, 0);
    let photography = Photography { scan, map_extent: FORK_MAP, tall_above: NEVER_TALL };
    let (results, events) = run_trials(setup, NAME, "sink.toml", &scene, &bodies, &trials, &photography)?;

    let errors: Vec<f64> = trials.iter().zip(&results).map(|(t, r)| r.error_mm(&t.target)).collect();
    // The fork's outline is nearly symmetric under a half turn, its head (the tines) is not: the
    // yaw of its line, and which end the head was found at, are counted apart.
    let yaw: Vec<f64> =
        trials.iter().zip(&results).map(|(t, r)| turn_error_deg(r.theta, t.target.3, std::f64::consts::PI)).collect();
    let head_right = trials
        .iter()
        .zip(&results)
        .filter(|(t, r)| turn_error_deg(r.theta, t.target.3, std::f64::consts::TAU) <= 90.0)
        .count();
    let picked = results.iter().filter(|r| r.picked).count();
    let clean = trials
        .iter()
        .zip(&results)
        .filter(|(t, r)| r.picked_target(&t.target) && fork.fingers_clear(&t.target, r.x, r.y, r.theta))
        .count();
    let (mean, ci) = mean_ci(&errors);
    let worst_yaw = yaw.iter().copied().fold(0.0, f64::max);
    let pct = |k: usize| 100.0 * k as f64 / count as f64;
    let figures = vec![
        Figure::at_most(
            NAME,
            &format!("fork localization error, {count} trial{} under running water", if count == 1 { "" } else { "s" }),
            mean,
            ERROR_TARGET,
            " mm",
            2,
        ),
        Figure::reported(NAME, "its 95 % interval", format!("± {ci:.2} mm")),
        Figure::at_most(NAME, "worst yaw error of the fork's line (modulo a half turn)", worst_yaw, 10.0, "°", 1),
        Figure::at_least(NAME, "head found at the head's end (not the handle's)", pct(head_right), 90.0, " %", 1),
        Figure::at_least(NAME, "fork picks (fingers clear of it on the way down)", pct(clean), 90.0, " %", 1),
        Figure::check(
            NAME,
            "picks the program saw = picks the simulator saw",
            format!("{picked} = {events}"),
            "equal",
            picked == events,
        ),
    ];
    Ok(figures.into())
}
