//! `yaks._yaks.KheperaDriver`: the real-robot driver of `yaks-rs drive` ([`KheperaRobot`]:
//! drain and handshake at open, retries of idempotent commands, bounded `D,0,0` at close and
//! on drop) for `yaks.Khepera`, which adds the context manager and the stop at interpreter exit.

use std::time::Duration;

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::network::PyNetwork;
use super::{value_error, whole};
use crate::controller::control_step;
use crate::khepera::driver::{DriverConfig, DriverError, KheperaRobot};
use crate::khepera::protocol::{BAUD_RATES, LedAction, StopBits};
use crate::robot::{Robot, check_speeds, normalise};

create_exception!(
    yaks,
    KheperaError,
    PyException,
    "The robot or its link failed: `str(e)` is `yaks-rs drive`'s report (no answer, a late \
     robot and the margin it needs, a closed port...)."
);

fn driver_error(e: DriverError) -> PyErr {
    KheperaError::new_err(e.to_string())
}

/// A Khepera on a serial port (or `tcp:HOST:PORT`, a fake robot's TCP side), through the
/// driver of `yaks-rs drive`. Use it through `yaks.Khepera`. It belongs to the thread that
/// opened it (a serial link is not shared).
#[pyclass(module = "yaks._yaks", unsendable)]
pub struct KheperaDriver {
    robot: Option<KheperaRobot>,
    port: String,
}

impl KheperaDriver {
    fn robot(&mut self) -> PyResult<&mut KheperaRobot> {
        let port = &self.port;
        self.robot.as_mut().ok_or_else(|| KheperaError::new_err(format!("{port}: the robot is closed")))
    }
}

#[pymethods]
impl KheperaDriver {
    /// Open `port`, drain it and handshake (`B`), with `drive`'s flags and defaults: `baud`,
    /// `one_stop_bit`, `max_speed` (the pulse units speed 0.5 becomes), `reply_margin_ms`,
    /// `retries`, `period_ms` (the control period `wait` keeps; 0: no waiting).
    #[new]
    #[pyo3(signature = (port, *, baud=38400, one_stop_bit=false, max_speed=10, reply_margin_ms=100, retries=3,
        period_ms=100))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        port: String,
        baud: i128,
        one_stop_bit: bool,
        max_speed: i128,
        reply_margin_ms: i128,
        retries: i128,
        period_ms: i128,
    ) -> PyResult<Self> {
        let (baud, retries): (u32, u32) = (whole("baud", baud)?, whole("retries", retries)?);
        let (reply_margin_ms, period_ms): (u64, u64) =
            (whole("reply_margin_ms", reply_margin_ms)?, whole("period_ms", period_ms)?);
        if !BAUD_RATES.contains(&baud) {
            return Err(value_error(format!("baud must be one of {BAUD_RATES:?}, not {baud}")));
        }
        let max_speed = super::max_speed(max_speed)?;
        let config = DriverConfig {
            baud,
            stop_bits: if one_stop_bit { StopBits::One } else { StopBits::Two },
            reply_margin: Duration::from_millis(reply_margin_ms),
            drain_quiet: Duration::from_millis(reply_margin_ms.max(20)),
            retries,
            max_speed,
            period: Duration::from_millis(period_ms),
            ..DriverConfig::default()
        };
        let robot = py.detach(|| KheperaRobot::open(&port, config)).map_err(driver_error)?;
        Ok(Self { robot: Some(robot), port })
    }

    /// The port, as given.
    #[getter]
    fn port(&self) -> &str {
        &self.port
    }

    /// Whether the robot is open.
    #[getter]
    fn is_open(&self) -> bool {
        self.robot.is_some()
    }

    /// (BIOS version, protocol version) from the handshake.
    #[getter]
    fn version(&mut self) -> PyResult<(String, String)> {
        let (bios, protocol) = self.robot()?.version();
        Ok((bios.to_string(), protocol.to_string()))
    }

    /// Whether the motors may be turning (a motion command was sent, no `D,0,0` acknowledged).
    #[getter]
    fn may_be_moving(&mut self) -> PyResult<bool> {
        Ok(self.robot()?.may_be_moving())
    }

    /// The link's counters (commands, retries, timeouts, damaged, foreign, refused,
    /// backlogs, late, drained_bytes).
    #[getter]
    fn stats<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.robot()?.stats();
        let d = PyDict::new(py);
        for (k, v) in [
            ("commands", s.commands),
            ("retries", s.retries),
            ("timeouts", s.timeouts),
            ("damaged", s.damaged),
            ("foreign", s.foreign),
            ("refused", s.refused),
            ("backlogs", s.backlogs),
            ("late", s.late),
            ("drained_bytes", s.drained_bytes),
        ] {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// `N`: the 8 proximity readings, raw 0..=1023 (uint16, shape (8,)).
    fn proximity_raw<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u16>>> {
        let robot = self.robot()?;
        py.detach(|| robot.proximity_raw()).map(|r| PyArray1::from_slice(py, &r)).map_err(driver_error)
    }

    /// `N`: the 8 proximity readings normalised to [0, 1], what a network sees (float32,
    /// shape (8,)).
    fn readings<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let robot = self.robot()?;
        py.detach(|| robot.proximity_raw()).map(|r| PyArray1::from_slice(py, &normalise(&r))).map_err(driver_error)
    }

    /// `O`: the 8 ambient-light readings, raw 0..=1023 (uint16, shape (8,)).
    fn ambient_raw<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u16>>> {
        let robot = self.robot()?;
        py.detach(|| robot.ambient_raw()).map(|r| PyArray1::from_slice(py, &r)).map_err(driver_error)
    }

    /// `D`: wheel speeds (left, right) in [-0.5, 0.5] (0.5 is `max_speed` units). Returns the
    /// pulse units sent.
    fn set_speeds(&mut self, py: Python<'_>, left: f32, right: f32) -> PyResult<(i32, i32)> {
        let (left, right) = check_speeds(left, right).map_err(value_error)?;
        let robot = self.robot()?;
        py.detach(|| robot.set_speeds(left, right)).map_err(driver_error)
    }

    /// `D`: wheel speeds in pulse units (clamped to ±`max_speed`).
    fn set_speed_units(&mut self, py: Python<'_>, left: i32, right: i32) -> PyResult<()> {
        let robot = self.robot()?;
        py.detach(|| robot.set_speed_units(left, right)).map_err(driver_error)
    }

    /// Wait for the end of the control period (from the previous one).
    fn wait(&mut self, py: Python<'_>) -> PyResult<()> {
        let robot = self.robot()?;
        py.detach(|| robot.step()).map(|_| ()).map_err(driver_error)
    }

    /// One control step of `network`, as `yaks-rs drive` takes it: read the sensors, send the
    /// network's speeds, wait for the period. Returns (raw readings (uint16, shape (8,)),
    /// (left, right) units).
    #[allow(clippy::type_complexity)]
    fn control_step<'py>(
        &mut self,
        py: Python<'py>,
        network: &mut PyNetwork,
    ) -> PyResult<(Bound<'py, PyArray1<u16>>, (i32, i32))> {
        let controller = network.controller_mut()?;
        let robot = self.robot()?;
        let step = py.detach(|| control_step(robot, controller)).map_err(driver_error)?;
        Ok((PyArray1::from_slice(py, &step.raw), step.units))
    }

    /// `E`: the wheel speeds measured, pulse units.
    fn read_speed(&mut self, py: Python<'_>) -> PyResult<(i32, i32)> {
        let robot = self.robot()?;
        py.detach(|| robot.read_speed()).map_err(driver_error)
    }

    /// `H`: the wheel position counters, pulses.
    fn read_position(&mut self, py: Python<'_>) -> PyResult<(i32, i32)> {
        let robot = self.robot()?;
        py.detach(|| robot.read_position()).map_err(driver_error)
    }

    /// `G`: set the position counters.
    fn set_position(&mut self, py: Python<'_>, left: i32, right: i32) -> PyResult<()> {
        let robot = self.robot()?;
        py.detach(|| robot.set_position(left, right)).map_err(driver_error)
    }

    /// `L`: LED `led` (0 or 1) "on", "off" or "toggle" (a toggle is not retried).
    fn set_led(&mut self, py: Python<'_>, led: u8, action: &str) -> PyResult<()> {
        let action = match action {
            "on" => LedAction::On,
            "off" => LedAction::Off,
            "toggle" => LedAction::Toggle,
            other => return Err(value_error(format!("action must be \"on\", \"off\" or \"toggle\", not {other:?}"))),
        };
        let robot = self.robot()?;
        py.detach(|| robot.set_led(led, action)).map_err(driver_error)
    }

    /// `D,0,0`, bounded (two tries).
    fn stop(&mut self, py: Python<'_>) -> PyResult<()> {
        let robot = self.robot()?;
        py.detach(|| robot.stop()).map_err(driver_error)
    }

    /// Stop the motors (`D,0,0`, bounded) and close the port; again is a no-op. Raises
    /// `KheperaError` (after closing) if the stop was not acknowledged.
    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        let Some(mut robot) = self.robot.take() else { return Ok(()) };
        let stopped = py.detach(|| {
            let result = robot.stop();
            drop(robot);
            result
        });
        stopped.map_err(|e| KheperaError::new_err(format!("the motors may still be turning: {e}")))
    }

    fn __repr__(&self) -> String {
        let state = if self.robot.is_some() { "open" } else { "closed" };
        format!("yaks.Khepera({:?}, {state})", self.port)
    }
}
