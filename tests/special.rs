//! The §11 rows that need more than one fresh machine run to completion: step mode, host
//! interrupts, submissions during a wait, several machines, and files in a scratch directory.

mod common;

use back_lang::{CaptureOutput, Host, HostEvent, Tick, Vm};
use common::{builtins, check, read_rows, run_program, transcript};
use std::time::Duration;

fn stack(vm: &Vm) -> Vec<String> {
    vm.data_stack().iter().map(|v| v.repr()).collect()
}

/// A fresh machine whose output is kept.
fn captured() -> (Vm, CaptureOutput) {
    let mut vm = Vm::new(builtins(), "main");
    let out = CaptureOutput::default();
    vm.set_output(Box::new(out.clone()));
    (vm, out)
}

/// Submits `text` and ticks until idle or paused.
fn submit_run(vm: &mut Vm, text: &str) {
    vm.submit("<repl>", text).expect("compiles");
    let mut errs = vec![];
    common::run_until_idle(vm, &mut errs, Duration::from_secs(10));
}

#[test]
fn step_mode_runs_one_word_per_enter() {
    // executionModeStep 1 2 + 3 ⏎ ⏎ ⏎ ⏎
    let mut vm = Vm::new(builtins(), "main");
    let want: [&[&str]; 5] = [&[], &["1"], &["1", "2"], &["3"], &["3", "3"]];
    submit_run(&mut vm, "executionModeStep 1 2 + 3");
    for (i, w) in want.iter().enumerate() {
        if i > 0 {
            submit_run(&mut vm, "");
        }
        assert!(vm.is_paused(), "step {i} should pause");
        assert_eq!(stack(&vm), w.to_vec(), "after submission {i}");
    }
}

#[test]
fn step_mode_ends_with_execution_mode_instant() {
    // executionModeStep 1 executionModeInstant 2 3 ⏎ ⏎ → paused ∅ / paused 1 / 1 2 3
    let mut vm = Vm::new(builtins(), "main");
    submit_run(&mut vm, "executionModeStep 1 executionModeInstant 2 3");
    assert!(vm.is_paused());
    assert!(stack(&vm).is_empty());
    submit_run(&mut vm, "");
    assert!(vm.is_paused());
    assert_eq!(stack(&vm), ["1"]);
    submit_run(&mut vm, "");
    assert!(!vm.is_paused());
    assert_eq!(stack(&vm), ["1", "2", "3"]);
}

#[test]
fn host_interrupt_stops_while_collapsed_with_stacks_intact() {
    let mut vm = Vm::new(builtins(), "main");
    vm.submit("<repl1>", "7 8 ( 1 ) ( ) whileCollapsed").expect("compiles");
    let flag = vm.interrupt_handle();
    // Let it spin through a few ticks, then interrupt from "another thread" (the flag is atomic).
    for _ in 0..3 {
        assert!(matches!(vm.tick(), Tick::Budget));
    }
    flag.store(true, std::sync::atomic::Ordering::Relaxed);
    assert!(matches!(vm.tick(), Tick::Interrupted));
    assert!(vm.is_paused());
    assert_eq!(stack(&vm), ["7", "8"]);
    assert!(!vm.is_idle(), "the loop is still on the call stack");
    submit_run(&mut vm, "clearStacks");
    assert!(vm.is_idle());
    assert!(stack(&vm).is_empty());
}

#[test]
fn interrupt_stops_a_spin() {
    let mut vm = Vm::new(builtins(), "main");
    vm.submit("<repl1>", "1 1000 spinForSeconds 2").expect("compiles");
    let flag = vm.interrupt_handle();
    assert!(matches!(vm.tick(), Tick::Budget));
    flag.store(true, std::sync::atomic::Ordering::Relaxed);
    assert!(matches!(vm.tick(), Tick::Interrupted));
    assert_eq!(stack(&vm), ["1"]);
    // Resuming continues the same spin (its deadline kept); clearStacks throws it away.
    submit_run(&mut vm, "clearStacks");
    submit_run(&mut vm, "3");
    assert_eq!(stack(&vm), ["3"]);
}

/// Ticks until the first `Waiting`, so a submission can arrive during the wait.
fn run_to_wait(vm: &mut Vm) {
    for _ in 0..100 {
        if let Tick::Waiting(_) = vm.tick() {
            return;
        }
    }
    panic!("never waited");
}

#[test]
fn a_line_submitted_during_a_wait_runs_first() {
    // 0.5 waitForSeconds "done" print ⏎ "interrupt" print (during the wait) → out interrupt done
    let (mut vm, out) = captured();
    vm.submit("<repl1>", "0.5 waitForSeconds \"done\" print").expect("compiles");
    run_to_wait(&mut vm);
    submit_run(&mut vm, "\"interrupt\" print");
    assert_eq!(out.text(), "interrupt\ndone\n");
    assert!(vm.is_idle());
}

#[test]
fn clear_stacks_during_a_wait_throws_it_away() {
    let (mut vm, out) = captured();
    vm.submit("<repl1>", "0.5 waitForSeconds \"done\" print").expect("compiles");
    run_to_wait(&mut vm);
    submit_run(&mut vm, "clearStacks");
    std::thread::sleep(Duration::from_millis(600));
    assert!(matches!(vm.tick(), Tick::Idle));
    assert_eq!(out.text(), "");
    assert!(stack(&vm).is_empty());
}

#[test]
fn a_wait_keeps_its_deadline_across_an_interrupt() {
    let (mut vm, out) = captured();
    vm.submit("<repl1>", "0.2 waitForSeconds \"done\" print").expect("compiles");
    run_to_wait(&mut vm);
    vm.interrupt_handle().store(true, std::sync::atomic::Ordering::Relaxed);
    assert!(matches!(vm.tick(), Tick::Interrupted));
    std::thread::sleep(Duration::from_millis(250));
    // Resume: the deadline has passed meanwhile, so the wait finishes at once.
    vm.submit("<repl2>", "").expect("compiles");
    assert!(matches!(vm.tick(), Tick::Idle));
    assert_eq!(out.text(), "done\n");
}

#[test]
fn send_program_between_machines_of_one_host() {
    let mut host = Host::new(builtins());
    host.add_machine("left");
    host.add_machine("right");
    let left = host.machine("left").expect("left");
    left.submit("<repl1>", "\"1 2 +\" \"right\" sendProgram").expect("compiles");
    host.run_until_idle(100);
    let right = host.machine("right").expect("right");
    assert_eq!(stack(right), ["3"]);
    assert!(stack(host.machine("left").expect("left")).is_empty());
}

#[test]
fn mail_runs_on_top_of_a_running_program_and_resumes_a_paused_one() {
    let mut host = Host::new(builtins());
    host.add_machine("a");
    host.add_machine("b");
    host.machine("b").expect("b").submit("<repl1>", "1 pause 2").expect("compiles");
    host.run_until_idle(10);
    assert!(host.machine("b").expect("b").is_paused());
    host.machine("a").expect("a").submit("<repl1>", "\"10\" \"b\" sendProgram").expect("compiles");
    host.run_until_idle(100);
    assert_eq!(stack(host.machine("b").expect("b")), ["1", "10", "2"]);
}

#[test]
fn mail_that_does_not_compile_is_reported_by_the_receiver() {
    let mut host = Host::new(builtins());
    host.add_machine("a");
    host.add_machine("b");
    host.machine("a").expect("a").submit("<repl1>", "\"1 @\" \"b\" sendProgram 5").expect("compiles");
    let events = host.run_until_idle(100);
    let errs: Vec<String> = events
        .iter()
        .filter_map(|(m, e)| match e {
            HostEvent::MailError(err) => Some(format!("{m}: {}", err.render())),
            _ => None,
        })
        .collect();
    assert_eq!(errs.len(), 1);
    assert!(errs[0].starts_with("b: syntax error: invalid token `@`"), "{errs:?}");
    assert!(errs[0].contains("<from a>:1:3"), "{errs:?}");
    assert_eq!(stack(host.machine("a").expect("a")), ["5"]);
    assert!(stack(host.machine("b").expect("b")).is_empty());
}

#[test]
fn sending_to_yourself_is_allowed() {
    let got = run_program("\"1 2 +\" \"main\" sendProgram", |_| {});
    // A lone machine delivers its own mail when its host next ticks it.
    assert!(got.errors.is_empty(), "{:?}", got.errors);
    let mut vm = Vm::new(builtins(), "main");
    vm.submit("<repl1>", "\"1 2 +\" \"main\" sendProgram").expect("compiles");
    vm.run_until_idle().expect("runs");
    assert_eq!(stack(&vm), ["3"]);
}

/// The §11.12 rows, run in a scratch directory (this test binary owns its working directory).
#[test]
fn spec_file_rows_in_a_scratch_directory() {
    let dir = std::env::temp_dir().join(format!("back-spec-files-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    std::fs::write(dir.join("sq.back"), "( dup * ) \"sq\" store").expect("sq.back");
    std::env::set_current_dir(&dir).expect("cd");
    let mut failures = vec![];
    let mut body = String::new();
    for (section, kind, prog, want) in read_rows(include_str!("conformance/spec_rows.txt")) {
        if kind != "files" {
            continue;
        }
        let got = run_program(&prog, |vm| vm.set_base_dir(Some(dir.clone())));
        if let Err(e) = check(&want, &got) {
            failures.push(format!("[{section}] {prog}\n   want: {want}\n   {e}"));
        }
        body.push_str(&transcript(&prog, &got));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let body = body.replace(&dir.display().to_string(), "<scratch>");
    insta::assert_snapshot!("spec_11_12_files", body);
    let _ = std::fs::remove_dir_all(&dir);
}
