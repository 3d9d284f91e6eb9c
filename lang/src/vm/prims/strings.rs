//! String words: length, slicing, splitting, case, trimming, and reading and writing numbers.
//! Lengths and positions count characters (Unicode scalar values), not bytes.

use super::{lists::make_list, p, too_large};
use crate::compiler::parse_number;
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};
use crate::value::Value;
use std::rc::Rc;

pub(crate) const PRIMS: &[Prim] = &[
    p("strLength", &[], "( s -- n )", "the number of characters in s", |c| {
        let s = c.pop_string()?;
        c.push_int(s.chars().count() as i64);
        Ok(())
    }),
    p(
        "substring",
        &[],
        "( s start len -- s' )",
        "at most len characters of s from the character start (counting from 0); a start past the end \
         gives \"\"; a negative start or len is an error",
        substring,
    ),
    p(
        "split",
        &[],
        "( s sep -- l )",
        "the pieces of s between occurrences of sep, as a list of strings; the separator \"\" splits s into \
         its characters",
        split,
    ),
    p("toUpper", &[], "( s -- s' )", "s in upper case (Unicode rules)", |c| map_str(c, |s| s.to_uppercase())),
    p("toLower", &[], "( s -- s' )", "s in lower case (Unicode rules)", |c| map_str(c, |s| s.to_lowercase())),
    p("trim", &[], "( s -- s' )", "s without leading and trailing whitespace", |c| map_str(c, |s| s.trim().into())),
    p(
        "toNumber",
        &[],
        "( s -- n )",
        "reads s (surrounding whitespace allowed) as a Back number literal: an Int or a Double; anything \
         else is an error",
        to_number,
    ),
    p("toString", &[], "( x -- s )", "the text print would write: a string itself, any other value its repr", |c| {
        c.need(1)?;
        let limit = c.m.limits.string_len;
        let Some(text) = c.peek(0).and_then(|v| v.to_text_within(limit)) else {
            return Err(too_large(c));
        };
        c.drop_args(1);
        c.push(Value::str(text));
        Ok(())
    }),
    p(
        "toFixed",
        &[],
        "( x digits -- s )",
        "the number x written with exactly digits digits after the point (0 to 17), correctly rounded",
        to_fixed,
    ),
];

fn map_str(ctx: &mut Ctx, f: fn(&str) -> String) -> Result<(), RuntimeError> {
    let s = ctx.check(1, "a string", |a| a[0].as_str().map(f))?;
    if s.len() > ctx.m.limits.string_len {
        return Err(too_large(ctx));
    }
    ctx.drop_args(1);
    ctx.push(Value::Str(Rc::new(s)));
    Ok(())
}

fn substring(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (s, start, len) = ctx.check(3, "a string and two integers", |a| {
        Some((a[0].as_str()?.to_string(), a[1].as_int()?, a[2].as_int()?))
    })?;
    if start < 0 || len < 0 {
        return Err(ctx.error(format!("start and length must not be negative, found {start} and {len}")));
    }
    let piece: String = s.chars().skip(start as usize).take(len as usize).collect();
    ctx.drop_args(3);
    ctx.push(Value::str(piece));
    Ok(())
}

fn split(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (s, sep) = ctx.check(2, "two strings", |a| Some((a[0].as_str()?.to_string(), a[1].as_str()?.to_string())))?;
    let pieces: Vec<Value> = if sep.is_empty() {
        s.chars().map(|ch| Value::str(ch.to_string())).collect()
    } else {
        s.split(sep.as_str()).map(Value::str).collect()
    };
    let v = make_list(ctx, pieces)?;
    ctx.drop_args(2);
    ctx.push(v);
    Ok(())
}

fn to_number(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let s = ctx.check(1, "a string", |a| a[0].as_str().map(str::to_string))?;
    let Ok(Some(n)) = parse_number(s.trim()) else {
        return Err(RuntimeError::new(format!(
            "`{}` cannot read {} as a number",
            ctx.word_name(),
            Value::str(s).short_repr()
        )));
    };
    ctx.drop_args(1);
    ctx.push(n);
    Ok(())
}

fn to_fixed(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let (x, f, digits) =
        ctx.check(2, "a number and an integer", |a| Some((a[0].clone(), a[0].as_f64()?, a[1].as_int()?)))?;
    if !(0..=17).contains(&digits) {
        return Err(ctx.error(format!("digits must be from 0 to 17, found {digits}")));
    }
    let text = match x {
        // An Int is written exactly, however large.
        Value::Int(i) if digits == 0 => i.to_string(),
        Value::Int(i) => format!("{i}.{}", "0".repeat(digits as usize)),
        _ if f.is_nan() => "nan".to_string(),
        _ if f.is_infinite() => if f > 0.0 { "inf" } else { "-inf" }.to_string(),
        _ => format!("{f:.*}", digits as usize),
    };
    ctx.drop_args(2);
    ctx.push(Value::str(text));
    Ok(())
}
