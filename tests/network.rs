//! The feed-forward network (forward pass against hand-computed values, steepness, output to
//! wheel speed, errors) and the `.net` file (parse, write, round trip, located errors, no
//! panic on any bytes, atomic save).
#![cfg(feature = "cli")]

use std::path::PathBuf;

use proptest::prelude::*;
use yaks::controller::{
    Controller, DEFAULT_LAYERS, Inputs, NetController, NetFile, NetFileError, Network, NetworkError, NetworkKind,
    ParseErrorKind, Provenance, Scratch, output_to_speed, sigmoid,
};
use yaks::evolve::fitness::Experiment;
use yaks::math;

/// σ(ξ) = 1 / (1 + e^(−ξt)), in f64 for reference values.
fn s(xi: f64, t: f64) -> f64 {
    1.0 / (1.0 + math::exp(-xi * t))
}

fn close(a: f32, b: f64) -> bool {
    (f64::from(a) - b).abs() < 1e-6
}

fn forward(net: &Network, input: &[f32]) -> Vec<f32> {
    net.forward(input, &mut Scratch::default()).to_vec()
}

// ---------------------------------------------------------------- network

#[test]
fn weight_counts() {
    assert_eq!(Network::weight_count(&DEFAULT_LAYERS), 46); // (8+1)*4 + (4+1)*2
    assert_eq!(Network::weight_count(&[2, 2, 1]), 9); // (2+1)*2 + (2+1)*1
    assert_eq!(Network::weight_count(&[1, 1]), 2);
    assert_eq!(Network::weight_count(&[8, 2]), 18);
    assert_eq!(Network::weight_count(&[3]), 0);
    assert_eq!(Network::weight_count(&[]), 0);
    assert_eq!(Network::weight_count(&[usize::MAX, usize::MAX, 3]), usize::MAX);
}

#[test]
fn sigmoid_values() {
    assert_eq!(sigmoid(0.0, 1.0), 0.5);
    assert!(close(sigmoid(2.0, 1.0), 0.880_797_077_977_882_3));
    assert!(close(sigmoid(-1.0, 1.0), 0.268_941_421_369_995_1));
    assert!(close(sigmoid(1.0, 3.0), s(3.0, 1.0)));
    assert_eq!(sigmoid(1e6, 1.0), 1.0);
    assert_eq!(sigmoid(-1e6, 1.0), 0.0);
}

#[test]
fn forward_2_2_1_by_hand() {
    // hidden 0: bias 0.1, in0 0.5, in1 -0.3; hidden 1: bias -0.2, in0 0.8, in1 0.4;
    // output: bias 0.3, h0 1.0, h1 -1.5.
    let w = vec![0.1, 0.5, -0.3, -0.2, 0.8, 0.4, 0.3, 1.0, -1.5];
    let net = Network::new(vec![2, 2, 1], 1.0, w).expect("valid");
    let (x0, x1) = (0.6, 0.9);
    let h0 = s(0.1 + 0.5 * x0 - 0.3 * x1, 1.0);
    let h1 = s(-0.2 + 0.8 * x0 + 0.4 * x1, 1.0);
    let o = s(0.3 + 1.0 * h0 - 1.5 * h1, 1.0);
    let out = forward(&net, &[x0 as f32, x1 as f32]);
    assert_eq!(out.len(), 1);
    assert!(close(out[0], o), "{} vs {o}", out[0]);
    // The same by numbers: h0 = σ(0.13) = 0.532454, h1 = σ(0.64) = 0.654753,
    // o = σ(0.3 + 0.532454 − 0.982130) = σ(−0.149676) = 0.462651.
    assert!((o - 0.462_651).abs() < 1e-6, "{o}");
}

#[test]
fn forward_8_4_2_by_hand() {
    let w: Vec<f32> = (0..46).map(|i| ((i * 7 % 13) as f32 - 6.0) / 10.0).collect();
    let x = [0.0f32, 0.1, 0.9, 1.0, 0.5, 0.25, 0.0, 0.75];
    let net = Network::new(DEFAULT_LAYERS.to_vec(), 1.0, w.clone()).expect("valid");
    // Documented order: hidden j has bias w[9j], input i at w[9j + 1 + i]; output k has bias
    // w[36 + 5k], hidden j at w[36 + 5k + 1 + j].
    let wf = |i: usize| f64::from(w[i]);
    let h: Vec<f64> =
        (0..4).map(|j| s(wf(9 * j) + (0..8).map(|i| wf(9 * j + 1 + i) * f64::from(x[i])).sum::<f64>(), 1.0)).collect();
    let o: Vec<f64> =
        (0..2).map(|k| s(wf(36 + 5 * k) + (0..4).map(|j| wf(36 + 5 * k + 1 + j) * h[j]).sum::<f64>(), 1.0)).collect();
    let out = forward(&net, &x);
    assert!(close(out[0], o[0]) && close(out[1], o[1]), "{out:?} vs {o:?}");
}

#[test]
fn steepness_scales_the_net_input() {
    let w = vec![0.1, 0.5, -0.3, -0.2, 0.8, 0.4, 0.3, 1.0, -1.5];
    let x = [0.6f32, 0.9];
    let t = 2.5;
    let steep = Network::new(vec![2, 2, 1], t, w.clone()).expect("valid");
    // σ_t(ξ) = σ_1(tξ): a steepness t is the same as every weight multiplied by t.
    let scaled = Network::new(vec![2, 2, 1], 1.0, w.iter().map(|w| w * t).collect()).expect("valid");
    let (a, b) = (forward(&steep, &x)[0], forward(&scaled, &x)[0]);
    assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    // And by hand.
    let h0 = s(0.1 + 0.5 * 0.6 - 0.3 * 0.9, 2.5);
    let h1 = s(-0.2 + 0.8 * 0.6 + 0.4 * 0.9, 2.5);
    assert!(close(a, s(0.3 + h0 - 1.5 * h1, 2.5)));
    // Steeper pushes a positive net input towards 1.
    let single = |t| forward(&Network::new(vec![1, 1], t, vec![0.0, 1.0]).expect("valid"), &[0.5])[0];
    assert!(single(0.5) < single(1.0) && single(1.0) < single(10.0));
    assert!(close(single(10.0), s(5.0, 1.0)));
}

#[test]
fn scratch_is_reused_across_networks() {
    let small = Network::new(vec![2, 1], 1.0, vec![0.0, 1.0, 1.0]).expect("valid");
    let wide = Network::new(vec![1, 5, 1], 1.0, vec![0.5; 16]).expect("valid");
    let mut scratch = Scratch::for_network(&small);
    let a = small.forward(&[1.0, 1.0], &mut scratch).to_vec();
    let b = wide.forward(&[1.0], &mut scratch).to_vec();
    let a2 = small.forward(&[1.0, 1.0], &mut scratch).to_vec();
    assert_eq!(a, a2);
    assert!(close(a[0], s(2.0, 1.0)));
    assert!(close(b[0], s(0.5 + 5.0 * 0.5 * s(1.0, 1.0), 1.0)));
}

#[test]
fn outputs_drive_the_wheels() {
    assert_eq!(output_to_speed(0.5), 0.0);
    assert_eq!(output_to_speed(1.0), 0.5);
    assert_eq!(output_to_speed(0.0), -0.5);
    // Zero weights: both outputs 0.5, standing still.
    let mut still = NetController::new(Network::new(DEFAULT_LAYERS.to_vec(), 1.0, vec![0.0; 46]).expect("valid"))
        .expect("8 in, 2 out");
    assert_eq!(still.speeds(&[0.3; 8]), (0.0, 0.0));
    // Output biases +20 (left) and −20 (right): full forward on the left, full back on the right.
    let mut w = vec![0.0; 46];
    w[36] = 20.0;
    w[41] = -20.0;
    let mut spin = NetController::new(Network::new(DEFAULT_LAYERS.to_vec(), 1.0, w).expect("valid")).expect("io");
    let (l, r) = spin.speeds(&[0.0; 8]);
    assert!((l - 0.5).abs() < 1e-6 && (r + 0.5).abs() < 1e-6, "{l} {r}");
    // A sensor that matters: the left wheel follows sensor 2 through hidden 0.
    let mut w = vec![0.0; 46];
    w[1 + 2] = 10.0; // hidden 0 ← sensor 2
    w[36 + 1] = 10.0; // left ← hidden 0
    w[36] = -7.5; // left bias
    let mut c = NetController::new(Network::new(DEFAULT_LAYERS.to_vec(), 1.0, w).expect("valid")).expect("io");
    let mut p = [0.0; 8];
    let (l0, r0) = c.speeds(&p);
    p[2] = 1.0;
    let (l1, r1) = c.speeds(&p);
    assert!(l1 > l0 + 0.5, "{l0} → {l1}");
    assert_eq!(r0, r1);
    assert!(close(l0, s(-7.5 + 10.0 * 0.5, 1.0) - 0.5));
}

#[test]
fn network_errors() {
    let err = |layers: Vec<usize>, t: f32, w: Vec<f32>| Network::new(layers, t, w).expect_err("invalid");
    assert_eq!(err(vec![8], 1.0, vec![]), NetworkError::TooFewLayers(1));
    assert_eq!(err(vec![8, 0, 2], 1.0, vec![]), NetworkError::EmptyLayer { index: 1, layers: vec![8, 0, 2] });
    let e = err(vec![8, 4, 2], 1.0, vec![0.0; 45]);
    assert_eq!(e.to_string(), "layers 8 4 2 need 46 weights; got 45");
    let mut w = vec![0.0; 9];
    w[4] = f32::NAN;
    assert!(matches!(err(vec![2, 2, 1], 1.0, w), NetworkError::NonFiniteWeight { index: 4, .. }));
    for t in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(err(vec![1, 1], t, vec![0.0; 2]), NetworkError::BadSteepness(_)), "{t}");
    }
    let nine = Network::new(vec![9, 4, 2], 1.0, vec![0.0; 50]).expect("valid");
    assert_eq!(
        NetController::new(nine).expect_err("9 inputs").to_string(),
        "network expects 9 inputs, the robot has 8 sensors"
    );
    let three = Network::new(vec![8, 3], 1.0, vec![0.0; 27]).expect("valid");
    assert_eq!(
        NetController::new(three).expect_err("3 outputs").to_string(),
        "network has 3 outputs, the robot has 2 motors"
    );
}

// ---------------------------------------------------------------- .net file

const EXAMPLE: &str = "\
yaks-net 1
# avoid-walls, best of generation 150
layers 8 4 2
steepness 1
world worlds/avoid-walls.world
experiment avoid-walls
seed 7
generation 150
fitness 0.5123
yaks-rs 0.1.0
weights
# layer 1: 4 neurons, each: bias, then 8 weights (one per neuron of layer 0)
-0.123 0.456 0.2 -1.5 0.75 0.01 -0.3 0.9 0.05
0.3 -0.2 0.1 0.4 -0.6 0.8 -0.9 1.1 -1.2
0.5 0.5 -0.5 0.25 -0.25 0.125 -0.125 1 -1
0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8
# layer 2: 2 neurons, each: bias, then 4 weights (one per neuron of layer 1)
0.1 1 -1 0.5 -0.5
-0.1 -1 1 -0.5 0.5
";

fn parse_err(text: &str) -> (usize, ParseErrorKind, String) {
    let e = NetFile::parse(text).expect_err("invalid");
    (e.line, e.kind.clone(), e.to_string())
}

#[test]
fn documented_example_parses() {
    let f = NetFile::parse(EXAMPLE).expect("the documented example");
    assert_eq!(f.network.layers(), &[8, 4, 2]);
    assert_eq!(f.network.steepness(), 1.0);
    assert_eq!(f.network.weights().len(), 46);
    assert_eq!(f.network.weights()[0], -0.123);
    assert_eq!(f.network.weights()[45], 0.5);
    let p = &f.provenance;
    assert_eq!(p.world.as_deref(), Some("worlds/avoid-walls.world"));
    assert_eq!(p.experiment, Some(Experiment::AvoidWalls));
    assert_eq!((p.seed, p.generation, p.fitness), (Some(7), Some(150), Some(0.5123)));
    assert_eq!(p.yaks_rs.as_deref(), Some("0.1.0"));
    f.check_io(8, 2).expect("fits the Khepera");
    // The writer produces the documented example, byte for byte, minus the free comment.
    let written = f.write();
    assert_eq!(written, EXAMPLE.replace("# avoid-walls, best of generation 150\n", ""));
    assert_eq!(NetFile::parse(&written).expect("round trip"), f);
}

#[test]
fn a_leading_byte_order_mark_is_skipped() {
    let text = "yaks-net 1\nlayers 2 1\nweights 0.5 1\n  -1\n";
    let with = NetFile::parse_bytes(format!("\u{FEFF}{text}").as_bytes()).expect("with a BOM");
    assert_eq!(with, NetFile::parse(text).expect("without"));
}

#[test]
fn hand_made_net_without_provenance() {
    let f = NetFile::parse("\n  # a hand-made net\n\nyaks-net 1\nlayers 2 1\nweights 0.5 1\n  -1\n").expect("valid");
    assert_eq!(f.network.weights(), &[0.5, 1.0, -1.0]);
    assert_eq!(f.network.steepness(), 1.0, "default steepness");
    assert_eq!(f.provenance, Provenance::default());
    let written = f.write();
    assert!(written.starts_with("yaks-net 1\nlayers 2 1\nsteepness 1\nweights\n"), "{written}");
    assert_eq!(NetFile::parse(&written).expect("round trip"), f);
    // CRLF line ends and keys in another order are fine too.
    let g =
        NetFile::parse("yaks-net 1\r\nseed 3\r\nsteepness 2\r\nlayers 2 1\r\nweights\r\n0.5 1 -1\r\n").expect("crlf");
    assert_eq!((g.network.steepness(), g.provenance.seed), (2.0, Some(3)));
}

#[test]
fn check_io_names_the_mismatch() {
    let f = NetFile::new(Network::new(vec![9, 4, 2], 1.0, vec![0.0; 50]).expect("valid"));
    assert_eq!(f.check_io(8, 2).expect_err("9 ≠ 8").to_string(), "network expects 9 inputs, the robot has 8 sensors");
    f.check_io(9, 2).expect("fits");
}

/// Version 2: the kind's line, its errors located like version 1's, and `network` unknown in
/// version 1 (a version 1 file is always feed-forward).
#[test]
fn version_2_names_the_kind_and_its_errors_are_located() {
    let elman = "yaks-net 2\nlayers 1 1 1\nnetwork elman\nweights\n0 1 2\n0 1\n";
    let f = NetFile::parse(elman).expect("elman");
    assert_eq!((f.network.kind(), f.network.weights()), (NetworkKind::Elman, &[0.0, 1.0, 2.0, 0.0, 1.0][..]));
    assert_eq!(NetFile::parse(&f.write()).expect("again"), f);
    let (line, _, msg) = parse_err("yaks-net 2\nlayers 1 1 1\nnetwork lstm\nweights\n0 1 2\n0 1\n");
    assert_eq!((line, msg.as_str()), (3, "line 3: unknown network kind `lstm`; expected feedforward, elman or ctrnn"));
    let (line, _, msg) = parse_err("yaks-net 2\nlayers 1 1 1\nnetwork ctrnn\nweights\n0 1 2\n0 1\n");
    assert_eq!((line, msg.as_str()), (4, "line 4: ctrnn layers 1 1 1 need 6 weights; the file has 5"));
    let (line, kind, _) = parse_err("yaks-net 1\nlayers 1 1 1\nnetwork elman\nweights\n0 1 2\n0 1\n");
    assert_eq!((line, kind), (3, ParseErrorKind::UnknownKey { key: "network".to_string(), version: 1 }));
    let (line, _, msg) = parse_err("yaks-net 2\nnetwork elman\nlayers 1 1 1\nnetwork elman\nweights\n0 1 2\n0 1\n");
    assert_eq!((line, msg.as_str()), (4, "line 4: `network` is given twice (first on line 2)"));
    // Without the key, version 2 is feed-forward too.
    let ff = NetFile::parse("yaks-net 2\nlayers 1 1\nweights 0 1\n").expect("feedforward");
    assert_eq!(ff.network.kind(), NetworkKind::Feedforward);
    assert!(ff.write().starts_with("yaks-net 1\n"));
    // A CTRNN's file says its time constants in seconds, in a comment.
    let ctrnn = "yaks-net 2\nlayers 1 1 1\nnetwork ctrnn\nweights\n0 1 2 0\n0 1\n";
    assert!(NetFile::parse(ctrnn).expect("ctrnn").write().contains("\n# time constants (s): 1\n"));
}

#[test]
fn version_and_header_errors() {
    let (line, _, msg) = parse_err("yaks-net 3\nlayers 1 1\nweights 0 0\n");
    assert_eq!((line, msg.as_str()), (1, "line 1: this .net file is version 3; this yaks-rs reads versions 1 to 2"));
    let (line, kind, _) = parse_err("# comment\n\nlayers 8 4 2\n");
    assert_eq!(line, 3);
    assert!(matches!(kind, ParseErrorKind::NotANetFile { .. }));
    let (line, kind, _) = parse_err("");
    assert_eq!(line, 1);
    assert!(matches!(kind, ParseErrorKind::NotANetFile { .. }));
    let (_, _, msg) = parse_err("yaks-net one\n");
    assert_eq!(msg, "line 1: expected a format version number after `yaks-net`, found `one`");
    let (_, _, msg) = parse_err("yaks-net\n");
    assert!(msg.contains("found nothing"), "{msg}");
}

#[test]
fn located_value_errors() {
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 8 four 2\nweights\n");
    assert_eq!(line, 2);
    assert_eq!(msg, "line 2: expected a layer size (an unsigned integer) after `layers`, found `four`");
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nseed -3\nweights 0 0 0\n");
    assert_eq!((line, msg.as_str()), (3, "line 3: expected an unsigned integer after `seed`, found `-3`"));
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nweights\n0 0\n0 x\n");
    assert_eq!((line, msg.as_str()), (5, "line 5: expected a weight (a decimal number) after `weights`, found `x`"));
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nweights\n0 0 1e39\n");
    assert_eq!(line, 4);
    assert!(msg.contains("finite weight"), "{msg}");
    let (line, _, _) = parse_err("yaks-net 1\nlayers 2 1\nweights\n0 inf 0\n");
    assert_eq!(line, 4);
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nsteepness 0\nweights 0 0 0\n");
    assert_eq!(line, 3);
    assert!(msg.contains("steepness must be a finite positive number"), "{msg}");
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nsteepness 1 2\nweights 0 0 0\n");
    assert_eq!(line, 3);
    assert!(msg.contains("followed by more text"), "{msg}");
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 8 0 2\nweights\n");
    assert_eq!((line, msg.as_str()), (2, "line 2: layer 1 has no neurons (layers 8 0 2)"));
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 8\nweights\n");
    assert_eq!(line, 2);
    assert!(msg.contains("at least 2 layers"), "{msg}");
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nworld\nweights 0 0 0\n");
    assert_eq!((line, msg.as_str()), (3, "line 3: expected a value after `world`, found nothing"));
}

#[test]
fn missing_duplicate_and_unknown() {
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\n");
    assert_eq!((line, msg.as_str()), (3, "line 3: missing `weights` line"));
    let (line, _, msg) = parse_err("yaks-net 1\nseed 1\nweights 0 0 0\n");
    assert_eq!((line, msg.as_str()), (3, "line 3: missing `layers` line"));
    let (line, _, msg) = parse_err("yaks-net 1\nlayers 2 1\nseed 1\nseed 2\nweights 0 0 0\n");
    assert_eq!((line, msg.as_str()), (4, "line 4: `seed` is given twice (first on line 3)"));
    let (line, kind, _) = parse_err("yaks-net 1\nlayers 2 1\nbias 1\nweights 0 0 0\n");
    assert_eq!((line, kind), (3, ParseErrorKind::UnknownKey { key: "bias".to_string(), version: 1 }));
}

#[test]
fn unknown_experiment_and_non_finite_numbers_are_refused() {
    let (line, kind, msg) = parse_err(&EXAMPLE.replace("experiment avoid-walls", "experiment bogus"));
    assert_eq!((line, kind), (6, ParseErrorKind::UnknownExperiment("bogus".to_string())));
    assert_eq!(msg, "line 6: unknown experiment `bogus`; expected avoid-walls or maze");
    assert_eq!(
        NetFile::parse(&EXAMPLE.replace("experiment avoid-walls", "experiment maze"))
            .expect("maze")
            .provenance
            .experiment,
        Some(Experiment::Maze)
    );
    for bad in ["nan", "NaN", "inf", "-infinity", "1e999"] {
        let (line, _, msg) = parse_err(&EXAMPLE.replace("fitness 0.5123", &format!("fitness {bad}")));
        assert_eq!(line, 9, "{bad}");
        assert_eq!(msg, format!("line 9: expected a finite fitness after `fitness`, found `{bad}`"));
    }
    for bad in ["nan", "-inf", "3.5e38"] {
        let (line, _, msg) = parse_err(&EXAMPLE.replace("0.3 -0.2 0.1", &format!("0.3 {bad} 0.1")));
        assert_eq!(line, 14, "{bad}: {msg}");
        assert!(msg.contains(&format!("finite weight within the f32 range after `weights`, found `{bad}`")), "{msg}");
    }
    let (line, _, msg) = parse_err(&EXAMPLE.replace("worlds/avoid", "wor\0lds/avoid"));
    assert_eq!(msg, "line 5: expected text without control characters after `world`, found '\\0'");
    assert_eq!(line, 5);
    let (line, _, msg) = parse_err(&EXAMPLE.replace("steepness 1", "steepness NaN"));
    assert!(line == 4 && msg.contains("steepness must be a finite positive number"), "{msg}");
}

#[test]
fn the_writer_leaves_a_non_finite_fitness_out() {
    let mut f = NetFile::parse(EXAMPLE).expect("valid");
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        f.provenance.fitness = Some(v);
        let text = f.write();
        assert!(!text.contains("fitness"), "{text}");
        assert_eq!(NetFile::parse(&text).expect("own output parses").provenance.fitness, None);
    }
}

/// Nasty replacements for a token of a valid file.
const NASTY: [&str; 16] = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e39",
    "-1e400",
    "bogus",
    "-1",
    "0",
    "18446744073709551616",
    "4294967296",
    "",
    "weights",
    "layers",
    "maze",
    "\u{0}",
];

/// One edit of a valid `.net` text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the byte at (index mod length).
    Byte(usize, u8),
    /// Delete the byte at (index mod length).
    Delete(usize),
    /// Insert a byte before (index mod length).
    Insert(usize, u8),
    /// Replace the whitespace-separated token (index mod count) with a nasty one.
    Token(usize, usize),
    /// Duplicate the line (index mod count).
    DupLine(usize),
    /// Delete the line (index mod count).
    DropLine(usize),
}

fn mutate(text: &str, mutations: &[Mutation]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let n = bytes.len().max(1);
        match *m {
            Mutation::Byte(i, b) if !bytes.is_empty() => bytes[i % n] = b,
            Mutation::Delete(i) if !bytes.is_empty() => {
                bytes.remove(i % n);
            }
            Mutation::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), b),
            Mutation::Token(i, t) => {
                let s = String::from_utf8_lossy(&bytes).into_owned();
                let tokens: Vec<(usize, &str)> = s
                    .split_inclusive(char::is_whitespace)
                    .scan(0, |at, piece| {
                        let start = *at;
                        *at += piece.len();
                        Some((start, piece.trim_end()))
                    })
                    .filter(|(_, t)| !t.is_empty())
                    .collect();
                if let Some(&(start, token)) = tokens.get(i % tokens.len().max(1)) {
                    let mut out = s[..start].to_string();
                    out.push_str(NASTY[t % NASTY.len()]);
                    out.push_str(&s[start + token.len()..]);
                    bytes = out.into_bytes();
                }
            }
            Mutation::DupLine(i) | Mutation::DropLine(i) => {
                let mut lines: Vec<Vec<u8>> = bytes.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
                let k = i % lines.len();
                if matches!(m, Mutation::DupLine(_)) {
                    let l = lines[k].clone();
                    lines.insert(k, l);
                } else {
                    lines.remove(k);
                }
                bytes = lines.join(&b'\n');
            }
            _ => {}
        }
    }
    bytes
}

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Byte(i, b)),
        (any::<usize>(), prop::sample::select(b" \n#.-+e0123456789abcdefinNaxyz".to_vec()))
            .prop_map(|(i, b)| Mutation::Byte(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, t)| Mutation::Token(i, t)),
        any::<usize>().prop_map(Mutation::DupLine),
        any::<usize>().prop_map(Mutation::DropLine),
    ]
}

#[test]
fn weight_count_mismatch() {
    let short: String = EXAMPLE.replace("-0.1 -1 1 -0.5 0.5", "-0.1 -1 1 -0.5");
    let (line, _, msg) = parse_err(&short);
    assert_eq!((line, msg.as_str()), (11, "line 11: layers 8 4 2 need 46 weights; the file has 45"));
    let long = format!("{EXAMPLE}0.25\n");
    assert!(parse_err(&long).2.ends_with("layers 8 4 2 need 46 weights; the file has 47"));
}

#[test]
fn invalid_utf8_is_located() {
    let mut bytes = b"yaks-net 1\nlayers 2 1\nworld caf".to_vec();
    bytes.extend([0xE9, b'\n']);
    let e = NetFile::parse_bytes(&bytes).expect_err("latin-1");
    assert_eq!((e.line, e.kind), (3, ParseErrorKind::NotUtf8));
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("yaks-net-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
fn save_and_load() {
    let dir = temp_dir("save");
    let path = dir.join("best.net");
    let mut f = NetFile::parse(EXAMPLE).expect("valid");
    f.provenance.yaks_rs = Some(Provenance::this_version());
    f.save(&path).expect("save");
    assert_eq!(NetFile::load(&path).expect("load"), f);
    // Overwrite in place; no temporary file is left behind.
    f.provenance.generation = Some(151);
    f.save(&path).expect("save again");
    assert_eq!(NetFile::load(&path).expect("load").provenance.generation, Some(151));
    let names: Vec<_> = std::fs::read_dir(&dir).expect("dir").map(|e| e.expect("entry").file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("best.net")]);
    // Errors carry the path.
    assert!(matches!(NetFile::load(&dir.join("nope.net")), Err(NetFileError::Read { .. })));
    std::fs::write(dir.join("bad.net"), "yaks-net 3\n").expect("write");
    let e = NetFile::load(&dir.join("bad.net")).expect_err("version 3");
    assert!(matches!(e, NetFileError::Invalid { .. }));
    assert!(
        e.to_string().ends_with("bad.net:1: this .net file is version 3; this yaks-rs reads versions 1 to 2"),
        "{e}"
    );
    assert!(matches!(f.save(&dir.join("no/such/dir/x.net")), Err(NetFileError::Write { .. })));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn writer_keeps_text_values_on_one_line() {
    let mut f = NetFile::new(Network::new(vec![1, 1], 1.0, vec![0.0, 0.0]).expect("valid"));
    f.provenance.world = Some("a\nlayers 9 9\nweights".to_string());
    f.provenance.yaks_rs = Some("  \n ".to_string());
    let back = NetFile::parse(&f.write()).expect("still one value");
    assert_eq!(back.provenance.world.as_deref(), Some("a layers 9 9 weights"));
    assert_eq!(back.provenance.yaks_rs, None, "an empty value is left out");
    assert_eq!(back.network, f.network);
}

fn arb_network() -> impl Strategy<Value = Network> {
    arb_network_of(proptest::collection::vec(1usize..6, 2..5))
}

/// A network of the layers `layers` gives, with any finite weights and steepness.
fn arb_network_of(layers: impl Strategy<Value = Vec<usize>>) -> impl Strategy<Value = Network> {
    (layers, 0.01f32..100.0).prop_flat_map(|(layers, t)| {
        let n = Network::weight_count(&layers);
        // Any finite f32, subnormals and -0 included.
        let weight = any::<f32>().prop_filter("finite", |w| w.is_finite());
        proptest::collection::vec(weight, n).prop_map(move |w| Network::new(layers.clone(), t, w).expect("valid"))
    })
}

/// A network of any kind ([`NetworkKind`]), small layers, any finite weights and steepness.
fn arb_any_network() -> impl Strategy<Value = Network> {
    let kind = prop_oneof![Just(NetworkKind::Feedforward), Just(NetworkKind::Elman), Just(NetworkKind::Ctrnn)];
    (kind, proptest::collection::vec(1usize..6, 2..5), 0.01f32..100.0).prop_flat_map(|(kind, layers, t)| {
        let weight = any::<f32>().prop_filter("finite", |w| w.is_finite());
        proptest::collection::vec(weight, kind.weight_count(&layers))
            .prop_map(move |w| Network::with_kind(kind, layers.clone(), t, w).expect("valid"))
    })
}

fn arb_text() -> impl Strategy<Value = Option<String>> {
    proptest::option::of(
        "[a-zA-Z0-9/._# -]{1,30}".prop_map(|s| s.trim().to_string()).prop_filter("non-empty", |s| !s.is_empty()),
    )
}

fn arb_provenance() -> impl Strategy<Value = Provenance> {
    (
        arb_text(),
        proptest::option::of(prop_oneof![Just(Experiment::AvoidWalls), Just(Experiment::Maze)]),
        any::<Option<u64>>(),
        any::<Option<u64>>(),
        proptest::option::of(-1e300f64..1e300),
        arb_text(),
    )
        .prop_map(|(world, experiment, seed, generation, fitness, yaks_rs)| Provenance {
            world,
            experiment,
            seed,
            generation,
            fitness,
            yaks_rs,
        })
}

/// The forward pass as the network's documentation writes it, neuron after neuron in the
/// weight order: each sum starts at the bias and adds `w_i x_i` for the inputs in order.
fn forward_neuron_by_neuron(net: &Network, input: &[f32]) -> Vec<f32> {
    let mut x = input.to_vec();
    let mut weights = net.weights();
    for pair in net.layers().windows(2) {
        let (layer, rest) = weights.split_at((pair[0] + 1) * pair[1]);
        weights = rest;
        x = layer
            .chunks_exact(pair[0] + 1)
            .map(|row| {
                let mut sum = row[0];
                for (w, x) in row[1..].iter().zip(&x) {
                    sum += w * x;
                }
                sigmoid(sum, net.steepness())
            })
            .collect();
    }
    x
}

proptest! {
    /// The pass gives the same bits as the plain neuron-by-neuron formula, for any layers
    /// and weights, the paper's 8-4-2 (a pass of its own) included: it may read the weights
    /// in another order, never add them in another.
    #[test]
    fn forward_is_the_neuron_by_neuron_sum_bit_for_bit(
        (network, input) in prop_oneof![arb_network(), arb_network_of(Just(DEFAULT_LAYERS.to_vec()))].prop_flat_map(|n| {
            let inputs = n.inputs();
            (Just(n), proptest::collection::vec(-2.0f32..2.0, inputs))
        })
    ) {
        let bits = |v: &[f32]| v.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&forward(&network, &input)), bits(&forward_neuron_by_neuron(&network, &input)));
    }

    /// Any kind: a feed-forward network is written as version 1, a recurrent one as version
    /// 2 naming its kind, and both read back to the same bits.
    #[test]
    fn write_parse_round_trips_exactly(network in arb_any_network(), provenance in arb_provenance()) {
        let f = NetFile { network, provenance, inputs: Inputs::Ir };
        let version = if f.network.kind().is_recurrent() { "yaks-net 2\n" } else { "yaks-net 1\n" };
        prop_assert!(f.write().starts_with(version));
        let back = NetFile::parse(&f.write()).expect("own output parses");
        let bits = |n: &Network| n.weights().iter().map(|w| w.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&back.network), bits(&f.network));
        prop_assert_eq!(back.network.steepness().to_bits(), f.network.steepness().to_bits());
        prop_assert_eq!(back, f);
    }

    /// Mutated valid files never panic: each either loads, and then holds only what the
    /// format allows (and writes back to itself), or is refused with a line inside the file.
    #[test]
    fn mutated_valid_files_load_or_are_refused(mutations in proptest::collection::vec(arb_mutation(), 1..4)) {
        let bytes = mutate(EXAMPLE, &mutations);
        match NetFile::parse_bytes(&bytes) {
            Ok(f) => {
                let net = &f.network;
                prop_assert!(net.layers().len() >= 2 && net.layers().iter().all(|&n| n > 0));
                prop_assert_eq!(net.weights().len(), net.kind().weight_count(net.layers()));
                prop_assert!(net.weights().iter().all(|w| w.is_finite()));
                prop_assert!(net.steepness().is_finite() && net.steepness() > 0.0);
                prop_assert!(f.provenance.fitness.is_none_or(f64::is_finite));
                prop_assert_eq!(NetFile::parse(&f.write()).expect("own output parses"), f);
            }
            Err(e) => {
                let lines = bytes.split(|&b| b == b'\n').count();
                prop_assert!(e.line >= 1 && e.line <= lines + 1, "line {} of {}: {}", e.line, lines, e);
                prop_assert!(!e.kind.to_string().is_empty());
            }
        }
    }

    #[test]
    fn any_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = NetFile::parse_bytes(&bytes);
    }

    #[test]
    fn near_miss_text_never_panics(lines in proptest::collection::vec(
        prop_oneof![
            Just("yaks-net 1".to_string()),
            Just("weights".to_string()),
            "layers( [0-9]{1,3}){0,4}",
            "(steepness|seed|generation|fitness|world|experiment|yaks-rs)( [-+0-9.einfNa]{0,8}){0,2}",
            "[-0-9.e ]{0,30}",
            "#.{0,10}",
            ".{0,20}",
        ],
        0..12,
    )) {
        let text = lines.join("\n");
        let _ = NetFile::parse(&text);
        let _ = NetFile::parse(&format!("yaks-net 1\n{text}"));
    }
}

// Only `temp` and `world` are used here.
#[allow(dead_code)]
mod cli_common;

/// Every command that loads a network refuses a bad field with FILE:LINE and exit code 2,
/// before it touches a world, a robot or a port.
#[test]
fn commands_refuse_bad_fields_with_file_and_line() {
    let dir = cli_common::temp("netfields");
    let world = cli_common::world("arena.world");
    for (name, from, to, line, says) in [
        ("bogus.net", "experiment avoid-walls", "experiment bogus", 6, "unknown experiment `bogus`"),
        ("nan.net", "fitness 0.5123", "fitness nan", 9, "expected a finite fitness after `fitness`, found `nan`"),
        ("weight.net", "0.3 -0.2 0.1", "0.3 NaN 0.1", 14, "expected a finite weight"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, EXAMPLE.replace(from, to)).expect("write");
        let net = path.to_str().expect("utf-8 path");
        for args in [
            vec!["run", world.as_str(), net],
            vec!["analyze", world.as_str(), net],
            vec!["drive", "--port", "/nonexistent/tty", net],
        ] {
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_yaks-rs")).args(&args).output().expect("run");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
            assert!(stderr.contains(&format!("{net}:{line}: {says}")), "{args:?}: {stderr}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_inputs_line_round_trips_and_an_ir_net_has_none() {
    let net = |inputs: usize| Network::new(vec![inputs, 4, 2], 1.0, vec![0.25; (inputs + 1) * 4 + 10]).expect("valid");
    let ir = NetFile::new(net(8));
    assert!(!ir.write().contains("inputs"), "an IR net's file is as it always was:\n{}", ir.write());
    assert_eq!(NetFile::parse(&ir.write()).expect("parses").inputs, Inputs::Ir);
    for (inputs, n) in [(Inputs::Light, 8), (Inputs::Both, 16), (Inputs::Ir, 8)] {
        let f = NetFile { inputs, ..NetFile::new(net(n)) };
        let text = f.write();
        assert_eq!(text.contains(&format!("inputs {}\n", inputs.name())), inputs != Inputs::Ir, "{text}");
        assert_eq!(NetFile::parse(&text).expect("parses"), f);
        f.controller().expect("the controller takes the net's inputs");
    }
    let text = NetFile { inputs: Inputs::Both, ..NetFile::new(net(16)) }.write();
    let e = NetFile::parse(&text.replace("layers 16 4 2", "layers 8 4 2")).expect_err("16 inputs needed");
    assert_eq!(e.line, 4, "{e}");
    assert_eq!(e.kind.to_string(), "`inputs both` needs an input layer of 16; the layers give 8");
    let e = NetFile::parse(&text.replace("inputs both", "inputs sonar")).expect_err("unknown");
    assert!(matches!(e.kind, ParseErrorKind::UnknownInputs(_)) && e.line == 4, "{e}");
}
