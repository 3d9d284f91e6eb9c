//! Builds the machine every front end uses: the installed packs, the embedded standard library
//! (loaded, and found by `import`), the working directory as the import base, and the packs'
//! Back sources.

use back_lang::{core_builtins, Builtins, Error, Vm};
use std::sync::Arc;

/// The builtin table of this binary (core words; later issues add their packs here).
pub fn builtins() -> Arc<Builtins> {
    core_builtins()
}

/// The `main` machine, ready for user text.
pub fn new_machine(builtins: Arc<Builtins>, no_stdlib: bool) -> Result<Vm, Error> {
    let mut vm = Vm::new(builtins, "main");
    vm.set_base_dir(std::env::current_dir().ok());
    if !no_stdlib {
        back_stdlib::install(&mut vm)?;
    }
    vm.load_pack_sources()?;
    Ok(vm)
}
