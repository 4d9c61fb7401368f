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
//! Other robots are found through a uniform grid of the robots' centres, rebuilt once a
//! step, so a step costs time in proportion to the robots, not to their pairs.

use parry2d::math::Vector;
use rand::{RngExt, SeedableRng};

#[cfg(doc)]
use super::SimRobot;
use super::collision::{is_free, move_body_among};
use super::kinematics::wrap_angle;
use super::scene::Obstacle;
use super::sensor::{SensorModel, ambient};
use super::simulated::start_pose;
use super::zones::free_place;
use super::{Body, Pose, Scene, SimConfig, SimRng, StartChoice, StartError};
use crate::robot::{MAX_SPEED_LIMIT, ProximityRaw, STEP_S, UNIT_MM_PER_S};
use crate::world::World;

/// Most tries at a random free pose for a robot beyond the world's starts.
const POSE_TRIES: u32 = 100_000;

/// Energy a robot spends per millimetre its wheels roll (the mean of the two wheels'
/// distances): a full charge lasts 10 m of driving, about 2 minutes at 10 units.
pub const ENERGY_PER_MM: f64 = 1.0 / 10_000.0;

/// Energy a robot gains per second while its body touches a zone: an empty robot refills in
/// 10 s.
pub const ENERGY_REFILL_PER_S: f64 = 0.1;

/// The seed of robot `index` of a team with seed `seed`: robot 0 has the team's seed (so a
/// team of one is the lone robot), the others a SplitMix64 mix of it.
pub fn member_seed(seed: u64, index: usize) -> u64 {
    if index == 0 {
        return seed;
    }
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One zone of a team's episode.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamZone {
    /// Centre, mm (it moves when relocation is on).
    pub center: Vector,
    /// Radius, mm.
    pub radius_mm: f32,
    /// Times a robot's body has entered it, all robots together.
    pub visits: u32,
}

/// One robot of a team.
#[derive(Debug)]
struct Member {
    pose: Pose,
    /// Clearance of `pose` to the world's obstacles (not the robots), mm, capped at the reach.
    clearance_mm: f32,
    speed_units: (i32, i32),
    proximity: ProximityRaw,
    rng: SimRng,
    ambient_rng: SimRng,
    read_rng: SimRng,
    distance_mm: f64,
    steps: u64,
    hits: u64,
    start_index: Option<usize>,
    /// Stopped for good (an evaluation's robot after its hit): does not move.
    halted: bool,
    energy: f64,
    /// Whether the body touches each zone now.
    inside: Vec<bool>,
}

/// A uniform grid of the robots' centres: each cell lists the robots whose centre is in it.
#[derive(Debug, Clone)]
struct Grid {
    cell_mm: f32,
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
        Self { cell_mm, cols, rows, start, items: Vec::new(), cell_of: Vec::new(), next: Vec::new() }
    }

    #[inline]
    fn cell(&self, p: Vector) -> (usize, usize) {
        // Float-to-int casts saturate: points outside the arena use the border cells.
        let col = ((p.x / self.cell_mm) as usize).min(self.cols - 1);
        let row = ((p.y / self.cell_mm) as usize).min(self.rows - 1);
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
    /// (a superset of those within `within_mm`), in cell order.
    fn around(&self, p: Vector, within_mm: f32, out: &mut Vec<u32>) {
        out.clear();
        let (lo_c, lo_r) = self.cell(p - Vector::splat(within_mm));
        let (hi_c, hi_r) = self.cell(p + Vector::splat(within_mm));
        for r in lo_r..=hi_r {
            let row = r * self.cols;
            out.extend_from_slice(&self.items[self.start[row + lo_c] as usize..self.start[row + hi_c + 1] as usize]);
        }
    }
}

/// Several simulated Kheperas in one world (see the module documentation). An episode is a
/// pure function of (world, sensor model, config, robots, controllers, seed, start).
#[derive(Debug)]
pub struct Swarm<'a> {
    scene: &'a Scene,
    world: &'a World,
    ir: &'a dyn SensorModel,
    body: Body,
    config: SimConfig,
    members: Vec<Member>,
    zones: Vec<TeamZone>,
    grid: Grid,
    /// Scratch: robot indices near a point, discs of the other robots, poses at the start
    /// of a step, and the step's motions.
    near: Vec<u32>,
    pts: Vec<Vector>,
    discs: Vec<Obstacle>,
    old: Vec<Pose>,
    wheels: Vec<(f64, f64)>,
    moved: Vec<(Pose, bool)>,
}

impl<'a> Swarm<'a> {
    /// Put `robots` (at least 1) robots in `world` (whose scene is `scene`). Robot 0 starts
    /// as a lone [`SimRobot`] with `seed` and `start` would; the others on distinct world
    /// starts (after `start`'s index in file order, or drawn at random), then, when the
    /// world has too few starts free, on random free poses.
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
        let mut members: Vec<Member> = Vec::with_capacity(robots.max(1));
        let mut used = vec![false; world.starts.len()];
        for i in 0..robots.max(1) {
            let s = member_seed(seed, i);
            let mut rng = SimRng::seed_from_u64(s);
            let ambient_rng = SimRng::seed_from_u64(s ^ 0xA3B1_95C4_D2E7_F601);
            let read_rng = SimRng::seed_from_u64(s ^ 0x5E4D_17C2_9B08_A36F);
            let (pose, start_index) = if i == 0 {
                start_pose(world, scene, &body, start, &mut rng)?
            } else {
                let clear_of_team = |p: &Pose| {
                    members
                        .iter()
                        .all(|m| (m.pose.x_mm - p.x_mm).hypot(m.pose.y_mm - p.y_mm) >= f64::from(2.0 * radius))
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
                match chosen {
                    Some(k) => (pose_of(k), Some(k)),
                    None => {
                        let pose = (0..POSE_TRIES)
                            .map(|_| Pose {
                                x_mm: rng.random_range(0.0..f64::from(w)),
                                y_mm: rng.random_range(0.0..f64::from(h)),
                                heading_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                            })
                            .find(|p| is_free(scene, p, radius) && clear_of_team(p))
                            .ok_or(StartError::NoFreePlace)?;
                        (pose, None)
                    }
                }
            };
            if let Some(k) = start_index {
                used[k] = true;
            }
            let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
            let inside =
                world.zones.iter().map(|z| centre.distance(zone_centre(z)) < z.radius_mm as f32 + radius).collect();
            members.push(Member {
                pose,
                clearance_mm: scene.clearance_mm(centre),
                speed_units: (0, 0),
                proximity: [0; 8],
                rng,
                ambient_rng,
                read_rng,
                distance_mm: 0.0,
                steps: 0,
                hits: 0,
                start_index,
                halted: false,
                energy: 1.0,
                inside,
            });
        }
        let zones = world
            .zones
            .iter()
            .map(|z| TeamZone { center: zone_centre(z), radius_mm: z.radius_mm as f32, visits: 0 })
            .collect();
        // A cell at least as wide as the farthest a robot looks for another (the scene's
        // reach: its radius and sensor range, plus the other's radius), and wider when the
        // robots are few for the arena, so a step's rebuild of the grid costs about a cell
        // per robot.
        let cell_mm = (scene.reach_mm() + radius).max((w * h / members.len() as f32).sqrt());
        let grid = Grid::new(w, h, cell_mm);
        let mut swarm = Self {
            scene,
            world,
            ir,
            body,
            config: SimConfig { max_speed: config.max_speed.clamp(1, MAX_SPEED_LIMIT), ..config },
            members,
            zones,
            grid,
            near: Vec::new(),
            pts: Vec::new(),
            discs: Vec::new(),
            old: Vec::new(),
            wheels: Vec::new(),
            moved: Vec::new(),
        };
        swarm.rebuild_grid();
        swarm.sense_all();
        Ok(swarm)
    }

    /// Robots in the team.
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
    pub fn max_speed(&self) -> i32 {
        self.config.max_speed
    }

    /// Robot `i`'s pose. Panics if there is no robot `i` (as indexing does).
    pub fn pose(&self, i: usize) -> Pose {
        self.members[i].pose
    }

    /// Robot `i`'s readings of the step, raw.
    pub fn proximity(&self, i: usize) -> ProximityRaw {
        self.members[i].proximity
    }

    /// Robot `i`'s wheel speeds set, pulse units (left, right).
    pub fn speed_units(&self, i: usize) -> (i32, i32) {
        self.members[i].speed_units
    }

    /// Set robot `i`'s wheel speeds, pulse units, clamped to ±[`Swarm::max_speed`].
    pub fn set_speed_units(&mut self, i: usize, left: i32, right: i32) {
        let m = self.config.max_speed;
        self.members[i].speed_units = (left.clamp(-m, m), right.clamp(-m, m));
    }

    /// Stop robot `i` for good: it stays where it is, an obstacle to the others, and visits
    /// no zone (an evaluation's robot after its first hit).
    pub fn halt(&mut self, i: usize) {
        let m = &mut self.members[i];
        m.halted = true;
        m.speed_units = (0, 0);
    }

    /// Whether robot `i` was halted.
    pub fn halted(&self, i: usize) -> bool {
        self.members[i].halted
    }

    /// The world start robot `i` began at (`None`: a random free pose).
    pub fn start_index(&self, i: usize) -> Option<usize> {
        self.members[i].start_index
    }

    /// Distance robot `i`'s centre has travelled, mm.
    pub fn distance_mm(&self, i: usize) -> f64 {
        self.members[i].distance_mm
    }

    /// Steps robot `i` has taken (a halted robot takes none).
    pub fn steps(&self, i: usize) -> u64 {
        self.members[i].steps
    }

    /// Steps of robot `i` that ended in contact.
    pub fn hits(&self, i: usize) -> u64 {
        self.members[i].hits
    }

    /// Robot `i`'s energy, 0..=1: 1 at the start, [`ENERGY_PER_MM`] spent per millimetre
    /// rolled (mean of the wheels), [`ENERGY_REFILL_PER_S`] gained per second in a zone.
    pub fn energy(&self, i: usize) -> f64 {
        self.members[i].energy
    }

    /// Whether robot `i`'s body touches a zone now (the Yaks "ground" sensor).
    pub fn in_zone(&self, i: usize) -> bool {
        self.members[i].inside.iter().any(|&b| b)
    }

    /// The zones, with the team's visits.
    pub fn zones(&self) -> &[TeamZone] {
        &self.zones
    }

    /// Zone visits of the team, all zones together.
    pub fn zone_visits(&self) -> u32 {
        self.zones.iter().map(|z| z.visits).sum()
    }

    /// Robot `i`'s ambient-light readings now.
    pub fn ambient_raw(&mut self, i: usize) -> ProximityRaw {
        let m = &mut self.members[i];
        ambient(&self.world.lights, &self.body, &m.pose, &mut m.ambient_rng)
    }

    /// A proximity reading of robot `i` taken now, with noise of its own stream (as
    /// [`SimRobot::read_proximity_raw`]).
    pub fn read_proximity_raw(&mut self, i: usize) -> ProximityRaw {
        self.collect_discs(i);
        let mut out = [0; 8];
        let m = &mut self.members[i];
        self.ir.proximity_among(self.scene, &self.discs, &self.body, &m.pose, &mut m.read_rng, &mut out);
        out
    }

    /// One 100 ms step of every robot, simultaneous, then every robot reads its sensors;
    /// whether each robot's motion ended in contact.
    pub fn step(&mut self) -> Vec<bool> {
        let hits = self.advance_s(STEP_S);
        for m in self.members.iter_mut().filter(|m| !m.halted) {
            m.steps += 1;
        }
        for (m, &hit) in self.members.iter_mut().zip(&hits) {
            m.hits += u64::from(hit);
        }
        self.sense_all();
        hits
    }

    /// Drive every robot's wheels as set for `dt_s` seconds, at most a step, simultaneously
    /// (see the module documentation): motor noise drawn once per robot, the motions and
    /// their contacts, zones visited, energy. Neither senses nor counts a step. Whether each
    /// robot's motion ended in contact.
    pub fn advance_s(&mut self, dt_s: f64) -> Vec<bool> {
        let n = self.members.len();
        let radius = self.body.radius_mm();
        let wheel_base = f64::from(self.body.wheel_base_mm);
        self.old.clear();
        self.old.extend(self.members.iter().map(|m| m.pose));
        self.wheels.clear();
        let noise = self.config.motor_noise;
        for m in &mut self.members {
            let v = if m.halted {
                (0.0, 0.0)
            } else {
                let (l, r) = m.speed_units;
                (wheel_mm_s(l, noise, &mut m.rng), wheel_mm_s(r, noise, &mut m.rng))
            };
            self.wheels.push(v);
        }
        let max_path = self.wheels.iter().map(|(l, r)| (l + r).abs() / 2.0 * dt_s).fold(0.0, f64::max) as f32;
        // Robots within this of a robot's start may matter to its motion: the reach of the
        // clearance, the other's radius, and both robots' paths.
        let within = self.scene.reach_mm() + radius + 2.0 * max_path + 1.0;
        // First, every robot against the world and the others where they stood.
        self.moved.clear();
        let mut near = std::mem::take(&mut self.near);
        let mut pts = std::mem::take(&mut self.pts);
        for i in 0..n {
            let from = self.old[i];
            if self.members[i].halted {
                self.moved.push((from, false));
                continue;
            }
            self.grid.around(centre(&from), within, &mut near);
            pts.clear();
            pts.extend(near.iter().filter(|&&j| j as usize != i).map(|&j| centre(&self.old[j as usize])));
            let c = self.members[i].clearance_mm;
            self.moved.push(move_among(self.scene, &pts, c, from, self.wheels[i], wheel_base, radius, dt_s));
        }
        // Then the pairs whose new bodies overlap: both go back, and move again in robot order.
        let mut conflict = vec![false; n];
        for i in 0..n {
            self.grid.around(centre(&self.old[i]), within, &mut near);
            let p = centre(&self.moved[i].0);
            for &j in &near {
                let j = j as usize;
                if j > i && p.distance(centre(&self.moved[j].0)) < 2.0 * radius {
                    conflict[i] = true;
                    conflict[j] = true;
                }
            }
        }
        let mut current: Vec<Pose> = Vec::new();
        if conflict.contains(&true) {
            current.extend((0..n).map(|i| if conflict[i] { self.old[i] } else { self.moved[i].0 }));
        }
        for i in (0..n).filter(|&i| conflict[i]) {
            let from = self.old[i];
            self.grid.around(centre(&from), within, &mut near);
            pts.clear();
            pts.extend(near.iter().filter(|&&j| j as usize != i).map(|&j| centre(&current[j as usize])));
            let c = self.members[i].clearance_mm;
            let result = move_among(self.scene, &pts, c, from, self.wheels[i], wheel_base, radius, dt_s);
            current[i] = result.0;
            self.moved[i] = result;
        }
        self.near = near;
        self.pts = pts;
        // The motions are settled: update the robots, then the zones in robot order.
        let mut hits = Vec::with_capacity(n);
        for i in 0..n {
            let (to, hit) = self.moved[i];
            let m = &mut self.members[i];
            let from = self.old[i];
            m.distance_mm += (to.x_mm - from.x_mm).hypot(to.y_mm - from.y_mm);
            m.pose = to;
            let c = centre(&to);
            m.clearance_mm = self.scene.clearance_mm(c);
            let (vl, vr) = self.wheels[i];
            m.energy -= (vl.abs() + vr.abs()) / 2.0 * dt_s * ENERGY_PER_MM;
            hits.push(hit);
        }
        for i in 0..n {
            if !self.members[i].halted {
                self.visit_zones(i, dt_s);
            }
        }
        self.rebuild_grid();
        hits
    }

    /// Drive robot `i` alone for `dt_s` seconds, at most a step, against the world and the
    /// others where they stand (a real-time server moves each robot by the wall time
    /// between its commands): motor noise, motion, zones and energy as in
    /// [`Swarm::advance_s`]. Neither senses nor counts a step. Whether it ended in contact.
    pub fn advance_member_s(&mut self, i: usize, dt_s: f64) -> bool {
        if self.members[i].halted {
            return false;
        }
        let radius = self.body.radius_mm();
        let noise = self.config.motor_noise;
        let m = &mut self.members[i];
        let (l, r) = m.speed_units;
        let wheels = (wheel_mm_s(l, noise, &mut m.rng), wheel_mm_s(r, noise, &mut m.rng));
        let from = m.pose;
        let path = ((wheels.0 + wheels.1).abs() / 2.0 * dt_s) as f32;
        let mut near = std::mem::take(&mut self.near);
        self.grid.around(centre(&from), self.scene.reach_mm() + radius + path + 1.0, &mut near);
        let mut pts = std::mem::take(&mut self.pts);
        pts.clear();
        pts.extend(near.iter().filter(|&&j| j as usize != i).map(|&j| centre(&self.members[j as usize].pose)));
        let wheel_base = f64::from(self.body.wheel_base_mm);
        let c = self.members[i].clearance_mm;
        let (to, hit) = move_among(self.scene, &pts, c, from, wheels, wheel_base, radius, dt_s);
        self.near = near;
        self.pts = pts;
        let m = &mut self.members[i];
        m.distance_mm += (to.x_mm - from.x_mm).hypot(to.y_mm - from.y_mm);
        m.pose = to;
        m.clearance_mm = self.scene.clearance_mm(centre(&to));
        m.energy -= (wheels.0.abs() + wheels.1.abs()) / 2.0 * dt_s * ENERGY_PER_MM;
        self.visit_zones(i, dt_s);
        self.rebuild_grid();
        hit
    }

    /// Robot `i`'s zones after a motion of `dt_s` (as [`super::zones::Zones::update`], with
    /// the team's zones): visits counted, zones relocated, energy refilled.
    fn visit_zones(&mut self, i: usize, dt_s: f64) {
        let radius = self.body.radius_mm();
        let relocate = self.config.relocate_zones;
        let m = &mut self.members[i];
        let robot = centre(&m.pose);
        for (z, inside_before) in self.zones.iter_mut().zip(&mut m.inside) {
            let touch = z.radius_mm + radius;
            let inside = z.center.distance(robot) < touch;
            if inside && !*inside_before {
                z.visits += 1;
                if relocate {
                    if let Some(c) = free_place(self.scene, radius, robot, touch, &mut m.rng) {
                        z.center = c;
                    }
                    *inside_before = z.center.distance(robot) < touch;
                    continue;
                }
            }
            *inside_before = inside;
        }
        if m.inside.iter().any(|&b| b) {
            m.energy += ENERGY_REFILL_PER_S * dt_s;
        }
        m.energy = m.energy.clamp(0.0, 1.0);
    }

    fn rebuild_grid(&mut self) {
        let members = &self.members;
        self.grid.rebuild(members.iter().map(|m| centre(&m.pose)));
    }

    /// The discs of the robots other than `i` within its sensors' reach, into `self.discs`.
    fn collect_discs(&mut self, i: usize) {
        let radius = self.body.radius_mm();
        let p = centre(&self.members[i].pose);
        let within = radius + self.ir.range_mm() + radius;
        let mut near = std::mem::take(&mut self.near);
        self.grid.around(p, within, &mut near);
        self.discs.clear();
        for &j in &near {
            let q = centre(&self.members[j as usize].pose);
            if j as usize != i && q.distance(p) < within {
                self.discs.push(Obstacle::disc(q, radius));
            }
        }
        self.near = near;
    }

    fn sense_all(&mut self) {
        for i in 0..self.members.len() {
            self.collect_discs(i);
            let m = &mut self.members[i];
            self.ir.proximity_among(self.scene, &self.discs, &self.body, &m.pose, &mut m.rng, &mut m.proximity);
        }
    }
}

/// Move a body of `radius_mm` from `from` (whose clearance to the world is
/// `world_clearance_mm`) against the world and the robots centred at `others`.
#[allow(clippy::too_many_arguments)]
fn move_among(
    scene: &Scene,
    others: &[Vector],
    world_clearance_mm: f32,
    from: Pose,
    (vl, vr): (f64, f64),
    wheel_base_mm: f64,
    radius_mm: f32,
    dt_s: f64,
) -> (Pose, bool) {
    let robots = |p: Vector| others.iter().map(|o| p.distance(*o) - radius_mm).fold(f32::INFINITY, f32::min);
    let start = world_clearance_mm.min(robots(centre(&from)));
    let clearance = |p: &Pose| {
        let c = centre(p);
        scene.clearance_mm(c).min(robots(c))
    };
    move_body_among(clearance, from, start, vl, vr, wheel_base_mm, radius_mm, dt_s)
}

/// A wheel's speed in mm/s with the step's motor noise (as the lone robot draws it).
fn wheel_mm_s(units: i32, noise: f64, rng: &mut SimRng) -> f64 {
    let mut v = f64::from(units) * UNIT_MM_PER_S;
    if noise > 0.0 {
        v *= 1.0 + rng.random_range(-noise..=noise);
    }
    v
}

#[inline]
fn centre(p: &Pose) -> Vector {
    Vector::new(p.x_mm as f32, p.y_mm as f32)
}

fn zone_centre(z: &crate::world::Zone) -> Vector {
    Vector::new(z.center.x_mm as f32, z.center.y_mm as f32)
}

/// The largest team `--robots` takes: a bound on memory and on start placement, not on the
/// simulator.
pub const MAX_ROBOTS: usize = 100_000;

#[cfg(test)]
mod tests {
    use super::*;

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
    fn member_seeds_differ_and_robot_0_has_the_teams() {
        assert_eq!(member_seed(9, 0), 9);
        let seeds: std::collections::BTreeSet<u64> = (0..1000).map(|i| member_seed(9, i)).collect();
        assert_eq!(seeds.len(), 1000);
    }
}
