//! The virtual machine (§4): data stack, call stack of frames, ticks, pause/step/pacing, waits,
//! interrupts and the restore rule. It runs bytecode and never depends on the compiler: the
//! facade hands it a compile function for `eval`, `import` and submissions.

pub(crate) mod prims;
mod thread;

use crate::bytecode::{lower, FastOp, Op};
use crate::dictionary::{symbol_name, Builtins, Spelling, SymbolId};
use crate::error::{CompileError, RuntimeError, TraceEntry};
use crate::host::PostOffice;
use crate::pack::{Control, Ctx, Effect, Extensions, Undo, WordFailure};
use crate::span::{Location, Source};
use crate::value::{num_cmp, Compound, Value};
use std::cmp::Ordering;
use std::io::Write;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::Arc;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// Compiles a submission (source text) to its top-level compound.
pub type CompileFn = fn(&Builtins, Rc<Source>) -> Result<Rc<Compound>, CompileError>;

/// The machine's clock, in seconds (§4.7).
pub trait Clock {
    fn now(&self) -> f64;
}

/// Unix time read once at start-up, then advanced by a monotonic clock.
pub struct SystemClock {
    start_unix: f64,
    start: Instant,
}

impl Default for SystemClock {
    fn default() -> Self {
        let start_unix = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0);
        SystemClock { start_unix, start: Instant::now() }
    }
}

impl Clock for SystemClock {
    fn now(&self) -> f64 {
        self.start_unix + self.start.elapsed().as_secs_f64()
    }
}

/// A clock the host sets by hand (simulators, tests).
#[derive(Clone, Default)]
pub struct ManualClock(pub Rc<std::cell::Cell<f64>>);

impl Clock for ManualClock {
    fn now(&self) -> f64 {
        self.0.get()
    }
}

/// Limits of §5.4; the embedding API may change them.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub call_depth: usize,
    pub data_stack: usize,
    pub nesting: u32,
    pub string_len: usize,
    pub compound_len: usize,
    pub symbol_hops: usize,
    /// Words per tick.
    pub budget: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            call_depth: 100_000,
            data_stack: 10_000_000,
            nesting: 1000,
            string_len: 256 << 20,
            compound_len: 10_000_000,
            symbol_hops: 1000,
            budget: 100_000,
        }
    }
}

/// How a tick ended (§4.5).
#[derive(Clone, Debug)]
pub enum Tick {
    Idle,
    Paused,
    Yielded,
    Waiting(f64),
    Budget,
    Interrupted,
    Error(RuntimeError),
}

/// Everything of a machine except its two stacks: what natives reach through `Ctx`.
pub struct Machine {
    pub(crate) name: String,
    pub(crate) vars: Vec<Option<Value>>,
    pub(crate) paused: bool,
    pub(crate) step_mode: bool,
    pub(crate) one_per_tick: bool,
    /// Something needs looking at after the current word (pause, tick end, step, pacing).
    pub(crate) attention: bool,
    pub(crate) pause_req: bool,
    /// A spin saw the interrupt flag.
    pub(crate) interrupted: bool,
    /// The current word ends the tick: `Some(None)` yields, `Some(Some(t))` waits for t.
    pub(crate) tick_end: Option<Option<f64>>,
    pub(crate) rng: u64,
    pub(crate) clock: Box<dyn Clock>,
    pub(crate) out: Box<dyn Write>,
    pub(crate) post: Arc<PostOffice>,
    pub(crate) interrupt: Arc<AtomicBool>,
    pub(crate) limits: Limits,
    pub(crate) ext: Extensions,
    pub(crate) compile: CompileFn,
    /// The directory `import` searches first for `-e`, REPL and `eval` text.
    pub(crate) base_dir: Option<PathBuf>,
    pub(crate) library: &'static [(&'static str, &'static str)],
    pub(crate) eval_count: u64,
}

impl Machine {
    pub(crate) fn var(&self, s: SymbolId) -> Option<&Value> {
        self.vars.get(s.0 as usize).and_then(Option::as_ref)
    }

    pub(crate) fn set_var(&mut self, s: SymbolId, v: Value) {
        let i = s.0 as usize;
        if i >= self.vars.len() {
            self.vars.resize(i + 1, None);
        }
        self.vars[i] = Some(v);
    }

    /// Resolves a symbol one hop (§4.3): the variable's value, else the builtin of that name.
    pub(crate) fn resolve(&self, b: &Builtins, s: SymbolId) -> Result<Value, RuntimeError> {
        if let Some(v) = self.var(s) {
            return Ok(v.clone());
        }
        match b.lookup(symbol_name(s)) {
            Some(w) => Ok(Value::Word(w)),
            None => Err(unknown_word_error(b, self, symbol_name(s))),
        }
    }

    /// One more hop of a symbol chain that started at `first`: an error at the hop limit.
    pub(crate) fn count_hop(&self, hops: &mut usize, first: SymbolId) -> Result<(), RuntimeError> {
        *hops += 1;
        if *hops >= self.limits.symbol_hops {
            return Err(RuntimeError::new(format!("symbol `{}` leads to a cycle of symbols", symbol_name(first))));
        }
        Ok(())
    }

    pub(crate) fn end_tick(&mut self, deadline: Option<f64>) {
        self.tick_end = Some(deadline);
        self.attention = true;
    }

    pub(crate) fn request_pause(&mut self) {
        self.pause_req = true;
        self.attention = true;
    }

    pub(crate) fn refresh_attention(&mut self) {
        self.attention =
            self.step_mode || self.one_per_tick || self.pause_req || self.tick_end.is_some() || self.interrupted;
    }
}

/// One call-stack entry: a compiled body, or a native loop with a small state (§10).
pub(crate) enum Frame {
    /// A compiled body; `repeat` more runs follow this one (`replicateWord` of a compound).
    Code {
        comp: Rc<Compound>,
        ip: u32,
        repeat: u64,
        label: Option<SymbolId>,
        site: Option<Location>,
        top: bool,
        /// An `accumulate`: its display repeats X(f) (§7.3).
        fold: bool,
        /// `label` is not a call by name but the word whose body goes on here after a tail call
        /// (an `ift` branch at the end of a word): traces leave it out; `wordError` blames it.
        inherited: bool,
    },
    Replicate {
        x: Value,
        left: i64,
        site: Option<Location>,
    },
    /// `while`/`whileCollapsed`: runs the ops of `cond` (or of `body` when `in_body`) at `ip`
    /// itself, so a turn of the loop pushes no frame.
    While {
        cond: Rc<Compound>,
        body: Rc<Compound>,
        collapsed: bool,
        in_body: bool,
        ip: u32,
        site: Option<Location>,
    },
    Map {
        list: Rc<Compound>,
        next: u32,
        f: Value,
        site: Option<Location>,
    },
    Filter {
        list: Rc<Compound>,
        next: u32,
        p: Value,
        checking: bool,
        site: Option<Location>,
    },
    Time {
        t0: f64,
    },
    Pending {
        word: &'static Spelling,
        args: Box<[Value]>,
        spin: bool,
        site: Option<Location>,
    },
    /// `catch`: the data stack as it was when the protected value started; a runtime error
    /// above this frame unwinds to it and restores that stack.
    Catch {
        saved: Box<[Value]>,
        site: Option<Location>,
    },
}

impl Frame {
    /// The body this frame is running, its next op, and whether the frame ends with that body
    /// (so that its last op is a tail position).
    fn code(&self) -> Option<(&Rc<Compound>, u32, bool)> {
        match self {
            Frame::Code { comp, ip, repeat, .. } => Some((comp, *ip, *repeat == 0)),
            Frame::While { cond, body, in_body, ip, .. } => Some((if *in_body { body } else { cond }, *ip, false)),
            _ => None,
        }
    }

    fn set_ip(&mut self, next: u32) {
        if let Frame::Code { ip, .. } | Frame::While { ip, .. } = self {
            *ip = next;
        }
    }

    /// For a `while` frame: the chunks of its condition and body, and whether it never yields.
    fn while_parts(&self) -> Option<(&crate::bytecode::Chunk, &crate::bytecode::Chunk, bool)> {
        match self {
            Frame::While { cond, body, collapsed, .. } => Some((cond.chunk.get()?, body.chunk.get()?, *collapsed)),
            _ => None,
        }
    }

    /// Writes back what the fast path of `tick` kept in locals: a while's phase, a repeat count.
    fn set_loop_state(&mut self, in_body_now: bool, repeat_now: u64) {
        match self {
            Frame::While { in_body, .. } => *in_body = in_body_now,
            Frame::Code { repeat, .. } => *repeat = repeat_now,
            _ => {}
        }
    }
}

/// A Back machine.
pub struct Vm {
    pub(crate) data: Vec<Value>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) m: Machine,
    pub(crate) builtins: Arc<Builtins>,
    /// The frame of the op being run when the tail rule already removed it (§4.4).
    held: Option<Frame>,
    /// Index in `frames` of the frame whose op is running (`usize::MAX`: `held`), and the op.
    cur_frame: usize,
    cur_ip: usize,
}

impl Vm {
    /// A machine with its own post office (sending to itself works).
    pub fn with_compiler(builtins: Arc<Builtins>, name: &str, compile: CompileFn, post: Arc<PostOffice>) -> Vm {
        post.register(name);
        Vm {
            data: Vec::with_capacity(256),
            frames: Vec::with_capacity(64),
            m: Machine {
                name: name.to_string(),
                vars: Vec::new(),
                paused: false,
                step_mode: false,
                one_per_tick: false,
                attention: false,
                pause_req: false,
                interrupted: false,
                tick_end: None,
                rng: 0,
                clock: Box::new(SystemClock::default()),
                out: Box::new(std::io::stdout()),
                post,
                interrupt: Arc::new(AtomicBool::new(false)),
                limits: Limits::default(),
                ext: Extensions::default(),
                compile,
                base_dir: None,
                library: &[],
                eval_count: 0,
            },
            builtins,
            held: None,
            cur_frame: usize::MAX,
            cur_ip: 0,
        }
    }

    pub fn name(&self) -> &str {
        &self.m.name
    }

    pub fn builtins(&self) -> &Arc<Builtins> {
        &self.builtins
    }

    /// The data stack, bottom first.
    pub fn data_stack(&self) -> &[Value] {
        &self.data
    }

    pub fn is_paused(&self) -> bool {
        self.m.paused
    }

    /// True when the call stack is empty.
    pub fn is_idle(&self) -> bool {
        self.frames.is_empty()
    }

    /// Elements still to run, next first (what `printStacks` shows after `call:`).
    pub fn call_stack_len(&self) -> usize {
        self.call_stack_display().len()
    }

    pub fn interrupt_handle(&self) -> Arc<AtomicBool> {
        self.m.interrupt.clone()
    }

    pub fn set_output(&mut self, out: Box<dyn Write>) {
        self.m.out = out;
    }

    /// Puts `out` in place of the machine's output and hands back the old one (a host wraps
    /// it, e.g. to copy console lines elsewhere).
    pub fn replace_output(&mut self, out: Box<dyn Write>) -> Box<dyn Write> {
        std::mem::replace(&mut self.m.out, out)
    }

    pub fn set_clock(&mut self, clock: Box<dyn Clock>) {
        self.m.clock = clock;
    }

    pub fn now(&self) -> f64 {
        self.m.clock.now()
    }

    pub fn set_limits(&mut self, limits: Limits) {
        self.m.limits = limits;
    }

    pub fn limits(&self) -> Limits {
        self.m.limits
    }

    pub fn set_budget(&mut self, words: u64) {
        self.m.limits.budget = words.max(1);
    }

    pub fn extensions(&mut self) -> &mut Extensions {
        &mut self.m.ext
    }

    /// The directory `import` searches first for text that is not from a file.
    pub fn set_base_dir(&mut self, dir: Option<PathBuf>) {
        self.m.base_dir = dir;
    }

    /// The embedded library `import` searches last: `(file name, text)`.
    pub fn set_library(&mut self, files: &'static [(&'static str, &'static str)]) {
        self.m.library = files;
    }

    pub fn variable(&self, name: &str) -> Option<&Value> {
        self.m.var(crate::dictionary::intern(name))
    }

    /// Names of every variable that is set (for completion).
    pub fn variable_names(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = (0..self.m.vars.len())
            .filter(|&i| self.m.vars[i].is_some())
            .map(|i| symbol_name(SymbolId(i as u32)))
            .collect();
        v.sort_unstable();
        v
    }

    pub fn flush(&mut self) {
        let _ = self.m.out.flush();
    }

    /// Compiles `text` and puts its body on top of the call stack, resuming the machine (§4.2).
    /// On a compile error nothing changes.
    pub fn submit(&mut self, source_name: &str, text: &str) -> Result<(), CompileError> {
        let comp = (self.m.compile)(&self.builtins, Source::new(source_name, text))?;
        self.submit_compound(comp);
        Ok(())
    }

    /// Puts a compound on top of the call stack, as if its text had been submitted, and resumes
    /// the machine (`submit` does this with the compiled text; the test runner with each body).
    pub fn submit_compound(&mut self, comp: Rc<Compound>) {
        self.m.paused = false;
        // An empty submission only resumes (in step mode the next tick runs one word). A
        // submission always lands, even on a full call stack, so `clearStacks` can recover it.
        if comp.elems.is_empty() {
            return;
        }
        compiled(&self.builtins, &comp);
        self.frames.push(Frame::Code {
            comp,
            ip: 0,
            repeat: 0,
            label: None,
            site: None,
            top: true,
            fold: false,
            inherited: false,
        });
    }

    /// Submits every program waiting in this machine's mailbox (§8), under `<from SENDER>`.
    pub fn deliver_mail(&mut self) -> Vec<CompileError> {
        let mut errs = vec![];
        for mail in self.m.post.take(&self.m.name) {
            if let Err(e) = self.submit(&format!("<from {}>", mail.from), &mail.text) {
                errs.push(e);
            }
        }
        errs
    }

    /// True when programs from other machines wait in this machine's mailbox.
    pub fn has_mail(&self) -> bool {
        self.m.post.pending(&self.m.name)
    }

    /// Writes one line to the machine's output (a host's notices, such as `E-STOP`).
    pub fn print_line(&mut self, text: &str) {
        let _ = writeln!(self.m.out, "{text}");
        let _ = self.m.out.flush();
    }

    /// Pauses the machine between ticks (the e-stop of robots.md §5.2); submitting text or
    /// resuming continues it.
    pub fn pause(&mut self) {
        self.m.paused = true;
    }

    /// Throws away both stacks (and with them any wait).
    pub fn clear_stacks(&mut self) {
        self.data.clear();
        self.frames.clear();
    }

    /// Runs words until an outcome of §4.5.
    pub fn tick(&mut self) -> Tick {
        if self.m.paused {
            return Tick::Paused;
        }
        let mut budget = self.m.limits.budget;
        let mut until_check: u32 = 0;
        let t = loop {
            if until_check == 0 {
                until_check = 256;
                if self.m.interrupt.swap(false, AtomicOrdering::Relaxed) {
                    self.m.paused = true;
                    break Tick::Interrupted;
                }
            }
            let Some(top) = self.frames.len().checked_sub(1) else { break Tick::Idle };
            // The fast path: straight-line ops of the top code frame, run here without leaving
            // the loop, and calls of compounds; anything else (words, errors) goes through `step`.
            if let Some((comp, ip, can_tail)) = self.frames[top].code() {
                let Some(chunk) = comp.chunk.get() else {
                    self.frames.pop();
                    break Tick::Error(self.fail(RuntimeError::internal("frame without bytecode")));
                };
                let mut chunk = chunk;
                let mut ops = &chunk.ops[..];
                let mut n_ops = ops.len();
                let mut i = ip as usize;
                // A `while` loop turns inside this loop: its condition and body alternate here.
                let looping = self.frames[top].while_parts();
                let mut in_body = matches!(self.frames[top], Frame::While { in_body: true, .. });
                // A `replicateWord` body restarts here too; `tail` holds once no run follows.
                let mut repeat_left = match self.frames[top] {
                    Frame::Code { repeat, .. } => repeat,
                    _ => 0,
                };
                let mut tail_ok = can_tail;
                let limit = self.m.limits.data_stack;
                let room = self.frames.len() < self.m.limits.call_depth;
                let data = &mut self.data;
                let m = &self.m;
                // Inline ops cannot change the machine's flags: look at them once. With a flag
                // set (step mode, pacing, a pending pause) run one word and no superinstruction.
                let fused = !m.attention;
                // Each inline op pushes at most one value, so bounding the run by the room left on
                // the data stack keeps the stack limit without a check per op.
                let room_left = (limit + 1).saturating_sub(data.len()).max(1) as u64;
                let allowance = if fused { budget.min(until_check as u64).min(room_left) } else { 1 };
                let mut left = allowance;
                let act = loop {
                    let Some(&op) = ops.get(i) else {
                        let Some((cond_chunk, body_chunk, collapsed)) = looping else {
                            if repeat_left > 0 {
                                repeat_left -= 1;
                                tail_ok = repeat_left == 0;
                                i = 0;
                                continue;
                            }
                            break Act::Done;
                        };
                        if in_body {
                            (chunk, in_body, i) = (cond_chunk, false, 0);
                            (ops, n_ops) = (&chunk.ops[..], chunk.ops.len());
                            if !collapsed {
                                break Act::Yield;
                            }
                        } else {
                            match pop_flag(data) {
                                Some(true) => {
                                    (chunk, in_body, i) = (body_chunk, true, 0);
                                    (ops, n_ops) = (&chunk.ops[..], chunk.ops.len());
                                }
                                Some(false) => break Act::LoopEnd,
                                // No flag: `frame_done` reports it.
                                None => break Act::Generic,
                            }
                        }
                        continue;
                    };
                    match op {
                        Op::PushInt(n) => data.push(Value::Int(n)),
                        Op::PushDouble(d) => data.push(Value::Double(d)),
                        Op::PushConst(k) | Op::Quote(k) => match chunk.consts.get(k as usize) {
                            Some(v) => data.push(v.clone()),
                            None => break Act::Generic,
                        },
                        Op::IntThen(k, f) => {
                            if fused && int_then(data, k, f) {
                                i += 1;
                            } else {
                                data.push(Value::Int(k));
                            }
                        }
                        Op::IfteConst(t, e) if fused && room && !data.is_empty() => {
                            let cond = pop_flag(data).unwrap_or(false);
                            let Some(Value::Compound(c)) = chunk.consts.get((if cond { t } else { e }) as usize) else {
                                break Act::Generic;
                            };
                            i += 3;
                            let tail = i >= ops.len() && tail_ok;
                            break Act::Call { callee: c.clone(), label: None, tail, next: i };
                        }
                        Op::IftConst(t) if fused && room && !data.is_empty() => {
                            let cond = pop_flag(data).unwrap_or(false);
                            i += 2;
                            if cond {
                                let Some(Value::Compound(c)) = chunk.consts.get(t as usize) else { break Act::Generic };
                                let tail = i >= ops.len() && tail_ok;
                                break Act::Call { callee: c.clone(), label: None, tail, next: i };
                            }
                            i -= 1;
                        }
                        Op::Fast(f, _) if fast_inline(data, f) => {}
                        Op::Symbol(s) if room => match m.var(s) {
                            Some(Value::Compound(c)) if !c.elems.is_empty() && c.chunk.get().is_some() => {
                                i += 1;
                                let tail = i >= ops.len() && tail_ok;
                                break Act::Call { callee: c.clone(), label: Some(s), tail, next: i };
                            }
                            _ => break Act::Generic,
                        },
                        _ => break Act::Generic,
                    }
                    i += 1;
                    left -= 1;
                    if left == 0 {
                        break Act::Next(i);
                    }
                };
                let ran = allowance - left;
                budget -= ran;
                until_check -= ran as u32;
                match act {
                    Act::Done if tail_ok => {
                        // A plain code frame returns (the common case, without `frame_done`).
                        self.frames.pop();
                        continue;
                    }
                    Act::Done => {
                        if let Err(e) = self.frame_done() {
                            match self.raise(e) {
                                Some(t) => break t,
                                None => continue,
                            }
                        }
                        if self.m.attention {
                            if let Some(t) = self.after_word() {
                                break t;
                            }
                        }
                        continue;
                    }
                    Act::LoopEnd => {
                        self.frames.pop();
                        continue;
                    }
                    Act::Yield => {
                        self.frames[top].set_ip(0);
                        self.frames[top].set_loop_state(false, 0);
                        self.m.end_tick(None);
                        if let Some(t) = self.after_word() {
                            break t;
                        }
                        continue;
                    }
                    Act::Next(next) => {
                        self.frames[top].set_ip(next as u32);
                        self.frames[top].set_loop_state(in_body, repeat_left);
                        // Finish a body that just ended before anything can pause here, so that
                        // an interrupt never falls between a loop's condition and its test.
                        if next >= n_ops {
                            if let Err(e) = self.frame_done() {
                                match self.raise(e) {
                                    Some(t) => break t,
                                    None => continue,
                                }
                            }
                        }
                        if self.data.len() > limit {
                            match self.data_overflow() {
                                Some(t) => break t,
                                None => continue,
                            }
                        }
                        if let Some(t) = self.checkpoint(budget) {
                            break t;
                        }
                        continue;
                    }
                    Act::Call { callee, label, tail, next } => {
                        if callee.elems.is_empty() {
                            // Calling `( )` does nothing; in tail position the caller just returns.
                            if tail {
                                self.frames.pop();
                            } else {
                                self.frames[top].set_ip(next as u32);
                                self.frames[top].set_loop_state(in_body, repeat_left);
                            }
                            budget -= 1;
                            until_check = until_check.saturating_sub(1);
                            if budget == 0 {
                                break Tick::Budget;
                            }
                            continue;
                        }
                        compiled(&self.builtins, &callee);
                        if tail {
                            // §4.4: the frame goes before its last element runs; its slot is
                            // reused. A named tail call keeps the call site itself (its caller
                            // is gone); other calls find it in the caller frame below.
                            let site = match label {
                                Some(_) => self.frames[top].code().and_then(|(c, _, _)| {
                                    let ch = c.chunk.get()?;
                                    Some(Location { source: ch.source.clone()?, span: ch.span(next - 1)? })
                                }),
                                None => None,
                            };
                            if let Frame::Code { comp, ip, repeat, label: l, site: st, top: t, fold, inherited } =
                                &mut self.frames[top]
                            {
                                *comp = callee;
                                (*ip, *repeat, *t, *fold) = (0, 0, false, false);
                                if label.is_some() {
                                    (*l, *st, *inherited) = (label, site, false);
                                } else if l.is_some() {
                                    // The word goes on in its last element's callee.
                                    *inherited = true;
                                } else {
                                    *st = None;
                                }
                            }
                        } else {
                            let frame = Frame::Code {
                                comp: callee,
                                ip: 0,
                                repeat: 0,
                                label,
                                site: None,
                                top: false,
                                fold: false,
                                inherited: false,
                            };
                            self.frames[top].set_ip(next as u32);
                            self.frames[top].set_loop_state(in_body, repeat_left);
                            self.frames.push(frame);
                        }
                        budget -= 1;
                        until_check = until_check.saturating_sub(1);
                        if let Some(t) = self.checkpoint(budget) {
                            break t;
                        }
                        continue;
                    }
                    Act::Generic => {
                        self.frames[top].set_ip(i as u32);
                        self.frames[top].set_loop_state(in_body, repeat_left);
                    }
                }
            }
            until_check = until_check.saturating_sub(1);
            if let Err(e) = self.step() {
                if let Some(t) = self.raise(e) {
                    break t;
                }
            } else if self.data.len() > self.m.limits.data_stack {
                if let Some(t) = self.data_overflow() {
                    break t;
                }
            }
            if self.m.attention {
                if let Some(t) = self.after_word() {
                    break t;
                }
            }
            budget -= 1;
            if budget == 0 {
                break Tick::Budget;
            }
        };
        let _ = self.m.out.flush();
        t
    }

    /// The data-stack limit of §5.4 was passed: an error, with the stack cut back to the limit.
    fn data_overflow(&mut self) -> Option<Tick> {
        // Found after inline ops: locate it at the nearest frame, not at a stale op.
        self.cur_frame = usize::MAX - 1;
        let limit = self.m.limits.data_stack;
        self.data.truncate(limit);
        self.raise(RuntimeError::new(format!("data stack overflow (more than {limit} values)")))
    }

    /// A runtime error: the innermost `catch` frame takes it (its saved data stack comes back,
    /// with the message on top, and the tick goes on: `None`), else the machine pauses (§5.1).
    fn raise(&mut self, e: RuntimeError) -> Option<Tick> {
        let Some(i) = self.frames.iter().rposition(|f| matches!(f, Frame::Catch { .. })) else {
            return Some(Tick::Error(self.fail(e)));
        };
        if let Some(Frame::Catch { saved, .. }) = self.frames.drain(i..).next() {
            self.data = saved.into_vec();
        }
        self.held = None;
        self.cur_frame = usize::MAX - 1;
        self.data.push(Value::str(e.message.clone()));
        None
    }

    /// `expectArgs` and `wordError`: the innermost compound that a symbol called (the word being
    /// defined) fails as a whole. Its frame and those above it go, and the error is placed where
    /// the word was called, so the stacks look as they would after a failing builtin.
    fn fail_as_word(&mut self, w: &'static Spelling, failure: WordFailure, arg: Value) -> RuntimeError {
        let held = if self.cur_frame == usize::MAX { self.held.take() } else { None };
        let n = self.frames.len();
        // The chain, innermost first: the running frame the tail rule removed, then the stack.
        let chain: Vec<(Option<usize>, &Frame)> = held
            .iter()
            .map(|f| (None, f))
            .chain(self.frames.iter().enumerate().rev().map(|(i, f)| (Some(i), f)))
            .collect();
        let target = chain.iter().enumerate().find_map(|(k, (idx, f))| match f {
            Frame::Code { label: Some(s), site, .. } => {
                let called_at = site.clone().or_else(|| {
                    let below = chain.get(k + 1)?.1;
                    calling_op(below).or_else(|| frame_site(below))
                });
                Some((*idx, *s, called_at))
            }
            _ => None,
        });
        drop(chain);
        let Some((idx, name, called_at)) = target else {
            // No word is running: the asking native itself fails, as any builtin would.
            self.held = held;
            self.data.push(arg);
            return RuntimeError::new(failure.message(w.name));
        };
        drop(held);
        self.frames.truncate(idx.unwrap_or(n));
        self.cur_frame = usize::MAX - 1;
        let mut e = RuntimeError::new(failure.message(symbol_name(name)));
        e.location = called_at;
        e
    }

    /// After a word: the flag checks of §4.5 and the budget; `Some` ends the tick.
    fn checkpoint(&mut self, budget: u64) -> Option<Tick> {
        if self.m.attention {
            if let Some(t) = self.after_word() {
                return Some(t);
            }
        }
        (budget == 0).then_some(Tick::Budget)
    }

    /// The checks of §4.5 that follow a word when a flag asked for them.
    fn after_word(&mut self) -> Option<Tick> {
        let m = &mut self.m;
        let te = m.tick_end.take();
        let out = if m.interrupted {
            m.interrupted = false;
            m.pause_req = false;
            m.paused = true;
            Some(Tick::Interrupted)
        } else if m.pause_req || m.step_mode {
            m.pause_req = false;
            m.paused = true;
            Some(Tick::Paused)
        } else if let Some(deadline) = te {
            Some(match deadline {
                Some(t) => Tick::Waiting(t),
                None => Tick::Yielded,
            })
        } else if m.one_per_tick {
            Some(Tick::Yielded)
        } else {
            None
        };
        m.refresh_attention();
        out
    }

    /// Applies the restore rule's bookkeeping (§5.1): locate, trace, pause.
    fn fail(&mut self, mut e: RuntimeError) -> RuntimeError {
        if e.location.is_none() {
            e.location = self.error_location();
        }
        let mut trace = vec![];
        let held = self.held.take();
        let cur = if self.cur_frame == usize::MAX { held.as_ref() } else { None };
        let chain: Vec<&Frame> = cur.into_iter().chain(self.frames.iter().rev()).collect();
        for (k, f) in chain.iter().enumerate() {
            if let Frame::Code { label, site, top: false, inherited, .. } = f {
                // An inherited label marks a tail call's callee: it shows as `(compound)`.
                let (label, site) = if *inherited { (&None, &None) } else { (label, site) };
                // A call that was not a tail call: its site is the caller's current op.
                let called_at = site.clone().or_else(|| {
                    label.as_ref()?;
                    calling_op(chain.get(k + 1)?)
                });
                trace.push(TraceEntry { name: label.map(|s| symbol_name(s).to_string()), called_at });
            }
        }
        drop(chain);
        e.trace = trace;
        drop(held);
        self.m.paused = true;
        self.m.pause_req = false;
        self.m.tick_end = None;
        self.m.refresh_attention();
        e
    }

    /// The span of the op that was running, or of the nearest enclosing frame that has one.
    fn error_location(&self) -> Option<Location> {
        let loc = |f: &Frame, ip: Option<usize>| -> Option<Location> {
            if let Some((comp, next, _)) = f.code() {
                let at = comp.chunk.get().and_then(|ch| {
                    let ip = ip.unwrap_or((next as usize).saturating_sub(1));
                    Some(Location { source: ch.source.clone()?, span: ch.span(ip)? })
                });
                if at.is_some() {
                    return at;
                }
            }
            frame_site(f)
        };
        let cur = if self.cur_frame == usize::MAX { self.held.as_ref() } else { self.frames.get(self.cur_frame) };
        if let Some(l) = cur.and_then(|f| loc(f, Some(self.cur_ip))) {
            return Some(l);
        }
        self.held.iter().chain(self.frames.iter().rev()).find_map(|f| loc(f, None))
    }

    /// The location to remember for a native frame or pending word: the op that created it.
    fn site_for_native(&self) -> Option<Location> {
        self.current_location().or_else(|| self.error_location())
    }

    /// Runs one word of the top frame (§4.3, §4.4).
    fn step(&mut self) -> Result<(), RuntimeError> {
        let top = self.frames.len() - 1;
        let Some((comp, ip, can_tail)) = self.frames[top].code().map(|(c, ip, t)| (c.clone(), ip as usize, t)) else {
            self.cur_frame = usize::MAX - 1;
            let r = self.native_frame();
            if r.is_ok() {
                self.held = None;
            }
            return r;
        };
        let Some(chunk) = comp.chunk.get() else {
            self.frames.pop();
            return Err(RuntimeError::internal("frame without bytecode"));
        };
        let Some(op) = chunk.ops.get(ip).map(|o| o.single()) else {
            return self.frame_done();
        };
        self.frames[top].set_ip(ip as u32 + 1);
        let last = ip + 1 >= chunk.ops.len() && can_tail;
        self.cur_ip = ip;
        match op {
            Op::PushInt(n) => {
                if last {
                    self.frames.pop();
                }
                self.data.push(Value::Int(n));
                Ok(())
            }
            Op::PushDouble(d) => {
                if last {
                    self.frames.pop();
                }
                self.data.push(Value::Double(d));
                Ok(())
            }
            Op::PushConst(k) | Op::Quote(k) => {
                let v = chunk.consts.get(k as usize).cloned();
                if last {
                    self.frames.pop();
                }
                match v {
                    Some(v) => {
                        self.data.push(v);
                        Ok(())
                    }
                    None => Err(RuntimeError::internal("constant out of range")),
                }
            }
            op => {
                if last {
                    self.held = self.frames.pop();
                    self.cur_frame = usize::MAX;
                } else {
                    self.cur_frame = top;
                }
                let r = match op {
                    Op::Fast(f, w) => self.fast(f, w),
                    Op::Word(w) => self.run_word(w),
                    Op::Symbol(s) => self.run_symbol(s),
                    Op::DanglingQuote => Err(RuntimeError::new("`'` has nothing to quote")),
                    _ => Ok(()),
                };
                if r.is_ok() {
                    self.held = None;
                }
                r
            }
        }
    }

    /// The top frame ran out of ops: a code frame restarts (`replicateWord`) or returns; a
    /// `while` frame tests its condition's flag or goes back to the condition.
    fn frame_done(&mut self) -> Result<(), RuntimeError> {
        let Some(frame) = self.frames.last_mut() else { return Ok(()) };
        match frame {
            Frame::Code { repeat, ip, .. } if *repeat > 0 => {
                *repeat -= 1;
                *ip = 0;
            }
            Frame::While { in_body: in_body @ false, ip, collapsed, .. } => match self.data.pop() {
                Some(flag) if flag.truthy() => {
                    *in_body = true;
                    *ip = 0;
                }
                Some(_) => {
                    self.frames.pop();
                }
                None => {
                    let w = if *collapsed { "whileCollapsed" } else { "while" };
                    self.held = self.frames.pop();
                    self.cur_frame = usize::MAX - 1;
                    return Err(RuntimeError::new(format!(
                        "stack underflow: `{w}` needs 1 value, found 0 (the condition left nothing)"
                    )));
                }
            },
            Frame::While { in_body, ip, collapsed, .. } => {
                *in_body = false;
                *ip = 0;
                if !*collapsed {
                    self.m.end_tick(None);
                }
            }
            _ => {
                self.frames.pop();
            }
        }
        Ok(())
    }

    /// One turn of a native loop frame on top of the call stack.
    fn native_frame(&mut self) -> Result<(), RuntimeError> {
        let Some(frame) = self.frames.last_mut() else {
            return Ok(());
        };
        match frame {
            Frame::Replicate { x, left, .. } => {
                *left -= 1;
                let x = x.clone();
                if *left <= 0 {
                    // Kept while x runs, so an error still finds the frame's location.
                    self.held = self.frames.pop();
                    self.cur_frame = usize::MAX;
                }
                self.execute(x, None)
            }
            Frame::Map { list, next, f, .. } => {
                if let Some(e) = list.elems.get(*next as usize) {
                    *next += 1;
                    let (e, f) = (e.clone(), f.clone());
                    self.data.push(e);
                    self.execute(f, None)
                } else {
                    self.held = self.frames.pop();
                    self.cur_frame = usize::MAX;
                    let close = self.builtins.core.close;
                    self.run_word(close)
                }
            }
            Frame::Filter { list, next, p, checking, .. } => {
                if *checking {
                    *checking = false;
                    let Some(flag) = self.data.pop() else {
                        self.held = self.frames.pop();
                        self.cur_frame = usize::MAX;
                        return Err(RuntimeError::new("stack underflow: `filter` needs 1 value, found 0"));
                    };
                    if !flag.truthy() {
                        self.data.pop();
                    }
                    Ok(())
                } else if let Some(e) = list.elems.get(*next as usize) {
                    *next += 1;
                    *checking = true;
                    let (e, p) = (e.clone(), p.clone());
                    self.data.push(e.clone());
                    self.data.push(e);
                    self.execute(p, None)
                } else {
                    self.held = self.frames.pop();
                    self.cur_frame = usize::MAX;
                    let close = self.builtins.core.close;
                    self.run_word(close)
                }
            }
            Frame::Time { t0 } => {
                let t0 = *t0;
                self.frames.pop();
                let now = self.m.clock.now();
                self.data.push(Value::Double(now - t0));
                Ok(())
            }
            Frame::Pending { spin, .. } => {
                if *spin && self.m.interrupt.swap(false, AtomicOrdering::Relaxed) {
                    // §4.8: a spin checks the interrupt flag on every check; the wait stays.
                    self.m.interrupted = true;
                    self.m.attention = true;
                    return Ok(());
                }
                let Some(Frame::Pending { word, args, site, spin }) = self.frames.pop() else {
                    return Err(RuntimeError::internal("pending frame"));
                };
                self.data.extend(args.into_vec());
                self.held = Some(Frame::Pending { word, args: Box::new([]), site, spin });
                self.cur_frame = usize::MAX;
                self.run_word(word)
            }
            Frame::Catch { .. } => {
                // The protected value finished without an error.
                self.frames.pop();
                self.data.push(Value::Int(0));
                Ok(())
            }
            Frame::Code { .. } | Frame::While { .. } => Ok(()),
        }
    }

    /// Pushes a frame for a compound (O(1): its elements are never copied).
    pub(crate) fn call(&mut self, c: Rc<Compound>, label: Option<SymbolId>) -> Result<(), RuntimeError> {
        if c.elems.is_empty() {
            return Ok(());
        }
        if self.frames.len() >= self.m.limits.call_depth {
            return Err(RuntimeError::new(format!(
                "call stack overflow (more than {} nested calls)",
                self.m.limits.call_depth
            )));
        }
        compiled(&self.builtins, &c);
        // Only a tail call (its caller already gone) keeps the site; see `fail`. An unnamed
        // tail call inherits the name of the word whose frame it replaces.
        let tail = self.cur_frame == usize::MAX;
        let (label, site, inherited) = match (label, &self.held) {
            (Some(_), _) if tail => (label, self.current_location(), false),
            (None, Some(Frame::Code { label: Some(l), site, .. })) if tail => (Some(*l), site.clone(), true),
            _ => (label, None, false),
        };
        self.frames.push(Frame::Code { comp: c, ip: 0, repeat: 0, label, site, top: false, fold: false, inherited });
        Ok(())
    }

    /// Where the running op is (for `called at`).
    fn current_location(&self) -> Option<Location> {
        let f = if self.cur_frame == usize::MAX { self.held.as_ref() } else { self.frames.get(self.cur_frame) };
        let (comp, _, _) = f?.code()?;
        let ch = comp.chunk.get()?;
        Some(Location { source: ch.source.clone()?, span: ch.span(self.cur_ip)? })
    }

    /// Resolves a symbol (§4.3) and executes the result.
    fn run_symbol(&mut self, s: SymbolId) -> Result<(), RuntimeError> {
        if let Some(Value::Compound(c)) = self.m.var(s) {
            let c = c.clone();
            return self.call(c, Some(s));
        }
        self.execute(Value::Symbol(s), None)
    }

    /// Executes a value (§4.3): call a compound, step a thread, resolve a symbol, run a word.
    pub(crate) fn execute(&mut self, v: Value, label: Option<SymbolId>) -> Result<(), RuntimeError> {
        self.execute_undo(v, label, Undo::None)
    }

    /// Executes `v`; if that fails at once, `undo` (what the asking word popped) goes back on
    /// the stack, so the stack is as it was before that word (§5.1, §7.5).
    fn execute_undo(&mut self, v: Value, label: Option<SymbolId>, undo: Undo) -> Result<(), RuntimeError> {
        let mut inner: Vec<Undo> = Vec::new();
        let r = self.execute_chain(v, label, &mut inner);
        if r.is_err() {
            for u in inner.into_iter().rev() {
                u.restore(&mut self.data);
            }
            undo.restore(&mut self.data);
        }
        r
    }

    fn execute_chain(&mut self, v: Value, label: Option<SymbolId>, inner: &mut Vec<Undo>) -> Result<(), RuntimeError> {
        let mut v = v;
        let mut label = label;
        let mut hops = 0usize;
        let first = match &v {
            Value::Symbol(s) => Some(*s),
            _ => None,
        };
        loop {
            match v {
                Value::Compound(c) => return self.call(c, label),
                Value::Symbol(s) => {
                    self.m.count_hop(&mut hops, first.unwrap_or(s))?;
                    v = self.m.resolve(&self.builtins, s)?;
                    label = if matches!(v, Value::Word(_)) { None } else { Some(s) };
                }
                Value::Word(w) => match self.run_native(w)? {
                    Some((next, undo)) => {
                        v = next;
                        label = None;
                        if !matches!(undo, Undo::None) {
                            inner.push(undo);
                        }
                    }
                    None => return Ok(()),
                },
                Value::Thread(t) => {
                    let builtins = self.builtins.clone();
                    let nt = thread::step(&mut self.m, &builtins, &t, 0)?;
                    self.data.push(Value::Thread(Rc::new(nt)));
                    return Ok(());
                }
                other => {
                    self.data.push(other);
                    return Ok(());
                }
            }
        }
    }

    fn run_word(&mut self, w: &'static Spelling) -> Result<(), RuntimeError> {
        match self.run_native(w)? {
            Some((v, undo)) => self.execute_undo(v, None, undo),
            None => Ok(()),
        }
    }

    /// Runs a builtin's native and applies the effect it asked for. Returns a value to execute.
    fn run_native(&mut self, w: &'static Spelling) -> Result<Option<(Value, Undo)>, RuntimeError> {
        let Some(def) = self.builtins.words.get(w.word.0 as usize) else {
            return Err(RuntimeError::internal("unknown word id"));
        };
        // The source of the running op, for `import` (borrows fields disjoint from the stack).
        let cur = if self.cur_frame == usize::MAX { self.held.as_ref() } else { self.frames.get(self.cur_frame) };
        let origin =
            cur.and_then(Frame::code).and_then(|(comp, _, _)| comp.chunk.get()).and_then(|c| c.source.as_ref());
        let mut ctx = Ctx {
            stack: &mut self.data,
            m: &mut self.m,
            builtins: &self.builtins,
            word: w,
            effect: Effect::None,
            in_thread: false,
            origin,
        };
        (def.native)(&mut ctx)?;
        let effect = std::mem::take(&mut ctx.effect);
        match effect {
            Effect::None => Ok(None),
            Effect::Exec(v, undo) => Ok(Some((v, undo))),
            Effect::Control(c) => {
                self.control(c)?;
                Ok(None)
            }
            Effect::Pending { args, deadline, spin } => {
                let args = self.data.split_off(self.data.len().saturating_sub(args));
                let site = self.site_for_native();
                self.frames.push(Frame::Pending { word: w, args: args.into_boxed_slice(), spin, site });
                if !spin {
                    self.m.end_tick(deadline);
                }
                Ok(None)
            }
            Effect::ClearCallStack => {
                self.frames.clear();
                self.held = None;
                self.cur_frame = usize::MAX - 1;
                Ok(None)
            }
            Effect::PrintStacks => {
                let report = stacks_report(&self.data, &self.call_stack_display(), self.m.limits.string_len);
                let _ = writeln!(self.m.out, "{report}");
                Ok(None)
            }
            Effect::Yield => {
                self.m.end_tick(None);
                Ok(None)
            }
            Effect::FailAsWord { failure, arg } => Err(self.fail_as_word(w, failure, arg)),
        }
    }

    /// Turns a control request into a native frame.
    fn control(&mut self, c: Control) -> Result<(), RuntimeError> {
        if self.frames.len() >= self.m.limits.call_depth {
            return Err(RuntimeError::new(format!(
                "call stack overflow (more than {} nested calls)",
                self.m.limits.call_depth
            )));
        }
        let site = self.site_for_native();
        match c {
            Control::While { cond, body, collapsed } => {
                compiled(&self.builtins, &cond);
                compiled(&self.builtins, &body);
                self.frames.push(Frame::While { cond, body, collapsed, in_body: false, ip: 0, site })
            }
            Control::Replicate { x, n } => self.push_repeat(x, n, false, site),
            Control::Map { list, f } => {
                self.data.push(Value::Word(self.builtins.core.open));
                self.frames.push(Frame::Map { list, next: 0, f, site })
            }
            Control::Filter { list, p } => {
                self.data.push(Value::Word(self.builtins.core.open));
                self.frames.push(Frame::Filter { list, next: 0, p, checking: false, site })
            }
            Control::Accumulate { list, f } => {
                self.data.extend(list.elems.iter().cloned());
                self.push_repeat(f, list.elems.len() as i64 - 1, true, site);
            }
            Control::Insert(items) => {
                // Outside threads the inserted code simply runs next.
                let c = Rc::new(Compound::new(items));
                return self.call(c, None);
            }
            Control::Time { x, t0 } => {
                self.frames.push(Frame::Time { t0 });
                return self.execute(x, None);
            }
            Control::Call(comp) => return self.call(comp, None),
            Control::Catch(x) => {
                let saved = self.data.clone().into_boxed_slice();
                self.frames.push(Frame::Catch { saved, site });
                return self.execute(x, None);
            }
        }
        Ok(())
    }

    /// Runs `x` n times from here on: a compound as one code frame that restarts itself (no
    /// frame per run, §10), anything else in a `Replicate` frame. `fold` marks `accumulate`.
    fn push_repeat(&mut self, x: Value, n: i64, fold: bool, site: Option<Location>) {
        if n <= 0 {
            return;
        }
        match x {
            Value::Compound(c) if c.elems.is_empty() => {}
            Value::Compound(c) => {
                compiled(&self.builtins, &c);
                let repeat = (n - 1) as u64;
                self.frames.push(Frame::Code {
                    comp: c,
                    ip: 0,
                    repeat,
                    label: None,
                    site: None,
                    top: false,
                    fold,
                    inherited: false,
                });
            }
            x => self.frames.push(Frame::Replicate { x, left: n, site }),
        }
    }

    /// The dedicated ops: the common case inline, anything else through the word's native.
    fn fast(&mut self, f: FastOp, w: &'static Spelling) -> Result<(), RuntimeError> {
        let n = self.data.len();
        match f {
            FastOp::Add | FastOp::Sub | FastOp::Mul if n >= 2 => {
                if let (Value::Int(a), Value::Int(b)) = (&self.data[n - 2], &self.data[n - 1]) {
                    let r = match f {
                        FastOp::Add => a.checked_add(*b),
                        FastOp::Sub => a.checked_sub(*b),
                        _ => a.checked_mul(*b),
                    };
                    if let Some(r) = r {
                        self.data.truncate(n - 1);
                        self.data[n - 2] = Value::Int(r);
                        return Ok(());
                    }
                }
                self.run_word(w)
            }
            FastOp::Lt | FastOp::Gt | FastOp::Le | FastOp::Ge if n >= 2 => {
                let (a, b) = (&self.data[n - 2], &self.data[n - 1]);
                if a.is_number() && b.is_number() {
                    let o = num_cmp(a, b);
                    let r = match f {
                        FastOp::Lt => o == Some(Ordering::Less),
                        FastOp::Gt => o == Some(Ordering::Greater),
                        FastOp::Le => matches!(o, Some(Ordering::Less | Ordering::Equal)),
                        _ => matches!(o, Some(Ordering::Greater | Ordering::Equal)),
                    };
                    self.data.truncate(n - 1);
                    self.data[n - 2] = Value::Int(r as i64);
                    return Ok(());
                }
                self.run_word(w)
            }
            FastOp::Eq if n >= 2 => {
                let r = self.data[n - 2].equals(&self.data[n - 1]);
                self.data.truncate(n - 1);
                self.data[n - 2] = Value::Int(r as i64);
                Ok(())
            }
            FastOp::Dup if n >= 1 => {
                let v = self.data[n - 1].clone();
                self.data.push(v);
                Ok(())
            }
            FastOp::Swap if n >= 2 => {
                self.data.swap(n - 1, n - 2);
                Ok(())
            }
            FastOp::Pop if n >= 1 => {
                self.data.pop();
                Ok(())
            }
            FastOp::Over if n >= 2 => {
                let v = self.data[n - 2].clone();
                self.data.push(v);
                Ok(())
            }
            FastOp::Ift if n >= 2 => {
                let then = self.data.pop();
                let cond = self.data.pop();
                match (cond, then) {
                    (Some(c), Some(t)) => {
                        if c.truthy() {
                            self.execute_undo(t.clone(), None, Undo::Two(c, t))
                        } else {
                            Ok(())
                        }
                    }
                    _ => Err(RuntimeError::internal("ift")),
                }
            }
            FastOp::Ifte if n >= 3 => {
                let e = self.data.pop();
                let t = self.data.pop();
                let c = self.data.pop();
                match (c, t, e) {
                    (Some(c), Some(t), Some(e)) => {
                        let chosen = if c.truthy() { t.clone() } else { e.clone() };
                        self.execute_undo(chosen, None, Undo::Three(c, t, e))
                    }
                    _ => Err(RuntimeError::internal("ifte")),
                }
            }
            _ => self.run_word(w),
        }
    }

    /// Elements still to run, next first; control frames in their §7.3 form.
    pub fn call_stack_display(&self) -> Vec<Value> {
        let core = &self.builtins.core;
        let mut out = vec![];
        for f in self.frames.iter().rev() {
            match f {
                Frame::Code { comp, ip, repeat, fold, .. } => {
                    let start = comp
                        .chunk
                        .get()
                        .and_then(|ch| ch.elem_of.get(*ip as usize).copied())
                        .map_or(comp.elems.len(), |e| e as usize);
                    out.extend(comp.elems[start.min(comp.elems.len())..].iter().cloned());
                    if *fold {
                        for _ in 0..(*repeat).min(1000) {
                            out.extend(comp.elems.iter().cloned());
                        }
                    } else if *repeat > 0 {
                        let x = Value::Compound(comp.clone());
                        out.extend([
                            Value::Word(core.quote),
                            x,
                            Value::Int(*repeat as i64),
                            Value::Word(core.replicate),
                        ]);
                    }
                }
                Frame::Replicate { x, left, .. } => {
                    out.extend([Value::Word(core.quote), x.clone(), Value::Int(*left), Value::Word(core.replicate)])
                }
                Frame::While { cond, body, collapsed, in_body, ip, .. } => {
                    let w = if *collapsed { core.while_collapsed } else { core.while_ };
                    let (c, b) = (Value::Compound(cond.clone()), Value::Compound(body.clone()));
                    let running = if *in_body { body } else { cond };
                    let start = running
                        .chunk
                        .get()
                        .and_then(|ch| ch.elem_of.get(*ip as usize).copied())
                        .map_or(running.elems.len(), |e| e as usize);
                    out.extend(running.elems[start.min(running.elems.len())..].iter().cloned());
                    if *in_body {
                        if !*collapsed {
                            out.push(Value::Word(core.yield_));
                        }
                        out.extend([c, b, Value::Word(w)]);
                    } else {
                        let mut inner: Vec<Value> = body.elems.clone();
                        if !*collapsed {
                            inner.push(Value::Word(core.yield_));
                        }
                        inner.extend([c, b, Value::Word(w)]);
                        out.extend([Value::compound(inner), Value::Word(core.ift)]);
                    }
                }
                Frame::Map { list, next, f, .. } => {
                    for e in list.elems.iter().skip(*next as usize) {
                        out.extend([Value::Word(core.quote), e.clone()]);
                        thread::push_x(&mut out, f);
                    }
                    out.push(Value::Word(core.close));
                }
                Frame::Filter { list, next, p, checking, .. } => {
                    if *checking {
                        out.extend([
                            Value::compound(vec![]),
                            Value::compound(vec![Value::Word(core.pop)]),
                            Value::Word(core.ifte),
                        ]);
                    }
                    for e in list.elems.iter().skip(*next as usize) {
                        out.extend([Value::Word(core.quote), e.clone(), Value::Word(core.quote), e.clone()]);
                        thread::push_x(&mut out, p);
                        out.extend([
                            Value::compound(vec![]),
                            Value::compound(vec![Value::Word(core.pop)]),
                            Value::Word(core.ifte),
                        ]);
                    }
                    out.push(Value::Word(core.close));
                }
                Frame::Time { t0 } => out.extend([
                    Value::Double(*t0),
                    Value::Word(core.now),
                    Value::Word(core.swap),
                    Value::Word(core.minus),
                ]),
                Frame::Pending { word, args, .. } => {
                    for a in args {
                        thread::push_literal(&mut out, a, core);
                    }
                    out.push(Value::Word(word));
                }
                // A `catch` in its §7.3 form: the marker that drops the saved stack, pushes 0.
                Frame::Catch { saved, .. } => {
                    out.extend([Value::Word(core.quote), Value::compound(saved.to_vec()), Value::Word(core.end_catch)])
                }
            }
        }
        out
    }
}

/// The op of a code frame that made the call above it (the one before its next op).
fn calling_op(f: &Frame) -> Option<Location> {
    let (comp, ip, _) = f.code()?;
    let ch = comp.chunk.get()?;
    Some(Location { source: ch.source.clone()?, span: ch.span((ip as usize).checked_sub(1)?)? })
}

/// Where a native loop frame was started (code frames locate themselves by their ops).
fn frame_site(f: &Frame) -> Option<Location> {
    match f {
        Frame::Replicate { site, .. }
        | Frame::While { site, .. }
        | Frame::Map { site, .. }
        | Frame::Filter { site, .. }
        | Frame::Pending { site, .. }
        | Frame::Catch { site, .. } => site.clone(),
        Frame::Code { .. } | Frame::Time { .. } => None,
    }
}

/// How the fast path of `tick` left the top code frame.
enum Act {
    /// Ran out of ops: the frame returns or restarts.
    Done,
    /// A `while` condition left a false flag: the loop is over.
    LoopEnd,
    /// A `while` body ended: the loop yields before its condition runs again.
    Yield,
    /// Stopped after an op to look at the budget, the interrupt counter or a flag; `ip` to resume.
    Next(usize),
    /// The op at `ip` needs the general path.
    Generic,
    /// Call a compound (a tail call when `tail`); `next` is the caller's next op.
    Call { callee: Rc<Compound>, label: Option<SymbolId>, tail: bool, next: usize },
}

/// `k OP` on an Int on top of the stack, in place; `false` when the general path must run it.
#[inline(always)]
fn int_then(data: &mut [Value], k: i64, f: FastOp) -> bool {
    let Some(Value::Int(a)) = data.last_mut() else { return false };
    let r = match f {
        FastOp::Add => a.checked_add(k),
        FastOp::Sub => a.checked_sub(k),
        FastOp::Mul => a.checked_mul(k),
        FastOp::Lt => Some((*a < k) as i64),
        FastOp::Gt => Some((*a > k) as i64),
        FastOp::Le => Some((*a <= k) as i64),
        FastOp::Ge => Some((*a >= k) as i64),
        _ => None,
    };
    match r {
        Some(r) => {
            *a = r;
            true
        }
        None => false,
    }
}

/// Pops a loop's flag and tests it (§3.2). An Int flag, the usual case, is read by its 8-byte
/// payload, the width the comparison before it stored: reading the whole 16-byte value back
/// right after that store defeats store-to-load forwarding and stalls for many cycles.
#[inline(always)]
fn pop_flag(data: &mut Vec<Value>) -> Option<bool> {
    let flag = match data.last()? {
        Value::Int(i) => *i != 0,
        v => v.truthy(),
    };
    let n = data.len();
    data.truncate(n - 1);
    Some(flag)
}

/// Pops an Int top and overwrites the Int below it, with no drop glue on either.
#[inline(always)]
fn set_int_below_top(data: &mut Vec<Value>, r: i64) {
    let n = data.len();
    data.truncate(n - 1);
    if let Some(Value::Int(a)) = data.last_mut() {
        *a = r;
    }
}

/// The common case of a dedicated op, done in place; `false` leaves it to the word's native.
#[inline(always)]
fn fast_inline(data: &mut Vec<Value>, f: FastOp) -> bool {
    let n = data.len();
    match f {
        FastOp::Add | FastOp::Sub | FastOp::Mul if n >= 2 => {
            let (Value::Int(a), Value::Int(b)) = (&data[n - 2], &data[n - 1]) else { return false };
            let r = match f {
                FastOp::Add => a.checked_add(*b),
                FastOp::Sub => a.checked_sub(*b),
                _ => a.checked_mul(*b),
            };
            let Some(r) = r else { return false };
            set_int_below_top(data, r);
            true
        }
        FastOp::Lt | FastOp::Gt | FastOp::Le | FastOp::Ge if n >= 2 => {
            let (Value::Int(a), Value::Int(b)) = (&data[n - 2], &data[n - 1]) else { return false };
            let r = match f {
                FastOp::Lt => a < b,
                FastOp::Gt => a > b,
                FastOp::Le => a <= b,
                _ => a >= b,
            };
            set_int_below_top(data, r as i64);
            true
        }
        FastOp::Dup if n >= 1 => {
            // An Int is copied by its payload alone: the op before it has usually just written
            // that payload, and a whole-value copy would wait for the store (see `pop_flag`).
            let v = data[n - 1].clone();
            data.push(v);
            true
        }
        FastOp::Swap if n >= 2 => {
            data.swap(n - 1, n - 2);
            true
        }
        FastOp::Pop if n >= 1 => {
            data.pop();
            true
        }
        FastOp::Over if n >= 2 => {
            let v = data[n - 2].clone();
            data.push(v);
            true
        }
        _ => false,
    }
}

/// The chunk of a compound, lowered on its first call (bodies built at run time).
fn compiled<'c>(builtins: &Builtins, c: &'c Compound) -> &'c crate::bytecode::Chunk {
    c.chunk.get_or_init(|| lower(builtins, &c.elems, None, None))
}

/// The `printStacks` text: `data:` and `call:` lines with each value's repr (cut to a short
/// prefix when it would pass `limit` bytes).
pub fn stacks_report<'a>(data: &[Value], call: impl IntoIterator<Item = &'a Value>, limit: usize) -> String {
    let mut out = "data:".to_string();
    append_within(&mut out, data.iter(), limit);
    out.push_str("\ncall:");
    append_within(&mut out, call.into_iter(), limit);
    out
}

/// Appends ` R` for each value while the line stays within `limit` bytes; past that, a value
/// shows as its short repr and the rest as ` …`, so a report never grows with the stack's size
/// beyond the string limit (§5.4).
fn append_within<'a>(out: &mut String, values: impl Iterator<Item = &'a Value>, limit: usize) {
    let start = out.len();
    let mut full = false;
    for v in values {
        if full {
            out.push_str(" …");
            return;
        }
        out.push(' ');
        // Written in place (no String per value); a value that does not fit is taken back.
        let before = out.len();
        if !v.write_repr_capped(out, start + limit) {
            out.truncate(before);
            out.push_str(&v.short_repr());
            full = true;
        }
    }
}

/// `unknown word `name``, plus `help: did you mean `x`?` for a close match among builtins and variables.
pub(crate) fn unknown_word_error(builtins: &Builtins, m: &Machine, name: &str) -> RuntimeError {
    let e = RuntimeError::new(format!("unknown word `{name}`"));
    let vars = (0..m.vars.len()).filter(|&i| m.vars[i].is_some()).map(|i| symbol_name(SymbolId(i as u32)));
    let mut candidates: Vec<&str> = builtins.all_names();
    candidates.extend(vars);
    match crate::suggest::close_match(name, &candidates) {
        Some(c) => e.with_help(format!("did you mean `{c}`?")),
        None => e,
    }
}

/// An output sink that keeps what was written, for tests and hosts that show output themselves.
#[derive(Clone, Default)]
pub struct CaptureOutput(pub Rc<std::cell::RefCell<Vec<u8>>>);

impl CaptureOutput {
    /// Everything written so far, as text.
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.0.borrow()).into_owned()
    }

    /// Takes everything written so far.
    pub fn take(&self) -> String {
        let v = std::mem::take(&mut *self.0.borrow_mut());
        String::from_utf8_lossy(&v).into_owned()
    }
}

impl Write for CaptureOutput {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod layout {
    /// Frames are pushed and popped on every call: keep them small.
    #[test]
    fn a_frame_is_at_most_48_bytes() {
        assert!(std::mem::size_of::<super::Frame>() <= 48, "{}", std::mem::size_of::<super::Frame>());
    }
}

#[cfg(test)]
mod report {
    use super::{stacks_report, Value};

    #[test]
    fn a_stack_report_stops_at_the_string_limit() {
        let data: Vec<Value> = (0..1000).map(Value::Int).collect();
        let call = [Value::str("x".repeat(50))];
        let r = stacks_report(&data, &call, 20);
        assert_eq!(r, "data: 0 1 2 3 4 5 6 7 8 9 10 …\ncall: \"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx\"");
        let r = stacks_report(&data[..3], &[], 20);
        assert_eq!(r, "data: 0 1 2\ncall:");
    }
}
