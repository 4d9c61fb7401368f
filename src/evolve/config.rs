//! A run's configuration: every parameter, written to `config` in the run folder so that a
//! run can be repeated exactly (`yaks-rs evolve --resume DIR` reads it back).
//!
//! One `key = value` per line, `#` comments; the keys are the `yaks-rs evolve` flags, plus
//! `world-copy`: the name of the copy of the world file kept in the run folder, so the run
//! resumes from any directory and the world cannot change under it. (Configs written before
//! the copy have none; `evolve --resume` then looks for `world` as given, see its docs.)

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::evaluate::EvalConfig;
use super::evolution::Champions;
use super::fitness::{Experiment, Normalize};
use super::ga::GaParams;
use crate::controller::{Inputs, NetFile, NetworkError, NetworkKind, Provenance};
use crate::sim::{IrSpec, Model, RobotSpec, Variation};
use crate::world::{ALL_AROUND_BEAM_DEG, RobotLamp};

/// The files of a run folder besides the world's copy.
pub const RUN_FILES: [&str; 10] = [
    "config",
    "log.csv",
    "checkpoint",
    "best.net",
    "last.net",
    "fitness.svg",
    "best.svg",
    "robot.csv",
    "evaluations.csv",
    INIT_NETWORK_COPY,
];

/// The name of the copy of the network a run started from (`evolve --init-network`) in
/// its run folder.
pub const INIT_NETWORK_COPY: &str = "init.net";

/// The name of the world's copy in the run folder: the world file's own name, unless that
/// could be taken for one of the run's files or does not fit on a `config` line.
pub fn world_copy_name(world_path: &Path) -> String {
    match world_path.file_name().and_then(|n| n.to_str()) {
        Some(n) if !RUN_FILES.contains(&n) && !n.ends_with(".tmp") && !n.contains('#') && n.trim() == n => n.into(),
        _ => "world".into(),
    }
}

/// The run folder when `--out` is not given: `runs/WORLD-SEED` when the world's file stem is
/// the experiment's name (`worlds/maze.world`, maze: `runs/maze-1`), else
/// `runs/WORLD-EXPERIMENT-SEED`, so the name never says the same thing twice; a team of
/// `robots` > 1 has `-teamN` before the seed (`runs/maze-team3-1`), so it never takes the
/// folder of a lone robot's run with the same seed.
pub fn default_run_dir(world_path: &Path, experiment: Experiment, robots: usize, seed: u64) -> PathBuf {
    let stem = world_path.file_stem().map_or("world".into(), |s| s.to_string_lossy().into_owned());
    let mut name = if stem == experiment.name() { stem } else { format!("{stem}-{}", experiment.name()) };
    if robots > 1 {
        name.push_str(&format!("-team{robots}"));
    }
    PathBuf::from("runs").join(format!("{name}-{seed}"))
}

/// Everything that defines an evolution run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The world file, as given on the command line (for messages and `.net` provenance).
    pub world: String,
    /// The copy of the world file in the run folder, a file name relative to it; `None` in
    /// run folders from before the copy.
    pub world_copy: Option<String>,
    /// Which fitness.
    pub experiment: Experiment,
    /// The genetic algorithm.
    pub ga: GaParams,
    /// Generations to run.
    pub generations: u32,
    /// Step limit per evaluation (100 ms each).
    pub steps: u64,
    /// Episodes per evaluation.
    pub trials: u32,
    /// How each generation's champion is chosen (post-evaluation).
    pub champions: Champions,
    /// Hidden layer sizes (empty: inputs straight to outputs).
    pub hidden: Vec<usize>,
    /// Sigmoid steepness.
    pub steepness: f32,
    /// The kind of network evolved; in the file only when not the paper's feed-forward one
    /// (files without it are feed-forward runs).
    pub network: NetworkKind,
    /// What n is in the fitness average.
    pub normalize: Normalize,
    /// The run's seed.
    pub seed: u64,
    /// The robot, every setting of it (its full speed included); table paths absolute, so
    /// that they are found from any directory. In the file as the lines of its robot file
    /// ([`RobotSpec::to_text`]), each after `robot.` (`robot.body = khepera2`).
    pub robot: RobotSpec,
    /// Robots in the world: 1, or a homogeneous team evolved together. In the file only
    /// when more than 1 (files without it are runs of one robot).
    pub robots: usize,
    /// What the network reads. In the file only when not [`Inputs::Ir`] (files without it
    /// read the proximity sensors).
    pub inputs: Inputs,
    /// The lamp each robot carries when the flags gave one (`--robot-lamp`,
    /// `--robot-lamp-range`; the beam is the world's), replacing the world file's
    /// `robot-lamp`; `None`: the world's own. In the file only when some, its beam only
    /// when a tail light's.
    pub robot_lamp: Option<RobotLamp>,
    /// The copy of the robot file in the run folder (a file name relative to it), when the
    /// run's robot is described by one (`evolve --robot-file`): the file the run's command
    /// line names; the config's own `robot` is what the run reads back.
    pub robot_file: Option<String>,
    /// How far each episode's robot strays from the run's (in the file only when some).
    pub variation: Variation,
    /// Where the individuals are evaluated when not in the simulator: on the robot behind
    /// this port (`evolve --evaluate-on`). In the file only when some.
    pub evaluate_on: Option<OnRobot>,
    /// The copy of the network generation 0 was grown from (`evolve --init-network`), a
    /// file name relative to the run folder ([`INIT_NETWORK_COPY`]); `None`: random weights.
    /// In the file only when some.
    pub init_network: Option<String>,
}

/// A run whose individuals are evaluated on a robot, one after another, in real time
/// (`evolve --evaluate-on`): what it takes to go on with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OnRobot {
    /// The robot's serial port (or `tcp:HOST:PORT`), as given: `evolve --resume` goes on
    /// there unless given another.
    pub port: String,
    /// The control period, milliseconds: 100, the simulator's step, on a real robot; 0 (no
    /// waiting) makes sense only against a lockstep fake robot.
    pub period_ms: u64,
}

/// Why a config file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct ConfigError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

pub use super::limits::{InvalidRun, MAX_GENERATION_WEIGHTS, MAX_HIDDEN, MAX_POPULATION, MAX_TRIALS};

/// Whether `trials`, the post-evaluation episodes per start and champion
/// (`--champion-trials`), is 1 to [`MAX_TRIALS`]: the check of [`RunConfig::validate`] and of
/// Python's `yaks.post_evaluate`.
///
/// # Errors
/// It is not.
pub fn check_champion_trials(trials: u32) -> Result<(), InvalidRun> {
    if trials == 0 {
        return Err(InvalidRun::Zero);
    }
    InvalidRun::check_size("champion-trials", trials.into(), MAX_TRIALS.into())
}

impl RunConfig {
    /// Whether the settings make a run that fits in memory: the GA's parameters valid, its
    /// evaluations' ([`EvalConfig::validate`]), the champions' trial count 1 to
    /// [`MAX_TRIALS`], the population within [`MAX_POPULATION`] and a generation within
    /// [`MAX_GENERATION_WEIGHTS`]. Checked before anything is allocated or written.
    ///
    /// # Errors
    /// The first setting out of range, named by its `evolve` flag.
    pub fn validate(&self) -> Result<(), InvalidRun> {
        InvalidRun::check_size("population", self.ga.population as u64, MAX_POPULATION as u64)?;
        self.ga.validate()?;
        check_champion_trials(self.champions.trials)?;
        self.eval_config().validate()?;
        // Within these limits, no count overflows.
        let weights = self.network.weight_count(&self.layers()) as u64;
        if (self.ga.population as u64).saturating_mul(weights) > MAX_GENERATION_WEIGHTS {
            return Err(InvalidRun::TooManyWeights { population: self.ga.population, weights });
        }
        Ok(())
    }

    /// Layer sizes of the network: its inputs (8 sensors, or 16), the hidden layers, 2 motors.
    pub fn layers(&self) -> Vec<usize> {
        let mut l = vec![self.inputs.count()];
        l.extend(&self.hidden);
        l.push(2);
        l
    }

    /// The evaluation settings of the run.
    pub fn eval_config(&self) -> EvalConfig {
        let sim = self.robot.sim_config(false, self.variation);
        EvalConfig {
            experiment: self.experiment,
            steps: self.steps,
            trials: self.trials,
            normalize: self.normalize,
            layers: self.layers(),
            inputs: self.inputs,
            steepness: self.steepness,
            network: self.network,
            sim,
            robots: self.robots,
        }
    }

    /// Name the copy of the robot file `path`, which the run's robot was read from, in the
    /// run folder: the file's own name, unless that could be taken for one of the run's
    /// files or the world's copy.
    pub fn use_robot_file(&mut self, path: &Path) {
        let name = world_copy_name(path);
        let taken = name == "world" || self.world_copy.as_deref() == Some(name.as_str());
        self.robot_file = Some(if taken { "robot".into() } else { name });
    }

    /// The copy of the run's robot file to write into the run folder: its name and its text
    /// (every setting written out, and a comment naming `source`, the file it came from);
    /// `None` for a run without a robot file.
    pub fn robot_copy(&self, source: &Path) -> Option<(String, String)> {
        let name = self.robot_file.as_ref()?;
        Some((name.clone(), self.robot.to_text(&[format!("the robot of this run, from {}", source.display())])))
    }

    /// A network of the run (`best.net`, `last.net`) with its provenance: the run's world,
    /// experiment and seed, and the 1-based generation it was evaluated in.
    ///
    /// # Errors
    /// The genome does not fit the run's layers.
    pub fn net_file(&self, genome: &[f32], fitness: f64, generation: u32) -> Result<NetFile, NetworkError> {
        let network = self.eval_config().build_network(genome)?;
        let mut file = NetFile::new(network);
        file.inputs = self.inputs;
        file.provenance = Provenance {
            world: Some(self.world.clone()),
            experiment: Some(self.experiment),
            seed: Some(self.seed),
            generation: Some(u64::from(generation) + 1),
            fitness: Some(fitness),
            yaks_rs: Some(Provenance::this_version()),
        };
        Ok(file)
    }

    /// Whether `file`'s network can start this run (`evolve --init-network`): its kind,
    /// layers, inputs and steepness are the run's, so that its weights are a genome of the
    /// run and drive as they did. The run's shape comes from its flags, never from the file,
    /// so the defaults do not change with the file given.
    ///
    /// # Errors
    /// A message naming both shapes and the `evolve` flags that would make the run's the
    /// file's.
    pub fn check_start_network(&self, file: &NetFile) -> Result<(), String> {
        let net = &file.network;
        let layers = self.layers();
        let mut flags = Vec::new();
        if net.kind() != self.network {
            flags.push(format!("--network {}", net.kind()));
        }
        if file.inputs != self.inputs {
            flags.push(format!("--inputs {}", file.inputs));
        }
        let hidden = &net.layers()[1..net.layers().len() - 1];
        if hidden != self.hidden.as_slice() {
            let sizes = hidden.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
            flags.push(format!("--hidden {}", if sizes.is_empty() { "0".into() } else { sizes }));
        }
        if net.steepness() != self.steepness {
            flags.push(format!("--steepness {}", net.steepness()));
        }
        if flags.is_empty() && net.layers() == layers.as_slice() {
            return Ok(());
        }
        let shape = |kind: NetworkKind, layers: &[usize], inputs: Inputs, steepness: f32| {
            let layers = layers.iter().map(usize::to_string).collect::<Vec<_>>().join("-");
            format!("{kind} {layers} (inputs {inputs}, steepness {steepness})")
        };
        let theirs = shape(net.kind(), net.layers(), file.inputs, net.steepness());
        let ours = shape(self.network, &layers, self.inputs, self.steepness);
        let advice = if flags.is_empty() {
            // An input layer not the size of what the file says it reads, or not 2 outputs.
            "no flag makes it fit: a run's network has an input per reading and 2 outputs".to_string()
        } else {
            format!("give {} to evolve from it", flags.join(" "))
        };
        Err(format!("its network is {theirs}; this run's is {ours}: {advice}"))
    }

    /// Every `key = value` of the file but `world-copy` and the robot's, in file order; the
    /// keys are the `yaks-rs evolve` flags.
    fn fields(&self) -> Vec<(&'static str, String)> {
        let g = &self.ga;
        let hidden = self.hidden.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
        let mut fields = vec![
            ("world", self.world.clone()),
            ("experiment", self.experiment.name().to_string()),
            ("population", g.population.to_string()),
            ("generations", self.generations.to_string()),
            ("elites", g.elites.to_string()),
            ("crossover", g.crossover_prob.to_string()),
            ("mutation", g.mutation_prob.to_string()),
            ("mutation-rate", g.mutation_rate.to_string()),
            ("mutation-sigma", g.mutation_sigma.to_string()),
            ("init-range", g.init_range.to_string()),
            ("steps", self.steps.to_string()),
            ("trials", self.trials.to_string()),
            ("champions", self.champions.top.to_string()),
            ("champion-trials", self.champions.trials.to_string()),
            ("hidden", hidden),
            ("steepness", self.steepness.to_string()),
            ("normalize", self.normalize.name().to_string()),
            ("seed", self.seed.to_string()),
        ];
        if self.network.is_recurrent() {
            fields.push(("network", self.network.name().to_string()));
        }
        if self.robots > 1 {
            fields.push(("robots", self.robots.to_string()));
        }
        if self.inputs != Inputs::Ir {
            fields.push(("inputs", self.inputs.to_string()));
        }
        if let Some(lamp) = &self.robot_lamp {
            fields.push(("robot-lamp", lamp.intensity.to_string()));
            fields.push(("robot-lamp-range", lamp.range_mm.to_string()));
            if lamp.is_tail_light() {
                fields.push(("robot-lamp-beam", lamp.beam_deg.to_string()));
            }
        }
        if let Some(copy) = &self.robot_file {
            fields.push(("robot-file", copy.clone()));
        }
        if !self.variation.is_none() {
            fields.push(("variation", self.variation.to_string()));
        }
        if let Some(on) = &self.evaluate_on {
            fields.push(("evaluate-on", on.port.clone()));
            fields.push(("period-ms", on.period_ms.to_string()));
        }
        if let Some(copy) = &self.init_network {
            fields.push(("init-network", copy.clone()));
        }
        fields.push(("yaks-rs", env!("CARGO_PKG_VERSION").to_string()));
        fields
    }

    /// The `config` file's text: the run's settings, then the robot's lines.
    pub fn to_text(&self) -> String {
        let mut s = String::from("# yaks-rs evolve run configuration; `yaks-rs evolve --resume DIR` reads it\n");
        for (k, v) in self.fields() {
            let _ = writeln!(s, "{k} = {v}");
        }
        if let Some(copy) = &self.world_copy {
            let _ = writeln!(s, "world-copy = {copy}");
        }
        for line in self.robot.to_text(&[]).lines() {
            let (k, v) = line.split_once(' ').unwrap_or((line, ""));
            let _ = writeln!(s, "{ROBOT_PREFIX}{k} = {v}");
        }
        s
    }

    /// The `yaks-rs evolve` command that starts this run afresh from `world` into the folder
    /// `out`, shell-quoted: a run is a function of its configuration, so it redoes exactly the
    /// same generations. The robot is the copy of its robot file beside `world`, else the
    /// flags of the ideal robot it is (`--max-speed`, `--motor-noise`, `--robot`, `--ir`);
    /// the network it started from (`--init-network`), its copy beside `world` (a name the
    /// config holds absolute is taken as it is).
    pub fn command_line(&self, world: &str, out: &str) -> String {
        let mut words = vec!["yaks-rs".to_string(), "evolve".to_string(), shell_quote(world)];
        for (k, v) in self.fields() {
            match k {
                "world" | "yaks-rs" => {}
                "robot-file" | "init-network" => {
                    let copy = Path::new(world).parent().unwrap_or(Path::new("")).join(&v);
                    words.push(format!("--{k} {}", shell_quote(&copy.display().to_string())));
                }
                "hidden" if v.is_empty() => words.push("--hidden 0".into()),
                _ => words.push(format!("--{k} {}", shell_quote(&v))),
            }
            if k == "seed" && self.robot_file.is_none() {
                let r = &self.robot;
                words.push(format!("--max-speed {} --motor-noise {}", r.max_speed, r.motor_noise));
                words.push(format!("--robot {} --ir {}", model_name(r.model), r.ir.name()));
                if let IrSpec::Sampled { wall_table, cylinder_table } = &r.ir {
                    let quoted = |p: &Path| shell_quote(&p.display().to_string());
                    words.push(format!(
                        "--wall-table {} --cylinder-table {}",
                        quoted(wall_table),
                        quoted(cylinder_table)
                    ));
                }
            }
        }
        words.push(format!("--out {}", shell_quote(out)));
        words.join(" ")
    }

    /// Read a `config` file's text. The robot is its `robot.` lines, read as a robot file
    /// ([`RobotSpec::from_text`]); a config written before them names
    /// the ideal robot of `robot`, `motor-noise`, `max-speed` and `ir` (with `wall-table` and
    /// `cylinder-table`), or the copy of a robot file (`robot-file`), which `robot_copy` reads
    /// from the run folder given its name.
    ///
    /// # Errors
    /// The line at fault (0 for a missing key), or the copy's error.
    pub fn from_text(
        text: &str,
        robot_copy: impl FnOnce(&str) -> Result<RobotSpec, String>,
    ) -> Result<Self, ConfigError> {
        let mut pairs = std::collections::BTreeMap::new();
        // The robot's lines, in file order: (config line, robot file line).
        let mut robot_lines = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let (k, v) = line.split_once('=').ok_or_else(|| ConfigError {
                line: i + 1,
                message: format!("expected `key = value`, found `{line}`"),
            })?;
            match k.trim().strip_prefix(ROBOT_PREFIX) {
                Some(key) => robot_lines.push((i + 1, format!("{key} {}", v.trim()))),
                None => drop(pairs.insert(k.trim().to_string(), (i + 1, v.trim().to_string()))),
            }
        }
        let get = |k: &str| get(&pairs, k);
        let robot = if robot_lines.is_empty() {
            legacy_robot(&pairs, robot_copy)?
        } else {
            let text: String = robot_lines.iter().map(|(_, l)| format!("{l}\n")).collect();
            RobotSpec::from_text(&text, Path::new("")).map_err(|e| {
                let line = robot_lines.get(e.line.saturating_sub(1)).map_or(0, |(n, _)| *n);
                ConfigError { line, message: format!("the run's robot: {}", e.message) }
            })?
        };
        let (line, e) = get("experiment")?;
        let experiment = Experiment::from_name(e)
            .ok_or_else(|| ConfigError { line: *line, message: format!("unknown experiment `{e}`") })?;
        let (line, n) = get("normalize")?;
        let normalize = Normalize::from_name(n)
            .ok_or_else(|| ConfigError { line: *line, message: format!("unknown normalize `{n}`") })?;
        let (line, h) = get("hidden")?;
        let hidden = if h.is_empty() {
            Vec::new()
        } else {
            h.split(',')
                .map(|x| x.trim().parse::<usize>().ok().filter(|&n| n > 0))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| ConfigError { line: *line, message: format!("`hidden = {h}`: sizes like 4 or 6,4") })?
        };
        let ga = GaParams {
            population: num("population", get("population")?)?,
            elites: num("elites", get("elites")?)?,
            crossover_prob: num("crossover", get("crossover")?)?,
            mutation_prob: num("mutation", get("mutation")?)?,
            mutation_rate: num("mutation-rate", get("mutation-rate")?)?,
            mutation_sigma: num("mutation-sigma", get("mutation-sigma")?)?,
            init_range: num("init-range", get("init-range")?)?,
        };
        Ok(Self {
            world: get("world")?.1.clone(),
            world_copy: pairs.get("world-copy").map(|(_, v)| v.clone()),
            experiment,
            ga,
            generations: num("generations", get("generations")?)?,
            steps: num("steps", get("steps")?)?,
            trials: num("trials", get("trials")?)?,
            // Configs written before post-evaluation existed had none.
            champions: Champions {
                top: pairs.get("champions").map_or(Ok(Champions::NONE.top), |p| num("champions", p))?,
                trials: pairs
                    .get("champion-trials")
                    .map_or(Ok(Champions::NONE.trials), |p| num("champion-trials", p))?,
            },
            hidden,
            steepness: num("steepness", get("steepness")?)?,
            network: match pairs.get("network") {
                None => NetworkKind::Feedforward,
                Some((line, v)) => NetworkKind::from_name(v).ok_or_else(|| ConfigError {
                    line: *line,
                    message: format!("unknown network `{v}`; expected feedforward, elman or ctrnn"),
                })?,
            },
            normalize,
            seed: num("seed", get("seed")?)?,
            robot,
            robots: pairs.get("robots").map_or(Ok(1), |p| num("robots", p))?,
            inputs: match pairs.get("inputs") {
                None => Inputs::Ir,
                Some((line, v)) => Inputs::from_name(v)
                    .ok_or_else(|| ConfigError { line: *line, message: format!("unknown inputs `{v}`") })?,
            },
            robot_lamp: match pairs.get("robot-lamp") {
                None => None,
                Some(p) => Some(RobotLamp {
                    intensity: num("robot-lamp", p)?,
                    range_mm: num("robot-lamp-range", get("robot-lamp-range")?)?,
                    beam_deg: pairs
                        .get("robot-lamp-beam")
                        .map_or(Ok(ALL_AROUND_BEAM_DEG), |p| num("robot-lamp-beam", p))?,
                }),
            },
            robot_file: pairs.get("robot-file").map(|(_, v)| v.clone()),
            variation: match pairs.get("variation") {
                None => Variation::NONE,
                Some((line, v)) => Variation::parse(v).map_err(|message| ConfigError { line: *line, message })?,
            },
            evaluate_on: match pairs.get("evaluate-on") {
                None => None,
                Some((_, port)) => {
                    Some(OnRobot { port: port.clone(), period_ms: num("period-ms", get("period-ms")?)? })
                }
            },
            init_network: pairs.get("init-network").map(|(_, v)| v.clone()),
        })
    }
}

/// The key prefix of the robot's lines in a config: `robot.` and a robot file's setting.
const ROBOT_PREFIX: &str = "robot.";

/// A config's `key = value` pairs but the robot's lines: each value with its 1-based line.
type Pairs = std::collections::BTreeMap<String, (usize, String)>;

/// The value of `k`, with its line.
fn get<'a>(pairs: &'a Pairs, k: &str) -> Result<&'a (usize, String), ConfigError> {
    pairs.get(k).ok_or_else(|| ConfigError { line: 0, message: format!("missing `{k}`") })
}

/// The value of `k` on `line` read as a `T`.
fn num<T: std::str::FromStr>(k: &str, (line, v): &(usize, String)) -> Result<T, ConfigError> {
    v.parse().map_err(|_| ConfigError { line: *line, message: format!("`{k} = {v}`: not a valid value") })
}

/// The body's name, as flags, robot files and configs spell it.
fn model_name(model: Model) -> &'static str {
    match model {
        Model::KheperaII => "khepera2",
        Model::KheperaI => "khepera1",
    }
}

/// The robot of a config from before its `robot.` lines: the copy of its robot file
/// (`robot-file`, read by `robot_copy`), whose body and motor noise `robot` and
/// `motor-noise` repeat, else the ideal robot of `robot`, `motor-noise` and `ir` (none: the
/// geometric model; `sampled`: with `wall-table` and `cylinder-table`); full speed
/// `max-speed`.
fn legacy_robot(
    pairs: &Pairs,
    robot_copy: impl FnOnce(&str) -> Result<RobotSpec, String>,
) -> Result<RobotSpec, ConfigError> {
    let (robot_line, r) = get(pairs, "robot")?;
    let model = match r.as_str() {
        "khepera2" => Model::KheperaII,
        "khepera1" => Model::KheperaI,
        _ => return Err(ConfigError { line: *robot_line, message: format!("unknown robot `{r}`") }),
    };
    let motor_noise: f64 = num("motor-noise", get(pairs, "motor-noise")?)?;
    let max_speed = num("max-speed", get(pairs, "max-speed")?)?;
    let mut spec = match pairs.get("robot-file") {
        Some((line, name)) => {
            let spec = robot_copy(name).map_err(|message| ConfigError { line: *line, message })?;
            if spec.model != model || spec.motor_noise != motor_noise {
                return Err(ConfigError {
                    line: *line,
                    message: format!("{name} describes another robot than the config's `robot` and `motor-noise`"),
                });
            }
            spec
        }
        None => {
            let spec = RobotSpec { motor_noise, ..RobotSpec::for_model(model) };
            match pairs.get("ir").map(|(l, v)| (*l, v.as_str())) {
                None | Some((_, "geometric")) => spec,
                Some((_, "sampled")) => spec.with_sampled_ir(
                    get(pairs, "wall-table")?.1.clone().into(),
                    get(pairs, "cylinder-table")?.1.clone().into(),
                ),
                Some((line, other)) => {
                    return Err(ConfigError { line, message: format!("unknown ir model `{other}`") });
                }
            }
        }
    };
    spec.max_speed = max_speed;
    spec.validate().map_err(|e| ConfigError { line: *robot_line, message: e.to_string() })?;
    Ok(spec)
}

/// `s` as one word for a POSIX shell: as it is when it is plainly safe, else in single quotes.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./,:=+@%".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> RunConfig {
        RunConfig {
            world: "worlds/maze.world".into(),
            world_copy: Some("maze.world".into()),
            experiment: Experiment::Maze,
            ga: GaParams { mutation_sigma: 0.25, ..GaParams::default() },
            generations: 150,
            steps: 200,
            trials: 3,
            champions: Champions { top: 4, trials: 3 },
            hidden: vec![6, 4],
            steepness: 1.5,
            network: NetworkKind::Feedforward,
            normalize: Normalize::Max,
            seed: 42,
            robot: RobotSpec { max_speed: 12, ..RobotSpec::khepera2() },
            robots: 1,
            inputs: Inputs::Ir,
            robot_lamp: None,
            robot_file: None,
            variation: Variation::NONE,
            evaluate_on: None,
            init_network: None,
        }
    }

    #[test]
    fn sizes_are_checked_against_their_limits() {
        assert_eq!(config().validate(), Ok(()));
        let too_large = |flag, value, limit| Err(InvalidRun::TooLarge { flag, value, limit });
        let big = RunConfig { ga: GaParams { population: MAX_POPULATION + 1, ..GaParams::default() }, ..config() };
        assert_eq!(big.validate(), too_large("population", 100_001, 100_000));
        assert_eq!(
            RunConfig { hidden: vec![MAX_HIDDEN + 1], ..config() }.validate(),
            too_large("hidden", 100_001, 100_000)
        );
        assert_eq!(RunConfig { trials: 10_001, ..config() }.validate(), too_large("trials", 10_001, 10_000));
        let c = RunConfig { champions: Champions { top: 4, trials: 10_001 }, ..config() };
        assert_eq!(c.validate(), too_large("champion-trials", 10_001, 10_000));
        // 150 networks of 9 × 50000 + 50001 × 2 weights: 82.5 million weights.
        let wide = RunConfig { hidden: vec![50_000], ..config() };
        assert_eq!(wide.validate(), Err(InvalidRun::TooManyWeights { population: 150, weights: 550_002 }));
        assert_eq!(RunConfig { steps: 0, ..config() }.validate(), Err(InvalidRun::Zero));
        assert_eq!(RunConfig { steepness: 0.0, ..config() }.validate(), Err(InvalidRun::Steepness(0.0)));
    }

    /// A config's text read back, for a config whose robot is in its text.
    fn read(text: &str) -> Result<RunConfig, ConfigError> {
        RunConfig::from_text(text, |name| Err(format!("no copy {name}")))
    }

    #[test]
    fn text_round_trips() {
        let c = config();
        assert_eq!(read(&c.to_text()), Ok(c.clone()));
        let robot = RobotSpec { max_speed: 12, ..RobotSpec::khepera1() }
            .with_sampled_ir("/w.sample".into(), "/c.sample".into());
        let sampled = RunConfig { robot, hidden: vec![], world_copy: None, ..c };
        let text = sampled.to_text();
        assert!(text.contains("\nrobot.ir = sampled /w.sample /c.sample\n"), "{text}");
        assert_eq!(read(&text), Ok(sampled));
        let team = RunConfig { robots: 3, ..config() };
        assert!(team.to_text().contains("robots = 3\n") && !config().to_text().contains("robots"));
        assert_eq!(read(&team.to_text()), Ok(team.clone()));
        let lamp = RobotLamp { range_mm: 800.0, ..RobotLamp::new(0.5) };
        let lit = RunConfig { robot_lamp: Some(lamp), ..config() };
        assert!(!lit.to_text().contains("beam"), "{}", lit.to_text());
        assert_eq!(read(&lit.to_text()), Ok(lit));
        let tail = RunConfig { robot_lamp: Some(RobotLamp { beam_deg: 60.0, ..lamp }), ..config() };
        assert!(tail.to_text().contains("robot-lamp-range = 800\nrobot-lamp-beam = 60\n"), "{}", tail.to_text());
        assert_eq!(read(&tail.to_text()), Ok(tail));
        assert!(team.command_line("w", "o").contains(" --robots 3 "));
        let ctrnn = RunConfig { network: NetworkKind::Ctrnn, ..config() };
        assert!(ctrnn.to_text().contains("\nnetwork = ctrnn\n") && !config().to_text().contains("network"));
        assert_eq!(read(&ctrnn.to_text()), Ok(ctrnn.clone()));
        assert!(ctrnn.command_line("w", "o").contains(" --network ctrnn "));
        let e = read(&ctrnn.to_text().replace("= ctrnn", "= lstm")).expect_err("unknown kind");
        assert!(e.message.contains("unknown network `lstm`"), "{e}");
        assert_eq!(config().layers(), [8, 6, 4, 2]);
        let mut odd = RobotSpec::khepera2();
        odd.sensors.offset_raw[2] = 40.5;
        odd.motors.gain = [1.0, 0.93];
        let real =
            RunConfig { robot_file: Some("mine.robot".into()), robot: odd, variation: Variation::TYPICAL, ..config() };
        let text = real.to_text();
        assert!(text.contains("robot-file = mine.robot\n") && text.contains("variation = gain=0.15,"), "{text}");
        assert!(text.contains("\nrobot.wheel-gain = 1 0.93\n"), "{text}");
        assert_eq!(read(&text), Ok(real.clone()));
        assert!(real.command_line("w", "o").contains(" --robot-file mine.robot --variation gain=0.15,"));
        let on_robot =
            RunConfig { evaluate_on: Some(OnRobot { port: "tcp:127.0.0.1:4000".into(), period_ms: 100 }), ..config() };
        let text = on_robot.to_text();
        assert!(text.contains("evaluate-on = tcp:127.0.0.1:4000\nperiod-ms = 100\n"), "{text}");
        assert_eq!(read(&text), Ok(on_robot.clone()));
        assert!(on_robot.command_line("w", "o").contains(" --evaluate-on tcp:127.0.0.1:4000 --period-ms 100 "));
        assert!(!config().to_text().contains("evaluate-on"));
        let grown = RunConfig { init_network: Some(INIT_NETWORK_COPY.into()), ..config() };
        assert!(
            grown.to_text().contains("\ninit-network = init.net\n") && !config().to_text().contains("init-network")
        );
        assert_eq!(read(&grown.to_text()), Ok(grown.clone()));
        assert!(grown.command_line("run/maze.world", "o").contains(" --init-network run/init.net "));
    }

    #[test]
    fn errors_name_the_line() {
        let text = config().to_text().replace("trials = 3", "trials = three");
        let e = read(&text).expect_err("bad");
        assert!(e.message.contains("trials") && e.line > 1, "{e}");
        assert!(read("world = x\n").is_err());
        let text = config().to_text().replace("robot.max-speed = 12", "robot.max-speed = 200");
        let e = read(&text).expect_err("bad");
        assert_eq!(text.lines().nth(e.line - 1), Some("robot.max-speed = 200"), "{e}");
        assert!(e.message.contains("1 to 127"), "{e}");
    }

    /// The settings of a config before its `robot.` lines, as `evolve` wrote them.
    fn legacy_text(robot: &str) -> String {
        let text = config().to_text();
        let head: String = text.lines().filter(|l| !l.starts_with("robot.")).map(|l| format!("{l}\n")).collect();
        format!("{head}max-speed = 12\nmotor-noise = 0.03\n{robot}")
    }

    #[test]
    fn configs_from_before_the_robot_lines_read_as_the_robot_they_named() {
        let k2 = RobotSpec { max_speed: 12, motor_noise: 0.03, ..RobotSpec::khepera2() };
        // Before the `ir` key, the geometric model.
        assert_eq!(read(&legacy_text("robot = khepera2\n")).map(|c| c.robot), Ok(k2.clone()));
        let sampled =
            legacy_text("robot = khepera2\nir = sampled\nwall-table = /t/w.sample\ncylinder-table = /t/c.sample\n");
        let expected = k2.clone().with_sampled_ir("/t/w.sample".into(), "/t/c.sample".into());
        assert_eq!(read(&sampled).map(|c| c.robot), Ok(expected));
        // A robot file's run: its copy is the robot, full speed the config's.
        let mut odd = RobotSpec { motor_noise: 0.03, max_speed: 8, ..RobotSpec::khepera2() };
        odd.sensors.gain[1] = 1.1;
        let text = legacy_text("robot = khepera2\nir = geometric\nrobot-file = odd.robot\n");
        let c = RunConfig::from_text(&text, |name| {
            assert_eq!(name, "odd.robot");
            Ok(odd.clone())
        })
        .expect("reads");
        assert_eq!((c.robot, c.robot_file.as_deref()), (RobotSpec { max_speed: 12, ..odd.clone() }, Some("odd.robot")));
        let e = RunConfig::from_text(&text.replace("khepera2", "khepera1"), |_| Ok(odd.clone())).expect_err("another");
        assert!(e.message.contains("another robot"), "{e}");
        let e = read(&text).expect_err("no copy");
        assert_eq!((e.line, e.message.as_str()), (text.lines().count(), "no copy odd.robot"));
        let e = read(&legacy_text("robot = khepera2\nir = bent\n")).expect_err("bad");
        assert!(e.message.contains("unknown ir model `bent`"), "{e}");
    }

    #[test]
    fn the_command_line_names_every_setting() {
        let c = RunConfig { hidden: vec![], ..config() };
        let line = c.command_line("runs/my run/maze.world", "runs/maze-42-again");
        assert!(
            line.starts_with("yaks-rs evolve 'runs/my run/maze.world' --experiment maze --population 150 "),
            "{line}"
        );
        for flag in ["--mutation-sigma 0.25", "--champions 4", "--hidden 0", "--robot khepera2", "--ir geometric"] {
            assert!(line.contains(flag), "{flag} in {line}");
        }
        assert!(
            line.ends_with(
                " --seed 42 --max-speed 12 --motor-noise 0.05 --robot khepera2 --ir geometric --out runs/maze-42-again"
            ),
            "{line}"
        );
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
    }
}
