//! A team: several simulated Kheperas in one world, each an obstacle to the others.
//!
//! Every robot reads the world as a lone [`SimRobot`] does and the other robots' bodies as
//! round posts of their diameter, moving, through the same sensor model
//! ([`SensorModel::proximity_among`]); and every body is solid to the others, a contact
//! stopping a robot as a wall does.
//!
//! A step is simultaneous: all robots read (the readings of the step are those taken at
//! the end of the previous one), all move, then contacts between robots are resolved.
//! Each robot first moves against the world and the others' poses at the start of the step.
//! Two robots whose new bodies overlap are both put back and moved again, one after the
//! other in robot order, against the poses then in place; every other robot keeps its
//! motion. The result depends on the robots' order and seeds only, never on a thread count:
//! each robot draws from its own generator.
//!
//! Robot 0 of a team is a [`SimRobot`] with the same seed: one robot alone gives the same
//! episode, step by step, as [`SimRobot`] does. Zones are the team's: a zone counts a visit
//! when any robot enters it, and a relocated zone moves for all (the finder's generator
//! draws the new place).
//!
//! Each robot is the lone robot's core (`sim/robot_core.rs`): its wheels, motor noise,
//! motion, counts and readings are the lone robot's code; the team adds the others' bodies.
//!
//! Other robots are found through a uniform grid of the robots' centres, rebuilt once a
//! step, so a step costs time in proportion to the robots, not to their pairs (a small
//! team checks every pair, which costs less than the grid's upkeep): once a step,
//! each robot's neighbours (the robots near enough to matter to its motion) are listed,
//! and the same lists serve the contacts between robots and the readings after the motion.

use parry2d::math::Vector;
use rand::RngExt;

#[cfg(doc)]
use super::SimRobot;
use super::collision::{CONTACT_MM, is_free};
use super::kinematics::wrap_angle;
use super::robot_core::{RobotCore, centre};
use super::scene::Obstacle;
use super::sensor::{Lamps, SensorModel};
use super::simulated::start_pose;
use super::zones::Zones;
use super::{Body, Pose, Scene, SimConfig, SimRng, StartChoice, StartError};
use crate::math;
use crate::robot::{ProximityRaw, STEP_S, clamp_max_speed};
use crate::seed::{Stream, stream_seed};
use crate::world::World;

/// Most tries at a random free pose for a robot beyond the world's starts.
const POSE_TRIES: u32 = 100_000;

/// Most placements of a team drawn for a world's `scatter` radius before giving up.
const SCATTER_TRIES: u64 = 1000;

/// Energy a robot spends per millimetre its wheels roll (the mean of the two wheels'
/// distances): a full charge lasts 10 m of driving, about 2 minutes at 10 units.
pub const ENERGY_PER_MM: f64 = 1.0 / 10_000.0;

/// Energy a robot gains per second while its body touches a zone: an empty robot refills in
/// 10 s.
pub const ENERGY_REFILL_PER_S: f64 = 0.1;

/// One robot of a team: the lone robot's core, and what only a team's robot has.
#[derive(Debug)]
struct Member {
    core: RobotCore,
    /// Stopped for good (an evaluation's robot after its hit): does not move.
    halted: bool,
    energy: f64,
    /// Seconds of its own motion since its body last touched a zone (0 in the motion that
    /// touched one, infinite if it never has): what the ground sensor reads.
    since_zone_s: f64,
}

/// A uniform grid of the robots' centres: each cell lists the robots whose centre is in it.
#[derive(Debug, Clone)]
struct Grid {
    /// 1 / the cell's side, 1/mm.
    per_mm: f32,
    /// The last column's and row's index.
    last: (i32, i32),
    cols: usize,
    rows: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    /// Scratch of `rebuild`.
    next: Vec<u32>,
}

impl Grid {
    fn new(width_mm: f32, height_mm: f32, cell_mm: f32) -> Self {
        let cols = ((width_mm / cell_mm).ceil() as usize).max(1);
        let rows = ((height_mm / cell_mm).ceil() as usize).max(1);
        let start = vec![0; cols * rows + 1];
        let last = |n: usize| i32::try_from(n - 1).unwrap_or(i32::MAX);
        let per_mm = 1.0 / cell_mm;
        Self {
            per_mm,
            last: (last(cols), last(rows)),
            cols,
            rows,
            start,
            items: Vec::new(),
            cell_of: Vec::new(),
            next: Vec::new(),
        }
    }

    #[inline]
    fn cell(&self, p: Vector) -> (usize, usize) {
        // Float-to-int casts saturate (NaN gives 0): points outside the arena use the border
        // cells. (To i32, not usize: a few instructions fewer on x86-64.)
        let col = ((p.x * self.per_mm) as i32).clamp(0, self.last.0) as usize;
        let row = ((p.y * self.per_mm) as i32).clamp(0, self.last.1) as usize;
        (col, row)
    }

    /// Sort the centres into the cells (counting sort: robot order within a cell).
    fn rebuild(&mut self, centres: impl Iterator<Item = Vector> + Clone) {
        self.start.fill(0);
        self.cell_of.clear();
        for p in centres.clone() {
            let (c, r) = self.cell(p);
            let cell = r * self.cols + c;
            self.cell_of.push(cell as u32);
            self.start[cell + 1] += 1;
        }
        for c in 0..self.cols * self.rows {
            self.start[c + 1] += self.start[c];
        }
        self.items.resize(self.cell_of.len(), 0);
        self.next.clear();
        self.next.extend_from_slice(&self.start);
        for (i, &cell) in self.cell_of.iter().enumerate() {
            let at = &mut self.next[cell as usize];
            self.items[*at as usize] = i as u32;
            *at += 1;
        }
    }

    /// Every robot in the cells that a square of half side `within_mm` about `p` meets
    /// (a superset of those within `within_mm`), in cell order, to `visit`.
    #[inline]
    fn visit(&self, p: Vector, within_mm: f32, mut visit: impl FnMut(u32)) {
        let (lo_c, lo_r) = self.cell(p - Vector::splat(within_mm));
        let (hi_c, hi_r) = self.cell(p + Vector::splat(within_mm));
        for r in lo_r..=hi_r {
            let row = r * self.cols;
            let cells = self.start[row + lo_c] as usize..self.start[row + hi_c + 1] as usize;
            self.items[cells].iter().for_each(|&j| visit(j));
        }
    }

    /// The robots after the one at `pos` of the grid's order (cell by cell, in robot order
    /// within a cell: `items`), whose centre is `p`, in the cells that a square of half side
    /// `within_mm` about `p` meets, to `visit`, in that order, a row of cells at a time: the
    /// rows of the square from its own row on, the rest of its own row's cells from its own
    /// place.
    #[inline]
    fn visit_later(&self, pos: usize, p: Vector, within_mm: f32, mut visit: impl FnMut(&[u32])) {
        let own_row = (self.cell_of[self.items[pos] as usize] as usize) / self.cols;
        let (lo_c, _) = self.cell(p - Vector::splat(within_mm));
        let (hi_c, hi_r) = self.cell(p + Vector::splat(within_mm));
        let mut from = pos + 1;
        for r in own_row..=hi_r {
            let row = r * self.cols;
            let to = self.start[row + hi_c + 1] as usize;
            visit(&self.items[from.min(to)..to]);
            if r < hi_r {
                from = self.start[row + self.cols + lo_c] as usize;
            }
        }
    }

    /// [`Grid::visit`]'s robots into `out`.
    fn around(&self, p: Vector, within_mm: f32, out: &mut Vec<u32>) {
        out.clear();
        self.visit(p, within_mm, |j| out.push(j));
    }
}

/// Each robot's neighbours: robot `i`'s are `items[start[i]..start[i + 1]]`, in grid order.
#[derive(Debug, Clone, Default)]
struct Neighbours {
    start: Vec<u32>,
    items: Vec<u32>,
    /// Scratch of the grid's search: each pair of neighbours once, the one earlier in the
    /// grid's order first, in the order found; and where each robot's list fills next.
    pairs: Vec<(u32, u32)>,
    next: Vec<u32>,
}

impl Neighbours {
    #[inline]
    fn of(&self, i: usize) -> &[u32] {
        &self.items[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// Whether a body at `pose` touches the world (a wall, a box, a cylinder, the arena's edge):
/// its clearance to the world is within [`CONTACT_MM`], the gap at which a motion stops in
/// contact. A body touching only other robots does not.
pub fn touches_world(scene: &Scene, body: &Body, pose: &Pose) -> bool {
    scene.clearance_mm(centre(pose)) - body.radius_mm() < CONTACT_MM
}

/// Several simulated Kheperas in one world (see the module documentation). An episode is a
/// pure function of (world, sensor model, config, robots, controllers, seed, start).
#[derive(Debug)]
pub struct Team<'a> {
    scene: &'a Scene,
    world: &'a World,
    ir: &'a dyn SensorModel,
    body: Body,
    /// How far from a robot's centre another robot's centre can be and still be seen: the
    /// body's radius, the sensors' range and the other's radius, mm.
    sight_mm: f32,
    config: SimConfig,
    members: Vec<Member>,
    zones: Zones,
    /// The robots' centres sorted into cells; none for a team below [`GRID_FROM`] robots.
    grid: Option<Grid>,
    /// Each robot's neighbours, listed once a step from the grid.
    neighbours: Neighbours,
    /// Whether each robot's last motion ended in contact.
    hits: Vec<bool>,
    /// Scratch: robot indices near a point, every robot's centre (packed, for the neighbour
    /// search and the discs; as the last motion left them), centres, rear axes and discs of
    /// the other robots, and a
    /// step's wheel speeds, motions, conflicts and positions while they are resolved.
    near: Vec<u32>,
    centres: Vec<Vector>,
    pts: Vec<Vector>,
    backs: Vec<Vector>,
    discs: Vec<Obstacle>,
    wheels: Vec<(f64, f64)>,
    moved: Vec<(Pose, bool)>,
    conflict: Vec<bool>,
    current: Vec<Vector>,
}

impl<'a> Team<'a> {
    /// Put `robots` (at least 1) robots in `world` (whose scene is `scene`). Robot 0 starts
    /// as a lone [`SimRobot`] with `seed` and `start` would; the others on distinct world
    /// starts (after `start`'s index in file order, or drawn at random), then, when the
    /// world has too few starts free, on random free poses. In a world without starts that
    /// has a `scatter` radius ([`World::scatter_mm`]), a team of two or more is placed again,
    /// from the seeds of [`Stream::Scatter`] attempts 1, 2, ..., until its group radius (the
    /// farthest centre from the centroid) is at least that radius: deterministic from `seed`,
    /// and the first placement is kept when it is spread enough.
    pub fn new(
        world: &'a World,
        scene: &'a Scene,
        ir: &'a dyn SensorModel,
        config: SimConfig,
        robots: usize,
        start: StartChoice,
        seed: u64,
    ) -> Result<Self, StartError> {
        let body = Body::new(config.model);
        let radius = body.radius_mm();
        let (w, h) = scene.size_mm();
        let mut members = place(world, scene, &body, &config, robots, start, seed)?;
        if let Some(min_mm) = world.scatter_mm.filter(|_| world.starts.is_empty() && members.len() > 1) {
            let mut attempt = 0;
            while group_radius_mm(&members) < min_mm {
                attempt += 1;
                if attempt > SCATTER_TRIES {
                    return Err(StartError::NoScatter { radius_mm: min_mm });
                }
                let again = stream_seed(seed, Stream::Scatter { attempt });
                members = place(world, scene, &body, &config, robots, start, again)?;
            }
        }
        let starts: Vec<Vector> = members.iter().map(|m| m.core.centre).collect();
        let zones = Zones::new(&world.zones, config.relocate_zones, &starts, radius);
        for (i, m) in members.iter_mut().enumerate() {
            if zones.touching(i) {
                m.since_zone_s = 0.0;
            }
        }
        // A cell at least as wide as the farthest a robot looks for another (the scene's
        // reach: its radius and sensor range, plus the other's radius), and wider when the
        // robots are few for the arena, so a step's rebuild of the grid costs about a cell
        // per robot.
        let cell_mm = (scene.reach_mm() + radius).max((w * h / members.len() as f32).sqrt());
        let grid = (members.len() >= GRID_FROM).then(|| Grid::new(w, h, cell_mm));
        let mut team = Self {
            scene,
            world,
            ir,
            body,
            sight_mm: 2.0 * radius + ir.range_mm(),
            config: SimConfig { max_speed: clamp_max_speed(config.max_speed), ..config },
            members,
            zones,
            grid,
            neighbours: Neighbours::default(),
            hits: Vec::new(),
            near: Vec::new(),
            centres: Vec::new(),
            pts: Vec::new(),
            backs: Vec::new(),
            discs: Vec::new(),
            wheels: Vec::new(),
            moved: Vec::new(),
            conflict: Vec::new(),
            current: Vec::new(),
        };
        team.rebuild_grid();
        team.find_neighbours(team.sight_mm + 1.0);
        team.sense_all();
        Ok(team)
    }

    /// Robots in the team.
    #[inline]
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether the team is empty (never: a team has at least one robot).
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// The body every robot has.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// Full speed, pulse units.
    #[inline]
    pub fn max_speed(&self) -> i32 {
        self.config.max_speed
    }

    /// Robot `i`'s pose. Panics if there is no robot `i` (as indexing does).
    #[inline]
    pub fn pose(&self, i: usize) -> Pose {
        self.members[i].core.pose
    }

    /// Robot `i`'s readings of the step, raw.
    #[inline]
    pub fn proximity(&self, i: usize) -> ProximityRaw {
        self.members[i].core.proximity
    }

    /// Robot `i`'s wheel speeds set, pulse units (left, right).
    #[inline]
    pub fn speed_units(&self, i: usize) -> (i32, i32) {
        self.members[i].core.speed_units
    }

    /// Set robot `i`'s wheel speeds, pulse units, clamped to ±[`Team::max_speed`].
    #[inline]
    pub fn set_speed_units(&mut self, i: usize, left: i32, right: i32) {
        self.members[i].core.set_speed_units(left, right, self.config.max_speed);
    }

    /// Stop robot `i` for good: it stays where it is, an obstacle to the others, and visits
    /// no zone (an evaluation's robot after its first hit).
    pub fn halt(&mut self, i: usize) {
        let m = &mut self.members[i];
        m.halted = true;
        m.core.speed_units = (0, 0);
    }

    /// Whether robot `i`'s last hit halts it by the world's rule ([`World::halt`]): any hit,
    /// or one with its body against the world ([`touches_world`]).
    pub fn hit_halts(&self, i: usize) -> bool {
        let hit = self.hits.get(i).copied().unwrap_or(false);
        self.world.halt.halts(hit, || touches_world(self.scene, &self.body, &self.members[i].core.pose))
    }

    /// Whether robot `i` was halted.
    #[inline]
    pub fn halted(&self, i: usize) -> bool {
        self.members[i].halted
    }

    /// The world start robot `i` began at (`None`: a random free pose).
    pub fn start_index(&self, i: usize) -> Option<usize> {
        self.members[i].core.start_index
    }

    /// What robot `i`'s wheels have turned since the start, encoder pulses (left, right):
    /// what its position counters count.
    pub fn wheel_travel_pulses(&self, i: usize) -> (f64, f64) {
        self.members[i].core.travel_pulses
    }

    /// Distance robot `i`'s centre has travelled, mm.
    pub fn distance_mm(&self, i: usize) -> f64 {
        self.members[i].core.distance_mm
    }

    /// Steps robot `i` has taken (a halted robot takes none).
    pub fn steps(&self, i: usize) -> u64 {
        self.members[i].core.steps
    }

    /// Steps of robot `i` that ended in contact.
    pub fn hits(&self, i: usize) -> u64 {
        self.members[i].core.hits
    }

    /// Robot `i`'s energy, 0..=1: 1 at the start, [`ENERGY_PER_MM`] spent per millimetre
    /// rolled (mean of the wheels), [`ENERGY_REFILL_PER_S`] gained per second of a motion
    /// that ends with its body touching a zone (or entering one that then moves away).
    pub fn energy(&self, i: usize) -> f64 {
        self.members[i].energy
    }

    /// The Yaks ground sensor: whether robot `i`'s body touched a zone within the last
    /// step ([`STEP_S`] of its motion), or does now. A touch at the end of a motion counts
    /// even when the zone it entered moved away at once (a relocated zone), so a visit is
    /// always seen: in lockstep, for the step that made it.
    pub fn ground(&self, i: usize) -> bool {
        self.members[i].since_zone_s < STEP_S
    }

    /// The zones, with the team's visits.
    #[inline]
    pub fn zones(&self) -> &Zones {
        &self.zones
    }

    /// Zone visits of the team, all zones together.
    #[inline]
    pub fn zone_visits(&self) -> u32 {
        self.zones.total_visits()
    }

    /// Robot `i`'s ambient-light readings now: the world's lights and the other robots'
    /// lamps (the world's [`RobotLamp`](crate::world::RobotLamp), a tail light seen only
    /// from behind its carrier), hidden by walls and by the other robots' bodies. Computed only when asked for: a step never reads them.
    pub fn ambient_raw(&mut self, i: usize) -> ProximityRaw {
        let radius = self.body.radius_mm();
        let lamps = Lamps {
            lights: &self.world.lights,
            robot_lamp: self.world.robot_lamp,
            others: &[],
            backs: &[],
            radius_mm: radius,
        };
        let p = self.members[i].core.centre;
        let mut near = std::mem::take(&mut self.near);
        self.candidates(p, lamps.reach_mm() + 3.0 * radius + 1.0, &mut near);
        let mut pts = std::mem::take(&mut self.pts);
        pts.clear();
        let mut backs = std::mem::take(&mut self.backs);
        backs.clear();
        // The rear axes only for tail lights, the only lamps that read them.
        let tail = lamps.robot_lamp.is_some_and(|l| l.is_tail_light());
        for &j in near.iter().filter(|&&j| j as usize != i) {
            let core = &self.members[j as usize].core;
            pts.push(core.centre);
            if tail {
                let (s, c) = math::sin_cos_f32(core.pose.heading_rad as f32);
                backs.push(Vector::new(-c, -s));
            }
        }
        let lamps = Lamps { others: &pts, backs: &backs, ..lamps };
        let out = self.members[i].core.ambient(self.scene, &lamps, &self.body);
        self.near = near;
        self.pts = pts;
        self.backs = backs;
        out
    }

    /// A proximity reading of robot `i` taken now, with noise of its own stream (as
    /// [`SimRobot::read_proximity_raw`]).
    pub fn read_proximity_raw(&mut self, i: usize) -> ProximityRaw {
        let mut near = std::mem::take(&mut self.near);
        self.candidates(self.members[i].core.centre, self.sight_mm, &mut near);
        self.collect_discs(i, &near);
        self.near = near;
        self.members[i].core.read_proximity(self.ir, self.scene, &self.discs, &self.body)
    }

    /// One 100 ms step of every robot, simultaneous, then every robot reads its sensors;
    /// whether each robot's motion ended in contact.
    pub fn step(&mut self) -> &[bool] {
        self.advance_s(STEP_S);
        self.sense_all();
        &self.hits
    }

    /// Drive every robot's wheels as set for `dt_s` seconds, at most a step, simultaneously
    /// (see the module documentation): motor noise drawn once per robot, the motions and
    /// their contacts, zones visited, energy, into `hits`, a step counted (not for a halted
    /// robot). Lists the neighbours at the
    /// poses before the motion, near enough to serve the readings after it too.
    fn advance_s(&mut self, dt_s: f64) {
        let n = self.members.len();
        let radius = self.body.radius_mm();
        let noise = self.config.motor_noise;
        self.wheels.clear();
        self.wheels.extend(
            self.members.iter_mut().map(|m| if m.halted { (0.0, 0.0) } else { m.core.wheels_mm_s(noise, dt_s) }),
        );
        let max_path = self.wheels.iter().map(|(l, r)| (l + r).abs() / 2.0 * dt_s).fold(0.0, f64::max) as f32;
        // Robots within this of a robot's start may matter to its motion (the reach of the
        // clearance, the other's radius, both robots' paths) or, after the motion, to its
        // sensors.
        let within = self.scene.reach_mm().max(self.sight_mm - radius) + radius + 2.0 * max_path + 1.0;
        self.find_neighbours(within);
        // First, every robot against the world and the others where they stood.
        self.moved.clear();
        let mut pts = std::mem::take(&mut self.pts);
        for i in 0..n {
            let m = &mut self.members[i];
            if m.halted {
                self.moved.push((m.core.pose, false));
                continue;
            }
            pts.clear();
            pts.extend(self.neighbours.of(i).iter().map(|&j| self.centres[j as usize]));
            self.moved.push(m.core.motion(self.scene, &pts, self.wheels[i], &self.body, dt_s));
        }
        // Then the pairs whose new bodies overlap: both go back, and move again in robot order.
        self.conflict.clear();
        self.conflict.resize(n, false);
        let mut any = false;
        for i in 0..n {
            let p = centre(&self.moved[i].0);
            for &j in self.neighbours.of(i) {
                let j = j as usize;
                if j > i && p.distance(centre(&self.moved[j].0)) < 2.0 * radius {
                    self.conflict[i] = true;
                    self.conflict[j] = true;
                    any = true;
                }
            }
        }
        if any {
            self.current.clear();
            self.current.extend(
                (0..n).map(|i| if self.conflict[i] { self.members[i].core.centre } else { centre(&self.moved[i].0) }),
            );
            for i in (0..n).filter(|&i| self.conflict[i]) {
                pts.clear();
                pts.extend(self.neighbours.of(i).iter().map(|&j| self.current[j as usize]));
                let result = self.members[i].core.motion(self.scene, &pts, self.wheels[i], &self.body, dt_s);
                self.current[i] = centre(&result.0);
                self.moved[i] = result;
            }
        }
        self.pts = pts;
        // The motions are settled: the robots move, in robot order, and visit the zones.
        self.hits.clear();
        for (i, m) in self.members.iter_mut().enumerate() {
            let (to, hit) = self.moved[i];
            m.core.arrive(to);
            let (vl, vr) = self.wheels[i];
            m.energy -= (vl.abs() + vr.abs()) / 2.0 * dt_s * ENERGY_PER_MM;
            if m.halted {
                m.core.hits += u64::from(hit);
            } else {
                visit_zones(&mut self.zones, i, m, self.scene, dt_s);
                m.core.count_step(hit);
            }
            self.hits.push(hit);
        }
        self.rebuild_grid();
    }

    /// Drive robot `i` alone for `dt_s` seconds, at most a step, against the world and the
    /// others where they stand (a real-time server moves each robot by the wall time
    /// between its commands): motor noise, motion, zones and energy as in a step. Neither
    /// senses nor counts a step. Whether it ended in contact.
    pub fn advance_member_s(&mut self, i: usize, dt_s: f64) -> bool {
        if self.members[i].halted {
            return false;
        }
        let radius = self.body.radius_mm();
        let wheels = self.members[i].core.wheels_mm_s(self.config.motor_noise, dt_s);
        let path = ((wheels.0 + wheels.1).abs() / 2.0 * dt_s) as f32;
        let mut near = std::mem::take(&mut self.near);
        self.candidates(self.members[i].core.centre, self.scene.reach_mm() + radius + path + 1.0, &mut near);
        let mut pts = std::mem::take(&mut self.pts);
        pts.clear();
        pts.extend(near.iter().filter(|&&j| j as usize != i).map(|&j| self.members[j as usize].core.centre));
        let m = &mut self.members[i];
        let (to, hit) = m.core.motion(self.scene, &pts, wheels, &self.body, dt_s);
        self.near = near;
        self.pts = pts;
        m.core.arrive(to);
        m.energy -= (wheels.0.abs() + wheels.1.abs()) / 2.0 * dt_s * ENERGY_PER_MM;
        visit_zones(&mut self.zones, i, m, self.scene, dt_s);
        self.rebuild_grid();
        hit
    }

    /// Copy every robot's centre into `centres`, and sort them into the grid, if the team
    /// has one: after every motion.
    fn rebuild_grid(&mut self) {
        self.centres.clear();
        self.centres.extend(self.members.iter().map(|m| m.core.centre));
        if let Some(grid) = &mut self.grid {
            grid.rebuild(self.centres.iter().copied());
        }
    }

    /// Every robot that may lie within `within_mm` of `p` (a superset), into `out`.
    fn candidates(&self, p: Vector, within_mm: f32, out: &mut Vec<u32>) {
        match &self.grid {
            Some(grid) => grid.around(p, within_mm, out),
            None => {
                out.clear();
                out.extend(0..self.members.len() as u32);
            }
        }
    }

    /// List each robot's neighbours: the others whose centre is within `within_mm` of its
    /// own, from the grid and `centres` (which must hold the centres now:
    /// [`Team::rebuild_grid`] after every motion), in the grid's order.
    ///
    /// With a grid, each pair is tested once, from the robot earlier in the grid's order (a
    /// search over the cells from its own on: half the square), and each robot of a pair
    /// found goes into the other's list. The lists are those of a search over the whole
    /// square from every robot, in the same order: a robot's list holds first the neighbours
    /// earlier in the grid's order, put in as each of those was searched from (in that
    /// order), then the later ones, as its own search finds them (in that order too); and
    /// the test is symmetric (`q - p` is `-(p - q)` exactly).
    fn find_neighbours(&mut self, within_mm: f32) {
        let n = self.members.len();
        let Neighbours { start, items, pairs, next } = &mut self.neighbours;
        start.clear();
        items.clear();
        start.push(0);
        if n == 1 {
            start.push(0);
            return;
        }
        let centres = &self.centres[..];
        let within2 = within_mm * within_mm;
        let Some(grid) = &self.grid else {
            for (i, &p) in centres.iter().enumerate() {
                for (&q, j) in centres.iter().zip(0..) {
                    if j as usize != i && (q - p).length_squared() < within2 {
                        items.push(j);
                    }
                }
                start.push(items.len() as u32);
            }
            return;
        };
        pairs.clear();
        for (pos, &i) in grid.items.iter().enumerate() {
            let p = centres[i as usize];
            grid.visit_later(pos, p, within_mm, |row| {
                // Every robot of the row written, the count moved on past those within: no
                // branch on a test that goes either way.
                let mut found = pairs.len();
                pairs.resize(found + row.len(), (i, 0));
                for &j in row {
                    pairs[found].1 = j;
                    found += usize::from((centres[j as usize] - p).length_squared() < within2);
                }
                pairs.truncate(found);
            });
        }
        start.resize(n + 1, 0);
        // Through slices, whose bounds the compiler keeps in registers (a vector's are read
        // again after every store).
        let counts = &mut start[1..];
        for &(i, j) in pairs.iter() {
            counts[i as usize] += 1;
            counts[j as usize] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        items.resize(start[n] as usize, 0);
        next.clear();
        next.extend_from_slice(&start[..n]);
        let (next, items) = (&mut next[..], &mut items[..]);
        for &(i, j) in pairs.iter() {
            for (a, b) in [(i, j), (j, i)] {
                let at = &mut next[a as usize];
                items[*at as usize] = b;
                *at += 1;
            }
        }
    }

    /// The discs of the robots among `candidates` other than `i` within sight of it, into
    /// `self.discs` (from `centres`, which must hold the centres now).
    fn collect_discs(&mut self, i: usize, candidates: &[u32]) {
        let radius = self.body.radius_mm();
        let within = self.sight_mm;
        let p = self.centres[i];
        self.discs.clear();
        for &j in candidates {
            let q = self.centres[j as usize];
            if j as usize != i && q.distance(p) < within {
                self.discs.push(Obstacle::disc(q, radius));
            }
        }
    }

    /// Every robot reads its sensors, among the robots its neighbour list holds (listed
    /// near enough for the poses now).
    fn sense_all(&mut self) {
        let neighbours = std::mem::take(&mut self.neighbours);
        for i in 0..self.members.len() {
            self.collect_discs(i, neighbours.of(i));
            self.members[i].core.sense(self.ir, self.scene, &self.discs, &self.body);
        }
        self.neighbours = neighbours;
    }
}

/// The robots of a new team, placed as [`Team::new`] says (before any `scatter` redraw).
fn place(
    world: &World,
    scene: &Scene,
    body: &Body,
    config: &SimConfig,
    robots: usize,
    start: StartChoice,
    seed: u64,
) -> Result<Vec<Member>, StartError> {
    let radius = body.radius_mm();
    let (w, h) = scene.size_mm();
    let mut members: Vec<Member> = Vec::with_capacity(robots.max(1));
    let mut used = vec![false; world.starts.len()];
    for i in 0..robots.max(1) {
        let place = |rng: &mut SimRng| {
            if i == 0 {
                return start_pose(world, scene, body, start, rng);
            }
            let apart = f64::from(2.0 * radius);
            // hypot ≥ the larger leg: only robots near on both axes need it.
            let clear_of_team = |p: &Pose| {
                members.iter().all(|m| {
                    let (dx, dy) = (m.core.pose.x_mm - p.x_mm, m.core.pose.y_mm - p.y_mm);
                    dx.abs() >= apart || dy.abs() >= apart || math::hypot(dx, dy) >= apart
                })
            };
            let pose_of = |k: usize| {
                let s = world.starts[k];
                Pose {
                    x_mm: s.position.x_mm,
                    y_mm: s.position.y_mm,
                    heading_rad: wrap_angle(s.heading_deg.to_radians()),
                }
            };
            let free: Vec<usize> = (0..world.starts.len())
                .filter(|&k| !used[k])
                .filter(|&k| is_free(scene, &pose_of(k), radius) && clear_of_team(&pose_of(k)))
                .collect();
            let chosen = match start {
                StartChoice::Index(first) => {
                    let n = world.starts.len();
                    (1..=n).map(|d| (first + d) % n).find(|k| free.contains(k))
                }
                StartChoice::Random if free.is_empty() => None,
                StartChoice::Random => Some(free[rng.random_range(0..free.len())]),
            };
            if let Some(k) = chosen {
                return Ok((pose_of(k), Some(k)));
            }
            let pose = (0..POSE_TRIES)
                .map(|_| Pose {
                    x_mm: rng.random_range(0.0..f64::from(w)),
                    y_mm: rng.random_range(0.0..f64::from(h)),
                    heading_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                })
                .find(|p| is_free(scene, p, radius) && clear_of_team(p))
                .ok_or(StartError::NoFreePlace)?;
            Ok((pose, None))
        };
        let core = RobotCore::new(stream_seed(seed, Stream::TeamMember { index: i }), config, scene, place)?;
        if let Some(k) = core.start_index {
            used[k] = true;
        }
        members.push(Member { core, halted: false, energy: 1.0, since_zone_s: f64::INFINITY });
    }
    Ok(members)
}

/// The group radius of `members`: the farthest centre from their centroid, mm (the measure
/// of `analysis::group::GroupState::radius_mm`, which the simulator's room cannot import).
fn group_radius_mm(members: &[Member]) -> f64 {
    let n = members.len() as f64;
    let (sx, sy) = members.iter().fold((0.0, 0.0), |(x, y), m| (x + m.core.pose.x_mm, y + m.core.pose.y_mm));
    let (cx, cy) = (sx / n, sy / n);
    members.iter().map(|m| math::hypot(m.core.pose.x_mm - cx, m.core.pose.y_mm - cy)).fold(0.0, f64::max)
}

/// Robot `i`'s zones after a motion of `dt_s` ([`Zones::update`], the team's zones, its
/// generator drawing a visited zone's new place), its ground sensor, and its energy
/// refilled if the motion ended touching a zone (entering one counts, even if it moved).
fn visit_zones(zones: &mut Zones, i: usize, m: &mut Member, scene: &Scene, dt_s: f64) {
    let (entered, touching) = zones.update_touching(i, m.core.centre, scene, &mut m.core.rng);
    if entered > 0 || touching {
        m.since_zone_s = 0.0;
        m.energy += ENERGY_REFILL_PER_S * dt_s;
    } else {
        m.since_zone_s += dt_s;
    }
    m.energy = m.energy.clamp(0.0, 1.0);
}

/// The smallest team that sorts its robots into a grid: below, checking every pair costs
/// less than the grid's upkeep.
const GRID_FROM: usize = 32;

/// The largest team `--robots` takes: a bound on memory and on start placement, not on the
/// simulator.
pub const MAX_ROBOTS: usize = 100_000;

/// A team size outside 1..=[`MAX_ROBOTS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("must be 1..={MAX_ROBOTS}, not {0}")]
pub struct RobotsError(pub usize);

/// `robots` if it is a team size `--robots` takes, 1..=[`MAX_ROBOTS`]: the one check of the
/// CLI's flag and of Python's `robots=`.
///
/// # Errors
/// It is not.
pub fn check_robots(robots: usize) -> Result<usize, RobotsError> {
    if (1..=MAX_ROBOTS).contains(&robots) { Ok(robots) } else { Err(RobotsError(robots)) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_grid_finds_every_robot_within_reach() {
        let mut rng = SimRng::seed_from_u64(2);
        let mut grid = Grid::new(3000.0, 2000.0, 190.0);
        for _ in 0..20 {
            let points: Vec<Vector> = (0..300)
                .map(|_| Vector::new(rng.random_range(-50.0..3050.0), rng.random_range(-50.0..2050.0)))
                .collect();
            grid.rebuild(points.iter().copied());
            let mut out = Vec::new();
            for _ in 0..50 {
                let p = Vector::new(rng.random_range(0.0..3000.0), rng.random_range(0.0..2000.0));
                let within = rng.random_range(10.0..500.0);
                grid.around(p, within, &mut out);
                let mut sorted = out.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), out.len(), "no robot twice");
                for (i, q) in points.iter().enumerate() {
                    if q.distance(p) <= within {
                        assert!(out.contains(&(i as u32)), "robot {i} at {q:?} is within {within} of {p:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn each_pair_tested_once_gives_every_robots_own_search_in_grid_order() {
        // A crowded team: the lists are, list by list and in order, what a search over the
        // whole square about each robot finds (the grid's order, with the distance test).
        let world = World::empty(1500.0, 1500.0);
        let ir = crate::sim::sensor::GeometricIr::default();
        let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
        let mut team =
            Team::new(&world, &scene, &ir, SimConfig::default(), 300, StartChoice::Random, 3).expect("start");
        let grid = team.grid.clone().expect("a grid");
        let mut found = 0;
        for within in [30.0, 150.0, 400.0, 2000.0] {
            team.find_neighbours(within);
            for i in 0..team.len() {
                let p = team.centres[i];
                let mut own = Vec::new();
                grid.visit(p, within, |j| {
                    if j as usize != i && (team.centres[j as usize] - p).length_squared() < within * within {
                        own.push(j);
                    }
                });
                assert_eq!(team.neighbours.of(i), own, "robot {i} within {within}");
                found += own.len();
            }
        }
        assert!(found > 1000, "{found}");
    }

    #[test]
    fn the_grid_gives_the_steps_that_checking_every_pair_gives() {
        // A crowded team with a grid, and the same team checking every pair: the neighbour
        // lists differ in order and size only, so every step is the same, contacts between
        // robots (a second motion pass) included.
        use crate::sim::sensor::GeometricIr;
        let mut world = World::empty(1200.0, 1200.0);
        world.zones.push(crate::world::Zone { center: crate::world::Point::new(600.0, 600.0), radius_mm: 80.0 });
        let ir = GeometricIr::default();
        let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
        let config = SimConfig { motor_noise: 0.1, relocate_zones: true, ..SimConfig::default() };
        let new = || Team::new(&world, &scene, &ir, config.clone(), 2 * GRID_FROM, StartChoice::Random, 5);
        let (mut grid, mut pairs) = (new().expect("start"), new().expect("start"));
        pairs.grid = None;
        assert!(grid.grid.is_some());
        let mut contacts = 0;
        for step in 0..150 {
            for i in 0..grid.len() {
                // Straight on, and now and then a turn: robots meet and push.
                let (l, r) = if (step / 20 + i) % 3 == 0 { (-4, 6) } else { (8, 8) };
                grid.set_speed_units(i, l, r);
                pairs.set_speed_units(i, l, r);
            }
            let hits = grid.step().to_vec();
            assert_eq!(hits, pairs.step(), "step {step}");
            for i in 0..grid.len() {
                assert_eq!((grid.pose(i), grid.proximity(i)), (pairs.pose(i), pairs.proximity(i)), "step {step}");
                let p = centre(&grid.pose(i));
                contacts += (0..i).filter(|&j| p.distance(centre(&grid.pose(j))) < 70.05).count();
            }
        }
        assert!(contacts > 100, "the robots touched each other {contacts} times");
        assert_eq!(grid.zones(), pairs.zones());
    }
}
