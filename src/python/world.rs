//! `yaks.World`: a world file read once, shared read-only by simulators and evaluations.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use super::Reduced;
use crate::sim::Scene;
use crate::world::geometry::wall_as_box;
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

    /// The arena, `[width_mm, height_mm]` (float64): the floor is x in [0, width_mm], y in
    /// [0, height_mm], inside the outer walls.
    #[getter]
    fn arena<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &[self.world.arena.width_mm, self.world.arena.height_mm])
    }

    /// The starts in file order, an N x 3 float64 array of rows (x_mm, y_mm, heading_deg),
    /// heading counter-clockwise from +x; `start=K` picks row K.
    #[getter]
    fn starts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.world.starts.iter().map(|s| [s.position.x_mm, s.position.y_mm, s.heading_deg]))
    }

    /// The zones in file order, an N x 3 float64 array of rows (x_mm, y_mm, radius_mm).
    #[getter]
    fn zones<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.world.zones.iter().map(|z| [z.center.x_mm, z.center.y_mm, z.radius_mm]))
    }

    /// The obstacles inside the arena (not its outer walls), an N x 6 float64 array of rows
    /// (x_mm, y_mm, width_mm, height_mm, angle_deg, round): walls and boxes first, in file
    /// order, as rectangles centred on (x_mm, y_mm), width_mm along their own x axis, turned
    /// angle_deg counter-clockwise, round 0; then cylinders as discs of diameter width_mm =
    /// height_mm, angle 0, round 1. A KSim world's bitmap gives boxes.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = &self.world;
        let boxes = w.walls.iter().map(|w| wall_as_box(w.a, w.b, w.thickness_mm)).chain(w.boxes.iter().copied());
        let rects = boxes.map(|b| [b.center.x_mm, b.center.y_mm, b.width_mm, b.height_mm, b.angle_deg, 0.0]);
        let d = |c: &world::Cylinder| 2.0 * c.radius_mm;
        let discs = w.cylinders.iter().map(|c| [c.center.x_mm, c.center.y_mm, d(c), d(c), 0.0, 1.0]);
        rows(py, rects.chain(discs))
    }

    /// A world shipped with the package, by name (`yaks.worlds.names()`: "avoid-walls",
    /// "maze", ...): `World.load(yaks.worlds.path(name))`.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        let path: PathBuf = py.import("yaks.worlds")?.call_method1("path", (name,))?.extract()?;
        Self::load_path(py, &path)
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

/// Rows of `N` numbers as an n x N float64 array (0 x N when there are none).
fn rows<'py, const N: usize>(
    py: Python<'py>,
    rows: impl Iterator<Item = [f64; N]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.flatten().collect();
    let n = flat.len() / N;
    PyArray1::from_vec(py, flat).reshape([n, N])
}
