//! Builds the machine every front end uses: the installed packs (robots, vision), the embedded standard library
//! (loaded, and found by `import`), the working directory as the import base, and the packs'
//! Back sources.

use back_lang::{core_builtins, Builtins, Error, Registry, Vm};
use std::sync::{Arc, OnceLock};

/// The process's vision pack: one state that every machine's vision words share and that robot
/// sessions attach their cameras to (relative paths resolve against the working directory).
pub fn vision() -> &'static back_vision::VisionPack {
    static VISION: OnceLock<back_vision::VisionPack> = OnceLock::new();
    VISION.get_or_init(|| {
        let pack = back_vision::VisionPack::new(back_vision::VisionConfig {
            data_dir: std::env::current_dir().unwrap_or_else(|_| ".".into()),
            ..back_vision::VisionConfig::default()
        });
        pack.set_progress(Arc::new(back_vision::progress_bar::Bar::default()));
        pack
    })
}

/// The builtin table of this binary: the core words, the robot packs and the vision pack.
pub fn builtins() -> Arc<Builtins> {
    let mut r = Registry::new();
    let installed = back_robots::words::install_all(&mut r).and_then(|()| r.install("vision", vision()));
    match installed.and_then(|()| r.finish()) {
        Ok(b) => b,
        // The packs' names are distinct (a test of back-robots installs them all); if that ever
        // broke, the language still works and says why the robot words are missing.
        Err(e) => {
            eprintln!("back: the robot words could not be installed: {e}");
            core_builtins()
        }
    }
}

/// Prepares a machine the way every front end does: the working directory for `import`, the
/// standard library, the packs' Back sources.
pub fn prepare(vm: &mut Vm, no_stdlib: bool) -> Result<(), Error> {
    vm.set_base_dir(std::env::current_dir().ok());
    if !no_stdlib {
        back_stdlib::install(vm)?;
    }
    vm.load_pack_sources()
}

/// The `main` machine, ready for user text.
pub fn new_machine(builtins: Arc<Builtins>, no_stdlib: bool) -> Result<Vm, Error> {
    let mut vm = Vm::new(builtins, "main");
    prepare(&mut vm, no_stdlib)?;
    Ok(vm)
}
