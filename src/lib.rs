//! yaks-rs: a Khepera simulator, evolution of neural controllers, and a serial driver.
//!
//! Layers, from pure to I/O: [`world`] (model and files), [`sim`] (the simulated robot),
//! [`robot`] (the interface both the simulator and the real robot implement).

pub mod controller;
pub mod khepera;
pub mod robot;
pub mod sim;
pub mod world;
