//! Shared helpers of the integration tests: run a program on a fresh machine the way §11 of the
//! language spec describes, compare with the spec's expected column and render a transcript.
#![allow(dead_code)]

use back_lang::{core_builtins, Builtins, CaptureOutput, Tick, Vm};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What one conformance program did.
#[derive(Debug, Default)]
pub struct Outcome {
    pub out: Vec<String>,
    /// Rendered errors (compile and runtime) of the last submission.
    pub errors: Vec<String>,
    pub paused: bool,
    pub stack: Vec<String>,
    pub interrupted: bool,
}

pub fn builtins() -> Arc<Builtins> {
    thread_local! {
        static B: Arc<Builtins> = core_builtins();
    }
    B.with(|b| b.clone())
}

/// Ticks until idle or paused, sleeping through waits; gives up after `limit`.
pub fn run_until_idle(vm: &mut Vm, errors: &mut Vec<String>, limit: Duration) -> bool {
    let start = Instant::now();
    loop {
        if start.elapsed() > limit {
            errors.push("harness: timed out".into());
            return false;
        }
        for e in vm.deliver_mail() {
            errors.push(e.render());
        }
        match vm.tick() {
            Tick::Idle | Tick::Paused if vm.has_mail() => {}
            Tick::Idle | Tick::Paused => return true,
            Tick::Interrupted => return true,
            Tick::Yielded | Tick::Budget => {}
            Tick::Waiting(t) => {
                let dt = (t - vm.now()).clamp(0.0, 0.02);
                std::thread::sleep(Duration::from_secs_f64(dt));
            }
            Tick::Error(e) => {
                errors.push(e.render());
                return true;
            }
        }
    }
}

/// Runs `program` (submissions separated by ` ⏎ `; `⟨nl⟩` and `⟨tab⟩` stand for LF and TAB) on a
/// fresh machine. An `Incomplete` submission is joined to the next one with a newline (the REPL).
pub fn run_program(program: &str, setup: impl FnOnce(&mut Vm)) -> Outcome {
    let mut vm = Vm::new(builtins(), "main");
    let out = CaptureOutput::default();
    vm.set_output(Box::new(out.clone()));
    setup(&mut vm);
    let program = program.replace("⟨nl⟩", "\n").replace("⟨tab⟩", "\t");
    let mut subs: Vec<String> = program.split('⏎').map(|s| s.trim_matches(' ').to_string()).collect();
    let mut outcome = Outcome::default();
    let mut i = 0;
    let mut pending = String::new();
    while i < subs.len() {
        let text = if pending.is_empty() { std::mem::take(&mut subs[i]) } else { format!("{pending}\n{}", subs[i]) };
        pending.clear();
        outcome.errors.clear();
        let name = format!("<repl{}>", i + 1);
        match vm.submit(&name, &text) {
            Err(e) if e.is_incomplete() && i + 1 < subs.len() => pending = text,
            Err(e) => outcome.errors.push(e.render()),
            Ok(()) => {
                run_until_idle(&mut vm, &mut outcome.errors, Duration::from_secs(20));
            }
        }
        i += 1;
    }
    vm.flush();
    outcome.out = out.text().lines().map(str::to_string).collect();
    outcome.paused = vm.is_paused();
    outcome.stack = vm.data_stack().iter().map(|v| v.repr()).collect();
    outcome
}

/// Backquoted items of a spec cell: `` `a` `b` `` → ["a", "b"].
fn backquoted(s: &str) -> Vec<String> {
    let mut items = vec![];
    let mut rest = s;
    while let Some(a) = rest.find('`') {
        let Some(b) = rest[a + 1..].find('`') else {
            break;
        };
        items.push(rest[a + 1..a + 1 + b].to_string());
        rest = &rest[a + 2 + b..];
    }
    items
}

/// Drops trailing remarks in parentheses that are outside backquotes: "`1` (roll is about z)".
fn strip_remark(s: &str) -> &str {
    let t = s.trim();
    if t.ends_with(')') {
        let mut depth_bq = false;
        for (i, c) in t.char_indices() {
            if c == '`' {
                depth_bq = !depth_bq;
            }
            if c == '(' && !depth_bq && t[..i].trim_end().ends_with(['`', '∅']) {
                return t[..i].trim_end();
            }
        }
    }
    t
}

/// `msg` matches the pattern, where `…` stands for any text.
fn matches_pattern(pattern: &str, msg: &str) -> bool {
    let parts: Vec<&str> = pattern.split('…').collect();
    if parts.len() == 1 {
        return pattern == msg;
    }
    let mut rest = msg;
    for (i, p) in parts.iter().enumerate() {
        if i == 0 {
            if !rest.starts_with(p) {
                return false;
            }
            rest = &rest[p.len()..];
        } else if i == parts.len() - 1 {
            return rest.ends_with(p);
        } else if let Some(k) = rest.find(p) {
            rest = &rest[k + p.len()..];
        } else {
            return false;
        }
    }
    true
}

/// Checks an outcome against the spec's expected column (`out … ; error: … ; paused ; stack`).
pub fn check(want: &str, got: &Outcome) -> Result<(), String> {
    let want = strip_remark(want);
    let mut want_out: Vec<String> = vec![];
    let mut want_err: Option<String> = None;
    let mut want_paused = false;
    let mut want_stack: Vec<String> = vec![];
    for part in want.split(" ; ") {
        let part = strip_remark(part);
        if let Some(o) = part.strip_prefix("out ") {
            want_out = backquoted(o);
        } else if part.starts_with("error:") || part.starts_with("syntax error:") {
            want_err = Some(part.to_string());
        } else if part == "paused" {
            want_paused = true;
        } else if part == "∅" {
            want_stack.clear();
        } else {
            want_stack = backquoted(part);
        }
    }
    let mut problems = vec![];
    let out_ok = got.out.len() == want_out.len() && got.out.iter().zip(&want_out).all(|(g, w)| matches_pattern(w, g));
    if !out_ok {
        problems.push(format!("output: want {want_out:?}, got {:?}", got.out));
    }
    let first_lines: Vec<&str> = got.errors.iter().map(|e| e.lines().next().unwrap_or("")).collect();
    match &want_err {
        Some(w) => {
            if first_lines.len() != 1 || !matches_pattern(w, first_lines[0]) {
                problems.push(format!("error: want {w:?}, got {first_lines:?}"));
            }
        }
        None => {
            if !first_lines.is_empty() {
                problems.push(format!("unexpected error: {first_lines:?}"));
            }
        }
    }
    if got.paused != want_paused {
        problems.push(format!("paused: want {want_paused}, got {}", got.paused));
    }
    if got.stack != want_stack {
        problems.push(format!("stack: want {want_stack:?}, got {:?}", got.stack));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("\n   "))
    }
}

/// The transcript of one case, as stored in the insta snapshots.
pub fn transcript(program: &str, got: &Outcome) -> String {
    let mut s = format!(">>> {program}\n");
    for l in &got.out {
        s.push_str(&format!("out: {l}\n"));
    }
    for e in &got.errors {
        for l in e.lines() {
            s.push_str(&format!("  | {l}\n"));
        }
    }
    if got.paused {
        s.push_str("paused\n");
    }
    if got.stack.is_empty() {
        s.push_str("stack: ∅\n");
    } else {
        s.push_str(&format!("stack: {}\n", got.stack.join(" ┆ ")));
    }
    s
}

/// `(section, kind, program, want)` rows of a cases file.
pub fn read_rows(text: &str) -> Vec<(String, String, String, String)> {
    let mut rows = vec![];
    let mut section = String::new();
    let mut pending: Option<(String, String)> = None;
    for line in text.lines() {
        if let Some(s) = line.strip_prefix("## ") {
            section = s.to_string();
        } else if let Some(w) = line.strip_prefix("want: ") {
            if let Some((kind, prog)) = pending.take() {
                rows.push((section.clone(), kind, prog, w.to_string()));
            }
        } else if let Some((kind, prog)) = line.split_once(": ") {
            if matches!(kind, "prog" | "files" | "skip") {
                pending = Some((kind.to_string(), prog.to_string()));
            }
        }
    }
    rows
}

/// A process's output as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// An empty scratch folder for one test (the process id keeps test binaries apart).
pub fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("back-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}
