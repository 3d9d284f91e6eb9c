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
    /// Superinstruction for `k +` (and `-` `*` `<` `>` `<=` `>=`) on an Int: `( a -- r )`. The
    /// next op stays in place: run as a single word (step mode, or a non-Int operand) this op is
    /// just `PushInt(k)` and the next op runs on its own.
    IntThen(i64, FastOp),
    /// Superinstruction for `( t ) ( e ) ifte` with two compound literals: `( cond -- … )` calls
    /// one of them directly. Run as a single word it is `PushConst(t)`.
    IfteConst(u32, u32),
    /// Superinstruction for `( t ) ift` with a compound literal: `( cond -- … )`. Run as a single
    /// word it is `PushConst(t)`.
    IftConst(u32),
}

impl Op {
    /// What this op does when it runs as one word on its own (a superinstruction's first word).
    pub fn single(self) -> Op {
        match self {
            Op::IntThen(k, _) => Op::PushInt(k),
            Op::IfteConst(t, _) | Op::IftConst(t) => Op::PushConst(t),
            op => op,
        }
    }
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
    fuse(&mut c);
    c
}

/// Peephole pass: marks the first op of frequent sequences as a superinstruction (see [`Op`]).
fn fuse(c: &mut Chunk) {
    let is_compound = |c: &Chunk, k: u32| matches!(c.consts.get(k as usize), Some(Value::Compound(_)));
    for i in 0..c.ops.len() {
        let next = c.ops.get(i + 1).copied();
        let fused = match (c.ops[i], next, c.ops.get(i + 2).copied()) {
            (
                Op::PushInt(k),
                Some(Op::Fast(
                    f @ (FastOp::Add | FastOp::Sub | FastOp::Mul | FastOp::Lt | FastOp::Gt | FastOp::Le | FastOp::Ge),
                    _,
                )),
                _,
            ) => Some(Op::IntThen(k, f)),
            (Op::PushConst(t), Some(Op::PushConst(e)), Some(Op::Fast(FastOp::Ifte, _)))
                if is_compound(c, t) && is_compound(c, e) =>
            {
                Some(Op::IfteConst(t, e))
            }
            (Op::PushConst(t), Some(Op::Fast(FastOp::Ift, _)), _) if is_compound(c, t) => Some(Op::IftConst(t)),
            _ => None,
        };
        if let Some(op) = fused {
            c.ops[i] = op;
        }
    }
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
            Op::IntThen(k, f) => format!("int_then {k} {f:?} (with the next op)"),
            Op::IfteConst(t, e) => {
                for k in [t, e] {
                    if let Some(Value::Compound(cc)) = chunk.consts.get(*k as usize) {
                        nested.push((format!("{title}/{ip}#{k}"), cc.clone()));
                    }
                }
                format!("ifte_const #{t} #{e} (with the next 2 ops)")
            }
            Op::IftConst(t) => {
                if let Some(Value::Compound(cc)) = chunk.consts.get(*t as usize) {
                    nested.push((format!("{title}/{ip}#{t}"), cc.clone()));
                }
                format!("ift_const #{t} (with the next op)")
            }
        };
        let mut line_info = String::new();
        if let (Some(src), Some(sp)) = (&chunk.source, chunk.span(ip)) {
            let (line, _) = src.line_col(sp.start);
            line_info = format!("  line {line}");
            if line != last_line {
                line_info.push_str(&format!("  | {}", src.line_text(line).trim()));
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
