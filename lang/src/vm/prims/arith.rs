//! Arithmetic words (§6.1).

use super::{fast, p, too_large};
use crate::bytecode::FastOp;
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};
use crate::value::Value;
use std::rc::Rc;

pub(crate) const PRIMS: &[Prim] = &[
    fast(
        "+",
        &["plus"],
        "( a b -- r )",
        "adds two numbers (Int if both are Ints), or joins the texts when either side is a string",
        add,
        FastOp::Add,
    ),
    fast("-", &["minus"], "( a b -- r )", "a minus b (Int if both are Ints)", sub, FastOp::Sub),
    fast("*", &[], "( a b -- r )", "a times b (Int if both are Ints)", mul, FastOp::Mul),
    p("/", &["divide"], "( a b -- d )", "a divided by b, always a Double (IEEE rules: 1 0 / is inf)", div),
    p(
        "%",
        &["mod"],
        "( a b -- r )",
        "remainder with the sign of a for Ints (zero divisor is an error); fmod with a Double",
        rem,
    ),
    p("inc", &[], "( a -- r )", "the same as `1 +`", inc),
    p("abs", &[], "( n -- r )", "absolute value; an Int stays an Int", abs),
    p("max", &[], "( a b -- r )", "the larger number (Int if both are Ints; nan if either is nan)", max),
    p("min", &[], "( a b -- r )", "the smaller number (Int if both are Ints; nan if either is nan)", min),
    p("floor", &[], "( n -- d )", "rounds down, as a Double", |c| unary(c, f64::floor)),
    p("ceil", &[], "( n -- d )", "rounds up, as a Double", |c| unary(c, f64::ceil)),
    p("sqrt", &[], "( n -- d )", "square root as a Double (-1 sqrt is nan)", |c| unary(c, f64::sqrt)),
    p("sin", &[], "( n -- d )", "sine of radians", |c| unary(c, f64::sin)),
    p("cos", &[], "( n -- d )", "cosine of radians", |c| unary(c, f64::cos)),
    p("tan", &[], "( n -- d )", "tangent of radians", |c| unary(c, f64::tan)),
    p("exp", &[], "( n -- d )", "e to the power n", |c| unary(c, f64::exp)),
    p("log", &[], "( n -- d )", "natural logarithm (0 log is -inf)", |c| unary(c, f64::ln)),
    p("pow", &[], "( b e -- d )", "b to the power e, as a Double", pow),
    p(
        "atan2",
        &[],
        "( y x -- rad )",
        "the angle of the point (x, y) from +x, in (-π, π] (a yaw from a quaternion's z and w: qz qw atan2 2 *)",
        |c| {
            let [y, x] = c.numbers::<2>("two numbers")?;
            c.push_double(y.atan2(x));
            Ok(())
        },
    ),
    p("pi", &[], "( -- d )", "the number π", |c| {
        c.push_double(std::f64::consts::PI);
        Ok(())
    }),
    p(
        "castToInteger",
        &[],
        "( n -- i )",
        "truncates toward zero; nan, ±inf and out-of-range values are errors",
        cast_to_integer,
    ),
];

fn overflow(ctx: &Ctx) -> RuntimeError {
    RuntimeError::new(format!("integer overflow in `{}`", ctx.word_name()))
}

/// `a + b` as §6.1 defines it, for `+` and `inc`.
fn add_values(ctx: &Ctx, a: &Value, b: &Value) -> Result<Value, RuntimeError> {
    match (a, b) {
        (Value::Int(x), Value::Int(y)) => x.checked_add(*y).map(Value::Int).ok_or_else(|| overflow(ctx)),
        (Value::Str(_), _) | (_, Value::Str(_)) => {
            let limit = ctx.m.limits.string_len;
            let sa = a.to_text_within(limit).ok_or_else(|| too_large(ctx))?;
            let sb = b.to_text_within(limit - sa.len()).ok_or_else(|| too_large(ctx))?;
            Ok(Value::Str(Rc::new(sa + &sb)))
        }
        _ => match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => Ok(Value::Double(x + y)),
            _ => Err(ctx.type_error("two numbers or a string", 2)),
        },
    }
}

fn add(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let r = add_values(ctx, &a[0], &a[1])?;
    ctx.drop_args(2);
    ctx.push(r);
    Ok(())
}

fn inc(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(1)?;
    let r = match &a[0] {
        v if v.is_number() || matches!(v, Value::Str(_)) => add_values(ctx, v, &Value::Int(1))?,
        _ => return Err(ctx.type_error("a number or a string", 1)),
    };
    ctx.drop_args(1);
    ctx.push(r);
    Ok(())
}

/// Int op Int with overflow checking, otherwise the f64 operation.
fn arith(ctx: &mut Ctx, int: fn(i64, i64) -> Option<i64>, dbl: fn(f64, f64) -> f64) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let r = match (&a[0], &a[1]) {
        (Value::Int(x), Value::Int(y)) => Value::Int(int(*x, *y).ok_or_else(|| overflow(ctx))?),
        (x, y) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => Value::Double(dbl(x, y)),
            _ => return Err(ctx.type_error("two numbers", 2)),
        },
    };
    ctx.drop_args(2);
    ctx.push(r);
    Ok(())
}

fn sub(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    arith(ctx, i64::checked_sub, |a, b| a - b)
}

fn mul(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    arith(ctx, i64::checked_mul, |a, b| a * b)
}

fn div(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let [a, b] = ctx.numbers::<2>("two numbers")?;
    ctx.push_double(a / b);
    Ok(())
}

fn rem(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    if let (Value::Int(_), Value::Int(0)) = (&a[0], &a[1]) {
        return Err(RuntimeError::new(format!("`{}` division by zero", ctx.word_name())));
    }
    arith(ctx, |a, b| Some(a.wrapping_rem(b)), |a, b| a % b)
}

fn abs(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(1)?;
    let r = match &a[0] {
        Value::Int(i) => Value::Int(i.checked_abs().ok_or_else(|| overflow(ctx))?),
        Value::Double(d) => Value::Double(d.abs()),
        _ => return Err(ctx.type_error("a number", 1)),
    };
    ctx.drop_args(1);
    ctx.push(r);
    Ok(())
}

fn pick(ctx: &mut Ctx, larger: bool) -> Result<(), RuntimeError> {
    let a = ctx.args(2)?;
    let r = match (&a[0], &a[1]) {
        (Value::Int(x), Value::Int(y)) => Value::Int(if larger { *x.max(y) } else { *x.min(y) }),
        (x, y) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) if x.is_nan() || y.is_nan() => Value::Double(f64::NAN),
            (Some(x), Some(y)) => Value::Double(if larger { x.max(y) } else { x.min(y) }),
            _ => return Err(ctx.type_error("two numbers", 2)),
        },
    };
    ctx.drop_args(2);
    ctx.push(r);
    Ok(())
}

fn max(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    pick(ctx, true)
}

fn min(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    pick(ctx, false)
}

fn unary(ctx: &mut Ctx, f: fn(f64) -> f64) -> Result<(), RuntimeError> {
    let x = ctx.pop_number()?;
    ctx.push_double(f(x));
    Ok(())
}

fn pow(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let [b, e] = ctx.numbers::<2>("two numbers")?;
    ctx.push_double(b.powf(e));
    Ok(())
}

fn cast_to_integer(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let a = ctx.args(1)?;
    let r = match &a[0] {
        Value::Int(i) => *i,
        Value::Double(d) => {
            let t = d.trunc();
            if !t.is_finite() || !(-9_223_372_036_854_775_808.0..9_223_372_036_854_775_808.0).contains(&t) {
                return Err(RuntimeError::new(format!(
                    "`{}` cannot convert {} to an integer",
                    ctx.word_name(),
                    a[0].short_repr()
                )));
            }
            t as i64
        }
        _ => return Err(ctx.type_error("a number", 1)),
    };
    ctx.drop_args(1);
    ctx.push_int(r);
    Ok(())
}
