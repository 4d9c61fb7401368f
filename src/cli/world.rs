//! `yaks-rs world check|show|convert`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Subcommand;

use super::Failure;
use yaks::world::{self, Format, KsimObjectKind, Origin, World, WorldError};

/// World file commands.
#[derive(Debug, Subcommand)]
pub enum WorldCommand {
    /// Check world files: one line per file, or every error with its location.
    Check {
        /// World files, Yaks-style or KSim 2.0 (detected from the content).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Summarise a world: size, obstacles by kind, starts, zones, lights.
    Show {
        /// A world file.
        file: PathBuf,
    },
    /// Write any readable world in the Yaks-style format.
    Convert {
        /// A world file.
        file: PathBuf,
        /// Where to write the Yaks-style world (`-` for standard output).
        #[arg(short, long)]
        output: PathBuf,
    },
}

/// Load a world for a command; a bad file is an input error whose message is the full report.
pub fn load(path: &Path) -> Result<(World, Format), Failure> {
    world::load(path).map_err(|e| match e {
        WorldError::Io { path, source } if source.kind() == std::io::ErrorKind::NotFound => {
            Failure::Input(format!("error: world file {path} does not exist"))
        }
        WorldError::Io { .. } => Failure::Input(format!("error: {e}")),
        WorldError::Invalid(d) => {
            let n = d.items.len();
            Failure::Input(format!("{d}\n{}: {n} error{} found", d.file, if n == 1 { "" } else { "s" }))
        }
    })
}

pub(super) fn run(cmd: WorldCommand) -> Result<(), Failure> {
    match cmd {
        WorldCommand::Check { files } => check(&files),
        WorldCommand::Show { file } => {
            let (w, format) = load(&file)?;
            print!("{}", show(&file, &w, format));
            Ok(())
        }
        WorldCommand::Convert { file, output } => {
            let (w, _) = load(&file)?;
            let text = world::yaks_style::write(&w);
            if output.as_os_str() == "-" {
                print!("{text}");
                return Ok(());
            }
            std::fs::write(&output, text).map_err(|e| Failure::cannot_write(&output, &e))?;
            println!("wrote {}", output.display());
            Ok(())
        }
    }
}

fn check(files: &[PathBuf]) -> Result<(), Failure> {
    let mut failed = 0;
    for file in files {
        match load(file) {
            Ok((w, format)) => println!("{}: ok ({format}): {}", file.display(), one_line(&w)),
            Err(Failure::Input(m) | Failure::Runtime(m)) => {
                failed += 1;
                eprintln!("{m}");
            }
        }
    }
    match failed {
        0 => Ok(()),
        n => Err(Failure::Input(format!("{n} of {} world files have errors", files.len()))),
    }
}

fn plural(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

fn one_line(w: &World) -> String {
    let mut parts = vec![format!("arena {} x {} mm", w.arena.width_mm, w.arena.height_mm)];
    for (n, what) in
        [(w.walls.len(), "wall"), (w.boxes.len(), "box"), (w.cylinders.len(), "cylinder"), (w.lights.len(), "light")]
    {
        if n > 0 {
            parts.push(if what == "box" {
                format!("{n} box{}", if n == 1 { "" } else { "es" })
            } else {
                plural(n, what)
            });
        }
    }
    parts.push(plural(w.starts.len(), "start"));
    parts.push(plural(w.zones.len(), "zone"));
    if let Origin::Ksim { objects } = &w.origin {
        parts.push(format!("{} ({})", plural(objects.len(), "object"), ksim_counts(objects)));
    }
    parts.join(", ")
}

fn ksim_counts(objects: &[world::KsimObject]) -> String {
    let mut counts: BTreeMap<KsimObjectKind, usize> = BTreeMap::new();
    for o in objects {
        *counts.entry(o.kind).or_default() += 1;
    }
    let name = |k: KsimObjectKind| match k {
        KsimObjectKind::Brick => "brick",
        KsimObjectKind::Lamp => "lamp",
        KsimObjectKind::Cork => "cork",
        KsimObjectKind::LampOff => "lamp off",
    };
    counts.into_iter().map(|(k, n)| format!("{n} {}", name(k))).collect::<Vec<_>>().join(", ")
}

fn show(path: &Path, w: &World, format: Format) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "{}", path.display());
    let _ = writeln!(s, "  format:    {}", if format == Format::Yaks { "Yaks-style" } else { "Khepera Simulator 2.0" });
    if let Some(name) = &w.name {
        let _ = writeln!(s, "  name:      {name}");
    }
    let _ = writeln!(s, "  arena:     {} x {} mm", w.arena.width_mm, w.arena.height_mm);
    let _ = writeln!(
        s,
        "  obstacles: {} ({} walls, {} boxes, {} cylinders)",
        w.obstacle_count(),
        w.walls.len(),
        w.boxes.len(),
        w.cylinders.len()
    );
    if let Origin::Ksim { objects } = &w.origin {
        let _ =
            writeln!(s, "  objects:   {} ({}); obstacles are the bitmap as boxes", objects.len(), ksim_counts(objects));
    }
    let _ = writeln!(s, "  lights:    {}", w.lights.len());
    for (i, l) in w.lights.iter().enumerate() {
        let _ = writeln!(s, "    {i}: ({}, {}) mm, intensity {}", l.position.x_mm, l.position.y_mm, l.intensity);
    }
    let _ = writeln!(s, "  starts:    {}", w.starts.len());
    for (i, st) in w.starts.iter().enumerate() {
        let clear = world::geometry::clearance_mm(w, st.position);
        let _ = writeln!(
            s,
            "    {i}: ({}, {}) mm, heading {} deg, clearance {clear:.0} mm",
            st.position.x_mm, st.position.y_mm, st.heading_deg
        );
    }
    let _ = writeln!(s, "  zones:     {}", w.zones.len());
    for (i, z) in w.zones.iter().enumerate() {
        let _ = writeln!(s, "    {i}: ({}, {}) mm, radius {} mm", z.center.x_mm, z.center.y_mm, z.radius_mm);
    }
    s
}
