//! The engine of `back test`: finds Back test files, runs each file on the machine it is given,
//! then each test the file registered (`"name" ( body ) test`), isolated from the others.

use back_lang::{Error, Location, RuntimeError, Tick, Value, Vm};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where `back test` looks when it is given no paths (relative to the working directory).
pub const DEFAULT_TEST_DIRS: &[&str] = &["tests/back", "stdlib/tests"];

/// The result of one test, or of a file that failed outside any test (then `name` is its path).
#[derive(Clone, Debug)]
pub struct TestOutcome {
    pub name: String,
    /// `None` when it passed; otherwise `MESSAGE at FILE:LINE:COL` (the location when known).
    pub failure: Option<String>,
    /// The full rendering of the error, for `--verbose`.
    pub detail: Option<String>,
}

impl TestOutcome {
    /// `ok NAME` or `FAIL NAME: MESSAGE at FILE:LINE:COL`, the line `back test` prints.
    pub fn line(&self) -> String {
        match &self.failure {
            None => format!("ok {}", self.name),
            Some(f) => format!("FAIL {}: {f}", self.name),
        }
    }
}

/// Every `*.back` file under each path (a file is taken as it is), sorted within each path.
/// A path that does not exist is an error naming it.
pub fn find_test_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = vec![];
    for p in paths {
        if p.is_file() {
            files.push(p.clone());
        } else if p.is_dir() {
            let mut found = vec![];
            walk(p, &mut found).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            found.sort();
            files.extend(found);
        } else {
            return Err(format!("no such file or directory: {}", p.display()));
        }
    }
    Ok(files)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            walk(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "back") {
            out.push(path);
        }
    }
    Ok(())
}

/// How one run of a file or a test body ended, when it did not simply finish.
struct Failure {
    message: String,
    detail: Option<String>,
}

impl Failure {
    fn from_error(e: &Error) -> Failure {
        let (message, location) = match e {
            Error::Compile(c) => (format!("syntax error: {}", c.message), Some(c.location.short())),
            Error::Runtime(r) => (r.message.clone(), r.location.as_ref().map(|l| runtime_location(l, r))),
        };
        let message = match location {
            Some(l) => format!("{message} at {l}"),
            None => message,
        };
        Failure { message, detail: Some(e.render()) }
    }

    fn plain(message: impl Into<String>) -> Failure {
        Failure { message: message.into(), detail: None }
    }
}

/// `FILE:LINE:COL` of a runtime error; inside a library word, also where the test called into
/// the library (the innermost trace entry outside `<stdlib>`).
fn runtime_location(at: &Location, e: &RuntimeError) -> String {
    let here = at.short();
    if !here.starts_with("<stdlib>") {
        return here;
    }
    let mut callers = e.trace.iter().filter_map(|t| t.called_at.as_ref()).map(Location::short);
    match callers.find(|c| !c.starts_with("<stdlib>")) {
        Some(c) => format!("{here} (called at {c})"),
        None => here,
    }
}

/// What a test file runs on: the machine the tests run on, and how that machine advances. A lone
/// machine ticks by itself; a robot session ticks every machine and steps its world.
pub trait TestBed {
    /// The machine the file and its tests run on.
    fn machine(&mut self) -> &mut Vm;
    /// One tick of that machine (with whatever else must advance alongside it).
    fn tick(&mut self) -> Tick;
}

impl TestBed for Vm {
    fn machine(&mut self) -> &mut Vm {
        self
    }
    fn tick(&mut self) -> Tick {
        Vm::tick(self)
    }
}

/// Ticks the bed until its machine's call stack is empty. A runtime error, a pause, an
/// interrupt or the deadline is a failure; the stacks are cleared after one so the next test
/// starts clean.
fn drive(bed: &mut dyn TestBed, timeout: Duration) -> Result<(), Failure> {
    let deadline = Instant::now() + timeout;
    let r = loop {
        if Instant::now() > deadline {
            break Err(Failure::plain(format!("timed out after {} s", timeout.as_secs_f64())));
        }
        if let Some(e) = bed.machine().deliver_mail().into_iter().next() {
            break Err(Failure::from_error(&e.into()));
        }
        let tick = bed.tick();
        let vm = bed.machine();
        match tick {
            Tick::Idle if vm.has_mail() => {}
            Tick::Idle => break Ok(()),
            Tick::Yielded | Tick::Budget => {}
            Tick::Waiting(t) => {
                let left = deadline.saturating_duration_since(Instant::now()).as_secs_f64();
                let dt = (t - vm.now()).clamp(0.0, 0.05).min(left);
                std::thread::sleep(Duration::from_secs_f64(dt));
            }
            Tick::Paused => {
                break Err(Failure::plain(format!("the test paused ({} left to run)", vm.call_stack_len())))
            }
            Tick::Interrupted => break Err(Failure::plain("interrupted")),
            Tick::Error(e) => break Err(Failure::from_error(&e.into())),
        }
    };
    if r.is_err() {
        bed.machine().clear_stacks();
    }
    r
}

/// Runs the file at `path` on the bed's machine (a fresh machine with the library loaded), then each test it
/// registered whose name contains `filter` (every test without one), in order, each starting
/// from an empty data stack. `report` sees each outcome as it is known. A file that does not
/// compile, or fails outside a test, is one failed outcome named by its path; the tests it
/// registered before failing still run.
pub fn run_test_file(
    path: &Path,
    bed: &mut dyn TestBed,
    timeout: Duration,
    filter: Option<&str>,
    report: &mut dyn FnMut(&TestOutcome),
) -> Vec<TestOutcome> {
    let mut outcomes = vec![];
    let mut emit = |o: TestOutcome, outcomes: &mut Vec<TestOutcome>| {
        report(&o);
        outcomes.push(o);
    };
    let file_name = path.display().to_string();
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            let o = TestOutcome { name: file_name, failure: Some(format!("cannot read the file: {e}")), detail: None };
            emit(o, &mut outcomes);
            return outcomes;
        }
    };
    if let Some(dir) = path.parent() {
        bed.machine().set_base_dir(Some(dir.to_path_buf()));
    }
    let loaded = match bed.machine().submit(&file_name, &text) {
        Err(e) => Err(Failure::from_error(&e.into())),
        Ok(()) => drive(bed, timeout),
    };
    if let Err(f) = loaded {
        emit(TestOutcome { name: file_name.clone(), failure: Some(f.message), detail: f.detail }, &mut outcomes);
    }
    for (name, body) in registered_tests(bed.machine()) {
        if filter.is_some_and(|f| !name.contains(f)) {
            continue;
        }
        bed.machine().clear_stacks();
        bed.machine().submit_compound(body);
        let r = drive(bed, timeout);
        let (failure, detail) = match r {
            Ok(()) => (None, None),
            Err(f) => (Some(f.message), f.detail),
        };
        emit(TestOutcome { name, failure, detail }, &mut outcomes);
    }
    outcomes
}

/// The `( name body )` pairs in the variable `testRegistry`, in registration order.
fn registered_tests(vm: &Vm) -> Vec<(String, std::rc::Rc<back_lang::Compound>)> {
    let Some(Value::Compound(reg)) = vm.variable("testRegistry") else { return vec![] };
    reg.elems
        .iter()
        .filter_map(|entry| match entry.as_list()?.elems.as_slice() {
            [Value::Str(name), Value::Compound(body)] => Some((name.to_string(), body.clone())),
            _ => None,
        })
        .collect()
}
