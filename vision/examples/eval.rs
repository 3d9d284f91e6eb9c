//! The acceptance evaluation of vision.md §22 (the same `eval::main` as `back vision-eval`):
//! one row per target T0–T10 with measured value, target and PASS/FAIL.
//!
//! `cargo run --release -p back-vision --example eval -- --tier full [--only T4,T7] [--seed N]
//! [--json FILE] [--strict-perf]`

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let bar = back_vision::progress_bar::Bar::new(0, "targets");
    std::process::exit(back_vision::eval::main(&args, &bar));
}
