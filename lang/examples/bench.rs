//! The benchmark command of §10 (`just bench` in the spec): Back against gforth-fast and python3,
//! side by side in one run.
//!
//! ```text
//! cargo run --release -p back-lang --example bench [-- --quick] [-- --no-install] [-- --strict]
//! ```
//!
//! * Back programs run in-process through the back-lang API. Only the run is timed: the machine
//!   is built and the program submitted (compiled) before the clock starts.
//! * gforth-fast and python3 run as child processes; their start-up (`gforth-fast -e bye`,
//!   `python3 -c pass`) is timed the same way and subtracted.
//! * Every measurement is repeated and the best is kept.
//! * A counting global allocator reports heap allocations per executed word during each Back run
//!   (§10: no heap allocation per executed word in steady-state loops).
//! * The start-up of the release `back` binary (`back -e '1'`, median of 20) is reported too.
//!
//! Nothing here is a test: a slow machine never fails `cargo test`. `--strict` makes the exit
//! status 1 when a §10 gate fails.

// A `GlobalAlloc` impl needs `unsafe`; the workspace denies `unsafe_code` and this file alone
// allows it, for the counting allocator below.
#![allow(unsafe_code)]

use back_lang::{core_builtins, Builtins, Tick, Vm};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The system allocator, counting every allocation and reallocation.
struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to `System`, which upholds the contract.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's guarantees are passed on.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's guarantees are passed on.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's guarantees are passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's guarantees are passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The largest Back/gforth ratio §10 allows.
const GATE: f64 = 2.0;

struct Opts {
    quick: bool,
    install: bool,
    strict: bool,
}

/// Problem sizes of one run.
struct Sizes {
    reps: usize,
    /// Back and gforth.
    loop_n: u64,
    fib_n: u64,
    while_n: u64,
    /// python3 (scaled down: it is ~10-50x slower).
    py_loop_n: u64,
    py_fib_n: u64,
    py_while_n: u64,
}

impl Sizes {
    fn new(quick: bool) -> Sizes {
        if quick {
            Sizes {
                reps: 1,
                loop_n: 1_000_000,
                fib_n: 20,
                while_n: 300_000,
                py_loop_n: 300_000,
                py_fib_n: 18,
                py_while_n: 300_000,
            }
        } else {
            Sizes {
                reps: 3,
                loop_n: 100_000_000,
                fib_n: 32,
                while_n: 30_000_000,
                py_loop_n: 10_000_000,
                py_fib_n: 27,
                py_while_n: 5_000_000,
            }
        }
    }
}

/// Calls made by the naive recursive `fib n`: 2·F(n+1) − 1.
fn fib_calls(n: u64) -> u64 {
    let (mut a, mut b) = (0u64, 1u64); // F(0), F(1)
    for _ in 0..n + 1 {
        let c = a + b;
        a = b;
        b = c;
    }
    2 * a - 1
}

/// One Back run: the best time, words executed, allocations during the run.
struct BackRun {
    best: Duration,
    words: u64,
    allocs: usize,
}

/// Runs `text` on a fresh machine; only the run (the body of `run_until_idle`) is timed.
fn back_once(builtins: &Arc<Builtins>, text: &str) -> Result<BackRun, String> {
    let mut vm = Vm::new(builtins.clone(), "bench");
    vm.submit("<bench>", text).map_err(|e| e.render())?;
    let budget = vm.limits().budget;
    let mut full_ticks = 0u64;
    let a0 = ALLOCS.load(Ordering::Relaxed);
    let t0 = Instant::now();
    // What `Vm::run_until_idle` does, counting the ticks that spent their whole budget.
    let outcome = loop {
        for e in vm.deliver_mail() {
            eprintln!("bench: mail: {}", e.render());
        }
        match vm.tick() {
            Tick::Budget => full_ticks += 1,
            Tick::Yielded => {}
            Tick::Idle => break Ok(()),
            Tick::Error(e) => break Err(e.render()),
            other => break Err(format!("unexpected tick outcome {other:?}")),
        }
    };
    let dt = t0.elapsed();
    let allocs = ALLOCS.load(Ordering::Relaxed) - a0;
    outcome?;
    if !vm.data_stack().is_empty() {
        return Err(format!("program left {} values on the stack", vm.data_stack().len()));
    }
    // The last tick ends short of its budget: count it as half of one, or exactly (below) when
    // that could be off by more than 0.05%.
    let words =
        if full_ticks < 1000 { exact_words(builtins, text, full_ticks)? } else { full_ticks * budget + budget / 2 };
    Ok(BackRun { best: dt, words, allocs })
}

/// Words the program runs, exactly: `full_ticks` whole ticks, then the rest one word per tick.
/// Untimed.
fn exact_words(builtins: &Arc<Builtins>, text: &str, full_ticks: u64) -> Result<u64, String> {
    let mut vm = Vm::new(builtins.clone(), "bench");
    vm.submit("<bench>", text).map_err(|e| e.render())?;
    let budget = vm.limits().budget;
    for _ in 0..full_ticks {
        if !matches!(vm.tick(), Tick::Budget) {
            return Err("the program ran differently the second time".into());
        }
    }
    vm.set_budget(1);
    let mut words = full_ticks * budget;
    loop {
        match vm.tick() {
            Tick::Budget | Tick::Yielded => words += 1,
            Tick::Idle => return Ok(words),
            other => return Err(format!("unexpected tick outcome {other:?}")),
        }
    }
}

fn back_best(builtins: &Arc<Builtins>, text: &str, reps: usize) -> Result<BackRun, String> {
    let mut best: Option<BackRun> = None;
    for _ in 0..reps {
        let r = back_once(builtins, text)?;
        best = Some(match best {
            Some(b) if b.best <= r.best => BackRun { allocs: b.allocs.max(r.allocs), ..b },
            Some(b) => BackRun { allocs: b.allocs.max(r.allocs), ..r },
            None => r,
        });
    }
    best.ok_or_else(|| "no repetitions".to_string())
}

/// Wall time of one child process, output discarded; `None` when it fails.
fn time_cmd(prog: &Path, args: &[&str]) -> Option<Duration> {
    let t0 = Instant::now();
    let st =
        Command::new(prog).args(args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null()).status().ok()?;
    let dt = t0.elapsed();
    st.success().then_some(dt)
}

fn best_cmd(prog: &Path, args: &[&str], reps: usize) -> Option<Duration> {
    (0..reps)
        .map(|_| time_cmd(prog, args))
        .try_fold(Duration::MAX, |best: Duration, d: Option<Duration>| d.map(|d| best.min(d)))
}

/// Nanoseconds per unit of an external run, start-up subtracted.
fn ext_ns(prog: &Path, args: &[&str], startup: Duration, units: u64, reps: usize) -> Option<f64> {
    let t = best_cmd(prog, args, reps)?;
    Some(t.saturating_sub(startup).as_secs_f64() * 1e9 / units as f64)
}

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(name)).find(|p| p.is_file())
}

fn run_quiet(prog: &str, args: &[&str]) -> bool {
    Command::new(prog)
        .args(args)
        .env("DEBIAN_FRONTEND", "noninteractive")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// gforth-fast from PATH, or installed with apt-get (as root) when allowed.
fn find_gforth(install: bool) -> Result<PathBuf, String> {
    if let Some(p) = on_path("gforth-fast") {
        return Ok(p);
    }
    if !install {
        return Err("gforth-fast is not on PATH (and --no-install was given)".into());
    }
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    if !root || on_path("apt-get").is_none() {
        return Err("gforth-fast is not on PATH, and apt-get as root is not available".into());
    }
    eprintln!("note: gforth-fast is not on PATH; installing it: apt-get install -y gforth …");
    if !run_quiet("apt-get", &["install", "-y", "gforth"]) {
        eprintln!("note: that failed; running apt-get update first …");
        if !(run_quiet("apt-get", &["update"]) && run_quiet("apt-get", &["install", "-y", "gforth"])) {
            return Err("apt-get install -y gforth failed".into());
        }
    }
    on_path("gforth-fast").ok_or_else(|| "gforth installed, but no gforth-fast on PATH".into())
}

/// The release `back` binary next to this example (target/release/examples/bench →
/// target/release/back), brought up to date with `cargo build --release` when cargo ran us.
fn find_back() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let dir = exe.parent().and_then(Path::parent).ok_or("cannot locate the target directory")?;
    let bin = dir.join("back");
    if let (Some(cargo), Some(manifest)) = (std::env::var_os("CARGO"), std::env::var_os("CARGO_MANIFEST_DIR")) {
        // lang/ → the workspace root, whose package is the `back` binary.
        let root = Path::new(&manifest).join("..").join("Cargo.toml");
        let profile = dir.file_name().and_then(|s| s.to_str()).unwrap_or("release");
        let mut cmd = Command::new(cargo);
        cmd.args(["build", "--quiet", "--bin", "back", "--manifest-path"]).arg(&root);
        if profile == "release" {
            cmd.arg("--release");
        }
        eprintln!("building the `back` binary ({profile}) for the start-up check …");
        match cmd.stdin(Stdio::null()).status() {
            Ok(s) if s.success() => {}
            _ => eprintln!("note: building `back` failed; using whatever binary is there"),
        }
    }
    if bin.is_file() {
        Ok(bin)
    } else {
        Err(format!("no `back` binary at {}", bin.display()))
    }
}

fn fmt_opt(x: Option<f64>) -> String {
    match x {
        Some(v) => format!("{v:.2}"),
        None => "-".into(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut o = Opts { quick: false, install: true, strict: false };
    for a in &args {
        match a.as_str() {
            "--quick" => o.quick = true,
            "--no-install" => o.install = false,
            "--strict" => o.strict = true,
            "--bench" => {} // cargo bench passes it
            "-h" | "--help" => {
                println!("usage: bench [--quick] [--no-install] [--strict]");
                return;
            }
            other => {
                eprintln!("bench: unknown argument `{other}`");
                std::process::exit(2);
            }
        }
    }
    if cfg!(debug_assertions) {
        eprintln!("warning: this is a debug build; run with `cargo run --release …`");
    }
    let s = Sizes::new(o.quick);
    let t_all = Instant::now();

    // --- Back, in-process -------------------------------------------------------------------
    let builtins = core_builtins();
    let fib_calls_n = fib_calls(s.fib_n);
    let back_progs = [
        ("counted loop (replicateWord)", format!("0 ( 1 + ) {} replicateWord pop", s.loop_n), s.loop_n),
        (
            "recursive fib (per call)",
            format!("( dup 2 < ( ) ( dup 1 - fib swap 2 - fib + ) ifte ) \"fib\" store {} fib pop", s.fib_n),
            fib_calls_n,
        ),
        ("countdown (whileCollapsed)", format!("{} ( dup 0 > ) ( 1 - ) whileCollapsed pop", s.while_n), s.while_n),
    ];
    // Start-up of a machine, for the record (never inside the timed window).
    let setup = (0..5)
        .map(|_| {
            let t0 = Instant::now();
            let mut vm = Vm::new(builtins.clone(), "bench");
            let ok = vm.submit("<bench>", "1 pop").is_ok() && vm.run_until_idle().is_ok();
            (t0.elapsed(), ok)
        })
        .min()
        .unwrap_or((Duration::ZERO, false));
    let mut back = vec![];
    for (name, text, units) in &back_progs {
        eprintln!("Back: {name} …");
        match back_best(&builtins, text, s.reps) {
            Ok(r) => back.push(Some((r, *units))),
            Err(e) => {
                eprintln!("bench: Back program failed: {e}");
                back.push(None);
            }
        }
    }

    // --- gforth-fast --------------------------------------------------------------------------
    let gforth = match find_gforth(o.install) {
        Ok(p) => Some(p),
        Err(e) => {
            println!("NOTE: {e}; the gforth-fast column is skipped.");
            None
        }
    };
    let mut gf: Vec<Option<f64>> = vec![None; 3];
    let mut gf_startup = None;
    if let Some(g) = &gforth {
        eprintln!("gforth-fast …");
        let startup = best_cmd(g, &["-e", "bye"], 5);
        gf_startup = startup;
        if let Some(st) = startup {
            let progs = [
                (format!(": bench 0 {} 0 do 1 + loop drop ; bench bye", s.loop_n), s.loop_n),
                (
                    format!(
                        ": fib dup 2 < if exit then dup 1- recurse swap 2 - recurse + ; \
                         {} fib drop bye",
                        s.fib_n
                    ),
                    fib_calls_n,
                ),
                (format!(": countdown begin dup 0 > while 1- repeat ; {} countdown drop bye", s.while_n), s.while_n),
            ];
            for (i, (p, units)) in progs.iter().enumerate() {
                gf[i] = ext_ns(g, &["-e", p], st, *units, s.reps);
            }
        } else {
            println!("NOTE: `gforth-fast -e bye` failed; the gforth-fast column is skipped.");
        }
    }

    // --- python3 ------------------------------------------------------------------------------
    let mut py: Vec<Option<f64>> = vec![None; 3];
    let mut py_startup = None;
    // The interpreter itself, not a shim in front of it (pyenv's costs ~70 ms a start).
    let python = on_path("python3").map(|p| {
        Command::new(&p)
            .args(["-c", "import sys; print(sys.executable)"])
            .output()
            .ok()
            .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
            .filter(|q| q.is_file())
            .unwrap_or(p)
    });
    match python {
        None => println!("NOTE: python3 is not on PATH; the python3 column is skipped."),
        Some(p) => {
            eprintln!("python3 …");
            py_startup = best_cmd(&p, &["-c", "pass"], 5);
            if let Some(st) = py_startup {
                let progs = [
                    (
                        format!(
                            "def f(n):\n    x = 0\n    for _ in range(n):\n        x += 1\n    \
                             return x\nf({})\n",
                            s.py_loop_n
                        ),
                        s.py_loop_n,
                    ),
                    (
                        format!(
                            "def fib(n):\n    return n if n < 2 else fib(n - 1) + fib(n - 2)\n\
                             fib({})\n",
                            s.py_fib_n
                        ),
                        fib_calls(s.py_fib_n),
                    ),
                    (
                        format!("def c(n):\n    while n > 0:\n        n -= 1\n    return n\nc({})\n", s.py_while_n),
                        s.py_while_n,
                    ),
                ];
                for (i, (src, units)) in progs.iter().enumerate() {
                    py[i] = ext_ns(&p, &["-c", src], st, *units, s.reps);
                }
            } else {
                println!("NOTE: `python3 -c pass` failed; the python3 column is skipped.");
            }
        }
    }

    // --- back -e '1' start-up -----------------------------------------------------------------
    let startup = find_back().and_then(|bin| {
        let mut v: Vec<Duration> = (0..20).filter_map(|_| time_cmd(&bin, &["-e", "1"])).collect();
        if v.is_empty() {
            return Err(format!("`{} -e 1` failed", bin.display()));
        }
        v.sort_unstable();
        Ok((bin, v[v.len() / 2], v[0], v.len()))
    });

    // --- report -------------------------------------------------------------------------------
    println!();
    println!(
        "Back benchmark{} — best of {} run(s); ns per iteration (fib: per call)",
        if o.quick { " (--quick)" } else { "" },
        s.reps
    );
    println!(
        "sizes: Back & gforth: loop {}, fib {} ({} calls), countdown {};  python3: loop {}, \
         fib {} ({} calls), countdown {} (scaled down, normalised per iteration/call)",
        s.loop_n,
        s.fib_n,
        fib_calls_n,
        s.while_n,
        s.py_loop_n,
        s.py_fib_n,
        fib_calls(s.py_fib_n),
        s.py_while_n
    );
    let ms = |d: Option<Duration>| d.map_or("-".to_string(), |d| format!("{:.1} ms", ms_f(d)));
    println!(
        "start-up subtracted: gforth-fast -e bye {}, python3 -c pass {}; Back times only the run \
         (machine set-up + submit of `1 pop`: {:.3} ms{})",
        ms(gf_startup),
        ms(py_startup),
        ms_f(setup.0),
        if setup.1 { "" } else { ", FAILED" }
    );
    println!();
    println!(
        "{:<30} {:>10} {:>12} {:>10} {:>13} {:>13}",
        "program", "Back", "gforth-fast", "python3", "Back/gforth", "python3/Back"
    );
    let mut gate_failed = false;
    for i in 0..3 {
        let b = back[i].as_ref().map(|(r, u)| r.best.as_secs_f64() * 1e9 / *u as f64);
        // A run too short to stand out from start-up noise measures nothing.
        let ratio = b.zip(gf[i].filter(|g| *g > 0.0)).map(|(b, g)| b / g);
        let verdict = match ratio {
            Some(r) if r <= GATE => format!("{r:.2} PASS"),
            Some(r) => {
                // §10 gates the counted loop and fib; the countdown is reported alongside.
                if i < 2 {
                    gate_failed = true;
                }
                format!("{r:.2} FAIL")
            }
            None => "-".into(),
        };
        let pyr = b.zip(py[i].filter(|p| *p > 0.0)).map(|(b, p)| format!("{:.1}x", p / b));
        println!(
            "{:<30} {:>10} {:>12} {:>10} {:>13} {:>13}",
            back_progs[i].0,
            fmt_opt(b),
            fmt_opt(gf[i]),
            fmt_opt(py[i]),
            verdict,
            pyr.unwrap_or_else(|| "-".into())
        );
    }
    println!(
        "(gate: Back/gforth ≤ {GATE:.1} for the counted loop and fib, §10; the countdown is \
         reported against the same bar; python3/Back goal ≥ 10x, not a gate)"
    );
    if o.quick {
        println!(
            "(--quick: the sizes are too small for gforth-fast and python3 to rise above their \
             start-up noise; their columns and the verdicts mean nothing here)"
        );
    }
    println!();
    println!("heap allocations during each Back run (§10: none per executed word in steady state):");
    for (i, r) in back.iter().enumerate() {
        if let Some((r, units)) = r {
            println!(
                "  {:<30} {:>8} allocs, ~{:>12} words ({:.1} words/iter), {:.2e} allocs/word  {}",
                back_progs[i].0,
                r.allocs,
                r.words,
                r.words as f64 / *units as f64,
                r.allocs as f64 / r.words.max(1) as f64,
                if (r.allocs as f64) < 1e-4 * r.words as f64 { "OK" } else { "ALLOCATES PER WORD" }
            );
        }
    }
    println!();
    match startup {
        Ok((bin, med, min, n)) => println!(
            "start-up: `back -e '1'` ({}): median {:.2} ms, min {:.2} ms over {n} runs (target < 20 ms: {})",
            bin.display(),
            ms_f(med),
            ms_f(min),
            if med < Duration::from_millis(20) { "PASS" } else { "FAIL" }
        ),
        Err(e) => println!("start-up: skipped ({e})"),
    }
    println!("total bench time: {:.1} s", t_all.elapsed().as_secs_f64());
    if o.strict && gate_failed {
        std::process::exit(1);
    }
}

fn ms_f(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
