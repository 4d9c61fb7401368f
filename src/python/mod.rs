//! The Python module `yaks._yaks` (wrapped by `python/yaks/`): worlds, the simulator, `.net`
//! networks, batch evaluation and stepwise evolution, each a thin layer over the library so that Python gets
//! exactly the CLI's numbers. Errors become Python exceptions carrying the CLI's message.

mod batch;
mod evaluate;
mod evolution;
mod khepera;
mod network;
mod robot;
mod simulator;
mod world;

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::controller::Inputs;
use crate::evolve::fitness::Experiment;
use crate::robot::{MaxSpeedError, check_max_speed};
use crate::sim::sensor::SensorModel;
use crate::sim::spec::{DEFAULT_MOTOR_NOISE, validate_motor_noise};
use crate::sim::{Model, RobotSpec, SimConfig, Variation};
use crate::whole::Whole;
use crate::world::limits::robot_lamp_with;
use crate::world::{RobotLamp, World};

/// The native module; `python/yaks/__init__.py` re-exports it.
#[pymodule]
fn _yaks(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WorldError", m.py().get_type::<world::WorldError>())?;
    m.add("NetError", m.py().get_type::<network::NetError>())?;
    m.add_class::<world::PyWorld>()?;
    m.add_class::<simulator::Simulator>()?;
    m.add_class::<network::PyNetwork>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::post_evaluate, m)?)?;
    m.add_class::<evolution::Evolution>()?;
    m.add_class::<batch::BatchSimulator>()?;
    m.add("KheperaError", m.py().get_type::<khepera::KheperaError>())?;
    m.add_class::<khepera::KheperaDriver>()?;
    m.add_function(wrap_pyfunction!(batch::step_reward, m)?)?;
    m.add_function(wrap_pyfunction!(evolution::default_run_folder, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// A team size as `evolve --robots` takes it ([`crate::sim::team::check_robots`]), refused
/// as the CLI refuses the flag's value.
fn check_robots(robots: usize) -> PyResult<usize> {
    crate::sim::team::check_robots(robots).map_err(|e| invalid_value("robots", robots, e))
}

/// A refused keyword's value, worded as the CLI words a refused flag's value:
/// `invalid value 'VALUE' for 'NAME': WHY`.
fn invalid_value(name: &str, value: impl std::fmt::Display, why: impl std::fmt::Display) -> PyErr {
    value_error(format!("invalid value '{value}' for '{name}': {why}"))
}

/// A whole-number keyword as the Rust type the CLI parses its flag into ([`crate::whole`]):
/// any Python int is taken in, so that one out of the type's range (a negative count, say) is
/// a `ValueError` that says what is allowed, in the CLI's words, not PyO3's `OverflowError`.
fn whole<T: Whole>(name: &str, value: i128) -> PyResult<T> {
    crate::whole::whole(value).map_err(|e| invalid_value(name, value, e))
}

/// The `max_speed` keyword checked as `--max-speed` is ([`check_max_speed`]).
fn max_speed(value: i128) -> PyResult<i32> {
    i32::try_from(value)
        .map_err(|_| MaxSpeedError(value))
        .and_then(check_max_speed)
        .map_err(|e| invalid_value("max_speed", value, e))
}

/// [`whole`] of an optional keyword.
fn whole_opt<T: Whole>(name: &str, value: Option<i128>) -> PyResult<Option<T>> {
    value.map(|v| whole(name, v)).transpose()
}

/// What `__reduce__` returns for pickling: the callable that makes the object again, and its
/// arguments.
type Reduced<'py, Args> = PyResult<(Bound<'py, PyAny>, Args)>;

/// What `__getnewargs_ex__` returns for pickling: the constructor's positional arguments and
/// its keywords.
type NewArgs<'py, Args> = PyResult<(Args, Bound<'py, pyo3::types::PyDict>)>;

/// A bad argument, as a `ValueError`.
fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The simulated robot as the CLI's `--robot-file`, or `--robot`, `--ir`, `--wall-table`,
/// `--cylinder-table`, `--motor-noise`, and `--max-speed` give it, strayed from each episode
/// as `--variation` says (same names, same defaults, same checks, the same messages): one
/// [`RobotSpec`], its simulator settings and IR model.
struct Hardware {
    spec: RobotSpec,
    config: SimConfig,
    ir: Box<dyn SensorModel>,
}

/// The `robot` keyword: a Khepera's name, or a whole robot.
#[derive(FromPyObject)]
enum RobotKeyword {
    /// A `yaks.Robot`: every setting (a run's, as `Evolution` gives it).
    Described(robot::PyRobot),
    /// "khepera2" or "khepera1": the ideal robot of the other keywords.
    Name(String),
}

/// The robot keywords every simulating function takes, as given (None: not given).
#[derive(Default)]
struct RobotArgs<'a> {
    robot_file: Option<PathBuf>,
    robot: Option<RobotKeyword>,
    ir: Option<&'a str>,
    wall_table: Option<PathBuf>,
    cylinder_table: Option<PathBuf>,
    max_speed: Option<i128>,
    motor_noise: Option<f64>,
    variation: Option<&'a str>,
}

impl RobotArgs<'_> {
    /// The robot these keywords describe: the robot file's, or the `yaks.Robot` given as
    /// `robot` (which the keywords of the robot itself may not be given with, as
    /// `--robot-file` may not with their flags), else the ideal robot of `robot`, `ir` and
    /// `motor_noise` (defaults "khepera2", "geometric", 0.05); full speed `max_speed`, else
    /// the robot file's or `yaks.Robot`'s, else 10.
    fn spec(&self) -> PyResult<RobotSpec> {
        let mut spec = match (&self.robot_file, &self.robot) {
            (Some(_), Some(_)) => return Err(value_error("the argument 'robot_file' cannot be used with 'robot'")),
            (Some(path), None) => {
                self.alone("robot_file")?;
                RobotSpec::load(path).map_err(|e| value_error(e.to_string()))?
            }
            (None, Some(RobotKeyword::Described(robot))) => {
                self.alone("robot")?;
                robot.spec.clone()
            }
            (None, _) => self.flags_spec()?,
        };
        if let Some(m) = self.max_speed {
            spec.max_speed = max_speed(m)?;
        }
        Ok(spec)
    }

    /// Refuses the keywords of the robot itself with `what`, which describes it whole.
    fn alone(&self, what: &str) -> PyResult<()> {
        let given = [
            ("motor_noise", self.motor_noise.is_some()),
            ("ir", self.ir.is_some()),
            ("wall_table", self.wall_table.is_some()),
            ("cylinder_table", self.cylinder_table.is_some()),
        ];
        match given.iter().find(|(_, given)| *given) {
            Some((name, _)) => Err(value_error(format!("the argument '{what}' cannot be used with '{name}'"))),
            None => Ok(()),
        }
    }

    /// The ideal robot of the keywords `robot`, `ir` and `motor_noise`.
    fn flags_spec(&self) -> PyResult<RobotSpec> {
        let name = match &self.robot {
            Some(RobotKeyword::Name(name)) => name.as_str(),
            _ => "khepera2",
        };
        let model = match name {
            "khepera2" => Model::KheperaII,
            "khepera1" => Model::KheperaI,
            other => return Err(value_error(format!("robot must be \"khepera2\" or \"khepera1\", not {other:?}"))),
        };
        let motor_noise = self.motor_noise.unwrap_or(DEFAULT_MOTOR_NOISE);
        validate_motor_noise(motor_noise).map_err(|e| value_error(format!("motor_noise: {e}")))?;
        let spec = RobotSpec { motor_noise, ..RobotSpec::for_model(model) };
        Ok(match (self.ir.unwrap_or("geometric"), &self.wall_table, &self.cylinder_table) {
            ("geometric", _, _) => spec,
            ("sampled", Some(wall), Some(cylinder)) => spec.with_sampled_ir(wall.clone(), cylinder.clone()),
            ("sampled", _, _) => return Err(value_error("ir=\"sampled\" needs wall_table and cylinder_table")),
            (other, _, _) => {
                return Err(value_error(format!("ir must be \"geometric\" or \"sampled\", not {other:?}")));
            }
        })
    }

    /// The spread of each episode's robot: `variation` as `--variation` reads it (None:
    /// "none"), refused with the CLI's message.
    fn variation(&self) -> PyResult<Variation> {
        let text = self.variation.unwrap_or("none");
        Variation::parse(text)
            .map_err(|message| value_error(format!("invalid value '{text}' for 'variation': {message}")))
    }

    /// The robot, its simulator settings (with the variation) and its IR model.
    fn hardware(&self) -> PyResult<Hardware> {
        Hardware::of(self.spec()?, self.variation()?)
    }
}

impl Hardware {
    /// `spec`'s simulator settings (each episode's robot drawn by `variation`) and IR model;
    /// a table that cannot be read is an error.
    fn of(spec: RobotSpec, variation: Variation) -> PyResult<Self> {
        let ir = spec.sensor_model().map_err(|e| value_error(e.to_string()))?;
        Ok(Self { config: spec.sim_config(false, variation), ir, spec })
    }
}

/// The experiment named, else the CLI's default for the world (`World::intended_experiment`).
fn experiment(name: Option<&str>, world: &World) -> PyResult<Experiment> {
    match name {
        Some(n) => Experiment::from_name(n).ok_or_else(|| value_error(unknown_experiment(n))),
        None => Ok(world.intended_experiment()),
    }
}

/// The message of an experiment name that is none of [`Experiment::ALL`]'s.
fn unknown_experiment(name: &str) -> String {
    let names: Vec<String> = Experiment::ALL.iter().map(|e| format!("{:?}", e.name())).collect();
    format!("experiment must be one of {}, not {name:?}", names.join(", "))
}

/// What a network reads and the lamp every robot carries, as `yaks.evaluate`,
/// `yaks.post_evaluate` and `yaks.Evolution` take them (`evolve --inputs`, `--robot-lamp`,
/// `--robot-lamp-range`).
#[derive(Debug, Clone, Copy)]
struct Senses<'a> {
    inputs: Option<&'a str>,
    robot_lamp: Option<f64>,
    robot_lamp_range: Option<f64>,
}

impl Senses<'_> {
    /// The inputs named, else the experiment's default (as `evolve --inputs`).
    fn inputs(&self, experiment: Experiment) -> PyResult<Inputs> {
        match self.inputs {
            None => Ok(experiment.defaults().inputs),
            Some(name) => Inputs::from_name(name)
                .ok_or_else(|| value_error(format!("inputs must be \"ir\", \"light\" or \"both\", not {name:?}"))),
        }
    }

    /// The lamp the keywords give for `world` (None: the world's own).
    fn robot_lamp(&self, world: &World) -> PyResult<Option<RobotLamp>> {
        robot_lamp_with(world, self.robot_lamp, self.robot_lamp_range)
            .map_err(|e| value_error(format!("robot_lamp: {e}")))
    }
}
