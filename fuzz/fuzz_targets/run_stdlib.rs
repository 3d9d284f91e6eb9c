//! The `run_program` procedure on a machine with the standard library loaded, so that random
//! programs reach the library words, `catch`, `expectArgs` and `wordError`.

#![no_main]

#[path = "../../lang/tests/support/fuzz_run.rs"]
mod fuzz_run;

use back_lang::{core_builtins, Builtins};
use libfuzzer_sys::fuzz_target;
use std::sync::{Arc, OnceLock};

fn builtins() -> Arc<Builtins> {
    static B: OnceLock<Arc<Builtins>> = OnceLock::new();
    B.get_or_init(core_builtins).clone()
}

fuzz_target!(|data: &[u8]| fuzz_run::run_prepared(&builtins(), data, |vm| {
    if let Err(e) = back_stdlib::install(vm) {
        panic!("the library does not load: {}", e.render());
    }
}));
