//! `yaks.Network`: a network and its `.net` file, readable and writable by the CLI.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use super::{Reduced, value_error, whole, whole_opt};
use crate::controller::{Controller, NetController, NetFile, Network};
use crate::evolve::fitness::Experiment;
use crate::robot::IR_COUNT;

create_exception!(
    yaks,
    NetError,
    PyException,
    "A `.net` file that cannot be read, written or parsed; the message is the CLI's."
);

/// A feed-forward network (the paper's controller) with its provenance, as a `.net` file
/// holds it: 8 normalised readings in, two wheel speeds in [-0.5, 0.5] out. Two networks are
/// equal when their layers, steepness, weights and provenance are; pickled as its `.net` text
/// (which keeps every weight exactly).
#[pyclass(name = "Network", module = "yaks")]
pub struct PyNetwork {
    file: NetFile,
    controller: NetController,
}

impl PyNetwork {
    /// The controller, for a robot: refused unless the network has the inputs it reads (8,
    /// or 16 for both IR and light) and 2 outputs.
    pub(super) fn controller_mut(&mut self) -> PyResult<&mut NetController> {
        let net = &self.file.network;
        let inputs = self.file.inputs.count();
        if net.inputs() != inputs || net.outputs() != 2 {
            return Err(value_error(format!(
                "the network has {} inputs and {} outputs; a Khepera controller has {inputs} and 2",
                net.inputs(),
                net.outputs()
            )));
        }
        Ok(&mut self.controller)
    }

    fn from_file(file: NetFile) -> PyResult<Self> {
        let controller = file.controller().map_err(value_error)?;
        Ok(Self { file, controller })
    }
}

#[pymethods]
impl PyNetwork {
    /// A network of `layers` (8 first, 2 last for a Khepera) with `weights` in the `.net`
    /// order: per layer, per neuron, its bias then one weight per neuron of the layer below
    /// (a genome of `yaks.evaluate` is the same list). `experiment`, `world`, `seed`,
    /// `generation`, `fitness` are the provenance written to the file.
    #[new]
    #[pyo3(signature = (layers, weights, *, steepness=1.0, experiment=None, world=None, seed=None,
        generation=None, fitness=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        layers: Vec<i128>,
        weights: Vec<f32>,
        steepness: f32,
        experiment: Option<&str>,
        world: Option<String>,
        seed: Option<i128>,
        generation: Option<i128>,
        fitness: Option<f64>,
    ) -> PyResult<Self> {
        let layers = layers.into_iter().map(|n| whole("layers", n)).collect::<PyResult<Vec<usize>>>()?;
        let (seed, generation) = (whole_opt("seed", seed)?, whole_opt("generation", generation)?);
        let network = Network::new(layers, steepness, weights).map_err(value_error)?;
        let mut file = NetFile::new(network);
        file.provenance.experiment = experiment
            .map(|n| Experiment::from_name(n).ok_or_else(|| value_error(format!("no experiment named {n:?}"))))
            .transpose()?;
        file.provenance.world = world;
        file.provenance.seed = seed;
        file.provenance.generation = generation;
        file.provenance.fitness = fitness;
        file.provenance.yaks_rs = Some(crate::controller::Provenance::this_version());
        Self::from_file(file)
    }

    /// Read a `.net` file (a `best.net` of `yaks-rs evolve`); raises `yaks.NetError`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let file = NetFile::load(&path).map_err(|e| NetError::new_err(e.to_string()))?;
        Self::from_file(file)
    }

    /// The network of a `.net` file's text; raises `yaks.NetError` with the line at fault.
    #[staticmethod]
    fn from_text(text: &str) -> PyResult<Self> {
        let file = NetFile::parse(text).map_err(|e| NetError::new_err(e.to_string()))?;
        Self::from_file(file)
    }

    /// Write the `.net` file (atomically, as the CLI does); raises `yaks.NetError`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.file.save(&path).map_err(|e| NetError::new_err(e.to_string()))
    }

    /// The `.net` text.
    fn to_text(&self) -> String {
        self.file.write()
    }

    /// Layer sizes, inputs first.
    #[getter]
    fn layers(&self) -> Vec<usize> {
        self.file.network.layers().to_vec()
    }

    /// Sigmoid steepness.
    #[getter]
    fn steepness(&self) -> f32 {
        self.file.network.steepness()
    }

    /// The weights (the genome), float32, `.net` order.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.file.network.weights())
    }

    /// The experiment it was evolved for, if the file says.
    #[getter]
    fn experiment(&self) -> Option<&'static str> {
        self.file.provenance.experiment.map(Experiment::name)
    }

    /// The fitness recorded in the file, if any.
    #[getter]
    fn fitness(&self) -> Option<f64> {
        self.file.provenance.fitness
    }

    /// The wheel speeds (left, right) in [-0.5, 0.5] for 8 readings normalised to [0, 1]:
    /// the controller the CLI runs, float32 throughout.
    fn speeds(&mut self, readings: Vec<f32>) -> PyResult<(f32, f32)> {
        let proximity: [f32; IR_COUNT] = readings
            .try_into()
            .map_err(|r: Vec<f32>| value_error(format!("speeds needs {IR_COUNT} readings, not {}", r.len())))?;
        if self.file.network.inputs() != IR_COUNT || self.file.network.outputs() != 2 {
            return Err(value_error(format!(
                "the network has {} inputs and {} outputs; a Khepera controller has {IR_COUNT} and 2",
                self.file.network.inputs(),
                self.file.network.outputs()
            )));
        }
        Ok(self.controller.speeds(&proximity))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.file == other.file
    }

    /// Pickled as `Network.from_text(network.to_text())`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Reduced<'py, (String,)> {
        Ok((slf.get_type().getattr("from_text")?, (slf.borrow().to_text(),)))
    }

    fn __repr__(&self) -> String {
        let layers: Vec<String> = self.layers().iter().map(usize::to_string).collect();
        format!("yaks.Network({}, steepness {})", layers.join("-"), self.steepness())
    }
}
