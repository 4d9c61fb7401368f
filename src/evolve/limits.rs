//! The limits of a run's settings and why settings cannot make a run: shared by the run's
//! configuration ([`super::config`]) and the evaluation's ([`super::evaluate`]), so neither
//! needs the other's.

use super::ga::GaParamsError;

/// Most individuals in a generation: far more than evolution needs (the paper's is 150), few
/// enough that a generation fits in memory.
pub const MAX_POPULATION: usize = 100_000;

/// Most neurons in a hidden layer: far more than a Khepera's 8 sensors and 2 motors use.
pub const MAX_HIDDEN: usize = 100_000;

/// Most weights in a generation (population × weights per network): 200 MB of `f32`, which
/// a generation and its offspring fit in.
pub const MAX_GENERATION_WEIGHTS: u64 = 50_000_000;

pub use crate::world::limits::MAX_TRIALS;

/// Why a run's settings cannot make a run; the flags are named as `yaks-rs evolve` takes
/// them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InvalidRun {
    /// The genetic algorithm's parameters.
    #[error(transparent)]
    Ga(#[from] GaParamsError),
    /// A team size out of range.
    #[error("--robots: {0}")]
    Robots(#[from] crate::sim::team::RobotsError),
    /// A step or trial count of 0.
    #[error("--steps, --trials and --champion-trials must be at least 1")]
    Zero,
    /// A steepness that is not a positive number.
    #[error("--steepness must be positive, not {0}")]
    Steepness(f32),
    /// A size above its limit.
    #[error("--{flag} {value} is more than the limit of {limit}")]
    TooLarge {
        /// The flag, e.g. `population`.
        flag: &'static str,
        /// Its value.
        value: u64,
        /// The most it may be.
        limit: u64,
    },
    /// A generation of more weights than [`MAX_GENERATION_WEIGHTS`].
    #[error(
        "a population of {population} networks of {weights} weights is {} weights, more than the limit of \
         {MAX_GENERATION_WEIGHTS}: choose a smaller --population or --hidden",
        *population as u128 * *weights as u128
    )]
    TooManyWeights {
        /// Individuals per generation.
        population: usize,
        /// Weights per network.
        weights: u64,
    },
}

impl InvalidRun {
    /// `value` of the flag `flag` if it is at most `limit`.
    pub(crate) fn check_size(flag: &'static str, value: u64, limit: u64) -> Result<(), Self> {
        if value > limit { Err(Self::TooLarge { flag, value, limit }) } else { Ok(()) }
    }
}
