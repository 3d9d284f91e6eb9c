//! A headless simulated session for one program of `back eval`: the robot's machines on a
//! scene file written from the seed, the vision pack connected, the program's text run in
//! lockstep until every machine is idle, and the simulator's ground truth to measure against.

use crate::cli::Options;
use back_lang::Value;
use back_robots::sim::SimWorld;
use back_robots::words::{Event, RobotSession};
use std::path::Path;
use std::sync::MutexGuard;

/// A small seeded generator (SplitMix64): every scene and trial of a program comes from it, so
/// `--seed` regenerates them all.
pub struct Rng(u64);

impl Rng {
    /// The generator of one program under one seed.
    pub fn new(seed: u64, program: &str) -> Rng {
        let salt =
            program.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3));
        Rng(seed ^ salt)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One simulated session; what its machines print is dropped (the table reports what they did).
pub struct Sim {
    pub session: RobotSession,
}

impl Sim {
    /// The machines of `robot` (a shipped config or set) on the scene file `scene`.
    pub fn start(robot: &str, scene: &Path) -> Result<Sim, String> {
        Sim::start_with(Options { robots: vec![robot.to_string()], ..Options::default() }, scene)
    }

    /// The machines of a config file (as `--config FILE`) on the scene file `scene`.
    pub fn start_config(config: &Path, scene: &Path) -> Result<Sim, String> {
        Sim::start_with(Options { configs: vec![config.display().to_string()], ..Options::default() }, scene)
    }

    fn start_with(robots: Options, scene: &Path) -> Result<Sim, String> {
        let opts = Options { scene: Some(scene.display().to_string()), fast: true, ..robots };
        let mut session = crate::robots::session(&opts).map_err(|(m, _)| m)?;
        for vm in &mut session.machines {
            vm.set_output(Box::new(std::io::sink()));
        }
        let mut sim = Sim { session };
        sim.settle(5.0, &mut |_| {})?;
        Ok(sim)
    }

    /// The index of machine `name`.
    pub fn machine(&self, name: &str) -> Result<usize, String> {
        self.session.machine_index(name).ok_or_else(|| format!("no machine named `{name}`"))
    }

    /// Runs `text` (named `source`) on machine `i` until every machine is idle, at most
    /// `max_time` s of wall time; the first error any machine reported is the `Err`.
    pub fn run(&mut self, i: usize, source: &str, text: &str, max_time: f64) -> Result<(), String> {
        self.run_watched(i, source, text, max_time, &mut |_| {})
    }

    /// [`Sim::run`], calling `watch` with the simulator about once a second while it runs (to
    /// read a progress variable).
    pub fn run_watched(
        &mut self,
        i: usize,
        source: &str,
        text: &str,
        max_time: f64,
        watch: &mut dyn FnMut(&Sim),
    ) -> Result<(), String> {
        self.session.submit(i, source, text).map_err(|e| back_lang::Error::from(e).render())?;
        self.settle(max_time, watch)
    }

    /// Lockstep until every machine is idle. While a vision job runs the clock holds still: the
    /// machine waiting for it polls in sim time, and stepping the world through the wait would
    /// race the clock ahead and spend a core on steps nobody needs.
    fn settle(&mut self, max_time: f64, watch: &mut dyn FnMut(&Sim)) -> Result<(), String> {
        let started = std::time::Instant::now();
        let mut watched = started;
        let vision = crate::machine::vision();
        loop {
            if watched.elapsed().as_secs_f64() >= 1.0 {
                watch(self);
                watched = std::time::Instant::now();
            }
            if vision.busy() {
                std::thread::sleep(std::time::Duration::from_millis(1));
            } else if let Some(e) = self.session.run_stepped(0.02).into_iter().next() {
                return Err(match e {
                    Event::Error(name, e) => format!("[{name}] {}", e.render().trim_end()),
                    Event::MailError(name, e) => format!("[{name}] {}", e.render().trim_end()),
                    Event::Interrupted(name) => format!("[{name}] interrupted"),
                    Event::EStop => "the e-stop was pressed".into(),
                });
            } else if !self.session.busy() {
                return Ok(());
            }
            if started.elapsed().as_secs_f64() >= max_time {
                return Err(format!("still running after {max_time} s"));
            }
        }
    }

    /// Keep every part's true-pose trace (off by default: a long program would grow it without
    /// bound).
    pub fn trace(&mut self) -> Result<(), String> {
        self.world()?.tracing = true;
        Ok(())
    }

    /// What `text` leaves on machine `i`'s data stack, which it starts and ends empty.
    pub fn query(&mut self, i: usize, text: &str) -> Result<Vec<Value>, String> {
        self.session.machines[i].clear_stacks();
        self.run(i, "<eval>", text, 30.0)?;
        let values = self.session.machines[i].data_stack().to_vec();
        self.session.machines[i].clear_stacks();
        Ok(values)
    }

    /// The numbers `text` leaves on machine `i`'s stack (a pose counts as its seven numbers).
    pub fn query_numbers(&mut self, i: usize, text: &str) -> Result<Vec<f64>, String> {
        let mut out = vec![];
        for v in self.query(i, text)? {
            match (v.as_f64(), v.as_pose()) {
                (Some(x), _) => out.push(x),
                (_, Some(p)) => out.extend(p),
                _ => return Err(format!("`{text}` left {}, not a number", v.short_repr())),
            }
        }
        Ok(out)
    }

    /// A variable of machine `i`.
    pub fn var(&self, i: usize, name: &str) -> Result<Value, String> {
        self.session.machines[i].variable(name).cloned().ok_or_else(|| format!("the program set no `{name}`"))
    }

    /// The simulated world (ground truth).
    pub fn world(&self) -> Result<MutexGuard<'_, SimWorld>, String> {
        let w = self.session.world.as_ref().ok_or("no simulated world")?;
        w.lock().map_err(|_| "the simulator stopped".to_string())
    }
}

/// A list of numbers, or of lists of numbers, as Rust vectors.
pub fn numbers(v: &Value) -> Option<Vec<f64>> {
    v.as_list()?.elems.iter().map(Value::as_f64).collect()
}

pub fn rows(v: &Value) -> Option<Vec<Vec<f64>>> {
    v.as_list()?.elems.iter().map(numbers).collect()
}

/// How far angle a is from angle b (radians) when turns of `period` do not count: a half turn
/// for an outline that a half turn maps onto itself, a whole turn for any angle; in degrees.
pub fn turn_error_deg(a: f64, b: f64, period: f64) -> f64 {
    let d = (a - b).rem_euclid(period);
    d.min(period - d).to_degrees()
}

/// What a scene object is to the simulator: a box (x, y, z) or a cylinder (diameter, height).
#[derive(Clone, Copy)]
pub enum Solid {
    Box([f64; 3]),
    Cylinder(f64, f64),
}

/// How the camera sees a scene object: a colour, or a named object of the vision renderer.
pub enum Look<'a> {
    Color([u64; 3]),
    Named(&'a str),
}

/// A scene file on Baxter's table (robots.md §3.4), object by object, seeded from the program's
/// generator: its top-level keys, then its objects (TOML wants them in that order).
pub struct TableScene {
    head: String,
    objects: String,
}

impl TableScene {
    pub fn new(about: &str, rng: &mut Rng) -> TableScene {
        let head = format!(
            "# {about} (written by `back eval`).\nseed = {}\n\
             table = {{ surface_z = -0.172, extent = [[-1.0, 1.5], [-1.5, 1.5]], texture = \"magic_paper\" }}\n\
             floor = {{ z = -0.9 }}\n",
            rng.next_u64() % 1000
        );
        TableScene { head, objects: String::new() }
    }

    /// The overhead light hung over (x, y).
    pub fn light(&mut self, over: [f64; 2]) -> &mut TableScene {
        self.head.push_str(&format!("light = {{ over = [{:.4}, {:.4}] }}\n", over[0], over[1]));
        self
    }

    /// Running water `depth` deep over `extent`, its waves `ripple` steep.
    pub fn water(&mut self, extent: [[f64; 2]; 2], depth: f64, ripple: f64) -> &mut TableScene {
        let [[x0, x1], [y0, y1]] = extent;
        self.head.push_str(&format!(
            "water = {{ extent = [[{x0:.4}, {x1:.4}], [{y0:.4}, {y1:.4}]], depth = {depth:.4}, ripple = {ripple:.4} }}\n"
        ));
        self
    }

    /// One object at (x, y) with `yaw`; graspable.
    pub fn object(&mut self, name: &str, solid: Solid, at: [f64; 2], yaw: f64, look: Look) -> &mut TableScene {
        let (shape, size) = match solid {
            Solid::Box([x, y, z]) => ("box", format!("[{x:.4}, {y:.4}, {z:.4}]")),
            Solid::Cylinder(d, h) => ("cylinder", format!("[{d:.4}, {h:.4}]")),
        };
        let look = match look {
            Look::Color([r, g, b]) => format!("color = [{r}, {g}, {b}]"),
            Look::Named(n) => format!("look = \"{n}\""),
        };
        self.objects.push_str(&format!(
            "\n[[object]]\nname = \"{name}\"\nshape = \"{shape}\"\nsize = {size}\nat = [{:.5}, {:.5}, {yaw:.4}]\n{look}\ngraspable = true\n",
            at[0], at[1]
        ));
        self
    }

    /// Writes the scene to `scenes/NAME` under the output folder; its path.
    pub fn write(&self, setup: &super::Setup, name: &str) -> Result<std::path::PathBuf, String> {
        write_scene(setup, name, &format!("{}{}", self.head, self.objects))
    }
}

/// Writes a scene file to `scenes/NAME` under the output folder; its path.
pub fn write_scene(setup: &super::Setup, name: &str, text: &str) -> Result<std::path::PathBuf, String> {
    let path = setup.out.join("scenes").join(name);
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}
