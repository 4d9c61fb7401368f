//! Zones: circles the robot cannot sense. A visit is counted when the robot's body comes
//! to touch a zone (the paper: "when the zone was hit by robot"), that is when its centre
//! comes within zone radius + body radius of the zone's centre; once per entry, not on
//! every step inside. In the maze experiment a visited zone moves to a random free place.

use parry2d::math::Vector;
use rand::RngExt;

use super::{Scene, SimRng};
use crate::world::{Point, Zone};

/// One zone's state during an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct ZoneState {
    /// Centre, mm.
    pub center: Vector,
    /// Radius, mm.
    pub radius_mm: f32,
    /// Times a robot's body has entered it (all robots of a team together).
    pub visits: u32,
}

/// A zone a robot entered: which (world order), and where it was then. A relocated zone
/// moves away at once, so this is the only record of the places it was visited at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZoneEntry {
    /// The zone's index, world order.
    pub zone: usize,
    /// Its centre when entered, mm.
    pub center: Point,
}

/// The zones of an episode, shared by its robots (one, or a team's): a zone counts a visit
/// when any robot enters it, and a relocated zone moves for all.
#[derive(Debug, Clone, PartialEq)]
pub struct Zones {
    zones: Vec<ZoneState>,
    /// Whether robot `i`'s body overlaps zone `z` now, at `i * zones.len() + z`.
    inside: Vec<bool>,
    relocate: bool,
    /// The robots' body radius, mm.
    body_radius_mm: f32,
    /// The zones each robot entered at its last update, by robot.
    entered: Vec<Vec<ZoneEntry>>,
    /// Each robot's room clear of every zone, as its last full test left it.
    clear: Clearings,
    /// The zones' visits, summed (read every step).
    total_visits: u32,
}

/// Margin of [`Clearing`], mm: far above the rounding of an `f32` distance in an arena (a
/// few thousandths of a millimetre at 10 m).
const CLEAR_MARGIN_MM: f32 = 0.5;

/// Where a robot stood at its last full test of the zones, touching none and entering none,
/// and how far it may go from there touching none still: the smallest gap between its body
/// and a zone then, less [`CLEAR_MARGIN_MM`]. Valid while no zone has moved since (the
/// zones' `moves` count then).
#[derive(Debug, Clone, Copy)]
struct Clearing {
    at: Vector,
    room_mm: f32,
    moves: u64,
}

/// Every robot's [`Clearing`] and the count of zone moves: a cache of what the zones' state
/// already says, so two `Zones` are equal whatever their caches hold.
#[derive(Debug, Clone)]
struct Clearings {
    robots: Vec<Clearing>,
    moves: u64,
}

impl PartialEq for Clearings {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Tries at finding a free place for a moved zone before leaving it where it is.
const RELOCATE_TRIES: u32 = 1000;

impl Zones {
    /// The world's zones, none visited, for robots whose first positions are `starts`
    /// (starting inside a zone is not a visit); `relocate`: move a zone to a random free
    /// place when it is visited. `body_radius_mm`: the robots'.
    pub fn new(zones: &[Zone], relocate: bool, starts: &[Vector], body_radius_mm: f32) -> Self {
        let zones: Vec<ZoneState> = zones
            .iter()
            .map(|z| ZoneState {
                center: Vector::new(z.center.x_mm as f32, z.center.y_mm as f32),
                radius_mm: z.radius_mm as f32,
                visits: 0,
            })
            .collect();
        let inside = starts
            .iter()
            .flat_map(|&start| zones.iter().map(move |z| z.center.distance(start) < z.radius_mm + body_radius_mm))
            .collect();
        // No room at first: every robot's first update tests every zone.
        let none = Clearing { at: Vector::ZERO, room_mm: f32::NEG_INFINITY, moves: 0 };
        let clear = Clearings { robots: vec![none; starts.len()], moves: 0 };
        let entered = vec![Vec::new(); starts.len()];
        Self { zones, inside, relocate, body_radius_mm, entered, clear, total_visits: 0 }
    }

    /// Update with robot `robot`'s new centre `at`; returns the number of zones it entered
    /// ([`Zones::entered`] says which, and where). `rng` (the robot's) draws a visited
    /// zone's new place. A moved zone's centre keeps at least the body's radius of
    /// clearance, so a robot can reach it, and lies clear of the body.
    ///
    /// A robot that touched no zone at its last full test and has since stayed within the
    /// room that test left it (no zone having moved) touches none now: nothing changes, and
    /// the zones are not tested again (most updates of a robot far from every zone).
    #[inline]
    pub fn update(&mut self, robot: usize, at: Vector, scene: &Scene, rng: &mut SimRng) -> u32 {
        if self.stays_clear(robot, at) {
            return 0;
        }
        self.test_all(robot, at, scene, rng)
    }

    /// [`Zones::update`], and then whether the robot touches a zone ([`Zones::touching`]):
    /// after an update that tests no zone, none (the robot touched none at its last test,
    /// and only a test changes that), so its zones are not looked at again.
    #[inline]
    pub fn update_touching(&mut self, robot: usize, at: Vector, scene: &Scene, rng: &mut SimRng) -> (u32, bool) {
        if self.stays_clear(robot, at) {
            return (0, false);
        }
        let entered = self.test_all(robot, at, scene, rng);
        (entered, self.touching(robot))
    }

    /// Whether robot `robot`, now at `at`, touched no zone at its last full test and has
    /// stayed within the room that test left it, no zone having moved: it touches none now.
    #[inline]
    fn stays_clear(&self, robot: usize, at: Vector) -> bool {
        let last = self.clear.robots[robot];
        // Each zone's distance from `at` is then at least its distance from `last.at` less
        // the distance between the two, more than the touch plus the margin.
        last.moves == self.clear.moves && last.at.distance(at) < last.room_mm
    }

    /// [`Zones::update`], every zone tested (out of line: the update inlined is the test of
    /// the robot's room alone).
    #[inline(never)]
    fn test_all(&mut self, robot: usize, at: Vector, scene: &Scene, rng: &mut SimRng) -> u32 {
        let body = self.body_radius_mm;
        let n = self.zones.len();
        let inside = &mut self.inside[robot * n..(robot + 1) * n];
        let entered = &mut self.entered[robot];
        entered.clear();
        let mut gap_mm = f32::INFINITY;
        for (k, (z, was_inside)) in self.zones.iter_mut().zip(inside.iter_mut()).enumerate() {
            let touch = z.radius_mm + body;
            let distance = z.center.distance(at);
            let now_inside = distance < touch;
            gap_mm = gap_mm.min(distance - touch);
            if now_inside && !*was_inside {
                z.visits += 1;
                self.total_visits += 1;
                entered.push(ZoneEntry { zone: k, center: Point::new(f64::from(z.center.x), f64::from(z.center.y)) });
                if self.relocate {
                    if let Some(c) = free_place(scene, body, at, touch, rng) {
                        z.center = c;
                        self.clear.moves += 1;
                    }
                    *was_inside = z.center.distance(at) < touch;
                    continue;
                }
            }
            *was_inside = now_inside;
        }
        let clear = entered.is_empty() && !inside.contains(&true);
        let room_mm = if clear { gap_mm - CLEAR_MARGIN_MM } else { f32::NEG_INFINITY };
        self.clear.robots[robot] = Clearing { at, room_mm, moves: self.clear.moves };
        entered.len() as u32
    }

    /// The zones robot `robot` entered at its last update (a step, or a piece of one), in
    /// world order, with where each was when entered.
    #[inline]
    pub fn entered(&self, robot: usize) -> &[ZoneEntry] {
        &self.entered[robot]
    }

    /// Whether robot `robot`'s body touches a zone now.
    pub fn touching(&self, robot: usize) -> bool {
        let n = self.zones.len();
        self.inside[robot * n..(robot + 1) * n].contains(&true)
    }

    /// The zones now (centres move when relocation is on).
    pub fn states(&self) -> &[ZoneState] {
        &self.zones
    }

    /// Total visits over all zones.
    pub fn total_visits(&self) -> u32 {
        self.total_visits
    }
}

/// A uniformly random point of the arena with at least `clearance_mm` to every obstacle
/// and not within `radius_mm` of `away_from`.
pub(crate) fn free_place(
    scene: &Scene,
    clearance_mm: f32,
    away_from: Vector,
    radius_mm: f32,
    rng: &mut SimRng,
) -> Option<Vector> {
    let (w, h) = scene.size_mm();
    (0..RELOCATE_TRIES).find_map(|_| {
        let p = Vector::new(rng.random_range(0.0..w), rng.random_range(0.0..h));
        (scene.clearance_mm(p) >= clearance_mm && p.distance(away_from) >= radius_mm).then_some(p)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Point, World};
    use rand::SeedableRng;

    #[test]
    fn entry_counts_once_per_entry() {
        let scene = Scene::new(&World::empty(500.0, 500.0), 100.0);
        let mut rng = SimRng::seed_from_u64(0);
        let zone = [Zone { center: Point::new(250.0, 250.0), radius_mm: 50.0 }];
        let mut z = Zones::new(&zone, false, &[Vector::new(100.0, 250.0)], 35.0);
        // The body (35 mm) touches the zone (50 mm) within 85 mm of its centre.
        let path = [120.0, 170.0, 210.0, 250.0, 290.0, 340.0, 250.0, 100.0, 230.0];
        let entered: Vec<u32> = path.iter().map(|&x| z.update(0, Vector::new(x, 250.0), &scene, &mut rng)).collect();
        assert_eq!(entered, [0, 1, 0, 0, 0, 0, 1, 0, 1]);
        assert_eq!(z.total_visits(), 3);
    }

    #[test]
    fn starting_inside_is_not_a_visit_and_relocated_zones_move_to_free_places() {
        let mut w = World::empty(500.0, 500.0);
        w.zones.push(Zone { center: Point::new(250.0, 250.0), radius_mm: 40.0 });
        let scene = Scene::new(&w, 100.0);
        let mut rng = SimRng::seed_from_u64(7);
        let mut z = Zones::new(&w.zones, true, &[Vector::new(250.0, 250.0)], 35.0);
        assert_eq!(z.update(0, Vector::new(255.0, 250.0), &scene, &mut rng), 0);
        assert_eq!(z.update(0, Vector::new(400.0, 400.0), &scene, &mut rng), 0);
        assert_eq!(z.update(0, Vector::new(250.0, 250.0), &scene, &mut rng), 1);
        assert_eq!(z.entered(0), [ZoneEntry { zone: 0, center: Point::new(250.0, 250.0) }], "where it was entered");
        let moved = z.states()[0].center;
        assert!(moved != Vector::new(250.0, 250.0));
        assert!(scene.clearance_mm(moved) >= 35.0 && moved.distance(Vector::new(250.0, 250.0)) >= 75.0);
        // The next entry is at the new place; an update without one enters nothing.
        assert_eq!(z.update(0, Vector::new(250.0, 250.0), &scene, &mut rng), 0);
        assert!(z.entered(0).is_empty());
        assert_eq!(z.update(0, moved, &scene, &mut rng), 1);
        let at = Point::new(f64::from(moved.x), f64::from(moved.y));
        assert_eq!(z.entered(0), [ZoneEntry { zone: 0, center: at }]);
    }

    #[test]
    fn a_robot_clear_of_the_zones_changes_what_a_full_test_changes() {
        // Three robots wandering among relocated zones, against the same zones tested in
        // full at every update (their room cleared first): the same entries, insides,
        // touches, zones and draws, update by update (robots 0 and 1 updated with their
        // touch, robot 2 without).
        use rand::RngExt;
        let mut w = World::empty(1000.0, 1000.0);
        for (x, y, r) in [(200.0, 200.0, 40.0), (700.0, 300.0, 60.0), (500.0, 800.0, 30.0)] {
            w.zones.push(Zone { center: Point::new(x, y), radius_mm: r });
        }
        let scene = Scene::new(&w, 100.0);
        let starts = [Vector::new(100.0, 100.0), Vector::new(900.0, 900.0), Vector::new(500.0, 500.0)];
        let mut cached = Zones::new(&w.zones, true, &starts, 35.0);
        let mut full = cached.clone();
        let (mut rng_a, mut rng_b, mut walk) =
            (SimRng::seed_from_u64(3), SimRng::seed_from_u64(3), SimRng::seed_from_u64(4));
        let mut at = starts;
        let (mut skipped, mut visits) = (0, 0);
        for _ in 0..20_000 {
            let r = walk.random_range(0..3);
            let step = if walk.random_range(0..10) == 0 { 120.0 } else { 6.0 };
            let p = at[r] + Vector::new(walk.random_range(-step..step), walk.random_range(-step..step));
            at[r] = p.clamp(Vector::ZERO, Vector::splat(1000.0));
            skipped += usize::from(cached.clear.robots[r].at.distance(at[r]) < cached.clear.robots[r].room_mm);
            full.clear.robots[r].room_mm = f32::NEG_INFINITY;
            let (entered, touching) = if r == 2 {
                (cached.update(r, at[r], &scene, &mut rng_a), cached.touching(r))
            } else {
                cached.update_touching(r, at[r], &scene, &mut rng_a)
            };
            assert_eq!((entered, touching), (full.update(r, at[r], &scene, &mut rng_b), full.touching(r)));
            assert_eq!(cached.entered(r), full.entered(r));
            assert_eq!((cached.states(), &cached.inside), (full.states(), &full.inside));
            visits += entered;
        }
        assert_eq!(rng_a.random::<u64>(), rng_b.random::<u64>(), "the same draws");
        assert!(skipped > 5_000 && visits > 20, "{skipped} updates skipped, {visits} visits");
    }

    #[test]
    fn each_robot_enters_on_its_own_and_the_visits_are_shared() {
        let scene = Scene::new(&World::empty(500.0, 500.0), 100.0);
        let mut rng = SimRng::seed_from_u64(0);
        let zone = [Zone { center: Point::new(250.0, 250.0), radius_mm: 50.0 }];
        // Robot 1 starts inside (not a visit), robot 0 outside.
        let mut z = Zones::new(&zone, false, &[Vector::new(100.0, 250.0), Vector::new(250.0, 250.0)], 35.0);
        assert!(!z.touching(0) && z.touching(1));
        assert_eq!(z.update(0, Vector::new(200.0, 250.0), &scene, &mut rng), 1);
        // Robot 1 staying inside is no new visit; leaving and coming back is.
        assert_eq!(z.update(1, Vector::new(260.0, 250.0), &scene, &mut rng), 0);
        assert_eq!(z.update(1, Vector::new(400.0, 250.0), &scene, &mut rng), 0);
        assert!(z.touching(0) && !z.touching(1));
        assert_eq!(z.update(1, Vector::new(300.0, 250.0), &scene, &mut rng), 1);
        assert_eq!(z.total_visits(), 2);
    }
}
