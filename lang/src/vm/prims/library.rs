//! Words for writing libraries in Back: catching errors, checking a word's arguments and
//! failing as that word, and asking a value's kind.

use super::p;
use crate::dictionary::{intern, SymbolId};
use crate::error::RuntimeError;
use crate::pack::{list_and, Control, Ctx, Effect, Prim, WordFailure};
use crate::value::Value;
use std::sync::OnceLock;

pub(crate) const PRIMS: &[Prim] = &[
    p(
        "catch",
        &[],
        "( x -- … 0 | s )",
        "executes x; pushes 0 if it finished, or, if it raised a runtime error, restores the data stack \
         as it was without x and pushes the message",
        catch,
    ),
    p(
        "endCatch",
        &[],
        "( saved -- 0 )",
        "where a `catch` ends in its §7.3 form (`' SAVED endCatch`, SAVED the data stack as it was): \
         the protected value finished, so it drops SAVED and pushes 0",
        |c| {
            c.pop_list()?;
            c.push_int(0);
            Ok(())
        },
    ),
    p(
        "expectArgs",
        &[],
        "( kinds -- )",
        "checks the values the running word was given against a list of kinds (value number integer \
         string list compound name symbol pose armPose thread), deepest first; on a mismatch the word \
         fails where it was called, with the stack as it was",
        expect_args,
    ),
    p(
        "wordError",
        &[],
        "( s -- )",
        "the running word fails with the message `` `WORD` s ``, reported where it was called",
        |c| {
            let s = c.pop_string()?;
            let failure = WordFailure::Message(s.to_string());
            c.set_effect(Effect::FailAsWord { failure, arg: Value::Str(s) });
            Ok(())
        },
    ),
    p(
        "kindOf",
        &[],
        "( x -- s )",
        "the kind of x: \"int\" \"double\" \"string\" \"symbol\" \"word\" \"list\" \"eePose\" \"armPose\" \
         \"thread\" or \"file\"",
        |c| {
            let v = c.pop()?;
            c.push(Value::str(kind_name(&v)));
            Ok(())
        },
    ),
];

/// Inside a thread, `catch` becomes X(x) ' SAVED endCatch at the front of the code: a later
/// step that fails finds the marker there and the thread goes on after it (see `thread::step`).
fn catch(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let x = ctx.pop()?;
    ctx.control(Control::Catch(x));
    Ok(())
}

pub(crate) fn kind_name(v: &Value) -> &'static str {
    match v {
        Value::Int(_) => "int",
        Value::Double(_) => "double",
        Value::Str(_) => "string",
        Value::Symbol(_) => "symbol",
        Value::Word(_) => "word",
        Value::Compound(_) => "list",
        Value::EePose(_) => "eePose",
        Value::ArmPose(_) => "armPose",
        Value::Thread(_) => "thread",
        Value::File(_) => "file",
    }
}

/// One kind `expectArgs` knows: its name, the words for one and for several in messages, and
/// the test.
struct Kind {
    name: &'static str,
    one: &'static str,
    many: &'static str,
    test: fn(&Value) -> bool,
}

const KINDS: &[Kind] = &[
    Kind { name: "value", one: "a value", many: "values", test: |_| true },
    Kind { name: "number", one: "a number", many: "numbers", test: Value::is_number },
    Kind { name: "integer", one: "an integer", many: "integers", test: |v| matches!(v, Value::Int(_)) },
    Kind { name: "string", one: "a string", many: "strings", test: |v| matches!(v, Value::Str(_)) },
    Kind { name: "list", one: "a list", many: "lists", test: |v| matches!(v, Value::Compound(_)) },
    Kind { name: "compound", one: "a compound", many: "compounds", test: |v| matches!(v, Value::Compound(_)) },
    Kind { name: "name", one: "a name", many: "names", test: |v| matches!(v, Value::Str(_) | Value::Symbol(_)) },
    Kind { name: "symbol", one: "a symbol", many: "symbols", test: |v| matches!(v, Value::Symbol(_)) },
    Kind { name: "pose", one: "a pose", many: "poses", test: |v| matches!(v, Value::EePose(_)) },
    Kind { name: "armPose", one: "an arm pose", many: "arm poses", test: |v| matches!(v, Value::ArmPose(_)) },
    Kind { name: "thread", one: "a thread", many: "threads", test: |v| matches!(v, Value::Thread(_)) },
];

const COUNTS: [&str; 9] = ["two", "three", "four", "five", "six", "seven", "eight", "nine", "ten"];

/// DESC of §5.2 for a run of kinds: `a list and a value`, `three numbers`, `a string and two integers`.
fn describe(kinds: &[&Kind]) -> String {
    let mut parts: Vec<String> = vec![];
    let mut i = 0;
    while i < kinds.len() {
        let run = kinds[i..].iter().take_while(|k| k.name == kinds[i].name).count();
        parts.push(match run {
            1 => kinds[i].one.to_string(),
            n => format!("{} {}", COUNTS.get(n - 2).map_or_else(|| n.to_string(), |c| c.to_string()), kinds[i].many),
        });
        i += run;
    }
    list_and(&parts)
}

/// The interned names of [`KINDS`], so a kind list is read without touching the interner.
fn kind_ids() -> &'static [SymbolId] {
    static IDS: OnceLock<Vec<SymbolId>> = OnceLock::new();
    IDS.get_or_init(|| KINDS.iter().map(|k| intern(k.name)).collect())
}

fn kind_of(e: &Value) -> Option<&'static Kind> {
    match e {
        Value::Symbol(s) => kind_ids().iter().position(|id| id == s).and_then(|i| KINDS.get(i)),
        Value::Str(s) => KINDS.iter().find(|k| k.name == s.as_str()),
        _ => None,
    }
}

/// Runs at the start of most library words, so the passing case allocates nothing.
fn expect_args(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let spec = ctx.check(1, "a list of kinds", |a| a[0].as_list().cloned())?;
    let n = spec.elems.len();
    // The values checked sit under the kind list; `None` when there are too few.
    let start = (ctx.depth() - 1).checked_sub(n);
    // One pass: every kind must be known (whatever the stack holds), and each present value
    // must match its kind.
    let mut matches = start.is_some();
    for (i, e) in spec.elems.iter().enumerate() {
        let Some(k) = kind_of(e) else {
            let known: Vec<&str> = KINDS.iter().map(|k| k.name).collect();
            return Err(ctx.error(format!("unknown kind {} (the kinds are {})", e.short_repr(), known.join(" "))));
        };
        if let Some(s) = start {
            matches = matches && ctx.stack().get(s + i).is_some_and(k.test);
        }
    }
    ctx.drop_args(1);
    if matches {
        return Ok(());
    }
    let depth = ctx.depth();
    let Some(start) = start else {
        let failure = WordFailure::Underflow { need: n, found: depth };
        ctx.set_effect(Effect::FailAsWord { failure, arg: Value::Compound(spec) });
        return Ok(());
    };
    let args = &ctx.stack()[start..];
    let kinds: Vec<&Kind> = spec.elems.iter().filter_map(kind_of).collect();
    let found: Vec<String> = args.iter().map(Value::short_repr).collect();
    let failure = WordFailure::Type { desc: describe(&kinds), found: list_and(&found) };
    ctx.set_effect(Effect::FailAsWord { failure, arg: Value::Compound(spec) });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(names: &[&str]) -> Vec<&'static Kind> {
        names.iter().filter_map(|n| KINDS.iter().find(|k| k.name == *n)).collect()
    }

    #[test]
    fn descriptions_group_runs_of_one_kind() {
        assert_eq!(describe(&kinds(&["list", "value"])), "a list and a value");
        assert_eq!(describe(&kinds(&["number", "number", "number"])), "three numbers");
        assert_eq!(describe(&kinds(&["string", "integer", "integer"])), "a string and two integers");
        assert_eq!(describe(&kinds(&["integer"])), "an integer");
        assert_eq!(describe(&kinds(&["value"; 12])), "12 values");
    }
}
