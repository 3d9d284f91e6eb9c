//! Lexes, compiles and runs arbitrary input on a fresh machine with small limits.
//!
//! The input is split at the byte 0x01 into at most three submissions (the third keeps any
//! further 0x01 bytes), each converted lossily to UTF-8, so later chunks exercise resuming
//! after an error or a pause. Any panic or abort is a bug in the VM.
//!
//! The procedure is `lang/tests/support/fuzz_run.rs`, shared with the regression test that
//! replays saved crashes.

#![no_main]

#[path = "../../lang/tests/support/fuzz_run.rs"]
mod fuzz_run;

use back_lang::{core_builtins, Builtins};
use libfuzzer_sys::fuzz_target;
use std::sync::{Arc, OnceLock};

fn builtins() -> Arc<Builtins> {
    // Built once: the registry leaks its word names on every build.
    static B: OnceLock<Arc<Builtins>> = OnceLock::new();
    B.get_or_init(core_builtins).clone()
}

fuzz_target!(|data: &[u8]| fuzz_run::run(&builtins(), data));
