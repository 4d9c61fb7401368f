//! A team's analysis: N clones of one controller in one world ([`Team`]), each robot measured
//! as a lone robot is ([`EpisodeMeter`]), and the group as a whole ([`GroupMeter`]).
//!
//! The group measures, per episode, use [`GroupState`] and [`largest_cluster`] at the end of
//! every step:
//!
//! - the group radius (the farthest robot from the centroid) at the start, at the end, and
//!   its mean and maximum over the *window*, the last K steps of the episode;
//! - the largest cluster (robots linked by chains of neighbours within a link distance) at
//!   the end and its mean over the window;
//! - the alignment (length of the mean unit heading) averaged over the window;
//! - the centre's speed over the window: [`CentreTravel`]'s S_t, the centroid's
//!   displacement over the last 50 steps (5 s) as a share of the distance full speed covers
//!   in them, averaged over the window's steps (1: the group moves as one body at full speed
//!   straight ahead; near 0 for a group that stays, whatever its robots do, circling in
//!   place included): the speed the flock's fitness rewards in a world without a
//!   `centre-window`; and `centre_speed_20s`, the same over the last 200 steps (20 s,
//!   [`LONG_CENTRE_WINDOW_STEPS`]), longer than a lap of a team circling in step: the speed
//!   it rewards under `centre-window 200` (`worlds/flock.world`'s);
//! - contacts: *robot contacts* are the times two bodies begin touching (a pair whose
//!   centres are within two radii plus the simulator's contact gap,
//!   [`CONTACT_MM`]), *wall contacts* the times a body begins touching the world (its
//!   clearance within the contact gap); each robot's own `hits` count both kinds;
//! - team coverage: the share of the free cells reachable from any robot's start that came
//!   within the coverage radius of some robot's path (the paths' union, [`coverage`]).
//!
//! Starts follow the team's rules ([`Team::new`]): robot 0 on the analysed start, the others
//! on the world's next starts, then on random free poses drawn from the episode's seed; in a
//! world without starts robot 0 stands on the drawn start and every other robot on a random
//! free pose of its own, or, in a world with a `scatter` radius, the whole team placed as
//! [`Team::new`] places it there (spread to that group radius). Episodes go on after contacts, as a lone robot's do. Pure: no I/O,
//! and every episode is a function of (seed, start, trial), whatever the thread count.
//!
//! [`coverage`]: super::coverage

use super::coverage::{Coverage, FreeGrid, Reachable};
use super::group::{
    CENTRE_WINDOW_STEPS, CentreTravel, DEFAULT_LINK_MM, GroupState, LONG_CENTRE_WINDOW_STEPS, largest_cluster,
};
use super::{
    Aggregate, AnalysisError, AnalysisOptions, EpisodeMeasures, EpisodeMeter, GridInfo, Report, Setup, StartReport,
};
use crate::controller::{Controller, NetController, Network};
use crate::math;
use crate::robot::{STEP_S, UNIT_MM_PER_S};
use crate::seed::{Stream, stream_seed};
use crate::sim::collision::CONTACT_MM;
use crate::sim::episode::{StepRecord, run_team_episode};
use crate::sim::sensor::SensorModel;
use crate::sim::{Pose, Scene, SimConfig, StartChoice, Team};
use crate::world::World;

/// What a team analysis adds to [`AnalysisOptions`].
#[derive(Debug, Clone, PartialEq)]
pub struct GroupOptions {
    /// Robots in the team, 1 to [`MAX_ROBOTS`](crate::sim::team::MAX_ROBOTS).
    pub robots: usize,
    /// The window of the windowed measures, in steps: the last this many steps of an
    /// episode (at most all of them). `None`: the last third ([`default_window`]).
    pub window_steps: Option<u64>,
    /// Link distance of the clusters, mm, centre to centre ([`DEFAULT_LINK_MM`]).
    pub link_mm: f64,
    /// Keep every robot's step records of the first episode, for a picture.
    pub keep_first_paths: bool,
}

impl Default for GroupOptions {
    fn default() -> Self {
        Self { robots: 1, window_steps: None, link_mm: DEFAULT_LINK_MM, keep_first_paths: false }
    }
}

/// The default window of an episode of `steps` steps: its last third (at least 1 step), long
/// enough to average out a step's noise, late enough that the group has settled from its
/// starts.
pub fn default_window(steps: u64) -> u64 {
    (steps / 3).max(1)
}

/// What a group did in one episode (see the module documentation). Distances in mm; the
/// windowed measures are over the last [`GroupMeasures::window_steps`] steps.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupMeasures {
    /// Steps in the window.
    pub window_steps: u64,
    /// Group radius at the start (step 0), mm.
    pub radius_start_mm: f64,
    /// Group radius at the end, mm.
    pub radius_end_mm: f64,
    /// Mean group radius over the window, mm.
    pub radius_mean_mm: f64,
    /// Largest group radius in the window, mm.
    pub radius_max_mm: f64,
    /// Robots in the largest cluster at the end.
    pub largest_cluster_end: usize,
    /// Mean number of robots in the largest cluster over the window.
    pub largest_cluster_mean: f64,
    /// Mean alignment over the window, in [0, 1].
    pub alignment_mean: f64,
    /// The centre's mean speed over the window, a share of full speed (≥ 0): the mean of
    /// [`CentreTravel`]'s S_t, its displacement over the last 50 steps.
    pub centre_speed: f64,
    /// The same over the last 200 steps ([`LONG_CENTRE_WINDOW_STEPS`], 20 s): the mean of
    /// the centroid's displacement over 200 steps, a share of the 200 full-speed steps.
    pub centre_speed_20s: f64,
    /// Times two bodies began touching.
    pub robot_contacts: u64,
    /// Times a body began touching the world.
    pub wall_contacts: u64,
    /// Covered cells / cells reachable from any robot's start, in [0, 1].
    pub team_coverage: f64,
    /// Reachable cells some path covered.
    pub team_covered_cells: usize,
    /// Cells reachable from any robot's start.
    pub team_reachable_cells: usize,
    /// The team's zone visits, all zones together.
    pub zone_visits: u32,
}

/// The running group measures of one episode: fed every robot's pose at the end of each
/// step in order (step 0, the starts, first), it gives the episode's [`GroupMeasures`].
#[derive(Debug)]
pub struct GroupMeter<'a> {
    scene: &'a Scene,
    radius_mm: f64,
    link_mm: f64,
    full_step_mm: f64,
    /// The centre's travel over 50 and over 200 steps, from the start's centre on (none
    /// before the first call).
    travel: Option<[CentreTravel; 2]>,
    /// The first step of the window.
    window_from: u64,
    coverage: Coverage<'a>,
    /// Steps observed (the next step's number).
    next_step: u64,
    last_poses: Vec<Pose>,
    radius_start_mm: f64,
    last: Option<GroupState>,
    window_steps: u64,
    radius_sum_mm: f64,
    radius_max_mm: f64,
    cluster_sum: f64,
    alignment_sum: f64,
    speed_sum: f64,
    speed_20s_sum: f64,
    /// Pairs (i < j) touching at the last step, sorted.
    touching_pairs: Vec<(usize, usize)>,
    touching_world: Vec<bool>,
    robot_contacts: u64,
    wall_contacts: u64,
}

impl<'a> GroupMeter<'a> {
    /// A meter for an episode of `opts.steps` steps of bodies of `radius_mm` in `scene`,
    /// full speed `max_speed` pulse units, coverage on `grid` over `reachable` within
    /// `opts.coverage_mm`, the window and link of `group`.
    pub fn new(
        scene: &'a Scene,
        grid: &'a FreeGrid,
        reachable: &'a Reachable,
        radius_mm: f32,
        max_speed: i32,
        opts: &AnalysisOptions,
        group: &GroupOptions,
    ) -> Self {
        let steps = opts.steps;
        let window = group.window_steps.unwrap_or_else(|| default_window(steps)).clamp(1, steps.max(1));
        Self {
            scene,
            radius_mm: f64::from(radius_mm),
            link_mm: group.link_mm,
            full_step_mm: f64::from(max_speed) * UNIT_MM_PER_S * STEP_S,
            travel: None,
            window_from: steps.saturating_sub(window) + 1,
            coverage: Coverage::new(grid, reachable, opts.coverage_mm),
            next_step: 0,
            last_poses: Vec::new(),
            radius_start_mm: 0.0,
            last: None,
            window_steps: 0,
            radius_sum_mm: 0.0,
            radius_max_mm: 0.0,
            cluster_sum: 0.0,
            alignment_sum: 0.0,
            speed_sum: 0.0,
            speed_20s_sum: 0.0,
            touching_pairs: Vec::new(),
            touching_world: Vec::new(),
            robot_contacts: 0,
            wall_contacts: 0,
        }
    }

    /// Take every robot's pose at the end of the next step (the first call: the starts).
    pub fn observe(&mut self, poses: &[Pose]) {
        let step = self.next_step;
        self.next_step += 1;
        for (i, p) in poses.iter().enumerate() {
            let from = self.last_poses.get(i).map(|q| (q.x_mm, q.y_mm));
            self.coverage.add_move(from, p.x_mm, p.y_mm);
        }
        let Some(state) = GroupState::of(poses) else { return };
        // Contacts: the pairs and bodies touching now, counted when they were not before.
        let touch = 2.0 * self.radius_mm + f64::from(CONTACT_MM);
        let mut pairs = Vec::new();
        for i in 0..poses.len() {
            for j in i + 1..poses.len() {
                if math::hypot(poses[i].x_mm - poses[j].x_mm, poses[i].y_mm - poses[j].y_mm) < touch {
                    pairs.push((i, j));
                }
            }
        }
        let world: Vec<bool> = poses
            .iter()
            .map(|p| {
                let c = parry2d::math::Vector::new(p.x_mm as f32, p.y_mm as f32);
                f64::from(self.scene.clearance_mm(c)) - self.radius_mm < f64::from(CONTACT_MM)
            })
            .collect();
        if step > 0 {
            self.robot_contacts +=
                pairs.iter().filter(|p| self.touching_pairs.binary_search(p).is_err()).count() as u64;
            self.wall_contacts +=
                world.iter().zip(&self.touching_world).filter(|&(&now, &before)| now && !before).count() as u64;
        } else {
            self.radius_start_mm = state.radius_mm;
        }
        self.touching_pairs = pairs;
        self.touching_world = world;
        let speed = match &mut self.travel {
            Some([short, long]) => [short.step(state.centre_mm), long.step(state.centre_mm)],
            None => {
                self.travel = Some(
                    [CENTRE_WINDOW_STEPS, LONG_CENTRE_WINDOW_STEPS]
                        .map(|w| CentreTravel::new(state.centre_mm, self.full_step_mm, w)),
                );
                [0.0; 2]
            }
        };
        if step >= self.window_from {
            self.window_steps += 1;
            self.radius_sum_mm += state.radius_mm;
            self.radius_max_mm = self.radius_max_mm.max(state.radius_mm);
            self.cluster_sum += largest_cluster(poses, self.link_mm) as f64;
            self.alignment_sum += state.alignment;
            self.speed_sum += speed[0];
            self.speed_20s_sum += speed[1];
        }
        self.last = Some(state);
        self.last_poses.clear();
        self.last_poses.extend_from_slice(poses);
    }

    /// The episode's measures, with the team's `zone_visits`.
    pub fn finish(self, zone_visits: u32) -> GroupMeasures {
        let n = self.window_steps.max(1) as f64;
        GroupMeasures {
            window_steps: self.window_steps,
            radius_start_mm: self.radius_start_mm,
            radius_end_mm: self.last.map_or(0.0, |s| s.radius_mm),
            radius_mean_mm: self.radius_sum_mm / n,
            radius_max_mm: self.radius_max_mm,
            largest_cluster_end: largest_cluster(&self.last_poses, self.link_mm),
            largest_cluster_mean: self.cluster_sum / n,
            alignment_mean: self.alignment_sum / n,
            centre_speed: self.speed_sum / n,
            centre_speed_20s: self.speed_20s_sum / n,
            robot_contacts: self.robot_contacts,
            wall_contacts: self.wall_contacts,
            team_coverage: self.coverage.share(),
            team_covered_cells: self.coverage.covered_count(),
            team_reachable_cells: self.coverage.reachable_count(),
            zone_visits,
        }
    }
}

/// Group measures of several episodes: means, and sums for counts.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupSummary {
    /// Episodes.
    pub episodes: usize,
    /// Mean [`GroupMeasures::radius_start_mm`].
    pub radius_start_mm: f64,
    /// Mean [`GroupMeasures::radius_end_mm`].
    pub radius_end_mm: f64,
    /// Mean [`GroupMeasures::radius_mean_mm`].
    pub radius_mean_mm: f64,
    /// Largest [`GroupMeasures::radius_max_mm`].
    pub radius_max_mm: f64,
    /// Mean [`GroupMeasures::largest_cluster_end`].
    pub largest_cluster_end: f64,
    /// Mean [`GroupMeasures::largest_cluster_mean`].
    pub largest_cluster_mean: f64,
    /// Mean [`GroupMeasures::alignment_mean`].
    pub alignment_mean: f64,
    /// Mean [`GroupMeasures::centre_speed`].
    pub centre_speed: f64,
    /// Mean [`GroupMeasures::centre_speed_20s`].
    pub centre_speed_20s: f64,
    /// Robot contacts, all episodes.
    pub robot_contacts: u64,
    /// Wall contacts, all episodes.
    pub wall_contacts: u64,
    /// Mean team coverage.
    pub team_coverage: f64,
    /// Zone visits, all episodes.
    pub zone_visits: u64,
}

impl GroupSummary {
    /// The summary of `episodes` (all zeros for none).
    pub fn of<'e>(episodes: impl IntoIterator<Item = &'e GroupMeasures>) -> Self {
        let list: Vec<&GroupMeasures> = episodes.into_iter().collect();
        let n = list.len();
        let mean = |f: fn(&GroupMeasures) -> f64| super::mean_of(&list, f);
        Self {
            episodes: n,
            radius_start_mm: mean(|g| g.radius_start_mm),
            radius_end_mm: mean(|g| g.radius_end_mm),
            radius_mean_mm: mean(|g| g.radius_mean_mm),
            radius_max_mm: list.iter().map(|g| g.radius_max_mm).fold(0.0, f64::max),
            largest_cluster_end: mean(|g| g.largest_cluster_end as f64),
            largest_cluster_mean: mean(|g| g.largest_cluster_mean),
            alignment_mean: mean(|g| g.alignment_mean),
            centre_speed: mean(|g| g.centre_speed),
            centre_speed_20s: mean(|g| g.centre_speed_20s),
            robot_contacts: list.iter().map(|g| g.robot_contacts).sum(),
            wall_contacts: list.iter().map(|g| g.wall_contacts).sum(),
            team_coverage: mean(|g| g.team_coverage),
            zone_visits: list.iter().map(|g| u64::from(g.zone_visits)).sum(),
        }
    }
}

/// One team episode: the group's measures (its robots' are in [`TeamReport::robots`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TeamEpisode {
    /// The start robot 0 stood on.
    pub start: usize,
    /// The trial, 0-based.
    pub trial: u32,
    /// The episode's seed.
    pub seed: u64,
    /// The free cells reachable from robot `i`'s start: its coverage's denominator.
    pub reachable_cells: Vec<usize>,
    /// The group's measures.
    pub group: GroupMeasures,
}

/// Everything [`analyze_team`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamReport {
    /// Every robot's measures, as a lone robot's report holds them: episode by episode, and
    /// robot by robot within an episode ([`TeamReport::robots_of`]; each robot's coverage is
    /// of the cells reachable from its own start, zone visits its own entries); the starts'
    /// summaries and the total are over every robot's episodes.
    pub robots: Report,
    /// The team's episodes, in order.
    pub episodes: Vec<TeamEpisode>,
    /// The group measures of each start's episodes, in the order of `robots.starts`.
    pub starts: Vec<GroupSummary>,
    /// Every episode's group measures.
    pub group: GroupSummary,
    /// With [`GroupOptions::keep_first_paths`]: each robot's step records of the first
    /// episode (step 0 first).
    pub first_paths: Vec<Vec<StepRecord>>,
}

impl TeamReport {
    /// Each robot's measures in episode `k` (robot order). Panics if there is no episode `k`.
    pub fn robots_of(&self, k: usize) -> &[EpisodeMeasures] {
        let n = self.episodes[k].reachable_cells.len();
        &self.robots.episodes[k * n..(k + 1) * n]
    }
}

/// The index in `components` of the cells reachable from (`x_mm`, `y_mm`), found and added
/// when none of them holds the point's cell.
fn component_of(
    grid: &FreeGrid,
    components: &mut Vec<Reachable>,
    x_mm: f64,
    y_mm: f64,
) -> Result<usize, AnalysisError> {
    let cell = grid.cell_of(x_mm, y_mm);
    if let Some(k) = components.iter().position(|c| c.contains(cell)) {
        return Ok(k);
    }
    components.push(grid.reachable_from(x_mm, y_mm).ok_or(AnalysisError::NoFreeSpace)?);
    Ok(components.len() - 1)
}

/// The distinct values of `indices`, in increasing order.
fn unique(indices: &[usize]) -> impl Iterator<Item = usize> {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    v.into_iter()
}

/// [`super::analyze`] for a team of `group.robots` clones of `network`.
pub fn analyze_team(
    world: &World,
    scene: &Scene,
    ir: &dyn SensorModel,
    sim: SimConfig,
    network: &Network,
    opts: &AnalysisOptions,
    group: &GroupOptions,
) -> Result<TeamReport, AnalysisError> {
    let controller = NetController::new(network.clone())?;
    analyze_team_controller(world, scene, ir, sim, &controller, opts, group)
}

/// [`analyze_team`] for any controller: each robot of each episode drives a fresh clone.
pub fn analyze_team_controller<C: Controller + Clone>(
    world: &World,
    scene: &Scene,
    ir: &dyn SensorModel,
    sim: SimConfig,
    controller: &C,
    opts: &AnalysisOptions,
    group: &GroupOptions,
) -> Result<TeamReport, AnalysisError> {
    let n = crate::sim::team::check_robots(group.robots).map_err(|e| AnalysisError::Option(format!("robots {e}")))?;
    if !(group.link_mm.is_finite() && group.link_mm >= 0.0) {
        return Err(AnalysisError::Option(format!(
            "the link distance must be a finite number of mm, 0 or more, not {}",
            group.link_mm
        )));
    }
    if group.window_steps == Some(0) {
        return Err(AnalysisError::Option("the window needs at least 1 step".into()));
    }
    let sim = SimConfig { relocate_zones: opts.relocate_zones, ..sim };
    let Setup { grid, world, chosen, random_starts, radius_mm } = Setup::new(world, scene, &sim, opts)?;
    let mut episodes = Vec::with_capacity(chosen.len() * opts.trials as usize);
    let mut robots = Vec::with_capacity(chosen.len() * opts.trials as usize * n);
    let mut starts = Vec::with_capacity(chosen.len());
    let mut groups = Vec::with_capacity(chosen.len());
    let mut first_paths = Vec::new();
    // The free space's parts found so far: the robots of a team, and of every episode,
    // mostly start in the same part (a flood fill of a large arena costs more than a step).
    let mut components: Vec<Reachable> = Vec::new();
    for &index in &chosen {
        let start = world.starts[index];
        // A world without starts: robot 0 on its drawn start, the others on random poses; with
        // a `scatter` radius, every robot as the team places itself there (the drawn start
        // then only numbers and seeds the episodes).
        let alone;
        let (team_world, choice) = if random_starts {
            let starts = if world.scatter_mm.is_some() { Vec::new() } else { vec![start] };
            alone = World { starts, ..(*world).clone() };
            (&alone, if alone.starts.is_empty() { StartChoice::Random } else { StartChoice::Index(0) })
        } else {
            (&*world, StartChoice::Index(index))
        };
        let first = episodes.len();
        for trial in 0..opts.trials {
            let seed = stream_seed(opts.seed, Stream::Analysis { start: index as u64, trial: u64::from(trial) });
            let mut team = Team::new(team_world, scene, ir, sim.clone(), n, choice, seed)?;
            let mut reach = Vec::with_capacity(n);
            for i in 0..n {
                let p = team.pose(i);
                reach.push(component_of(&grid, &mut components, p.x_mm, p.y_mm)?);
            }
            let (components, reach) = (&components, &reach);
            let union = Reachable::union(unique(reach).map(|k| &components[k])).ok_or(AnalysisError::NoFreeSpace)?;
            let max_speed = team.max_speed();
            let mut meters: Vec<EpisodeMeter<'_>> = reach
                .iter()
                .map(|&k| EpisodeMeter::new(scene, &grid, &components[k], radius_mm, max_speed, opts))
                .collect();
            let mut meter = GroupMeter::new(scene, &grid, &union, radius_mm, max_speed, opts, group);
            let keep = group.keep_first_paths && episodes.is_empty();
            let mut paths = vec![Vec::new(); if keep { n } else { 0 }];
            let mut zone_entries = vec![0u32; n];
            let mut poses = vec![team.pose(0); n];
            let mut controllers = vec![controller.clone(); n];
            let summary = run_team_episode(&mut team, &mut controllers, opts.steps, false, |i, r| {
                meters[i].observe(r);
                zone_entries[i] += r.zones_entered.len() as u32;
                poses[i] = r.pose;
                if i == n - 1 {
                    meter.observe(&poses);
                }
                if keep {
                    paths[i].push(r.clone());
                }
            });
            if keep {
                first_paths = paths;
            }
            robots.extend(
                meters
                    .into_iter()
                    .enumerate()
                    .map(|(i, m)| m.finish(index, trial, seed, zone_entries[i], summary.distances_mm[i])),
            );
            let group = meter.finish(summary.zone_visits.iter().sum());
            let reachable_cells = reach.iter().map(|&k| components[k].count()).collect();
            episodes.push(TeamEpisode { start: index, trial, seed, reachable_cells, group });
        }
        let k = component_of(&grid, &mut components, start.position.x_mm, start.position.y_mm)?;
        let reachable_cells = components[k].count();
        let summary = Aggregate::of(&robots[first * n..]);
        starts.push(StartReport { index, start, reachable_cells, summary });
        groups.push(GroupSummary::of(episodes[first..].iter().map(|e| &e.group)));
    }
    let total = Aggregate::of(&robots);
    Ok(TeamReport {
        robots: Report { episodes: robots, starts, total, grid: GridInfo::of(&grid), random_starts },
        group: GroupSummary::of(episodes.iter().map(|e| &e.group)),
        episodes,
        starts: groups,
        first_paths,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Proximity;
    use crate::sim::Body;
    use crate::sim::sensor::GeometricIr;
    use crate::world::{Point, Start};
    use std::f64::consts::PI;

    fn at(x_mm: f64, y_mm: f64, heading_rad: f64) -> Pose {
        Pose { x_mm, y_mm, heading_rad }
    }

    /// Both wheels at full speed ahead, whatever the sensors read.
    #[derive(Debug, Clone)]
    struct Ahead;

    impl Controller for Ahead {
        fn speeds(&mut self, _: &Proximity) -> (f32, f32) {
            (0.5, 0.5)
        }
    }

    #[test]
    fn a_hand_made_episode_gives_its_group_measures() {
        // Three robots on a line across a 1 m square, five records (steps 0 to 4), a window
        // of the last 2 steps.
        let world = World::empty(1000.0, 1000.0);
        let scene = Scene::new(&world, 85.0);
        let grid = FreeGrid::new(&scene, 35.0, 10.0);
        let reachable = grid.reachable_from(500.0, 500.0).expect("free");
        let opts = AnalysisOptions { steps: 4, ..AnalysisOptions::default() };
        let group = GroupOptions { robots: 3, window_steps: Some(2), ..GroupOptions::default() };
        let mut meter = GroupMeter::new(&scene, &grid, &reachable, 35.0, 10, &opts, &group);
        let steps = [
            [at(200.0, 500.0, 0.0), at(500.0, 500.0, 0.0), at(800.0, 500.0, 0.0)],
            [at(300.0, 500.0, 0.0), at(500.0, 500.0, 0.0), at(700.0, 500.0, 0.0)],
            // 0 and 1 touch (70 mm apart); 2 touches the right wall (its edge at 1000).
            [at(430.0, 500.0, 0.0), at(500.0, 500.0, 0.0), at(965.0, 500.0, 0.0)],
            // Apart again; 2 turned round. Window: this step and the next.
            [at(400.0, 500.0, 0.0), at(500.0, 500.0, 0.0), at(900.0, 500.0, PI)],
            // 0-1 touch again, and 1-2 for the first time: a chain of three.
            [at(430.0, 500.0, 0.0), at(500.0, 500.0, 0.0), at(570.0, 500.0, PI)],
        ];
        for poses in &steps {
            meter.observe(poses);
        }
        let g = meter.finish(4);
        assert_eq!(g.window_steps, 2);
        assert!((g.radius_start_mm - 300.0).abs() < 1e-9, "{g:?}");
        assert!((g.radius_end_mm - 70.0).abs() < 1e-9, "{g:?}");
        assert!((g.radius_mean_mm - (300.0 + 70.0) / 2.0).abs() < 1e-9, "{g:?}");
        assert!((g.radius_max_mm - 300.0).abs() < 1e-9, "{g:?}");
        // Step 3: 0-1 linked (100 mm), 2 alone; step 4: all three.
        assert_eq!(g.largest_cluster_end, 3);
        assert!((g.largest_cluster_mean - 2.5).abs() < 1e-12);
        assert!((g.alignment_mean - 1.0 / 3.0).abs() < 1e-12, "{g:?}");
        // The centroid starts at x = 500 and is at 600 at step 3, back at 500 at step 4: over
        // the window's two steps S = 100 / (3 v Δt), then 0 (the displacement from the start,
        // the window of 50 steps not yet full), however far it went in between.
        let full_step_mm = 10.0 * UNIT_MM_PER_S * STEP_S;
        assert!((g.centre_speed - (100.0 / (3.0 * full_step_mm) + 0.0) / 2.0).abs() < 1e-9, "{g:?}");
        assert_eq!(g.centre_speed_20s, g.centre_speed, "neither window is full yet");
        assert_eq!((g.robot_contacts, g.wall_contacts), (3, 1));
        assert!(g.team_coverage > 0.0 && g.team_covered_cells <= g.team_reachable_cells, "{g:?}");
        assert_eq!((g.team_reachable_cells, g.zone_visits), (reachable.count(), 4));
    }

    /// A 2 x 0.4 m corridor with a start at each end, facing each other.
    fn facing() -> World {
        let mut w = World::empty(2000.0, 400.0);
        w.starts.push(Start { position: Point::new(100.0, 200.0), heading_deg: 0.0 });
        w.starts.push(Start { position: Point::new(1900.0, 200.0), heading_deg: 180.0 });
        w
    }

    fn team_run(world: &World, robots: usize, opts: &AnalysisOptions) -> TeamReport {
        let ir = GeometricIr::default();
        let scene = Scene::new(world, Body::default().scene_reach_mm(&ir));
        let sim = SimConfig { motor_noise: 0.0, ..SimConfig::default() };
        let group = GroupOptions { robots, keep_first_paths: true, ..GroupOptions::default() };
        analyze_team_controller(world, &scene, &ir, sim, &Ahead, opts, &group).expect("analysis")
    }

    #[test]
    fn two_robots_driving_at_each_other_meet_once_and_stay() {
        // 1.73 m between their bodies, 8 mm a step each: they meet in the middle at step
        // 109 and push against each other for the rest of the 300 steps.
        let opts = AnalysisOptions { steps: 300, starts: Some(vec![0]), ..AnalysisOptions::default() };
        let r = team_run(&facing(), 2, &opts);
        let e = &r.episodes[0];
        let g = &e.group;
        assert_eq!((g.robot_contacts, g.wall_contacts), (1, 0), "{g:?}");
        for m in r.robots_of(0) {
            assert_eq!(m.hits, 1, "the other robot is a contact, as a wall is: {m:?}");
            assert!(m.steps_lived > 100 && m.steps_lived < 120, "{m:?}");
        }
        assert!((g.radius_start_mm - 900.0).abs() < 1e-9, "{g:?}");
        assert!((g.radius_end_mm - 35.0).abs() < 0.01, "{g:?}");
        assert_eq!(g.largest_cluster_end, 2);
        assert!(g.alignment_mean < 1e-9, "they face each other: {g:?}");
        assert!(g.centre_speed < 1e-6 && g.window_steps == 100, "{g:?}");
        // Their paths together cover the corridor's middle band from end to end.
        let each = r.robots_of(0);
        assert!(g.team_covered_cells > each[0].covered_cells + each[1].covered_cells / 2, "{g:?}");
        assert_eq!(r.first_paths.len(), 2);
        assert!(r.first_paths.iter().all(|p| p.len() == 301));
    }

    #[test]
    fn a_team_of_one_is_the_lone_robot() {
        let opts = AnalysisOptions { steps: 120, trials: 2, ..AnalysisOptions::default() };
        let world = facing();
        let ir = GeometricIr::default();
        let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
        let lone =
            super::super::analyze_controller(&world, &scene, &ir, SimConfig::default(), &Ahead, &opts).expect("lone");
        let group = GroupOptions::default();
        let team =
            analyze_team_controller(&world, &scene, &ir, SimConfig::default(), &Ahead, &opts, &group).expect("team");
        assert_eq!(team.robots, lone);
        assert_eq!(team.robots_of(1), &lone.episodes[1..2]);
        let g = &team.episodes[0].group;
        assert_eq!((g.radius_end_mm, g.largest_cluster_end, g.robot_contacts), (0.0, 1, 0));
    }

    #[test]
    fn a_world_without_starts_puts_the_others_on_random_free_poses() {
        let opts = AnalysisOptions { steps: 10, random_starts: 2, ..AnalysisOptions::default() };
        let a = team_run(&World::empty(1500.0, 1500.0), 4, &opts);
        assert!(a.robots.random_starts && a.episodes.len() == 2);
        // Robot 0 stands on the drawn start; the others not on the other drawn start (as the
        // team would put them in a world with starts) but on poses of their own.
        let (s0, s1) = (a.robots.starts[0].start.position, a.robots.starts[1].start.position);
        let first: Vec<Pose> = a.first_paths.iter().map(|p| p[0].pose).collect();
        assert_eq!((first[0].x_mm, first[0].y_mm), (s0.x_mm, s0.y_mm));
        assert!(first[1..].iter().all(|p| (p.x_mm, p.y_mm) != (s1.x_mm, s1.y_mm)), "{first:?}");
        assert_eq!(a.robots_of(1).len(), 4);
        assert_eq!(a, team_run(&World::empty(1500.0, 1500.0), 4, &opts), "the same seed, the same report");
    }
}
