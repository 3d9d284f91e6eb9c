//! The Back standard library: `.back` sources embedded into the binary (filled in by the stdlib issue).

/// The embedded standard library files, as `(name, source)` pairs that `import` finds last.
pub const FILES: &[(&str, &str)] = &[];
