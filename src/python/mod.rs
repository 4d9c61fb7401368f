//! The Python module `yaks._yaks` (wrapped by `python/yaks/`): worlds, the simulator, `.net`
//! networks, batch evaluation and stepwise evolution, each a thin layer over the library so that Python gets
//! exactly the CLI's numbers. Errors become Python exceptions carrying the CLI's message.

mod batch;
mod evaluate;
mod evolution;
mod khepera;
mod network;
mod simulator;
mod world;

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::evolve::fitness::Experiment;
use crate::robot::MAX_SPEED_LIMIT;
use crate::sim::sensor::{GeometricIr, SampledIr, SensorModel};
use crate::sim::{Model, SimConfig};
use crate::world::World;

/// The native module; `python/yaks/__init__.py` re-exports it.
#[pymodule]
fn _yaks(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WorldError", m.py().get_type::<world::WorldError>())?;
    m.add("NetError", m.py().get_type::<network::NetError>())?;
    m.add_class::<world::PyWorld>()?;
    m.add_class::<simulator::Simulator>()?;
    m.add_class::<network::PyNetwork>()?;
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

/// A team size as `evolve --robots` takes it: 1 up to [`crate::sim::swarm::MAX_ROBOTS`].
fn check_robots(robots: usize) -> PyResult<()> {
    use crate::sim::swarm::MAX_ROBOTS;
    if (1..=MAX_ROBOTS).contains(&robots) {
        Ok(())
    } else {
        Err(value_error(format!("robots must be 1..={MAX_ROBOTS}, not {robots}")))
    }
}

/// A bad argument, as a `ValueError`.
fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The simulated robot as the CLI's `--robot`, `--ir`, `--wall-table`, `--cylinder-table`,
/// `--max-speed` and `--motor-noise` give it (same names, same defaults, same checks).
struct Hardware {
    config: SimConfig,
    ir: Box<dyn SensorModel>,
}

impl Hardware {
    fn new(
        robot: &str,
        ir: &str,
        wall_table: Option<PathBuf>,
        cylinder_table: Option<PathBuf>,
        max_speed: i32,
        motor_noise: f64,
    ) -> PyResult<Self> {
        let model = match robot {
            "khepera2" => Model::KheperaII,
            "khepera1" => Model::KheperaI,
            other => return Err(value_error(format!("robot must be \"khepera2\" or \"khepera1\", not {other:?}"))),
        };
        if !(1..=MAX_SPEED_LIMIT).contains(&max_speed) {
            return Err(value_error(format!("max_speed must be in 1..={MAX_SPEED_LIMIT}, not {max_speed}")));
        }
        if !(0.0..1.0).contains(&motor_noise) {
            return Err(value_error(format!("motor_noise must be in [0, 1), not {motor_noise}")));
        }
        let ir: Box<dyn SensorModel> = match (ir, wall_table, cylinder_table) {
            ("geometric", _, _) => Box::new(GeometricIr::for_model(model)),
            ("sampled", Some(wall), Some(cylinder)) => {
                Box::new(SampledIr::load(wall, cylinder).map_err(|e| value_error(format!("error: {e}")))?)
            }
            ("sampled", _, _) => return Err(value_error("ir=\"sampled\" needs wall_table and cylinder_table")),
            (other, _, _) => {
                return Err(value_error(format!("ir must be \"geometric\" or \"sampled\", not {other:?}")));
            }
        };
        Ok(Self { config: SimConfig { model, max_speed, motor_noise, ..SimConfig::default() }, ir })
    }
}

/// The experiment named, else the CLI's default for the world: maze if it has zones.
fn experiment(name: Option<&str>, world: &World) -> PyResult<Experiment> {
    match name {
        Some(n) => Experiment::from_name(n)
            .ok_or_else(|| value_error(format!("experiment must be \"avoid-walls\" or \"maze\", not {n:?}"))),
        None if world.zones.is_empty() => Ok(Experiment::AvoidWalls),
        None => Ok(Experiment::Maze),
    }
}
