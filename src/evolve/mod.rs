//! Evolution of network controllers (paper §2.2, Algorithm 1): the GA operators, the
//! paper's two fitness functions, evaluation in the simulator or on a robot ([`on_robot`]),
//! the generational loop with its checkpoints, the run configuration, and the run folder
//! that keeps a run's files ([`run_folder`]).
//!
//! [`ga`] holds the pure genetic-algorithm operators over real-valued genomes (a genome is a
//! network's flat weight vector, in the order documented on
//! [`Network`](crate::controller::Network#weight-order)). They take their randomness from one
//! sequential RNG passed in, so a run is a function of its seed whatever the thread count used
//! to evaluate fitness.

pub mod checkpoint;
pub mod config;
pub mod evaluate;
pub mod evolution;
pub mod fitness;
pub mod ga;
pub mod limits;
pub mod on_robot;
pub mod run_folder;

pub use ga::{GaError, GaParams, GaParamsError, Genome, Reproduction, Roulette};
