//! Free rectangles ahead of each pixel of a bitmap, one per octant of directions, for a ray
//! walking the pixels (`pixels`) to jump across.
//!
//! A ray that leaves pixel `p` with a direction in octant `o` goes on in columns on one side
//! of `p` and in rows on one side (the signs of the direction's components): only the
//! pixels ahead matter, those between `p` and the set pixels in front, not those beside or
//! behind it. For each pixel and octant this keeps a rectangle of free pixels with `p` at its
//! back corner, `ex` more columns and `ey` more rows ahead: the ray leaves it through the
//! `ex + 1`-th boundary between columns or the `ey + 1`-th between rows from `p`, whichever
//! comes first, with no set pixel met on the way. Among the rectangles that fit, it is the
//! one through which a ray along the middle of the octant (22.5° off its main axis) goes
//! farthest, chosen among the free square about `p` and the rectangles `1, 2, 4, ..., 32`
//! rows (or columns) deep, each as long as it fits.
//!
//! Units: pixels. Pure.

/// Octants of directions: `2 · q + m`, with `q` the quadrant (bit 0: the x component is
/// negative, bit 1: the y component is) and `m` 1 when the direction is nearer the y axis
/// (see [`octant_of`]).
pub const OCTANTS: usize = 8;

/// Most free pixels counted ahead along an axis (a byte holds one more).
const MOST: u8 = u8::MAX - 1;

/// Depths tried across the main axis: `2^k` rows (or columns), k = 0, 1, ... (deeper ones
/// than 32 are left to the free square).
const DEPTHS: usize = 6;

/// tan 22.5°: a ray along the middle of an octant crosses this many boundaries on the other
/// axis per boundary on the main one.
const SLOPE: f32 = 0.414_213_57;

/// The octant of the direction (`dx`, `dy`) (see [`OCTANTS`]).
#[inline(always)]
pub fn octant_of(dx: f32, dy: f32) -> u32 {
    2 * (u32::from(dx < 0.0) + 2 * u32::from(dy < 0.0)) + u32::from(dy.abs() > dx.abs())
}

/// The free rectangles of the `cols` x `rows` bitmap whose pixel `p` (row-major) is set when
/// `set[p]`, given each pixel's Chebyshev distance to the nearest set one (`clear`: 0 for a
/// set pixel, every pixel nearer than it free): octant-major, [`OCTANTS`] blocks of
/// `cols · rows` pairs, each `[0, 0]` for a set pixel and otherwise `[ex + 1, ey + 1]` (see
/// the module documentation). A rectangle holds no set pixel of the bitmap; only the free
/// square may reach past its edge (a walk never leaves the bitmap).
pub fn free_rectangles(set: &[bool], clear: &[u8], cols: usize, rows: usize) -> Vec<[u8; 2]> {
    let n = cols * rows;
    let mut out = vec![[0u8; 2]; OCTANTS * n];
    // Free pixels from each pixel on along a row (x, forward and back) and along a column (y),
    // itself included: 0 for a set one.
    let along_x = [1, -1].map(|sx| runs(set, cols, rows, (sx, 0)));
    let along_y = [1, -1].map(|sy| runs(set, cols, rows, (0, sy)));
    for q in 0..4 {
        let (sx, sy) = (if q & 1 == 0 { 1 } else { -1 }, if q & 2 == 0 { 1 } else { -1 });
        let (run_x, run_y) = (&along_x[q & 1], &along_y[q >> 1]);
        // The y-major octant is the same with the axes swapped.
        for (m, run) in [run_x, run_y].into_iter().enumerate() {
            // `least[p]`: the least run over `2^k` lines from `p`'s on across the main axis
            // (rows for x-major, columns for y-major), doubling with `k`: the rectangle `2^k`
            // lines deep reaches that many pixels along. Then the best rectangle so far: how
            // far a ray along the octant's middle goes through it (whole main-axis pixels),
            // how far along it reaches and how deep it is (pixels, the pixel's own included).
            let mut least = run.clone();
            // The free square about the pixel (see `clear`) is one: `clear` on along and across.
            let mut reach = clear.to_vec();
            let (mut along, mut deep) = (clear.to_vec(), clear.to_vec());
            for k in 0..DEPTHS {
                // It leaves through the main axis after `least` boundaries, across it after
                // `2^k` at the octant's middle slope (whole pixels, at most 255).
                let across = ((1u32 << k) as f32 / SLOPE).min(255.0) as u8;
                // (Selects only, so that it vectorises; indices and plain comparisons, so that
                // the tests' unoptimised build is not slow.)
                let (now, reach, along, deep) = (&least[..n], &mut reach[..n], &mut along[..n], &mut deep[..n]);
                for p in 0..n {
                    let r = if now[p] < across { now[p] } else { across };
                    let better = r > reach[p];
                    reach[p] = if better { r } else { reach[p] };
                    along[p] = if better { now[p] } else { along[p] };
                    deep[p] = if better { 1 << k } else { deep[p] };
                }
                if k + 1 < DEPTHS {
                    least = deeper(&least, (cols, rows), 1 << k, if m == 0 { (0, sy) } else { (sx, 0) });
                }
            }
            let block = &mut out[(2 * q + m) * n..(2 * q + m + 1) * n];
            for (b, (&a, &d)) in block.iter_mut().zip(along.iter().zip(&deep)) {
                *b = if m == 0 { [a, d] } else { [d, a] };
            }
        }
    }
    out
}

/// `least` over twice as many lines: per pixel, the least of its own and that of the pixel
/// `lines` on in direction `(dc, dr)` (one of them 0); 0 where that is off the bitmap.
fn deeper(least: &[u8], (cols, rows): (usize, usize), lines: usize, (dc, dr): (i32, i32)) -> Vec<u8> {
    let mut out = vec![0u8; cols * rows];
    if lines >= cols.max(rows) {
        return out;
    }
    for r in 0..rows {
        let row = &mut out[r * cols..(r + 1) * cols];
        let mine = &least[r * cols..(r + 1) * cols];
        if dr != 0 {
            // Across rows: row by row, the least of two rows.
            let r2 = r as i64 + i64::from(dr) * lines as i64;
            if r2 < 0 || r2 >= rows as i64 {
                continue;
            }
            let theirs = &least[r2 as usize * cols..(r2 as usize + 1) * cols];
            for c in 0..cols {
                row[c] = if mine[c] < theirs[c] { mine[c] } else { theirs[c] };
            }
        } else if lines < cols {
            // Across columns: within the row, the least of it and itself shifted.
            // Pixel `c` and pixel `c + lines` (ahead in +x) or `c - lines` (in −x).
            let (first, other) = if dc > 0 { (0, lines) } else { (lines, 0) };
            for c in 0..cols - lines {
                let (a, b) = (mine[first + c], mine[other + c]);
                row[first + c] = if a < b { a } else { b };
            }
        }
    }
    out
}

/// Per pixel, how many free pixels from it on in direction `(dc, dr)` (one of them 0), itself
/// included, before a set one or the edge: at most [`MOST`].
fn runs(set: &[bool], cols: usize, rows: usize, (dc, dr): (i32, i32)) -> Vec<u8> {
    let mut run = vec![0u8; cols * rows];
    // Visit each line from its far end back, so that the next pixel along is done.
    let line = |k: usize, n: usize, d: i32| if d >= 0 { n - 1 - k } else { k };
    for k in 0..rows {
        let r = line(k, rows, dr);
        for j in 0..cols {
            let c = line(j, cols, dc);
            let p = r * cols + c;
            if set[p] {
                continue;
            }
            let (nc, nr) = (c as i64 + i64::from(dc), r as i64 + i64::from(dr));
            let inside = nc >= 0 && nr >= 0 && (nc as usize) < cols && (nr as usize) < rows;
            let next = if inside { run[nr as usize * cols + nc as usize] } else { 0 };
            run[p] = next.saturating_add(1).min(MOST);
        }
    }
    run
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// Every rectangle is free, in the bitmap, and the directions fall in their octants.
    #[test]
    fn every_rectangle_ahead_is_free() {
        let (cols, rows) = (90, 70);
        let mut rng = rand::rngs::StdRng::seed_from_u64(8);
        let set: Vec<bool> = (0..cols * rows).map(|_| rng.random_range(0..12) == 0).collect();
        let clear = super::super::ray_grid::clearances(|p| set[p], cols, rows);
        let rects = free_rectangles(&set, &clear, cols, rows);
        let mut long = 0;
        for o in 0..OCTANTS {
            let q = o / 2;
            let (sx, sy) = (if q & 1 == 0 { 1i64 } else { -1 }, if q & 2 == 0 { 1i64 } else { -1 });
            for p in 0..cols * rows {
                let [ax, ay] = rects[o * cols * rows + p];
                assert_eq!(ax == 0, set[p], "octant {o}, pixel {p}");
                assert_eq!(ax == 0, ay == 0);
                if ax == 0 {
                    continue;
                }
                long += usize::from(ax.max(ay) > 4);
                let (c, r) = ((p % cols) as i64, (p / cols) as i64);
                for i in 0..i64::from(ax) {
                    for j in 0..i64::from(ay) {
                        // Off the bitmap, only the free square about the pixel may reach (a
                        // walk stays inside).
                        let (c, r) = (c + sx * i, r + sy * j);
                        if c < 0 || r < 0 || c >= cols as i64 || r >= rows as i64 {
                            assert!(ax == ay && ax == clear[p], "octant {o}, pixel {p}");
                            continue;
                        }
                        assert!(!set[(r * cols as i64 + c) as usize], "octant {o}, pixel {p}: ({ax}, {ay})");
                    }
                }
            }
        }
        assert!(long > 1000, "{long}");
        for (d, o) in [((1.0, 0.1), 0), ((0.1, 1.0), 1), ((-1.0, 0.1), 2), ((-0.1, -1.0), 7), ((0.0, -1.0), 5)] {
            assert_eq!(octant_of(d.0, d.1), o, "{d:?}");
        }
    }
}
