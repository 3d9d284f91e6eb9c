//! Runs arbitrary input on the two machines of a simulated Baxter (`--robot baxter`, stepped):
//! the input is split at the byte 0x01 into at most three submissions, alternating between
//! `baxter_left` and `baxter_right`, each followed by at most 300 lockstep rounds (3 s of sim
//! time). Robot words with random arguments, waits, sendProgram between the arms, the e-stop:
//! any panic or abort is a bug in the robot packs, the simulator or the VM.

#![no_main]

use back_lang::{Builtins, Limits};
use back_robots::words::{robot_builtins, session_for_robot};
use libfuzzer_sys::fuzz_target;
use std::sync::{Arc, OnceLock};

const ROUNDS: usize = 300;

fn builtins() -> Arc<Builtins> {
    // Built once: the registry leaks its word names on every build.
    static B: OnceLock<Arc<Builtins>> = OnceLock::new();
    B.get_or_init(|| robot_builtins().expect("the robot packs install")).clone()
}

fuzz_target!(|data: &[u8]| {
    let has = |needle: &[u8]| data.windows(needle.len()).any(|w| w == needle);
    // Nothing may reach the file system (the face image word reads files too).
    if has(b"file") || has(b"import") || has(b"Image") {
        return;
    }
    let Ok(mut s) = session_for_robot(builtins(), "baxter", None, &|vm| {
        vm.set_output(Box::new(std::io::sink()));
        vm.set_limits(Limits { call_depth: 2000, data_stack: 100_000, compound_len: 100_000, string_len: 1 << 12, ..Limits::default() });
        vm.set_budget(2000);
        Ok(())
    }) else {
        return;
    };
    for (k, chunk) in data.splitn(3, |&b| b == 0x01).enumerate() {
        let text = String::from_utf8_lossy(chunk);
        if s.submit(k % 2, "<fuzz>", &text).is_err() {
            continue;
        }
        for _ in 0..ROUNDS {
            s.lockstep_round();
            if !s.busy() {
                break;
            }
        }
    }
    for vm in &s.machines {
        for v in vm.data_stack() {
            let _ = v.short_repr();
        }
    }
});
