//! Control words (§6.6). In the VM they become native frames; in a thread, inserted code (§7.3).

use super::{fast, p, too_large};
use crate::bytecode::FastOp;
use crate::error::RuntimeError;
use crate::pack::{Control, Ctx, Prim, Undo};
use crate::value::Value;

pub(crate) const PRIMS: &[Prim] = &[
    fast(
        "ift",
        &[],
        "( cond then -- … )",
        "executes then if cond is true (a compound runs; a number or string is pushed)",
        ift,
        FastOp::Ift,
    ),
    fast(
        "ifte",
        &[],
        "( cond then else -- … )",
        "executes then if cond is true, else executes else",
        ifte,
        FastOp::Ifte,
    ),
    p("while", &[], "( C B -- … )", "loop: run C, pop a value, stop if it is false, else run B and yield", |c| {
        while_(c, false)
    }),
    p(
        "whileCollapsed",
        &[],
        "( C B -- … )",
        "like while, but never yields (budgets and interrupts still stop it)",
        |c| while_(c, true),
    ),
    p("replicateWord", &[], "( x i -- … )", "executes x i times (i <= 0 means never)", replicate),
    p("map", &[], "( L f -- L' )", "for each element e: push e as data and execute f; collects whatever f leaves", map),
    p("filter", &[], "( L p -- L' )", "keeps each element e for which `e p` leaves a true value", filter),
    p(
        "accumulate",
        &[],
        "( L f -- r )",
        "pushes all n elements, then executes f n-1 times (a right fold; ( ) pushes nothing)",
        accumulate,
    ),
    p("sum", &["join"], "( L -- r )", "`( + ) accumulate`: adds numbers or joins strings", |c| fold(c, true)),
    p("prod", &[], "( L -- r )", "`( * ) accumulate`", |c| fold(c, false)),
];

fn ift(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    ctx.need(2)?;
    let then = ctx.pop()?;
    let cond = ctx.pop()?;
    if cond.truthy() {
        ctx.exec_undo(then.clone(), Undo::Two(cond, then));
    }
    Ok(())
}

fn ifte(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    ctx.need(3)?;
    let e = ctx.pop()?;
    let t = ctx.pop()?;
    let c = ctx.pop()?;
    let chosen = if c.truthy() { t.clone() } else { e.clone() };
    ctx.exec_undo(chosen, Undo::Three(c, t, e));
    Ok(())
}

fn while_(ctx: &mut Ctx, collapsed: bool) -> Result<(), RuntimeError> {
    let (cond, body) = ctx.take(2, "two compounds", |a| Some((a[0].as_list()?.clone(), a[1].as_list()?.clone())))?;
    ctx.control(Control::While { cond, body, collapsed });
    Ok(())
}

fn replicate(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (x, n) = ctx.take(2, "a value and an integer", |a| Some((a[0].clone(), a[1].as_int()?)))?;
    ctx.control(Control::Replicate { x, n });
    Ok(())
}

/// `map`: the VM pushes the `[` marker itself (a thread's inserted form starts with `[`).
fn map(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (list, f) = ctx.take(2, "a list and a value", |a| Some((a[0].as_list()?.clone(), a[1].clone())))?;
    ctx.control(Control::Map { list, f });
    Ok(())
}

fn filter(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (list, p) = ctx.take(2, "a list and a value", |a| Some((a[0].as_list()?.clone(), a[1].clone())))?;
    ctx.control(Control::Filter { list, p });
    Ok(())
}

/// Checks that the elements fit on the stack, then asks for them and `f` n-1 times.
fn spread(
    ctx: &mut Ctx,
    n_args: usize,
    list: std::rc::Rc<crate::value::Compound>,
    f: Value,
) -> Result<(), RuntimeError> {
    if ctx.depth() - n_args + list.elems.len() > ctx.m.limits.data_stack {
        return Err(too_large(ctx));
    }
    ctx.drop_args(n_args);
    ctx.control(Control::Accumulate { list, f });
    Ok(())
}

fn accumulate(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (list, f) = ctx.check(2, "a list and a value", |a| Some((a[0].as_list()?.clone(), a[1].clone())))?;
    spread(ctx, 2, list, f)
}

fn fold(ctx: &mut Ctx, plus: bool) -> Result<(), RuntimeError> {
    let list = ctx.check(1, "a list", |a| a[0].as_list().cloned())?;
    let core = ctx.core();
    let f = Value::Word(if plus { core.plus } else { core.times });
    spread(ctx, 1, list, f)
}
