//! The evolved controller: a small feed-forward neural network (paper §2.1).
//!
//! Every neuron of a hidden or output layer computes `y = σ(w₀ + Σᵢ wᵢ xᵢ)` (eq. 2.1 with a bias
//! input fixed at 1, so `w₀` is the bias weight) with the logistic sigmoid of steepness `t`,
//! `σ(ξ) = 1 / (1 + e^(−ξt))` (eq. 2.2), on the output layer too. The paper's networks are
//! 8-4-2: the 8 normalised proximity readings in, one hidden layer of 4, and 2 outputs
//! `o ∈ (0, 1)` that drive the wheels as `o − 0.5 ∈ (−0.5, 0.5)` (left, right).
//!
//! The arithmetic is plain `f32` slices: an 8-4-2 net is 46 multiply-adds per step, too small
//! for a matrix library (nalgebra) to pay for its dependency (not benchmarked against it);
//! what matters is not allocating, so the two activation buffers are allocated once (see
//! [`Scratch`] and [`NetController`]).

use super::{Controller, Inputs, Senses};
use crate::robot::{IR_COUNT, Proximity};

/// The paper's layer sizes: 8 sensors, 4 hidden neurons, 2 motors.
pub const DEFAULT_LAYERS: [usize; 3] = [8, 4, 2];

/// The paper's sigmoid steepness `t` (eq. 2.2): the plain logistic function.
pub const DEFAULT_STEEPNESS: f32 = 1.0;

/// Number of motor outputs a robot controller needs (left, right).
pub const MOTOR_COUNT: usize = 2;

/// Why a network cannot be built, or cannot drive a given robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// Fewer than 2 layers: a network needs at least an input and an output layer.
    #[error("a network needs at least 2 layers (inputs and outputs); got {0}")]
    TooFewLayers(usize),
    /// A layer of size 0.
    #[error("layer {index} has no neurons (layers {})", join(layers))]
    EmptyLayer {
        /// Which layer, 0 = inputs.
        index: usize,
        /// All layer sizes, inputs first.
        layers: Vec<usize>,
    },
    /// The weights do not fit the layer sizes.
    #[error("layers {} need {expected} weights; got {got}", join(layers))]
    WeightCount {
        /// The layer sizes, inputs first.
        layers: Vec<usize>,
        /// What [`Network::weight_count`] asks for.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A weight is NaN or infinite.
    #[error("weight {index} is {value}; weights must be finite numbers")]
    NonFiniteWeight {
        /// Its position in the flat weight order.
        index: usize,
        /// The value.
        value: f32,
    },
    /// The steepness is zero, negative, NaN or infinite.
    #[error("the sigmoid steepness must be a finite positive number; got {0}")]
    BadSteepness(f32),
    /// The network's input layer does not match the robot's sensors.
    #[error("network expects {expected} inputs, the robot has {actual} sensors")]
    Inputs {
        /// The network's input layer size.
        expected: usize,
        /// The robot's sensor count.
        actual: usize,
    },
    /// The network's output layer does not match the robot's motors.
    #[error("network has {expected} outputs, the robot has {actual} motors")]
    Outputs {
        /// The network's output layer size.
        expected: usize,
        /// The robot's motor count.
        actual: usize,
    },
}

/// Layer sizes as the `.net` file writes them: `8 4 2`.
pub(crate) fn join(layers: &[usize]) -> String {
    layers.iter().map(usize::to_string).collect::<Vec<_>>().join(" ")
}

/// The logistic sigmoid with steepness `t`: `1 / (1 + e^(−ξt))`, in (0, 1) for finite
/// arguments (it rounds to exactly 0 or 1 in `f32` once `|ξt|` passes about 17 or 104).
#[inline]
pub fn sigmoid(xi: f32, t: f32) -> f32 {
    1.0 / (1.0 + (-xi * t).exp())
}

/// A feed-forward network: layer sizes, sigmoid steepness and one flat weight vector (the
/// genome the genetic algorithm evolves).
///
/// Each neuron after the input layer computes `y = σ(w₀ + Σᵢ wᵢ xᵢ)`: eq. 2.1 of the paper
/// with a bias input fixed at 1 (so `w₀` is the bias weight), and the logistic sigmoid of
/// eq. 2.2, `σ(ξ) = 1 / (1 + e^(−ξt))`, on every layer including the outputs. The input layer
/// passes its values through unchanged.
///
/// # Weight order
///
/// Layer by layer from the inputs; within a layer, neuron by neuron of the *receiving* layer;
/// for each receiving neuron, first its bias weight, then one weight per neuron of the
/// previous layer in order. For 8-4-2:
///
/// ```text
/// [ 0.. 9)  hidden 0: bias, in0 .. in7
/// [ 9..18)  hidden 1: bias, in0 .. in7
/// [18..27)  hidden 2
/// [27..36)  hidden 3
/// [36..41)  output 0 (left wheel):  bias, hidden0 .. hidden3
/// [41..46)  output 1 (right wheel): bias, hidden0 .. hidden3
/// ```
///
/// so weight `i` of neuron `j` in layer `l ≥ 1` is at
/// `Σ_{k<l} (n_{k−1}+1)·n_k  +  j·(n_{l−1}+1)  +  i`, with `i = 0` the bias.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    layers: Vec<usize>,
    steepness: f32,
    weights: Vec<f32>,
    /// The same weights, each layer column by column (see [`columns`]), the order
    /// [`Network::forward`] reads them in.
    columns: Vec<f32>,
}

/// The weights of every layer in the order a forward pass reads them: a layer's `n_out`
/// biases, then for each input `i` in order the `n_out` weights `w_{j,i}` of the receiving
/// neurons `j`. Reading them so, the pass updates all of a layer's sums at once, input after
/// input (independent sums a compiler can put side by side in vector lanes), while each sum
/// still adds its terms in the documented order: the same bits as neuron after neuron.
fn columns(layers: &[usize], weights: &[f32]) -> Vec<f32> {
    let mut columns = Vec::with_capacity(weights.len());
    let mut rest = weights;
    for pair in layers.windows(2) {
        let (n_in, n_out) = (pair[0], pair[1]);
        let (layer, tail) = rest.split_at((n_in + 1) * n_out);
        rest = tail;
        columns.extend((0..=n_in).flat_map(|i| layer.iter().skip(i).step_by(n_in + 1)));
    }
    columns
}

impl Network {
    /// How many weights a network with these layer sizes needs: `Σ (n_{l−1} + 1) · n_l` (one
    /// bias weight per non-input neuron). 46 for 8-4-2. Saturates at `usize::MAX` for absurd
    /// sizes (so a hostile file cannot overflow it); 0 for fewer than 2 layers.
    pub fn weight_count(layers: &[usize]) -> usize {
        layers
            .windows(2)
            .fold(0usize, |sum, pair| sum.saturating_add(pair[0].saturating_add(1).saturating_mul(pair[1])))
    }

    /// A network from its layer sizes (inputs first), sigmoid steepness `t` (eq. 2.2) and
    /// weights in the documented [order](Network#weight-order).
    ///
    /// Checks: at least 2 layers, no empty layer, exactly [`Network::weight_count`] weights,
    /// all finite, steepness finite and positive.
    pub fn new(layers: Vec<usize>, steepness: f32, weights: Vec<f32>) -> Result<Self, NetworkError> {
        if layers.len() < 2 {
            return Err(NetworkError::TooFewLayers(layers.len()));
        }
        if let Some(index) = layers.iter().position(|&n| n == 0) {
            return Err(NetworkError::EmptyLayer { index, layers });
        }
        if !(steepness.is_finite() && steepness > 0.0) {
            return Err(NetworkError::BadSteepness(steepness));
        }
        let expected = Self::weight_count(&layers);
        if weights.len() != expected {
            return Err(NetworkError::WeightCount { layers, expected, got: weights.len() });
        }
        Self::check_weights(&weights)?;
        let columns = columns(&layers, &weights);
        Ok(Self { layers, steepness, weights, columns })
    }

    /// Whether every weight is a finite number: the check of [`Network::new`], also run on
    /// genomes before they are scored (a NaN weight would score as a robot that never moves).
    ///
    /// # Errors
    /// The first weight that is NaN or infinite.
    pub fn check_weights(weights: &[f32]) -> Result<(), NetworkError> {
        match weights.iter().enumerate().find(|(_, w)| !w.is_finite()) {
            Some((index, &value)) => Err(NetworkError::NonFiniteWeight { index, value }),
            None => Ok(()),
        }
    }

    /// Layer sizes, inputs first.
    pub fn layers(&self) -> &[usize] {
        &self.layers
    }

    /// Input layer size.
    pub fn inputs(&self) -> usize {
        self.layers[0]
    }

    /// Output layer size.
    pub fn outputs(&self) -> usize {
        self.layers[self.layers.len() - 1]
    }

    /// Sigmoid steepness `t`.
    pub fn steepness(&self) -> f32 {
        self.steepness
    }

    /// The weights, in the documented [order](Network#weight-order).
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The weights, giving the network up (to reuse the vector as a genome).
    pub fn into_weights(self) -> Vec<f32> {
        self.weights
    }

    /// The widest layer: the size each [`Scratch`] buffer needs.
    pub fn max_width(&self) -> usize {
        self.layers.iter().copied().max().unwrap_or(0)
    }

    /// Check that this network can drive a robot with `inputs` sensors and `outputs` motors.
    pub fn check_io(&self, inputs: usize, outputs: usize) -> Result<(), NetworkError> {
        if self.inputs() != inputs {
            return Err(NetworkError::Inputs { expected: self.inputs(), actual: inputs });
        }
        if self.outputs() != outputs {
            return Err(NetworkError::Outputs { expected: self.outputs(), actual: outputs });
        }
        Ok(())
    }

    /// One forward pass: the output layer's activations, each in [0, 1] (in (0, 1) unless the
    /// sigmoid saturates), borrowed from `scratch`. No allocation once `scratch` is as wide
    /// as [`Network::max_width`] (it grows on first use otherwise). A NaN input gives NaN
    /// outputs.
    ///
    /// # Panics
    ///
    /// If `input.len()` is not [`Network::inputs`] (a programming error: check the sizes once
    /// with [`Network::check_io`]).
    pub fn forward<'s>(&self, input: &[f32], scratch: &'s mut Scratch) -> &'s [f32] {
        assert_eq!(input.len(), self.inputs(), "network input size");
        let width = self.max_width();
        let Scratch { a, b } = scratch;
        if a.len() < width {
            a.resize(width, 0.0);
        }
        if b.len() < width {
            b.resize(width, 0.0);
        }
        if let ([8, 4, 2], Some(input)) = (self.layers.as_slice(), input.first_chunk::<8>()) {
            // The paper's 8-4-2, with sizes the compiler knows: the same sums, unrolled.
            let (hidden, output) = self.columns.split_at(Network::weight_count(&[8, 4]));
            let hidden: [f32; 4] = fixed_layer(hidden, input, self.steepness);
            let output: [f32; 2] = fixed_layer(output, &hidden, self.steepness);
            a[..2].copy_from_slice(&output);
            return &a[..2];
        }
        let (mut current, mut next) = (a, b);
        current[..input.len()].copy_from_slice(input);
        let mut columns = self.columns.as_slice();
        for pair in self.layers.windows(2) {
            let (n_in, n_out) = (pair[0], pair[1]);
            let (layer, rest) = columns.split_at((n_in + 1) * n_out);
            columns = rest;
            let (bias, layer) = layer.split_at(n_out);
            let sums = &mut next[..n_out];
            sums.copy_from_slice(bias);
            add_columns(sums, layer, &current[..n_in]);
            for s in sums {
                *s = sigmoid(*s, self.steepness);
            }
            std::mem::swap(&mut current, &mut next);
        }
        &current[..self.outputs()]
    }
}

/// One layer of `I` inputs and `O` neurons of [`Network::forward`], from its [`columns`]
/// (`(I + 1) · O` of them): the same sums in the same order as the general pass.
#[inline]
fn fixed_layer<const I: usize, const O: usize>(columns: &[f32], x: &[f32; I], steepness: f32) -> [f32; O] {
    let columns = &columns[..(I + 1) * O];
    let mut sums: [f32; O] = std::array::from_fn(|j| columns[j]);
    add_columns(&mut sums, &columns[O..], x);
    sums.map(|s| sigmoid(s, steepness))
}

/// Add to each of `sums` its neuron's `w_{j,i} x_i`, input after input: `columns` holds, for
/// each input `i` in order, the weights of the `sums.len()` neurons (a layer's [`columns`]
/// after the biases).
#[inline(always)]
fn add_columns(sums: &mut [f32], columns: &[f32], x: &[f32]) {
    for (column, &x) in columns.chunks_exact(sums.len()).zip(x) {
        for (s, &w) in sums.iter_mut().zip(column) {
            *s += w * x;
        }
    }
}

/// Two activation buffers for [`Network::forward`], reused between steps so a forward pass
/// allocates nothing. One `Scratch` serves any number of networks (it grows to the widest).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    a: Vec<f32>,
    b: Vec<f32>,
}

impl Scratch {
    /// Buffers already wide enough for `network`.
    pub fn for_network(network: &Network) -> Self {
        let w = network.max_width();
        Self { a: vec![0.0; w], b: vec![0.0; w] }
    }
}

/// A network driving a Khepera: its inputs (the 8 normalised proximity readings, the
/// paper's; or the ambient ones, or both: [`Inputs`]) in, output `o` of the
/// two output neurons to wheel speeds `o − 0.5` (left, right), so an output of 1 is full
/// speed forward and 0.5 stands still. Owns its scratch buffers: no allocation per step.
#[derive(Debug, Clone)]
pub struct NetController {
    network: Network,
    scratch: Scratch,
    inputs: Inputs,
    /// The input vector of a network that does not read the IR readings alone.
    input: [f32; 2 * IR_COUNT],
}

impl NetController {
    /// A controller for `network`, which must have [`IR_COUNT`] inputs and [`MOTOR_COUNT`]
    /// outputs: the proximity readings in.
    pub fn new(network: Network) -> Result<Self, NetworkError> {
        Self::with_inputs(network, Inputs::Ir)
    }

    /// A controller for `network` fed `inputs`: it must have [`Inputs::count`] inputs and
    /// [`MOTOR_COUNT`] outputs.
    pub fn with_inputs(network: Network, inputs: Inputs) -> Result<Self, NetworkError> {
        network.check_io(inputs.count(), MOTOR_COUNT)?;
        let scratch = Scratch::for_network(&network);
        Ok(Self { network, scratch, inputs, input: [0.0; 2 * IR_COUNT] })
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// The network, giving the controller up.
    pub fn into_network(self) -> Network {
        self.network
    }
}

/// A network output in [0, 1] to a wheel speed in [−0.5, 0.5]: `o − 0.5`.
#[inline]
pub fn output_to_speed(o: f32) -> f32 {
    o - 0.5
}

impl Controller for NetController {
    fn speeds(&mut self, proximity: &Proximity) -> (f32, f32) {
        self.sensed_speeds(&Senses { proximity: *proximity, ambient: None })
    }

    fn inputs(&self) -> Inputs {
        self.inputs
    }

    fn sensed_speeds(&mut self, senses: &Senses) -> (f32, f32) {
        let out = if self.inputs == Inputs::Ir {
            self.network.forward(&senses.proximity, &mut self.scratch)
        } else {
            senses.fill(self.inputs, &mut self.input);
            self.network.forward(&self.input[..self.inputs.count()], &mut self.scratch)
        };
        (output_to_speed(out[0]), output_to_speed(out[1]))
    }
}
