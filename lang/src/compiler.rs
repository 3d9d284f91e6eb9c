//! The compiler: tokens → elements (with constructor folding, §2.6) → bytecode, for one submission.
//! A submission compiles completely or not at all.

use crate::bytecode::lower;
use crate::dictionary::{intern, Builtins, Spelling};
use crate::error::{CompileError, CompileErrorKind as K};
use crate::lexer::{lex, Token};
use crate::span::{Source, Span};
use crate::value::{Compound, Thread, Value};
use std::rc::Rc;

/// Brackets and braces may nest at most this deep (§2.5).
pub const MAX_NESTING: usize = 1000;

/// How an element arose, for constructor folding.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Lit {
    Number,
    Compound,
    Str,
    Other,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum BodyKind {
    Top,
    Paren,
    Brace,
}

struct Body {
    kind: BodyKind,
    open: Span,
    elems: Vec<Value>,
    spans: Vec<Span>,
    /// Per element: literal kind and whether it is the operand of a `'`.
    lits: Vec<(Lit, bool)>,
    /// The data part of a thread once `|B` has been seen.
    thread_data: Option<(Vec<Value>, Vec<Span>)>,
    /// A `'` is waiting for its operand.
    quote_pending: Option<Span>,
}

impl Body {
    fn new(kind: BodyKind, open: Span) -> Body {
        Body { kind, open, elems: vec![], spans: vec![], lits: vec![], thread_data: None, quote_pending: None }
    }
}

struct Compiler<'b> {
    builtins: &'b Builtins,
    source: Rc<Source>,
    bodies: Vec<Body>,
    /// Open top-level `[` markers (their spans), for the top-level check of §2.5.
    open_brackets: Vec<Span>,
    create_ee: Option<&'static Spelling>,
    create_arm: Option<&'static Spelling>,
    set_help: Option<&'static Spelling>,
}

/// Compiles a whole submission to a compound whose chunk is built (spans point into `source`).
pub fn compile(builtins: &Builtins, source: Rc<Source>) -> Result<Rc<Compound>, CompileError> {
    let src = source.clone();
    let tokens = lex(&src, &src.text)?;
    let mut c = Compiler {
        builtins,
        source,
        bodies: vec![Body::new(BodyKind::Top, Span::default())],
        open_brackets: vec![],
        create_ee: builtins.lookup("createEEPose"),
        create_arm: builtins.lookup("createArmPose"),
        set_help: builtins.lookup("setHelp"),
    };
    for (tok, span) in tokens {
        c.token(tok, span)?;
    }
    c.finish()
}

impl<'b> Compiler<'b> {
    fn err(&self, kind: K, msg: impl Into<String>, span: Span) -> CompileError {
        CompileError::new(kind, msg, &self.source, span)
    }

    fn top(&mut self) -> &mut Body {
        let n = self.bodies.len() - 1;
        &mut self.bodies[n]
    }

    fn token(&mut self, tok: Token<'_>, span: Span) -> Result<(), CompileError> {
        let bare = match tok {
            Token::Str(s) => return self.push(Value::str(s), span, Lit::Str),
            Token::Bare(b) => b,
        };
        if let Some(v) = parse_number(bare).map_err(|m| self.err(K::NumberOutOfRange, m, span))? {
            return self.push(v, span, Lit::Number);
        }
        match bare {
            "(" | "oP" => return self.open(BodyKind::Paren, span),
            "{" | "oB" => return self.open(BodyKind::Brace, span),
            ")" | "cP" => return self.close(BodyKind::Paren, bare, span),
            "}" | "cB" => return self.close(BodyKind::Brace, bare, span),
            "|B" | "sB" => return self.bar(bare, span),
            "*/" => return Err(self.err(K::Unmatched, "unmatched `*/`", span)),
            _ => {}
        }
        if let Some(mut sp) = self.builtins.lookup(bare) {
            // Ein's punctuation spellings are input aliases only: they print as `[`, `]` and `'`.
            if matches!(bare, "oSB" | "cSB" | "slide") {
                if let Some(primary) = self.builtins.word(sp.word).and_then(|d| d.spellings.first()) {
                    sp = primary;
                }
            }
            let core = self.builtins.core;
            if sp.word == core.quote.word {
                // A quoted `'` is an operand, not a new quote: `' '` pushes the quote word.
                let is_operand = self.top().quote_pending.is_some();
                self.push(Value::Word(sp), span, Lit::Other)?;
                if !is_operand {
                    self.top().quote_pending = Some(span);
                }
                return Ok(());
            }
            let at_top = self.bodies.len() == 1 && self.top().quote_pending.is_none();
            if at_top && sp.word == core.open.word {
                self.open_brackets.push(span);
            } else if at_top && sp.word == core.close.word && self.open_brackets.pop().is_none() {
                return Err(self.err(K::Unmatched, format!("unmatched `{bare}`"), span));
            }
            return self.push(Value::Word(sp), span, Lit::Other);
        }
        if is_identifier(bare) {
            return self.push(Value::Symbol(intern(bare)), span, Lit::Other);
        }
        let mut e = self.err(K::InvalidToken, format!("invalid token `{bare}`"), span);
        let names = self.builtins.all_names();
        // Short tokens such as `@` are close to too many punctuation words to suggest one.
        if let Some(m) = crate::suggest::close_match(bare, &names).filter(|_| bare.chars().count() >= 3) {
            e.help = Some(format!("did you mean `{m}`?"));
        }
        Err(e)
    }

    /// A `'` still waiting for its operand where a body ends is a compile error.
    fn dangling_check(&self) -> Result<(), CompileError> {
        match self.bodies.last().and_then(|b| b.quote_pending) {
            Some(q) => Err(self.err(K::DanglingQuote, "`'` needs a word after it", q)),
            None => Ok(()),
        }
    }

    fn open(&mut self, kind: BodyKind, span: Span) -> Result<(), CompileError> {
        if self.bodies.len() > MAX_NESTING {
            return Err(self.err(K::TooDeep, "nesting too deep", span));
        }
        self.bodies.push(Body::new(kind, span));
        Ok(())
    }

    fn bar(&mut self, bare: &str, span: Span) -> Result<(), CompileError> {
        self.dangling_check()?;
        let b = self.top();
        if b.kind != BodyKind::Brace {
            return Err(self.err(K::MisplacedBar, format!("`{bare}` outside `{{ }}`"), span));
        }
        if b.thread_data.is_some() {
            return Err(self.err(K::MisplacedBar, format!("second `{bare}` in one thread"), span));
        }
        let data = std::mem::take(&mut b.elems);
        let spans = std::mem::take(&mut b.spans);
        b.lits.clear();
        b.thread_data = Some((data, spans));
        Ok(())
    }

    fn close(&mut self, kind: BodyKind, bare: &str, span: Span) -> Result<(), CompileError> {
        if self.top().kind != kind {
            return Err(self.err(K::Unmatched, format!("unmatched `{bare}`"), span));
        }
        self.dangling_check()?;
        let body = match self.bodies.pop() {
            Some(b) => b,
            None => return Err(self.err(K::Unmatched, format!("unmatched `{bare}`"), span)),
        };
        let whole = Span { start: body.open.start, end: span.end };
        match kind {
            BodyKind::Paren => {
                let comp = Compound::new(body.elems);
                let chunk = lower(self.builtins, &comp.elems, Some(&body.spans), Some(self.source.clone()));
                let _ = comp.chunk.set(chunk);
                self.push(Value::Compound(Rc::new(comp)), whole, Lit::Compound)
            }
            _ => {
                let (data, code) = match body.thread_data {
                    Some((data, _)) => (data, body.elems),
                    None => (body.elems, vec![]),
                };
                let t = Thread { data, code: code.into() };
                self.push(Value::Thread(Rc::new(t)), whole, Lit::Other)
            }
        }
    }

    /// Adds an element to the innermost body, then folds constructors (§2.6).
    fn push(&mut self, v: Value, span: Span, lit: Lit) -> Result<(), CompileError> {
        let (ee, arm, sh) = (self.create_ee, self.create_arm, self.set_help);
        let b = self.top();
        let operand = b.quote_pending.take().is_some();
        if !operand {
            if let Value::Word(w) = &v {
                let n = b.elems.len();
                let is_ee = ee.is_some_and(|s| s.word == w.word);
                let is_arm = arm.is_some_and(|s| s.word == w.word);
                if (is_ee || is_arm) && n >= 7 && b.lits[n - 7..].iter().all(|&(l, op)| l == Lit::Number && !op) {
                    let mut f = [0.0f64; 7];
                    for (slot, e) in f.iter_mut().zip(&b.elems[n - 7..]) {
                        *slot = e.as_f64().unwrap_or(0.0);
                    }
                    let start = b.spans[n - 7].start;
                    b.elems.truncate(n - 7);
                    b.spans.truncate(n - 7);
                    b.lits.truncate(n - 7);
                    let pose = if is_ee { Value::EePose(Rc::new(f)) } else { Value::ArmPose(Rc::new(f)) };
                    b.elems.push(pose);
                    b.spans.push(Span { start, end: span.end });
                    b.lits.push((Lit::Other, false));
                    return Ok(());
                }
                if sh.is_some_and(|s| s.word == w.word)
                    && n >= 2
                    && b.lits[n - 2] == (Lit::Compound, false)
                    && b.lits[n - 1] == (Lit::Str, false)
                {
                    if let (Some(Value::Compound(c)), Some(Value::Str(h))) = (b.elems.get(n - 2), b.elems.get(n - 1)) {
                        let help = if h.is_empty() { None } else { Some(h.clone()) };
                        let folded = Compound { help, depth: c.depth, elems: c.elems.clone(), chunk: c.chunk.clone() };
                        let start = b.spans[n - 2].start;
                        b.elems.truncate(n - 2);
                        b.spans.truncate(n - 2);
                        b.lits.truncate(n - 2);
                        b.elems.push(Value::Compound(Rc::new(folded)));
                        b.spans.push(Span { start, end: span.end });
                        b.lits.push((Lit::Other, false));
                        return Ok(());
                    }
                }
            }
        }
        b.elems.push(v);
        b.spans.push(span);
        b.lits.push((lit, operand));
        Ok(())
    }

    fn finish(mut self) -> Result<Rc<Compound>, CompileError> {
        self.dangling_check()?;
        if self.bodies.len() > 1 {
            let b = self.top();
            let (open, what) = (b.open, if b.kind == BodyKind::Paren { "(" } else { "{" });
            let text = self.source.text.get(open.start as usize..open.end as usize).unwrap_or(what).to_string();
            return Err(self.err(K::Incomplete, format!("incomplete input: `{text}` is not closed"), open));
        }
        if let Some(&open) = self.open_brackets.last() {
            let text = self.source.text.get(open.start as usize..open.end as usize).unwrap_or("[").to_string();
            return Err(self.err(K::Incomplete, format!("incomplete input: `{text}` is not closed"), open));
        }
        let b = self.bodies.pop().unwrap_or_else(|| Body::new(BodyKind::Top, Span::default()));
        let comp = Compound::new(b.elems);
        let chunk = lower(self.builtins, &comp.elems, Some(&b.spans), Some(self.source.clone()));
        let _ = comp.chunk.set(chunk);
        Ok(Rc::new(comp))
    }
}

/// `[A-Za-z_][A-Za-z0-9_]*`
pub fn is_identifier(s: &str) -> bool {
    let mut cs = s.chars();
    matches!(cs.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && cs.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The spellings the compiler reads as structure (§2.5) rather than as words: no word may take
/// them, and no symbol in source can have them.
pub const STRUCTURE_TOKENS: &[&str] = &["(", ")", "{", "}", "|B", "oP", "cP", "oB", "cB", "sB", "*/"];

/// Reads a number token (§2.4): `Ok(None)` when the token is not a number at all.
pub fn parse_number(tok: &str) -> Result<Option<Value>, String> {
    let body = tok.strip_prefix(['+', '-']).unwrap_or(tok);
    let lower = body.to_ascii_lowercase();
    if matches!(lower.as_str(), "inf" | "infinity" | "nan") {
        let v: f64 = if lower == "nan" { f64::NAN } else { f64::INFINITY };
        return Ok(Some(Value::Double(if tok.starts_with('-') && lower != "nan" { -v } else { v })));
    }
    let bytes = body.as_bytes();
    let digits = |from: usize| bytes[from..].iter().take_while(|b| b.is_ascii_digit()).count();
    let int_len = digits(0);
    let mut i = int_len;
    let mut frac_len = 0;
    let mut has_point = false;
    if bytes.get(i) == Some(&b'.') {
        has_point = true;
        frac_len = digits(i + 1);
        i += 1 + frac_len;
    }
    if int_len == 0 && frac_len == 0 {
        return Ok(None);
    }
    let mut has_exp = false;
    if matches!(bytes.get(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        if matches!(bytes.get(j), Some(b'+' | b'-')) {
            j += 1;
        }
        let e = digits(j);
        if e == 0 {
            return Ok(None);
        }
        has_exp = true;
        i = j + e;
    }
    if i != bytes.len() {
        return Ok(None);
    }
    if !has_point && !has_exp {
        if let Ok(n) = tok.parse::<i64>() {
            return Ok(Some(Value::Int(n)));
        }
    }
    match tok.parse::<f64>() {
        Ok(d) if d.is_finite() => Ok(Some(Value::Double(d))),
        _ => Err(format!("number `{tok}` is out of range")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num(s: &str) -> String {
        match parse_number(s) {
            Ok(Some(v)) => v.repr(),
            Ok(None) => "-".into(),
            Err(e) => e,
        }
    }

    #[test]
    fn numbers() {
        assert_eq!(num("+5"), "5");
        assert_eq!(num("007"), "7");
        assert_eq!(num("-0"), "0");
        assert_eq!(num("1."), "1.0");
        assert_eq!(num(".5"), "0.5");
        assert_eq!(num("1E3"), "1000.0");
        assert_eq!(num("Infinity"), "inf");
        assert_eq!(num("-NaN"), "nan");
        assert_eq!(num("9223372036854775808"), "9.223372036854776e18");
        assert_eq!(num("1e400"), "number `1e400` is out of range");
        for bad in ["0x10", "1_000", "1e", ".", "e5", "infinite", "nanny", "1abc", "-", "+"] {
            assert_eq!(num(bad), "-", "{bad}");
        }
    }
}
