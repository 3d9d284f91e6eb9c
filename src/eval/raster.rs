//! The raster-scan program (`examples/raster_height_map.back`): a box and a cylinder of seeded
//! sizes and places under the grid; the height map the program records is compared, point by
//! point, with the height the sensor's ray truly meets there.

use super::harness::{rows, Look, Rng, Sim, Solid, TableScene};
use super::{Figure, Outcome, Setup};
use nalgebra::Point3;

const NAME: &str = "raster";
const PROGRAM: &str = include_str!("../../examples/raster_height_map.back");
const START: [f64; 3] = [0.55, 0.45, 0.083];
/// Where the left arm's range ray meets the table, from the EE, pointing down (robots.md §10
/// test 65): the objects are placed under the rays, not under the hand.
const RAY_OFFSET: [f64; 2] = [-0.03192, -0.02046];
const SURFACE_Z: f64 = -0.172;
/// The shipped left arm, with a range sensor as noisy as Baxter's IR (σ = 1 mm): the simulated
/// one is exact by default, which would make the map trivially right.
const CONFIG: &str = include_str!("../../robots/configs/baxter_left.toml");
const NOISE: (&str, &str) = ("max_range = 0.4 }", "max_range = 0.4, noise_sigma = 0.001 }");

pub fn run(setup: &Setup) -> Outcome {
    measure(setup).unwrap_or_else(|e| vec![Figure::broken(NAME, &e)]).into()
}

/// The scene: Baxter's table with a box and a cylinder inside the scanned square.
fn scene(rng: &mut Rng, side: f64) -> TableScene {
    let centre = [START[0] + RAY_OFFSET[0] + side / 2.0, START[1] + RAY_OFFSET[1] + side / 2.0];
    // The two sit on opposite sides of the centre, 6 cm apart, so they never overlap.
    let phi = rng.uniform(0.0, std::f64::consts::TAU);
    let r = 0.3 * side;
    let a = [centre[0] + r * phi.cos(), centre[1] + r * phi.sin()];
    let b = [centre[0] - r * phi.cos(), centre[1] - r * phi.sin()];
    let size = [rng.uniform(0.025, 0.045), rng.uniform(0.025, 0.045), rng.uniform(0.02, 0.07)];
    let yaw = rng.uniform(0.0, std::f64::consts::FRAC_PI_2);
    let can = Solid::Cylinder(rng.uniform(0.02, 0.035), rng.uniform(0.02, 0.07));
    let mut scene = TableScene::new("The raster program's scene", rng);
    scene.object("box", Solid::Box(size), a, yaw, Look::Color([200, 40, 40]));
    scene.object("can", can, b, 0.0, Look::Color([40, 80, 200]));
    scene
}

fn measure(setup: &Setup) -> Result<Vec<Figure>, String> {
    let mut rng = Rng::new(setup.seed, NAME);
    let (points, step) = if setup.quick { (6, 0.02) } else { (11, 0.01) };
    let side = (points - 1) as f64 * step;
    let scene_path = scene(&mut rng, side).write(setup, "raster.toml")?;
    if !CONFIG.contains(NOISE.0) {
        return Err("the shipped baxter_left config has no `range` line to add noise to".into());
    }
    let config_path = setup.out.join("scenes/baxter_left_noisy_ir.toml");
    std::fs::write(&config_path, CONFIG.replace(NOISE.0, NOISE.1))
        .map_err(|e| format!("cannot write the config: {e}"))?;
    let mut sim = Sim::start_config(&config_path, &scene_path)?;
    let m = sim.machine("baxter_left")?;
    let params = format!("{points} \"rasterPoints\" store {step} \"rasterStep\" store");
    sim.run(m, "<eval>", &params, 1.0)?;
    sim.run(m, "examples/raster_height_map.back", PROGRAM, 300.0)?;
    let map = rows(&sim.var(m, "heightMap")?).ok_or("`heightMap` is not a list of rows of numbers")?;
    if map.len() != points || map.iter().any(|r| r.len() != points) {
        return Err(format!("`heightMap` is not {points} × {points}"));
    }
    let truth = true_heights(&sim, points, step)?;
    // A ray within the arm's 1 mm stopping tolerance of an object's edge may fall either side:
    // those points are left out (and counted).
    let errors: Vec<f64> =
        map.iter().flatten().zip(truth.iter().flatten()).filter_map(|(m, t)| t.map(|t| (m - t).abs())).collect();
    let edge = points * points - errors.len();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    let right = errors.iter().filter(|e| **e <= 0.005).count();
    let on_objects = truth.iter().flatten().flatten().filter(|t| **t > 0.005).count();
    let png = setup.out.join("raster-height.png");
    let image = image_size(&png);
    Ok(vec![
        Figure::at_most(
            NAME,
            &format!("height map RMS error, {points} × {points} points ({edge} on an edge left out)"),
            rms * 1e3,
            2.0,
            " mm",
            2,
        ),
        Figure::at_least(
            NAME,
            "points within 5 mm of the true height (IR noise σ 1 mm)",
            100.0 * right as f64 / errors.len() as f64,
            97.0,
            " %",
            1,
        ),
        Figure::at_least(NAME, "points on the objects", on_objects as f64, 2.0, "", 0),
        Figure::check(NAME, "height map PNG", image.clone().unwrap_or_else(|e| e), "written", image.is_ok()),
    ])
}

/// The height each reading should show: where the range ray of that grid point truly meets the
/// table or an object, above the table; `None` where a ray 1.5 mm to either side meets a
/// different height (an edge).
fn true_heights(sim: &Sim, points: usize, step: f64) -> Result<Vec<Vec<Option<f64>>>, String> {
    const TOLERANCE: f64 = 0.0015;
    let w = sim.world()?;
    let i = w.part_index("baxter_left").ok_or("no part baxter_left")?;
    let (origin, dir) = w.range_ray(i).ok_or("the arm has no range sensor")?;
    let frame = w.frame_to_world(i);
    let ee = w.world_pose(i).ok_or("the arm has no pose")?;
    let sensor = origin.coords - ee.translation.vector;
    let height = |o: Point3<f64>| {
        back_robots::sim::cast_ray(&w.scene, &w.objects, &o, &dir).map(|t| o.z + t * dir.z - SURFACE_Z)
    };
    let mut out = vec![];
    for j in 0..points {
        let mut row = vec![];
        for k in 0..points {
            let at = frame * Point3::new(START[0] + k as f64 * step, START[1] + j as f64 * step, START[2]);
            let o = Point3::from(at.coords + sensor);
            let h = height(o).ok_or("a ray meets nothing")?;
            let around = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
                .map(|[dx, dy]| height(Point3::new(o.x + dx * TOLERANCE, o.y + dy * TOLERANCE, o.z)));
            let edge = around.iter().any(|a| a.is_none_or(|a| (a - h).abs() > 1e-6));
            row.push((!edge).then_some(h));
        }
        out.push(row);
    }
    Ok(out)
}

/// "W × H px" of a PNG the program wrote.
fn image_size(path: &std::path::Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    // The IHDR chunk holds the width and height at bytes 16..24.
    if bytes.len() < 24 || &bytes[1..4] != b"PNG" {
        return Err(format!("{} is not a PNG", path.display()));
    }
    let be = |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
    Ok(format!("{} × {} px", be(16), be(20)))
}
