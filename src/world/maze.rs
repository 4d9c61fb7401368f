//! Generated perfect mazes, to test an evolved maze explorer in mazes it never saw.
//!
//! A *perfect* maze over a grid of square cells has exactly one route between any two cells:
//! its open cell sides form a spanning tree of the grid. Every interior wall is then joined
//! to the outer wall (a wall not joined to it would enclose a loop of passages around it),
//! so a wall follower visits every corridor, as in `worlds/maze.world`.
//!
//! The tree is drawn with Wilson's algorithm (loop-erased random walks), which gives every
//! spanning tree of the grid the same probability: the test mazes are not biased towards
//! the long corridors of a depth-first backtracker or any other style. Everything comes from
//! one seeded [`Pcg64Mcg`], so the same spec and seed always give the same world.
//!
//! Geometry: the arena is `columns * cell_mm` by `rows * cell_mm`, its border is the outer
//! wall (the model's arena has walls of its own, of no thickness). Interior walls lie on the
//! grid lines, `wall_thickness_mm` thick; collinear neighbouring wall pieces are merged into
//! one wall (fewer obstacles, faster simulation). A wall end inside the arena reaches half a
//! thickness past its grid vertex, so corners are square and every opening is exactly
//! `cell_mm - wall_thickness_mm` wide, the corridor width; an end on the outer wall stops
//! there.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::geometry::clearance_mm;
use super::{KHEPERA_II_DIAMETER_MM, Point, Start, Wall, World, Zone};

/// Most cells along either side of a maze: larger mazes are surely a mistake (10 000 cells
/// are already far more than an evaluation of a few hundred 100 ms steps can explore).
pub const MAX_CELLS_PER_SIDE: usize = 100;

/// Largest cell, mm: 10 m cells for a 70 mm robot are surely a mistake, and the bound keeps
/// every coordinate small enough to be exact in the files.
pub const MAX_CELL_MM: f64 = 10_000.0;

/// What maze to generate: grid size, cell and wall sizes, and how many starts and zones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MazeSpec {
    /// Cells along x, 1 to [`MAX_CELLS_PER_SIDE`].
    pub columns: usize,
    /// Cells along y, 1 to [`MAX_CELLS_PER_SIDE`].
    pub rows: usize,
    /// Side of a cell, grid line to grid line, mm: a corridor plus one wall thickness.
    pub cell_mm: f64,
    /// Full thickness of the interior walls, mm.
    pub wall_thickness_mm: f64,
    /// Start locations, each at the centre of its own cell, heading along an open side.
    pub starts: usize,
    /// Zones, each at the centre of a cell holding no start and no other zone.
    pub zones: usize,
    /// Radius of every zone, mm.
    pub zone_radius_mm: f64,
}

impl Default for MazeSpec {
    /// The layout of the paper's maze (`worlds/maze.world`): 5 x 5 cells of 200 mm, 10 mm
    /// walls, six starts and two zones of radius 55 mm.
    fn default() -> Self {
        Self { columns: 5, rows: 5, cell_mm: 200.0, wall_thickness_mm: 10.0, starts: 6, zones: 2, zone_radius_mm: 55.0 }
    }
}

/// Why a [`MazeSpec`] cannot give a usable maze.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MazeError {
    /// Fewer than two cells: no passage to follow, no open side to head along.
    #[error("a maze needs at least 2 cells, not {columns} x {rows}")]
    TooFewCells {
        /// Columns asked for.
        columns: usize,
        /// Rows asked for.
        rows: usize,
    },
    /// More than [`MAX_CELLS_PER_SIDE`] cells along a side.
    #[error("a maze of {columns} x {rows} cells is too large: at most {MAX_CELLS_PER_SIDE} cells per side")]
    TooLarge {
        /// Columns asked for.
        columns: usize,
        /// Rows asked for.
        rows: usize,
    },
    /// The cell size is not a number of mm in `(0, MAX_CELL_MM]`.
    #[error("the cell size must be more than 0 and at most {MAX_CELL_MM} mm, not {0} mm")]
    BadCellSize(f64),
    /// The wall thickness is not a positive, finite number of mm.
    #[error("the wall thickness must be a positive number of mm, not {0}")]
    BadThickness(f64),
    /// The zone radius is not a positive, finite number of mm.
    #[error("the zone radius must be a positive number of mm, not {0}")]
    BadZoneRadius(f64),
    /// The maze would break a [world limit](crate::world::limits) (too large an arena, too
    /// large zones): `world check` would refuse it.
    #[error("the maze would break a world limit: {0}")]
    Limit(String),
    /// The corridors, cells minus walls, are no wider than a Khepera II: a robot touching both
    /// walls could not drive (and rounding would put it into them).
    #[error(
        "{cell_mm} mm cells with {thickness_mm} mm walls leave corridors of {corridor_mm} mm, no wider than a \
         {KHEPERA_II_DIAMETER_MM} mm Khepera II: make the cells more than {KHEPERA_II_DIAMETER_MM} mm wider than \
         the walls"
    )]
    NoRoom {
        /// Cell size asked for, mm.
        cell_mm: f64,
        /// Wall thickness asked for, mm.
        thickness_mm: f64,
        /// The corridor width they leave, mm.
        corridor_mm: f64,
    },
    /// More starts and zones than cells: each needs a cell of its own.
    #[error("{starts} starts and {zones} zones need {needed} cells of their own, but the maze has {cells}")]
    TooManyPlaces {
        /// Starts asked for.
        starts: usize,
        /// Zones asked for.
        zones: usize,
        /// Cells they need, one each (saturating).
        needed: usize,
        /// Cells in the maze.
        cells: usize,
    },
}

impl MazeSpec {
    /// Check that the spec can give a maze that passes the world checks, without making it.
    pub fn check(&self) -> Result<(), MazeError> {
        let (columns, rows) = (self.columns, self.rows);
        if columns > MAX_CELLS_PER_SIDE || rows > MAX_CELLS_PER_SIDE {
            return Err(MazeError::TooLarge { columns, rows });
        }
        let cells = columns * rows;
        if cells < 2 {
            return Err(MazeError::TooFewCells { columns, rows });
        }
        if !(self.cell_mm > 0.0 && self.cell_mm <= MAX_CELL_MM) {
            return Err(MazeError::BadCellSize(self.cell_mm));
        }
        if !(self.wall_thickness_mm > 0.0 && self.wall_thickness_mm.is_finite()) {
            return Err(MazeError::BadThickness(self.wall_thickness_mm));
        }
        if !(self.zone_radius_mm > 0.0 && self.zone_radius_mm.is_finite()) {
            return Err(MazeError::BadZoneRadius(self.zone_radius_mm));
        }
        let corridor_mm = self.cell_mm - self.wall_thickness_mm;
        if corridor_mm <= KHEPERA_II_DIAMETER_MM {
            return Err(self.no_room());
        }
        let needed = self.starts.saturating_add(self.zones);
        if needed > cells {
            return Err(MazeError::TooManyPlaces { starts: self.starts, zones: self.zones, needed, cells });
        }
        Ok(())
    }

    fn no_room(&self) -> MazeError {
        MazeError::NoRoom {
            cell_mm: self.cell_mm,
            thickness_mm: self.wall_thickness_mm,
            corridor_mm: self.cell_mm - self.wall_thickness_mm,
        }
    }
}

/// Generate a perfect maze from `spec` and `seed`: the same pair always gives the same world,
/// which passes every check of `yaks-rs world check`.
///
/// Starts and zones go to distinct cells drawn at random over the whole maze (a shuffle of
/// all cells); each start heads along one of its cell's open sides (0, 90, 180 or 270 deg),
/// so the robot starts down a corridor, not facing a wall. The world is named
/// `Perfect maze COLUMNSxROWS seed SEED`.
pub fn perfect_maze(spec: &MazeSpec, seed: u64) -> Result<World, MazeError> {
    spec.check()?;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let layout = Layout::wilson(spec.columns, spec.rows, &mut rng);

    let mut world = World::empty(spec.columns as f64 * spec.cell_mm, spec.rows as f64 * spec.cell_mm);
    world.name = Some(format!("Perfect maze {}x{} seed {seed}", spec.columns, spec.rows));
    world.walls = layout.walls(spec.cell_mm, spec.wall_thickness_mm);

    let mut cells: Vec<usize> = (0..layout.cells()).collect();
    cells.shuffle(&mut rng);
    let (start_cells, rest) = cells.split_at(spec.starts);
    for &cell in start_cells {
        let open: Vec<Direction> = Direction::ALL.into_iter().filter(|&d| layout.is_open(cell, d)).collect();
        // A perfect maze of two or more cells is connected: every cell has an open side.
        let heading = open.get(rng.random_range(0..open.len().max(1))).map_or(0.0, |d| d.heading_deg());
        world.starts.push(Start { position: layout.centre(cell, spec.cell_mm), heading_deg: heading });
    }
    for &cell in &rest[..spec.zones] {
        world.zones.push(Zone { center: layout.centre(cell, spec.cell_mm), radius_mm: spec.zone_radius_mm });
    }

    // `check` has made room in exact arithmetic; confirm it with the world check's own
    // clearance, so that rounding on a corridor a hair wider than the robot cannot slip
    // through as a world that `world check` rejects.
    let radius_mm = KHEPERA_II_DIAMETER_MM / 2.0;
    if world.starts.iter().any(|s| clearance_mm(&world, s.position) < radius_mm) {
        return Err(spec.no_room());
    }
    if let Some(v) = super::limits::check(&world).into_iter().next() {
        return Err(MazeError::Limit(format!("{} ({})", v.message, v.help)));
    }
    Ok(world)
}

/// A side of a cell, and the heading that leaves the cell through it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Direction {
    East,
    North,
    West,
    South,
}

impl Direction {
    const ALL: [Direction; 4] = [Direction::East, Direction::North, Direction::West, Direction::South];

    /// Heading out through this side, degrees counter-clockwise from +x.
    fn heading_deg(self) -> f64 {
        match self {
            Direction::East => 0.0,
            Direction::North => 90.0,
            Direction::West => 180.0,
            Direction::South => 270.0,
        }
    }
}

/// The passages of a maze: which sides between neighbouring cells are open. Cell
/// `row * columns + column` has its column counted from the left, its row from the bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Layout {
    columns: usize,
    rows: usize,
    /// `open_east[cell]`: a passage from the cell to its east neighbour.
    open_east: Vec<bool>,
    /// `open_north[cell]`: a passage from the cell to its north neighbour.
    open_north: Vec<bool>,
}

impl Layout {
    /// Every side closed.
    fn closed(columns: usize, rows: usize) -> Self {
        let n = columns * rows;
        Self { columns, rows, open_east: vec![false; n], open_north: vec![false; n] }
    }

    fn cells(&self) -> usize {
        self.columns * self.rows
    }

    /// The neighbour through side `d`, if it is inside the grid.
    fn neighbour(&self, cell: usize, d: Direction) -> Option<usize> {
        let (c, r) = (cell % self.columns, cell / self.columns);
        match d {
            Direction::East => (c + 1 < self.columns).then_some(cell + 1),
            Direction::West => (c > 0).then(|| cell - 1),
            Direction::North => (r + 1 < self.rows).then_some(cell + self.columns),
            Direction::South => (r > 0).then(|| cell - self.columns),
        }
    }

    /// Whether side `d` of `cell` is a passage (the outer sides never are).
    fn is_open(&self, cell: usize, d: Direction) -> bool {
        match (d, self.neighbour(cell, d)) {
            (_, None) => false,
            (Direction::East, Some(_)) => self.open_east[cell],
            (Direction::North, Some(_)) => self.open_north[cell],
            (Direction::West, Some(n)) => self.open_east[n],
            (Direction::South, Some(n)) => self.open_north[n],
        }
    }

    /// Open side `d` of `cell`, an interior side.
    fn open(&mut self, cell: usize, d: Direction) {
        match (d, self.neighbour(cell, d)) {
            (_, None) => debug_assert!(false, "the outer wall has no passages"),
            (Direction::East, Some(_)) => self.open_east[cell] = true,
            (Direction::North, Some(_)) => self.open_north[cell] = true,
            (Direction::West, Some(n)) => self.open_east[n] = true,
            (Direction::South, Some(n)) => self.open_north[n] = true,
        }
    }

    /// A uniformly random perfect maze (Wilson's algorithm): from each cell not yet in the
    /// tree, a random walk runs until it meets the tree; its loop-erased path (the last exit
    /// taken from each cell) joins the tree.
    fn wilson(columns: usize, rows: usize, rng: &mut Pcg64Mcg) -> Self {
        let mut layout = Self::closed(columns, rows);
        let n = layout.cells();
        let mut in_tree = vec![false; n];
        in_tree[rng.random_range(0..n)] = true;
        let mut exit = vec![Direction::East; n];
        let mut ways = Vec::with_capacity(4);
        for first in 0..n {
            let mut cell = first;
            while !in_tree[cell] {
                ways.clear();
                ways.extend(Direction::ALL.into_iter().filter_map(|d| Some((d, layout.neighbour(cell, d)?))));
                let (d, next) = ways[rng.random_range(0..ways.len())];
                exit[cell] = d;
                cell = next;
            }
            let mut cell = first;
            while !in_tree[cell] {
                in_tree[cell] = true;
                layout.open(cell, exit[cell]);
                match layout.neighbour(cell, exit[cell]) {
                    Some(next) => cell = next,
                    None => break, // cannot happen: a walk only takes sides with a neighbour
                }
            }
        }
        layout
    }

    /// Centre of a cell, mm.
    fn centre(&self, cell: usize, cell_mm: f64) -> Point {
        let (c, r) = (cell % self.columns, cell / self.columns);
        Point::new((c as f64 + 0.5) * cell_mm, (r as f64 + 0.5) * cell_mm)
    }

    /// The closed interior sides as walls: vertical grid lines left to right, then horizontal
    /// ones bottom to top, each run of closed sides along a line as one wall.
    fn walls(&self, cell_mm: f64, thickness_mm: f64) -> Vec<Wall> {
        let mut walls = Vec::new();
        for i in 1..self.columns {
            let x_mm = i as f64 * cell_mm;
            for (lo_mm, hi_mm) in
                runs_mm(self.rows, cell_mm, thickness_mm, |r| !self.open_east[r * self.columns + i - 1])
            {
                walls.push(Wall { a: Point::new(x_mm, lo_mm), b: Point::new(x_mm, hi_mm), thickness_mm });
            }
        }
        for j in 1..self.rows {
            let y_mm = j as f64 * cell_mm;
            for (lo_mm, hi_mm) in
                runs_mm(self.columns, cell_mm, thickness_mm, |c| !self.open_north[(j - 1) * self.columns + c])
            {
                walls.push(Wall { a: Point::new(lo_mm, y_mm), b: Point::new(hi_mm, y_mm), thickness_mm });
            }
        }
        walls
    }
}

/// The runs of closed sides along one grid line of `len` cells, as wall ends in mm along the
/// line: an end on the outer wall stops there, any other reaches half a thickness past its
/// grid vertex.
fn runs_mm(len: usize, cell_mm: f64, thickness_mm: f64, closed: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    let half_mm = thickness_mm / 2.0;
    let mut runs = Vec::new();
    let mut k = 0;
    while k < len {
        if !closed(k) {
            k += 1;
            continue;
        }
        let first = k;
        while k < len && closed(k) {
            k += 1;
        }
        let lo_mm = if first == 0 { 0.0 } else { first as f64 * cell_mm - half_mm };
        let hi_mm = if k == len { len as f64 * cell_mm } else { k as f64 * cell_mm + half_mm };
        runs.push((lo_mm, hi_mm));
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::yaks_style;
    use proptest::prelude::*;

    fn spec(columns: usize, rows: usize) -> MazeSpec {
        MazeSpec { columns, rows, ..MazeSpec::default() }
    }

    fn maze(columns: usize, rows: usize, seed: u64) -> World {
        perfect_maze(&spec(columns, rows), seed).expect("a valid spec")
    }

    /// Whether the side of `cell` (column, row) facing `d` is open in the *world*: no wall
    /// covers the middle of that side (the outer sides are closed by the arena).
    fn side_open(
        world: &World,
        columns: usize,
        rows: usize,
        cell_mm: f64,
        (c, r): (usize, usize),
        d: Direction,
    ) -> bool {
        let (x, y) = ((c as f64 + 0.5) * cell_mm, (r as f64 + 0.5) * cell_mm);
        let h = cell_mm / 2.0;
        let (mid, inside) = match d {
            Direction::East => (Point::new(x + h, y), c + 1 < columns),
            Direction::West => (Point::new(x - h, y), c > 0),
            Direction::North => (Point::new(x, y + h), r + 1 < rows),
            Direction::South => (Point::new(x, y - h), r > 0),
        };
        inside && clearance_mm(world, mid) > 0.0
    }

    /// The open sides of the world's cells, read back from its walls: (east open, north open)
    /// per cell, row by row from the bottom.
    fn passages(world: &World, columns: usize, rows: usize, cell_mm: f64) -> Vec<(bool, bool)> {
        (0..rows)
            .flat_map(|r| (0..columns).map(move |c| (c, r)))
            .map(|cr| {
                (
                    side_open(world, columns, rows, cell_mm, cr, Direction::East),
                    side_open(world, columns, rows, cell_mm, cr, Direction::North),
                )
            })
            .collect()
    }

    /// Cells reached from cell 0 through open sides.
    fn reachable(open: &[(bool, bool)], columns: usize) -> usize {
        let mut seen = vec![false; open.len()];
        let mut stack = vec![0];
        seen[0] = true;
        let mut count = 0;
        while let Some(cell) = stack.pop() {
            count += 1;
            let (c, r) = (cell % columns, cell / columns);
            let mut next = Vec::new();
            if open[cell].0 {
                next.push(cell + 1);
            }
            if open[cell].1 {
                next.push(cell + columns);
            }
            if c > 0 && open[cell - 1].0 {
                next.push(cell - 1);
            }
            if r > 0 && open[cell - columns].1 {
                next.push(cell - columns);
            }
            for n in next {
                if !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
        count
    }

    /// Union-find over the walls as the rectangles they fill, plus one node for the outer
    /// wall: two walls are joined when their rectangles touch, a wall and the outer wall when
    /// it reaches the arena's border. Returns whether every wall is joined to the outer wall.
    fn all_walls_joined_to_the_outer_wall(world: &World) -> bool {
        fn find(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let rects: Vec<[f64; 4]> = world
            .walls
            .iter()
            .map(|w| {
                let h = w.thickness_mm / 2.0;
                let (x0, x1) = (w.a.x_mm.min(w.b.x_mm), w.a.x_mm.max(w.b.x_mm));
                let (y0, y1) = (w.a.y_mm.min(w.b.y_mm), w.a.y_mm.max(w.b.y_mm));
                assert!(x0 == x1 || y0 == y1, "maze walls are axis-aligned: {w:?}");
                if x0 == x1 { [x0 - h, x1 + h, y0, y1] } else { [x0, x1, y0 - h, y1 + h] }
            })
            .collect();
        let outer = rects.len();
        let mut parent: Vec<usize> = (0..=outer).collect();
        let (wd, ht) = (world.arena.width_mm, world.arena.height_mm);
        for (i, r) in rects.iter().enumerate() {
            if r[0] <= 0.0 || r[1] >= wd || r[2] <= 0.0 || r[3] >= ht {
                let (a, b) = (find(&mut parent, i), find(&mut parent, outer));
                parent[a] = b;
            }
            for (j, s) in rects.iter().enumerate().skip(i + 1) {
                if r[0] <= s[1] && s[0] <= r[1] && r[2] <= s[3] && s[2] <= r[3] {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
        let root = find(&mut parent, outer);
        (0..outer).all(|i| find(&mut parent, i) == root)
    }

    /// Every structural property of a generated maze, checked on the world it gives.
    fn assert_perfect(world: &World, s: &MazeSpec) {
        let (columns, rows, cell_mm) = (s.columns, s.rows, s.cell_mm);
        assert_eq!(world.arena.width_mm, columns as f64 * cell_mm);
        assert_eq!(world.arena.height_mm, rows as f64 * cell_mm);
        let open = passages(world, columns, rows, cell_mm);
        let cells = columns * rows;
        let passages = open.iter().map(|&(e, n)| usize::from(e) + usize::from(n)).sum::<usize>();
        assert_eq!(passages, cells - 1, "a spanning tree has cells - 1 passages");
        assert_eq!(reachable(&open, columns), cells, "every cell is reachable");
        assert!(all_walls_joined_to_the_outer_wall(world), "a wall is not joined to the outer wall");
        assert!(world.walls.iter().all(|w| w.thickness_mm == s.wall_thickness_mm));

        // Merged: no two walls on one grid line touch end to end.
        for (i, v) in world.walls.iter().enumerate() {
            for w in &world.walls[i + 1..] {
                let same_x = v.a.x_mm == v.b.x_mm && w.a.x_mm == w.b.x_mm && v.a.x_mm == w.a.x_mm;
                let same_y = v.a.y_mm == v.b.y_mm && w.a.y_mm == w.b.y_mm && v.a.y_mm == w.a.y_mm;
                if same_x {
                    assert!(v.b.y_mm < w.a.y_mm || w.b.y_mm < v.a.y_mm, "unmerged {v:?} {w:?}");
                }
                if same_y {
                    assert!(v.b.x_mm < w.a.x_mm || w.b.x_mm < v.a.x_mm, "unmerged {v:?} {w:?}");
                }
            }
        }

        // Starts and zones: centres of distinct cells; starts head out through an open side.
        assert_eq!(world.starts.len(), s.starts);
        assert_eq!(world.zones.len(), s.zones);
        let cell_of = |p: Point| {
            let (c, r) = ((p.x_mm / cell_mm - 0.5).round(), (p.y_mm / cell_mm - 0.5).round());
            assert_eq!(Point::new((c + 0.5) * cell_mm, (r + 0.5) * cell_mm), p, "not a cell centre");
            (c as usize, r as usize)
        };
        let mut used: Vec<(usize, usize)> = Vec::new();
        for st in &world.starts {
            let cell = cell_of(st.position);
            let d = Direction::ALL.into_iter().find(|d| d.heading_deg() == st.heading_deg).expect("a grid heading");
            assert!(side_open(world, columns, rows, cell_mm, cell, d), "start {st:?} faces a wall");
            used.push(cell);
        }
        for z in &world.zones {
            assert_eq!(z.radius_mm, s.zone_radius_mm);
            used.push(cell_of(z.center));
        }
        let n = used.len();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used.len(), n, "starts and zones share a cell");
    }

    #[test]
    fn the_default_maze_is_perfect_and_named() {
        let s = MazeSpec::default();
        let w = perfect_maze(&s, 7).expect("default spec");
        assert_eq!(w.name.as_deref(), Some("Perfect maze 5x5 seed 7"));
        assert_perfect(&w, &s);
        // Merging: far fewer walls than the 40 - 24 = 16 closed interior sides.
        assert!(w.walls.len() < 16, "{} walls", w.walls.len());
    }

    #[test]
    fn the_checks_catch_broken_mazes() {
        let (s, good) = (MazeSpec::default(), maze(5, 5, 7));
        let count =
            |w: &World| passages(w, 5, 5, 200.0).iter().map(|&(e, n)| usize::from(e) + usize::from(n)).sum::<usize>();
        // An island: a wall that touches no other.
        let mut island = good.clone();
        island.walls.push(Wall { a: Point::new(450.0, 500.0), b: Point::new(550.0, 500.0), thickness_mm: 10.0 });
        assert!(!all_walls_joined_to_the_outer_wall(&island));
        // A loop: one wall fewer opens a second route somewhere.
        let mut looped = good.clone();
        looped.walls.pop();
        assert!(count(&looped) > 24);
        // A cut: closing every side of cell (2, 2) leaves it unreachable.
        let mut cut = good.clone();
        for (a, b) in [((400.0, 400.0), (600.0, 400.0)), ((400.0, 600.0), (600.0, 600.0))] {
            cut.walls.push(Wall { a: Point::new(a.0, a.1), b: Point::new(b.0, b.1), thickness_mm: 10.0 });
            cut.walls.push(Wall { a: Point::new(a.1, a.0), b: Point::new(b.1, b.0), thickness_mm: 10.0 });
        }
        assert!(reachable(&passages(&cut, 5, 5, 200.0), 5) < 25);
        assert_eq!(count(&good), 24);
        assert_perfect(&good, &s);
    }

    #[test]
    fn walls_are_thick_grid_lines_flush_with_the_outer_wall() {
        for seed in 0..20 {
            let w = maze(4, 3, seed);
            for wall in &w.walls {
                for p in [wall.a, wall.b] {
                    for (v, len) in [(p.x_mm, w.arena.width_mm), (p.y_mm, w.arena.height_mm)] {
                        let on_grid = (v / 200.0).fract() == 0.0;
                        let past_vertex = ((v + 5.0) / 200.0).fract() == 0.0 || ((v - 5.0) / 200.0).fract() == 0.0;
                        assert!(on_grid || past_vertex, "{wall:?}");
                        assert!((0.0..=len).contains(&v), "{wall:?} leaves the arena");
                    }
                }
            }
        }
    }

    #[test]
    fn same_seed_same_world_different_seed_different_world() {
        assert_eq!(maze(5, 5, 3), maze(5, 5, 3));
        let walls: Vec<Vec<Wall>> = (0..5).map(|seed| maze(5, 5, seed).walls).collect();
        for i in 0..walls.len() {
            for j in i + 1..walls.len() {
                assert_ne!(walls[i], walls[j], "seeds {i} and {j}");
            }
        }
        assert_ne!(maze(5, 5, 1).starts, maze(5, 5, 2).starts);
    }

    #[test]
    fn a_one_wide_maze_is_a_corridor_with_no_walls() {
        let w = perfect_maze(&MazeSpec { starts: 2, zones: 1, ..spec(1, 3) }, 5).expect("valid");
        assert!(w.walls.is_empty());
        for st in &w.starts {
            assert!(st.heading_deg == 90.0 || st.heading_deg == 270.0, "{st:?}");
        }
    }

    #[test]
    fn the_largest_maze_is_quick_and_perfect() {
        // Read from the layout: reading 20 000 sides back from the walls is slow in a debug build.
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let layout = Layout::wilson(MAX_CELLS_PER_SIDE, MAX_CELLS_PER_SIDE, &mut rng);
        let open: Vec<(bool, bool)> = (0..layout.cells())
            .map(|c| (layout.is_open(c, Direction::East), layout.is_open(c, Direction::North)))
            .collect();
        assert_eq!(open.iter().map(|&(e, n)| usize::from(e) + usize::from(n)).sum::<usize>(), 100 * 100 - 1);
        assert_eq!(reachable(&open, MAX_CELLS_PER_SIDE), 100 * 100);
        let s = MazeSpec { starts: 20, zones: 20, ..spec(MAX_CELLS_PER_SIDE, MAX_CELLS_PER_SIDE) };
        let w = perfect_maze(&s, 11).expect("valid");
        assert_eq!(w.walls, layout.walls(s.cell_mm, s.wall_thickness_mm), "the same seed draws the same tree first");
        assert!(all_walls_joined_to_the_outer_wall(&w));
    }

    #[test]
    fn specs_that_cannot_work_are_errors() {
        let bad = |s: MazeSpec| perfect_maze(&s, 1).expect_err("should be rejected");
        assert!(matches!(bad(spec(0, 5)), MazeError::TooFewCells { .. }));
        assert!(matches!(bad(spec(1, 1)), MazeError::TooFewCells { .. }));
        assert!(matches!(bad(spec(101, 5)), MazeError::TooLarge { .. }));
        assert!(matches!(bad(spec(5, usize::MAX)), MazeError::TooLarge { .. }));
        for cell_mm in [0.0, -200.0, f64::NAN, f64::INFINITY, 1e6] {
            assert!(matches!(bad(MazeSpec { cell_mm, ..spec(5, 5) }), MazeError::BadCellSize(_)), "{cell_mm}");
        }
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(bad(MazeSpec { wall_thickness_mm: t, ..spec(5, 5) }), MazeError::BadThickness(_)));
        }
        assert!(matches!(bad(MazeSpec { zone_radius_mm: 0.0, ..spec(5, 5) }), MazeError::BadZoneRadius(_)));
        let e = bad(MazeSpec { cell_mm: 75.0, ..spec(5, 5) });
        assert!(matches!(e, MazeError::NoRoom { .. }), "{e:?}");
        assert!(e.to_string().contains("corridors of 65 mm, no wider than a 70 mm Khepera II"), "{e}");
        assert!(matches!(bad(MazeSpec { cell_mm: 80.0, ..spec(5, 5) }), MazeError::NoRoom { .. }));
        assert!(matches!(bad(MazeSpec { wall_thickness_mm: 300.0, ..spec(5, 5) }), MazeError::NoRoom { .. }));
        let e = bad(spec(2, 2));
        assert_eq!(e.to_string(), "6 starts and 2 zones need 8 cells of their own, but the maze has 4");
        assert!(matches!(bad(MazeSpec { starts: usize::MAX, ..spec(5, 5) }), MazeError::TooManyPlaces { .. }));
        // A corridor a little wider than the robot is room enough, even far from the origin.
        let narrow = MazeSpec { cell_mm: 80.001, ..spec(MAX_CELLS_PER_SIDE, MAX_CELLS_PER_SIDE) };
        assert!(perfect_maze(&narrow, 1).is_ok());
    }

    fn any_spec() -> impl Strategy<Value = MazeSpec> {
        (2..=12usize, 2..=12usize, 0.5..40.0f64, 70.01..300.0f64, 0..=8usize, 0..=3usize, 10.0..80.0f64).prop_map(
            |(columns, rows, wall_thickness_mm, corridor_mm, starts, zones, zone_radius_mm)| MazeSpec {
                columns,
                rows,
                cell_mm: wall_thickness_mm + corridor_mm,
                wall_thickness_mm,
                starts: starts.min(columns * rows - zones),
                zones,
                zone_radius_mm,
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn generated_mazes_are_perfect_and_pass_the_world_checks(s in any_spec(), seed in any::<u64>()) {
            let w = perfect_maze(&s, seed).expect("valid spec");
            assert_perfect(&w, &s);
            let text = yaks_style::write(&w);
            let back = yaks_style::parse("maze.world", &text).map_err(|d| TestCaseError::fail(d.to_string()))?;
            prop_assert_eq!(back, w);
        }
    }
}
