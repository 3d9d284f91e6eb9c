//! `back test [PATHS]`: runs Back test files, each in a fresh machine (with this binary's packs
//! and the standard library), prints one line per test and the closing `N passed, N failed`.
//! With `--robot NAME` / `--config FILE` each file gets a fresh robot session on the simulator
//! instead, in lockstep, and runs on its focused machine.

use crate::cli::Options;
use crate::machine::{builtins, new_machine};
use back_lang::{Tick, Vm};
use back_robots::words::RobotSession;
use back_stdlib::{find_test_files, run_test_file, TestBed, TestOutcome, DEFAULT_TEST_DIRS};
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

struct TestArgs {
    paths: Vec<PathBuf>,
    timeout: Duration,
    verbose: bool,
    /// Only tests whose name contains this text run (files still run, so they register).
    filter: Option<String>,
    /// The robot options (`--robot`, `--config`, `--scene`, `--focus`).
    robots: Options,
}

/// A robot session as a test bed: each tick is one lockstep round of every machine and the
/// world; the tests run on the focused machine, and other machines' errors go to stderr.
struct RobotBed(RobotSession);

impl TestBed for RobotBed {
    fn machine(&mut self) -> &mut Vm {
        self.0.focused()
    }

    fn tick(&mut self) -> Tick {
        let s = &mut self.0;
        let focus = s.machines[s.focus].name().to_string();
        for e in s.lockstep_round() {
            if !matches!(&e, back_robots::words::Event::Error(name, _) if *name == focus) {
                eprint!("{}", crate::robots::event_text(&e, &focus));
            }
        }
        match s.last_tick(s.focus) {
            // The world has stepped: no wall time to wait for.
            Some(Tick::Waiting(_)) => Tick::Yielded,
            Some(t) => t.clone(),
            None => Tick::Idle,
        }
    }
}

fn parse(args: &[String]) -> Result<TestArgs, String> {
    let mut t = TestArgs {
        paths: vec![],
        timeout: Duration::from_secs(60),
        verbose: false,
        filter: None,
        robots: Options { fast: true, ..Options::default() },
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |what: &str| it.next().cloned().ok_or(format!("{a} needs {what}"));
        match a.as_str() {
            "--robot" => t.robots.robots.push(value("a robot or config name")?),
            "--config" => t.robots.configs.push(value("a config file")?),
            "--scene" => t.robots.scene = Some(value("a scene file or name")?),
            "--focus" => t.robots.focus = Some(value("a machine name")?),
            "--timeout" => {
                let v = it.next().ok_or("--timeout needs a number of seconds")?;
                let secs: f64 = v.parse().map_err(|_| format!("--timeout needs a number of seconds, not `{v}`"))?;
                if !(secs > 0.0 && secs.is_finite()) {
                    return Err(format!("--timeout needs a positive number of seconds, not `{v}`"));
                }
                t.timeout = Duration::from_secs_f64(secs);
            }
            "-v" | "--verbose" => t.verbose = true,
            "--filter" => t.filter = Some(it.next().ok_or("--filter needs the text a test name must contain")?.clone()),
            s if s.starts_with('-') && s != "-" => return Err(format!("unknown option `{s}` for `back test`")),
            p => t.paths.push(PathBuf::from(p)),
        }
    }
    Ok(t)
}

pub fn main(args: &[String]) -> i32 {
    let t = match parse(args) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("back test: {e}");
            return 2;
        }
    };
    let paths: Vec<PathBuf> = if t.paths.is_empty() {
        DEFAULT_TEST_DIRS.iter().map(PathBuf::from).filter(|p| p.exists()).collect()
    } else {
        t.paths.clone()
    };
    let files = match find_test_files(&paths) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("back test: {e}");
            return 2;
        }
    };
    if files.is_empty() {
        eprintln!("back test: no test files found");
    }
    let b = builtins();
    let (mut passed, mut failed) = (0usize, 0usize);
    let mut report = |o: &TestOutcome| {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{}", o.line());
        let _ = out.flush();
        if o.failure.is_some() {
            failed += 1;
            if t.verbose {
                if let Some(d) = &o.detail {
                    eprint!("{d}");
                }
            }
        } else {
            passed += 1;
        }
    };
    for file in files {
        if t.robots.has_robots() {
            match crate::robots::session(&t.robots) {
                Ok(mut session) => {
                    for vm in &mut session.machines {
                        vm.set_output(Box::new(std::io::stdout()));
                    }
                    let mut bed = RobotBed(session);
                    // The preludes and start programs first.
                    while bed.0.busy() {
                        bed.0.lockstep_round();
                    }
                    run_test_file(&file, &mut bed, t.timeout, t.filter.as_deref(), &mut report);
                }
                Err((m, _)) => {
                    eprint!("{}", crate::robots::marked("back test", &m));
                    return 2;
                }
            }
            continue;
        }
        match new_machine(b.clone(), false) {
            Ok(mut vm) => {
                run_test_file(&file, &mut vm, t.timeout, t.filter.as_deref(), &mut report);
                vm.flush();
            }
            Err(e) => report(&TestOutcome {
                name: file.display().to_string(),
                failure: Some(format!("the machine did not start: {}", e.render().lines().next().unwrap_or(""))),
                detail: None,
            }),
        }
    }
    println!("{passed} passed, {failed} failed");
    i32::from(failed > 0)
}
