//! The evolved controller: a small neural network, feed-forward as in the paper (§2.1), or
//! with a memory (Elman context units, or a continuous-time recurrent network); see
//! [`NetworkKind`].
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
use crate::math;
use crate::robot::{IR_COUNT, Proximity, STEP_S};

/// The paper's layer sizes: 8 sensors, 4 hidden neurons, 2 motors.
pub const DEFAULT_LAYERS: [usize; 3] = [8, 4, 2];

/// The paper's sigmoid steepness `t` (eq. 2.2): the plain logistic function.
pub const DEFAULT_STEEPNESS: f32 = 1.0;

/// Number of motor outputs a robot controller needs (left, right).
pub const MOTOR_COUNT: usize = 2;

/// The shortest time constant of a CTRNN neuron, seconds: one control step, so that an Euler
/// step never overshoots (`Δt/τ ≤ 1`); at `τ = Δt` the neuron has no memory of its own state.
pub const TAU_MIN_S: f32 = 0.1;

/// The longest time constant of a CTRNN neuron, seconds: 100 control steps.
pub const TAU_MAX_S: f32 = 10.0;

/// The time constant of a CTRNN neuron, seconds, from its gene `g` (any real number):
/// `τ = TAU_MIN_S · (TAU_MAX_S / TAU_MIN_S)^σ(g)`, log-uniform over [0.1 s, 10 s] as the
/// logistic `σ(g)` sweeps (0, 1); `g = 0` gives 1 s. Beer (1995) and most evolutionary
/// robotics work since evolve τ on such an exponential scale (Beer, "On the dynamics of small
/// continuous-time recurrent neural networks", Adaptive Behavior 3(4), 469–509).
pub fn tau_s(gene: f32) -> f32 {
    TAU_MIN_S * math::powf_f32(TAU_MAX_S / TAU_MIN_S, sigmoid(gene, 1.0))
}

/// What kind of network: how its hidden neurons remember (or not) the steps before.
///
/// - `Feedforward`, the paper's: every step is computed from the readings alone.
/// - `Elman` (Elman, "Finding structure in time", Cognitive Science 14, 1990): each hidden
///   neuron also gets its layer's activations of the previous step as inputs (context units,
///   with evolved weights); the context is 0 at the start of an episode.
/// - `Ctrnn`, a continuous-time recurrent network (Beer 1995, see [`tau_s`]): each hidden
///   neuron `j` has a state `s_j`, 0 at the start of an episode, with
///   `τ_j ds_j/dt = −s_j + b_j + Σ_i w_ji x_i + Σ_k r_jk σ(s_k)`, integrated by one Euler
///   step of the 100 ms control step per step: `s_j ← s_j + (Δt/τ_j)(−s_j + I_j)`, the
///   recurrent inputs `σ(s_k)` taken from the states before the step. Its activation, what
///   the next layer reads, is `σ(s_j)`.
///
/// Output neurons are the paper's in every kind (sigmoid, wheel speed `o − 0.5`). With more
/// than one hidden layer, each hidden layer is recurrent onto itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NetworkKind {
    /// The paper's reactive network.
    #[default]
    Feedforward,
    /// Hidden layers with context units.
    Elman,
    /// Hidden layers of leaky integrators with evolved time constants.
    Ctrnn,
}

impl NetworkKind {
    /// Every kind, in the order of [`NetworkKind::NAMES`].
    pub const ALL: [NetworkKind; 3] = [NetworkKind::Feedforward, NetworkKind::Elman, NetworkKind::Ctrnn];

    /// The names flags and files use, in the order of [`NetworkKind::ALL`].
    pub const NAMES: [&'static str; 3] = ["feedforward", "elman", "ctrnn"];

    /// The name flags and files use: `feedforward`, `elman` or `ctrnn`.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The kind of a name, `None` for an unknown one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::NAMES.iter().position(|&n| n == name).map(|i| Self::ALL[i])
    }

    /// Whether hidden neurons keep a state from step to step.
    pub fn is_recurrent(self) -> bool {
        self != NetworkKind::Feedforward
    }

    /// How many weights (genes) a network of this kind with these layer sizes needs: a hidden
    /// neuron of layer `l` has, beyond the feed-forward `n_{l−1} + 1`, `n_l` context weights,
    /// and a CTRNN neuron one time-constant gene more. 46 for a feed-forward 8-4-2, 62 for an
    /// Elman one, 66 for a CTRNN. Saturates like [`Network::weight_count`].
    pub fn weight_count(self, layers: &[usize]) -> usize {
        let last = layers.len().saturating_sub(1);
        (1..layers.len()).fold(0usize, |sum, l| {
            sum.saturating_add(self.row_len(layers[l - 1], layers[l], l < last).saturating_mul(layers[l]))
        })
    }

    /// The weights of one neuron receiving `n_in` inputs in a layer of `n_out` (hidden or not).
    fn row_len(self, n_in: usize, n_out: usize, hidden: bool) -> usize {
        let own = match (hidden, self) {
            (false, _) | (_, NetworkKind::Feedforward) => 0,
            (true, NetworkKind::Elman) => n_out,
            (true, NetworkKind::Ctrnn) => n_out.saturating_add(1),
        };
        n_in.saturating_add(1).saturating_add(own)
    }
}

impl std::fmt::Display for NetworkKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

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
    #[error("{}layers {} need {expected} weights; got {got}", kind_prefix(*kind), join(layers))]
    WeightCount {
        /// The kind of network.
        kind: NetworkKind,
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

/// How an error names the network a weight count is for: nothing for the paper's
/// (feed-forward), else its kind (`elman layers 8 4 2 need 62 weights`).
pub(crate) fn kind_prefix(kind: NetworkKind) -> &'static str {
    match kind {
        NetworkKind::Feedforward => "",
        NetworkKind::Elman => "elman ",
        NetworkKind::Ctrnn => "ctrnn ",
    }
}

/// The logistic sigmoid with steepness `t`: `1 / (1 + e^(−ξt))`, in (0, 1) for finite
/// arguments (it rounds to exactly 0 or 1 in `f32` once `|ξt|` passes about 17 or 104).
#[inline]
pub fn sigmoid(xi: f32, t: f32) -> f32 {
    1.0 / (1.0 + math::exp_f32(-xi * t))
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
///
/// A recurrent network ([`NetworkKind`]) keeps this order and makes the rows of its hidden
/// neurons longer: after the weights from the layer below come `n_l` context weights, one per
/// neuron of the neuron's own layer in order (`r_jk`, from neuron `k`'s previous activation),
/// and for a CTRNN then the time-constant gene of [`tau_s`]. An Elman 8-4-2 has hidden rows
/// of 13 (bias, in0 .. in7, ctx0 .. ctx3), a CTRNN rows of 14 (the same and the τ gene); the
/// output rows are as above. The state a recurrent network carries from step to step is in a
/// [`NetState`], outside the network, so one network can drive many robots.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    kind: NetworkKind,
    layers: Vec<usize>,
    steepness: f32,
    weights: Vec<f32>,
    /// A CTRNN's `Δt/τ_j` of each hidden neuron, layers in order (empty for other kinds).
    rates: Vec<f32>,
    /// The same weights, each layer column by column (see [`columns`]), the order
    /// [`Network::forward`] reads them in.
    columns: Vec<f32>,
    /// [`Network::max_width`], computed once: a forward pass asks for it every step.
    width: usize,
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
        // Indexed, not an iterator of strides: a network is built for every episode.
        for i in 0..=n_in {
            for j in 0..n_out {
                columns.push(layer[j * (n_in + 1) + i]);
            }
        }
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

    /// A feed-forward network (the paper's) from its layer sizes (inputs first), sigmoid
    /// steepness `t` (eq. 2.2) and weights in the documented [order](Network#weight-order).
    ///
    /// Checks: at least 2 layers, no empty layer, exactly [`Network::weight_count`] weights,
    /// all finite, steepness finite and positive.
    pub fn new(layers: Vec<usize>, steepness: f32, weights: Vec<f32>) -> Result<Self, NetworkError> {
        Self::with_kind(NetworkKind::Feedforward, layers, steepness, weights)
    }

    /// A network of any [`NetworkKind`], with [`NetworkKind::weight_count`] weights in the
    /// documented [order](Network#weight-order); the checks of [`Network::new`].
    pub fn with_kind(
        kind: NetworkKind,
        layers: Vec<usize>,
        steepness: f32,
        weights: Vec<f32>,
    ) -> Result<Self, NetworkError> {
        if layers.len() < 2 {
            return Err(NetworkError::TooFewLayers(layers.len()));
        }
        if let Some(index) = layers.iter().position(|&n| n == 0) {
            return Err(NetworkError::EmptyLayer { index, layers });
        }
        if !(steepness.is_finite() && steepness > 0.0) {
            return Err(NetworkError::BadSteepness(steepness));
        }
        let expected = kind.weight_count(&layers);
        if weights.len() != expected {
            return Err(NetworkError::WeightCount { kind, layers, expected, got: weights.len() });
        }
        Self::check_weights(&weights)?;
        let columns = if kind.is_recurrent() { Vec::new() } else { columns(&layers, &weights) };
        let mut rates = Vec::new();
        if kind == NetworkKind::Ctrnn {
            let mut rows = weights.as_slice();
            for l in 1..layers.len() - 1 {
                let row = kind.row_len(layers[l - 1], layers[l], true);
                let (layer, rest) = rows.split_at(row * layers[l]);
                rows = rest;
                rates.extend(layer.chunks_exact(row).map(|r| STEP_S as f32 / tau_s(r[row - 1])));
            }
        }
        let width = max_width(kind, &layers);
        Ok(Self { kind, layers, steepness, weights, rates, columns, width })
    }

    /// The kind of network.
    pub fn kind(&self) -> NetworkKind {
        self.kind
    }

    /// How many values a [`NetState`] of this network holds: one per hidden neuron for a
    /// recurrent network, none for a feed-forward one.
    pub fn state_len(&self) -> usize {
        if self.kind.is_recurrent() { self.layers[1..self.layers.len() - 1].iter().sum() } else { 0 }
    }

    /// One control step: [`Network::forward`] for a feed-forward network; for a recurrent one
    /// the same from the readings and `state` (the hidden layers' previous activations for an
    /// Elman network, the neurons' states for a CTRNN), which it updates. Outputs borrowed
    /// from `scratch`; no allocation once `scratch` and `state` fit the network.
    ///
    /// # Panics
    ///
    /// If `input.len()` is not [`Network::inputs`] or `state` is not
    /// [`NetState::for_network`] of a network of these sizes and kind.
    pub fn step<'s>(&self, input: &[f32], state: &mut NetState, scratch: &'s mut Scratch) -> &'s [f32] {
        if !self.kind.is_recurrent() {
            return self.forward(input, scratch);
        }
        assert_eq!(input.len(), self.inputs(), "network input size");
        assert_eq!(state.values.len(), self.state_len(), "network state size");
        let (mut current, mut next) = scratch.buffers(self.max_width());
        current[..input.len()].copy_from_slice(input);
        let t = self.steepness;
        let last = self.layers.len() - 1;
        let (mut rows, mut values, mut rates) =
            (self.weights.as_slice(), state.values.as_mut_slice(), self.rates.as_slice());
        for l in 1..=last {
            let (n_in, n_out) = (self.layers[l - 1], self.layers[l]);
            let row_len = self.kind.row_len(n_in, n_out, l < last);
            let (layer, rest) = rows.split_at(row_len * n_out);
            rows = rest;
            let x = &current[..n_in];
            if l == last {
                for (y, row) in next[..n_out].iter_mut().zip(layer.chunks_exact(row_len)) {
                    *y = sigmoid(row[0] + dot(&row[1..], x), t);
                }
            } else {
                let (own, rest) = std::mem::take(&mut values).split_at_mut(n_out);
                values = rest;
                // The context each neuron reads: the previous activations, from before the step.
                let context = &mut next[n_out..2 * n_out];
                for (c, &v) in context.iter_mut().zip(own.iter()) {
                    *c = if self.kind == NetworkKind::Ctrnn { sigmoid(v, t) } else { v };
                }
                let (y, context) = next.split_at_mut(n_out);
                let context = &context[..n_out];
                for (j, row) in layer.chunks_exact(row_len).enumerate() {
                    let sum = row[0] + dot(&row[1..=n_in], x) + dot(&row[1 + n_in..1 + n_in + n_out], context);
                    y[j] = match self.kind {
                        NetworkKind::Ctrnn => own[j] + rates[j] * (sum - own[j]),
                        _ => sigmoid(sum, t),
                    };
                }
                if self.kind == NetworkKind::Ctrnn {
                    rates = &rates[n_out..];
                    own.copy_from_slice(y);
                    for y in y.iter_mut() {
                        *y = sigmoid(*y, t);
                    }
                } else {
                    own.copy_from_slice(y);
                }
            }
            std::mem::swap(&mut current, &mut next);
        }
        &current[..self.outputs()]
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

    /// The size each [`Scratch`] buffer needs: the widest layer, or for a recurrent network
    /// twice its widest hidden layer if that is more (activations and context side by side).
    pub fn max_width(&self) -> usize {
        self.width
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

    /// Whether this is the paper's network: feed-forward, 8-4-2.
    #[inline]
    pub fn is_paper_feedforward(&self) -> bool {
        !self.kind.is_recurrent() && self.layers == [8, 4, 2]
    }

    /// The forward passes of four of the paper's networks ([`Network::is_paper_feedforward`]),
    /// each on its own input: each one's [`Network::forward`], bit for bit, done stage by
    /// stage (the four hidden layers' sums, their sigmoids, the output sums, their
    /// sigmoids two networks to a vector), so that the four chains of dependent operations
    /// go side by side.
    ///
    /// # Panics
    ///
    /// If one is not the paper's network (a programming error).
    pub fn forward_x4(nets: [&Network; 4], inputs: &[Proximity; 4]) -> [[f32; 2]; 4] {
        assert!(nets.iter().all(|n| n.is_paper_feedforward()), "forward_x4 takes 8-4-2 feed-forward networks");
        let split = Network::weight_count(&[8, 4]);
        let sums: [[f32; 4]; 4] = std::array::from_fn(|j| layer_sums::<8, 4>(&nets[j].columns[..split], &inputs[j]));
        let hidden: [[f32; 4]; 4] = std::array::from_fn(|j| sigmoid_lanes(sums[j], nets[j].steepness));
        let out: [[f32; 2]; 4] = std::array::from_fn(|j| layer_sums::<4, 2>(&nets[j].columns[split..], &hidden[j]));
        let pair = |a: usize, b: usize| {
            let (ta, tb) = (nets[a].steepness, nets[b].steepness);
            math::recip_one_plus_exp_f32_x4([-out[a][0] * ta, -out[a][1] * ta, -out[b][0] * tb, -out[b][1] * tb])
        };
        let (ab, cd) = (pair(0, 1), pair(2, 3));
        [[ab[0], ab[1]], [ab[2], ab[3]], [cd[0], cd[1]], [cd[2], cd[3]]]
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
        assert!(!self.kind.is_recurrent(), "a recurrent network runs with a state: Network::step");
        let (a, b) = scratch.buffers(self.max_width());
        if let ([8, 4, 2], Some(input)) = (self.layers.as_slice(), input.first_chunk::<8>()) {
            // The paper's 8-4-2, with sizes the compiler knows: the same sums, unrolled.
            let (hidden, output) = self.columns.split_at(Network::weight_count(&[8, 4]));
            let hidden: [f32; 4] = fixed_layer(hidden, input, self.steepness, b);
            let output: [f32; 2] = fixed_layer(output, &hidden, self.steepness, b);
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
            sigmoid_in_place(sums, self.steepness);
            std::mem::swap(&mut current, &mut next);
        }
        &current[..self.outputs()]
    }
}

/// One layer of `I` inputs and `O` neurons of [`Network::forward`], from its [`columns`]
/// (`(I + 1) · O` of them): the same sums in the same order as the general pass.
///
/// The sums are also stored to `sums` (at least `O` long): from such stores the compiler
/// adds each input's terms to all `O` sums at once in one vector (the same operations, lane
/// by lane), where otherwise it sinks each neuron's sum down to its sigmoid's `expf` call
/// and adds the terms one at a time.
#[inline]
fn fixed_layer<const I: usize, const O: usize>(
    columns: &[f32],
    x: &[f32; I],
    steepness: f32,
    sums: &mut [f32],
) -> [f32; O] {
    let s = layer_sums::<I, O>(columns, x);
    sums[..O].copy_from_slice(&s);
    sigmoid_lanes(s, steepness)
}

/// The sums of one layer of `I` inputs and `O` neurons from its [`columns`]: each neuron's
/// bias, then its `w_{j,i} x_i` added input after input.
#[inline(always)]
fn layer_sums<const I: usize, const O: usize>(columns: &[f32], x: &[f32; I]) -> [f32; O] {
    let columns = &columns[..(I + 1) * O];
    let mut s: [f32; O] = std::array::from_fn(|j| columns[j]);
    add_columns(&mut s, &columns[O..], x);
    s
}

/// [`sigmoid`] of each of `xi`, bit for bit ([`sigmoid_in_place`]).
#[inline(always)]
fn sigmoid_lanes<const N: usize>(mut xi: [f32; N], t: f32) -> [f32; N] {
    sigmoid_in_place(&mut xi, t);
    xi
}

/// Each of `values` replaced by its [`sigmoid`], bit for bit: the same operations, four
/// lanes at a time ([`math::recip_one_plus_exp_f32_x4`]; a last group of fewer computes
/// lanes it does not need).
#[inline(always)]
fn sigmoid_in_place(values: &mut [f32], t: f32) {
    for four in values.chunks_mut(4) {
        let mut x = [0.0; 4];
        for (x, v) in x.iter_mut().zip(four.iter()) {
            *x = -v * t;
        }
        four.copy_from_slice(&math::recip_one_plus_exp_f32_x4(x)[..four.len()]);
    }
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

/// [`Network::max_width`] of a network of `kind` with these layers (at least 2).
fn max_width(kind: NetworkKind, layers: &[usize]) -> usize {
    let widest = layers.iter().copied().max().unwrap_or(0);
    let hidden = layers[1..layers.len() - 1].iter().copied().max().unwrap_or(0);
    if kind.is_recurrent() { widest.max(2 * hidden) } else { widest }
}

/// `Σ w_i x_i`, adding the terms in order.
#[inline]
fn dot(w: &[f32], x: &[f32]) -> f32 {
    w.iter().zip(x).fold(0.0, |sum, (w, x)| sum + w * x)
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

    /// Both buffers, grown to at least `width`.
    fn buffers(&mut self, width: usize) -> (&mut [f32], &mut [f32]) {
        for buffer in [&mut self.a, &mut self.b] {
            if buffer.len() < width {
                buffer.resize(width, 0.0);
            }
        }
        (&mut self.a, &mut self.b)
    }
}

/// What a recurrent network remembers between steps ([`Network::step`]): for each hidden
/// neuron, layers in order, its previous activation (Elman) or its state `s` (CTRNN). All 0
/// at the start of an episode; empty for a feed-forward network.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NetState {
    values: Vec<f32>,
}

impl NetState {
    /// The zero state of `network`.
    pub fn for_network(network: &Network) -> Self {
        Self { values: vec![0.0; network.state_len()] }
    }

    /// Back to the zero state, as at the start of an episode.
    pub fn reset(&mut self) {
        self.values.fill(0.0);
    }

    /// The values, hidden neurons in order.
    pub fn values(&self) -> &[f32] {
        &self.values
    }
}

/// A network driving a Khepera: its inputs (the 8 normalised proximity readings, the
/// paper's; or the ambient ones, or both: [`Inputs`]) in, output `o` of the
/// two output neurons to wheel speeds `o − 0.5` (left, right), so an output of 1 is full
/// speed forward and 0.5 stands still. Owns its scratch buffers: no allocation per step.
/// A recurrent network's [`NetState`] lives here too: it starts at zero, goes on from step
/// to step, and [`Controller::reset`] (or a fresh controller) zeroes it for a new episode.
#[derive(Debug, Clone)]
pub struct NetController {
    network: Network,
    state: NetState,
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
        let state = NetState::for_network(&network);
        Ok(Self { network, state, scratch, inputs, input: [0.0; 2 * IR_COUNT] })
    }

    /// The network's state (empty for a feed-forward network).
    pub fn state(&self) -> &NetState {
        &self.state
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
        if self.inputs == Inputs::Ir {
            let out = self.network.step(proximity, &mut self.state, &mut self.scratch);
            return (output_to_speed(out[0]), output_to_speed(out[1]));
        }
        self.sensed_speeds(&Senses { proximity: *proximity, ambient: None })
    }

    /// Four at a time where four in a row are the paper's 8-4-2 feed-forward networks on the
    /// proximity readings ([`Network::forward_x4`]: their chains of dependent sums and
    /// sigmoids side by side), else one at a time; the same speeds either way.
    fn speeds_of_each(controllers: &mut [Self], proximity: &[Proximity], speeds: &mut [(f32, f32)]) {
        let mut k = 0;
        while k < controllers.len() {
            if let (Some(four), Some(inputs)) = (controllers[k..].first_chunk::<4>(), proximity[k..].first_chunk::<4>())
                && four.iter().all(|c| c.inputs == Inputs::Ir && c.network.is_paper_feedforward())
            {
                let out = Network::forward_x4(std::array::from_fn(|j| &four[j].network), inputs);
                for (s, o) in speeds[k..k + 4].iter_mut().zip(out) {
                    *s = (output_to_speed(o[0]), output_to_speed(o[1]));
                }
                k += 4;
            } else {
                speeds[k] = controllers[k].speeds(&proximity[k]);
                k += 1;
            }
        }
    }

    fn inputs(&self) -> Inputs {
        self.inputs
    }

    fn sensed_speeds(&mut self, senses: &Senses) -> (f32, f32) {
        let out = if self.inputs == Inputs::Ir {
            self.network.step(&senses.proximity, &mut self.state, &mut self.scratch)
        } else {
            senses.fill(self.inputs, &mut self.input);
            self.network.step(&self.input[..self.inputs.count()], &mut self.state, &mut self.scratch)
        };
        (output_to_speed(out[0]), output_to_speed(out[1]))
    }

    fn reset(&mut self) {
        self.state.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `network`'s outputs for `input` over `steps` steps from the zero state.
    fn outputs(network: &Network, input: &[f32], steps: usize) -> Vec<f32> {
        let (mut state, mut scratch) = (NetState::for_network(network), Scratch::default());
        (0..steps).map(|_| network.step(input, &mut state, &mut scratch)[0]).collect()
    }

    fn close(got: &[f32], want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            assert!((f64::from(*g) - w).abs() < 1e-6, "{got:?} against {want:?}");
        }
    }

    /// The columns hold a layer's biases, then for each input the weights of every neuron;
    /// a 2-3-1 net by hand (weights numbered in their documented order).
    #[test]
    fn columns_are_the_weights_input_by_input() {
        let weights: Vec<f32> = (0..13).map(|w| w as f32).collect();
        // Hidden rows: [0 1 2] [3 4 5] [6 7 8]; output row [9 10 11 12].
        assert_eq!(columns(&[2, 3, 1], &weights), [0., 3., 6., 1., 4., 7., 2., 5., 8., 9., 10., 11., 12.]);
        let net = Network::new(vec![2, 3, 1], 1.0, weights).expect("net");
        assert_eq!(net.max_width(), 3);
        let elman = Network::with_kind(NetworkKind::Elman, vec![8, 4, 2], 1.0, vec![0.0; 62]).expect("net");
        assert_eq!(elman.max_width(), 8);
        let wide = Network::with_kind(NetworkKind::Elman, vec![2, 5, 1], 1.0, vec![0.0; 46]).expect("net");
        assert_eq!(wide.max_width(), 10);
    }

    /// The forward pass, the paper's 8-4-2 and other shapes (layers of 4 and of other
    /// widths), is neuron by neuron `σ(w₀ + w₁x₁ + … + wₙxₙ)` summed in that order, bit for
    /// bit: weights wide enough to saturate the sigmoid, inputs 0 to 1 and a few past them.
    #[test]
    fn the_forward_pass_is_the_neuron_by_neuron_one_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        for layers in [vec![8, 4, 2], vec![5, 7, 3], vec![3, 9, 6, 1], vec![8, 2]] {
            for _ in 0..300 {
                let weights: Vec<f32> =
                    (0..Network::weight_count(&layers)).map(|_| rng.random_range(-40.0..40.0)).collect();
                let t = [1.0, 0.3, 2.5][rng.random_range(0..3)];
                let net = Network::new(layers.clone(), t, weights.clone()).expect("net");
                let input: Vec<f32> = (0..layers[0]).map(|_| rng.random_range(-0.5..1.5)).collect();
                let (mut x, mut rows) = (input.clone(), weights.as_slice());
                for pair in layers.windows(2) {
                    let (layer, rest) = rows.split_at((pair[0] + 1) * pair[1]);
                    rows = rest;
                    x = layer
                        .chunks_exact(pair[0] + 1)
                        .map(|row| sigmoid(row[1..].iter().zip(&x).fold(row[0], |s, (w, x)| s + w * x), t))
                        .collect();
                }
                let got = net.forward(&input, &mut Scratch::default()).to_vec();
                let bits = |v: &[f32]| v.iter().map(|y| y.to_bits()).collect::<Vec<u32>>();
                assert_eq!(bits(&got), bits(&x), "layers {layers:?}, input {input:?}");
            }
        }
    }

    /// Four of the paper's networks at once give each one's forward pass, bit for bit (each
    /// with its own weights, steepness and input), and controllers side by side give each
    /// one's speeds, four at a time or one at a time (other shapes, kinds and inputs among
    /// them).
    #[test]
    fn four_networks_at_once_are_each_one_alone_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(12);
        let mut random_net = |layers: &[usize], kind: NetworkKind| {
            let weights = (0..kind.weight_count(layers)).map(|_| rng.random_range(-30.0..30.0)).collect();
            let t = [1.0, 0.5, 3.0][rng.random_range(0..3)];
            Network::with_kind(kind, layers.to_vec(), t, weights).expect("net")
        };
        let bits = |v: &[f32]| v.iter().map(|y| y.to_bits()).collect::<Vec<u32>>();
        let mut inputs_rng = rand_pcg::Pcg64Mcg::seed_from_u64(13);
        let mut input = || -> Proximity { std::array::from_fn(|_| inputs_rng.random_range(-0.2..1.2)) };
        for _ in 0..200 {
            let nets: [Network; 4] = std::array::from_fn(|_| random_net(&[8, 4, 2], NetworkKind::Feedforward));
            let inputs: [Proximity; 4] = std::array::from_fn(|_| input());
            let together = Network::forward_x4(std::array::from_fn(|j| &nets[j]), &inputs);
            for j in 0..4 {
                let alone = nets[j].forward(&inputs[j], &mut Scratch::default()).to_vec();
                assert_eq!(bits(&together[j]), bits(&alone), "network {j}");
            }
        }
        // Eleven controllers: runs of the paper's networks, broken by others.
        let shapes: [(&[usize], NetworkKind, Inputs); 11] = [
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Elman, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[8, 6, 2], NetworkKind::Feedforward, Inputs::Ir),
            (&[16, 4, 2], NetworkKind::Feedforward, Inputs::Both),
            (&[8, 4, 2], NetworkKind::Feedforward, Inputs::Ir),
        ];
        for _ in 0..20 {
            let mut controllers: Vec<NetController> = shapes
                .iter()
                .map(|&(layers, kind, inputs)| {
                    NetController::with_inputs(random_net(layers, kind), inputs).expect("controller")
                })
                .collect();
            let mut alone = controllers.clone();
            let proximity: Vec<Proximity> = (0..shapes.len()).map(|_| input()).collect();
            for _ in 0..3 {
                let mut speeds = vec![(0.0, 0.0); shapes.len()];
                NetController::speeds_of_each(&mut controllers, &proximity, &mut speeds);
                for (k, (c, p)) in alone.iter_mut().zip(&proximity).enumerate() {
                    let (l, r) = c.speeds(p);
                    assert_eq!(
                        (speeds[k].0.to_bits(), speeds[k].1.to_bits()),
                        (l.to_bits(), r.to_bits()),
                        "controller {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn genome_lengths_follow_the_kind() {
        assert_eq!(NetworkKind::Feedforward.weight_count(&[8, 4, 2]), Network::weight_count(&[8, 4, 2]));
        assert_eq!(NetworkKind::Elman.weight_count(&[8, 4, 2]), 46 + 16);
        assert_eq!(NetworkKind::Ctrnn.weight_count(&[8, 4, 2]), 46 + 16 + 4);
        // No hidden layer: nothing to remember, the feed-forward count.
        assert_eq!(NetworkKind::Ctrnn.weight_count(&[8, 2]), 18);
        // Two hidden layers, each recurrent onto itself.
        assert_eq!(NetworkKind::Elman.weight_count(&[8, 6, 4, 2]), 9 * 6 + 7 * 4 + 5 * 2 + 36 + 16);
        let e = Network::with_kind(NetworkKind::Elman, vec![8, 4, 2], 1.0, vec![0.0; 46]).expect_err("short");
        assert_eq!(e.to_string(), "elman layers 8 4 2 need 62 weights; got 46");
        for kind in NetworkKind::ALL {
            assert_eq!(NetworkKind::from_name(kind.name()), Some(kind));
        }
    }

    /// 1-1-1 Elman: hidden `σ(x + 2·c)`, `c` its previous activation (0 at first), output
    /// `σ(h)`; by hand, h₁ = σ(1) = 0.7310586, h₂ = σ(1 + 2·0.7310586) = 0.9214431.
    #[test]
    fn elman_feeds_the_previous_hidden_activation_back() {
        let net =
            Network::with_kind(NetworkKind::Elman, vec![1, 1, 1], 1.0, vec![0.0, 1.0, 2.0, 0.0, 1.0]).expect("net");
        close(&outputs(&net, &[1.0], 2), &[0.6750375273768237, 0.7153360461576794]);
        let mut state = NetState::for_network(&net);
        net.step(&[1.0], &mut state, &mut Scratch::default());
        close(state.values(), &[0.7310585786300049]);
        state.reset();
        assert_eq!(state.values(), [0.0]);
    }

    /// 1-1-1 CTRNN, τ gene 0 (τ = 1 s, Δt/τ = 0.1), recurrent weight 2: from s = 0,
    /// s₁ = 0.1·(1 + 2·σ(0)) = 0.2, s₂ = 0.2 + 0.1·(1 + 2·σ(0.2) − 0.2) = 0.3899668; the
    /// output is σ(σ(s)).
    #[test]
    fn ctrnn_takes_one_euler_step_of_its_time_constant() {
        let net = Network::with_kind(NetworkKind::Ctrnn, vec![1, 1, 1], 1.0, vec![0.0, 1.0, 2.0, 0.0, 0.0, 1.0])
            .expect("net");
        close(&outputs(&net, &[1.0], 2), &[0.6340970762609854, 0.6448035561508931]);
        let mut controller_state = NetState::for_network(&net);
        let mut scratch = Scratch::default();
        net.step(&[1.0], &mut controller_state, &mut scratch);
        net.step(&[1.0], &mut controller_state, &mut scratch);
        close(controller_state.values(), &[0.38996679946249563]);
        // The shortest τ is one step: the state is the input sum, no memory of its own.
        let fast = Network::with_kind(NetworkKind::Ctrnn, vec![1, 1, 1], 1.0, vec![0.0, 1.0, 0.0, -1e9, 0.0, 1.0])
            .expect("net");
        let s = 1.0f64 / (1.0 + math::exp(-1.0f64));
        close(&outputs(&fast, &[1.0], 2), &[1.0 / (1.0 + math::exp(-s)); 2]);
    }

    #[test]
    fn time_constants_span_a_tenth_of_a_second_to_ten() {
        assert!((tau_s(0.0) - 1.0).abs() < 1e-6);
        assert!((tau_s(-100.0) - TAU_MIN_S).abs() < 1e-6);
        assert!((tau_s(100.0) - TAU_MAX_S).abs() < 1e-5);
        assert!(tau_s(-1.0) < tau_s(1.0));
    }

    #[test]
    fn a_controller_keeps_its_state_until_reset() {
        let net = Network::with_kind(NetworkKind::Elman, vec![8, 1, 2], 1.0, {
            let mut w = vec![0.0; NetworkKind::Elman.weight_count(&[8, 1, 2])];
            w[1] = 1.0; // hidden from sensor 0
            w[9] = 3.0; // hidden from its own previous activation
            w[11] = 4.0; // left output from hidden
            w
        })
        .expect("net");
        let mut c = NetController::new(net).expect("controller");
        let near = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let first = c.speeds(&near);
        let second = c.speeds(&near);
        assert!(second.0 > first.0, "the memory speeds the left wheel up: {first:?} {second:?}");
        c.reset();
        assert_eq!(c.speeds(&near), first);
    }
}
