//! `back test`: the subcommand is reserved here; the stdlib issue brings the runner itself.

pub fn main(_paths: &[String]) -> i32 {
    eprintln!("back test: the Back test runner arrives with the standard library (issue 3)");
    2
}
