//! yaks-rs: a Khepera simulator, evolution of neural controllers, and a serial driver.
//!
//! Layers, from pure to I/O: [`world`] (model and files).

pub mod world;
