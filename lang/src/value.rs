//! Runtime values (§3): kinds, truth, `repr`/`to_string`, equality and ordering.

use crate::bytecode::Chunk;
use crate::dictionary::{symbol_name, Spelling, SymbolId};
use std::cell::{OnceCell, RefCell};
use std::cmp::Ordering;
use std::collections::VecDeque;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::rc::Rc;

/// One Back value: 8 bytes of payload plus a tag (pinned to 16 bytes by a test).
#[derive(Clone, Debug)]
pub enum Value {
    Int(i64),
    Double(f64),
    Str(Rc<String>),
    Symbol(SymbolId),
    /// A builtin word, remembering how it was spelled. The `[` and `endArgs` markers are word references.
    Word(&'static Spelling),
    Compound(Rc<Compound>),
    EePose(Rc<[f64; 7]>),
    ArmPose(Rc<[f64; 7]>),
    Thread(Rc<Thread>),
    File(Rc<FileHandle>),
}

/// A quoted list of elements, which is also code. Its bytecode is built once, on first call.
#[derive(Debug, Default)]
pub struct Compound {
    pub elems: Vec<Value>,
    pub help: Option<Rc<String>>,
    /// Nesting depth: 1 for a compound with no compound or thread inside.
    pub depth: u32,
    pub(crate) chunk: OnceCell<Chunk>,
}

impl Compound {
    pub fn new(elems: Vec<Value>) -> Compound {
        let depth = 1 + elems.iter().map(Value::nesting).max().unwrap_or(0);
        Compound { elems, help: None, depth, chunk: OnceCell::new() }
    }

    pub fn with_help(elems: Vec<Value>, help: Option<Rc<String>>) -> Compound {
        Compound { help, ..Compound::new(elems) }
    }

    pub fn chunk_if_built(&self) -> Option<&Chunk> {
        self.chunk.get()
    }
}

/// A thread (§7): its own data stack and its own code, next item first.
#[derive(Clone, Debug, Default)]
pub struct Thread {
    pub data: Vec<Value>,
    pub code: VecDeque<Value>,
}

impl Thread {
    pub fn depth(&self) -> u32 {
        1 + self.data.iter().chain(self.code.iter()).map(Value::nesting).max().unwrap_or(0)
    }
}

/// An open (or closed) file, shared by every copy of its handle.
#[derive(Debug)]
pub struct FileHandle {
    pub path: String,
    pub(crate) state: RefCell<FileState>,
}

#[derive(Debug)]
pub(crate) enum FileState {
    Reader(BufReader<File>),
    Writer(BufWriter<File>),
    Closed,
}

impl FileHandle {
    pub(crate) fn new(path: String, state: FileState) -> FileHandle {
        FileHandle { path, state: RefCell::new(state) }
    }
}

/// The kind of a value, as used in messages and by `Ctx`'s typed pops.
impl Value {
    pub fn str(s: impl Into<String>) -> Value {
        Value::Str(Rc::new(s.into()))
    }

    pub fn compound(elems: Vec<Value>) -> Value {
        Value::Compound(Rc::new(Compound::new(elems)))
    }

    pub fn nesting(&self) -> u32 {
        match self {
            Value::Compound(c) => c.depth,
            Value::Thread(t) => t.depth(),
            _ => 0,
        }
    }

    /// Truth (§3.2): Int 0 and Double ±0.0 are false, everything else is true.
    pub fn truthy(&self) -> bool {
        match self {
            Value::Int(i) => *i != 0,
            Value::Double(d) => *d != 0.0,
            _ => true,
        }
    }

    pub fn is_number(&self) -> bool {
        matches!(self, Value::Int(_) | Value::Double(_))
    }

    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Double(d) => Some(*d),
            _ => None,
        }
    }

    pub fn as_int(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_list(&self) -> Option<&Rc<Compound>> {
        match self {
            Value::Compound(c) => Some(c),
            _ => None,
        }
    }

    pub fn as_pose(&self) -> Option<&[f64; 7]> {
        match self {
            Value::EePose(p) => Some(p),
            _ => None,
        }
    }

    /// The canonical text of the value (§3.3).
    pub fn repr(&self) -> String {
        let mut s = String::new();
        self.write_repr(&mut s);
        s
    }

    /// The repr, or `None` once it would pass `limit` bytes (it stops there: no huge buffers).
    pub fn repr_within(&self, limit: usize) -> Option<String> {
        let mut s = String::new();
        self.write_repr_capped(&mut s, limit).then_some(s)
    }

    /// The text of `print`, or `None` once it would pass `limit` bytes.
    pub fn to_text_within(&self, limit: usize) -> Option<String> {
        match self {
            Value::Str(s) => (s.len() <= limit).then(|| s.to_string()),
            v => v.repr_within(limit),
        }
    }

    /// The repr cut to 60 characters with `…`, as used in error messages (§5.2).
    pub fn short_repr(&self) -> String {
        let mut r = String::new();
        self.write_repr_capped(&mut r, 64 * 4);
        if r.chars().count() > 60 {
            let mut cut: String = r.chars().take(59).collect();
            cut.push('…');
            cut
        } else {
            r
        }
    }

    /// The text that `+` and `print` use: raw for a String, the repr otherwise.
    pub fn to_text(&self) -> String {
        match self {
            Value::Str(s) => s.to_string(),
            v => v.repr(),
        }
    }

    pub fn write_repr(&self, out: &mut String) {
        self.write_repr_capped(out, usize::MAX);
    }

    /// Appends the repr; stops and returns `false` as soon as `out` is longer than `limit`.
    pub fn write_repr_capped(&self, out: &mut String, limit: usize) -> bool {
        if out.len() > limit {
            return false;
        }
        match self {
            Value::Int(i) => {
                let _ = write!(out, "{i}");
            }
            Value::Double(d) => out.push_str(&format_double(*d)),
            Value::Str(s) => write_string_repr_capped(s, out, limit),
            Value::Symbol(s) => out.push_str(symbol_name(*s)),
            Value::Word(w) => out.push_str(w.name),
            Value::Compound(c) => {
                out.push('(');
                for e in &c.elems {
                    out.push(' ');
                    if !e.write_repr_capped(out, limit) {
                        return false;
                    }
                }
                out.push_str(" )");
                if let Some(h) = &c.help {
                    out.push(' ');
                    write_string_repr(h, out);
                    out.push_str(" setHelp");
                }
            }
            Value::EePose(p) | Value::ArmPose(p) => {
                for (i, x) in p.iter().enumerate() {
                    if i > 0 {
                        out.push(' ');
                    }
                    out.push_str(&format_double(*x));
                }
                out.push_str(if matches!(self, Value::EePose(_)) { " createEEPose" } else { " createArmPose" });
            }
            Value::Thread(t) => {
                out.push('{');
                for e in &t.data {
                    out.push(' ');
                    if !e.write_repr_capped(out, limit) {
                        return false;
                    }
                }
                out.push_str(" |B");
                for e in &t.code {
                    out.push(' ');
                    if !e.write_repr_capped(out, limit) {
                        return false;
                    }
                }
                out.push_str(" }");
            }
            Value::File(f) => {
                out.push_str("<file ");
                write_string_repr(&f.path, out);
                out.push('>');
            }
        }
        out.len() <= limit
    }

    /// Equality `=` (§3.4): symmetric, exact, never an error.
    pub fn equals(&self, other: &Value) -> bool {
        use Value::*;
        match (self, other) {
            (Int(_) | Double(_), Int(_) | Double(_)) => num_cmp(self, other) == Some(Ordering::Equal),
            (Str(a), Str(b)) => a == b,
            (Symbol(a), Symbol(b)) => a == b,
            (Word(a), Word(b)) => a.word == b.word,
            (Compound(a), Compound(b)) => {
                Rc::ptr_eq(a, b)
                    || (a.elems.len() == b.elems.len() && a.elems.iter().zip(&b.elems).all(|(x, y)| x.equals(y)))
            }
            (Thread(a), Thread(b)) => {
                a.data.len() == b.data.len()
                    && a.code.len() == b.code.len()
                    && a.data.iter().zip(&b.data).all(|(x, y)| x.equals(y))
                    && a.code.iter().zip(&b.code).all(|(x, y)| x.equals(y))
            }
            (EePose(a), EePose(b)) | (ArmPose(a), ArmPose(b)) => a == b,
            (File(a), File(b)) => Rc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// Identity for the round-trip law (§3.6): like `=`, but NaN matches NaN and help must match.
    pub fn identical(&self, other: &Value) -> bool {
        use Value::*;
        match (self, other) {
            (Int(a), Int(b)) => a == b,
            (Double(a), Double(b)) => (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits(),
            (Compound(a), Compound(b)) => {
                a.help == b.help
                    && a.elems.len() == b.elems.len()
                    && a.elems.iter().zip(&b.elems).all(|(x, y)| x.identical(y))
            }
            (Thread(a), Thread(b)) => {
                a.data.len() == b.data.len()
                    && a.code.len() == b.code.len()
                    && a.data.iter().zip(&b.data).all(|(x, y)| x.identical(y))
                    && a.code.iter().zip(&b.code).all(|(x, y)| x.identical(y))
            }
            (EePose(a), EePose(b)) | (ArmPose(a), ArmPose(b)) => {
                a.iter().zip(b.iter()).all(|(x, y)| (x.is_nan() && y.is_nan()) || x.to_bits() == y.to_bits())
            }
            _ => self.equals(other),
        }
    }
}

/// Compares two numbers by exact mathematical value; `None` when either is NaN (or not a number).
pub fn num_cmp(a: &Value, b: &Value) -> Option<Ordering> {
    match (a, b) {
        (Value::Int(x), Value::Int(y)) => Some(x.cmp(y)),
        (Value::Double(x), Value::Double(y)) => x.partial_cmp(y),
        (Value::Int(x), Value::Double(y)) => int_double_cmp(*x, *y),
        (Value::Double(x), Value::Int(y)) => int_double_cmp(*y, *x).map(Ordering::reverse),
        _ => None,
    }
}

/// `a` compared with `b`, exactly: the Int is never rounded.
fn int_double_cmp(a: i64, b: f64) -> Option<Ordering> {
    if b.is_nan() {
        return None;
    }
    if b >= 9_223_372_036_854_775_808.0 {
        return Some(Ordering::Less);
    }
    if b < -9_223_372_036_854_775_808.0 {
        return Some(Ordering::Greater);
    }
    let t = b.trunc();
    Some(match a.cmp(&(t as i64)) {
        Ordering::Equal if b > t => Ordering::Less,
        Ordering::Equal if b < t => Ordering::Greater,
        o => o,
    })
}

/// The shortest round-trip form, always recognisable as a Double (§3.3).
pub fn format_double(d: f64) -> String {
    if d.is_nan() {
        "nan".to_string()
    } else {
        format!("{d:?}")
    }
}

fn write_string_repr(s: &str, out: &mut String) {
    write_string_repr_capped(s, out, usize::MAX);
}

/// Writes a string literal, stopping early once `out` passes `limit` bytes.
fn write_string_repr_capped(s: &str, out: &mut String, limit: usize) {
    out.push('"');
    for (i, c) in s.chars().enumerate() {
        if i % 4096 == 0 && out.len() > limit {
            return;
        }
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_is_sixteen_bytes() {
        assert!(std::mem::size_of::<Value>() <= 16);
    }

    #[test]
    fn doubles_print_as_spec() {
        let f = |d: f64| format_double(d);
        assert_eq!(f(6.0), "6.0");
        assert_eq!(f(1e15), "1000000000000000.0");
        assert_eq!(f(1e16), "1e16");
        assert_eq!(f(0.0001), "0.0001");
        assert_eq!(f(0.00001), "1e-5");
        assert_eq!(f(-0.0), "-0.0");
        assert_eq!(f(f64::NAN), "nan");
        assert_eq!(f(-f64::NAN), "nan");
        assert_eq!(f(f64::NEG_INFINITY), "-inf");
        assert_eq!(f(9223372036854775808.0), "9.223372036854776e18");
        assert_eq!(f(1.5e-7), "1.5e-7");
    }

    #[test]
    fn exact_number_comparison() {
        let c = |a: Value, b: Value| num_cmp(&a, &b);
        assert_eq!(c(Value::Int(9007199254740993), Value::Double(9007199254740992.0)), Some(Ordering::Greater));
        assert_eq!(c(Value::Double(2.5), Value::Int(2)), Some(Ordering::Greater));
        assert_eq!(c(Value::Int(i64::MAX), Value::Double(9223372036854775808.0)), Some(Ordering::Less));
        assert_eq!(c(Value::Int(0), Value::Double(-0.0)), Some(Ordering::Equal));
        assert_eq!(c(Value::Int(1), Value::Double(f64::NAN)), None);
    }
}
