//! Pictures: the world with the robot's paths (the paper's Figures 4.2 and 4.3), fitness
//! curves, and an animated replay page; SVG first, PNG on request.
//!
//! - [`world`]: world + trajectories as SVG;
//! - [`plot`]: fitness curves from one or more `log.csv`;
//! - [`replay`]: one self-contained HTML page that animates a trajectory;
//! - [`calibration`]: a calibrated robot's readings against distance, with the fitted model;
//! - [`png`]: any of the SVGs as PNG, with a built-in font (the cargo feature `png`: resvg);
//! - `raster`: the world and robots as RGB pixels (the cargo feature `raster`: tiny-skia);
//! - [`csv`]: the trajectory and log readers, with `file:line` errors;
//! - [`fit`]: whether a trajectory fits the world it is drawn on;
//! - [`run`]: a run folder's `fitness.svg` and `best.svg`;
//! - [`svg`]: the small SVG writer they share.
//!
//! Pure but for [`csv::read_trajectory`] and [`csv::read_log`], which read files: callers
//! decide where pictures go.

pub mod calibration;
pub mod csv;
pub mod fit;
pub mod plot;
#[cfg(feature = "png")]
pub mod png;
#[cfg(feature = "raster")]
pub mod raster;
pub mod replay;
pub mod run;
pub mod svg;
pub mod world;

pub use calibration::calibration_svg;
pub use csv::{CsvError, FitnessLog, LogRow, Trajectory, TrajectoryStep, read_log, read_trajectories, read_trajectory};
pub use fit::{PathFit, path_fit};
pub use plot::{PlotError, PlotOptions, fitness_svg};
#[cfg(feature = "png")]
pub use png::{PngError, svg_to_png};
pub use replay::{ReplayError, ReplayOptions, replay_html};
pub use run::{picture_options, plot_title, run_best_svg, run_fitness_svg, world_title};
pub use world::{PictureOptions, world_svg};
