//! Khepera Simulator 2.0 `.world` import.

use super::{Diagnostic, Diagnostics, World};

/// Parse a KSim 2.0 world file's text.
pub fn parse(file: &str, text: &str) -> Result<World, Diagnostics> {
    Err(Diagnostics {
        file: file.into(),
        source: text.into(),
        items: vec![Diagnostic::new(0, 0, "KSim import is not implemented yet")],
    })
}
