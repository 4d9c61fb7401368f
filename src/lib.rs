//! yaks-rs: a Khepera simulator, evolution of neural controllers, and a serial driver.
//!
//! Pure cores, no I/O but where named: [`world`] (model and files; `world::load` reads),
//! [`robot`] (the interface the simulator and the real robot both implement), [`sim`] (the
//! simulated robot), [`experiment`] (which of the paper's two experiments), [`controller`]
//! (Braitenberg, networks, `.net` files), [`evolve`] (GA,
//! fitness, evaluation, checkpoints), [`khepera`] (the serial protocol codec), [`math`] (sines,
//! exponentials and their kin with the same bits on every CPU), [`render`] (pictures:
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
//!
//! # Example: a world, a robot, a controller
//!
//! Load a shipped world, put a simulated Khepera II at its first start and let the
//! Braitenberg avoider drive it for 200 steps of 100 ms (paths are relative to the
//! repository's root, where `cargo test` runs this):
//!
//! ```
//! use yaks::controller::{Braitenberg, control_step};
//! use yaks::sim::sensor::GeometricIr;
//! use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
//!
//! let (world, _format) = yaks::world::load("worlds/avoid-walls.world".as_ref())?;
//! let ir = GeometricIr::default();
//! // The scene lists, around each place, what a robot there can touch or see.
//! let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
//! let mut robot = SimRobot::new(&world, &scene, &ir, SimConfig::default(), StartChoice::Index(0), 7)?;
//! let mut avoider = Braitenberg::default();
//! for _ in 0..200 {
//!     control_step(&mut robot, &mut avoider)?;
//! }
//! assert_eq!(robot.steps(), 200);
//! println!("{:.0} mm in {} steps, {} contacts", robot.distance_mm(), robot.steps(), robot.hits());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Example: evolve a network
//!
//! The paper's genetic algorithm over 8-4-2 networks, scored by the avoid-walls fitness; a
//! small population for a few generations here (`yaks-rs evolve` runs the paper's 150 × 150,
//! with run folders, checkpoints and resume):
//!
//! ```
//! use yaks::controller::{Inputs, Network};
//! use yaks::evolve::evaluate::{EvalConfig, Evaluator};
//! use yaks::evolve::evolution::{Champions, State};
//! use yaks::evolve::fitness::Normalize;
//! use yaks::evolve::GaParams;
//! use yaks::experiment::Experiment;
//! use yaks::sim::sensor::GeometricIr;
//! use yaks::sim::{Body, Scene, SimConfig};
//!
//! let (world, _) = yaks::world::load("worlds/avoid-walls.world".as_ref())?;
//! let ir = GeometricIr::default();
//! let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
//! let layers = vec![8, 4, 2];
//! let config = EvalConfig {
//!     experiment: Experiment::AvoidWalls,
//!     steps: 100,
//!     trials: 1,
//!     normalize: Normalize::Max,
//!     layers: layers.clone(),
//!     inputs: Inputs::Ir,
//!     steepness: 1.0,
//!     network: Default::default(),
//!     sim: SimConfig::default(),
//!     robots: 1,
//! };
//! let evaluator = Evaluator { world: &world, scene: &scene, ir: &ir, config };
//! let ga = GaParams { population: 20, ..GaParams::default() };
//! let seed = 1;
//! let mut state = State::new(&ga, Network::weight_count(&layers), seed)?;
//! let mut best = Vec::new();
//! for _ in 0..3 {
//!     best.push(state.advance(&evaluator, &ga, Champions::NONE, seed)?.best);
//! }
//! assert!(best.iter().all(|f| (0.0..=1.0).contains(f)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod calibrate;
pub mod controller;
pub mod evolve;
pub mod experiment;
pub mod khepera;
pub mod math;
pub mod render;
pub mod robot;
pub mod seed;
pub mod sim;
#[cfg(feature = "view")]
pub mod view;
pub mod whole;
pub mod world;

/// `import yaks`: the Python bindings, built by maturin (`pip install .`); only with the
/// `python` feature, so the CLI never compiles PyO3.
#[cfg(feature = "python")]
mod python;
