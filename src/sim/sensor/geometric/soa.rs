//! A read's rays as a structure of arrays: one lane per ray (8 sensors × [`RAYS`] rays, lane
//! `s · RAYS + j` for ray `j` of sensor `s`), each field an array over the lanes, so that
//! folding one obstacle into every ray is a few loops without branches, the same operations
//! on every lane, which the compiler turns into vector instructions.
//!
//! The loops are generic over a chunk width `W`: lanes go `W` at a time, and a chunk none of
//! whose sensors the obstacle can meet is skipped. `simd` compiles them once per instruction
//! set (1 lane at a time for the scalar level, 8 for SSE2 and AVX2, 16 for AVX-512). Every
//! lane performs the same IEEE operations in the same order whatever `W` and the instruction
//! set (the compiler neither reassociates nor fuses floating-point operations), and a lane
//! of a sensor the obstacle cannot meet is left alone by the fold (the culling's margin is far
//! above the rounding), so every level gives the same readings, bit for bit.

use parry2d::math::Vector;

use super::RAYS;
use crate::robot::IR_COUNT;
use crate::sim::scene::pixels::Pixels;

/// Lanes in use: one per ray.
pub(super) const LANES: usize = IR_COUNT * RAYS;

/// Lanes stored: [`LANES`] rounded up to a whole number of the widest chunk (16). The lanes
/// past [`LANES`] hold a harmless ray and are never read back.
pub(super) const PADDED: usize = 48;

const _: () = assert!(PADDED >= LANES && PADDED.is_multiple_of(16));

/// Every ray of one read: where it starts, where it points and its nearest hit so far.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Rays {
    /// Start of each ray (its sensor's position), world frame, mm.
    pub(super) ox: [f32; PADDED],
    pub(super) oy: [f32; PADDED],
    /// Unit direction of each ray, world frame.
    pub(super) dx: [f32; PADDED],
    pub(super) dy: [f32; PADDED],
    /// Distance of each ray's nearest hit so far, mm (the range: no hit).
    pub(super) dist: [f32; PADDED],
    /// Incidence cosine of that hit (0: no hit).
    pub(super) cos: [f32; PADDED],
}

impl Rays {
    /// Rays of `range_mm` with no hit yet, all starting at the origin along +x (the caller
    /// places the first [`LANES`]).
    #[inline]
    pub(super) fn new(range_mm: f32) -> Self {
        Self {
            ox: [0.0; PADDED],
            oy: [0.0; PADDED],
            dx: [1.0; PADDED],
            dy: [0.0; PADDED],
            dist: [range_mm; PADDED],
            cos: [0.0; PADDED],
        }
    }

    /// Each sensor's ray directions, for the walks that go sensor by sensor (`walk`, the
    /// scene's pixels).
    #[inline]
    pub(super) fn dirs(&self) -> [[Vector; RAYS]; IR_COUNT] {
        std::array::from_fn(|s| std::array::from_fn(|j| Vector::new(self.dx[s * RAYS + j], self.dy[s * RAYS + j])))
    }
}

/// Cast the rays through `pixels`, `W` lanes at a time (see `Pixels::cast_lanes`): the lanes
/// in use, rounded up to whole chunks, whose padding is neither checked nor walked.
#[inline(always)]
pub(super) fn cast<const W: usize>(pixels: &Pixels, rays: &mut Rays, range_mm: f32) -> Option<bool> {
    let n = LANES.next_multiple_of(W);
    let Rays { ox, oy, dx, dy, dist, cos } = rays;
    let (o, d, hits) = ((&ox[..n], &oy[..n]), (&dx[..n], &dy[..n]), (&mut dist[..n], &mut cos[..n]));
    pixels.cast_lanes::<W>(None, o, d, range_mm, hits, LANES)
}

/// One obstacle as the lanes see it (see [`crate::sim::scene::Obstacle`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Target {
    /// Centre, world frame, mm.
    pub(super) cx: f32,
    pub(super) cy: f32,
    /// The shape's x axis in the world (cos, sin of its rotation); unused for a disc.
    pub(super) ax: f32,
    pub(super) ay: f32,
    /// Half extents of a box, mm; for a disc, `hx` is the radius.
    pub(super) hx: f32,
    pub(super) hy: f32,
    /// A disc (else a box).
    pub(super) round: bool,
    /// A box whose frame is the world's: its x axis is exactly (1, −0), as every box that
    /// is not turned has it (the outer walls, every KSim bitmap box), so that a ray's start
    /// needs no turning into the box's frame (see [`fold`]).
    pub(super) aligned: bool,
}

impl Target {
    /// Whether (`ax`, `ay`) is (1, −0), bit for bit (see [`Target::aligned`]; the read
    /// takes it from [`crate::sim::scene::Obstacle::x_axis_in_world`]).
    #[cfg(test)]
    pub(super) fn is_world_frame(ax: f32, ay: f32) -> bool {
        ax.to_bits() == 1.0f32.to_bits() && ay.to_bits() == (-0.0f32).to_bits()
    }
}

/// Per chunk `k` of `w` lanes, the sensors (bits of a [`super::cull::Wedges::mask`]) it
/// holds rays of (0 past the last chunk).
const fn chunk_sensors(w: usize) -> [u64; PADDED] {
    let mut table = [0; PADDED];
    let mut k = 0;
    while k * w < PADDED {
        let mut s = 0;
        while s < IR_COUNT {
            table[k] |= ((s * RAYS < (k + 1) * w && k * w < (s + 1) * RAYS) as u64) << s;
            s += 1;
        }
        k += 1;
    }
    table
}

/// `a < b ? a : b` and `a < b ? b : a`: the orders of two values as one instruction each on
/// every instruction set (unlike `f32::min`, whose NaN rule costs more), the same on every lane.
#[inline(always)]
fn order(a: f32, b: f32) -> (f32, f32) {
    if a < b { (a, b) } else { (b, a) }
}

/// Fold obstacle `t` into the rays of the sensors that `mask` names (and perhaps into others
/// it cannot meet, which it leaves alone): a hit nearer than a ray's nearest so far becomes its
/// nearest (every ray starts at its range, so only hits within the range count). A ray that
/// starts inside the obstacle hits it at 0 with cosine 1.
///
/// Each lane computes its candidate distance (infinite for a miss) with selects only, no
/// boolean arithmetic, so that every mask stays in a vector register.
#[inline(always)]
pub(super) fn fold<const W: usize>(rays: &mut Rays, t: &Target, mask: u64) {
    if t.round {
        let (r2, inv_r) = (t.hx * t.hx, 1.0 / t.hx);
        // Fewer than 16 lanes at a time, the compiler vectorises a disc only as a loop that
        // updates a copy in place (see `each_lane`).
        let update = if W < 16 { Update::InPlace } else { Update::Fresh };
        each_lane::<W>(rays, t, (mask, update), |vx, vy, dx, dy| {
            let along = vx * dx + vy * dy;
            let c = (vx * vx + vy * vy) - r2;
            let disc = along * along - c;
            let root = (if disc > 0.0 { disc } else { 0.0 }).sqrt();
            // Outside, a hit needs the disc ahead (along < 0) and the line to meet it.
            let ahead = if disc >= 0.0 { -along - root } else { f32::INFINITY };
            let ahead = if along < 0.0 { ahead } else { f32::INFINITY };
            let inside = c <= 0.0;
            (if inside { 0.0 } else { ahead }, if inside { 1.0 } else { root * inv_r })
        });
    } else if t.aligned {
        each_lane::<W>(rays, t, (mask, Update::Fresh), |lx, ly, dx, dy| {
            // The turn into the box's frame below, by (1, −0), gives a start's x and y back up
            // to the sign of a zero, which changes nothing (such a zero is only subtracted from
            // a half extent); the direction is turned as below, the same numbers.
            let (one, zero) = (1.0f32, -0.0f32);
            let (ldx, ldy) = (dx * one + dy * zero, dy * one - dx * zero);
            slabs((lx, ly), (1.0 / ldx, 1.0 / ldy), (ldx.abs(), ldy.abs()), t)
        });
    } else if t.ay == 1.0 {
        // A box turned a quarter (the maze's walls drawn along +y, axis (−4.4·10⁻⁸, 1)):
        // the turn below without its products by 1, which give their factor back exactly.
        each_lane::<W>(rays, t, (mask, Update::Fresh), |vx, vy, dx, dy| {
            let (lx, ly) = (vx * t.ax + vy, vy * t.ax - vx);
            let (ldx, ldy) = (dx * t.ax + dy, dy * t.ax - dx);
            slabs((lx, ly), (1.0 / ldx, 1.0 / ldy), (ldx.abs(), ldy.abs()), t)
        });
    } else if t.ay == -1.0 {
        // Turned a quarter the other way (drawn along −y): a product by −1 is the negation,
        // and adding a negation is subtracting, exactly.
        each_lane::<W>(rays, t, (mask, Update::Fresh), |vx, vy, dx, dy| {
            let (lx, ly) = (vx * t.ax - vy, vy * t.ax + vx);
            let (ldx, ldy) = (dx * t.ax - dy, dy * t.ax + dx);
            slabs((lx, ly), (1.0 / ldx, 1.0 / ldy), (ldx.abs(), ldy.abs()), t)
        });
    } else {
        turned::<W>(rays, t, mask);
    }
}

/// [`fold`] of a box at any angle: each ray turned into the box's frame, then the slabs.
#[inline(always)]
fn turned<const W: usize>(rays: &mut Rays, t: &Target, mask: u64) {
    each_lane::<W>(rays, t, (mask, Update::Fresh), |vx, vy, dx, dy| {
        let (lx, ly) = (vx * t.ax + vy * t.ay, vy * t.ax - vx * t.ay);
        let (ldx, ldy) = (dx * t.ax + dy * t.ay, dy * t.ax - dx * t.ay);
        slabs((lx, ly), (1.0 / ldx, 1.0 / ldy), (ldx.abs(), ldy.abs()), t)
    });
}

/// The slab test of box `t` for a ray from `(lx, ly)` in the box's frame whose direction
/// there has reciprocals `(ix, iy)` and magnitudes `(ax, ay)`: entering both slabs is
/// entering the box. The distance of the hit (infinite for none) and its incidence cosine.
#[inline(always)]
fn slabs((lx, ly): (f32, f32), (ix, iy): (f32, f32), (ax, ay): (f32, f32), t: &Target) -> (f32, f32) {
    let (nx, fx) = order((-t.hx - lx) * ix, (t.hx - lx) * ix);
    let (ny, fy) = order((-t.hy - ly) * iy, (t.hy - ly) * iy);
    let y_face = ny > nx;
    let t_in = if y_face { ny } else { nx };
    let t_out = if fy < fx { fy } else { fx };
    let face = if y_face { ay } else { ax };
    let outside = t_in > 0.0;
    let start = if outside { t_in } else { 0.0 };
    (if t_out >= start { start } else { f32::INFINITY }, if outside { face } else { 1.0 })
}

/// How [`each_lane`] updates a chunk's nearest hits: the same values either way.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Update {
    /// Into new arrays from the old values read through `simd::opaque::read`: no masked store.
    Fresh,
    /// A copy of the old values updated in place, the form the compiler's loop vectoriser
    /// takes where it leaves the other's square roots scalar (a disc, 8 lanes at a time: its
    /// cost model at AVX2), at the price of a masked store into the copy at AVX2.
    InPlace,
}

/// Run `hit` on every lane of the chunks that hold a ray of a sensor in `mask`: from a ray's
/// start less the centre of `t` and its direction (x, y, x, y) it gives the distance of the
/// obstacle's hit (infinite for none) and its incidence cosine, which replace the ray's
/// nearest if nearer.
#[inline(always)]
fn each_lane<const W: usize>(
    rays: &mut Rays,
    t: &Target,
    (mask, update): (u64, Update),
    hit: impl Fn(f32, f32, f32, f32) -> (f32, f32),
) {
    let (ox, _) = rays.ox.as_chunks::<W>();
    let (oy, _) = rays.oy.as_chunks::<W>();
    let (dx, _) = rays.dx.as_chunks::<W>();
    let (dy, _) = rays.dy.as_chunks::<W>();
    let (dist, _) = rays.dist.as_chunks_mut::<W>();
    let (cos, _) = rays.cos.as_chunks_mut::<W>();
    let chunks = ox.iter().zip(oy).zip(dx.iter().zip(dy)).zip(dist.iter_mut().zip(cos));
    let sensors = const { chunk_sensors(W) };
    // The chunks that hold a lane in use (a padding chunk has no sensor).
    for (k, (((ox, oy), (dx, dy)), (dist, cos))) in chunks.enumerate().take(LANES.div_ceil(W)) {
        if mask & sensors[k] == 0 {
            continue;
        }
        // Updated in registers and stored whole: a store under a condition would not vectorise
        // without masked stores (SSE2 has none).
        if update == Update::InPlace {
            let (mut nd, mut nc) = (*dist, *cos);
            for i in 0..W {
                let (d, incidence) = hit(ox[i] - t.cx, oy[i] - t.cy, dx[i], dy[i]);
                let nearer = d < nd[i];
                nd[i] = if nearer { d } else { nd[i] };
                nc[i] = if nearer { incidence } else { nc[i] };
            }
            (*dist, *cos) = (nd, nc);
            continue;
        }
        // The nearest so far are read through a pointer the compiler cannot see through
        // (`simd::opaque::read`), so that it cannot merge the select with the store into a
        // masked store (AVX's `vmaskmovps`, AVX-512's masked `vmovups`), which it did, into a
        // copy on the stack read back at once: a load that a masked store cannot forward to
        // waits for the store to reach the cache. The new values go into arrays of their own,
        // only written (a copy updated in place is what the compiler turned into the masked
        // store). The same values, the same selects; only where the old values are loaded from
        // is hidden.
        let (old_d, old_c) = (super::simd::opaque::read(dist), super::simd::opaque::read(cos));
        let (mut nd, mut nc) = ([0.0f32; W], [0.0f32; W]);
        for i in 0..W {
            let (d, incidence) = hit(ox[i] - t.cx, oy[i] - t.cy, dx[i], dy[i]);
            let nearer = d < old_d[i];
            nd[i] = if nearer { d } else { old_d[i] };
            nc[i] = if nearer { incidence } else { old_c[i] };
        }
        (*dist, *cos) = (nd, nc);
    }
}

/// The light of each sensor: the sum, in ray order from 0, of its rays' light,
/// `strength · cos · max(1 / (max(d, 1) + d₀)² − taper, 0)` (see the module documentation of
/// `geometric`: `offset_mm` is `d₀`), each ray's worked out `W` lanes at a time. The AVX-512
/// level has its own (`simd`), the same operations in the same order.
#[inline(always)]
pub(super) fn sensor_light<const W: usize>(
    rays: &Rays,
    strength: &[f32; PADDED],
    (offset_mm, taper): (f32, f32),
) -> [f32; IR_COUNT] {
    let mut light = [0.0f32; PADDED];
    let (dist, _) = rays.dist.as_chunks::<W>();
    let (cos, _) = rays.cos.as_chunks::<W>();
    let (strength, _) = strength.as_chunks::<W>();
    let (out, _) = light.as_chunks_mut::<W>();
    for (((dist, cos), strength), out) in dist.iter().zip(cos).zip(strength).zip(out) {
        for i in 0..W {
            let d = (if dist[i] > 1.0 { dist[i] } else { 1.0 }) + offset_mm;
            let falloff = 1.0 / (d * d) - taper;
            out[i] = strength[i] * cos[i] * if falloff > 0.0 { falloff } else { 0.0 };
        }
    }
    let (rays, _) = light.as_chunks::<RAYS>();
    std::array::from_fn(|s| rays[s].iter().fold(0.0, |sum, l| sum + l))
}

/// The signature of [`sensor_light`]: each level's read is given its own.
pub(super) type SensorLight = fn(&Rays, &[f32; PADDED], (f32, f32)) -> [f32; IR_COUNT];

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::sim::SimRng;

    /// A coordinate, sometimes one of the values where a signed zero or an edge could tell
    /// the two folds apart.
    fn pick(rng: &mut SimRng, special: &[f32], lo: f32, hi: f32) -> f32 {
        if rng.random_range(0..4) == 0 { special[rng.random_range(0..special.len())] } else { rng.random_range(lo..hi) }
    }

    /// Rays of 120 mm from random starts, a quarter of them on the edges of a box at
    /// (`cx`, `cy`) of half extents (`ex`, `ey`) along x and y, on its centre lines or at ±0,
    /// and in random directions, a third of them along the axes (±0 components).
    fn random_rays(rng: &mut SimRng, (cx, cy): (f32, f32), (ex, ey): (f32, f32)) -> Rays {
        let mut rays = Rays::new(120.0);
        for l in 0..LANES {
            rays.ox[l] = pick(rng, &[cx - ex, cx + ex, cx, 0.0, -0.0], -150.0, 150.0);
            rays.oy[l] = pick(rng, &[cy - ey, cy + ey, cy, 0.0, -0.0], -150.0, 150.0);
            let a: f32 = rng.random_range(-3.2..3.2);
            (rays.dx[l], rays.dy[l]) = match rng.random_range(0..6) {
                0 => (0.0, if a < 0.0 { -1.0 } else { 1.0 }),
                1 => (-0.0, if a < 0.0 { -1.0 } else { 1.0 }),
                2 => (if a < 0.0 { -1.0 } else { 1.0 }, 0.0),
                3 => (if a < 0.0 { -1.0 } else { 1.0 }, -0.0),
                _ => (crate::math::cos_f32(a), crate::math::sin_f32(a)),
            };
        }
        rays
    }

    #[test]
    fn a_box_turned_a_quarter_folds_as_any_turned_one() {
        // Boxes whose axis is (a, ±1) (a wall drawn along y: a ≈ −4.4·10⁻⁸), and (±0, ±1),
        // folded by the quarter turn's shortcut and by the general turn: the same distances
        // and cosines, bit for bit, rays along the axes (±0 components) and starts on the
        // edges included; and the maze's walls drawn along y are such boxes.
        let mut rng = SimRng::seed_from_u64(6);
        let quarter = std::f32::consts::FRAC_PI_2;
        for k in 0..2000 {
            let ay = if k % 2 == 0 { 1.0 } else { -1.0 };
            let ax = [crate::math::cos_f32(quarter), -crate::math::cos_f32(quarter), 0.0, -0.0][k % 4];
            let (hx, hy) = (pick(&mut rng, &[0.0, 20.0], 0.0, 60.0), pick(&mut rng, &[0.0, 10.0], 0.0, 60.0));
            let (cx, cy) = (rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
            let t = Target { cx, cy, ax, ay, hx, hy, round: false, aligned: false };
            // In the world, the quarter-turned box's extents along x and y are hy and hx.
            let rays = random_rays(&mut rng, (cx, cy), (hy, hx));
            let (mut a, mut b, mut c) = (rays, rays, rays);
            fold::<1>(&mut a, &t, u64::MAX);
            turned::<1>(&mut b, &t, u64::MAX);
            fold::<8>(&mut c, &t, u64::MAX);
            let bits = |r: &Rays| (r.dist.map(f32::to_bits), r.cos.map(f32::to_bits));
            assert_eq!(bits(&a), bits(&b), "{t:?}");
            assert_eq!(bits(&a), bits(&c), "{t:?}");
        }
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let (world, _) = crate::world::load(&root.join("worlds/maze.world")).expect("the maze");
        let scene = crate::sim::Scene::new(&world, 155.0);
        let along_y = scene.obstacles().iter().filter(|o| o.x_axis_in_world().0.y.abs() == 1.0).count();
        assert_eq!(along_y, 5, "the maze's five walls drawn along y");
    }

    #[test]
    fn a_box_in_the_worlds_frame_folds_as_a_turned_one() {
        // The same box folded as one in the world's frame and through the general turn by
        // (1, −0): the same distances and cosines, bit for bit, rays along the axes (±0
        // components), starts on the edges and inside, and boxes of no thickness included.
        let mut rng = SimRng::seed_from_u64(5);
        for _ in 0..2000 {
            let (hx, hy) = (pick(&mut rng, &[0.0, 20.0], 0.0, 60.0), pick(&mut rng, &[0.0, 10.0], 0.0, 60.0));
            let (cx, cy) = (rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
            let aligned = Target { cx, cy, ax: 1.0, ay: -0.0, hx, hy, round: false, aligned: true };
            assert!(Target::is_world_frame(aligned.ax, aligned.ay));
            let turned = Target { aligned: false, ..aligned };
            let rays = random_rays(&mut rng, (cx, cy), (hx, hy));
            let (mut a, mut b) = (rays, rays);
            fold::<1>(&mut a, &aligned, u64::MAX);
            fold::<1>(&mut b, &turned, u64::MAX);
            let bits = |r: &Rays| (r.dist.map(f32::to_bits), r.cos.map(f32::to_bits));
            assert_eq!(bits(&a), bits(&b), "{aligned:?}");
            let mut c = rays;
            fold::<8>(&mut c, &aligned, u64::MAX);
            assert_eq!(bits(&a), bits(&c), "{aligned:?}");
        }
    }
}
