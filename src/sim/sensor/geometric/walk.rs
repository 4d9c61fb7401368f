//! A crowded read's rays walked through the scene's [`RayGrid`]: which obstacles each
//! sensor's rays meet before their first certain hits, so that only those are folded.
//!
//! Folding only these, in the scene's order, gives each ray the same nearest hit, bit for bit,
//! as folding the robot's whole list. Every other obstacle misses the ray by a margin (its
//! bounding disc, [`misses_disc`], or for a box along the axes, the box grown by the
//! margin), or lies clearly farther along the ray than a certain hit, or beyond the range. And every test of the fold leaves a ray alone when an obstacle is clearly
//! farther than its nearest hit so far, whatever came before it, so such an obstacle changes
//! nothing wherever it comes in the order: the fold over the whole list and the fold over
//! the walked ones agree once they reach the obstacles that can be nearest, and those are in
//! both, in the same order. The test `walking_the_rays_gives_the_readings_of_the_whole_list`
//! checks it read by read.

use std::cell::RefCell;

use parry2d::math::Vector;

use super::{BOUND_MARGIN_MM, RAYS, misses_disc};
use crate::robot::IR_COUNT;
use crate::sim::scene::ray_grid::{RayGrid, stop_beyond};

/// The obstacles met by a read's walks, with the sensors whose rays met each.
#[derive(Default)]
pub(super) struct Walked {
    /// Per obstacle of the scene, what this read's walks found of it (valid when its `read`
    /// is this read's number).
    slots: Vec<Slot>,
    /// The obstacles that met a ray, in the scene's order once a walk is done.
    met: Vec<u32>,
    /// This read's number: slots of other numbers are stale, and count as empty.
    read: u32,
}

// One bit per ray of the read.
const _: () = assert!(IR_COUNT * RAYS <= 64);

/// What the walks of one read found of one obstacle.
#[derive(Default, Clone, Copy)]
struct Slot {
    /// The read these bits belong to.
    read: u32,
    /// Bit `s · RAYS + j`: ray `j` of sensor `s` has tested the obstacle.
    tested: u64,
    /// Bit `s · RAYS + j`: ray `j` of sensor `s` meets the obstacle before its walk stops.
    met: u64,
}

thread_local! {
    /// One per thread, reused by every read: a read allocates nothing once it has grown.
    static WALKED: RefCell<Walked> = RefCell::default();
}

/// Run `f` with this thread's [`Walked`].
#[inline]
pub(super) fn with_walked<R>(f: impl FnOnce(&mut Walked) -> R) -> R {
    WALKED.with_borrow_mut(f)
}

impl Walked {
    /// Walk every ray (sensor positions `origins`, unit directions `dirs`, world frame, mm)
    /// through `grid` (of a scene of `obstacles` obstacles) up to `range_mm`. Returns `false`
    /// when a ray leaves the grid: then the walks are incomplete and must not be used.
    ///
    /// An obstacle meets a ray when the ray passes its bounding disc ([`misses_disc`]), or for
    /// a box along the axes, the box grown by [`BOUND_MARGIN_MM`]: the fold would miss anything
    /// else as well. A ray that passes through such a box shrunk by the margin has certainly
    /// hit it, and its walk stops soon after.
    #[inline]
    pub(super) fn walk(
        &mut self,
        grid: &RayGrid,
        obstacles: usize,
        origins: &[Vector; IR_COUNT],
        dirs: &[[Vector; RAYS]; IR_COUNT],
        range_mm: f32,
    ) -> bool {
        self.met.clear();
        if self.slots.len() < obstacles {
            self.slots.resize(obstacles, Slot::default());
        }
        self.read = self.read.wrapping_add(1);
        if self.read == 0 {
            // Numbers wrapped: forget every slot rather than trust one from 2³² reads ago.
            self.slots.fill(Slot::default());
            self.read = 1;
        }
        let (slots, met, read) = (&mut self.slots, &mut self.met, self.read);
        for (s, (&origin, dirs)) in origins.iter().zip(dirs).enumerate() {
            for (j, &dir) in dirs.iter().enumerate() {
                let bit = 1u64 << (s * RAYS + j);
                let inv = Vector::new(1.0 / dir.x, 1.0 / dir.y);
                let inside = grid.walk(origin, dir, range_mm, |entries, limit| {
                    for e in entries {
                        let slot = &mut slots[e.index as usize];
                        if slot.read != read {
                            *slot = Slot { read, tested: 0, met: 0 };
                        }
                        if slot.tested & bit != 0 {
                            continue; // listed again in a later cell of this ray
                        }
                        slot.tested |= bit;
                        let to_centre = e.center - origin;
                        if e.half.x >= 0.0 {
                            let grown = e.half + Vector::splat(BOUND_MARGIN_MM);
                            if slab(-to_centre, dir, inv, grown, *limit).is_none() {
                                continue;
                            }
                            if let Some(t) = slab(-to_centre, dir, inv, e.half - Vector::splat(BOUND_MARGIN_MM), *limit)
                            {
                                *limit = min(*limit, stop_beyond(t));
                            }
                        } else if misses_disc(dir, to_centre, e.half.y + BOUND_MARGIN_MM, *limit) {
                            continue;
                        }
                        if slot.met == 0 {
                            met.push(e.index);
                        }
                        slot.met |= bit;
                    }
                });
                if !inside {
                    return false;
                }
            }
        }
        met.sort_unstable();
        true
    }

    /// The obstacles met, in the scene's order, each with the sensors whose rays met it as a
    /// mask in [`Wedges::mask`]'s layout (bit `s` set for sensor `s`).
    ///
    /// [`Wedges::mask`]: super::cull::Wedges::mask
    #[inline]
    pub(super) fn met(&self) -> impl Iterator<Item = (usize, u64)> + '_ {
        self.met.iter().map(|&i| {
            let rays = self.slots[i as usize].met;
            let sensors =
                (0..IR_COUNT).fold(0, |bits, s| bits | (u64::from((rays >> (s * RAYS)) & ((1 << RAYS) - 1) != 0) << s));
            (i as usize, sensors)
        })
    }
}

/// Where the ray from `l` (relative to a box's centre; unit direction `d`, `inv` its
/// componentwise inverse) enters the box of half extents `half` about the centre, mm (0 when
/// it starts inside), or `None` when it misses it or enters beyond `max_mm`.
#[inline]
fn slab(l: Vector, d: Vector, inv: Vector, half: Vector, max_mm: f32) -> Option<f32> {
    let (mut t_in, mut t_out) = (0.0f32, max_mm);
    for (la, da, ia, ha) in [(l.x, d.x, inv.x, half.x), (l.y, d.y, inv.y, half.y)] {
        if da == 0.0 {
            if la.abs() > ha {
                return None;
            }
            continue;
        }
        let (t1, t2) = ((-ha - la) * ia, (ha - la) * ia);
        t_in = max(t_in, min(t1, t2));
        t_out = min(t_out, max(t1, t2));
    }
    (t_in <= t_out).then_some(t_in)
}

/// The smaller of two numbers that are not NaN, in one instruction (`f32::min` also handles NaN).
#[inline]
fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// The larger of two numbers that are not NaN, in one instruction.
#[inline]
fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use crate::robot::{IR_COUNT, ProximityRaw};
    use crate::sim::sensor::{GeometricIr, IrNoise, SensorUnits};
    use crate::sim::{Body, Model, Pose, Scene, SimRng};

    /// Every KSim world in `$YAKS_KSIM_WORLDS`, with its name; `None`, after a `SKIPPED` line,
    /// when the variable is unset (a failure under CI, where the worlds are provided).
    fn ksim_worlds() -> Option<Vec<(String, crate::world::World)>> {
        let Some(dir) = std::env::var_os("YAKS_KSIM_WORLDS") else {
            let why = "needs the KSim 2.0 worlds; set YAKS_KSIM_WORLDS to their WORLD folder";
            assert!(std::env::var_os("CI").is_none(), "{why}");
            let test = std::thread::current().name().unwrap_or("a test").to_string();
            eprintln!("SKIPPED: {test}: {why}");
            return None;
        };
        let mut paths: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("a folder entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "world"))
            .collect();
        paths.sort();
        assert!(paths.len() >= 19, "{} KSim worlds in {}", paths.len(), dir.display());
        let load = |p: &std::path::Path| crate::world::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).0;
        Some(
            paths.iter().map(|p| (p.file_stem().unwrap_or_default().to_string_lossy().into_owned(), load(p))).collect(),
        )
    }

    /// Both robots, with and without noise.
    fn models() -> [(Body, GeometricIr); 3] {
        [
            (Body::default(), GeometricIr::noise_free()),
            (Body::default(), GeometricIr::default()),
            (Body::new(Model::KheperaI), GeometricIr::khepera1().with_noise(IrNoise::NONE)),
        ]
    }

    /// The read cast through the scene's pixels (every read, not only crowded ones), whether
    /// it did, and the next draw of its generator.
    fn cast_read(m: &GeometricIr, scene: &Scene, body: &Body, pose: &Pose, seed: u64) -> (ProximityRaw, bool, u64) {
        let (mut rng, mut out) = (SimRng::seed_from_u64(seed), [0; IR_COUNT]);
        let cast = m.proximity_with(scene, &[], body, pose, &SensorUnits::IDEAL, &mut rng, &mut out, 0);
        (out, cast, rng.random())
    }

    /// A pose anywhere in a KSim arena (1000 x 1000 mm), inside obstacles too, at any heading.
    fn random_pose(rng: &mut SimRng) -> Pose {
        Pose {
            x_mm: rng.random_range(0.0..1000.0),
            y_mm: rng.random_range(0.0..1000.0),
            heading_rad: rng.random_range(-3.2..3.2),
        }
    }

    #[test]
    fn reads_cast_through_the_pixels_are_within_1_raw_of_the_plain_read_in_every_ksim_world() {
        // Against the plain read (each ray cast through `Scene::cast_ray`), with the same
        // draws.
        let Some(worlds) = ksim_worlds() else { return };
        let mut rng = SimRng::seed_from_u64(31);
        let (mut cast, mut lit, mut reads) = (0, 0, 0);
        for (name, world) in &worlds {
            for (body, m) in &models() {
                let scene = Scene::with_pixels(world, body.scene_reach_mm(m)).expect("a KSim world is pixels");
                for _ in 0..200 {
                    let pose = random_pose(&mut rng);
                    let seed = rng.random();
                    let (got, was_cast, draw) = cast_read(m, &scene, body, &pose, seed);
                    let (mut plain, mut b) = ([0; IR_COUNT], SimRng::seed_from_u64(seed));
                    m.plain_read(&scene, body, &pose, &mut b, &mut plain);
                    let close = got.iter().zip(&plain).all(|(x, y)| x.abs_diff(*y) <= 1);
                    assert!(close, "{name}, {pose:?}: {got:?} against {plain:?}");
                    assert_eq!(draw, b.random::<u64>(), "the same draws");
                    cast += usize::from(was_cast);
                    lit += usize::from(got.iter().filter(|&&v| v > 20).count() >= 2);
                    reads += 1;
                }
            }
        }
        // The reads that are not cast have no obstacle listed near: in open space.
        assert!(cast * 5 > reads * 4 && lit * 2 > reads, "{cast} cast, {lit} lit of {reads}");
    }

    #[test]
    fn reads_cast_through_the_pixels_are_the_same_bits_on_any_thread() {
        let Some(worlds) = ksim_worlds() else { return };
        let chaos = &worlds.iter().find(|(n, _)| n == "chaos").expect("chaos.world").1;
        let (body, m) = (Body::default(), GeometricIr::default());
        let scene = Scene::new(chaos, body.scene_reach_mm(&m));
        assert!(scene.pixels().is_some(), "chaos is crowded");
        let mut rng = SimRng::seed_from_u64(32);
        let poses: Vec<(Pose, u64)> = (0..2000).map(|_| (random_pose(&mut rng), rng.random())).collect();
        let read_all = |poses: &[(Pose, u64)]| -> Vec<_> {
            poses.iter().map(|(p, seed)| cast_read(&m, &scene, &body, p, *seed)).collect()
        };
        let once = read_all(&poses);
        assert_eq!(once, read_all(&poses), "twice on one thread");
        let halves: Vec<_> = std::thread::scope(|s| {
            let jobs: Vec<_> = poses.chunks(500).map(|c| s.spawn(move || read_all(c))).collect();
            jobs.into_iter().flat_map(|j| j.join().expect("a reading thread")).collect()
        });
        assert_eq!(once, halves, "on four threads");
        assert!(once.iter().filter(|(_, cast, _)| *cast).count() > 1000);
    }
}
