//! `yaks.Robot`: one simulated Khepera, every setting of it ([`RobotSpec`]), as a value
//! Python can hold, compare, pickle (as its robot file's text) and hand to the simulating
//! functions as `robot=`: what `Evolution.robot` and a run's evaluation options give, so
//! that a resumed run's robot reaches `yaks.evaluate` as the typed robot its `config` holds.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::PyType;

use super::{RobotArgs, RobotKeyword, value_error};
use crate::sim::{IrSpec, RobotSpec};

/// A simulated Khepera: its body, IR model (and tables), noise, sensor units, motors and full
/// speed. `yaks.Robot(**keywords)` is the robot those keywords of `yaks.Simulator` describe
/// (`robot_file`, or `robot`, `ir`, the tables, `motor_noise`; `max_speed`), with the same
/// defaults and rules; `Robot.from_text` reads a robot file's text. Equal robots simulate
/// alike.
#[pyclass(name = "Robot", module = "yaks", frozen, eq, from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyRobot {
    pub(super) spec: RobotSpec,
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(signature = (*, robot_file=None, robot=None, ir=None, wall_table=None, cylinder_table=None,
        max_speed=None, motor_noise=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot_file: Option<PathBuf>,
        robot: Option<String>,
        ir: Option<&str>,
        wall_table: Option<PathBuf>,
        cylinder_table: Option<PathBuf>,
        max_speed: Option<i128>,
        motor_noise: Option<f64>,
    ) -> PyResult<Self> {
        let robot = robot.map(RobotKeyword::Name);
        let args =
            RobotArgs { robot_file, robot, ir, wall_table, cylinder_table, max_speed, motor_noise, variation: None };
        Ok(Self { spec: args.spec()? })
    }

    /// The robot of a robot file's text (relative table paths are taken from the current
    /// directory); an error names the line and column.
    #[classmethod]
    fn from_text(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        RobotSpec::from_text(text, Path::new("")).map(|spec| Self { spec }).map_err(|e| value_error(e.to_string()))
    }

    /// The robot file's text: every setting, one a line (`yaks-rs --robot-file` reads it).
    fn to_text(&self) -> String {
        self.spec.to_text(&[])
    }

    /// The IR model: "geometric" or "sampled".
    #[getter]
    fn ir(&self) -> &'static str {
        self.spec.ir.name()
    }

    /// The sampled model's (wall table, cylinder table) files; None for the geometric model.
    #[getter]
    fn tables(&self) -> Option<(PathBuf, PathBuf)> {
        match &self.spec.ir {
            IrSpec::Sampled { wall_table, cylinder_table } => Some((wall_table.clone(), cylinder_table.clone())),
            IrSpec::Geometric(_) => None,
        }
    }

    /// Full speed, pulse units: what a controller's 0.5 becomes.
    #[getter]
    fn max_speed(&self) -> i32 {
        self.spec.max_speed
    }

    /// Pickled as its text, so that it travels to other processes (Ray workers).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().getattr("from_text")?, (slf.get().to_text(),)))
    }

    fn __repr__(&self) -> String {
        format!("yaks.Robot.from_text({:?})", self.to_text())
    }
}
