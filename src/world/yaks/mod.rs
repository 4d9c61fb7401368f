//! The Yaks-style text world format: parser and writer.

use super::{Diagnostic, Diagnostics, World};

/// Parse a Yaks-style world file's text.
pub fn parse(file: &str, text: &str) -> Result<World, Diagnostics> {
    Err(Diagnostics {
        file: file.into(),
        source: text.into(),
        items: vec![Diagnostic::new(0, 0, "not implemented yet")],
    })
}
