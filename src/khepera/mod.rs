//! The real Khepera I/II: the serial protocol spoken by its BIOS.
//!
//! [`protocol`] is pure (bytes in, typed values out, no I/O) so that the serial driver and
//! the pty-backed fake robot share one definition of the wire format and can both be tested
//! without hardware.

pub mod protocol;
