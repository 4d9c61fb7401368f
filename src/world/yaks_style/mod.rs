//! The Yaks-style text world format (reference: `worlds/README.md`): parser and writer.

mod lex;
mod parse;
mod write;

pub use parse::{KEYWORDS, parse};
pub use write::write;
