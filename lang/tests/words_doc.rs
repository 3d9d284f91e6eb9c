//! `lang/WORDS.md`, the reference of the core words, is generated from the primitive tables (the
//! same rows that registration and `help` use). This test fails when it is out of date; run it
//! with `BACK_BLESS=1` to rewrite the file.

use back_lang::core_builtins;

fn render() -> String {
    let b = core_builtins();
    let mut out = String::from(
        "# Core words\n\nGenerated from the primitive tables of `back-lang` by \
         `BACK_BLESS=1 cargo test -p back-lang --test words_doc`; do not edit by hand.\n\n\
         | word | aliases | effect | meaning |\n|---|---|---|---|\n",
    );
    for w in b.words() {
        let esc = |t: &str| t.replace('|', "\\|");
        let aliases: Vec<String> = w.aliases.iter().map(|a| format!("`{}`", esc(a))).collect();
        out.push_str(&format!(
            "| `{}` | {} | `{}` | {} |\n",
            esc(w.name),
            aliases.join(" "),
            esc(&w.effect),
            esc(&w.doc)
        ));
    }
    out
}

#[test]
fn words_md_is_up_to_date() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/WORDS.md");
    let want = render();
    if std::env::var_os("BACK_BLESS").is_some() {
        std::fs::write(path, &want).expect("write WORDS.md");
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(have == want, "lang/WORDS.md is out of date: run `BACK_BLESS=1 cargo test -p back-lang --test words_doc`");
}

#[test]
fn every_word_has_an_effect_and_a_doc() {
    for w in core_builtins().words() {
        assert!(
            w.effect.starts_with("( ") && w.effect.ends_with(" )") && w.effect.contains("--"),
            "{}: {}",
            w.name,
            w.effect
        );
        assert!(!w.doc.is_empty(), "{} has no doc", w.name);
    }
}
