//! The Infinite Scan program (`examples/infinite_scan.back`): N blocks of seeded sizes and colours
//! on the input pile; every block must end on the output pile, with one saved object model per
//! configuration whose support lies where the block truly lay and is about its size.

use super::harness::{Look, Rng, Sim, Solid, TableScene};
use super::{Figure, Outcome, Setup};
use back_robots::sim::SimEvent;
use back_vision::grid::MapFile;

const NAME: &str = "infinite-scan";
const PROGRAM: &str = include_str!("../../examples/infinite_scan.back");
const INPUT: [f64; 2] = [-0.35, 0.56875];
const PLAY: [f64; 2] = [0.28125, 0.80125];
const OUTPUT: [f64; 2] = [0.475, 0.36875];
/// The program's grid cell (m).
const CELL: f64 = 0.002;

pub fn run(setup: &Setup) -> Outcome {
    measure(setup).unwrap_or_else(|e| vec![Figure::broken(NAME, &e)]).into()
}

fn scene(rng: &mut Rng, n: usize) -> (TableScene, Vec<[f64; 3]>) {
    let mut scene = TableScene::new("The Infinite Scan program's scene: blocks on the input pile", rng);
    let mut sizes = vec![];
    for k in 0..n {
        // 5 cm across the fingers (the IR ray, 2 cm off the hand's axis, must still meet it).
        let size = [rng.uniform(0.07, 0.085), 0.05, rng.uniform(0.035, 0.06)];
        let colour = [0, 1, 2].map(|_| 40 + rng.next_u64() % 180);
        let at = [INPUT[0] + 0.1 * k as f64, INPUT[1]];
        scene.object(&format!("block{}", k + 1), Solid::Box(size), at, 0.0, Look::Color(colour));
        sizes.push(size);
    }
    (scene, sizes)
}

fn measure(setup: &Setup) -> Result<Vec<Figure>, String> {
    let mut rng = Rng::new(setup.seed, NAME);
    let (n, configurations) = if setup.quick { (2, 1) } else { (3, 2) };
    let (scene, sizes) = scene(&mut rng, n);
    let path = scene.write(setup, "infinite_scan.toml")?;
    let mut sim = Sim::start("baxter_left", &path)?;
    let m = sim.machine("baxter_left")?;
    // One slot more than there are blocks: the program must find the pile empty by looking.
    let params = format!("{} \"inputSlots\" store {configurations} \"configurationsPerObject\" store", n + 1);
    sim.run(m, "<eval>", &params, 1.0)?;
    sim.run(m, "examples/infinite_scan.back", PROGRAM, 900.0)?;
    let saved = sim.var(m, "modelsSaved")?.as_f64().unwrap_or(0.0) as usize;

    let w = sim.world()?;
    // Where each block lay in the play workspace, per placement, in order.
    let mut played: Vec<Vec<[f64; 3]>> = vec![vec![]; n];
    for e in &w.events {
        if let SimEvent::Released { object, pose, .. } = e {
            let k: usize = object.trim_start_matches("block").parse().map_err(|_| format!("unknown {object}"))?;
            let p = pose.translation.vector;
            if (p.x - PLAY[0]).hypot(p.y - PLAY[1]) < 0.1 && k >= 1 && k <= n {
                played[k - 1].push([p.x, p.y, pose.rotation.euler_angles().2]);
            }
        }
    }
    let mut on_output = 0;
    for k in 0..n {
        let o = w.object(&format!("block{}", k + 1)).ok_or("a block is gone")?;
        let slot = [OUTPUT[0] + 0.1 * k as f64, OUTPUT[1]];
        on_output += usize::from((o.position[0] - slot[0]).hypot(o.position[1] - slot[1]) <= 0.01);
    }
    drop(w);

    // Each saved model: its support's centre from the block's true place, and its area against
    // the block's footprint.
    let (mut worst_centre, mut worst_area): (f64, f64) = (0.0, 1.0);
    let mut models = 0;
    for (k, places) in played.iter().enumerate() {
        for (c, place) in places.iter().enumerate().take(configurations) {
            let name = if c == 0 { format!("object{}", k + 1) } else { format!("object{}#{}", k + 1, c + 1) };
            let file = setup.out.join("objects").join(&name).join("model.lfmodel");
            let (map, extras) = MapFile::load_model(&file, 10.0).map_err(|e| e.to_string())?;
            models += 1;
            // capture_pose is in the map frame, whose origin is the grid's middle (the play
            // workspace); the crop is padded evenly, so its support's centroid is the block's.
            let (nx, ny) = (map.grid.nx as usize, map.grid.ny as usize);
            let (mut sx, mut sy, mut count) = (0.0, 0.0, 0usize);
            for j in 0..ny {
                for i in 0..nx {
                    if extras.density.get(j * nx + i).is_some_and(|d| *d > 0.5) {
                        sx += (i as f64 - (nx / 2) as f64) * CELL;
                        sy += (j as f64 - (ny / 2) as f64) * CELL;
                        count += 1;
                    }
                }
            }
            let centre = [
                PLAY[0] + extras.capture_pose[0] + sx / count.max(1) as f64,
                PLAY[1] + extras.capture_pose[1] + sy / count.max(1) as f64,
            ];
            worst_centre = worst_centre.max(1e3 * (centre[0] - place[0]).hypot(centre[1] - place[1]));
            let area = count as f64 * CELL * CELL / (sizes[k][0] * sizes[k][1]);
            worst_area = if (area - 1.0).abs() > (worst_area - 1.0).abs() { area } else { worst_area };
        }
    }
    Ok(vec![
        Figure::check(
            NAME,
            "blocks on the output pile",
            format!("{on_output} of {n}"),
            &format!("{n} of {n}"),
            on_output == n,
        ),
        Figure::check(
            NAME,
            "models saved (configurations)",
            format!("{saved} ({models} read back)"),
            &format!("{}", n * configurations),
            saved == n * configurations && models == saved,
        ),
        Figure::at_most(NAME, "worst model support centre from the block's true place", worst_centre, 10.0, " mm", 1),
        // The support is the smoothed change density above 0.5 (vision.md §10.3, §11.1): it
        // takes in the block's sides and a band around it, so it is shown, not held to a bound.
        Figure::reported(NAME, "worst model support area / block footprint", format!("{worst_area:.2}")),
    ])
}
