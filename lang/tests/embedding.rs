//! The embedding API (§8): packs, duplicate names, native words as builtins, `Ctx::exec`,
//! variadic words, pending natives (`Ctx::wait`) in the VM and inside threads, several machines.

use back_lang::{
    builtins_with, core_builtins, CaptureOutput, Ctx, Registry, RegistryError, RuntimeError, Tick, Value, Vm, WordPack,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

struct TestPack {
    ready: Arc<AtomicBool>,
}

impl WordPack for TestPack {
    fn install(&self, reg: &mut Registry) -> Result<(), RegistryError> {
        reg.word("lf.double", "( n -- r )").doc("twice n").native(|c: &mut Ctx| {
            let x = c.pop_number()?;
            c.push_double(2.0 * x);
            Ok(())
        })?;
        let ready = self.ready.clone();
        // A pending native: it takes its argument only once the world is ready.
        reg.word("awaitReady", "( x -- x )").doc("waits for the host flag").native(move |c: &mut Ctx| {
            c.need(1)?;
            if ready.load(Ordering::SeqCst) {
                Ok(())
            } else {
                c.wait(1, None);
                Ok(())
            }
        })?;
        reg.word("twiceRun", "( c -- … )").doc("executes c twice via Ctx::exec").native(|c: &mut Ctx| {
            let v = c.pop()?;
            c.push(v.clone());
            c.push(Value::Int(2));
            if let Some(w) = c.builtins().lookup("replicateWord") {
                c.exec(Value::Word(w));
            }
            Ok(())
        })?;
        reg.word("sumArgs", "( endArgs n… -- s )").doc("adds the values above endArgs").native(|c: &mut Ctx| {
            let vals = c.pop_variadic()?;
            let s: f64 = vals.iter().filter_map(Value::as_f64).sum();
            c.push_double(s);
            Ok::<(), RuntimeError>(())
        })?;
        reg.source("testpack", "( lf.double lf.double ) \"four times\" \"quad\" define");
        Ok(())
    }
}

fn machine(ready: Arc<AtomicBool>) -> (Vm, CaptureOutput) {
    let b = builtins_with(&[("test", &TestPack { ready })]).expect("registers");
    let mut vm = Vm::new(b, "m");
    let out = CaptureOutput::default();
    vm.set_output(Box::new(out.clone()));
    vm.load_pack_sources().expect("pack sources");
    (vm, out)
}

fn stack(vm: &Vm) -> Vec<String> {
    vm.data_stack().iter().map(|v| v.repr()).collect()
}

#[test]
fn duplicate_names_are_rejected() {
    struct Dup;
    impl WordPack for Dup {
        fn install(&self, reg: &mut Registry) -> Result<(), RegistryError> {
            reg.word("dup", "( -- )").native(|_: &mut Ctx| Ok(()))
        }
    }
    let e = builtins_with(&[("dup", &Dup)]).err().expect("duplicate");
    assert_eq!(e.0, "duplicate word name `dup`");
    let ready = Arc::new(AtomicBool::new(true));
    let a = TestPack { ready: ready.clone() };
    let b = TestPack { ready };
    assert!(builtins_with(&[("a", &a), ("b", &b)]).is_err());
    struct BadName;
    impl WordPack for BadName {
        fn install(&self, reg: &mut Registry) -> Result<(), RegistryError> {
            reg.word("12", "( -- )").native(|_: &mut Ctx| Ok(()))
        }
    }
    assert!(builtins_with(&[("bad", &BadName)]).is_err());
}

#[test]
fn every_core_row_is_registered_once() {
    let b = core_builtins();
    let names = b.all_names();
    let mut sorted = names.clone();
    sorted.dedup();
    assert_eq!(names.len(), sorted.len());
    for w in ["+", "plus", "'", "slide", "[", "oSB", "endArgs", "sendProgram", "eePoseRPYOnQ", "import"] {
        assert!(b.lookup(w).is_some(), "{w}");
    }
}

#[test]
fn pack_words_are_builtins() {
    let (mut vm, out) = machine(Arc::new(AtomicBool::new(true)));
    vm.run("<t>", "3 lf.double 1 quad ( lf.double ) help").expect("runs");
    assert_eq!(stack(&vm), ["6.0", "4.0"]);
    assert_eq!(out.text(), "lf.double ( n -- r ): twice n\n");
    let e = vm.run("<t>", "1 \"lf_x\" store 2 \"quad\" store").err();
    assert!(e.is_none(), "pack sources are ordinary variables");
    let e = vm.run("<t>", "clearData 1 \"awaitReady\" store").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.starts_with("error: cannot redefine builtin `awaitReady`"), "{e}");
    let e = vm.run("<t>", "clearData lf.doubel").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.contains("help: did you mean `lf.double`?"), "{e}");
}

#[test]
fn exec_and_variadic_words() {
    let (mut vm, _) = machine(Arc::new(AtomicBool::new(true)));
    vm.run("<t>", "( 7 ) twiceRun endArgs 1 2 3 sumArgs").expect("runs");
    assert_eq!(stack(&vm), ["7", "7", "6.0"]);
    let e = vm.run("<t>", "clearData 1 2 sumArgs 5").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.starts_with("error: `sumArgs` found no `endArgs` on the stack"), "{e}");
    assert_eq!(stack(&vm), ["1", "2"]);
    // The restore rule kept the call stack: the rest of the program runs on resume.
    vm.run("<t>", "").expect("resumes");
    assert_eq!(stack(&vm), ["1", "2", "5"]);
}

#[test]
fn a_pending_native_polls_until_the_world_is_ready() {
    let ready = Arc::new(AtomicBool::new(false));
    let (mut vm, out) = machine(ready.clone());
    vm.submit("<t>", "5 awaitReady \"moved\" print").expect("compiles");
    assert!(matches!(vm.tick(), Tick::Yielded));
    assert!(matches!(vm.tick(), Tick::Yielded));
    // A new line runs on top of the pending word.
    vm.submit("<t2>", "\"typed\" print").expect("compiles");
    assert!(matches!(vm.tick(), Tick::Yielded));
    assert_eq!(out.text(), "typed\n");
    // The pending word keeps its argument out of the way of the new line.
    assert!(stack(&vm).is_empty());
    // An interrupt pauses before it; resuming polls again.
    vm.interrupt_handle().store(true, Ordering::Relaxed);
    assert!(matches!(vm.tick(), Tick::Interrupted));
    ready.store(true, Ordering::SeqCst);
    vm.submit("<t3>", "").expect("resumes");
    assert!(matches!(vm.tick(), Tick::Idle));
    assert_eq!(out.text(), "typed\nmoved\n");
    assert_eq!(stack(&vm), ["5"]);
}

#[test]
fn clear_stacks_throws_a_pending_native_away() {
    let ready = Arc::new(AtomicBool::new(false));
    let (mut vm, out) = machine(ready);
    vm.submit("<t>", "5 awaitReady \"moved\" print").expect("compiles");
    assert!(matches!(vm.tick(), Tick::Yielded));
    vm.submit("<t2>", "clearStacks").expect("compiles");
    assert!(matches!(vm.tick(), Tick::Idle));
    assert_eq!(out.text(), "");
    assert!(vm.is_idle());
}

#[test]
fn a_pending_native_inside_a_thread_stays_as_its_next_item() {
    let ready = Arc::new(AtomicBool::new(false));
    let (mut vm, _) = machine(ready.clone());
    vm.run("<t>", "{ 5 |B awaitReady 1 + } slip").expect("runs");
    assert_eq!(stack(&vm), ["{ |B 5 awaitReady 1 + }"]);
    ready.store(true, Ordering::SeqCst);
    vm.run("<t>", "slip slip slip slip").expect("runs");
    assert_eq!(stack(&vm), ["{ 6 |B }"]);
}

#[test]
fn waits_report_their_deadline() {
    let mut vm = Vm::new(core_builtins(), "w");
    vm.submit("<t>", "now 100 + waitUntil").expect("compiles");
    match vm.tick() {
        Tick::Waiting(t) => assert!(t > vm.now() + 99.0),
        other => panic!("expected Waiting, got {other:?}"),
    }
    assert_eq!(vm.call_stack_display().len(), 2, "the wait shows as `t waitUntil`");
}

#[test]
fn deep_recursion_and_huge_lists_are_errors_not_crashes() {
    let mut vm = Vm::new(core_builtins(), "d");
    let e = vm.run("<t>", "( r 1 ) \"r\" store r").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.starts_with("error: call stack overflow (more than 100000 nested calls)"));
    // A line typed on the full call stack still runs, so the machine can be recovered.
    vm.run("<t>", "clearStacks 7").expect("runs");
    assert!(vm.is_idle());
    assert!(vm.data_stack().is_empty());
    vm.run("<t>", "7").expect("runs");
    assert_eq!(stack(&vm), ["7"]);
    let mut vm = Vm::new(core_builtins(), "d");
    let e = vm.run("<t>", "( 1 ) 20000000 replicateWord").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.starts_with("error: data stack overflow (more than 10000000 values)"), "{e}");
    let mut vm = Vm::new(core_builtins(), "d");
    let e = vm.run("<t>", "( ) ( [ swap ] ) 1001 replicateWord").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.starts_with("error: `]` result is too large"), "{e}");
    let mut vm = Vm::new(core_builtins(), "d");
    let e = vm.run("<t>", "\"ab\" ( dup + ) 30 replicateWord").err().map(|e| e.render()).unwrap_or_default();
    assert!(e.starts_with("error: `+` result is too large"), "{e}");
}

#[test]
fn huge_texts_are_refused_before_they_are_built() {
    let mut vm = Vm::new(core_builtins(), "t");
    let mut limits = vm.limits();
    limits.string_len = 1 << 20;
    vm.set_limits(limits);
    vm.set_output(Box::new(std::io::sink()));
    let setup = "\"x\" ( dup + ) 16 replicateWord \"s\" store [ ( s ) 100 replicateWord ] \"L\" store";
    vm.run("<t>", setup).expect("setup");
    for (prog, word) in [("' L deref \"\" swap +", "+"), ("' L deref repr", "repr"), ("' L deref print", "print")] {
        let e = vm.run("<t>", prog).err().map(|e| e.render()).unwrap_or_default();
        assert!(e.starts_with(&format!("error: `{word}` result is too large")), "{prog}: {e}");
        vm.clear_stacks();
    }
    // A type error names a huge value by a short prefix of its repr.
    let e = vm.run("<t>", "' L deref 1 -").err().map(|e| e.render()).unwrap_or_default();
    let first = e.lines().next().unwrap_or("");
    assert!(first.len() < 200, "{first}");
    assert!(first.contains('…'), "{first}");
}
