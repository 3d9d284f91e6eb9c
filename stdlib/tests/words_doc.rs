//! `stdlib/WORDS.md` is generated from the library's help texts; this test fails when it is out
//! of date (run it with `BACK_BLESS=1` to rewrite the file) or when a word lacks a stack effect.

use back_stdlib::{reference_markdown, stdlib_words, CORE_PRIMITIVES};

#[test]
fn words_md_is_up_to_date() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/WORDS.md");
    let want = reference_markdown();
    if std::env::var_os("BACK_BLESS").is_some() {
        std::fs::write(path, &want).expect("write WORDS.md");
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "stdlib/WORDS.md is out of date: run `BACK_BLESS=1 cargo test -p back-stdlib --test words_doc`"
    );
}

/// The words the stdlib issue names, each of which must be defined with a help text.
const REQUIRED: &[&str] = &[
    "reverse",
    "range",
    "iota",
    "last",
    "contains",
    "indexOf",
    "take",
    "skip",
    "sort",
    "sortBy",
    "zip",
    "flatten",
    "each",
    "foldLeft",
    "count",
    "any",
    "all",
    "maxOf",
    "minOf",
    "mean",
    "unique",
    "sq",
    "clamp",
    "sign",
    "lerp",
    "degToRad",
    "radToDeg",
    "isEven",
    "isOdd",
    "gcd",
    "nip",
    "tuck",
    "times",
    "doUntil",
    "joinWith",
    "startsWith",
    "endsWith",
    "test",
    "assertEq",
    "assertNear",
    "assertError",
];

/// Listed string words that are core primitives rather than Back definitions.
const REQUIRED_PRIMITIVES: &[&str] =
    &["strLength", "substring", "split", "toUpper", "toLower", "trim", "toNumber", "toString"];

#[test]
fn every_word_states_its_stack_effect() {
    let words: Vec<(String, String)> = stdlib_words().into_iter().flat_map(|(_, w)| w).collect();
    for (name, help) in &words {
        let effect_end = help.find(" )");
        assert!(
            help.starts_with("( ") && help.contains(" -- ") && effect_end.is_some_and(|i| help.len() > i + 3),
            "{name}: help must start with its stack effect and say what the word does: {help:?}"
        );
    }
    for name in REQUIRED {
        assert!(words.iter().any(|(n, _)| n == name), "the library does not define `{name}`");
    }
    for name in REQUIRED_PRIMITIVES {
        assert!(CORE_PRIMITIVES.contains(name), "`{name}` is not listed as a core primitive");
    }
    let b = back_lang::core_builtins();
    for name in CORE_PRIMITIVES {
        assert!(b.words().iter().any(|w| w.name == *name), "`{name}` is not a core word");
    }
}
