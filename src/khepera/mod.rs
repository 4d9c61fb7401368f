//! The real Khepera I/II: the serial protocol spoken by its BIOS, the driver that speaks it,
//! and a fake robot that answers it.
//!
//! [`protocol`] is pure (bytes in, typed values out, no I/O) so that the serial driver and
//! the pty-backed fake robot share one definition of the wire format and can both be tested
//! without hardware. [`driver`] is the [`Robot`](crate::robot::Robot) backend over a
//! [`link`] (a serial port or TCP), paced by a [`ticker`]; [`fake`] serves the protocol on a
//! pty, backed by the simulator. The driver, the link and the fake come with the cargo feature
//! `serial` (serialport); the protocol and the ticker are in the core.

#[cfg(feature = "serial")]
pub mod driver;
#[cfg(feature = "serial")]
pub mod fake;
#[cfg(feature = "serial")]
pub mod link;
pub mod protocol;
pub mod ticker;
