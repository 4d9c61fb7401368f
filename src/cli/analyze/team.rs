//! `yaks-rs analyze --robots N`: a team's analysis ([`yaks::analysis::team`]), every robot's
//! measures as for one robot and the group's, as a table, JSON or CSV; and with `--svg`, the
//! first episode's paths.

use std::fmt::Write as _;
use std::time::Instant;

use serde_json::{Value, json};
use yaks::analysis::EpisodeMeasures;
use yaks::analysis::team::{self, GroupMeasures, GroupOptions, GroupSummary, TeamReport};
use yaks::controller::NetController;
use yaks::render::{self, Trajectory};
use yaks::sim::sensor::SensorModel;
use yaks::sim::{Scene, SimConfig};
use yaks::world::World;

use super::super::Failure;
use super::super::json::report;
use super::{AnalyzeArgs, CSV_HEADER, Context, aligned, csv_row, episode_json, json_value, percent, table};

/// The group columns of the team CSV, after the robot's columns and `robot`.
const GROUP_CSV_HEADER: &str = "robots,window_steps,radius_start_mm,radius_end_mm,radius_mean_mm,radius_max_mm,\
largest_cluster_end,largest_cluster_mean,alignment_mean,centre_speed,centre_speed_20s,robot_contacts,wall_contacts,team_coverage,\
team_covered_cells,team_reachable_cells,team_zone_visits";

/// Analyse the team of `args.robots` clones of `controller` (a network on the inputs its
/// file names) and print the report.
pub(super) fn run(
    args: &AnalyzeArgs,
    context: &Context<'_>,
    world: &World,
    scene: &Scene,
    ir: &dyn SensorModel,
    sim: SimConfig,
    controller: &NetController,
) -> Result<(), Failure> {
    if let Some(path) = &args.svg {
        super::super::render::picture_kind(path)?;
    }
    let group = GroupOptions {
        robots: args.robots,
        window_steps: args.window_steps,
        link_mm: args.link_mm,
        keep_first_paths: args.svg.is_some(),
    };
    let began = Instant::now();
    let r = team::analyze_team_controller(world, scene, ir, sim, controller, context.opts, &group)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let seconds = began.elapsed().as_secs_f64();
    tracing::info!("analysed {} team episodes in {seconds:.3} s", r.episodes.len());
    if let Some(path) = &args.svg {
        let drawn: Vec<Trajectory> =
            r.first_paths.iter().enumerate().map(|(i, p)| Trajectory::from_records(format!("robot {i}"), p)).collect();
        let title = format!("{}, {} robots, first episode", render::world_title(world, &args.world), drawn.len());
        let svg = render::world_svg(world, &drawn, &render::picture_options(world, &args.world, Some(title)));
        super::super::render::write_picture(path, &svg, 1.0)?;
    }
    let text = if args.json {
        team_json(context, &r, &group)
    } else if args.csv {
        team_csv(&r, group.robots)
    } else {
        team_table(context, &r, &group, seconds)
    };
    print!("{text}");
    Ok(())
}

/// An episode's group measures: its window, the fields its summary has, its cells.
fn group_json(g: &GroupMeasures) -> Value {
    let mut fields = serde_json::Map::new();
    fields.insert("window_steps".into(), json!(g.window_steps));
    // A summary of one episode holds its values as they are.
    fields.extend(summary_fields(&GroupSummary::of([g])));
    fields.insert("team_covered_cells".into(), json!(g.team_covered_cells));
    fields.insert("team_reachable_cells".into(), json!(g.team_reachable_cells));
    Value::Object(fields)
}

fn group_summary_json(g: &GroupSummary) -> Value {
    let mut fields = serde_json::Map::new();
    fields.insert("episodes".into(), json!(g.episodes));
    fields.extend(summary_fields(g));
    Value::Object(fields)
}

/// The measures of a group summary, and of an episode's group.
fn summary_fields(g: &GroupSummary) -> serde_json::Map<String, Value> {
    let v = json!({
        "radius_start_mm": g.radius_start_mm,
        "radius_end_mm": g.radius_end_mm,
        "radius_mean_mm": g.radius_mean_mm,
        "radius_max_mm": g.radius_max_mm,
        "largest_cluster_end": g.largest_cluster_end,
        "largest_cluster_mean": g.largest_cluster_mean,
        "alignment_mean": g.alignment_mean,
        "centre_speed": g.centre_speed,
        "centre_speed_20s": g.centre_speed_20s,
        "robot_contacts": g.robot_contacts,
        "wall_contacts": g.wall_contacts,
        "team_coverage": g.team_coverage,
        "zone_visits": g.zone_visits,
    });
    match v {
        Value::Object(fields) => fields,
        _ => serde_json::Map::new(),
    }
}

/// The lone robot's JSON with the team's: `options` gain `robots`, `window_steps` (the
/// window used) and `link_mm`; each episode holds its `group` and its `robots` (each robot's
/// measures, with `robot`, without the episode's `start`, `trial` and `seed`; its
/// `reachable_cells` are those of its own start); each
/// start and the report gain a `group` summary.
fn team_json(c: &Context<'_>, r: &TeamReport, group: &GroupOptions) -> String {
    let mut v = json_value(c, &r.robots);
    let robot_json = |i: usize, m: &EpisodeMeasures, reachable: usize| {
        let mut fields = serde_json::Map::new();
        fields.insert("robot".into(), json!(i));
        if let Value::Object(all) = episode_json(m, reachable) {
            fields.extend(all.into_iter().filter(|(k, _)| !matches!(k.as_str(), "start" | "trial" | "seed")));
        }
        Value::Object(fields)
    };
    let episodes: Vec<Value> = r
        .episodes
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let robots: Vec<Value> =
                r.robots_of(k).iter().enumerate().map(|(i, m)| robot_json(i, m, e.reachable_cells[i])).collect();
            json!({ "start": e.start, "trial": e.trial, "seed": e.seed, "group": group_json(&e.group), "robots": robots })
        })
        .collect();
    if let Some(o) = v.as_object_mut() {
        if let Some(Value::Object(options)) = o.get_mut("options") {
            options.insert("robots".into(), json!(group.robots));
            options.insert("window_steps".into(), json!(window(r)));
            options.insert("link_mm".into(), json!(group.link_mm));
        }
        o.insert("episodes".into(), Value::Array(episodes));
        if let Some(Value::Array(starts)) = o.get_mut("starts") {
            for (s, t) in starts.iter_mut().zip(&r.starts) {
                if let Some(s) = s.as_object_mut() {
                    s.insert("group".into(), group_summary_json(t));
                }
            }
        }
        o.insert("group".into(), group_summary_json(&r.group));
    }
    report(&v)
}

/// The window of the group measures, steps (the same for every episode).
fn window(r: &TeamReport) -> u64 {
    r.episodes.first().map_or(0, |e| e.group.window_steps)
}

/// One row per episode and robot: the lone robot's columns (coverage of the cells reachable
/// from the robot's own start), `robot`, then the episode's group columns.
fn team_csv(r: &TeamReport, robots: usize) -> String {
    let mut out = format!("{CSV_HEADER},robot,{GROUP_CSV_HEADER}\n");
    for (k, e) in r.episodes.iter().enumerate() {
        let g = &e.group;
        let group = format!(
            "{robots},{},{:.1},{:.1},{:.1},{:.1},{},{:.3},{:.4},{:.4},{:.4},{},{},{:.4},{},{},{}",
            g.window_steps,
            g.radius_start_mm,
            g.radius_end_mm,
            g.radius_mean_mm,
            g.radius_max_mm,
            g.largest_cluster_end,
            g.largest_cluster_mean,
            g.alignment_mean,
            g.centre_speed,
            g.centre_speed_20s,
            g.robot_contacts,
            g.wall_contacts,
            g.team_coverage,
            g.team_covered_cells,
            g.team_reachable_cells,
            g.zone_visits
        );
        for (i, m) in r.robots_of(k).iter().enumerate() {
            let _ = writeln!(out, "{},{i},{group}", csv_row(m, e.reachable_cells[i]));
        }
    }
    out
}

/// The lone robot's table over every robot's episodes, then the group's: one row per start
/// (means over its trials; contacts are sums), then the totals.
fn team_table(c: &Context<'_>, r: &TeamReport, group: &GroupOptions, seconds: f64) -> String {
    let mut out = table(c, &r.robots, seconds);
    let time = out.rfind("time:").map_or(String::new(), |at| out.split_off(at));
    let _ = writeln!(
        out,
        "team:       {} robots, clones of the network; the rows above are over every robot's episodes",
        group.robots
    );
    let _ = writeln!(
        out,
        "group:      radius: farthest robot from the centroid; over the last {} steps: mean radius, max, cluster (linked within {} mm), alignment, centre speed (of full speed) over 5 s and over 20 s",
        window(r),
        group.link_mm
    );
    let _ = writeln!(out);
    let header = [
        "start",
        "radius start m",
        "end m",
        "mean m",
        "max m",
        "cluster end",
        "cluster",
        "alignment",
        "centre speed",
        "20 s",
        "robot contacts",
        "wall contacts",
        "team coverage %",
    ];
    let row = |label: String, g: &GroupSummary| -> Vec<String> {
        vec![
            label,
            format!("{:.2}", g.radius_start_mm / 1000.0),
            format!("{:.2}", g.radius_end_mm / 1000.0),
            format!("{:.2}", g.radius_mean_mm / 1000.0),
            format!("{:.2}", g.radius_max_mm / 1000.0),
            format!("{:.1}", g.largest_cluster_end),
            format!("{:.2}", g.largest_cluster_mean),
            format!("{:.2}", g.alignment_mean),
            format!("{:.3}", g.centre_speed),
            format!("{:.3}", g.centre_speed_20s),
            g.robot_contacts.to_string(),
            g.wall_contacts.to_string(),
            percent(g.team_coverage),
        ]
    };
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    rows.extend(r.robots.starts.iter().zip(&r.starts).map(|(s, g)| row(s.index.to_string(), g)));
    rows.push(row("total".into(), &r.group));
    aligned(&mut out, &rows, None);
    let _ = writeln!(out);
    out.push_str(&time);
    out
}
