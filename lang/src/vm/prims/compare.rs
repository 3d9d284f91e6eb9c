//! Comparison, equality and logic (§6.2, §3.4, §3.5).

use super::{fast, p};
use crate::bytecode::FastOp;
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};
use crate::value::{num_cmp, Value};
use std::cmp::Ordering;

pub(crate) const PRIMS: &[Prim] = &[
    fast(
        "=",
        &["equals"],
        "( a b -- flag )",
        "1 if a and b are equal (numbers by exact value; different kinds are never equal)",
        eq,
        FastOp::Eq,
    ),
    fast(
        "<",
        &["langle"],
        "( a b -- flag )",
        "1 if a < b (two numbers or two strings; nan gives 0)",
        |c| order(c, |o| o == Ordering::Less),
        FastOp::Lt,
    ),
    fast(
        ">",
        &["rangle"],
        "( a b -- flag )",
        "1 if a > b (two numbers or two strings; nan gives 0)",
        |c| order(c, |o| o == Ordering::Greater),
        FastOp::Gt,
    ),
    fast(
        "<=",
        &["leq"],
        "( a b -- flag )",
        "1 if a <= b (two numbers or two strings; nan gives 0)",
        |c| order(c, |o| o != Ordering::Greater),
        FastOp::Le,
    ),
    fast(
        ">=",
        &["geq"],
        "( a b -- flag )",
        "1 if a >= b (two numbers or two strings; nan gives 0)",
        |c| order(c, |o| o != Ordering::Less),
        FastOp::Ge,
    ),
    p(
        "cmp",
        &[],
        "( a b -- r )",
        "-1, 0 or 1 as a < b, a = b, a > b (two numbers or two strings; nan is an error)",
        cmp,
    ),
    p("not", &["!"], "( x -- flag )", "1 if x is false (0 or 0.0), else 0", not),
    p("and", &["&&"], "( a b -- flag )", "1 if both are true", |c| logic(c, |a, b| a && b)),
    p("or", &["||"], "( a b -- flag )", "1 if either is true", |c| logic(c, |a, b| a || b)),
];

fn eq(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let r = a[0].equals(&a[1]);
    ctx.drop_args(2);
    ctx.push_bool(r);
    Ok(())
}

/// `Ok(None)` for an unordered pair (NaN); an error for kinds that cannot be ordered.
fn compare(ctx: &Ctx) -> Result<Option<Ordering>, RuntimeError> {
    let a = ctx.args(2)?;
    match (&a[0], &a[1]) {
        (Value::Str(x), Value::Str(y)) => Ok(Some(x.as_bytes().cmp(y.as_bytes()))),
        (x, y) if x.is_number() && y.is_number() => Ok(num_cmp(x, y)),
        _ => Err(ctx.type_error("two numbers or two strings", 2)),
    }
}

fn order(ctx: &mut Ctx, test: fn(Ordering) -> bool) -> Result<(), RuntimeError> {
    let r = compare(ctx)?.is_some_and(test);
    ctx.drop_args(2);
    ctx.push_bool(r);
    Ok(())
}

fn cmp(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let Some(o) = compare(ctx)? else {
        return Err(RuntimeError::new(format!("`{}` cannot order nan", ctx.word_name())));
    };
    ctx.drop_args(2);
    ctx.push_int(o as i64);
    Ok(())
}

fn not(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let v = ctx.pop()?;
    ctx.push_bool(!v.truthy());
    Ok(())
}

fn logic(ctx: &mut Ctx, f: fn(bool, bool) -> bool) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let r = f(a[0].truthy(), a[1].truthy());
    ctx.drop_args(2);
    ctx.push_bool(r);
    Ok(())
}
