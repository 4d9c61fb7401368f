//! Coverage: how much of the space the robot could reach its path came near.
//!
//! The arena is cut into square cells of `cell_mm`. A cell is *free* when the robot's centre
//! may stand at the cell's centre: the clearance there is at least the body radius (the
//! simulator's own test, [`is_free`](crate::sim::collision::is_free)). The cells the robot
//! can *reach* from a start are the free cells 4-connected to the start's cell: a maze's
//! closed-off pockets and the inside of obstacles do not count against it. A cell is
//! *covered* when its centre came within the coverage radius of the robot's centre at some
//! step.
//!
//! Grid cells approximate areas to within a cell along every border, so a 10 mm grid is
//! good to a few per cent for corridors of a body width or more.

use parry2d::math::Vector;

use crate::math;
use crate::sim::Scene;

/// The arena's cells and which of them the robot's centre may occupy.
#[derive(Debug, Clone)]
pub struct FreeGrid {
    cell_mm: f64,
    cols: usize,
    rows: usize,
    free: Vec<bool>,
    free_count: usize,
}

/// Most cells a grid may have (a 10 mm grid over 20 x 20 m); finer grids are refused.
pub const MAX_CELLS: usize = 4_000_000;

impl FreeGrid {
    /// The grid of `cell_mm` cells over the arena of `scene`, free where a body of
    /// `radius_mm` fits with its centre at the cell's centre. Cells along the top and right
    /// borders may stick out of the arena; their centres outside it are not free. `cell_mm`
    /// must be positive and the scene's reach at least `radius_mm` (the simulator's scenes
    /// are: their reach is the radius plus the sensor range); the caller checks
    /// [`FreeGrid::cells_for`] against [`MAX_CELLS`] first.
    pub fn new(scene: &Scene, radius_mm: f32, cell_mm: f64) -> Self {
        let (cols, rows) = Self::cells_for(scene, cell_mm);
        let mut free = Vec::with_capacity(cols * rows);
        for row in 0..rows {
            for col in 0..cols {
                let (x, y) = ((col as f64 + 0.5) * cell_mm, (row as f64 + 0.5) * cell_mm);
                free.push(scene.clearance_mm(Vector::new(x as f32, y as f32)) >= radius_mm);
            }
        }
        let free_count = free.iter().filter(|&&f| f).count();
        Self { cell_mm, cols, rows, free, free_count }
    }

    /// How many columns and rows a grid of `cell_mm` cells over the arena of `scene` has.
    pub fn cells_for(scene: &Scene, cell_mm: f64) -> (usize, usize) {
        let (w, h) = scene.size_mm();
        let n = |len: f32| ((f64::from(len) / cell_mm).ceil() as usize).max(1);
        (n(w), n(h))
    }

    /// Cell size, mm.
    pub fn cell_mm(&self) -> f64 {
        self.cell_mm
    }

    /// Columns (along x) and rows (along y).
    pub fn size(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.free_count
    }

    /// Whether cell `index` (row-major from the bottom-left) is free.
    pub fn is_free(&self, index: usize) -> bool {
        self.free[index]
    }

    /// The cell holding the point (`x_mm`, `y_mm`); points outside the grid go to the
    /// nearest border cell.
    pub fn cell_of(&self, x_mm: f64, y_mm: f64) -> usize {
        // Float-to-int casts saturate: negative coordinates give cell 0.
        let col = ((x_mm / self.cell_mm) as usize).min(self.cols - 1);
        let row = ((y_mm / self.cell_mm) as usize).min(self.rows - 1);
        row * self.cols + col
    }

    /// Centre of cell `index`, mm.
    pub fn centre_of(&self, index: usize) -> (f64, f64) {
        let (col, row) = (index % self.cols, index / self.cols);
        ((col as f64 + 0.5) * self.cell_mm, (row as f64 + 0.5) * self.cell_mm)
    }

    /// The free cells 4-connected to the cell of (`x_mm`, `y_mm`); when that cell is not
    /// free (a start closer to a wall than half a cell), the fill starts from the free cell
    /// whose centre is nearest. `None` when no cell is free.
    pub fn reachable_from(&self, x_mm: f64, y_mm: f64) -> Option<Reachable> {
        let mut seed = self.cell_of(x_mm, y_mm);
        if !self.free[seed] {
            let d2 = |i: usize| {
                let (cx, cy) = self.centre_of(i);
                (cx - x_mm).powi(2) + (cy - y_mm).powi(2)
            };
            seed = (0..self.free.len()).filter(|&i| self.free[i]).min_by(|&a, &b| d2(a).total_cmp(&d2(b)))?;
        }
        let mut cells = vec![false; self.free.len()];
        let mut stack = vec![seed];
        cells[seed] = true;
        let mut count = 1;
        while let Some(i) = stack.pop() {
            let (col, row) = (i % self.cols, i / self.cols);
            let neighbours = [
                (col > 0).then(|| i - 1),
                (col + 1 < self.cols).then(|| i + 1),
                (row > 0).then(|| i - self.cols),
                (row + 1 < self.rows).then(|| i + self.cols),
            ];
            for n in neighbours.into_iter().flatten() {
                if self.free[n] && !cells[n] {
                    cells[n] = true;
                    count += 1;
                    stack.push(n);
                }
            }
        }
        Some(Reachable { cells, count })
    }
}

/// The cells reachable from one start: computed once per start, shared by its trials.
#[derive(Debug, Clone)]
pub struct Reachable {
    cells: Vec<bool>,
    count: usize,
}

impl Reachable {
    /// Number of reachable cells (at least 1).
    pub fn count(&self) -> usize {
        self.count
    }

    /// Whether cell `index` is reachable.
    pub fn contains(&self, index: usize) -> bool {
        self.cells[index]
    }

    /// The cells reachable from any of `sets` (of one grid): a team's space, its robots
    /// starting in pockets of their own or not. `None` for no sets.
    pub fn union<'r>(sets: impl IntoIterator<Item = &'r Reachable>) -> Option<Reachable> {
        let mut sets = sets.into_iter();
        let mut cells = sets.next()?.cells.clone();
        for set in sets {
            cells.iter_mut().zip(&set.cells).for_each(|(c, &r)| *c |= r);
        }
        let count = cells.iter().filter(|&&c| c).count();
        Some(Reachable { cells, count })
    }
}

/// The cells one path has covered, counted against one start's reachable set.
#[derive(Debug, Clone)]
pub struct Coverage<'a> {
    grid: &'a FreeGrid,
    reachable: &'a Reachable,
    radius_mm: f64,
    covered: Vec<bool>,
    covered_reachable: usize,
    last: Option<(f64, f64)>,
}

impl<'a> Coverage<'a> {
    /// Nothing covered yet; cells within `radius_mm` of a path point count as covered.
    pub fn new(grid: &'a FreeGrid, reachable: &'a Reachable, radius_mm: f64) -> Self {
        Self { grid, reachable, radius_mm, covered: vec![false; grid.free.len()], covered_reachable: 0, last: None }
    }

    /// Add the next point of the path, mm. When it is more than a cell from the previous
    /// point, points along the straight line between them are added too, so a fast robot
    /// leaves no gaps (a step's arc is that close to its chord at the Khepera's speeds).
    pub fn add_point(&mut self, x_mm: f64, y_mm: f64) {
        let from = self.last.replace((x_mm, y_mm));
        self.add_move(from, x_mm, y_mm);
    }

    /// Add a move of one of several paths (a team's) that share this coverage: from its
    /// previous point `from` (`None` for its first) to (`x_mm`, `y_mm`), filled in as
    /// [`Coverage::add_point`] fills a gap. Leaves [`Coverage::add_point`]'s own path alone.
    pub fn add_move(&mut self, from: Option<(f64, f64)>, x_mm: f64, y_mm: f64) {
        if let Some((px, py)) = from {
            let gap = math::hypot(x_mm - px, y_mm - py);
            let pieces = (gap / self.grid.cell_mm).ceil() as usize;
            for k in 1..pieces {
                let f = k as f64 / pieces as f64;
                self.mark(px + (x_mm - px) * f, py + (y_mm - py) * f);
            }
        }
        self.mark(x_mm, y_mm);
    }

    fn mark(&mut self, x_mm: f64, y_mm: f64) {
        let g = self.grid;
        let r = self.radius_mm;
        let r2 = r * r;
        let span = |lo: f64, hi: f64, n: usize| {
            // Cells whose centre (k + 0.5) * cell lies in [lo, hi].
            let first = ((lo / g.cell_mm - 0.5).ceil().max(0.0)) as usize;
            let last = (hi / g.cell_mm - 0.5).floor();
            if last < 0.0 { (1, 0) } else { (first, (last as usize).min(n - 1)) }
        };
        let (r0, r1) = span(y_mm - r, y_mm + r, g.rows);
        let (c0, c1) = span(x_mm - r, x_mm + r, g.cols);
        for row in r0..=r1 {
            let dy = (row as f64 + 0.5) * g.cell_mm - y_mm;
            for col in c0..=c1 {
                let dx = (col as f64 + 0.5) * g.cell_mm - x_mm;
                let i = row * g.cols + col;
                if dx * dx + dy * dy <= r2 && !self.covered[i] {
                    self.covered[i] = true;
                    self.covered_reachable += usize::from(self.reachable.contains(i));
                }
            }
        }
    }

    /// Covered reachable cells.
    pub fn covered_count(&self) -> usize {
        self.covered_reachable
    }

    /// Reachable cells: the share's denominator.
    pub fn reachable_count(&self) -> usize {
        self.reachable.count
    }

    /// Covered reachable cells / reachable cells, in [0, 1].
    pub fn share(&self) -> f64 {
        self.covered_reachable as f64 / self.reachable.count.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Point, Wall, World};

    const R: f32 = 35.0;

    #[test]
    fn a_straight_path_covers_its_band() {
        let scene = Scene::new(&World::empty(1000.0, 600.0), 85.0);
        let grid = FreeGrid::new(&scene, R, 10.0);
        // Centres 35..965 x 35..565: 94 x 54 cells.
        assert_eq!(grid.free_count(), 94 * 54);
        let reach = grid.reachable_from(500.0, 300.0).expect("free");
        assert_eq!(reach.count(), grid.free_count());
        let mut cov = Coverage::new(&grid, &reach, 70.0);
        // 600 mm in 8 mm steps, like a robot at full speed, then one 50 mm jump (interpolated).
        let mut x = 200.0;
        while x < 750.0 {
            cov.add_point(x, 300.0);
            x += 8.0;
        }
        cov.add_point(800.0, 300.0);
        // A 140 mm band 600 mm long with two half-disc ends, in 100 mm² cells.
        let band_cells = (2.0 * 70.0 * 600.0 + std::f64::consts::PI * 70.0 * 70.0) / 100.0;
        let expected = band_cells / reach.count() as f64;
        assert!((cov.share() / expected - 1.0).abs() < 0.02, "{} vs {expected}", cov.share());
    }

    #[test]
    fn paths_sharing_a_coverage_are_filled_in_each_along_itself() {
        let scene = Scene::new(&World::empty(1000.0, 600.0), 85.0);
        let grid = FreeGrid::new(&scene, R, 10.0);
        let reach = grid.reachable_from(500.0, 300.0).expect("free");
        let mut two = Coverage::new(&grid, &reach, 20.0);
        // Two robots standing still 600 mm apart, one step each after the other.
        for _ in 0..2 {
            two.add_move(Some((200.0, 300.0)), 200.0, 300.0);
            two.add_move(Some((800.0, 300.0)), 800.0, 300.0);
        }
        let mut one = Coverage::new(&grid, &reach, 20.0);
        one.add_move(None, 200.0, 300.0);
        // Two discs of radius 20 mm, not the band between them that one path would fill.
        assert_eq!(two.covered_count(), 2 * one.covered_count());
        let mut joined = Coverage::new(&grid, &reach, 20.0);
        joined.add_point(200.0, 300.0);
        joined.add_point(800.0, 300.0);
        assert!(joined.covered_count() > 10 * one.covered_count());
    }

    #[test]
    fn the_flood_fill_stays_on_its_side_of_a_wall() {
        let mut w = World::empty(1000.0, 600.0);
        // A wall across the arena at x = 400 (395..405): the left part is 395 mm wide.
        w.walls.push(Wall { a: Point::new(400.0, 0.0), b: Point::new(400.0, 600.0), thickness_mm: 10.0 });
        let scene = Scene::new(&w, 85.0);
        let grid = FreeGrid::new(&scene, R, 10.0);
        let left = grid.reachable_from(100.0, 300.0).expect("free");
        let right = grid.reachable_from(700.0, 300.0).expect("free");
        // Left: centres 35..355 (33 columns); right: 445..965 (53 columns); 54 rows each.
        assert_eq!(left.count(), 33 * 54);
        assert_eq!(right.count(), 53 * 54);
        assert_eq!(left.count() + right.count(), grid.free_count());
        for i in 0..grid.free.len() {
            assert!(!(left.contains(i) && right.contains(i)));
            if left.contains(i) {
                assert!(grid.centre_of(i).0 < 400.0);
            }
        }
        // A path on the left never counts a cell on the right.
        let mut cov = Coverage::new(&grid, &right, 70.0);
        cov.add_point(360.0, 300.0);
        assert_eq!(cov.covered_count(), 0);
    }

    #[test]
    fn a_start_too_near_a_wall_fills_from_the_nearest_free_cell() {
        let scene = Scene::new(&World::empty(300.0, 300.0), 85.0);
        // 50 mm cells centred at 25, 75, ..., 275: free where the centre is 75..225, 4 x 4.
        let grid = FreeGrid::new(&scene, R, 50.0);
        assert_eq!(grid.free_count(), 16);
        // (40, 150) lies in a border cell (centre x 25, not free): fill from its neighbour.
        assert!(!grid.is_free(grid.cell_of(40.0, 150.0)));
        let reach = grid.reachable_from(40.0, 150.0).expect("free");
        assert_eq!(reach.count(), 16);
        // An arena too small for the body has no free cell at all.
        let tiny = FreeGrid::new(&Scene::new(&World::empty(60.0, 60.0), 85.0), R, 10.0);
        assert!(tiny.reachable_from(30.0, 30.0).is_none());
    }
}
