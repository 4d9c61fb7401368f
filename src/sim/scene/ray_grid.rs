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
//! Units: millimetres, f32, world frame. Cells are [`CELL_MM`] wide and aligned on whole
//! multiples of it from the world's origin, so they align with a KSim bitmap's 2 mm pixels.

use parry2d::math::Vector;

use super::{Obstacle, Shape};

/// Side of a cell, mm: two KSim pixels. Small cells let a walk stop close behind a hit and
/// be covered inside a 20 mm brick at any angle; measured against 8 and 16 mm, they take
/// the fewest instructions in the crowded KSim worlds (empty runs are jumped, see `clear`).
pub const CELL_MM: f32 = 4.0;

/// Margin by which an obstacle's bounding box is grown when it is listed in cells, mm: far
/// above the rounding of a walk's crossing distances, so a ray that clips a cell's corner
/// meets the obstacles there whichever neighbour the walk steps into.
const REGISTER_MARGIN_MM: f32 = 0.05;

/// Absolute margin of a walk's stopping distance, mm: far above the rounding of the crossing
/// distances and of the sensor model's hit distances (≈ 10⁻⁴ mm at arena coordinates).
const STOP_MARGIN_MM: f32 = 0.05;

/// Relative margin of a walk's stopping distance: an obstacle whose hit lies farther than
/// the nearest certain hit by this factor cannot be the ray's nearest, whatever the rounding.
const STOP_MARGIN: f32 = 2e-3;

/// A walk jumps over empty cells when it may jump more than this many at once.
const JUMP_CELLS: u8 = 2;

/// Where a walk may stop once the ray has certainly hit something within `hit_mm`: far
/// enough beyond that no obstacle met later could be nearer, whatever the rounding.
#[inline]
pub fn stop_beyond(hit_mm: f32) -> f32 {
    (hit_mm + STOP_MARGIN_MM) * (1.0 + STOP_MARGIN) + STOP_MARGIN_MM
}

/// Halvings of a cell when testing whether obstacles cover it: 1 tests 2 mm squares, the
/// KSim pixels, each of which lies in a single bitmap box.
const COVER_DEPTH: u32 = 1;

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
    cols: usize,
    rows: usize,
    /// Row-major.
    cells: Vec<Cell>,
    entries: Vec<Entry>,
}

impl RayGrid {
    /// The grid over `lo..hi` (mm, grown to whole cells) for `obstacles`.
    pub fn new(obstacles: &[Obstacle], lo: Vector, hi: Vector) -> Self {
        let first = (lo / CELL_MM).floor();
        let origin = first * CELL_MM;
        let cols = (((hi.x - origin.x) / CELL_MM).ceil() as usize).max(1);
        let rows = (((hi.y - origin.y) / CELL_MM).ceil() as usize).max(1);
        let cell_of = |v: f32, o: f32, n: usize| (((v - o) / CELL_MM).floor().max(0.0) as usize).min(n - 1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); cols * rows];
        for (i, o) in obstacles.iter().enumerate() {
            let (a, b) = o.bounds();
            let (a, b) = (a - Vector::splat(REGISTER_MARGIN_MM), b + Vector::splat(REGISTER_MARGIN_MM));
            if b.x < origin.x || b.y < origin.y || a.x > hi.x || a.y > hi.y {
                continue;
            }
            for row in cell_of(a.y, origin.y, rows)..=cell_of(b.y, origin.y, rows) {
                for col in cell_of(a.x, origin.x, cols)..=cell_of(b.x, origin.x, cols) {
                    lists[row * cols + col].push(i as u32);
                }
            }
        }
        let entry = |i: u32| {
            let o = &obstacles[i as usize];
            let half = o.aligned_half().unwrap_or(Vector::new(-1.0, o.bounding_radius_mm()));
            Entry { index: i, center: o.center(), half }
        };
        let mut cells = Vec::with_capacity(cols * rows);
        let mut entries = Vec::new();
        for (c, list) in lists.iter().enumerate() {
            let (col, row) = (c % cols, c / cols);
            let corner = Vector::new(origin.x + col as f32 * CELL_MM, origin.y + row as f32 * CELL_MM);
            let (x0, y0) = (f64::from(corner.x), f64::from(corner.y));
            let covered = covers(obstacles, list, x0, y0, f64::from(CELL_MM), COVER_DEPTH);
            let start = entries.len() as u32;
            entries.extend(list.iter().map(|&i| entry(i)));
            cells.push(Cell { start, end: entries.len() as u32, covered, clear: 0 });
        }
        clearances(&mut cells, cols, rows);
        Self { origin, cols, rows, cells, entries }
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
                (1, CELL_MM / dir)
            } else if dir < 0.0 {
                (-1, CELL_MM / -dir)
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
            let p = (o + d * entered - self.origin) / CELL_MM;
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
                    // Every cell within `clear - 1` of this one is empty: jump that far (worth
                    // it beyond a few cells, since resuming costs more than a step).
                    entered += f32::from(cell.clear - 1) * CELL_MM;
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

/// Set each cell's `clear`: a chamfer distance transform (two passes over the rows, with
/// the eight neighbours) gives the exact Chebyshev distance to the nearest listing cell.
fn clearances(cells: &mut [Cell], cols: usize, rows: usize) {
    let mut d: Vec<u32> = cells.iter().map(|c| if c.end > c.start { 0 } else { u32::MAX / 2 }).collect();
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
    for (cell, v) in cells.iter_mut().zip(d) {
        cell.clear = v.min(255) as u8;
    }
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
