//! The facade that joins the compiler and the VM: constructors that wire `compile` into a
//! machine, run-until-idle helpers and the disassembler entry point.

use crate::bytecode::disassemble;
use crate::compiler::compile;
use crate::dictionary::Builtins;
use crate::error::{CompileError, Error};
use crate::host::PostOffice;
use crate::pack::{Registry, RegistryError, WordPack};
use crate::span::Source;
use crate::vm::{Tick, Vm};
use std::sync::Arc;

/// The core words only.
pub fn core_builtins() -> Arc<Builtins> {
    match Registry::new().finish() {
        Ok(b) => b,
        // The core table always holds the words `finish` needs (a unit test checks it).
        Err(e) => panic!("core word table is broken: {e}"),
    }
}

/// The core words plus the given packs, in order.
pub fn builtins_with(packs: &[(&str, &dyn WordPack)]) -> Result<Arc<Builtins>, RegistryError> {
    let mut r = Registry::new();
    for (name, p) in packs {
        r.install(name, *p)?;
    }
    r.finish()
}

impl Vm {
    /// A machine with its own post office.
    pub fn new(builtins: Arc<Builtins>, name: &str) -> Vm {
        Vm::with_compiler(builtins, name, compile, PostOffice::new())
    }

    /// A machine that shares a post office with other machines of its host.
    pub fn with_post(builtins: Arc<Builtins>, name: &str, post: Arc<PostOffice>) -> Vm {
        Vm::with_compiler(builtins, name, compile, post)
    }

    /// Submits each pack source word (`Registry::source`) in order and runs them until idle.
    pub fn load_pack_sources(&mut self) -> Result<(), Error> {
        let sources: Vec<(String, String)> = self.builtins().sources().to_vec();
        for (name, text) in sources {
            self.submit(&format!("<pack {name}>"), &text)?;
            self.run_until_idle()?;
        }
        Ok(())
    }

    /// Ticks until the machine is idle or paused (sleeping through waits). A runtime error is
    /// returned; an interrupt is returned as `Ok(Tick::Interrupted)`.
    pub fn run_until_idle(&mut self) -> Result<Tick, Error> {
        loop {
            if let Some(e) = self.deliver_mail().into_iter().next() {
                return Err(e.into());
            }
            match self.tick() {
                Tick::Yielded | Tick::Budget => {}
                Tick::Waiting(t) => {
                    let dt = t - self.now();
                    if dt > 0.0 {
                        std::thread::sleep(std::time::Duration::from_secs_f64(dt.min(0.05)));
                    }
                }
                Tick::Error(e) => return Err(e.into()),
                Tick::Idle | Tick::Paused if self.has_mail() => {}
                t => return Ok(t),
            }
        }
    }

    /// Submits `text` and runs it until idle.
    pub fn run(&mut self, source_name: &str, text: &str) -> Result<Tick, Error> {
        self.submit(source_name, text)?;
        self.run_until_idle()
    }
}

/// The `--disasm` listing of a program and of every compound in it.
pub fn disassemble_program(builtins: &Builtins, source_name: &str, text: &str) -> Result<String, CompileError> {
    let comp = compile(builtins, Source::new(source_name, text))?;
    let mut out = String::new();
    if let Some(ch) = comp.chunk_if_built() {
        disassemble(ch, source_name, &mut out);
    }
    Ok(out)
}
