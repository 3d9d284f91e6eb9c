//! The Back language: lexer → compiler → bytecode ← VM, and the word-pack embedding API.

pub mod bytecode;
pub mod compiler;
pub mod dictionary;
pub mod error;
mod facade;
pub mod host;
pub mod lexer;
pub mod pack;
pub mod pose;
pub mod span;
pub mod suggest;
pub mod value;
pub mod vm;

pub use dictionary::{intern, symbol_name, Builtins, Spelling, SymbolId, WordDef, WordId};
pub use error::{CompileError, CompileErrorKind, Error, RuntimeError};
pub use facade::{builtins_with, core_builtins, disassemble_program};
pub use host::{Delivery, Host, HostEvent, Mail, PostOffice};
pub use pack::{Ctx, Extensions, Prim, Registry, RegistryError, WordPack};
pub use span::{Location, Source, Span};
pub use value::{Compound, Thread, Value};
pub use vm::{CaptureOutput, Clock, Limits, ManualClock, SystemClock, Tick, Vm};
