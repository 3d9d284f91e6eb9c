//! The light-field program (`examples/light_field_refocus.back`): a box and a cylinder of seeded
//! sizes and places near the middle of a spiral scan; the depth map is compared with the
//! objects' true heights, and the refocused photograph's sharpness over the box's top with the
//! photograph at the table's height.

use super::harness::{numbers, Look, Rng, Sim, Solid, TableScene};
use super::{Figure, Outcome, Setup};
use nalgebra::Point3;

const NAME: &str = "light-field";
const PROGRAM: &str = include_str!("../../examples/light_field_refocus.back");
/// The middle of the scan (base frame = world for `baxter_left`'s table).
const CENTRE: [f64; 2] = [0.57, 0.48];
/// Depth samples: every 4 mm over the middle 16 cm of the 20 cm map.
const SAMPLE_STEP: f64 = 0.004;
const SAMPLE_HALF: f64 = 0.08;

pub fn run(setup: &Setup) -> Outcome {
    measure(setup).unwrap_or_else(|e| vec![Figure::broken(NAME, &e)]).into()
}

/// The box whose top the program refocuses on.
struct Placed {
    centre: [f64; 2],
    size: [f64; 3],
}

fn scene(rng: &mut Rng) -> (TableScene, Placed) {
    let phi = rng.uniform(0.0, std::f64::consts::TAU);
    let r = 0.035;
    let a = [CENTRE[0] + r * phi.cos(), CENTRE[1] + r * phi.sin()];
    let b = [CENTRE[0] - r * phi.cos(), CENTRE[1] - r * phi.sin()];
    let size = [rng.uniform(0.035, 0.05), rng.uniform(0.035, 0.05), rng.uniform(0.025, 0.06)];
    let yaw = rng.uniform(0.0, std::f64::consts::FRAC_PI_2);
    let can = Solid::Cylinder(rng.uniform(0.025, 0.035), rng.uniform(0.015, 0.06));
    let mut scene = TableScene::new("The light-field program's scene", rng);
    scene.object("box", Solid::Box(size), a, yaw, Look::Color([200, 40, 40]));
    scene.object("can", can, b, 0.0, Look::Color([40, 80, 200]));
    (scene, Placed { centre: a, size })
}

fn measure(setup: &Setup) -> Result<Vec<Figure>, String> {
    let mut rng = Rng::new(setup.seed, NAME);
    let (scene, top) = scene(&mut rng);
    let scene_path = scene.write(setup, "light_field.toml")?;
    let mut sim = Sim::start("baxter_left", &scene_path)?;
    let m = sim.machine("baxter_left")?;
    let (turns, step, frames) = if setup.quick { (4, 0.015, 60.0) } else { (6, 0.01, 100.0) };
    let params =
        format!("{turns} \"spiralTurns\" store {step} \"spiralStep\" store {:.4} \"objectTop\" store", top.size[2]);
    sim.run(m, "<eval>", &params, 1.0)?;
    sim.run(m, "examples/light_field_refocus.back", PROGRAM, 600.0)?;
    let kept = sim.var(m, "framesKept")?.as_f64().unwrap_or(0.0);
    let dropped = sim.var(m, "framesDropped")?.as_f64().unwrap_or(0.0);

    // The ML depth at every sample point, read with lf.heightAt.
    let ticks = (2.0 * SAMPLE_HALF / SAMPLE_STEP).round() as i32;
    let points: Vec<[f64; 2]> = (0..=ticks)
        .flat_map(|j| (0..=ticks).map(move |i| [i, j]))
        .map(|[i, j]| {
            [CENTRE[0] - SAMPLE_HALF + f64::from(i) * SAMPLE_STEP, CENTRE[1] - SAMPLE_HALF + f64::from(j) * SAMPLE_STEP]
        })
        .collect();
    let query: String = points.iter().map(|p| format!("{:.4} {:.4} lf.heightAt ", p[0], p[1])).collect();
    sim.run(m, "<eval>", &format!("[ {query}] \"evalHeights\" store"), 10.0)?;
    let heights = numbers(&sim.var(m, "evalHeights")?).ok_or("lf.heightAt gave something else")?;
    let truth = true_heights(&sim, &points)?;
    let (mut top_ok, mut top_n, mut table_ok, mut table_n) = (0, 0, 0, 0);
    let mut errors = vec![];
    for (h, t) in heights.iter().zip(&truth) {
        let Some(t) = t else { continue };
        let e = (h - t).abs();
        errors.push(if e.is_nan() { f64::INFINITY } else { e });
        if *t > 0.0 {
            top_n += 1;
            top_ok += usize::from(e <= 0.01);
        } else {
            table_n += 1;
            table_ok += usize::from(e <= 0.005);
        }
    }
    errors.sort_by(f64::total_cmp);
    let median = errors.get(errors.len() / 2).copied().unwrap_or(f64::INFINITY);

    // Sharpness over the box's top: the mean chroma variance of a square inside it, rendered at
    // the top's height and at the table's.
    let side = 0.5 * top.size[0].min(top.size[1]);
    let probe = format!(
        "0.002 {side:.4} {side:.4} {:.4} {:.4} lf.setGrid {:.4} lf.render scenePushAverageCrCbSigmaSquared \
         0 lf.render scenePushAverageCrCbSigmaSquared",
        top.centre[0], top.centre[1], top.size[2]
    );
    sim.run(m, "<eval>", &format!("[ {probe} ] \"evalSharpness\" store"), 30.0)?;
    let v = numbers(&sim.var(m, "evalSharpness")?).ok_or("no variances")?;
    let (at_top, at_table) = (v.first().copied().unwrap_or(f64::NAN), v.get(1).copied().unwrap_or(f64::NAN));

    let pct = |ok: usize, n: usize| if n == 0 { 0.0 } else { 100.0 * ok as f64 / n as f64 };
    let mut figures = vec![
        Figure::at_least(NAME, "wrist frames recorded on the spiral", kept, frames, "", 0),
        Figure::reported(NAME, "frames dropped by the recorder", format!("{dropped}")),
        Figure::at_most(NAME, "ML depth median error (1 cm edge band excluded)", median * 1e3, 5.0, " mm", 1),
        Figure::at_least(
            NAME,
            &format!("object tops within ±1 cm ({top_n} samples)"),
            pct(top_ok, top_n),
            85.0,
            " %",
            1,
        ),
        Figure::at_least(
            NAME,
            &format!("table within ±5 mm ({table_n} samples)"),
            pct(table_ok, table_n),
            95.0,
            " %",
            1,
        ),
        Figure::at_least(NAME, "box top sharper refocused: variance at 0 / at its top", at_table / at_top, 2.0, "×", 1),
    ];
    for f in ["lf-table.png", "lf-top.png", "lf-depth.png"] {
        let ok = setup.out.join(f).is_file();
        figures.push(Figure::check(NAME, &format!("{f} written"), if ok { "yes" } else { "no" }.into(), "yes", ok));
    }
    Ok(figures)
}

/// The true height above the table at each point, or `None` within 1 cm of an object's edge.
fn true_heights(sim: &Sim, points: &[[f64; 2]]) -> Result<Vec<Option<f64>>, String> {
    let w = sim.world()?;
    let i = w.part_index("baxter_left").ok_or("no part baxter_left")?;
    let frame = w.frame_to_world(i);
    Ok(points
        .iter()
        .map(|p| {
            let q = frame * Point3::new(p[0], p[1], 0.0);
            let mut h = Some(0.0);
            for o in &w.objects {
                if o.footprint_contains(q.x, q.y, -0.01) {
                    return Some(o.size[2]);
                }
                if o.footprint_contains(q.x, q.y, 0.01) {
                    h = None;
                }
            }
            h
        })
        .collect())
}
