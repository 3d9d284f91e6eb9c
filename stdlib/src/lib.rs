//! The Back standard library: `.back` sources embedded in the binary and loaded into every
//! machine, their generated reference, and the engine of `back test`.

mod library;
mod reference;
mod testing;

pub use library::{install, FILES};
pub use reference::{reference_markdown, stdlib_words, CORE_PRIMITIVES};
pub use testing::{find_test_files, run_test_file, TestBed, TestOutcome, DEFAULT_TEST_DIRS};
