//! `yaks-rs render`: a world with trajectories as SVG or PNG, and the animated replay page.
//! Also the picture writer the other commands share (`plot`, `evolve`, `run --svg`, `sim --svg`).

use std::path::{Path, PathBuf};

use clap::Args;

use super::{Failure, world::load};
use yaks::render::{self, ReplayOptions, Trajectory};
use yaks::sim::sensor::{GeometricIr, SensorModel};
use yaks::sim::{Body, Model};

/// Options of `yaks-rs render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The world file (Yaks-style or KSim 2.0).
    world: PathBuf,
    /// A trajectory CSV (from `sim` or `run --trajectory`) to draw; repeat for several paths.
    #[arg(long = "trajectory", value_name = "CSV")]
    trajectories: Vec<PathBuf>,
    /// The picture: FILE.svg or FILE.png (default: the world file's stem + .svg, here; none with only --html).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also (or only) write the animated replay page, one self-contained HTML file.
    #[arg(long, value_name = "FILE")]
    html: Option<PathBuf>,
    /// Title above the picture (default: the world's name, else its file name).
    #[arg(long)]
    title: Option<String>,
    /// Scale, pixels per millimetre (default: the arena's longer side is 800 px).
    #[arg(long, value_name = "PX")]
    px_per_mm: Option<f64>,
    /// A PNG is this many times the SVG's size (2 for sharp print).
    #[arg(long, default_value_t = 1.0, value_name = "FACTOR")]
    png_scale: f32,
}

fn input(m: impl std::fmt::Display) -> Failure {
    Failure::Input(m.to_string())
}

/// The kind of picture a file name asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PictureKind {
    Svg,
    Png,
}

/// `.svg` or `.png` (any case); anything else is a usage error, found before any work.
pub(super) fn picture_kind(path: &Path) -> Result<PictureKind, Failure> {
    match path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).as_deref() {
        Some("svg") => Ok(PictureKind::Svg),
        Some("png") => Ok(PictureKind::Png),
        _ => Err(input(format!("{}: a picture file must end in .svg or .png", path.display()))),
    }
}

/// Write `svg` to `path`, as SVG or rendered to PNG by the file's extension.
pub(super) fn write_picture(path: &Path, svg: &str, png_scale: f32) -> Result<(), Failure> {
    let bytes = match picture_kind(path)? {
        PictureKind::Svg => svg.as_bytes().to_vec(),
        PictureKind::Png => render::svg_to_png(svg, png_scale).map_err(|e| {
            let m = format!("{}: {e}", path.display());
            // Too large a picture is the flags' doing: a usage error, as for any bad input.
            if matches!(e, render::PngError::Size(..)) { Failure::Input(m) } else { Failure::Runtime(m) }
        })?,
    };
    // Atomically: a full disk leaves no half picture behind.
    yaks::evolve::checkpoint::write_atomically(path, bytes).map_err(|e| Failure::cannot_write(path, &e))
}

pub(super) use yaks::render::picture_options;

/// A path that leaves the arena or runs through obstacles was most likely recorded in another
/// world: still drawn (it may be what the user wants to see), but never silently.
fn warn_if_misfit(world: &Path, csv: &Path, fit: render::PathFit) {
    if fit.fits() || super::quiet() {
        return;
    }
    let mut what = Vec::new();
    if fit.in_obstacles > 0 {
        what.push(format!("{} lie inside obstacles", fit.in_obstacles));
    }
    if fit.outside > 0 {
        what.push(format!("{} outside the arena", fit.outside));
    }
    eprintln!(
        "warning: {}: of its {} positions, {}: was it recorded in another world than {}?",
        csv.display(),
        fit.positions,
        what.join(", "),
        world.display()
    );
}

pub(super) fn run(args: RenderArgs) -> Result<(), Failure> {
    if let Some(o) = &args.output {
        picture_kind(o)?;
    }
    if args.html.is_some() && args.trajectories.is_empty() {
        return Err(input("--html animates a trajectory: give at least one --trajectory CSV"));
    }
    if let Some(s) = args.px_per_mm
        && !(s.is_finite() && s > 0.0 && s <= 20.0)
    {
        return Err(input(format!("--px-per-mm must be in (0, 20], not {s}")));
    }
    if !(args.png_scale.is_finite() && args.png_scale > 0.0 && args.png_scale <= 8.0) {
        return Err(input(format!("--png-scale must be in (0, 8], not {}", args.png_scale)));
    }
    let (world, _) = load(&args.world)?;
    // A team's file (a `robot` column) is one path per robot.
    let mut trajectories: Vec<Trajectory> = Vec::new();
    for path in &args.trajectories {
        let team = render::read_trajectories(path).map_err(input)?;
        for t in &team {
            warn_if_misfit(&args.world, path, render::path_fit(&world, t));
        }
        trajectories.extend(team);
    }
    let mut opts = picture_options(&world, &args.world, args.title.clone());
    opts.px_per_mm = args.px_per_mm;

    let output = match (&args.output, &args.html) {
        (Some(o), _) => Some(o.clone()),
        (None, Some(_)) => None,
        (None, None) => {
            let stem = args.world.file_stem().map_or("world".into(), |s| s.to_string_lossy().into_owned());
            Some(PathBuf::from(format!("{stem}.svg")))
        }
    };
    if let Some(path) = &output {
        write_picture(path, &render::world_svg(&world, &trajectories, &opts), args.png_scale)?;
        println!("picture: {}", path.display());
    }
    if let Some(path) = &args.html {
        let ir = GeometricIr::default();
        let replay = ReplayOptions::for_body(&Body::new(Model::KheperaII), f64::from(ir.range_mm()), opts);
        let page = render::replay_html(&world, &trajectories, &replay).map_err(input)?;
        yaks::evolve::checkpoint::write_atomically(path, page).map_err(|e| Failure::cannot_write(path, &e))?;
        println!("replay:  {}", path.display());
    }
    Ok(())
}
