//! The virtual machine (§4): data stack, call stack of frames, ticks, pause/step/pacing, waits,
//! interrupts and the restore rule. It runs bytecode and never depends on the compiler: the
//! facade hands it a compile function for `eval`, `import` and submissions.

pub(crate) mod prims;
mod thread;

use crate::bytecode::{lower, FastOp, Op};
use crate::dictionary::{symbol_name, Builtins, Spelling, SymbolId};
use crate::error::{CompileError, RuntimeError, TraceEntry};
use crate::host::PostOffice;
use crate::pack::{Control, Ctx, Effect, Extensions};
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
#[derive(Debug)]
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

/// Progress of a `while` frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum WhilePhase {
    Cond,
    Test,
    Body,
}

/// One call-stack entry: a compiled body, or a native loop with a small state (§10).
pub(crate) enum Frame {
    Code { comp: Rc<Compound>, ip: u32, label: Option<SymbolId>, site: Option<Location>, top: bool },
    Replicate { x: Value, left: i64, site: Option<Location> },
    While { cond: Rc<Compound>, body: Rc<Compound>, collapsed: bool, phase: WhilePhase, site: Option<Location> },
    Map { list: Rc<Compound>, next: usize, f: Value, site: Option<Location> },
    Filter { list: Rc<Compound>, next: usize, p: Value, checking: bool, site: Option<Location> },
    Time { t0: f64 },
    Pending { word: &'static Spelling, args: Vec<Value>, spin: bool, site: Option<Location> },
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
        self.m.paused = false;
        if comp.elems.is_empty() {
            if self.m.step_mode && !self.frames.is_empty() {
                // In step mode an empty submission runs one word: the next tick does.
            }
            return Ok(());
        }
        if self.frames.len() >= self.m.limits.call_depth {
            // The only way a submission can fail after compiling: report it as it would run.
            self.m.paused = true;
            return Ok(());
        }
        self.frames.push(Frame::Code { comp, ip: 0, label: None, site: None, top: true });
        Ok(())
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
            until_check -= 1;
            if self.frames.is_empty() {
                break Tick::Idle;
            }
            if let Err(e) = self.step() {
                break Tick::Error(self.fail(e));
            }
            if self.data.len() > self.m.limits.data_stack {
                let limit = self.m.limits.data_stack;
                self.data.truncate(limit);
                let e = RuntimeError::new(format!("data stack overflow (more than {limit} values)"));
                break Tick::Error(self.fail(e));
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
        for f in cur.into_iter().chain(self.frames.iter().rev()) {
            if let Frame::Code { label, site, top: false, .. } = f {
                trace.push(TraceEntry { name: label.map(|s| symbol_name(s).to_string()), called_at: site.clone() });
            }
        }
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
            match f {
                Frame::Code { comp, ip: next, .. } => {
                    let ch = comp.chunk.get()?;
                    let ip = ip.unwrap_or((*next as usize).saturating_sub(1));
                    Some(Location { source: ch.source.clone()?, span: ch.span(ip)? })
                }
                Frame::Replicate { site, .. }
                | Frame::While { site, .. }
                | Frame::Map { site, .. }
                | Frame::Filter { site, .. }
                | Frame::Pending { site, .. } => site.clone(),
                Frame::Time { .. } => None,
            }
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
        let frame = &mut self.frames[top];
        match frame {
            Frame::Code { comp, ip, .. } => {
                let i = *ip as usize;
                let Some(chunk) = comp.chunk.get() else {
                    self.frames.pop();
                    return Err(RuntimeError::internal("frame without bytecode"));
                };
                let Some(&op) = chunk.ops.get(i) else {
                    self.frames.pop();
                    return Ok(());
                };
                *ip += 1;
                let last = i + 1 >= chunk.ops.len();
                self.cur_ip = i;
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
            _ => {
                self.cur_frame = usize::MAX - 1;
                let r = self.native_frame();
                if r.is_ok() {
                    self.held = None;
                }
                r
            }
        }
    }

    /// One turn of a native loop frame on top of the call stack.
    fn native_frame(&mut self) -> Result<(), RuntimeError> {
        let Some(frame) = self.frames.last_mut() else {
            return Ok(());
        };
        match frame {
            Frame::Replicate { x, left, .. } => {
                *left -= 1;
                let x = if *left <= 0 {
                    match self.frames.pop() {
                        Some(Frame::Replicate { x, .. }) => x,
                        _ => return Err(RuntimeError::internal("replicate frame")),
                    }
                } else {
                    x.clone()
                };
                self.execute(x, None)
            }
            Frame::While { cond, body, collapsed, phase, .. } => match *phase {
                WhilePhase::Cond => {
                    *phase = WhilePhase::Test;
                    let c = cond.clone();
                    self.call(c, None)
                }
                WhilePhase::Test => {
                    let (b, coll) = (body.clone(), *collapsed);
                    let Some(flag) = self.data.pop() else {
                        self.held = self.frames.pop();
                        self.cur_frame = usize::MAX;
                        let w = if coll { "whileCollapsed" } else { "while" };
                        return Err(RuntimeError::new(format!(
                            "stack underflow: `{w}` needs 1 value, found 0 (the condition left nothing)"
                        )));
                    };
                    if flag.truthy() {
                        if let Some(Frame::While { phase, .. }) = self.frames.last_mut() {
                            *phase = WhilePhase::Body;
                        }
                        self.call(b, None)
                    } else {
                        self.frames.pop();
                        Ok(())
                    }
                }
                WhilePhase::Body => {
                    *phase = WhilePhase::Cond;
                    if !*collapsed {
                        self.m.end_tick(None);
                    }
                    Ok(())
                }
            },
            Frame::Map { list, next, f, .. } => {
                if let Some(e) = list.elems.get(*next) {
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
                } else if let Some(e) = list.elems.get(*next) {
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
                self.data.extend(args);
                self.held = Some(Frame::Pending { word, args: vec![], site, spin });
                self.cur_frame = usize::MAX;
                self.run_word(word)
            }
            Frame::Code { .. } => Ok(()),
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
        let builtins = &self.builtins;
        c.chunk.get_or_init(|| lower(builtins, &c.elems, None, None));
        let site = if label.is_some() { self.current_location() } else { None };
        self.frames.push(Frame::Code { comp: c, ip: 0, label, site, top: false });
        Ok(())
    }

    /// Where the running op is (for `called at`).
    fn current_location(&self) -> Option<Location> {
        let f = if self.cur_frame == usize::MAX { self.held.as_ref() } else { self.frames.get(self.cur_frame) };
        if let Some(Frame::Code { comp, .. }) = f {
            let ch = comp.chunk.get()?;
            return Some(Location { source: ch.source.clone()?, span: ch.span(self.cur_ip)? });
        }
        None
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
        let mut v = v;
        let mut label = label;
        let mut hops = 0usize;
        let first = match &v {
            Value::Symbol(s) => Some(*s),
            _ => None,
        };
        // A value a word popped and asked to execute: a failing thread step puts it back (§7.5).
        let mut popped = false;
        loop {
            match v {
                Value::Compound(c) => return self.call(c, label),
                Value::Symbol(s) => {
                    hops += 1;
                    if hops >= self.m.limits.symbol_hops {
                        let a = symbol_name(first.unwrap_or(s));
                        return Err(RuntimeError::new(format!("symbol `{a}` leads to a cycle of symbols")));
                    }
                    match self.m.var(s) {
                        Some(val) => {
                            v = val.clone();
                            label = Some(s);
                        }
                        None => match self.builtins.lookup(symbol_name(s)) {
                            Some(w) => v = Value::Word(w),
                            None => return Err(self.unknown_word(s)),
                        },
                    }
                }
                Value::Word(w) => match self.run_native(w)? {
                    Some(next) => {
                        v = next;
                        label = None;
                        popped = true;
                    }
                    None => return Ok(()),
                },
                Value::Thread(t) => {
                    let builtins = self.builtins.clone();
                    return match thread::step(&mut self.m, &builtins, &t, 0) {
                        Ok(nt) => {
                            self.data.push(Value::Thread(Rc::new(nt)));
                            Ok(())
                        }
                        Err(e) => {
                            if popped {
                                self.data.push(Value::Thread(t));
                            }
                            Err(e)
                        }
                    };
                }
                other => {
                    self.data.push(other);
                    return Ok(());
                }
            }
        }
    }

    /// `unknown word `s``, with a close match when there is one (§5.2).
    pub(crate) fn unknown_word(&self, s: SymbolId) -> RuntimeError {
        unknown_word_error(&self.builtins, &self.m, symbol_name(s))
    }

    fn run_word(&mut self, w: &'static Spelling) -> Result<(), RuntimeError> {
        match self.run_native(w)? {
            Some(Value::Thread(t)) => {
                let builtins = self.builtins.clone();
                match thread::step(&mut self.m, &builtins, &t, 0) {
                    Ok(nt) => {
                        self.data.push(Value::Thread(Rc::new(nt)));
                        Ok(())
                    }
                    Err(e) => {
                        self.data.push(Value::Thread(t));
                        Err(e)
                    }
                }
            }
            Some(v) => self.execute(v, None),
            None => Ok(()),
        }
    }

    /// Runs a builtin's native and applies the effect it asked for. Returns a value to execute.
    fn run_native(&mut self, w: &'static Spelling) -> Result<Option<Value>, RuntimeError> {
        let Some(def) = self.builtins.words.get(w.word.0 as usize) else {
            return Err(RuntimeError::internal("unknown word id"));
        };
        // The source of the running op, for `import` (borrows fields disjoint from the stack).
        let cur = if self.cur_frame == usize::MAX { self.held.as_ref() } else { self.frames.get(self.cur_frame) };
        let origin = match cur {
            Some(Frame::Code { comp, .. }) => comp.chunk.get().and_then(|c| c.source.as_ref()),
            _ => None,
        };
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
            Effect::Exec(v) => Ok(Some(v)),
            Effect::Control(c) => {
                self.control(c)?;
                Ok(None)
            }
            Effect::Pending { args, deadline, spin } => {
                let args = self.data.split_off(self.data.len().saturating_sub(args));
                let site = self.site_for_native();
                self.frames.push(Frame::Pending { word: w, args, spin, site });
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
                let data: Vec<String> = self.data.iter().map(Value::repr).collect();
                let call: Vec<String> = self.call_stack_display().iter().map(Value::repr).collect();
                let mut d = "data:".to_string();
                for r in data {
                    d.push(' ');
                    d.push_str(&r);
                }
                let mut c = "call:".to_string();
                for r in call {
                    c.push(' ');
                    c.push_str(&r);
                }
                let _ = writeln!(self.m.out, "{d}\n{c}");
                Ok(None)
            }
            Effect::Yield => {
                self.m.end_tick(None);
                Ok(None)
            }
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
                self.frames.push(Frame::While { cond, body, collapsed, phase: WhilePhase::Cond, site })
            }
            Control::Replicate { x, n } => {
                if n > 0 {
                    self.frames.push(Frame::Replicate { x, left: n, site })
                }
            }
            Control::Map { list, f } => self.frames.push(Frame::Map { list, next: 0, f, site }),
            Control::Filter { list, p } => self.frames.push(Frame::Filter { list, next: 0, p, checking: false, site }),
            Control::Time { x, t0 } => {
                self.frames.push(Frame::Time { t0 });
                return self.execute(x, None);
            }
            Control::Call(comp) => return self.call(comp, None),
        }
        Ok(())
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
                            self.execute(t, None)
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
                    (Some(c), Some(t), Some(e)) => self.execute(if c.truthy() { t } else { e }, None),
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
                Frame::Code { comp, ip, .. } => {
                    let start = comp
                        .chunk
                        .get()
                        .and_then(|ch| ch.elem_of.get(*ip as usize).copied())
                        .map_or(comp.elems.len(), |e| e as usize);
                    out.extend(comp.elems[start.min(comp.elems.len())..].iter().cloned());
                }
                Frame::Replicate { x, left, .. } => {
                    out.extend([Value::Word(core.quote), x.clone(), Value::Int(*left), Value::Word(core.replicate)])
                }
                Frame::While { cond, body, collapsed, phase, .. } => {
                    let w = if *collapsed { core.while_collapsed } else { core.while_ };
                    let (c, b) = (Value::Compound(cond.clone()), Value::Compound(body.clone()));
                    match phase {
                        WhilePhase::Cond => out.extend([c, b, Value::Word(w)]),
                        WhilePhase::Test => {
                            let mut inner: Vec<Value> = body.elems.clone();
                            if !*collapsed {
                                inner.push(Value::Word(core.yield_));
                            }
                            inner.extend([c, b, Value::Word(w)]);
                            out.extend([Value::compound(inner), Value::Word(core.ift)]);
                        }
                        WhilePhase::Body => {
                            if !*collapsed {
                                out.push(Value::Word(core.yield_));
                            }
                            out.extend([c, b, Value::Word(w)]);
                        }
                    }
                }
                Frame::Map { list, next, f, .. } => {
                    for e in list.elems.iter().skip(*next) {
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
                    for e in list.elems.iter().skip(*next) {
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
            }
        }
        out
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
