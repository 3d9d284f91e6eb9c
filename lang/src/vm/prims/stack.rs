//! Stack words (§6.3). Inside a thread they act on the thread's own stacks (§7.3).

use super::{fast, p, too_large};
use crate::bytecode::FastOp;
use crate::error::RuntimeError;
use crate::pack::{Ctx, Effect, Prim};
use crate::value::Value;

pub(crate) const PRIMS: &[Prim] = &[
    fast("dup", &[], "( x -- x x )", "copies the top value", dup, FastOp::Dup),
    fast("pop", &["drop"], "( x -- )", "removes the top value", pop, FastOp::Pop),
    fast("swap", &[], "( a b -- b a )", "exchanges the top two values", swap, FastOp::Swap),
    fast("over", &[], "( a b -- a b a )", "copies the second value to the top", over, FastOp::Over),
    p("rot", &[], "( a b c -- b c a )", "moves the third value to the top", rot),
    p(
        "pick",
        &[],
        "( xn … x0 n -- xn … x0 xn )",
        "copies the value n places below the top (counted after n is popped: `0 pick` is `dup`)",
        pick,
    ),
    p("depth", &[], "( -- i )", "how many values were on the stack", depth),
    p("dsr", &[], "( … i -- … )", "pushes 0s until the stack holds at least i values (counted after i is popped)", dsr),
    p("clearData", &["clearDataStack"], "( … -- )", "empties the data stack", |c| {
        c.stack.clear();
        Ok(())
    }),
    p("clearCallStack", &["clearStack"], "( -- )", "empties the call stack, which ends the running program", |c| {
        c.set_effect(Effect::ClearCallStack);
        Ok(())
    }),
    p("clearStacks", &[], "( … -- )", "empties both the data stack and the call stack", |c| {
        c.stack.clear();
        c.set_effect(Effect::ClearCallStack);
        Ok(())
    }),
    p(
        "printStacks",
        &[],
        "( -- )",
        "prints `data:` and the data stack (bottom first), then `call:` and what is still to run (next first)",
        |c| {
            c.set_effect(Effect::PrintStacks);
            Ok(())
        },
    ),
];

fn dup(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let v = ctx.args(1)?[0].clone();
    ctx.push(v);
    Ok(())
}

fn pop(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    ctx.pop().map(drop)
}

fn swap(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    ctx.need(2)?;
    let n = ctx.stack.len();
    ctx.stack.swap(n - 1, n - 2);
    Ok(())
}

fn over(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let v = ctx.args(2)?[0].clone();
    ctx.push(v);
    Ok(())
}

fn rot(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    ctx.need(3)?;
    let n = ctx.stack.len();
    ctx.stack[n - 3..].rotate_left(1);
    Ok(())
}

fn depth(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let n = ctx.depth() as i64;
    ctx.push_int(n);
    Ok(())
}

fn dsr(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let i = ctx.check(1, "an integer", |a| a[0].as_int())?;
    if i > ctx.m.limits.data_stack as i64 {
        return Err(too_large(ctx));
    }
    ctx.drop_args(1);
    while (ctx.depth() as i64) < i {
        ctx.push(Value::Int(0));
    }
    Ok(())
}

fn pick(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let n = ctx.check(1, "an integer", |a| a[0].as_int())?;
    if n < 0 {
        return Err(ctx.error(format!("index must not be negative, found {n}")));
    }
    let need = (n as usize).saturating_add(2);
    ctx.need(need)?;
    let Some(v) = ctx.peek(n as usize + 1).cloned() else {
        return Err(RuntimeError::internal("pick"));
    };
    ctx.drop_args(1);
    ctx.push(v);
    Ok(())
}
