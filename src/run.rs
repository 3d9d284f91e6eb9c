//! Script mode (§9): run files and `-e` texts in order on one machine until idle, then report.

use crate::cli::{Input, Options};
use crate::machine::{builtins, new_machine};
use back_lang::{disassemble_program, Error, Tick, Vm};
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Reads one input: `(source name, text)`; `Err` is a message for exit status 2.
pub fn read_input(input: &Input) -> Result<(String, String), String> {
    match input {
        Input::Expr(n, text) => Ok((format!("<e{n}>"), text.clone())),
        Input::Stdin => {
            let mut s = String::new();
            std::io::stdin().read_to_string(&mut s).map_err(|e| format!("cannot read standard input: {e}"))?;
            Ok(("<stdin>".into(), s))
        }
        Input::File(path) => {
            let bytes = std::fs::read(path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
            let text = String::from_utf8(bytes).map_err(|_| format!("`{path}` is not UTF-8 text"))?;
            Ok((path.clone(), text))
        }
    }
}

/// Ctrl-C sets the machine's interrupt flag; a second one while the first is unhandled exits.
fn install_interrupt(flag: Arc<AtomicBool>) {
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::Relaxed) {
            eprintln!("interrupted");
            std::process::exit(130);
        }
    });
}

fn print_stack(vm: &Vm) {
    let mut out = std::io::stdout().lock();
    let limit = vm.limits().string_len;
    for v in vm.data_stack() {
        let r = v.repr_within(limit).unwrap_or_else(|| format!("{} (too large to print whole)", v.short_repr()));
        let _ = writeln!(out, "{r}");
    }
    let _ = out.flush();
}

pub fn main(opts: &Options) -> i32 {
    let mut texts = vec![];
    for input in &opts.inputs {
        match read_input(input) {
            Ok(t) => texts.push(t),
            Err(msg) => {
                eprintln!("back: {msg}");
                return 2;
            }
        }
    }
    let mut vm = match new_machine(builtins(), opts.no_stdlib) {
        Ok(vm) => vm,
        Err(e) => {
            eprint!("{}", e.render());
            return 1;
        }
    };
    vm.set_output(Box::new(std::io::BufWriter::new(std::io::stdout())));
    install_interrupt(vm.interrupt_handle());
    let code = run_all(&mut vm, &texts);
    vm.flush();
    if opts.stack {
        print_stack(&vm);
    }
    code
}

fn run_all(vm: &mut Vm, texts: &[(String, String)]) -> i32 {
    for (name, text) in texts {
        let outcome = vm.submit(name, text).map_err(Error::from).and_then(|()| vm.run_until_idle());
        vm.flush();
        match outcome {
            Ok(Tick::Paused) => {
                eprintln!("back: paused ({} left to run)", vm.call_stack_len());
                return 0;
            }
            Ok(Tick::Interrupted) => {
                eprintln!("interrupted");
                return 130;
            }
            Ok(_) => {}
            Err(e) => {
                eprint!("{}", e.render());
                return 1;
            }
        }
    }
    0
}

pub fn disasm(opts: &Options) -> i32 {
    let b = builtins();
    for input in &opts.inputs {
        let (name, text) = match read_input(input) {
            Ok(t) => t,
            Err(msg) => {
                eprintln!("back: {msg}");
                return 2;
            }
        };
        match disassemble_program(&b, &name, &text) {
            Ok(listing) => print!("{listing}"),
            Err(e) => {
                eprint!("{}", e.render());
                return 1;
            }
        }
    }
    0
}
