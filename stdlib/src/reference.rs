//! `stdlib/WORDS.md`: every library word with its stack effect and help, read from a machine
//! that loaded the library (the help texts `define` stored), plus the core primitives the
//! library is built on.

use crate::library::FILES;
use back_lang::{core_builtins, Value, Vm};

/// Core words added to `back-lang` for the library (documented in `lang/WORDS.md` too).
pub const CORE_PRIMITIVES: &[&str] = &[
    "strLength",
    "substring",
    "split",
    "toUpper",
    "toLower",
    "trim",
    "toNumber",
    "toString",
    "toFixed",
    "sortByKeys",
    "pick",
    "kindOf",
    "catch",
    "endCatch",
    "expectArgs",
    "wordError",
];

/// `(file, [(word, help)])` for every library file, words sorted by name.
pub fn stdlib_words() -> Vec<(&'static str, Vec<(String, String)>)> {
    let mut vm = Vm::new(core_builtins(), "reference");
    vm.set_output(Box::new(std::io::sink()));
    let mut seen: Vec<&'static str> = vec![];
    let mut out = vec![];
    for (file, text) in FILES {
        // A library that does not load is caught by the library's own tests.
        let _ = vm.run(&format!("<stdlib>/{file}"), text);
        let mut words = vec![];
        for name in vm.variable_names() {
            if seen.contains(&name) {
                continue;
            }
            seen.push(name);
            if let Some(Value::Compound(c)) = vm.variable(name) {
                if let Some(help) = &c.help {
                    words.push((name.to_string(), help.to_string()));
                }
            }
        }
        out.push((*file, words));
    }
    out
}

/// Splits `( a -- b ) text` into the effect and the text.
fn split_help(help: &str) -> (&str, &str) {
    match help.find(" )") {
        Some(i) if help.starts_with("( ") => (&help[..i + 2], help[i + 2..].trim_start()),
        _ => ("", help),
    }
}

/// The text of `stdlib/WORDS.md`.
pub fn reference_markdown() -> String {
    let esc = |t: &str| t.replace('|', "\\|");
    let mut out = String::from(
        "# Standard library words\n\nGenerated from the help texts of the library by \
         `BACK_BLESS=1 cargo test -p back-stdlib --test words_doc`; do not edit by hand. \
         Every word is loaded into every machine (`back --no-stdlib` starts without them); \
         `( WORD ) help` prints the same text. Every word checks its arguments first: too few \
         values, or a value of the wrong kind, is an error that names the word, points at the place \
         it was called and leaves the stack as it was.\n",
    );
    for (file, words) in stdlib_words() {
        out.push_str(&format!("\n## `{file}`\n\n| word | effect | meaning |\n|---|---|---|\n"));
        for (name, help) in words {
            let (effect, text) = split_help(&help);
            out.push_str(&format!("| `{name}` | `{}` | {} |\n", esc(effect), esc(text)));
        }
    }
    out.push_str(
        "\n## Core primitives the library is built on\n\nNative words of `back-lang` (listed with the \
         other core words in `lang/WORDS.md`).\n\n| word | effect | meaning |\n|---|---|---|\n",
    );
    let b = core_builtins();
    for name in CORE_PRIMITIVES {
        if let Some(w) = b.words().iter().find(|w| w.name == *name) {
            out.push_str(&format!("| `{name}` | `{}` | {} |\n", esc(&w.effect), esc(&w.doc)));
        }
    }
    out
}
