//! A fine grid for walking one ray through the scene cell by cell (Amanatides and Woo's
//! traversal), so that a sensor in a crowded place looks only at the obstacles along its
//! rays up to their first hits, not at everything within reach.
//!
//! Each cell lists the obstacles whose bounding box overlaps it (grown by
//! [`REGISTER_MARGIN_MM`]) and says whether obstacles cover it entirely. A ray that enters a
//! covered cell has certainly hit something by then: the point where it enters lies inside an
//! obstacle. So a walk can stop a little past the first covered cell and still have met every
//! obstacle whose hit could be nearest.
//!
//! Each empty cell also knows how far the nearest listing cell is, so a walk through open
//! space jumps instead of stepping cell by cell.
//!
//! Units: millimetres, f32, world frame. Cells are [`CELL_MM`] wide (a power of two times
//! that in a world too large for so many) and aligned on whole multiples of their side from
//! the world's origin, so they align with a KSim bitmap's 2 mm pixels.

use crate::math;
use parry2d::math::Vector;

use super::{Obstacle, Shape};

/// Side of a cell, mm: two KSim pixels. Small cells let a walk stop close behind a hit and
/// be covered inside a 20 mm brick at any angle; measured against 8 and 16 mm, they take
/// the fewest instructions in the crowded KSim worlds (empty runs are jumped, see `clear`).
pub const CELL_MM: f32 = 4.0;

/// Margin by which an obstacle's bounding box is grown when it is listed in cells, mm: far
/// above the rounding of a walk's crossing distances, so a ray that clips a cell's corner
/// meets the obstacles there whichever neighbour the walk steps into.
pub const REGISTER_MARGIN_MM: f32 = 0.05;

/// Absolute margin of a walk's stopping distance, mm: far above the rounding of the crossing
/// distances and of the sensor model's hit distances (≈ 10⁻⁴ mm at arena coordinates).
const STOP_MARGIN_MM: f32 = 0.05;

/// Relative margin of a walk's stopping distance: an obstacle whose hit lies farther than
/// the nearest certain hit by this factor cannot be the ray's nearest, whatever the rounding.
const STOP_MARGIN: f32 = 2e-3;

/// Most cells a grid may have (16 MB of cells): a 4 m square arena at [`CELL_MM`].
pub const MAX_CELLS: usize = 1 << 20;

/// Most entries a grid may list (20 bytes each).
pub const MAX_ENTRIES: usize = 4 << 20;

/// Largest cell a grid may use, mm.
pub const MAX_CELL_MM: f32 = 256.0;

/// A walk jumps over empty cells when it may jump more than this many at once.
const JUMP_CELLS: u8 = 2;

/// Where a walk may stop once the ray has certainly hit something within `hit_mm`: far
/// enough beyond that no obstacle met later could be nearer, whatever the rounding.
#[inline]
pub fn stop_beyond(hit_mm: f32) -> f32 {
    (hit_mm + STOP_MARGIN_MM) * (1.0 + STOP_MARGIN) + STOP_MARGIN_MM
}

/// Margin inside which a point must lie to count as covered by a rotated box or a disc, mm
/// (their f32 frames round; axis-aligned boxes are tested exactly).
const COVER_MARGIN_MM: f64 = 1e-3;

/// One obstacle as a cell lists it: what a walk needs to test a ray against it, unpacked
/// next to its neighbours in memory.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// The obstacle's index in the scene.
    pub index: u32,
    /// Its centre, world frame, mm.
    pub center: Vector,
    /// For a box along the axes ([`Obstacle::aligned_half`]), its half extents along x and
    /// y, mm; for anything else, x is negative and y is the bounding radius, mm.
    pub half: Vector,
}

/// A cell: its range of entries, and whether obstacles cover it entirely.
#[derive(Debug, Clone, Copy)]
struct Cell {
    start: u32,
    end: u32,
    covered: bool,
    /// 0 for a cell that lists something; otherwise the Chebyshev distance, in cells, to the
    /// nearest one that does (at most 255): every cell nearer than that is empty, so a ray
    /// may jump `clear − 1` cells' width from any point of this one without missing anything.
    clear: u8,
}

/// The fine grid (see the module documentation).
#[derive(Debug, Clone)]
pub struct RayGrid {
    /// World position of the corner of cell (0, 0), mm: a whole number of cells below and left
    /// of the origin.
    origin: Vector,
    /// Side of a cell, mm: [`CELL_MM`] or a power of two times it.
    cell_mm: f32,
    cols: usize,
    rows: usize,
    /// Row-major.
    cells: Vec<Cell>,
    entries: Vec<Entry>,
}

impl RayGrid {
    /// The grid over `lo..hi` (mm, grown to whole cells) for `obstacles`, with cells of
    /// [`CELL_MM`], or of twice, four times, ... that where the grid would otherwise exceed
    /// [`MAX_CELLS`] cells or [`MAX_ENTRIES`] entries; `None` if even [`MAX_CELL_MM`] cells
    /// would (a world far larger or more crowded than any Khepera arena).
    pub fn new(obstacles: &[Obstacle], lo: Vector, hi: Vector) -> Option<Self> {
        let mut cell_mm = CELL_MM;
        loop {
            let origin = (lo / cell_mm).floor() * cell_mm;
            let cols = (((hi.x - origin.x) / cell_mm).ceil() as usize).max(1);
            let rows = (((hi.y - origin.y) / cell_mm).ceil() as usize).max(1);
            // Each obstacle's columns and rows: its bounding box grown by the margin.
            let at = |v: f32, o: f32, n: usize| (((v - o) / cell_mm).floor().max(0.0) as usize).min(n - 1);
            let spans: Vec<_> = obstacles
                .iter()
                .map(|o| {
                    let (a, b) = o.bounds();
                    let (a, b) = (a - Vector::splat(REGISTER_MARGIN_MM), b + Vector::splat(REGISTER_MARGIN_MM));
                    let outside = b.x < origin.x || b.y < origin.y || a.x > hi.x || a.y > hi.y;
                    (!outside).then(|| {
                        (
                            at(a.x, origin.x, cols)..=at(b.x, origin.x, cols),
                            at(a.y, origin.y, rows)..=at(b.y, origin.y, rows),
                        )
                    })
                })
                .collect();
            let listed: usize = spans.iter().flatten().map(|(c, r)| c.clone().count() * r.clone().count()).sum();
            if cols * rows > MAX_CELLS || listed > MAX_ENTRIES {
                if cell_mm >= MAX_CELL_MM {
                    return None;
                }
                cell_mm *= 2.0;
                continue;
            }
            // Lists by counting: cell `c`'s entries are `start[c]..start[c + 1]`.
            let mut start = vec![0u32; cols * rows + 1];
            for (c, r) in spans.iter().flatten() {
                for row in r.clone() {
                    for col in c.clone() {
                        start[row * cols + col + 1] += 1;
                    }
                }
            }
            for c in 0..cols * rows {
                start[c + 1] += start[c];
            }
            let mut fill = start.clone();
            let mut list = vec![0u32; listed];
            for (i, span) in spans.iter().enumerate() {
                let Some((c, r)) = span else { continue };
                for row in r.clone() {
                    for col in c.clone() {
                        let at = &mut fill[row * cols + col];
                        list[*at as usize] = i as u32;
                        *at += 1;
                    }
                }
            }
            // Halvings down to 2 mm squares (the KSim pixels), at most three.
            let depth = (math::log2_f32(cell_mm / 2.0).round() as u32).min(3);
            let mut cells = Vec::with_capacity(cols * rows);
            for c in 0..cols * rows {
                let (a, b) = (start[c], start[c + 1]);
                let (col, row) = (c % cols, c / cols);
                let x0 = f64::from(origin.x) + col as f64 * f64::from(cell_mm);
                let y0 = f64::from(origin.y) + row as f64 * f64::from(cell_mm);
                let covered = covers(obstacles, &list[a as usize..b as usize], x0, y0, f64::from(cell_mm), depth);
                cells.push(Cell { start: a, end: b, covered, clear: 0 });
            }
            let clear = clearances(|c| cells[c].end > cells[c].start, cols, rows);
            for (cell, clear) in cells.iter_mut().zip(clear) {
                cell.clear = clear;
            }
            let entries = list
                .iter()
                .map(|&i| {
                    let o = &obstacles[i as usize];
                    let half = o.aligned_half().unwrap_or(Vector::new(-1.0, o.bounding_radius_mm()));
                    Entry { index: i, center: o.center(), half }
                })
                .collect();
            return Some(Self { origin, cell_mm, cols, rows, cells, entries });
        }
    }

    /// Walk the ray from `o` (unit direction `d`) cell by cell and hand `visit` each cell's
    /// list with the walk's stopping distance so far, mm, until the ray has certainly hit
    /// something or passed `max_mm`, with margins ([`stop_beyond`]). Every obstacle that the
    /// ray meets within `max_mm`, and not clearly farther than its nearest hit, is in a list
    /// handed over at a stopping distance beyond that meeting. `visit` may lower the stopping
    /// distance to [`stop_beyond`] a hit it has made certain.
    ///
    /// Returns `false`, having handed over only part, when the ray leaves the grid first.
    #[inline]
    pub fn walk(&self, o: Vector, d: Vector, max_mm: f32, mut visit: impl FnMut(&[Entry], &mut f32)) -> bool {
        // Per axis: the step between cells, and the distance along the ray between boundaries.
        let axis = |dir: f32| -> (isize, f32) {
            if dir > 0.0 {
                (1, self.cell_mm / dir)
            } else if dir < 0.0 {
                (-1, self.cell_mm / -dir)
            } else {
                (0, f32::INFINITY)
            }
        };
        let ((step_x, delta_x), (step_y, delta_y)) = (axis(d.x), axis(d.y));
        // Distance along the ray from its point at `t` (in cell `cell`, at `pos` in cell units)
        // to the next boundary of the axis.
        let next = |t: f32, pos: f32, cell: usize, step: isize, delta: f32| match step {
            1 => t + ((cell + 1) as f32 - pos) * delta,
            -1 => t + (pos - cell as f32) * delta,
            _ => f32::INFINITY,
        };
        let mut limit = max_mm * (1.0 + STOP_MARGIN) + STOP_MARGIN_MM;
        // `entered`: a point of the ray in the current cell, as a distance along the ray: where
        // it entered the cell, or where it resumed after a jump.
        let mut entered = 0.0f32;
        'resume: loop {
            let p = (o + d * entered - self.origin) / self.cell_mm;
            if !(p.x >= 0.0 && p.y >= 0.0 && p.x < self.cols as f32 && p.y < self.rows as f32) {
                return false;
            }
            // Through i32: one instruction, where a float-to-usize cast takes a dozen.
            let (mut col, mut row) = (p.x as i32 as usize, p.y as i32 as usize);
            let mut next_x = next(entered, p.x, col, step_x, delta_x);
            let mut next_y = next(entered, p.y, row, step_y, delta_y);
            loop {
                let cell = &self.cells[row * self.cols + col];
                if cell.clear > JUMP_CELLS {
                    // Every cell within `clear - 1` of this one is empty: jump to where the ray
                    // leaves that square of cells, `clear - 1` boundaries beyond this cell's
                    // own on either axis (worth it beyond a few cells, since resuming costs
                    // more than a step).
                    let beyond = f32::from(cell.clear - 1);
                    entered = (next_x + beyond * delta_x).min(next_y + beyond * delta_y);
                    if entered > limit {
                        return true;
                    }
                    continue 'resume;
                }
                // A covered cell lists what covers it, so an empty one is neither.
                if cell.start != cell.end {
                    if cell.covered {
                        limit = limit.min(stop_beyond(entered));
                    }
                    visit(&self.entries[cell.start as usize..cell.end as usize], &mut limit);
                }
                if next_x < next_y {
                    if next_x > limit {
                        return true;
                    }
                    entered = next_x;
                    next_x += delta_x;
                    col = col.wrapping_add_signed(step_x);
                    if col >= self.cols {
                        return false;
                    }
                } else {
                    if next_y > limit {
                        return true;
                    }
                    entered = next_y;
                    next_y += delta_y;
                    row = row.wrapping_add_signed(step_y);
                    if row >= self.rows {
                        return false;
                    }
                }
            }
        }
    }

    /// The grid's size: (cells, entries over all the cells' lists, covered cells).
    pub fn len(&self) -> (usize, usize, usize) {
        (self.cells.len(), self.entries.len(), self.cells.iter().filter(|c| c.covered).count())
    }
}

/// Each cell's Chebyshev distance, in cells (at most 255), to the nearest cell `c` of a
/// `cols` x `rows` row-major grid for which `full(c)` holds (0 for those): a chamfer distance
/// transform, two passes over the rows with the eight neighbours, which is exact for it.
pub(super) fn clearances(full: impl Fn(usize) -> bool, cols: usize, rows: usize) -> Vec<u8> {
    let mut d: Vec<u32> = (0..cols * rows).map(|c| if full(c) { 0 } else { u32::MAX / 2 }).collect();
    let at = |r: usize, c: usize| r * cols + c;
    for r in 0..rows {
        for c in 0..cols {
            let mut v = d[at(r, c)];
            if r > 0 {
                v = v.min(d[at(r - 1, c)] + 1);
                if c > 0 {
                    v = v.min(d[at(r - 1, c - 1)] + 1);
                }
                if c + 1 < cols {
                    v = v.min(d[at(r - 1, c + 1)] + 1);
                }
            }
            if c > 0 {
                v = v.min(d[at(r, c - 1)] + 1);
            }
            d[at(r, c)] = v;
        }
    }
    for r in (0..rows).rev() {
        for c in (0..cols).rev() {
            let mut v = d[at(r, c)];
            if r + 1 < rows {
                v = v.min(d[at(r + 1, c)] + 1);
                if c > 0 {
                    v = v.min(d[at(r + 1, c - 1)] + 1);
                }
                if c + 1 < cols {
                    v = v.min(d[at(r + 1, c + 1)] + 1);
                }
            }
            if c + 1 < cols {
                v = v.min(d[at(r, c + 1)] + 1);
            }
            d[at(r, c)] = v;
        }
    }
    d.into_iter().map(|v| v.min(255) as u8).collect()
}

/// Whether the obstacles `list` of `obstacles` cover the square with lower-left corner
/// (`x0`, `y0`) and side `side` (mm) entirely: one of them holds its four corners (the
/// obstacles are convex), or, `depth` times over, each of its four quarters is covered.
fn covers(obstacles: &[Obstacle], list: &[u32], x0: f64, y0: f64, side: f64, depth: u32) -> bool {
    let corners = [(x0, y0), (x0 + side, y0), (x0, y0 + side), (x0 + side, y0 + side)];
    if list.iter().any(|&i| corners.iter().all(|&(x, y)| holds(&obstacles[i as usize], x, y))) {
        return true;
    }
    if depth == 0 {
        return false;
    }
    let h = side / 2.0;
    [(x0, y0), (x0 + h, y0), (x0, y0 + h), (x0 + h, y0 + h)]
        .iter()
        .all(|&(x, y)| covers(obstacles, list, x, y, h, depth - 1))
}

/// Whether obstacle `o` holds the point (`x`, `y`), mm, certainly: in f64, exactly on an
/// axis-aligned box (its f32 centre and half extents are exact in f64, and so are the
/// differences), and with [`COVER_MARGIN_MM`] to spare on anything rotated or round.
fn holds(o: &Obstacle, x: f64, y: f64) -> bool {
    let (dx, dy) = (x - f64::from(o.center.x), y - f64::from(o.center.y));
    match o.shape {
        Shape::Ball(b) => {
            let r = f64::from(b.radius) - COVER_MARGIN_MM;
            r > 0.0 && dx * dx + dy * dy <= r * r
        }
        Shape::Cuboid(_) => {
            let (hx, hy) = (f64::from(o.half.x), f64::from(o.half.y));
            let (ax, ay) = (f64::from(o.axis.x), f64::from(o.axis.y));
            if ay == 0.0 && ax.abs() == 1.0 {
                dx.abs() <= hx && dy.abs() <= hy
            } else if ax == 0.0 && ay.abs() == 1.0 {
                dx.abs() <= hy && dy.abs() <= hx
            } else {
                let (lx, ly) = (dx * ax + dy * ay, dy * ax - dx * ay);
                lx.abs() <= hx - COVER_MARGIN_MM && ly.abs() <= hy - COVER_MARGIN_MM
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::sim::Scene;
    use crate::world::{BoxObstacle, Cylinder, Point, Wall, World};

    /// Short walls at angles, boxes along the axes and at angles, posts, and a tiling of
    /// 2 mm pixel boxes (as a KSim bitmap gives): everything a cell can list.
    fn cluttered() -> World {
        let mut w = World::empty(600.0, 600.0);
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for _ in 0..40 {
            let (x, y) = (rng.random_range(20.0..580.0), rng.random_range(20.0..580.0));
            let (a, l) = (rng.random_range(0.0..6.3f64), rng.random_range(5.0..60.0));
            w.walls.push(Wall {
                a: Point::new(x, y),
                b: Point::new(x + l * math::cos(a), y + l * math::sin(a)),
                thickness_mm: 3.0,
            });
        }
        for _ in 0..30 {
            let angle_deg = if rng.random_bool(0.5) { 0.0 } else { rng.random_range(0.0..90.0) };
            let center = Point::new(rng.random_range(20.0..580.0), rng.random_range(20.0..580.0));
            let (width_mm, height_mm) = (rng.random_range(2.0..40.0), rng.random_range(2.0..25.0));
            w.boxes.push(BoxObstacle { center, width_mm, height_mm, angle_deg });
        }
        for _ in 0..15 {
            let center = Point::new(rng.random_range(20.0..580.0), rng.random_range(20.0..580.0));
            w.cylinders.push(Cylinder { center, radius_mm: rng.random_range(2.0..20.0) });
        }
        // Staircases of pixel rows, as bricks at angles come out of a KSim bitmap.
        for k in 0..12 {
            let (sx, sy) = (40.0 + 45.0 * f64::from(k), 60.0 + 40.0 * f64::from(k % 5));
            let (slope, width) = (f64::from(k % 3 + 1), 10.0 + 4.0 * f64::from(k % 4));
            for row in 0..12 {
                let (x0, y) = (sx + 2.0 * slope * f64::from(row), sy + 2.0 * f64::from(row));
                let center = Point::new(x0 + width / 2.0, y + 1.0);
                w.boxes.push(BoxObstacle { center, width_mm: width, height_mm: 2.0, angle_deg: 0.0 });
            }
        }
        w
    }

    fn grid_of(scene: &Scene) -> RayGrid {
        let pad = Vector::splat(scene.reach_mm() + 2.0 * CELL_MM);
        let (w, h) = scene.size_mm();
        RayGrid::new(scene.obstacles(), -pad, Vector::new(w, h) + pad).expect("a small world gets a grid")
    }

    #[test]
    fn clear_is_the_chebyshev_distance_to_the_nearest_listing_cell() {
        let scene = Scene::new(&cluttered(), 155.0);
        let g = grid_of(&scene);
        let listing: Vec<(usize, usize)> = (0..g.cells.len())
            .filter(|&c| g.cells[c].end > g.cells[c].start)
            .map(|c| (c % g.cols, c / g.cols))
            .collect();
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        for _ in 0..300 {
            let c = rng.random_range(0..g.cells.len());
            let (col, row) = (c % g.cols, c / g.cols);
            let want = listing.iter().map(|&(x, y)| x.abs_diff(col).max(y.abs_diff(row))).min().unwrap_or(usize::MAX);
            assert_eq!(usize::from(g.cells[c].clear), want.min(255), "cell ({col}, {row})");
        }
    }

    #[test]
    fn covered_cells_lie_inside_obstacles() {
        let scene = Scene::new(&cluttered(), 155.0);
        let g = grid_of(&scene);
        let mut rng = rand::rngs::StdRng::seed_from_u64(2);
        let mut checked = 0;
        for (c, _) in g.cells.iter().enumerate().filter(|(_, c)| c.covered) {
            let corner = g.origin + Vector::new((c % g.cols) as f32, (c / g.cols) as f32) * g.cell_mm;
            for _ in 0..8 {
                let p = corner + Vector::new(rng.random_range(0.0..g.cell_mm), rng.random_range(0.0..g.cell_mm));
                let inside = scene.obstacles().iter().any(|o| o.distance_mm(p) <= 1e-4);
                assert!(inside, "{p:?} in covered cell {c}");
                checked += 1;
            }
        }
        // The outer slabs, the posts' and boxes' insides and the staircase's rows.
        assert!(checked > 8 * 1000, "{checked}");
    }

    #[test]
    fn a_walk_hands_over_every_obstacle_hit_up_to_the_nearest_hit() {
        // Against every obstacle cast separately: whatever a ray hits within its range, not
        // clearly beyond its nearest hit, is in a list the walk handed over at a stopping
        // distance beyond the hit; and the walk stops soon after the nearest hit.
        let scene = Scene::new(&cluttered(), 155.0);
        let g = grid_of(&scene);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let (mut hits, mut stopped_early) = (0, 0);
        for _ in 0..20_000 {
            let o = Vector::new(rng.random_range(0.0..600.0), rng.random_range(0.0..600.0));
            let a = rng.random_range(-3.2f32..3.2);
            let d = Vector::new(math::cos_f32(a), math::sin_f32(a));
            let range = 120.0;
            let ray = parry2d::query::Ray::new(o, d);
            let casts: Vec<(usize, f32)> = scene
                .obstacles()
                .iter()
                .enumerate()
                .filter_map(|(i, ob)| ob.cast_ray(&ray, range).map(|h| (i, h.distance_mm)))
                .collect();
            let nearest = casts.iter().map(|&(_, t)| t).fold(f32::INFINITY, f32::min);
            let mut handed: Vec<(u32, f32)> = Vec::new();
            let mut last = 0.0;
            assert!(g.walk(o, d, range, |entries, limit| {
                handed.extend(entries.iter().map(|e| (e.index, *limit)));
                last = *limit;
            }));
            for &(i, t) in &casts {
                if t <= nearest * 1.001 {
                    hits += 1;
                    assert!(
                        handed.iter().any(|&(j, limit)| j as usize == i && limit >= t),
                        "obstacle {i} at {t} mm missed"
                    );
                    assert!(last >= t, "the walk stopped at {last} mm, before a hit at {t} mm");
                }
            }
            // A hit makes the walk stop before the range, at the latest once it enters a
            // covered cell or passes through an axis-aligned box (neither is certain for a
            // thin wall at an angle).
            stopped_early += usize::from(nearest < range && last < range);
        }
        assert!(hits > 8000 && stopped_early > 3000, "{hits} hits, {stopped_early} walks stopped early");
    }

    #[test]
    fn a_huge_world_gets_coarser_cells_a_walk_off_the_grid_says_so_and_one_in_a_wall_stops() {
        let mut w = World::empty(20_000.0, 20_000.0);
        w.cylinders.push(Cylinder { center: Point::new(100.0, 100.0), radius_mm: 10.0 });
        let scene = Scene::new(&w, 155.0);
        let pad = Vector::splat(200.0);
        let g = RayGrid::new(scene.obstacles(), -pad, Vector::splat(20_000.0) + pad).expect("coarser cells fit");
        assert!(g.cell_mm > CELL_MM && g.cells.len() <= MAX_CELLS, "{} mm, {} cells", g.cell_mm, g.cells.len());
        let small = grid_of(&Scene::new(&cluttered(), 155.0));
        assert!(!small.walk(Vector::new(-1000.0, 10.0), Vector::X, 120.0, |_, _| {}), "starts off the grid");
        // Inside the outer wall's slab: covered, the walk stops at once.
        let mut cells = 0;
        assert!(small.walk(Vector::new(700.0, 300.0), Vector::X, 120.0, |_, _| cells += 1));
        assert!(cells <= 2, "{cells}");
    }
}
