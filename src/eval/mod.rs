//! `back eval`: the dissertation's programs run headless on simulated robots, every figure
//! measured against the simulator's ground truth and printed next to the dissertation's, with
//! PASS/FAIL against the targets of the end-to-end issue.

mod figures;
mod harness;
mod infinite_scan;
mod light_field;
mod localize_pick;
mod machines;
mod raster;
mod scans;
mod sink;

pub use figures::{Figure, Status};

use back_vision::Progress;
use std::path::PathBuf;

pub const USAGE: &str = "usage: back eval [--quick] [--seed N] [--out DIR] [--only NAME,…]";

/// What every program is run with.
pub struct Setup {
    /// The short version (fewer points, frames and trials) that the README's first command runs.
    pub quick: bool,
    /// Seeds every scene and trial.
    pub seed: u64,
    /// Where the PNGs, scenes and streams go (the working directory while the programs run).
    pub out: PathBuf,
    /// The run's progress bar (over programs).
    bar: back_vision::progress_bar::Bar,
    started: std::time::Instant,
}

impl Setup {
    /// Says how far a long program is: on the bar when it shows, else a line on stderr at every
    /// tenth (a full Table 5.1 run takes an hour or more).
    pub fn tell_progress(&self, program: &str, done: u64, total: u64) {
        let what = format!("{program}: trial {done} of {total}");
        if self.bar.shown() {
            self.bar.say(&what);
        } else if at_a_tenth(done, total) {
            eprintln!("back eval: {what} ({:.0} s)", self.started.elapsed().as_secs_f64());
        }
    }
}

/// What one program measured: its rows, and a report of its own (Table 5.1) when it has one.
pub struct Outcome {
    pub figures: Vec<Figure>,
    pub report: Option<String>,
}

impl From<Vec<Figure>> for Outcome {
    fn from(figures: Vec<Figure>) -> Outcome {
        Outcome { figures, report: None }
    }
}

/// Whether `done` of `total` (20 or more) steps just passed a tenth of the way.
fn at_a_tenth(done: u64, total: u64) -> bool {
    total >= 20 && done > 0 && done * 10 / total > (done - 1) * 10 / total
}

/// One program of the evaluation: its `.back` file runs on the simulator and `run` measures
/// what it did.
struct Program {
    name: &'static str,
    run: fn(&Setup) -> Outcome,
}

const PROGRAMS: &[Program] = &[
    Program { name: "raster", run: raster::run },
    Program { name: "light-field", run: light_field::run },
    Program { name: "infinite-scan", run: infinite_scan::run },
    Program { name: "table-5.1", run: localize_pick::run },
    Program { name: "point-vs-line", run: scans::run },
    Program { name: "fork", run: sink::run },
    Program { name: "two-arms", run: machines::two_arms },
    Program { name: "pr2", run: machines::pr2 },
    Program { name: "aibo", run: machines::aibo },
    Program { name: "drone", run: machines::drone },
];

#[derive(Debug, PartialEq)]
struct Flags {
    quick: bool,
    seed: u64,
    out: PathBuf,
    only: Vec<String>,
}

fn parse_args(args: &[String]) -> Result<Flags, String> {
    let mut f = Flags { quick: false, seed: 1, out: PathBuf::from("eval-out"), only: vec![] };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().cloned().ok_or_else(|| format!("{flag} needs a value"));
        match a.as_str() {
            "--quick" => f.quick = true,
            "--seed" => {
                let v = value("--seed")?;
                f.seed = v.parse().map_err(|_| format!("--seed: `{v}` is not a non-negative integer"))?;
            }
            "--out" => f.out = PathBuf::from(value("--out")?),
            "--only" => {
                for name in value("--only")?.split(',').filter(|s| !s.is_empty()) {
                    if !PROGRAMS.iter().any(|p| p.name == name) {
                        let names: Vec<&str> = PROGRAMS.iter().map(|p| p.name).collect();
                        return Err(format!("--only: no program `{name}` (programs: {})", names.join(", ")));
                    }
                    f.only.push(name.to_string());
                }
            }
            other => return Err(format!("unknown flag `{other}`")),
        }
    }
    Ok(f)
}

/// `back eval …`: runs the programs, prints the table, exits 1 when a target fails.
pub fn main(args: &[String]) -> i32 {
    let flags = match parse_args(args) {
        Ok(f) => f,
        Err(m) => {
            eprintln!("back eval: {m}\n{USAGE}");
            return 2;
        }
    };
    if let Err(e) = std::fs::create_dir_all(flags.out.join("scenes")) {
        eprintln!("back eval: cannot make {}: {e}", flags.out.display());
        return 2;
    }
    let out = std::fs::canonicalize(&flags.out).unwrap_or(flags.out.clone());
    // Programs write their files by relative names, and the vision pack resolves them against
    // the working directory it saw first.
    if let Err(e) = std::env::set_current_dir(&out) {
        eprintln!("back eval: cannot enter {}: {e}", out.display());
        return 2;
    }
    let setup = Setup {
        quick: flags.quick,
        seed: flags.seed,
        out,
        bar: back_vision::progress_bar::Bar::new(0, "programs"),
        started: std::time::Instant::now(),
    };
    let chosen: Vec<&Program> =
        PROGRAMS.iter().filter(|p| flags.only.is_empty() || flags.only.iter().any(|n| n == p.name)).collect();
    let bar = &setup.bar;
    bar.start("back eval", chosen.len() as u64);
    let mut all = vec![];
    let mut reports = vec![];
    for p in chosen {
        let started = std::time::Instant::now();
        bar.say(p.name);
        let outcome = (p.run)(&setup);
        eprintln!("back eval: {} took {:.1} s", p.name, started.elapsed().as_secs_f64());
        all.extend(outcome.figures);
        reports.extend(outcome.report);
        bar.advance(1);
    }
    bar.finish();
    for r in &reports {
        println!("{r}");
    }
    print!("{}", figures::table(&all));
    println!("files: {}", setup.out.display());
    i32::from(all.iter().any(|f| f.status == Status::Fail))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn a_long_program_tells_its_progress_at_every_tenth_and_a_short_one_not_at_all() {
        let told: Vec<u64> = (0..=300).filter(|&k| at_a_tenth(k, 300)).collect();
        assert_eq!(told, (1..=10).map(|t| 30 * t).collect::<Vec<_>>());
        assert_eq!((0..=50).filter(|&k| at_a_tenth(k, 50)).count(), 10);
        assert!(!(0..=6).any(|k| at_a_tenth(k, 6)));
    }

    #[test]
    fn flags_parse_and_bad_ones_are_refused() {
        let f = parse_args(&args("--quick --seed 7 --out x --only raster,pr2")).unwrap();
        assert_eq!(f, Flags { quick: true, seed: 7, out: "x".into(), only: vec!["raster".into(), "pr2".into()] });
        assert_eq!(parse_args(&[]).unwrap().seed, 1);
        for bad in ["--seed -1", "--seed", "--only nothing", "--frob", "--out"] {
            assert!(parse_args(&args(bad)).is_err(), "{bad}");
        }
    }
}
