//! Code and quoting (§6.4): `'`, `exec`, `slip`, `eval`, `repr`, `print`, `noop`, `time`.

use super::{p, too_large};
use crate::error::{CompileError, RuntimeError};
use crate::pack::{Control, Ctx, Prim, Undo};
use crate::span::Source;
use crate::value::Value;

pub(crate) const PRIMS: &[Prim] = &[
    p("'", &["slide"], "( -- x )", "syntax: pushes the next element unrun", |_| {
        Err(RuntimeError::new("`'` has nothing to quote"))
    }),
    p(
        "exec",
        &[],
        "( x -- … )",
        "executes x: a compound runs, a thread takes one step, a symbol is resolved, other values are pushed",
        exec,
    ),
    p("slip", &[], "( x -- … )", "the same as `exec`; the usual way to step a thread", exec),
    p(
        "eval",
        &[],
        "( s -- … )",
        "compiles the string (source <eval>) and runs it; any other value is pushed back unchanged",
        eval,
    ),
    p("repr", &[], "( x -- s )", "the canonical text of x", |c| {
        let limit = c.m.limits.string_len;
        let r = c.check(1, "a value", |a| Some(a[0].repr_within(limit)))?.ok_or_else(|| too_large(c))?;
        c.drop_args(1);
        c.push(Value::str(r));
        Ok(())
    }),
    p("print", &[], "( x -- )", "writes the text of x and a newline", |c| {
        let limit = c.m.limits.string_len;
        let t = c.check(1, "a value", |a| Some(a[0].to_text_within(limit)))?.ok_or_else(|| too_large(c))?;
        c.drop_args(1);
        let _ = writeln!(c.output(), "{t}");
        Ok(())
    }),
    p("noop", &[], "( -- )", "does nothing", |_| Ok(())),
    p("time", &[], "( x -- … d )", "executes x, then pushes the seconds it took (yields and waits included)", |c| {
        let x = c.pop()?;
        let t0 = c.now();
        c.control(Control::Time { x, t0 });
        Ok(())
    }),
];

fn exec(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let v = ctx.pop()?;
    ctx.exec_undo(v.clone(), Undo::One(v));
    Ok(())
}

/// `` `W`: syntax error: MESSAGE ``, located where the compile error is.
pub(crate) fn syntax_error(word: &str, e: CompileError) -> RuntimeError {
    let mut r = RuntimeError::new(format!("`{word}`: syntax error: {}", e.message));
    r.location = Some(e.location);
    r
}

fn eval(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let text = match ctx.args(1)?.first() {
        Some(Value::Str(s)) => s.clone(),
        _ => return Ok(()), // any other value stays where it is
    };
    ctx.m.eval_count += 1;
    let comp = (ctx.m.compile)(ctx.builtins, Source::new("<eval>", text.as_str()))
        .map_err(|e| syntax_error(ctx.word_name(), e))?;
    ctx.drop_args(1);
    ctx.control(Control::Call(comp));
    Ok(())
}
