//! The embedding API: [`WordPack`]s register words in a [`Registry`]; natives see the machine
//! through [`Ctx`], whose typed pops give the uniform messages of §5.2 and keep the restore rule.

use crate::bytecode::FastOp;
use crate::dictionary::{Builtins, CoreWords, NativeFn, Spelling, WordDef, WordId};
use crate::error::RuntimeError;
use crate::value::{Compound, Value};
use crate::vm::Machine;
use std::any::Any;
use std::collections::HashMap;
use std::fmt;
use std::io::Write;
use std::rc::Rc;
use std::sync::Arc;

/// A set of words that a host installs before any code is compiled.
pub trait WordPack {
    fn install(&self, registry: &mut Registry) -> Result<(), RegistryError>;
}

/// A word could not be registered (a duplicate or an impossible name).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RegistryError(pub String);

impl fmt::Display for RegistryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RegistryError {}

/// One row of a declarative primitive table: what registration, `help` and the docs are made from.
pub struct Prim {
    pub name: &'static str,
    pub aliases: &'static [&'static str],
    /// The stack effect, `( a b -- r )`.
    pub effect: &'static str,
    pub doc: &'static str,
    pub f: fn(&mut Ctx) -> Result<(), RuntimeError>,
    pub fast: Option<FastOp>,
}

/// Collects builtin words (core first, then packs) and freezes them into [`Builtins`].
pub struct Registry {
    words: Vec<WordDef>,
    by_name: HashMap<&'static str, &'static Spelling>,
    sources: Vec<(String, String)>,
    pack: String,
}

impl Default for Registry {
    fn default() -> Self {
        Registry::new()
    }
}

impl Registry {
    /// A registry holding the core words of the language.
    pub fn new() -> Registry {
        let mut r = Registry { words: vec![], by_name: HashMap::new(), sources: vec![], pack: "core".into() };
        for p in crate::vm::prims::all() {
            let f = p.f;
            // Core names are distinct by construction (a test checks it).
            let _ = r.add(p.name, p.aliases.to_vec(), p.effect.into(), p.doc.into(), Arc::new(f), p.fast);
        }
        r
    }

    /// Installs a pack; its words are tagged with `name` in the docs.
    pub fn install(&mut self, name: &str, pack: &dyn WordPack) -> Result<(), RegistryError> {
        let old = std::mem::replace(&mut self.pack, name.to_string());
        let r = pack.install(self);
        self.pack = old;
        r
    }

    /// Starts registering a native word: `reg.word("lf.render", "( -- )").doc("…").native(f)?`.
    pub fn word(&mut self, name: &str, effect: &str) -> WordBuilder<'_> {
        WordBuilder {
            reg: self,
            name: name.to_string(),
            effect: effect.to_string(),
            doc: String::new(),
            aliases: vec![],
        }
    }

    /// Registers words written in Back: the host submits `text` on every machine before user text.
    pub fn source(&mut self, name: &str, text: &str) {
        self.sources.push((name.to_string(), text.to_string()));
    }

    /// Registers a whole primitive table.
    pub fn prims(&mut self, table: &[Prim]) -> Result<(), RegistryError> {
        for p in table {
            let f = p.f;
            self.add(p.name, p.aliases.to_vec(), p.effect.into(), p.doc.into(), Arc::new(f), p.fast)?;
        }
        Ok(())
    }

    pub fn contains(&self, name: &str) -> bool {
        self.by_name.contains_key(name)
    }

    fn add(
        &mut self,
        name: &str,
        aliases: Vec<&str>,
        effect: String,
        doc: String,
        native: NativeFn,
        fast: Option<FastOp>,
    ) -> Result<(), RegistryError> {
        let id = WordId(self.words.len() as u32);
        let mut names: Vec<&str> = vec![name];
        names.extend(aliases.iter().copied());
        for n in &names {
            if self.by_name.contains_key(n) || names.iter().filter(|m| *m == n).count() > 1 {
                return Err(RegistryError(format!("duplicate word name `{n}`")));
            }
            let bad = n.is_empty()
                || n.chars().any(|c| matches!(c, ' ' | '\t' | '\n' | '\r' | '\x0C' | '\x0B' | '"'))
                || n.starts_with("/*")
                || crate::compiler::STRUCTURE_TOKENS.contains(n)
                || !matches!(crate::compiler::parse_number(n), Ok(None));
            if bad {
                return Err(RegistryError(format!("`{n}` cannot be the name of a word")));
            }
        }
        let leak = |n: &str| -> &'static str { Box::leak(n.to_string().into_boxed_str()) };
        let spellings: Vec<&'static Spelling> =
            names.iter().map(|n| &*Box::leak(Box::new(Spelling { word: id, name: leak(n) }))).collect();
        for s in &spellings {
            self.by_name.insert(s.name, s);
        }
        let name: &'static str = spellings[0].name;
        let aliases = spellings[1..].iter().map(|s| s.name).collect();
        self.words.push(WordDef { name, aliases, effect, doc, pack: self.pack.clone(), native, fast, spellings });
        Ok(())
    }

    /// Freezes the table. Fails only if a core word the VM needs is missing.
    pub fn finish(self) -> Result<Arc<Builtins>, RegistryError> {
        let get =
            |n: &str| self.by_name.get(n).copied().ok_or_else(|| RegistryError(format!("core word `{n}` missing")));
        let core = CoreWords {
            quote: get("'")?,
            open: get("[")?,
            close: get("]")?,
            end_args: get("endArgs")?,
            ift: get("ift")?,
            ifte: get("ifte")?,
            yield_: get("yield")?,
            while_: get("while")?,
            while_collapsed: get("whileCollapsed")?,
            replicate: get("replicateWord")?,
            pop: get("pop")?,
            now: get("now")?,
            swap: get("swap")?,
            minus: get("-")?,
            plus: get("+")?,
            times: get("*")?,
            end_catch: get("endCatch")?,
        };
        Ok(Arc::new(Builtins { words: self.words, by_name: self.by_name, sources: self.sources, core }))
    }
}

/// Builder returned by [`Registry::word`].
pub struct WordBuilder<'r> {
    reg: &'r mut Registry,
    name: String,
    effect: String,
    doc: String,
    aliases: Vec<String>,
}

impl WordBuilder<'_> {
    pub fn doc(mut self, text: &str) -> Self {
        self.doc = text.to_string();
        self
    }

    pub fn alias(mut self, name: &str) -> Self {
        self.aliases.push(name.to_string());
        self
    }

    /// Registers the word with its native; a duplicate name is an error.
    pub fn native<F>(self, f: F) -> Result<(), RegistryError>
    where
        F: Fn(&mut Ctx) -> Result<(), RuntimeError> + Send + Sync + 'static,
    {
        let aliases: Vec<&str> = self.aliases.iter().map(String::as_str).collect();
        self.reg.add(&self.name, aliases, self.effect, self.doc, Arc::new(f), None)
    }
}

/// Control requests a native hands to the interpreter (a native frame in the VM; the inserted
/// forms of §7.3 inside a thread).
#[derive(Debug)]
pub(crate) enum Control {
    While {
        cond: Rc<Compound>,
        body: Rc<Compound>,
        collapsed: bool,
    },
    Replicate {
        x: Value,
        n: i64,
    },
    Map {
        list: Rc<Compound>,
        f: Value,
    },
    Filter {
        list: Rc<Compound>,
        p: Value,
    },
    Time {
        x: Value,
        t0: f64,
    },
    Call(Rc<Compound>),
    /// `accumulate`, `sum`, `prod`: push the elements, then execute f n-1 times.
    Accumulate {
        list: Rc<Compound>,
        f: Value,
    },
    /// Code that runs next: in a thread it goes to the front of C (the waits' `t waitUntil`).
    Insert(Vec<Value>),
    /// `catch`: execute x with the data stack saved; a runtime error inside restores it.
    Catch(Value),
}

/// Values a native popped before asking to execute something: if that execution fails at
/// once, they go back on the stack (the restore rule for `exec`, `slip`, `ift`, `ifte`).
#[derive(Debug, Default)]
pub(crate) enum Undo {
    #[default]
    None,
    One(Value),
    Two(Value, Value),
    Three(Value, Value, Value),
}

impl Undo {
    pub(crate) fn restore(self, stack: &mut Vec<Value>) {
        match self {
            Undo::None => {}
            Undo::One(a) => stack.push(a),
            Undo::Two(a, b) => stack.extend([a, b]),
            Undo::Three(a, b, c) => stack.extend([a, b, c]),
        }
    }
}

/// What a native asked for besides its stack effect.
#[derive(Debug, Default)]
pub(crate) enum Effect {
    #[default]
    None,
    Exec(Value, Undo),
    Control(Control),
    /// Not finished: keep the top `args` values with the word and poll it again later.
    Pending {
        args: usize,
        deadline: Option<f64>,
        spin: bool,
    },
    ClearCallStack,
    PrintStacks,
    Yield,
    /// The word whose body is running fails as a whole (`expectArgs`, `wordError`); `arg` is
    /// what the asking native popped, put back if no word is running (the restore rule).
    FailAsWord {
        failure: WordFailure,
        arg: Value,
    },
}

/// Why a word written in Back fails, worded once its name is known: the innermost compound
/// frame that a symbol called, which the VM unwinds so the word fails as a builtin would.
#[derive(Debug)]
pub(crate) enum WordFailure {
    /// `` `W` MESSAGE ``
    Message(String),
    /// ``stack underflow: `W` needs N values, found M``
    Underflow { need: usize, found: usize },
    /// `` `W` expected DESC, found R1 and R2 ``
    Type { desc: String, found: String },
}

impl WordFailure {
    pub(crate) fn message(&self, word: &str) -> String {
        match self {
            WordFailure::Message(m) => format!("`{word}` {m}"),
            WordFailure::Underflow { need, found } => {
                let vals = if *need == 1 { "value" } else { "values" };
                format!("stack underflow: `{word}` needs {need} {vals}, found {found}")
            }
            WordFailure::Type { desc, found } => format!("`{word}` expected {desc}, found {found}"),
        }
    }
}

/// Per-machine state that packs keep (robot handles, vision state), keyed by type.
#[derive(Default)]
pub struct Extensions {
    map: HashMap<std::any::TypeId, Box<dyn Any>>,
}

impl Extensions {
    pub fn insert<T: Any>(&mut self, v: T) {
        self.map.insert(std::any::TypeId::of::<T>(), Box::new(v));
    }

    pub fn get<T: Any>(&self) -> Option<&T> {
        self.map.get(&std::any::TypeId::of::<T>()).and_then(|b| b.downcast_ref())
    }

    pub fn get_mut<T: Any>(&mut self) -> Option<&mut T> {
        self.map.get_mut(&std::any::TypeId::of::<T>()).and_then(|b| b.downcast_mut())
    }
}

/// What a native word sees: the data stack it acts on (the machine's, or a thread's own) and the
/// machine. Check every argument (`args`, `type_error`) before popping, so a failure loses nothing.
pub struct Ctx<'a> {
    pub(crate) stack: &'a mut Vec<Value>,
    pub(crate) m: &'a mut Machine,
    pub(crate) builtins: &'a Builtins,
    pub(crate) word: &'static Spelling,
    pub(crate) effect: Effect,
    pub(crate) in_thread: bool,
    /// The source of the running op, when known (for `import`).
    pub(crate) origin: Option<&'a Rc<crate::span::Source>>,
}

impl<'a> Ctx<'a> {
    /// The word as the user spelled it.
    pub fn word_name(&self) -> &'static str {
        self.word.name
    }

    pub fn builtins(&self) -> &Builtins {
        self.builtins
    }

    pub fn depth(&self) -> usize {
        self.stack.len()
    }

    pub fn in_thread(&self) -> bool {
        self.in_thread
    }

    /// The value `i` places below the top (0 is the top).
    pub fn peek(&self, i: usize) -> Option<&Value> {
        self.stack.len().checked_sub(i + 1).and_then(|k| self.stack.get(k))
    }

    /// The whole stack, bottom first (for words such as `depth`).
    pub fn stack(&self) -> &[Value] {
        self.stack
    }

    /// `stack underflow: `W` needs N values, found M` unless n values are there.
    pub fn need(&self, n: usize) -> Result<(), RuntimeError> {
        if self.stack.len() < n {
            let vals = if n == 1 { "value".to_string() } else { "values".to_string() };
            return Err(RuntimeError::new(format!(
                "stack underflow: `{}` needs {n} {vals}, found {}",
                self.word.name,
                self.stack.len()
            )));
        }
        Ok(())
    }

    /// The top `n` values, deepest first, after checking they are there.
    pub fn args(&self, n: usize) -> Result<&[Value], RuntimeError> {
        self.need(n)?;
        Ok(&self.stack[self.stack.len() - n..])
    }

    /// `` `W` expected DESC, found R1 and R2 `` for the top `n` values.
    pub fn type_error(&self, desc: &str, n: usize) -> RuntimeError {
        let k = n.min(self.stack.len());
        let reprs: Vec<String> = self.stack[self.stack.len() - k..].iter().map(Value::short_repr).collect();
        RuntimeError::new(format!("`{}` expected {desc}, found {}", self.word.name, list_and(&reprs)))
    }

    /// `` `W`: MESSAGE ``
    pub fn error(&self, msg: impl fmt::Display) -> RuntimeError {
        RuntimeError::new(format!("`{}`: {msg}", self.word.name))
    }

    /// Pops one value (an underflow error if there is none).
    pub fn pop(&mut self) -> Result<Value, RuntimeError> {
        self.need(1)?;
        self.stack.pop().ok_or_else(|| RuntimeError::internal("pop of an empty stack"))
    }

    /// Removes the top `n` values (after they have been checked).
    pub fn drop_args(&mut self, n: usize) {
        let k = self.stack.len().saturating_sub(n);
        self.stack.truncate(k);
    }

    pub fn push(&mut self, v: Value) {
        self.stack.push(v);
    }

    pub fn push_int(&mut self, i: i64) {
        self.stack.push(Value::Int(i));
    }

    pub fn push_double(&mut self, d: f64) {
        self.stack.push(Value::Double(d));
    }

    pub fn push_bool(&mut self, b: bool) {
        self.stack.push(Value::Int(b as i64));
    }

    /// Checks the top `n` values with `f` (None → the type error with `desc`), without popping.
    pub fn check<T>(&self, n: usize, desc: &str, f: impl FnOnce(&[Value]) -> Option<T>) -> Result<T, RuntimeError> {
        let a = self.args(n)?;
        f(a).ok_or_else(|| self.type_error(desc, n))
    }

    /// Like [`Ctx::check`], then pops the `n` values.
    pub fn take<T>(&mut self, n: usize, desc: &str, f: impl FnOnce(&[Value]) -> Option<T>) -> Result<T, RuntimeError> {
        let t = self.check(n, desc, f)?;
        self.drop_args(n);
        Ok(t)
    }

    /// Pops `N` numbers as f64 (*DESC* for the error, e.g. `two numbers`).
    pub fn numbers<const N: usize>(&mut self, desc: &str) -> Result<[f64; N], RuntimeError> {
        self.take(N, desc, |a| {
            let mut out = [0.0; N];
            for (o, v) in out.iter_mut().zip(a) {
                *o = v.as_f64()?;
            }
            Some(out)
        })
    }

    /// Pops one number as f64 (`a number`).
    pub fn pop_number(&mut self) -> Result<f64, RuntimeError> {
        self.take(1, "a number", |a| a[0].as_f64())
    }

    /// Pops one Int (`an integer`; a Double is a type error).
    pub fn pop_int(&mut self) -> Result<i64, RuntimeError> {
        self.take(1, "an integer", |a| a[0].as_int())
    }

    /// Pops one String (`a string`).
    pub fn pop_string(&mut self) -> Result<Rc<String>, RuntimeError> {
        self.take(1, "a string", |a| match &a[0] {
            Value::Str(s) => Some(s.clone()),
            _ => None,
        })
    }

    /// Pops one compound (`a list`).
    pub fn pop_list(&mut self) -> Result<Rc<Compound>, RuntimeError> {
        self.take(1, "a list", |a| a[0].as_list().cloned())
    }

    /// Pops one EePose (`a pose`).
    pub fn pop_pose(&mut self) -> Result<[f64; 7], RuntimeError> {
        self.take(1, "a pose", |a| a[0].as_pose().copied())
    }

    /// Pops the values above the nearest `endArgs` marker and the marker; top value first (§6.11).
    pub fn pop_variadic(&mut self) -> Result<Vec<Value>, RuntimeError> {
        let marker = self.builtins.core.end_args.word;
        let pos = self.stack.iter().rposition(|v| matches!(v, Value::Word(w) if w.word == marker));
        let Some(pos) = pos else {
            return Err(RuntimeError::new(format!("`{}` found no `endArgs` on the stack", self.word.name)));
        };
        let mut vals: Vec<Value> = self.stack.drain(pos..).skip(1).collect();
        vals.reverse();
        Ok(vals)
    }

    /// Executes `v` (§4.3) once this native returns; inside a thread it goes to the front of C.
    pub fn exec(&mut self, v: Value) {
        self.effect = Effect::Exec(v, Undo::None);
    }

    /// Like [`Ctx::exec`], for a native that popped `undo`: they go back if `v` fails at once.
    pub(crate) fn exec_undo(&mut self, v: Value, undo: Undo) {
        self.effect = Effect::Exec(v, undo);
    }

    /// A pending native: not finished. The top `args` values stay with the word, which is polled
    /// again on later ticks (re-run with those values pushed back) until it finishes or fails.
    /// With a deadline the tick ends `Waiting(t)`, otherwise `Yielded`.
    pub fn wait(&mut self, args: usize, deadline: Option<f64>) {
        self.effect = Effect::Pending { args: args.min(self.stack.len()), deadline, spin: false };
    }

    pub(crate) fn spin(&mut self, args: usize) {
        self.effect = Effect::Pending { args: args.min(self.stack.len()), deadline: None, spin: true };
    }

    pub(crate) fn control(&mut self, c: Control) {
        self.effect = Effect::Control(c);
    }

    pub(crate) fn set_effect(&mut self, e: Effect) {
        self.effect = e;
    }

    /// The machine's clock, in seconds.
    pub fn now(&self) -> f64 {
        self.m.clock.now()
    }

    pub fn machine_name(&self) -> &str {
        &self.m.name
    }

    /// The machine's output (stdout in the CLI).
    pub fn output(&mut self) -> &mut dyn Write {
        &mut *self.m.out
    }

    /// Writes one line to the machine's output.
    pub fn print_line(&mut self, text: &str) {
        let _ = writeln!(self.m.out, "{text}");
    }

    /// Pauses the machine once this word finishes (robots' e-stop).
    pub fn request_pause(&mut self) {
        self.m.request_pause();
    }

    /// Per-machine pack state.
    pub fn ext<T: Any>(&mut self) -> Option<&mut T> {
        self.m.ext.get_mut::<T>()
    }

    /// Queues program text for the machine `to` (§8); an error names the unknown machine.
    pub fn send_program(&mut self, text: &str, to: &str) -> Result<crate::host::Delivery, String> {
        self.m.post.send(&self.m.name, to, text)
    }

    pub(crate) fn core(&self) -> &CoreWords {
        &self.builtins.core
    }
}

/// `a`, `a and b`, `a, b and c`.
pub(crate) fn list_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}
