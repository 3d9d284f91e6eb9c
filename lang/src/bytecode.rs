//! Bytecode: the typed [`Op`] enum, [`Chunk`] (ops, constants, ip→span map) and the lowering of a
//! body's elements to ops, which source bodies and run-time compounds share.

use crate::dictionary::{Builtins, Spelling, SymbolId};
use crate::span::{Source, Span};
use crate::value::Value;
use std::fmt::Write as _;
use std::rc::Rc;

/// Frequent words with a dedicated op. Each falls back to the word's own native on anything but the
/// common case, so semantics and messages have one source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FastOp {
    /// `+ ( a b -- r )`
    Add,
    /// `- ( a b -- r )`
    Sub,
    /// `* ( a b -- r )`
    Mul,
    /// `< ( a b -- flag )`
    Lt,
    /// `> ( a b -- flag )`
    Gt,
    /// `<= ( a b -- flag )`
    Le,
    /// `>= ( a b -- flag )`
    Ge,
    /// `= ( a b -- flag )`
    Eq,
    /// `dup ( x -- x x )`
    Dup,
    /// `swap ( a b -- b a )`
    Swap,
    /// `pop ( x -- )`
    Pop,
    /// `over ( a b -- a b a )`
    Over,
    /// `ift ( cond then -- … )`
    Ift,
    /// `ifte ( cond then else -- … )`
    Ifte,
}

/// One instruction. Every op is one *word* of §4.5 (a `'` and its operand are one op).
#[derive(Clone, Copy, Debug)]
pub enum Op {
    /// `( -- i )` push an Int literal.
    PushInt(i64),
    /// `( -- d )` push a Double literal.
    PushDouble(f64),
    /// `( -- x )` push constant `k` (a string, pose, compound or thread literal) as data.
    PushConst(u32),
    /// `( -- x )` `' x`: push constant `k` unrun, whatever it is.
    Quote(u32),
    /// `( -- )` a `'` with nothing after it in a run-time compound: an error when it runs.
    DanglingQuote,
    /// `( … -- … )` run a builtin word through its native.
    Word(&'static Spelling),
    /// `( … -- … )` a frequent builtin, handled in the dispatch loop.
    Fast(FastOp, &'static Spelling),
    /// `( … -- … )` resolve the symbol (a variable) and execute its value.
    Symbol(SymbolId),
}

/// The compiled form of one body.
#[derive(Clone, Debug, Default)]
pub struct Chunk {
    pub ops: Vec<Op>,
    pub consts: Vec<Value>,
    /// The span of each op; empty for bodies built at run time.
    pub spans: Vec<Span>,
    /// The index of the first element of each op (for call-stack displays).
    pub elem_of: Vec<u32>,
    pub source: Option<Rc<Source>>,
}

impl Chunk {
    pub fn span(&self, ip: usize) -> Option<Span> {
        self.spans.get(ip).copied()
    }
}

/// Lowers elements to ops. `spans` (one per element) are given for bodies compiled from source.
pub fn lower(builtins: &Builtins, elems: &[Value], spans: Option<&[Span]>, source: Option<Rc<Source>>) -> Chunk {
    let mut c = Chunk { source, ..Chunk::default() };
    let quote = builtins.core.quote.word;
    let mut i = 0;
    while i < elems.len() {
        let start = i;
        let op = match &elems[i] {
            Value::Word(w) if w.word == quote => {
                if let Some(x) = elems.get(i + 1) {
                    i += 1;
                    c.consts.push(x.clone());
                    Op::Quote(c.consts.len() as u32 - 1)
                } else {
                    Op::DanglingQuote
                }
            }
            Value::Int(n) => Op::PushInt(*n),
            Value::Double(d) => Op::PushDouble(*d),
            Value::Word(w) => match builtins.word(w.word).and_then(|d| d.fast) {
                Some(f) => Op::Fast(f, w),
                None => Op::Word(w),
            },
            Value::Symbol(s) => Op::Symbol(*s),
            other => {
                c.consts.push(other.clone());
                Op::PushConst(c.consts.len() as u32 - 1)
            }
        };
        c.ops.push(op);
        c.elem_of.push(start as u32);
        if let Some(sp) = spans {
            c.spans.push(sp.get(start).copied().unwrap_or_default());
        }
        i += 1;
    }
    c
}

/// The `--disasm` listing of a chunk and, after it, of every compound constant inside it.
pub fn disassemble(chunk: &Chunk, title: &str, out: &mut String) {
    let mut nested: Vec<(String, Rc<crate::value::Compound>)> = Vec::new();
    let _ = writeln!(out, "== {title} ({} ops) ==", chunk.ops.len());
    let mut last_line = 0;
    for (ip, op) in chunk.ops.iter().enumerate() {
        let text = match op {
            Op::PushInt(n) => format!("push_int {n}"),
            Op::PushDouble(d) => format!("push_double {}", crate::value::format_double(*d)),
            Op::PushConst(k) | Op::Quote(k) => {
                let v = chunk.consts.get(*k as usize);
                if let Some(Value::Compound(cc)) = v {
                    nested.push((format!("{title}/{ip}"), cc.clone()));
                }
                let name = if matches!(op, Op::Quote(_)) { "quote" } else { "push_const" };
                format!("{name} #{k} {}", v.map(|v| v.short_repr()).unwrap_or_default())
            }
            Op::DanglingQuote => "dangling_quote".to_string(),
            Op::Word(w) => format!("word {}", w.name),
            Op::Fast(f, w) => format!("fast {:?} ({})", f, w.name),
            Op::Symbol(s) => format!("symbol {}", crate::dictionary::symbol_name(*s)),
        };
        let mut line_info = String::new();
        if let (Some(src), Some(sp)) = (&chunk.source, chunk.span(ip)) {
            let (line, _) = src.line_col(sp.start);
            if line != last_line {
                line_info = format!("  ; {}:{} | {}", src.name, line, src.line_text(line).trim());
                last_line = line;
            }
        }
        let _ = writeln!(out, "{ip:4}  {text:<40}{line_info}");
    }
    for (name, cc) in nested {
        if let Some(ch) = cc.chunk_if_built() {
            out.push('\n');
            disassemble(ch, &name, out);
        }
    }
}
