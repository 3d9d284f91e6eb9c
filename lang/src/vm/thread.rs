//! Thread values (§7): one step of a thread against its own isolated data and code, with the
//! code-running words inserting their §7.3 forms at the front of the thread's code.

use super::{stacks_report, Machine};
use crate::dictionary::{Builtins, CoreWords, Spelling};
use crate::error::RuntimeError;
use crate::pack::{Control, Ctx, Effect};
use crate::value::{Thread, Value};
use std::collections::VecDeque;
use std::io::Write;
use std::rc::Rc;

/// Children stepping children (or a thread stepping itself through a variable) stop here.
const MAX_STEP_DEPTH: u32 = 1000;

/// One step of `t` (§7.2). On failure the thread is untouched and the error names it.
pub(crate) fn step(m: &mut Machine, b: &Builtins, t: &Rc<Thread>, depth: u32) -> Result<Thread, RuntimeError> {
    if depth >= MAX_STEP_DEPTH {
        return Err(RuntimeError::new(format!(
            "threads step each other too deeply (more than {MAX_STEP_DEPTH} levels)"
        )));
    }
    let mut d = t.data.clone();
    let mut c = t.code.clone();
    if c.is_empty() {
        if d.is_empty() {
            return Ok(Thread::default());
        }
        c = d.drain(..).collect();
    }
    let Some(x) = c.pop_front() else {
        return Ok(Thread { data: d, code: c });
    };
    let ran = run_item(m, b, x, &mut d, &mut c, depth);
    // A step that fails inside a `catch` goes on after the catch's marker, with the data the
    // thread had when the catch began and the message on top.
    let ran = match ran {
        Err(e) => match catch_marker(&c, b) {
            Some((saved, after)) => {
                d = saved.elems.clone();
                d.push(Value::str(e.message.clone()));
                c.drain(..after);
                Ok(())
            }
            None => Err(e),
        },
        ok => ok,
    };
    match ran {
        Ok(()) => {
            let nt = Thread { data: d, code: c };
            // A step can wrap a value one level deeper (`' t deref`): keep the nesting limit.
            if nt.depth() > m.limits.nesting {
                let mut e =
                    RuntimeError::new(format!("thread is nested too deeply (more than {} levels)", m.limits.nesting));
                e.thread = Some(Value::Thread(t.clone()).short_repr());
                return Err(e);
            }
            Ok(nt)
        }
        Err(mut e) => {
            if e.thread.is_none() {
                e.thread = Some(Value::Thread(t.clone()).short_repr());
            }
            Err(e)
        }
    }
}

fn run_item(
    m: &mut Machine,
    b: &Builtins,
    x: Value,
    d: &mut Vec<Value>,
    c: &mut VecDeque<Value>,
    depth: u32,
) -> Result<(), RuntimeError> {
    match x {
        Value::Word(w) if w.word == b.core.quote.word => match c.pop_front() {
            Some(y) => {
                d.push(y);
                Ok(())
            }
            None => Err(RuntimeError::new("`'` has nothing to quote")),
        },
        Value::Thread(child) => {
            let nt = step(m, b, &child, depth + 1)?;
            d.push(Value::Thread(Rc::new(nt)));
            Ok(())
        }
        Value::Word(_) | Value::Symbol(_) => exec(m, b, x, d, c, depth),
        other => {
            d.push(other);
            Ok(())
        }
    }
}

/// Executes a value inside a thread: a compound's elements go to the front of C.
fn exec(
    m: &mut Machine,
    b: &Builtins,
    v: Value,
    d: &mut Vec<Value>,
    c: &mut VecDeque<Value>,
    depth: u32,
) -> Result<(), RuntimeError> {
    let mut v = v;
    let mut hops = 0usize;
    let first = match &v {
        Value::Symbol(s) => Some(*s),
        _ => None,
    };
    loop {
        match v {
            Value::Compound(k) => {
                insert_front(c, k.elems.to_vec());
                return Ok(());
            }
            Value::Thread(child) => {
                let nt = step(m, b, &child, depth + 1)?;
                d.push(Value::Thread(Rc::new(nt)));
                return Ok(());
            }
            Value::Symbol(s) => {
                m.count_hop(&mut hops, first.unwrap_or(s))?;
                v = m.resolve(b, s)?;
            }
            Value::Word(w) => match run_word(m, b, w, d, c)? {
                Some(next) => v = next,
                None => return Ok(()),
            },
            other => {
                d.push(other);
                return Ok(());
            }
        }
    }
}

/// Runs a builtin on the thread's stacks; returns a value to execute next, if the word asked.
fn run_word(
    m: &mut Machine,
    b: &Builtins,
    w: &'static Spelling,
    d: &mut Vec<Value>,
    c: &mut VecDeque<Value>,
) -> Result<Option<Value>, RuntimeError> {
    let Some(def) = b.words.get(w.word.0 as usize) else {
        return Err(RuntimeError::internal("unknown word id"));
    };
    let mut ctx = Ctx { stack: d, m, builtins: b, word: w, effect: Effect::None, in_thread: true, origin: None };
    (def.native)(&mut ctx)?;
    let effect = std::mem::take(&mut ctx.effect);
    let core = &b.core;
    match effect {
        Effect::None => {}
        Effect::Exec(v, _) => return Ok(Some(v)),
        Effect::Control(ctl) => {
            let items = match ctl {
                Control::While { cond, body, collapsed } => {
                    let w = if collapsed { core.while_collapsed } else { core.while_ };
                    let mut inner: Vec<Value> = body.elems.clone();
                    if !collapsed {
                        inner.push(Value::Word(core.yield_));
                    }
                    inner.extend([Value::Compound(cond.clone()), Value::Compound(body.clone()), Value::Word(w)]);
                    let mut items: Vec<Value> = cond.elems.clone();
                    items.extend([Value::compound(inner), Value::Word(core.ift)]);
                    items
                }
                Control::Replicate { x, n } => {
                    let mut items = vec![];
                    if n >= 1 {
                        push_x(&mut items, &x);
                    }
                    if n >= 2 {
                        items.extend([Value::Word(core.quote), x, Value::Int(n - 1), Value::Word(core.replicate)]);
                    }
                    items
                }
                Control::Map { list, f } => {
                    let mut items = vec![Value::Word(core.open)];
                    for e in &list.elems {
                        items.extend([Value::Word(core.quote), e.clone()]);
                        push_x(&mut items, &f);
                    }
                    items.push(Value::Word(core.close));
                    items
                }
                Control::Filter { list, p } => {
                    let mut items = vec![Value::Word(core.open)];
                    for e in &list.elems {
                        items.extend([Value::Word(core.quote), e.clone(), Value::Word(core.quote), e.clone()]);
                        push_x(&mut items, &p);
                        items.extend([
                            Value::compound(vec![]),
                            Value::compound(vec![Value::Word(core.pop)]),
                            Value::Word(core.ifte),
                        ]);
                    }
                    items.push(Value::Word(core.close));
                    items
                }
                Control::Time { x, t0 } => {
                    let mut items = vec![];
                    push_x(&mut items, &x);
                    items.extend([
                        Value::Double(t0),
                        Value::Word(core.now),
                        Value::Word(core.swap),
                        Value::Word(core.minus),
                    ]);
                    items
                }
                Control::Call(comp) => comp.elems.clone(),
                Control::Accumulate { list, f } => {
                    let mut items = vec![];
                    for e in &list.elems {
                        items.extend([Value::Word(core.quote), e.clone()]);
                    }
                    for _ in 1..list.elems.len() {
                        push_x(&mut items, &f);
                    }
                    items
                }
                Control::Insert(items) => items,
                // The error a `catch` protects against comes in a later step, which finds
                // this marker in C (`step`).
                Control::Catch(x) => {
                    let mut items = vec![];
                    push_x(&mut items, &x);
                    items.extend([Value::Word(core.quote), Value::compound(d.clone()), Value::Word(core.end_catch)]);
                    items
                }
            };
            insert_front(c, items);
        }
        Effect::Pending { args, deadline, spin } => {
            let args = d.split_off(d.len().saturating_sub(args));
            let mut items = vec![];
            for a in &args {
                push_literal(&mut items, a, core);
            }
            items.push(Value::Word(w));
            insert_front(c, items);
            if !spin {
                m.end_tick(deadline);
            }
        }
        Effect::ClearCallStack => c.clear(),
        Effect::PrintStacks => {
            let report = stacks_report(d, c.iter(), m.limits.string_len);
            let _ = writeln!(m.out, "{report}");
        }
        Effect::Yield => m.end_tick(None),
        // A compound's elements are spliced into C, so no frame remembers which word is running.
        Effect::FailAsWord { failure, arg } => {
            d.push(arg);
            return Err(RuntimeError::new(failure.message(w.name)));
        }
    }
    Ok(None)
}

/// The innermost `catch` marker `' SAVED endCatch` in C: SAVED and the index just past it.
fn catch_marker(c: &VecDeque<Value>, b: &Builtins) -> Option<(Rc<crate::value::Compound>, usize)> {
    let end = b.core.end_catch.word;
    (2..c.len()).find_map(|i| match (&c[i - 2], &c[i - 1], &c[i]) {
        (Value::Word(q), Value::Compound(saved), Value::Word(w)) if q.word == b.core.quote.word && w.word == end => {
            Some((saved.clone(), i + 1))
        }
        _ => None,
    })
}

/// X(v) of §7.3: the elements of a compound, or the value itself.
pub(crate) fn push_x(items: &mut Vec<Value>, v: &Value) {
    match v {
        Value::Compound(k) => items.extend(k.elems.iter().cloned()),
        other => items.push(other.clone()),
    }
}

/// A value as code that pushes it: self-pushing literals as they are, anything else quoted.
pub(crate) fn push_literal(items: &mut Vec<Value>, v: &Value, core: &CoreWords) {
    match v {
        Value::Int(_) | Value::Double(_) | Value::Str(_) | Value::EePose(_) | Value::ArmPose(_) => {
            items.push(v.clone())
        }
        other => items.extend([Value::Word(core.quote), other.clone()]),
    }
}

fn insert_front(c: &mut VecDeque<Value>, items: Vec<Value>) {
    for it in items.into_iter().rev() {
        c.push_front(it);
    }
}
