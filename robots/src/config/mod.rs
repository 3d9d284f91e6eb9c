//! Config files (robots.md §3): the serde schema, the defaults of each robot kind, validation
//! with file, line and key in every message, the shipped configs and sets.

mod schema;

pub use schema::*;
