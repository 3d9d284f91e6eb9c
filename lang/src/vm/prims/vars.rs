//! Variables and help (§6.5).

use super::p;
use crate::compiler::{is_identifier, parse_number};
use crate::dictionary::{intern, symbol_name, SymbolId};
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};
use crate::value::{Compound, Value};
use std::rc::Rc;

pub(crate) const PRIMS: &[Prim] = &[
    p("store", &[], "( x name -- )", "sets the variable name (a string or symbol) to x", store),
    p(
        "storeDefault",
        &[],
        "( x name -- )",
        "sets the variable name to x unless it already has a value: a program's parameter that its caller may set first",
        store_default,
    ),
    p("define", &[], "( c s name -- )", "stores a copy of the compound c carrying the help text s", define),
    p("setHelp", &[], "( c s -- c' )", "a copy of c with the help text s (\"\" removes the help)", set_help),
    p("pushHelp", &[], "( w -- s )", "the help line of a word, variable, name or compound", push_help),
    p(
        "help",
        &[],
        "( w -- )",
        "prints the help line; for a compound, of its first element, so `( word ) help` works",
        help,
    ),
    p(
        "deref",
        &[],
        "( x -- v )",
        "a symbol's variable value as data, unrun (a builtin name gives its word); other values are pushed back",
        deref,
    ),
    p("derefToTruth", &[], "( x -- v )", "like deref, repeated while the result is a symbol", deref_to_truth),
];

fn name_of(v: &Value) -> Option<&str> {
    match v {
        Value::Str(s) => Some(s.as_str()),
        Value::Symbol(s) => Some(symbol_name(*s)),
        _ => None,
    }
}

/// Checks a variable name (§6.5): an identifier that does not read as a number, not a builtin.
fn valid_name(ctx: &Ctx, v: &Value) -> Result<SymbolId, RuntimeError> {
    let Some(name) = name_of(v) else {
        return Err(ctx.type_error("a value and a name", 2));
    };
    // Ein's punctuation spellings always lex as punctuation, so such a variable could never run.
    let punctuation = matches!(name, "oP" | "cP" | "oB" | "cB" | "sB");
    if !is_identifier(name) || punctuation || !matches!(parse_number(name), Ok(None)) {
        return Err(RuntimeError::new(format!("invalid variable name {}", v.short_repr())));
    }
    if ctx.builtins.lookup(name).is_some() {
        return Err(RuntimeError::new(format!("cannot redefine builtin `{name}`")));
    }
    Ok(intern(name))
}

fn store(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let id = valid_name(ctx, &a[1])?;
    let v = a[0].clone();
    ctx.drop_args(2);
    ctx.m.set_var(id, v);
    Ok(())
}

fn store_default(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let id = valid_name(ctx, &a[1])?;
    let v = a[0].clone();
    ctx.drop_args(2);
    if ctx.m.var(id).is_none() {
        ctx.m.set_var(id, v);
    }
    Ok(())
}

fn define(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let desc = "a compound, a string and a name";
    let a = ctx.args(3)?;
    let (Value::Compound(c), Value::Str(h)) = (&a[0], &a[1]) else {
        return Err(ctx.type_error(desc, 3));
    };
    if name_of(&a[2]).is_none() {
        return Err(ctx.type_error(desc, 3));
    }
    let id =
        valid_name(ctx, &a[2]).map_err(|e| if e.message.starts_with('`') { ctx.type_error(desc, 3) } else { e })?;
    let v = with_help(c, h);
    ctx.drop_args(3);
    ctx.m.set_var(id, v);
    Ok(())
}

fn with_help(c: &Rc<Compound>, h: &Rc<String>) -> Value {
    let help = if h.is_empty() { None } else { Some(h.clone()) };
    let copy = Compound { help, depth: c.depth, elems: c.elems.clone(), chunk: c.chunk.clone() };
    Value::Compound(Rc::new(copy))
}

fn set_help(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let v = ctx.take(2, "a compound and a string", |a| match (&a[0], &a[1]) {
        (Value::Compound(c), Value::Str(h)) => Some(with_help(c, h)),
        _ => None,
    })?;
    ctx.push(v);
    Ok(())
}

/// The help line of §6.5 for one value.
fn help_text(ctx: &Ctx, v: &Value) -> Result<String, RuntimeError> {
    let by_name = |name: &str| -> Result<String, RuntimeError> {
        if let Some(sp) = ctx.builtins.lookup(name) {
            return Ok(ctx.builtins.help_line(sp));
        }
        match ctx.m.var(intern(name)) {
            Some(Value::Compound(c)) => match &c.help {
                Some(h) => Ok(format!("{name}: {h}")),
                None => Ok(format!("{name}: (no help)")),
            },
            Some(_) => Ok(format!("{name}: (no help)")),
            None => Err(crate::vm::unknown_word_error(ctx.builtins, ctx.m, name)),
        }
    };
    match v {
        Value::Word(w) => Ok(ctx.builtins.help_line(w)),
        Value::Symbol(s) => by_name(symbol_name(*s)),
        Value::Str(s) => by_name(s),
        Value::Compound(c) => Ok(c.help.as_ref().map_or_else(|| "(no help)".to_string(), |h| h.to_string())),
        _ => Err(ctx.type_error("a word, a name or a compound", 1)),
    }
}

fn push_help(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(1)?;
    let s = help_text(ctx, &a[0])?;
    ctx.drop_args(1);
    ctx.push(Value::str(s));
    Ok(())
}

fn help(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(1)?;
    let s = match &a[0] {
        Value::Compound(c) if !c.elems.is_empty() => help_text(ctx, &c.elems[0])?,
        v => help_text(ctx, v)?,
    };
    ctx.drop_args(1);
    let _ = writeln!(ctx.output(), "{s}");
    Ok(())
}

/// One `deref` step: `Ok(None)` when the value is not a symbol.
fn deref_one(ctx: &Ctx, v: &Value) -> Result<Option<Value>, RuntimeError> {
    let Value::Symbol(s) = v else { return Ok(None) };
    ctx.m.resolve(ctx.builtins, *s).map(Some)
}

fn deref(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(1)?;
    if let Some(v) = deref_one(ctx, &a[0])? {
        ctx.drop_args(1);
        ctx.push(v);
    }
    Ok(())
}

fn deref_to_truth(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let mut v = ctx.args(1)?[0].clone();
    let mut hops = 0;
    while let Some(next) = deref_one(ctx, &v)? {
        hops += 1;
        if hops >= ctx.m.limits.symbol_hops {
            return Err(RuntimeError::new(format!("`{}` found a cycle", ctx.word_name())));
        }
        v = next;
    }
    ctx.drop_args(1);
    ctx.push(v);
    Ok(())
}
