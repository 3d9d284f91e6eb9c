//! Flow, time and randomness (§6.8), waits (§4.7) and the machine words (§6.12).

use super::p;
use crate::dictionary::symbol_name;
use crate::error::RuntimeError;
use crate::pack::{Control, Ctx, Effect, Prim};
use crate::value::Value;

pub(crate) const PRIMS: &[Prim] = &[
    p(
        "pauseStackExecution",
        &["pause", "Pause"],
        "( -- )",
        "pauses the machine once this word is done; any submission resumes it",
        |c| {
            c.m.request_pause();
            Ok(())
        },
    ),
    p("executeStack", &[";"], "( -- )", "sets the machine running (in code it is a no-op, kept for Ein text)", |_| {
        Ok(())
    }),
    p("endStackCollapseNoop", &["yield"], "( -- )", "ends the current tick; the program continues on the next", |c| {
        c.set_effect(Effect::Yield);
        Ok(())
    }),
    p("endStackCollapse", &[], "( -- )", "pacing: one word per tick, starting with the next word", |c| {
        c.m.one_per_tick = true;
        c.m.refresh_attention();
        Ok(())
    }),
    p("collapseStack", &[], "( -- )", "pacing: many words per tick (the default)", |c| {
        c.m.one_per_tick = false;
        c.m.refresh_attention();
        Ok(())
    }),
    p("executionModeStep", &[], "( -- )", "step mode: pause after every word, so each Enter runs one word", |c| {
        c.m.step_mode = true;
        c.m.refresh_attention();
        Ok(())
    }),
    p("executionModeInstant", &[], "( -- )", "leaves step mode", |c| {
        c.m.step_mode = false;
        c.m.refresh_attention();
        Ok(())
    }),
    p("assert", &[], "( x -- )", "an error unless x is true", |c| assert(c, true)),
    p("assertNo", &[], "( x -- )", "an error unless x is false", |c| assert(c, false)),
    p("waitForSeconds", &[], "( n -- )", "a cooperative wait of n seconds (n <= 0 finishes at once)", |c| {
        wait_for(c, "waitUntil")
    }),
    p(
        "waitUntil",
        &[],
        "( t -- )",
        "a cooperative wait until the clock reaches t; other lines and machines keep running",
        |c| until(c, false),
    ),
    p("spinForSeconds", &[], "( n -- )", "a busy wait of n seconds (interrupts still stop it)", |c| {
        wait_for(c, "spinUntil")
    }),
    p("spinUntil", &[], "( t -- )", "a busy wait until the clock reaches t", |c| until(c, true)),
    p("now", &[], "( -- d )", "the machine's clock in seconds (Unix time by default)", |c| {
        let t = c.now();
        c.push_double(t);
        Ok(())
    }),
    p("drand48", &[], "( -- d )", "a uniform Double in [0,1) from the 48-bit generator of drand48", |c| {
        c.m.rng = (0x5DEECE66D_u64.wrapping_mul(c.m.rng).wrapping_add(11)) & ((1 << 48) - 1);
        let d = c.m.rng as f64 / (1u64 << 48) as f64;
        c.push_double(d);
        Ok(())
    }),
    p("seedRandom", &[], "( i -- )", "seeds the generator as srand48 does", |c| {
        let i = c.pop_int()?;
        c.m.rng = ((i.rem_euclid(1 << 32) as u64) << 16) | 0x330E;
        Ok(())
    }),
    p("endArgs", &[], "( -- endArgs )", "pushes the marker that variadic words pop down to", |c| {
        let w = c.core().end_args;
        c.push(Value::Word(w));
        Ok(())
    }),
    p("sendProgram", &[], "( s name -- )", "queues the program text s for the machine name", send_program),
];

/// `n waitForSeconds` is `t waitUntil` with t = now + n, computed once (§4.7, §7.3).
fn wait_for(ctx: &mut Ctx, until: &str) -> Result<(), RuntimeError> {
    let n = ctx.pop_number()?;
    let t = ctx.now() + n;
    let Some(w) = ctx.builtins.lookup(until) else { return Err(RuntimeError::internal("wait word missing")) };
    if ctx.in_thread() {
        ctx.control(Control::Insert(vec![Value::Double(t), Value::Word(w)]));
    } else {
        ctx.push_double(t);
        ctx.exec(Value::Word(w));
    }
    Ok(())
}

fn assert(ctx: &mut Ctx, want: bool) -> Result<(), RuntimeError> {
    if ctx.args(1)?[0].truthy() != want {
        return Err(RuntimeError::new(format!("`{}` failed", ctx.word_name())));
    }
    ctx.drop_args(1);
    Ok(())
}

/// `t waitUntil` / `t spinUntil`: done once the clock reaches t; otherwise the word stays
/// pending with t, ending the tick (a cooperative wait) or not (a busy wait).
fn until(ctx: &mut Ctx, busy: bool) -> Result<(), RuntimeError> {
    let t = ctx.check(1, "a number", |a| a[0].as_f64())?;
    if ctx.now() >= t || t.is_nan() {
        ctx.drop_args(1);
    } else if busy {
        ctx.spin(1);
    } else {
        ctx.wait(1, Some(t));
    }
    Ok(())
}

fn send_program(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (text, to) = ctx.check(2, "a program string and a machine name", |a| {
        let text = a[0].as_str()?.to_string();
        let to = match &a[1] {
            Value::Str(s) => s.to_string(),
            Value::Symbol(s) => symbol_name(*s).to_string(),
            _ => return None,
        };
        Some((text, to))
    })?;
    match ctx.send_program(&text, &to).map_err(RuntimeError::new)? {
        crate::host::Delivery::Sent => ctx.drop_args(2),
        // A route to another process is being set up: ask again next tick, keeping the args.
        crate::host::Delivery::NotYet => {
            let t = ctx.now() + 0.01;
            ctx.wait(2, Some(t));
        }
    }
    Ok(())
}
