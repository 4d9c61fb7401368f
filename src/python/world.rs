//! `yaks.World`: a world file read once, shared read-only by simulators and evaluations.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use super::Reduced;
use crate::sim::Scene;
use crate::world::{self, World};

create_exception!(
    yaks,
    WorldError,
    PyException,
    "A world file that cannot be read or is not a valid world. `str(e)` is the CLI's whole \
     report; `e.file` is the file, `e.line` and `e.column` (1-based) locate the first problem \
     (None when the file cannot be read or the problem is with the whole file)."
);

/// A world (Yaks-style or KSim 2.0, detected from the content). Coordinates in mm, x to the
/// right, y up; headings in degrees counter-clockwise from +x. Pickled as the bytes of its
/// file (and its `.path`), which `World.from_bytes` reads again.
#[pyclass(name = "World", module = "yaks", frozen)]
pub struct PyWorld {
    pub(super) world: Arc<World>,
    path: String,
    /// The bytes it was read from.
    source: Vec<u8>,
    /// The scenes built so far, by reach (its f32 bits): built once, as the CLI does once per
    /// run, rather than on every `evaluate` call.
    scenes: Mutex<Vec<(u32, Arc<Scene>)>>,
}

impl PyWorld {
    /// The world's scene for a robot whose body and IR reach `reach_mm` from its centre.
    pub(super) fn scene(&self, reach_mm: f32) -> Arc<Scene> {
        let mut scenes = self.scenes.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, scene)) = scenes.iter().find(|(r, _)| *r == reach_mm.to_bits()) {
            return Arc::clone(scene);
        }
        let scene = Arc::new(Scene::new(&self.world, reach_mm));
        scenes.push((reach_mm.to_bits(), Arc::clone(&scene)));
        scene
    }
}

impl PyWorld {
    /// `World.load`, for the other classes.
    pub(super) fn load_path(py: Python<'_>, path: &std::path::Path) -> PyResult<Self> {
        let shown = path.display().to_string();
        match std::fs::read(path) {
            Ok(bytes) => Self::parse(py, bytes, shown),
            Err(source) => {
                Self::from_result(py, Err(world::WorldError::Io { path: shown.clone(), source }), shown, vec![])
            }
        }
    }

    /// The world of the bytes of a world file, `name` standing for the file.
    fn parse(py: Python<'_>, bytes: Vec<u8>, name: String) -> PyResult<Self> {
        let result = world::parse_bytes(&name, &bytes).map_err(world::WorldError::Invalid);
        Self::from_result(py, result, name, bytes)
    }

    /// A loaded world, or its `yaks.WorldError` with the CLI's located report.
    fn from_result(
        py: Python<'_>,
        result: Result<(World, world::Format), world::WorldError>,
        path: String,
        source: Vec<u8>,
    ) -> PyResult<Self> {
        match result {
            Ok((w, _)) => Ok(Self { world: Arc::new(w), path, source, scenes: Mutex::default() }),
            Err(e) => {
                let (file, at) = e.location();
                let err = WorldError::new_err(e.report());
                let value = err.value(py);
                value.setattr("file", file)?;
                value.setattr("line", at.map(|a| a.0))?;
                value.setattr("column", at.map(|a| a.1))?;
                Err(err)
            }
        }
    }
}

#[pymethods]
impl PyWorld {
    /// Read a world file; raises `yaks.WorldError` with the CLI's located report.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Self::load_path(py, &path)
    }

    /// A world from the bytes of a world file (either format); `name` stands for the file in
    /// messages and in `.path`. This is how a world travels to other machines (Ray workers).
    #[staticmethod]
    #[pyo3(signature = (data, name="<bytes>"))]
    fn from_bytes(py: Python<'_>, data: Vec<u8>, name: &str) -> PyResult<Self> {
        Self::parse(py, data, name.to_string())
    }

    /// The file it was read from, as given.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }

    /// (width_mm, height_mm) of the arena.
    #[getter]
    fn size_mm(&self) -> (f64, f64) {
        (self.world.arena.width_mm, self.world.arena.height_mm)
    }

    /// The starts in file order, each (x_mm, y_mm, heading_deg); `start=K` picks the K-th.
    #[getter]
    fn starts(&self) -> Vec<(f64, f64, f64)> {
        self.world.starts.iter().map(|s| (s.position.x_mm, s.position.y_mm, s.heading_deg)).collect()
    }

    /// The zones in file order, each (x_mm, y_mm, radius_mm).
    #[getter]
    fn zones(&self) -> Vec<(f64, f64, f64)> {
        self.world.zones.iter().map(|z| (z.center.x_mm, z.center.y_mm, z.radius_mm)).collect()
    }

    /// The bytes of its file, as read.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.source)
    }

    /// Pickled as `World.from_bytes(world.to_bytes(), world.path)`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Reduced<'py, (Bound<'py, PyBytes>, String)> {
        let world = slf.get();
        Ok((slf.get_type().getattr("from_bytes")?, (world.to_bytes(slf.py()), world.path.clone())))
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.size_mm();
        format!(
            "yaks.World({:?}: {w} x {h} mm, {} starts, {} zones)",
            self.path,
            self.world.starts.len(),
            self.world.zones.len()
        )
    }
}
