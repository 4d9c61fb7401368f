//! A scene made only of boxes along the axes on a 2 mm lattice (a KSim world: its bitmap's
//! pixel boxes and the outer slabs), as the bitmap of its [`PIXEL_MM`] pixels, so that a ray
//! finds its first hit by walking the pixels it crosses (Amanatides and Woo's traversal)
//! instead of testing the hundreds of small boxes within reach.
//!
//! The union of closed boxes on the lattice is exactly the union of the closed pixels they
//! cover, so the first boundary crossing into a set pixel is where the ray first meets an
//! obstacle, and the axis of that boundary is the face's normal. Only the rounding of the
//! crossing distances differs from casting the ray against each box (about 10⁻⁵ mm), and a
//! ray that grazes a face or slips exactly through the corner where two pixels touch, which
//! random rays never do.
//!
//! Each free pixel also stores, for each quadrant of directions, the side of the largest
//! square of free pixels that has it at a corner and extends toward that quadrant, so that a
//! ray jumps across the free square ahead of it instead of stepping (a ray moving toward +x
//! and +y from inside a pixel never enters a pixel left of or below it, so only the square
//! ahead matters: an obstacle beside or behind the ray no longer shortens its jumps). And
//! its Chebyshev distance to the nearest set pixel, which bounds the robot's clearance.
//!
//! A read's rays walk one at a time, or in lanes of a vector, each lane taking the next ray
//! when its own walk ends, with a select wherever the walk a ray at a time branches (see
//! `Pixels::cast_lanes`): the same pixels, the same operations, the same bits.
//!
//! Units: millimetres, f32, world frame. Pixels are aligned on whole multiples of
//! [`PIXEL_MM`] from the world's origin.

use parry2d::math::Vector;

use super::Obstacle;
use super::ray_grid::clearances;
use crate::sim::float::floor_small;

/// Side of a pixel, mm: a KSim bitmap's.
pub const PIXEL_MM: f32 = 2.0;

/// Most pixels a bitmap may have (one byte each): a 4 m square arena.
pub const MAX_PIXELS: usize = 1 << 22;

/// A walk jumps over free pixels when it may jump more than this many at once: from every
/// free pixel whose free square ahead is 2 pixels wide or more. The walks in lanes, where a
/// jump costs what a step does, gain from each one (in KSim's `chaos`, 33 turns a read
/// instead of 41 when they jumped only across squares 5 pixels wide or more, around the
/// pixel). The walk of one ray at a time (the levels without AVX2) pays a little for its
/// shortest jumps, and jumps from the same pixels, so as to meet the same ones.
pub(crate) const JUMP_PIXELS: u8 = 1;

/// Rays whose walks' starts are worked out at once, before they are walked: a whole read's
/// (40 rays, 48 lanes stored), a multiple of every chunk width.
const BLOCK: usize = 48;

/// The length of a block's [`Starts`] arrays: 8 lanes more than its rays, so that a vector
/// kernel may load 8 from any ray's.
pub(crate) const PADDED_BLOCK: usize = BLOCK + 8;

/// Where the walks of a block's rays start, an array over the rays each: where in
/// [`Pixels::ahead`] the ray's pixel and quadrant are (the start of the quadrant's plane plus
/// the pixel's row-major index), the distance along the ray to the next boundary between
/// columns and between rows (mm), the distance between boundaries per axis (mm, ∞ along an
/// axis the ray does not cross), the boundaries per mm along the ray per axis (their inverse,
/// for counting crossings), and the index step across them (in a plane of [`Pixels::ahead`],
/// a byte a pixel).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Starts {
    pub(crate) at: [i32; PADDED_BLOCK],
    pub(crate) next: [[f32; PADDED_BLOCK]; 2],
    pub(crate) delta: [[f32; PADDED_BLOCK]; 2],
    pub(crate) per_mm: [[f32; PADDED_BLOCK]; 2],
    pub(crate) step: [[i32; PADDED_BLOCK]; 2],
}

/// [`Pixels::ahead`] of a bitmap of `cols` × `rows` pixels (`set`, row-major). Each
/// quadrant's squares from the far side of the bitmap back: a free pixel's square is one more
/// than the least of its three neighbours' toward the quadrant (a neighbour off the bitmap
/// counts as set).
fn squares_ahead(set: &[bool], cols: usize, rows: usize) -> Vec<u8> {
    let pixels = cols * rows;
    let mut ahead = vec![0u8; 4 * pixels];
    // The squares of the row done last (the neighbours toward the quadrant) and of this one,
    // in the order the columns are done, from index 1: index 0 is off the bitmap, 0.
    let (mut done, mut row) = (vec![0u8; cols + 1], vec![0u8; cols + 1]);
    for quadrant in 0..4 {
        let (toward_left, toward_down) = (quadrant & 1 != 0, quadrant & 2 != 0);
        done.fill(0);
        let plane = &mut ahead[quadrant * pixels..][..pixels];
        for i in 0..rows {
            let r = if toward_down { i } else { rows - 1 - i };
            let cells = plane[r * cols..(r + 1) * cols].iter_mut().zip(&set[r * cols..(r + 1) * cols]);
            let mut square = |j: usize, (cell, &set): (&mut u8, &bool)| {
                let side = if set { 0 } else { row[j].min(done[j]).min(done[j + 1]).saturating_add(1) };
                row[j + 1] = side;
                *cell = side;
            };
            if toward_left {
                cells.enumerate().for_each(|(j, c)| square(j, c));
            } else {
                cells.rev().enumerate().for_each(|(j, c)| square(j, c));
            }
            std::mem::swap(&mut done, &mut row);
        }
    }
    ahead
}

/// The incidence cosine of a walk's hit at `entered_mm` along the ray: |d · n| for the normal
/// of the face it crossed into the set pixel, the component of its direction across that
/// face (`d_across`: x for a boundary between columns, else y); 1 for a ray that starts
/// inside one (`entered_mm` 0).
#[inline(always)]
pub(crate) fn incidence(entered_mm: f32, d_across: f32) -> f32 {
    if entered_mm <= 0.0 { 1.0 } else { d_across.abs() }
}

impl Starts {
    /// Every field 0, to be filled.
    #[inline(always)]
    pub(crate) fn zeroed() -> Self {
        Self {
            at: [0; PADDED_BLOCK],
            next: [[0.0; PADDED_BLOCK]; 2],
            delta: [[0.0; PADDED_BLOCK]; 2],
            per_mm: [[0.0; PADDED_BLOCK]; 2],
            step: [[0; PADDED_BLOCK]; 2],
        }
    }
}

/// Walks the first `live` rays of a block from their [`Starts`] through a bitmap's free
/// squares ahead (`squares`, see [`Pixels::ahead`]) up to `range_mm`, in lanes: each ray that
/// meets a set pixel gets its distance and [`incidence`] cosine in `dist` and `cos` by its
/// index in the block, as [`Pixels::cast_lanes`] says (`dx`, `dy` are the rays' directions).
/// Whether any did. A vector kernel of the read's `simd`; its reference, the tests'
/// `walk_in_lanes`.
pub(crate) type Walker = fn(&[u8], &Starts, usize, (&[f32], &[f32]), f32, (&mut [f32], &mut [f32])) -> bool;

/// A ray index of a lane that walks only to keep its place: its walks are ray 0's again and
/// their ends are thrown away.
#[cfg(test)]
const IDLE: usize = usize::MAX;

/// `W` walks at once, one a lane, each as a [`Starts`] gives it plus where the ray entered
/// its current pixel (`entered`, mm along it) and whether through a boundary between columns
/// (`across_x`, all ones, else 0), and both for the pixel it read at the last turn (`read_*`:
/// those of a hit). A turn (`Walks::turn`, or a vector kernel doing the same
/// operations per lane) moves every lane on at once.
#[cfg(test)]
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub(crate) struct Walks<const W: usize> {
    /// The pixel each lane is in (row-major index).
    pub(crate) at: [i32; W],
    /// The distances along the ray to the next boundary between columns, and rows (mm).
    pub(crate) next: [[f32; W]; 2],
    /// The distances between boundaries per axis (mm; ∞ along an axis not crossed).
    pub(crate) delta: [[f32; W]; 2],
    /// Boundaries per mm along the ray per axis (`1 / delta`).
    pub(crate) per_mm: [[f32; W]; 2],
    /// The index steps across a boundary per axis.
    pub(crate) step: [[i32; W]; 2],
    pub(crate) entered: [f32; W],
    pub(crate) across_x: [u32; W],
    pub(crate) read_entered: [f32; W],
    pub(crate) read_across_x: [u32; W],
    /// The ray (block index) each lane walks, or [`IDLE`].
    ray: [usize; W],
}

/// A turn of `W` walks through a bitmap's free squares ahead (see `Walks::turn`).
#[cfg(test)]
pub(crate) type Turn<const W: usize> = fn(&mut Walks<W>, &[u8], f32) -> (u32, u32);

#[cfg(test)]
impl<const W: usize> Walks<W> {
    /// Lanes that walk no ray yet, all at pixel 0 (each is given a ray before its first turn).
    #[inline(always)]
    pub(crate) fn idle() -> Self {
        Self {
            at: [0; W],
            next: [[0.0; W]; 2],
            delta: [[0.0; W]; 2],
            per_mm: [[0.0; W]; 2],
            step: [[0; W]; 2],
            entered: [0.0; W],
            across_x: [0; W],
            read_entered: [0.0; W],
            read_across_x: [0; W],
            ray: [IDLE; W],
        }
    }

    /// Lane `l` starts the walk of ray `r` of `starts` (`ray` is what the lane reports as its
    /// ray: `r`, or [`IDLE`]).
    #[inline(always)]
    fn start(&mut self, l: usize, starts: &Starts, r: usize, ray: usize) {
        self.ray[l] = ray;
        self.at[l] = starts.at[r];
        for axis in 0..2 {
            self.next[axis][l] = starts.next[axis][r];
            self.delta[axis][l] = starts.delta[axis][r];
            self.per_mm[axis][l] = starts.per_mm[axis][r];
            self.step[axis][l] = starts.step[axis][r];
        }
        (self.entered[l], self.across_x[l]) = (0.0, 0);
    }

    /// One turn of every lane's walk through `squares` (a bitmap's free squares ahead,
    /// [`Pixels::ahead`]): each reads its pixel and, unless that is set, moves on to the next
    /// (a step across one boundary, or a jump across the free square ahead of it). Returns
    /// the lanes (bits) whose pixel was set,
    /// and those whose walk ended: at a set pixel or at `range_mm` (those lanes' state is
    /// then spent). The reference of the vector kernels (in the read's `simd`), which the
    /// tests compare with it.
    pub(crate) fn turn(&mut self, squares: &[u8], range_mm: f32) -> (u32, u32) {
        let pixel: [u8; W] = std::array::from_fn(|l| squares[self.at[l] as usize]);
        let (mut hits, mut ends) = ([false; W], [false; W]);
        for l in 0..W {
            let clear = i32::from(pixel[l]);
            let hit = clear == 0;
            // One free pixel's step is a jump of one boundary: `clear` pixels on, `clear - 1`
            // of them (`beyond`) free across the square around this pixel.
            let jump = clear > i32::from(JUMP_PIXELS);
            let ahead = if jump { clear } else { 1 };
            let beyond = (ahead - 1) as f32;
            let [next_x, next_y] = [self.next[0][l], self.next[1][l]];
            let jump_x = if jump { next_x + beyond * self.delta[0][l] } else { next_x };
            let jump_y = if jump { next_y + beyond * self.delta[1][l] } else { next_y };
            // The jump ends on the axis whose boundary comes first; on the other, it crosses
            // the boundaries it meets before that (at most `clear - 1`; counted in floats, so
            // off by one only at a pixel's corner, where either pixel is the ray's).
            let along_x = jump_x < jump_y;
            let pick = |x: f32, y: f32| if along_x { x } else { y };
            let pick_step = |x: i32, y: i32| if along_x { x } else { y };
            let [delta_x, delta_y] = [self.delta[0][l], self.delta[1][l]];
            let [step_x, step_y] = [self.step[0][l], self.step[1][l]];
            let end = pick(jump_x, jump_y);
            let other_next = pick(next_y, next_x);
            // (`x` below `beyond` is a whole number of crossings less than `clear - 1`; at or
            // above it, `clear - 1`: the same as truncating and taking the least.)
            let x = (end - other_next) * pick(self.per_mm[1][l], self.per_mm[0][l]);
            let counted = end >= other_next && x < beyond;
            let crossed = if end < other_next {
                0
            } else if counted {
                floor_small(x).0 + 1
            } else {
                ahead - 1
            };
            // (finite: an axis the ray does not move on is never crossed, and 0 · ∞ is NaN)
            let other_moved =
                if crossed > 0 { other_next + crossed as f32 * pick(delta_y, delta_x) } else { other_next };
            let main_moved = end + pick(delta_x, delta_y);
            self.next[0][l] = pick(main_moved, other_moved);
            self.next[1][l] = pick(other_moved, main_moved);
            let moved = ahead
                .wrapping_mul(pick_step(step_x, step_y))
                .wrapping_add(crossed.wrapping_mul(pick_step(step_y, step_x)));
            self.at[l] = self.at[l].wrapping_add(moved);
            (self.read_entered[l], self.read_across_x[l]) = (self.entered[l], self.across_x[l]);
            (self.entered[l], self.across_x[l]) = (end, 0u32.wrapping_sub(u32::from(along_x)));
            hits[l] = hit;
            ends[l] = hit | (end >= range_mm);
        }
        let bits = |set: [bool; W]| (0..W).fold(0, |bits, l| bits | u32::from(set[l]) << l);
        (bits(hits), bits(ends))
    }
}

/// The scene's pixels (see the module documentation).
#[derive(Debug, Clone)]
pub struct Pixels {
    /// World position of the corner of pixel (0, 0), mm: a whole number of pixels below and
    /// left of the origin.
    origin: Vector,
    cols: usize,
    rows: usize,
    /// Row-major: 0 for a set pixel; otherwise the Chebyshev distance, in pixels, to the
    /// nearest set one (at most 255): every pixel nearer than that is free.
    clear: Vec<u8>,
    /// A plane per quadrant (+x +y, −x +y, +x −y, −x −y: bit 0 of the quadrant toward −x,
    /// bit 1 toward −y), one after another, each row-major, a byte a pixel: 0 for a set
    /// pixel; otherwise the side, in pixels, of the largest square of free pixels with this
    /// pixel at its corner that extends toward the quadrant (at most 255). A walk reads only
    /// its ray's quadrant, so a cache line holds 64 pixels of a row of its path, not 16
    /// (`chaos` 0.97x the CPU time of 4 bytes a pixel on an AMD EPYC).
    ahead: Vec<u8>,
}

/// `v / PIXEL_MM` when `v` is a whole multiple of [`PIXEL_MM`] (exactly, as a float).
fn on_lattice(v: f64) -> Option<i64> {
    let k = v / f64::from(PIXEL_MM);
    (k.fract() == 0.0 && k.abs() < 1e9).then_some(k as i64)
}

impl Pixels {
    /// The bitmap over `lo..hi` (mm, grown to whole pixels) of `obstacles`, or `None` unless
    /// every obstacle is a box along the axes whose sides lie on the lattice, or when it would
    /// take more than [`MAX_PIXELS`] pixels.
    pub fn new(obstacles: &[Obstacle], lo: Vector, hi: Vector) -> Option<Self> {
        let pixel_of = |v: f32| (f64::from(v) / f64::from(PIXEL_MM)).floor() as i64;
        let (c0, r0) = (pixel_of(lo.x), pixel_of(lo.y));
        let cols = usize::try_from(pixel_of(hi.x) + 1 - c0).ok()?.max(1);
        let rows = usize::try_from(pixel_of(hi.y) + 1 - r0).ok()?.max(1);
        if cols.checked_mul(rows)? > MAX_PIXELS {
            return None;
        }
        let mut set = vec![false; cols * rows];
        for o in obstacles {
            let half = o.aligned_half()?;
            let (c, h) = (o.center(), half);
            let edges = [c.x - h.x, c.x + h.x, c.y - h.y, c.y + h.y].map(|v| on_lattice(f64::from(v)));
            let [Some(x0), Some(x1), Some(y0), Some(y1)] = edges else { return None };
            // Its pixels within the bitmap: columns x0..x1, rows y0..y1 of the lattice.
            let span = |a: i64, b: i64, first: i64, n: usize| {
                let (a, b) = ((a - first).clamp(0, n as i64) as usize, (b - first).clamp(0, n as i64) as usize);
                a..b
            };
            for row in span(y0, y1, r0, rows) {
                set[row * cols..(row + 1) * cols][span(x0, x1, c0, cols)].fill(true);
            }
        }
        let clear = clearances(|p| set[p], cols, rows);
        let ahead = squares_ahead(&set, cols, rows);
        let origin = Vector::new(c0 as f32, r0 as f32) * PIXEL_MM;
        Some(Self { origin, cols, rows, clear, ahead })
    }

    /// The first hit of each of the first `live` rays within `range_mm`, for rays given as
    /// lanes: ray `l` starts at (`ox[l]`, `oy[l]`) along the unit direction (`dx[l]`, `dy[l]`)
    /// (world frame, mm). A ray that meets an obstacle before the range gets its distance in
    /// `dist[l]` (0 when it starts inside one) and its incidence cosine in `cos[l]` (|d · n|
    /// for the face's normal n; 1 from inside); the others are left alone, as are the lanes
    /// from `live` on (padding that only fills the last chunk). Returns whether any ray met
    /// one, or `None`, having changed nothing, when some ray leaves the bitmap: then nothing
    /// is known.
    ///
    /// The rays go `W` at a time: where each ray starts its walk is worked out for a chunk at
    /// once (so that it vectorises). Then, without a `walker`, each ray walks on its own (`W`
    /// = 1 does all one ray at a time); with one, the rays walk in lanes at once (a vector
    /// kernel that does the operations of the tests' `Walks::turn` on every lane at a time),
    /// each lane taking the next ray as soon as its own walk ends, so that no lane waits on
    /// the longest ray and a walk's choices (step or jump, across which boundary) are
    /// selects, not branches that mispredict. Every ray meets the same pixels with the same
    /// operations whatever `W` and the lanes: the hits are the same bits. The slices must
    /// have the same length, a multiple of `W` (1, 2, 4, 8 or 16), and `live` at most that
    /// length.
    #[inline(always)]
    pub(crate) fn cast_lanes<const W: usize>(
        &self,
        walker: Option<Walker>,
        (ox, oy): (&[f32], &[f32]),
        (dx, dy): (&[f32], &[f32]),
        range_mm: f32,
        (dist, cos): (&mut [f32], &mut [f32]),
        live: usize,
    ) -> Option<bool> {
        // Both ends of every ray a pixel inside the bitmap: then so is all of each ray (the
        // bitmap is convex), and a walk never leaves it.
        let mut inside = true;
        for l in 0..live {
            let o = Vector::new(ox[l], oy[l]);
            inside &= self.holds(o) & self.holds(o + Vector::new(dx[l], dy[l]) * range_mm);
        }
        if !inside {
            return None;
        }
        let mut seen = false;
        let mut starts = Starts::zeroed();
        for base in (0..live).step_by(BLOCK) {
            let block_live = (live - base).min(BLOCK);
            for k in (0..block_live).step_by(W) {
                let chunk = |v: &[f32]| v[base + k..][..W].as_chunks::<W>().0[0];
                self.start_chunk(k, (&chunk(ox), &chunk(oy)), (&chunk(dx), &chunk(dy)), &mut starts);
            }
            let (dx, dy) = (&dx[base..], &dy[base..]);
            let (dist, cos) = (&mut dist[base..], &mut cos[base..]);
            let Some(walker) = walker else {
                for r in 0..block_live {
                    if let Some((distance_mm, incidence)) = self.walk(&starts, r, Vector::new(dx[r], dy[r]), range_mm) {
                        (dist[r], cos[r]) = (distance_mm, incidence);
                        seen = true;
                    }
                }
                continue;
            };
            seen |= walker(&self.ahead, &starts, block_live, (dx, dy), range_mm, (dist, cos));
        }
        Some(seen)
    }

    /// Where the walks of the `W` rays from ray `k` of a block start, into `starts` (with
    /// selects only, so that it vectorises): the rays start at (`ox[l]`, `oy[l]`), inside the
    /// bitmap, along (`dx[l]`, `dy[l]`).
    #[inline(always)]
    fn start_chunk<const W: usize>(
        &self,
        k: usize,
        (ox, oy): (&[f32; W], &[f32; W]),
        (dx, dy): (&[f32; W], &[f32; W]),
        starts: &mut Starts,
    ) {
        let (cols, pixels) = (self.cols as i32, (self.cols * self.rows) as i32);
        fn chunk<T, const W: usize>(v: &mut [T; PADDED_BLOCK], k: usize) -> &mut [T] {
            &mut v[k..][..W]
        }
        let at = chunk::<_, W>(&mut starts.at, k);
        let [next_x, next_y] = &mut starts.next;
        let (next_x, next_y) = (chunk::<_, W>(next_x, k), chunk::<_, W>(next_y, k));
        let [delta_x, delta_y] = &mut starts.delta;
        let (delta_x, delta_y) = (chunk::<_, W>(delta_x, k), chunk::<_, W>(delta_y, k));
        let [per_mm_x, per_mm_y] = &mut starts.per_mm;
        let (per_mm_x, per_mm_y) = (chunk::<_, W>(per_mm_x, k), chunk::<_, W>(per_mm_y, k));
        let [step_x, step_y] = &mut starts.step;
        let (step_x, step_y) = (chunk::<_, W>(step_x, k), chunk::<_, W>(step_y, k));
        for l in 0..W {
            let (px, py) = ((ox[l] - self.origin.x) / PIXEL_MM, (oy[l] - self.origin.y) / PIXEL_MM);
            // The point is inside the bitmap: its pixel's column and row, as floats and as
            // integers, without a conversion per lane (see `floor_small`).
            let ((col, col_f), (row, row_f)) = (floor_small(px), floor_small(py));
            // The quadrant the ray moves toward (a ray along an axis stays in its row or
            // column: either quadrant holds its path).
            let quadrant = i32::from(dx[l] < 0.0) + 2 * i32::from(dy[l] < 0.0);
            at[l] = quadrant * pixels + row * cols + col;
            // 2 / |d| is ∞ along an axis the ray does not move on (its step is 0).
            (delta_x[l], delta_y[l]) = (PIXEL_MM / dx[l].abs(), PIXEL_MM / dy[l].abs());
            (per_mm_x[l], per_mm_y[l]) = (dx[l].abs() / PIXEL_MM, dy[l].abs() / PIXEL_MM);
            let first = |pos: f32, cell: f32, dir: f32, delta: f32| {
                let ahead = (cell + 1.0 - pos) * delta;
                let behind = (pos - cell) * delta;
                if dir > 0.0 {
                    ahead
                } else if dir < 0.0 {
                    behind
                } else {
                    f32::INFINITY
                }
            };
            next_x[l] = first(px, col_f, dx[l], delta_x[l]);
            next_y[l] = first(py, row_f, dy[l], delta_y[l]);
            let sign = |dir: f32| {
                if dir > 0.0 {
                    1
                } else if dir < 0.0 {
                    -1
                } else {
                    0
                }
            };
            (step_x[l], step_y[l]) = (sign(dx[l]), sign(dy[l]) * cols);
        }
    }

    /// The first hit (distance, mm, and incidence cosine) of ray `r` of `starts`, along `d`
    /// (unit), before `range_mm`, walking pixel by pixel and jumping over free space.
    #[inline(always)]
    fn walk(&self, starts: &Starts, r: usize, d: Vector, range_mm: f32) -> Option<(f32, f32)> {
        let mut at = starts.at[r] as usize;
        let (mut next_x, mut next_y) = (starts.next[0][r], starts.next[1][r]);
        let (delta_x, delta_y) = (starts.delta[0][r], starts.delta[1][r]);
        let (per_mm_x, per_mm_y) = (starts.per_mm[0][r], starts.per_mm[1][r]);
        let (step_x, step_y) = (starts.step[0][r] as isize, starts.step[1][r] as isize);
        // `entered`: where the ray entered the current pixel, mm along it; `across_x`: whether
        // through a boundary between columns.
        let (mut entered, mut across_x) = (0.0f32, false);
        loop {
            let clear = self.ahead[at];
            // One test for the usual pixel: free, but too near a set one to jump.
            if clear.wrapping_sub(1) >= JUMP_PIXELS {
                if clear == 0 {
                    return Some((entered, incidence(entered, if across_x { d.x } else { d.y })));
                }
                // The square of `clear` pixels from this one toward the ray's quadrant is
                // free: jump to where the ray leaves it, `clear` boundaries on from here on
                // one axis, and on the other, across the boundaries it meets before that (at
                // most `clear - 1`;
                // counted in floats, so off by one only at a pixel's corner, where either
                // pixel is the ray's).
                let beyond = f32::from(clear - 1);
                let (jump_x, jump_y) = (next_x + beyond * delta_x, next_y + beyond * delta_y);
                // (`x` below `beyond` is a whole number of crossings less than `clear - 1`; at
                // or above it, `clear - 1`: the same as truncating and taking the least.)
                let crossed = |jump: f32, next: f32, per_mm: f32| {
                    let x = (jump - next) * per_mm;
                    if jump < next {
                        0
                    } else if x < beyond {
                        x as u8 as i32 + 1
                    } else {
                        i32::from(clear) - 1
                    }
                };
                if jump_x < jump_y {
                    if jump_x >= range_mm {
                        return None;
                    }
                    let n = crossed(jump_x, next_y, per_mm_y);
                    (entered, across_x) = (jump_x, true);
                    next_x = jump_x + delta_x;
                    if n > 0 {
                        next_y += n as f32 * delta_y; // finite: not along the axis (0 · ∞ is NaN)
                    }
                    at = at.wrapping_add_signed(isize::from(clear) * step_x + n as isize * step_y);
                } else {
                    if jump_y >= range_mm {
                        return None;
                    }
                    let n = crossed(jump_y, next_x, per_mm_x);
                    (entered, across_x) = (jump_y, false);
                    next_y = jump_y + delta_y;
                    if n > 0 {
                        next_x += n as f32 * delta_x;
                    }
                    at = at.wrapping_add_signed(isize::from(clear) * step_y + n as isize * step_x);
                }
                continue;
            }
            if next_x < next_y {
                if next_x >= range_mm {
                    return None;
                }
                (entered, across_x) = (next_x, true);
                next_x += delta_x;
                at = at.wrapping_add_signed(step_x);
            } else {
                if next_y >= range_mm {
                    return None;
                }
                (entered, across_x) = (next_y, false);
                next_y += delta_y;
                at = at.wrapping_add_signed(step_y);
            }
        }
    }

    /// Bounds on the distance from `p` to the nearest obstacle, mm (`None` outside the
    /// bitmap): the nearest set pixel is `k` pixels from `p`'s in Chebyshev distance, so at
    /// least `k − 1` pixels' width away along an axis and at most `k` along each.
    #[inline]
    pub fn distance_bounds_mm(&self, p: Vector) -> Option<(f32, f32)> {
        if !self.holds(p) {
            return None;
        }
        let q = (p - self.origin) / PIXEL_MM;
        let k = f32::from(self.clear[q.y as i32 as usize * self.cols + q.x as i32 as usize]);
        Some(((k - 1.0).max(0.0) * PIXEL_MM, k * PIXEL_MM * std::f32::consts::SQRT_2))
    }

    /// Whether `p` (mm) lies at least a pixel inside the bitmap's edges.
    #[inline]
    fn holds(&self, p: Vector) -> bool {
        let q = (p - self.origin) / PIXEL_MM;
        q.x >= 1.0 && q.y >= 1.0 && q.x < (self.cols - 1) as f32 && q.y < (self.rows - 1) as f32
    }
}

/// A [`Walker`] in `W` lanes with `turn`: the reference of the vector kernels' walkers. Each
/// lane takes the next ray as soon as its own walk ends; one that finds none left walks ray
/// 0 again to keep its place, and its ends are thrown away.
#[cfg(test)]
pub(crate) fn walk_in_lanes<const W: usize>(
    turn: Turn<W>,
    squares: &[u8],
    starts: &Starts,
    live: usize,
    (dx, dy): (&[f32], &[f32]),
    range_mm: f32,
    (dist, cos): (&mut [f32], &mut [f32]),
) -> bool {
    let mut walks = Walks::idle();
    // The next ray to start, and the lanes walking one.
    let (mut next, mut walking) = (0, 0);
    let mut take = |walks: &mut Walks<W>, l: usize| {
        if next < live {
            walks.start(l, starts, next, next);
            next += 1;
            1
        } else {
            walks.start(l, starts, 0, IDLE);
            0
        }
    };
    for l in 0..W {
        walking += take(&mut walks, l);
    }
    let mut seen = false;
    while walking > 0 {
        let (hits, mut ends) = turn(&mut walks, squares, range_mm);
        while ends != 0 {
            let l = ends.trailing_zeros() as usize;
            ends &= ends - 1;
            let r = walks.ray[l];
            if r != IDLE {
                walking -= 1;
                if hits >> l & 1 != 0 {
                    let entered = walks.read_entered[l];
                    dist[r] = entered;
                    cos[r] = incidence(entered, if walks.read_across_x[l] != 0 { dx[r] } else { dy[r] });
                    seen = true;
                }
            }
            walking += take(&mut walks, l);
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::sim::Scene;
    use crate::world::{BoxObstacle, Cylinder, Point, World};

    /// Pixel boxes in a 300 x 200 mm arena: single pixels, runs, a diagonal staircase whose
    /// steps touch at corners, and one large block.
    fn pixel_world() -> World {
        let mut w = World::empty(300.0, 200.0);
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let mut push = |x: f64, y: f64, cols: f64, rows: f64| {
            let center = Point::new(x + cols, y + rows);
            w.boxes.push(BoxObstacle { center, width_mm: 2.0 * cols, height_mm: 2.0 * rows, angle_deg: 0.0 });
        };
        for _ in 0..150 {
            let (x, y) = (2.0 * f64::from(rng.random_range(0..150)), 2.0 * f64::from(rng.random_range(0..100)));
            push(x, y, f64::from(rng.random_range(1..6)), f64::from(rng.random_range(1..3)));
        }
        for k in 0..30 {
            push(150.0 + 2.0 * f64::from(k), 20.0 + 2.0 * f64::from(k), 1.0, 1.0);
        }
        push(40.0, 120.0, 20.0, 15.0);
        w
    }

    fn pixels_of(scene: &Scene) -> Option<Pixels> {
        let pad = Vector::splat(scene.reach_mm() + 2.0 * PIXEL_MM);
        let (w, h) = scene.size_mm();
        Pixels::new(scene.obstacles(), -pad, Vector::new(w, h) + pad)
    }

    /// Rays as lanes: (ox, oy, dx, dy).
    type Lanes = [Vec<f32>; 4];

    /// `rays` cast `W` at a time: each ray's hit (distance, cosine), `None` for no hit.
    fn cast<const W: usize>(pixels: &Pixels, rays: &Lanes, range: f32) -> Option<Vec<Option<(f32, f32)>>> {
        cast_in::<W>(pixels, None, rays, range)
    }

    /// The same, the walks in lanes with `walker` when there is one.
    fn cast_in<const W: usize>(
        pixels: &Pixels,
        walker: Option<Walker>,
        [ox, oy, dx, dy]: &Lanes,
        range: f32,
    ) -> Option<Vec<Option<(f32, f32)>>> {
        let (mut dist, mut cos) = (vec![range; ox.len()], vec![0.0; ox.len()]);
        let (o, d, hits, live) = ((&ox[..], &oy[..]), (&dx[..], &dy[..]), (&mut dist[..], &mut cos[..]), ox.len());
        pixels.cast_lanes::<W>(walker, o, d, range, hits, live)?;
        Some(dist.iter().zip(&cos).map(|(&d, &c)| (d < range).then_some((d, c))).collect())
    }

    #[test]
    fn a_cast_meets_what_casting_against_every_box_meets_whatever_the_lanes() {
        let scene = Scene::new(&pixel_world(), 155.0);
        let pixels = pixels_of(&scene).expect("pixel boxes make a bitmap");
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        let range = 120.0;
        let mut rays: Lanes = Default::default();
        for _ in 0..20_000 {
            let o = Vector::new(rng.random_range(-5.0..305.0), rng.random_range(-5.0..205.0));
            // One ray in ten along an axis (a heading of exactly 0 makes them).
            let a = rng.random_range(-3.2f32..3.2);
            let axes = [Vector::X, Vector::Y, -Vector::X, -Vector::Y];
            let d = if rng.random_range(0..10) == 0 {
                axes[rng.random_range(0..4)]
            } else {
                Vector::new(crate::math::cos_f32(a), crate::math::sin_f32(a))
            };
            for (lane, v) in rays.iter_mut().zip([o.x, o.y, d.x, d.y]) {
                lane.push(v);
            }
        }
        let got = cast::<1>(&pixels, &rays, range).expect("inside the bitmap");
        // Set up a chunk at a time, each ray meets the same pixels: the same bits.
        assert_eq!(cast::<8>(&pixels, &rays, range).as_ref(), Some(&got), "8 lanes");
        assert_eq!(cast::<16>(&pixels, &rays, range).as_ref(), Some(&got), "16 lanes");
        // Walked in lanes, each lane taking the next ray when its own ends: the same bits.
        let in_8: Walker =
            |squares, s, live, d, range, hits| walk_in_lanes::<8>(Walks::turn, squares, s, live, d, range, hits);
        let in_3: Walker =
            |squares, s, live, d, range, hits| walk_in_lanes::<3>(Walks::turn, squares, s, live, d, range, hits);
        assert_eq!(cast_in::<8>(&pixels, Some(in_8), &rays, range).as_ref(), Some(&got), "in 8 lanes");
        assert_eq!(cast_in::<16>(&pixels, Some(in_3), &rays, range).as_ref(), Some(&got), "in 3 lanes");
        let (mut hits, mut inside) = (0, 0);
        for (l, got) in got.into_iter().enumerate() {
            let (o, d) = (Vector::new(rays[0][l], rays[1][l]), Vector::new(rays[2][l], rays[3][l]));
            let ray = parry2d::query::Ray::new(o, d);
            let want = scene
                .obstacles()
                .iter()
                .filter_map(|ob| ob.cast_ray(&ray, range))
                .filter(|h| h.distance_mm < range)
                .min_by(|a, b| a.distance_mm.total_cmp(&b.distance_mm));
            match (want, got) {
                (None, None) => {}
                (Some(w), Some((distance, cos))) => {
                    // The crossing distances round differently: across the face by a few
                    // 10⁻⁵ mm, which along a ray that grazes it (a small cosine) grows by 1 / cos.
                    let want_cos = if w.distance_mm <= 0.0 { 1.0 } else { w.normal.dot(d).abs() };
                    let error = (w.distance_mm - distance).abs();
                    assert!(error * want_cos < 1e-4 && error < 0.05, "{o:?} {d:?}: {w:?} vs {got:?}");
                    assert!((want_cos - cos).abs() < 1e-6, "{o:?} {d:?}: {w:?} vs {got:?}");
                    hits += 1;
                    inside += usize::from(distance == 0.0);
                }
                _ => panic!("{o:?} {d:?}: {want:?} vs {got:?}"),
            }
        }
        assert!(hits > 10_000 && inside > 100, "{hits} hits, {inside} from inside");
    }

    #[test]
    fn each_square_ahead_is_the_largest_free_one_toward_its_quadrant() {
        // A bitmap of 30 x 20 pixels, one in six set; each pixel's square per quadrant
        // against the largest k for which every pixel of the k x k square from it toward
        // the quadrant is on the bitmap and free.
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let (cols, rows) = (30usize, 20usize);
        let set: Vec<bool> = (0..cols * rows).map(|_| rng.random_range(0..6) == 0).collect();
        let ahead = squares_ahead(&set, cols, rows);
        for (r, c, quadrant) in (0..rows).flat_map(|r| (0..cols).flat_map(move |c| (0..4).map(move |q| (r, c, q)))) {
            let (sx, sy) = (if quadrant & 1 == 0 { 1 } else { -1 }, if quadrant & 2 == 0 { 1 } else { -1 });
            let free = |k: i64| {
                (0..k).all(|i| {
                    (0..k).all(|j| {
                        let (c, r) = (c as i64 + sx * i, r as i64 + sy * j);
                        (0..cols as i64).contains(&c)
                            && (0..rows as i64).contains(&r)
                            && !set[r as usize * cols + c as usize]
                    })
                })
            };
            let want = (0..=30).take_while(|&k| free(k)).last().unwrap_or(0);
            assert_eq!(
                i64::from(ahead[quadrant * cols * rows + r * cols + c]),
                want,
                "pixel ({c}, {r}), quadrant {quadrant}"
            );
        }
    }

    #[test]
    fn only_boxes_on_the_lattice_make_a_bitmap_and_a_ray_off_it_says_so() {
        let mut w = pixel_world();
        let pixels = pixels_of(&Scene::new(&w, 155.0)).expect("a bitmap");
        let ray = |o: Vector, d: Vector| [o.x, o.y, d.x, d.y].map(|v| vec![v]);
        assert!(
            cast::<1>(&pixels, &ray(Vector::new(-400.0, 10.0), Vector::X), 120.0).is_none(),
            "starts off the bitmap"
        );
        assert!(cast::<1>(&pixels, &ray(Vector::new(10.0, 10.0), -Vector::X), 500.0).is_none(), "ends off the bitmap");
        // Padding past the live lanes is neither checked nor walked: a padding ray off the
        // bitmap spoils nothing, and its lane keeps what it held.
        let (o, d) = (Vector::new(10.0, 10.0), -Vector::X);
        let (ox, oy, dx, dy) = ([o.x, -400.0], [o.y, 10.0], [d.x, 1.0], [d.y, 0.0]);
        let (mut dist, mut cos) = ([120.0; 2], [0.0; 2]);
        assert_eq!(pixels.cast_lanes::<2>(None, (&ox, &oy), (&dx, &dy), 120.0, (&mut dist, &mut cos), 1), Some(true));
        let alone = cast::<1>(&pixels, &ray(o, d), 120.0).expect("inside the bitmap");
        assert_eq!((Some((dist[0], cos[0])), dist[1], cos[1]), (alone[0], 120.0, 0.0));
        w.cylinders.push(Cylinder { center: Point::new(100.0, 100.0), radius_mm: 10.0 });
        assert!(pixels_of(&Scene::new(&w, 155.0)).is_none(), "a post");
        w.cylinders.clear();
        w.boxes.push(BoxObstacle { center: Point::new(100.5, 100.0), width_mm: 4.0, height_mm: 2.0, angle_deg: 0.0 });
        assert!(pixels_of(&Scene::new(&w, 155.0)).is_none(), "a box off the lattice");
    }
}
