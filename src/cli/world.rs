//! `yaks-rs world check|show|convert|maze|mirror`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::Failure;
use yaks::world::maze::{MazeSpec, perfect_maze};
use yaks::world::{self, Format, KsimObjectKind, Origin, World};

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
    /// Generate a random perfect maze (every cell reachable, every wall joined to the outer
    /// wall) with starts and zones, as a Yaks-style world.
    Maze(MazeArgs),
    /// Write the mirror image (x -> width - x) of a world, as a Yaks-style world: a right-wall
    /// follower's world becomes a left-wall follower's.
    Mirror {
        /// A world file.
        file: PathBuf,
        /// Where to write the mirrored world (`-` for standard output).
        #[arg(short, long)]
        output: PathBuf,
    },
}

/// `world maze`: the maze's size and contents; the defaults are the paper's maze layout.
#[derive(Debug, Args)]
pub struct MazeArgs {
    /// Cells along x (1 to 100; at least 2 cells in all).
    #[arg(long, default_value_t = MazeSpec::default().columns, value_parser = yaks::whole::parse_whole::<usize>)]
    columns: usize,
    /// Cells along y (1 to 100).
    #[arg(long, default_value_t = MazeSpec::default().rows, value_parser = yaks::whole::parse_whole::<usize>)]
    rows: usize,
    /// Cell size, grid line to grid line, mm (a corridor plus one wall).
    #[arg(
        long = "cell-mm",
        value_name = "MM",
        default_value_t = MazeSpec::default().cell_mm,
        allow_negative_numbers = true
    )]
    cell_mm: f64,
    /// Wall thickness, mm; cells must be more than 70 mm (a Khepera II) wider.
    #[arg(
        long = "thickness",
        value_name = "MM",
        default_value_t = MazeSpec::default().wall_thickness_mm,
        allow_negative_numbers = true
    )]
    wall_thickness_mm: f64,
    /// Random seed: the same flags and seed give the same maze.
    #[arg(long, default_value_t = 1, value_parser = yaks::whole::parse_whole::<u64>)]
    seed: u64,
    /// Start locations, each at a cell centre heading down an open side.
    #[arg(long, default_value_t = MazeSpec::default().starts, value_parser = yaks::whole::parse_whole::<usize>)]
    starts: usize,
    /// Zones, each at the centre of a cell with no start.
    #[arg(long, default_value_t = MazeSpec::default().zones, value_parser = yaks::whole::parse_whole::<usize>)]
    zones: usize,
    /// Zone radius, mm.
    #[arg(
        long = "zone-radius-mm",
        value_name = "MM",
        default_value_t = MazeSpec::default().zone_radius_mm,
        allow_negative_numbers = true
    )]
    zone_radius_mm: f64,
    /// Where to write the Yaks-style world (`-` for standard output).
    #[arg(short, long)]
    output: PathBuf,
}

impl MazeArgs {
    fn spec(&self) -> MazeSpec {
        MazeSpec {
            columns: self.columns,
            rows: self.rows,
            cell_mm: self.cell_mm,
            wall_thickness_mm: self.wall_thickness_mm,
            starts: self.starts,
            zones: self.zones,
            zone_radius_mm: self.zone_radius_mm,
        }
    }

    /// The command line that makes this maze again, for the file's header.
    fn command_line(&self) -> String {
        format!(
            "yaks-rs world maze --columns {} --rows {} --cell-mm {} --thickness {} --seed {} --starts {} --zones {} \
             --zone-radius-mm {}",
            self.columns,
            self.rows,
            self.cell_mm,
            self.wall_thickness_mm,
            self.seed,
            self.starts,
            self.zones,
            self.zone_radius_mm
        )
    }
}

/// Load a world for a command; a bad file is an input error whose message is the full report.
pub fn load(path: &Path) -> Result<(World, Format), Failure> {
    world::load(path).map_err(|e| match e {
        world::WorldError::Invalid(_) => Failure::Reported(e.report()),
        _ => Failure::Input(e.report()),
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
            write_world(&output, String::new(), &w)
        }
        WorldCommand::Maze(args) => {
            let w = perfect_maze(&args.spec(), args.seed).map_err(|e| Failure::Input(e.to_string()))?;
            write_world(&args.output, format!("# made by `{}`\n", args.command_line()), &w)
        }
        WorldCommand::Mirror { file, output } => {
            let (w, _) = load(&file)?;
            // The path goes into a comment: keep it on one line.
            let shown: String =
                file.display().to_string().chars().map(|c| if c.is_control() { '?' } else { c }).collect();
            write_world(
                &output,
                format!("# the mirror image (x -> width - x) of {shown}, made by `yaks-rs world mirror`\n"),
                &w.mirrored(),
            )
        }
    }
}

/// Write `world` in the Yaks-style format after the comment lines `header`, to `output` or,
/// for `-`, to standard output.
fn write_world(output: &Path, header: String, world: &World) -> Result<(), Failure> {
    let text = header + &world::yaks_style::write(world);
    // What is written must read back: a file that `world check` refuses helps nobody.
    if let Err(d) = world::parse_bytes(&output.display().to_string(), text.as_bytes()) {
        return Err(Failure::Input(format!("not written: the Yaks-style file would not read back:\n{d}")));
    }
    if output.as_os_str() == "-" {
        print!("{text}");
        return Ok(());
    }
    std::fs::write(output, text).map_err(|e| Failure::cannot_write(output, &e))?;
    println!("wrote {}", output.display());
    Ok(())
}

fn check(files: &[PathBuf]) -> Result<(), Failure> {
    let mut failed = 0;
    for file in files {
        match load(file) {
            Ok((w, format)) => {
                println!("{}: ok ({format}): {}", file.display(), one_line(&w));
                if w.starts.is_empty() && world::limits::free_place(&w).is_none() && !super::quiet() {
                    eprintln!(
                        "warning: {}: no start and no room for the robot anywhere: it can be drawn, but sim, run, \
                         evolve and analyze will refuse it",
                        file.display()
                    );
                }
            }
            Err(failure) => {
                failed += 1;
                eprintln!("{}", failure.report());
            }
        }
    }
    match failed {
        0 => Ok(()),
        n => Err(Failure::Reported(format!("{n} of {} world files have errors", files.len()))),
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
    if let Some(lamp) = &w.robot_lamp {
        let beam =
            if lamp.is_tail_light() { format!(", shining backwards ±{} deg", lamp.beam_deg) } else { String::new() };
        let _ =
            writeln!(s, "  robot lamp: intensity {}, range {} mm{beam}, on every robot", lamp.intensity, lamp.range_mm);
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
