//! The run procedure of the `run_program` fuzz target, shared by the target itself
//! (`fuzz/fuzz_targets/run_program.rs`) and by the regression test that replays saved crashes
//! (`lang/tests/fuzz_regressions.rs`), so both always do the same thing.

use back_lang::{Builtins, Limits, ManualClock, Tick, Value, Vm};
use std::collections::HashSet;
use std::rc::Rc;
use std::sync::Arc;

/// Words per tick.
const BUDGET: u64 = 2000;
/// Ticks per submission.
const TICKS: usize = 20;
/// Seconds the manual clock moves on after each tick (short waits finish, none sleeps).
const TICK_SECONDS: f64 = 0.05;

/// Inputs that could reach the file system (`fileOpenOutput`, `import`, …) are skipped.
pub fn allowed(data: &[u8]) -> bool {
    let has = |needle: &[u8]| data.windows(needle.len()).any(|w| w == needle);
    !has(b"file") && !has(b"import")
}

/// §5.4 says no value may go past a limit: checks a value and everything inside it (each shared
/// compound or thread once), panicking on a String, compound or nesting that is too large.
pub fn check_limits(v: &Value, limits: &Limits, seen: &mut HashSet<usize>) {
    match v {
        Value::Str(s) => {
            assert!(
                s.len() <= limits.string_len,
                "a String of {} bytes is past the limit of {}",
                s.len(),
                limits.string_len
            )
        }
        Value::Compound(c) => {
            if !seen.insert(Rc::as_ptr(c) as usize) {
                return;
            }
            assert!(
                c.elems.len() <= limits.compound_len,
                "a compound of {} elements is past the limit of {}",
                c.elems.len(),
                limits.compound_len
            );
            assert!(
                v.nesting() <= limits.nesting,
                "a compound nested {} deep is past the limit of {}",
                v.nesting(),
                limits.nesting
            );
            for e in &c.elems {
                check_limits(e, limits, seen);
            }
        }
        Value::Thread(t) => {
            if !seen.insert(Rc::as_ptr(t) as usize) {
                return;
            }
            assert!(
                v.nesting() <= limits.nesting,
                "a thread nested {} deep is past the limit of {}",
                v.nesting(),
                limits.nesting
            );
            for e in t.data.iter().chain(t.code.iter()) {
                check_limits(e, limits, seen);
            }
        }
        _ => {}
    }
}

/// The fuzz target's run: up to three submissions split at the byte 0x01, each ticked at most
/// `TICKS` times with a budget of `BUDGET` words.
pub fn run(builtins: &Arc<Builtins>, data: &[u8]) {
    run_prepared(builtins, data, |_| {});
}

/// [`run`] on a machine that `prepare` set up first (the `run_stdlib` target loads the library).
#[allow(dead_code)]
pub fn run_prepared(builtins: &Arc<Builtins>, data: &[u8], prepare: impl FnOnce(&mut Vm)) {
    if !allowed(data) {
        return;
    }
    let mut vm = Vm::new(builtins.clone(), "fuzz");
    prepare(&mut vm);
    vm.set_output(Box::new(std::io::sink()));
    let clock = ManualClock::default();
    vm.set_clock(Box::new(clock.clone()));
    vm.set_limits(Limits {
        call_depth: 2000,
        data_stack: 100_000,
        compound_len: 100_000,
        // Small, so that words whose work grows with their output (`printStacks` in a loop)
        // stay far inside libFuzzer's per-input timeout.
        string_len: 1 << 12,
        ..Limits::default()
    });
    vm.set_budget(BUDGET);
    for chunk in data.splitn(3, |&b| b == 0x01) {
        let text = String::from_utf8_lossy(chunk);
        if vm.submit("<fuzz>", &text).is_err() {
            continue;
        }
        for _ in 0..TICKS {
            // Programs sent to "fuzz" with sendProgram arrive here.
            let _ = vm.deliver_mail();
            let t = vm.tick();
            clock.0.set(clock.0.get() + TICK_SECONDS);
            match t {
                Tick::Yielded | Tick::Budget | Tick::Waiting(_) => {}
                Tick::Idle | Tick::Paused | Tick::Interrupted | Tick::Error(_) => break,
            }
        }
    }
    // What is left keeps to the limits, and printing it must not panic either (`short_repr`,
    // as error messages do: a full `repr` of a value near the limits can be gigabytes).
    let limits = vm.limits();
    let mut seen = HashSet::new();
    for v in vm.data_stack() {
        check_limits(v, &limits, &mut seen);
        let _ = v.short_repr();
    }
    for name in vm.variable_names() {
        if let Some(v) = vm.variable(name) {
            check_limits(v, &limits, &mut seen);
        }
    }
    for v in vm.call_stack_display() {
        let _ = v.short_repr();
    }
}
