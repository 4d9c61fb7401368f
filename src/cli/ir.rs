//! The IR model flags shared by the commands that simulate: `--ir`, `--wall-table`,
//! `--cylinder-table`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::Failure;
use yaks::sim::sensor::{GeometricIr, SampledIr, SensorModel};

/// Which IR proximity model the simulated robot uses.
#[derive(Debug, Args, Clone)]
pub struct IrArgs {
    /// IR proximity model: rays fitted to real readings, or the real-robot tables.
    #[arg(long, value_enum, default_value_t = IrKind::Geometric)]
    pub ir: IrKind,
    /// With `--ir sampled`: the wall table (Evorobot `.sample` format, e.g. khepera-wall.sample).
    #[arg(long, value_name = "FILE", required_if_eq("ir", "sampled"))]
    pub wall_table: Option<PathBuf>,
    /// With `--ir sampled`: the cylinder table (e.g. khepera-cylinder.sample).
    #[arg(long, value_name = "FILE", required_if_eq("ir", "sampled"))]
    pub cylinder_table: Option<PathBuf>,
}

/// The IR models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IrKind {
    /// Several rays per sensor over its emission cone, response fitted to a real Khepera.
    Geometric,
    /// Look-up in real-robot tables (8 sensors x 180 orientations x 20 distances).
    Sampled,
}

impl IrArgs {
    /// The model the flags name; a table that cannot be read is bad input.
    pub fn model(&self) -> Result<Box<dyn SensorModel>, Failure> {
        match (self.ir, &self.wall_table, &self.cylinder_table) {
            (IrKind::Sampled, Some(wall), Some(cylinder)) => {
                let m = SampledIr::load(wall, cylinder).map_err(|e| Failure::Input(format!("error: {e}")))?;
                Ok(Box::new(m))
            }
            (IrKind::Sampled, _, _) => {
                Err(Failure::Input("error: --ir sampled needs --wall-table FILE and --cylinder-table FILE".into()))
            }
            (IrKind::Geometric, _, _) => Ok(Box::new(GeometricIr::default())),
        }
    }
}
