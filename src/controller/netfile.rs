//! The `.net` file: one network plus where it came from; the format is documented on [`NetFile`].

use std::fmt::Write as _;
use std::path::Path;

use super::Inputs;
use super::network::{DEFAULT_STEEPNESS, NetController, Network, NetworkError, join};
use crate::experiment::Experiment;

/// The format version this yaks-rs reads and writes.
pub const NET_FORMAT_VERSION: u32 = 1;

/// The first word of every `.net` file.
pub const NET_MAGIC: &str = "yaks-net";

/// Where a network came from. Every field is optional: a hand-made network has none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Provenance {
    /// The world file it was evolved in, as given on the command line.
    pub world: Option<String>,
    /// The experiment (fitness function) it was evolved for; in the file, its name, e.g.
    /// `avoid-walls`. A typed value, so a file naming no known experiment is refused rather
    /// than run under a guessed fitness.
    pub experiment: Option<Experiment>,
    /// The evolution run's master seed.
    pub seed: Option<u64>,
    /// The generation it was taken from (0 = the initial population).
    pub generation: Option<u64>,
    /// Its fitness when it was saved (as the experiment defines it; higher is better).
    /// Always finite in a file: the writer leaves a non-finite value out.
    pub fitness: Option<f64>,
    /// The yaks-rs version that wrote it.
    pub yaks_rs: Option<String>,
}

impl Provenance {
    /// The version of this build, for [`Provenance::yaks_rs`].
    pub fn this_version() -> String {
        env!("CARGO_PKG_VERSION").to_string()
    }
}

/// A network with its provenance: what a `.net` file holds.
///
/// A versioned, line-oriented text format, meant to be read and edited by hand:
///
/// ```text
/// yaks-net 1
/// # avoid-walls, best of generation 150
/// layers 8 4 2
/// steepness 1
/// world worlds/avoid-walls.world
/// experiment avoid-walls
/// seed 7
/// generation 150
/// fitness 0.5123
/// yaks-rs 0.1.0
/// weights
/// # layer 1: 4 neurons, each: bias, then 8 weights (one per neuron of layer 0)
/// -0.123 0.456 0.2 -1.5 0.75 0.01 -0.3 0.9 0.05
/// 0.3 -0.2 0.1 0.4 -0.6 0.8 -0.9 1.1 -1.2
/// 0.5 0.5 -0.5 0.25 -0.25 0.125 -0.125 1 -1
/// 0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8
/// # layer 2: 2 neurons, each: bias, then 4 weights (one per neuron of layer 1)
/// 0.1 1 -1 0.5 -0.5
/// -0.1 -1 1 -0.5 0.5
/// ```
///
/// Rules:
///
/// * The first line that is not blank or a comment is `yaks-net <version>`; this yaks-rs
///   reads version [`NET_FORMAT_VERSION`] (1) and rejects any other.
/// * A line whose first non-blank character is `#` is a comment; blank lines are ignored.
///   (Comments are whole lines only, so a world path may contain `#`.)
/// * Then `key value` lines, in any order, each at most once:
///   - `layers N0 N1 … Nk` (required): layer sizes, inputs first, at least two, none zero;
///   - `steepness T` (optional, default 1): the sigmoid steepness `t` of eq. 2.2, finite, > 0;
///   - `inputs KIND` (optional, default `ir`): what the network reads ([`Inputs`]): `ir` (the
///     8 proximity readings), `light` (the 8 ambient readings) or `both` (16, IR first); the
///     input layer must then be that size (without the line, whether the network fits the
///     robot is [`NetFile::check_io`]'s to say). The writer leaves it out for `ir`;
///   - provenance, all optional (a hand-made net has none): `world PATH` (the rest of the
///     line, trimmed), `experiment NAME` (`avoid-walls` or `maze`; any other name is an
///     error), `seed N` and `generation N` (unsigned integers), `fitness F` (a finite decimal
///     number; `inf` and `NaN` are refused, and the writer leaves a non-finite fitness out),
///     `yaks-rs VERSION` (the version that wrote the file).
/// * `weights` (required) comes last: every whitespace-separated token after it, on the same
///   line or the following ones, is one weight, in the order documented on
///   [`Network`](super::Network#weight-order). Their count must be exactly what the layers
///   need (46 for 8-4-2). The writer puts one neuron per line.
///
/// Numbers are decimal (`0.5`, `-1e-3`); weights must be finite. The writer prints `f32` with
/// Rust's shortest round-trip formatting, so write → parse gives back the identical bits.
/// Text values are one line without control characters (tabs included): the reader refuses
/// them, and the writer replaces them (line breaks too) with spaces and trims, and leaves out
/// an empty value, so what it writes reads back as it was.
///
/// Errors name the line and what was expected there ([`ParseError`]). Whether the network
/// fits a robot is a separate check, [`NetFile::check_io`].
///
#[derive(Debug, Clone, PartialEq)]
pub struct NetFile {
    /// The network.
    pub network: Network,
    /// Where it came from.
    pub provenance: Provenance,
    /// What the network reads (its input layer is [`Inputs::count`] of it).
    pub inputs: Inputs,
}

/// A problem in the text of a `.net` file, with the line (1-based) where it was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {kind}")]
pub struct ParseError {
    /// 1-based line number; for something missing, the line after the last one read.
    pub line: usize,
    /// What is wrong.
    pub kind: ParseErrorKind,
}

/// What is wrong in a `.net` file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParseErrorKind {
    /// The file does not start with `yaks-net <version>`.
    #[error("this is not a yaks-rs network file: expected `{NET_MAGIC} {NET_FORMAT_VERSION}`, found {found}")]
    NotANetFile {
        /// What was there instead (quoted), or "the end of the file".
        found: String,
    },
    /// A version this yaks-rs does not read.
    #[error("this .net file is version {found}; this yaks-rs reads version {NET_FORMAT_VERSION}")]
    UnsupportedVersion {
        /// The version in the file.
        found: String,
    },
    /// A value is missing or not a number of the expected kind.
    #[error("expected {expected} after `{key}`, found {found}")]
    BadValue {
        /// The key, or `weights` for a weight.
        key: String,
        /// What was expected there, e.g. "an unsigned integer".
        expected: &'static str,
        /// What was there instead (quoted), or "nothing".
        found: String,
    },
    /// A key this version does not know.
    #[error(
        "unknown key `{0}`; expected one of layers, steepness, inputs, world, experiment, seed, generation, \
         fitness, yaks-rs, weights"
    )]
    UnknownKey(String),
    /// A key given twice.
    #[error("`{key}` is given twice (first on line {first})")]
    Duplicate {
        /// The key.
        key: String,
        /// The line of its first occurrence.
        first: usize,
    },
    /// A required line is missing.
    #[error("missing `{0}` line")]
    Missing(&'static str),
    /// The weight count does not fit the layers.
    #[error("layers {} need {expected} weights; the file has {got}", join(layers))]
    WeightCount {
        /// The layer sizes.
        layers: Vec<usize>,
        /// How many they need.
        expected: usize,
        /// How many the file has.
        got: usize,
    },
    /// The layers or steepness do not make a network.
    #[error("{0}")]
    Network(NetworkError),
    /// The bytes are not UTF-8 text.
    #[error("the file is not valid UTF-8 text")]
    NotUtf8,
    /// An experiment name this yaks-rs does not know.
    #[error("unknown experiment `{0}`; expected avoid-walls or maze")]
    UnknownExperiment(String),
    /// An `inputs` kind this yaks-rs does not know.
    #[error("unknown inputs `{0}`; expected ir, light or both")]
    UnknownInputs(String),
    /// The input layer is not the size the `inputs` line asks for.
    #[error("`inputs {inputs}` needs an input layer of {}; the layers give {layer}", inputs.count())]
    InputLayer {
        /// What the file says the network reads.
        inputs: Inputs,
        /// The input layer's size.
        layer: usize,
    },
}

/// Why a `.net` file could not be loaded or saved.
#[derive(Debug, thiserror::Error)]
pub enum NetFileError {
    /// The file could not be read.
    #[error("cannot read network file {path}: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file (or its temporary sibling) could not be written or renamed into place.
    #[error("cannot write network file {path}: {source}")]
    Write {
        /// The path as given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file was read but is not a valid `.net` file: `FILE:LINE: what is wrong`.
    #[error("{path}:{}: {}", error.line, error.kind)]
    Invalid {
        /// The path as given.
        path: String,
        /// What is wrong, located.
        error: ParseError,
    },
}

/// Quote a token for a message, or say there was none.
fn found(token: Option<&str>) -> String {
    match token {
        Some(t) => format!("`{}`", t.chars().take(40).collect::<String>()),
        None => "nothing".to_string(),
    }
}

/// One-line text value for the writer: control characters become spaces, then trimmed.
fn one_line(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { ' ' } else { c }).collect::<String>().trim().to_string()
}

impl NetFile {
    /// A network without provenance.
    pub fn new(network: Network) -> Self {
        Self { network, provenance: Provenance::default(), inputs: Inputs::Ir }
    }

    /// A controller running the network on the inputs it reads.
    ///
    /// # Errors
    /// The network does not have [`Inputs::count`] inputs and 2 outputs.
    pub fn controller(&self) -> Result<NetController, NetworkError> {
        NetController::with_inputs(self.network.clone(), self.inputs)
    }

    /// Check that the network fits a robot with `inputs` sensors and `outputs` motors, e.g.
    /// "network expects 9 inputs, the robot has 8 sensors".
    pub fn check_io(&self, inputs: usize, outputs: usize) -> Result<(), NetworkError> {
        self.network.check_io(inputs, outputs)
    }

    /// The file's text, in the format described in the [format](NetFile).
    pub fn write(&self) -> String {
        let net = &self.network;
        let p = &self.provenance;
        let mut s = String::new();
        // `write!` into a String cannot fail.
        let _ = writeln!(s, "{NET_MAGIC} {NET_FORMAT_VERSION}");
        let _ = writeln!(s, "layers {}", join(net.layers()));
        let _ = writeln!(s, "steepness {}", net.steepness());
        if self.inputs != Inputs::Ir {
            let _ = writeln!(s, "inputs {}", self.inputs);
        }
        let text = |s: &mut String, key: &str, v: &Option<String>| {
            if let Some(v) = v.as_deref().map(one_line).filter(|v| !v.is_empty()) {
                let _ = writeln!(s, "{key} {v}");
            }
        };
        text(&mut s, "world", &p.world);
        if let Some(e) = p.experiment {
            let _ = writeln!(s, "experiment {}", e.name());
        }
        if let Some(v) = p.seed {
            let _ = writeln!(s, "seed {v}");
        }
        if let Some(v) = p.generation {
            let _ = writeln!(s, "generation {v}");
        }
        if let Some(v) = p.fitness.filter(|v| v.is_finite()) {
            let _ = writeln!(s, "fitness {v}");
        }
        text(&mut s, "yaks-rs", &p.yaks_rs);
        s.push_str("weights\n");
        let mut weights = net.weights();
        for (l, pair) in net.layers().windows(2).enumerate() {
            let (n_in, n_out) = (pair[0], pair[1]);
            let _ = writeln!(
                s,
                "# layer {}: {n_out} neurons, each: bias, then {n_in} weights (one per neuron of layer {l})",
                l + 1
            );
            for _ in 0..n_out {
                let (row, rest) = weights.split_at(n_in + 1);
                weights = rest;
                let row: Vec<String> = row.iter().map(f32::to_string).collect();
                s.push_str(&row.join(" "));
                s.push('\n');
            }
        }
        s
    }

    /// Parse the text of a `.net` file; a leading byte-order mark is skipped.
    pub fn parse(text: &str) -> Result<Self, ParseError> {
        Parser::default().run(text.strip_prefix('\u{FEFF}').unwrap_or(text))
    }

    /// Parse the bytes of a `.net` file; invalid UTF-8 is an error on the line where it starts.
    pub fn parse_bytes(bytes: &[u8]) -> Result<Self, ParseError> {
        match std::str::from_utf8(bytes) {
            Ok(text) => Self::parse(text),
            Err(e) => {
                let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
                Err(ParseError { line, kind: ParseErrorKind::NotUtf8 })
            }
        }
    }

    /// Read and parse a `.net` file.
    pub fn load(path: &Path) -> Result<Self, NetFileError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| NetFileError::Read { path: shown.clone(), source })?;
        Self::parse_bytes(&bytes).map_err(|error| NetFileError::Invalid { path: shown, error })
    }

    /// Write the file atomically: the text goes to a temporary file in the same folder, which
    /// is then renamed over `path`, so a reader (or a crash) never sees half a file.
    pub fn save(&self, path: &Path) -> Result<(), NetFileError> {
        use std::io::Write as _;
        let shown = path.display().to_string();
        let err = |source| NetFileError::Write { path: shown.clone(), source };
        let name = path.file_name().ok_or_else(|| {
            err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path does not name a file"))
        })?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".tmp-{}", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(self.write().as_bytes())?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        if let Err(e) = result {
            let _ = std::fs::remove_file(&tmp);
            return Err(err(e));
        }
        Ok(())
    }
}

/// The keys before `weights`.
const KEYS: [&str; 9] =
    ["layers", "steepness", "world", "experiment", "seed", "generation", "fitness", "yaks-rs", "inputs"];

/// Parser state: the lines where each key was seen, and the values.
#[derive(Default)]
struct Parser {
    seen: [Option<usize>; KEYS.len()],
    layers: Option<Vec<usize>>,
    steepness: Option<f32>,
    inputs: Inputs,
    provenance: Provenance,
}

/// A number after `key`, or a located error.
fn number<T: std::str::FromStr>(
    line: usize,
    key: &str,
    token: Option<&str>,
    expected: &'static str,
) -> Result<T, ParseError> {
    token.and_then(|t| t.parse().ok()).ok_or_else(|| ParseError {
        line,
        kind: ParseErrorKind::BadValue { key: key.to_string(), expected, found: found(token) },
    })
}

/// A key takes exactly one value: complain about a second token.
fn single(line: usize, key: &str, extra: Option<&str>, expected: &'static str) -> Result<(), ParseError> {
    match extra {
        None => Ok(()),
        Some(t) => Err(ParseError {
            line,
            kind: ParseErrorKind::BadValue {
                key: key.to_string(),
                expected,
                found: format!("{} followed by more text", found(Some(t))),
            },
        }),
    }
}

impl Parser {
    fn run(mut self, text: &str) -> Result<NetFile, ParseError> {
        let mut content = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let last_line = text.lines().count() + 1;

        // Header.
        let Some((n, header)) = content.next() else {
            return Err(ParseError {
                line: 1,
                kind: ParseErrorKind::NotANetFile { found: "the end of the file".to_string() },
            });
        };
        let mut tokens = header.split_whitespace();
        if tokens.next() != Some(NET_MAGIC) {
            return Err(ParseError { line: n, kind: ParseErrorKind::NotANetFile { found: found(Some(header)) } });
        }
        let version = tokens.next();
        let v: u64 = number(n, NET_MAGIC, version, "a format version number")?;
        if v != u64::from(NET_FORMAT_VERSION) {
            return Err(ParseError { line: n, kind: ParseErrorKind::UnsupportedVersion { found: v.to_string() } });
        }
        single(n, NET_MAGIC, tokens.next(), "only the version number")?;

        // Keys, up to `weights`.
        let mut weights_line = None;
        let mut first_weights = "";
        for (n, line) in content.by_ref() {
            let (key, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
            let rest = rest.trim();
            if key == "weights" {
                weights_line = Some(n);
                first_weights = rest;
                break;
            }
            self.key(n, key, rest)?;
        }
        let Some(weights_line) = weights_line else {
            return Err(ParseError { line: last_line, kind: ParseErrorKind::Missing("weights") });
        };
        let Some(layers) = self.layers.take() else {
            return Err(ParseError { line: weights_line, kind: ParseErrorKind::Missing("layers") });
        };
        let layers_line = self.seen[0].unwrap_or(weights_line);
        if let Some(line) = self.seen[8]
            && layers[0] != self.inputs.count()
        {
            return Err(ParseError {
                line,
                kind: ParseErrorKind::InputLayer { inputs: self.inputs, layer: layers[0] },
            });
        }

        // Weights: every token after `weights`. Counting goes on past the expected number so
        // the message can say how many there are; memory stays bounded by the file size.
        let expected = Network::weight_count(&layers);
        let mut weights = Vec::with_capacity(expected.min(1 << 16));
        for (n, line) in std::iter::once((weights_line, first_weights)).chain(content) {
            for token in line.split_whitespace() {
                let w: f32 = number(n, "weights", Some(token), "a weight (a decimal number)")?;
                if !w.is_finite() {
                    return Err(ParseError {
                        line: n,
                        kind: ParseErrorKind::BadValue {
                            key: "weights".to_string(),
                            expected: "a finite weight within the f32 range",
                            found: found(Some(token)),
                        },
                    });
                }
                weights.push(w);
            }
        }
        if weights.len() != expected {
            return Err(ParseError {
                line: weights_line,
                kind: ParseErrorKind::WeightCount { layers, expected, got: weights.len() },
            });
        }
        let steepness_line = self.seen[1].unwrap_or(layers_line);
        let steepness = self.steepness.unwrap_or(DEFAULT_STEEPNESS);
        let network = Network::new(layers, steepness, weights).map_err(|e| {
            // Layer problems were caught on the layers line; what is left is the steepness.
            let line = if matches!(e, NetworkError::BadSteepness(_)) { steepness_line } else { weights_line };
            ParseError { line, kind: ParseErrorKind::Network(e) }
        })?;
        Ok(NetFile { network, provenance: self.provenance, inputs: self.inputs })
    }

    /// One `key value` line before `weights`.
    fn key(&mut self, n: usize, key: &str, rest: &str) -> Result<(), ParseError> {
        let Some(k) = KEYS.iter().position(|&k| k == key) else {
            return Err(ParseError { line: n, kind: ParseErrorKind::UnknownKey(key.chars().take(40).collect()) });
        };
        if let Some(first) = self.seen[k] {
            return Err(ParseError { line: n, kind: ParseErrorKind::Duplicate { key: key.to_string(), first } });
        }
        self.seen[k] = Some(n);
        let mut tokens = rest.split_whitespace();
        let p = &mut self.provenance;
        match key {
            "layers" => {
                let mut layers = Vec::new();
                for t in rest.split_whitespace() {
                    layers.push(number::<usize>(n, key, Some(t), "a layer size (an unsigned integer)")?);
                }
                if layers.len() < 2 {
                    return Err(ParseError {
                        line: n,
                        kind: ParseErrorKind::Network(NetworkError::TooFewLayers(layers.len())),
                    });
                }
                if let Some(index) = layers.iter().position(|&s| s == 0) {
                    return Err(ParseError {
                        line: n,
                        kind: ParseErrorKind::Network(NetworkError::EmptyLayer { index, layers }),
                    });
                }
                self.layers = Some(layers);
            }
            "steepness" => {
                let t: f32 = number(n, key, tokens.next(), "a steepness (a positive decimal number)")?;
                single(n, key, tokens.next(), "one number")?;
                if !(t.is_finite() && t > 0.0) {
                    return Err(ParseError { line: n, kind: ParseErrorKind::Network(NetworkError::BadSteepness(t)) });
                }
                self.steepness = Some(t);
            }
            "inputs" => {
                let token = tokens.next();
                single(n, key, tokens.next(), "one of ir, light, both")?;
                self.inputs = Inputs::from_name(token.unwrap_or("")).ok_or_else(|| ParseError {
                    line: n,
                    kind: ParseErrorKind::UnknownInputs(token.unwrap_or("").chars().take(40).collect()),
                })?;
            }
            "seed" | "generation" => {
                let v: u64 = number(n, key, tokens.next(), "an unsigned integer")?;
                single(n, key, tokens.next(), "one unsigned integer")?;
                *(if key == "seed" { &mut p.seed } else { &mut p.generation }) = Some(v);
            }
            "fitness" => {
                let token = tokens.next();
                let v: f64 = number(n, key, token, "a fitness (a decimal number)")?;
                single(n, key, tokens.next(), "one number")?;
                if !v.is_finite() {
                    return Err(ParseError {
                        line: n,
                        kind: ParseErrorKind::BadValue {
                            key: key.to_string(),
                            expected: "a finite fitness",
                            found: found(token),
                        },
                    });
                }
                p.fitness = Some(v);
            }
            _ => {
                if rest.is_empty() {
                    return Err(ParseError {
                        line: n,
                        kind: ParseErrorKind::BadValue {
                            key: key.to_string(),
                            expected: "a value",
                            found: "nothing".to_string(),
                        },
                    });
                }
                if let Some(c) = rest.chars().find(|c| c.is_control()) {
                    return Err(ParseError {
                        line: n,
                        kind: ParseErrorKind::BadValue {
                            key: key.to_string(),
                            expected: "text without control characters",
                            found: format!("{:?}", c),
                        },
                    });
                }
                match key {
                    "experiment" => {
                        let e = Experiment::from_name(rest).ok_or_else(|| ParseError {
                            line: n,
                            kind: ParseErrorKind::UnknownExperiment(rest.chars().take(40).collect()),
                        })?;
                        p.experiment = Some(e);
                    }
                    "world" => p.world = Some(rest.to_string()),
                    _ => p.yaks_rs = Some(rest.to_string()),
                }
            }
        }
        Ok(())
    }
}
