//! yaks-rs: a Khepera simulator, evolution of neural controllers, and a serial driver.
//!
//! Pure cores, no I/O but where named: [`world`] (model and files; `world::load` reads),
//! [`robot`] (the interface the simulator and the real robot both implement), [`sim`] (the
//! simulated robot), [`experiment`] (which of the paper's two experiments), [`controller`]
//! (Braitenberg, networks, `.net` files), [`evolve`] (GA,
//! fitness, evaluation, checkpoints), [`khepera`] (the serial protocol codec), [`render`] (pictures:
//! world and paths, fitness curves, replay page), [`analysis`] (behaviour measures of a
//! network: survival, speed, wall side, coverage), [`calibrate`] (the procedure that measures a
//! real robot's sensor units and motors, and its fit), [`view`] (the live web view: its server
//! is I/O, its frames and page are pure).
//!
//! Cargo features: `serial` adds [`khepera`]'s driver, link and fake robot (serialport);
//! `png` adds `render::png` (resvg); `view` adds [`view`] (tokio, axum); `cli` is the
//! `yaks-rs` binary (clap, indicatif, and the three others); `python` the bindings (PyO3,
//! numpy, and `serial`). All but `python` are on by default; without them
//! (`--no-default-features`) the rest is the core, which the Python wheel builds with
//! `python` alone. `ARCHITECTURE.md` says what each costs and why.

#![warn(missing_docs)]

pub mod analysis;
pub mod calibrate;
pub mod controller;
pub mod evolve;
pub mod experiment;
pub mod khepera;
pub mod render;
pub mod robot;
pub mod seed;
pub mod sim;
#[cfg(feature = "view")]
pub mod view;
pub mod world;

/// `import yaks`: the Python bindings, built by maturin (`pip install .`); only with the
/// `python` feature, so the CLI never compiles PyO3.
#[cfg(feature = "python")]
mod python;
