//! The embedded library files and loading them into a machine.

use back_lang::{Error, Vm};

/// The library, as `(file name, text)` in loading order; `import` also finds them by name.
pub const FILES: &[(&str, &str)] = &[
    ("stack.back", include_str!("../lib/stack.back")),
    ("types.back", include_str!("../lib/types.back")),
    ("control.back", include_str!("../lib/control.back")),
    ("math.back", include_str!("../lib/math.back")),
    ("list.back", include_str!("../lib/list.back")),
    ("string.back", include_str!("../lib/string.back")),
    ("test.back", include_str!("../lib/test.back")),
];

/// Makes the library importable and runs every file of it on `vm` (source `<stdlib>/NAME`).
pub fn install(vm: &mut Vm) -> Result<(), Error> {
    vm.set_library(FILES);
    for (name, text) in FILES {
        // The files only define words: each runs to its end in one go.
        vm.run(&format!("<stdlib>/{name}"), text)?;
    }
    Ok(())
}
