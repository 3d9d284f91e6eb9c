//! List words (§6.7). They accept only compounds and return compounds without help text.

use super::{p, too_large};
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};
use crate::value::{Compound, Value};
use std::rc::Rc;

pub(crate) const PRIMS: &[Prim] = &[
    p("car", &["first", "First", "head", "Head"], "( L -- x )", "the first element; ( ) is an error", car),
    p("cdr", &["rest", "Rest", "tail", "Tail"], "( L -- L' )", "all but the first element (( ) gives ( ))", cdr),
    p("append", &[], "( L1 L2 -- L )", "the concatenation of two lists", append),
    p("get", &[], "( L i -- x )", "the element at index i, counting from 0", get),
    p("size", &[], "( L -- i )", "the number of elements", |c| {
        let l = c.pop_list()?;
        c.push_int(l.elems.len() as i64);
        Ok(())
    }),
    p("nil", &[], "( -- L )", "the empty list ( )", |c| {
        c.push(Value::compound(vec![]));
        Ok(())
    }),
    p("reverseCompound", &[], "( L -- L' )", "a new list with the elements in reverse order", |c| {
        let l = c.pop_list()?;
        c.push(Value::compound(l.elems.iter().rev().cloned().collect()));
        Ok(())
    }),
    p("[", &["oSB"], "( -- [ )", "pushes the `[` marker", |c| {
        let open = c.core().open;
        c.push(Value::Word(open));
        Ok(())
    }),
    p("]", &["cSB"], "( [ x1 … xn -- L )", "collects the values above the topmost `[` marker into a list", close),
    p(
        "sortByKeys",
        &[],
        "( L keys -- L' )",
        "the elements of L ordered by the key at the same index of keys (all numbers or all strings, \
         compared as `cmp` does); stable",
        sort_by_keys,
    ),
];

/// Builds a list value, enforcing the length and nesting limits of §5.4.
pub(crate) fn make_list(ctx: &Ctx, elems: Vec<Value>) -> Result<Value, RuntimeError> {
    if elems.len() > ctx.m.limits.compound_len {
        return Err(too_large(ctx));
    }
    let c = Compound::new(elems);
    if c.depth > ctx.m.limits.nesting {
        return Err(too_large(ctx));
    }
    Ok(Value::Compound(Rc::new(c)))
}

fn car(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let l = ctx.check(1, "a list", |a| a[0].as_list().cloned())?;
    let Some(x) = l.elems.first() else {
        return Err(RuntimeError::new(format!("`{}` of an empty list", ctx.word_name())));
    };
    let x = x.clone();
    ctx.drop_args(1);
    ctx.push(x);
    Ok(())
}

fn cdr(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let l = ctx.pop_list()?;
    ctx.push(Value::compound(l.elems.iter().skip(1).cloned().collect()));
    Ok(())
}

fn append(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (a, b) = ctx.check(2, "two lists", |a| Some((a[0].as_list()?.clone(), a[1].as_list()?.clone())))?;
    let mut elems = Vec::with_capacity(a.elems.len() + b.elems.len());
    elems.extend(a.elems.iter().cloned());
    elems.extend(b.elems.iter().cloned());
    let v = make_list(ctx, elems)?;
    ctx.drop_args(2);
    ctx.push(v);
    Ok(())
}

fn get(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (l, i) = ctx.check(2, "a list and an integer", |a| Some((a[0].as_list()?.clone(), a[1].as_int()?)))?;
    let x = usize::try_from(i).ok().and_then(|k| l.elems.get(k)).cloned();
    let Some(x) = x else {
        return Err(RuntimeError::new(format!(
            "`{}` index {i} is out of range for a list of size {}",
            ctx.word_name(),
            l.elems.len()
        )));
    };
    ctx.drop_args(2);
    ctx.push(x);
    Ok(())
}

fn sort_by_keys(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (l, keys) = ctx.check(2, "two lists", |a| Some((a[0].as_list()?.clone(), a[1].as_list()?.clone())))?;
    if l.elems.len() != keys.elems.len() {
        return Err(ctx.error(format!(
            "the list and its keys differ in length ({} and {})",
            l.elems.len(),
            keys.elems.len()
        )));
    }
    let all_numbers = keys.elems.iter().all(|k| k.is_number());
    let all_strings = keys.elems.iter().all(|k| matches!(k, Value::Str(_)));
    if !all_numbers && !all_strings {
        let bad = keys.elems.iter().find(|k| !k.is_number() && !matches!(k, Value::Str(_)));
        let shown = bad.map_or_else(|| "numbers and strings mixed".to_string(), Value::short_repr);
        return Err(ctx.error(format!("keys must be all numbers or all strings, found {shown}")));
    }
    if all_numbers && keys.elems.iter().any(|k| k.as_f64().is_some_and(f64::is_nan)) {
        return Err(ctx.error("cannot order nan"));
    }
    let mut order: Vec<usize> = (0..l.elems.len()).collect();
    // Every pair is comparable now (numbers without NaN, or strings); `sort_by` is stable.
    order.sort_by(|&a, &b| {
        let (ka, kb) = (&keys.elems[a], &keys.elems[b]);
        match (ka, kb) {
            (Value::Str(x), Value::Str(y)) => x.as_bytes().cmp(y.as_bytes()),
            _ => crate::value::num_cmp(ka, kb).unwrap_or(std::cmp::Ordering::Equal),
        }
    });
    let sorted: Vec<Value> = order.into_iter().map(|i| l.elems[i].clone()).collect();
    ctx.drop_args(2);
    ctx.push(Value::compound(sorted));
    Ok(())
}

fn close(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let open = ctx.core().open.word;
    let Some(pos) = ctx.stack.iter().rposition(|v| matches!(v, Value::Word(w) if w.word == open)) else {
        return Err(RuntimeError::new(format!("`{}` found no `[` on the stack", ctx.word_name())));
    };
    let elems: Vec<Value> = ctx.stack[pos + 1..].to_vec();
    let v = make_list(ctx, elems)?;
    ctx.stack.truncate(pos);
    ctx.push(v);
    Ok(())
}
