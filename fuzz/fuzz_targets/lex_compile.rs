//! Lexes and compiles (and disassembles) arbitrary input; it must never panic.

#![no_main]

use back_lang::{core_builtins, disassemble_program, Builtins};
use libfuzzer_sys::fuzz_target;
use std::sync::{Arc, OnceLock};

fn builtins() -> Arc<Builtins> {
    // Built once: the registry leaks its word names on every build.
    static B: OnceLock<Arc<Builtins>> = OnceLock::new();
    B.get_or_init(core_builtins).clone()
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = disassemble_program(&builtins(), "<fuzz>", &text);
});
