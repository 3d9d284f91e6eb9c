//! The round-trip law (§3.6): for generated values, running the text of `repr` pushes an
//! identical value. Symbols and word references are checked inside a compound (exception 1).

use back_lang::compiler::STRUCTURE_TOKENS;
use back_lang::{core_builtins, Builtins, Compound, Thread, Value, Vm};
use proptest::prelude::*;
use std::rc::Rc;
use std::sync::Arc;

/// A description of a value that is `Send` (values themselves hold `Rc`s).
#[derive(Clone, Debug)]
enum Gen {
    Int(i64),
    Double(f64),
    Str(String),
    Symbol(String),
    Word(&'static str),
    EePose([f64; 7]),
    ArmPose([f64; 7]),
    List(Vec<Gen>, Option<String>),
    Thread(Vec<Gen>, Vec<Gen>),
}

/// Builtins whose references print and read back as themselves anywhere (no folding, no quote).
const WORDS: &[&str] =
    &["+", "plus", "dup", "swap", "print", "map", "[", "]", "endArgs", "first", "while", "ift", "%", "||"];

fn double() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-0.0),
        Just(1e16),
        Just(1e-5),
        (-1e6f64..1e6f64),
    ]
}

fn symbol() -> impl Strategy<Value = String> {
    // A source symbol is never a structure spelling such as `oB` (which reads as `{`).
    "[A-Za-z_][A-Za-z0-9_]{0,8}".prop_filter("not a builtin, a structure token or a number", |s| {
        let b = builtins();
        b.lookup(s).is_none()
            && !STRUCTURE_TOKENS.contains(&s.as_str())
            && !matches!(s.to_ascii_lowercase().as_str(), "inf" | "infinity" | "nan")
    })
}

fn leaf() -> impl Strategy<Value = Gen> {
    prop_oneof![
        any::<i64>().prop_map(Gen::Int),
        double().prop_map(Gen::Double),
        any::<String>().prop_map(Gen::Str),
        "[ -~\\n\\t\\r\"\\\\é✓]{0,12}".prop_map(Gen::Str),
        symbol().prop_map(Gen::Symbol),
        prop::sample::select(WORDS).prop_map(Gen::Word),
        prop::array::uniform7(double()).prop_map(Gen::EePose),
        prop::array::uniform7(double()).prop_map(Gen::ArmPose),
    ]
}

fn gen() -> impl Strategy<Value = Gen> {
    leaf().prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            (prop::collection::vec(inner.clone(), 0..6), prop::option::of("[a-z \"\\\\]{1,10}"))
                .prop_map(|(v, h)| Gen::List(v, h)),
            (prop::collection::vec(inner.clone(), 0..4), prop::collection::vec(inner, 0..4))
                .prop_map(|(d, c)| Gen::Thread(d, c)),
        ]
    })
}

fn builtins() -> Arc<Builtins> {
    thread_local! { static B: Arc<Builtins> = core_builtins(); }
    B.with(|b| b.clone())
}

fn build(g: &Gen, b: &Builtins) -> Value {
    match g {
        Gen::Int(i) => Value::Int(*i),
        Gen::Double(d) => Value::Double(*d),
        Gen::Str(s) => Value::str(s.clone()),
        Gen::Symbol(s) => Value::Symbol(back_lang::intern(s)),
        Gen::Word(w) => b.lookup(w).map(Value::Word).unwrap_or(Value::Int(0)),
        Gen::EePose(p) => Value::EePose(Rc::new(*p)),
        Gen::ArmPose(p) => Value::ArmPose(Rc::new(*p)),
        Gen::List(v, h) => Value::Compound(Rc::new(Compound::with_help(
            v.iter().map(|x| build(x, b)).collect(),
            h.clone().map(Rc::new),
        ))),
        Gen::Thread(d, c) => Value::Thread(Rc::new(Thread {
            data: d.iter().map(|x| build(x, b)).collect(),
            code: c.iter().map(|x| build(x, b)).collect(),
        })),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn repr_reads_back_identical(g in gen()) {
        let b = builtins();
        let v = build(&g, &b);
        let bare = matches!(v, Value::Symbol(_) | Value::Word(_));
        // Exception 1: a top-level symbol or word would run, so read it back inside a compound.
        let text = if bare { format!("( {} ) car", v.repr()) } else { v.repr() };
        let mut vm = Vm::new(b, "rt");
        vm.set_output(Box::new(std::io::sink()));
        let r = vm.run("<rt>", &text);
        prop_assert!(r.is_ok(), "{text} failed: {:?}", r.err().map(|e| e.render()));
        let stack = vm.data_stack();
        prop_assert_eq!(stack.len(), 1, "{} left {} values", text, stack.len());
        prop_assert!(stack[0].identical(&v), "{} read back as {}", v.repr(), stack[0].repr());
    }
}
