//! The world's obstacles as parry2d shapes, with a uniform grid of the shapes near each cell
//! so that a step only looks at the few obstacles within reach of the robot.
//!
//! Units: millimetres, f32, world frame (x right, y up). The outer walls are four solid
//! slabs just outside the arena, so every obstacle is a convex solid: a ray from outside
//! hits its surface, and a point's distance is its distance to the surface.

use parry2d::math::{Pose, Vector};
use parry2d::query::Ray;
use parry2d::shape::{Ball, Cuboid};

use crate::world::{World, geometry::wall_as_box};

pub mod pixels;
pub mod ray_grid;

use pixels::Pixels;
use ray_grid::RayGrid;

/// A cell of the scene's grid that lists more obstacles than this is crowded: the scene then
/// builds its [`Pixels`] (a KSim bitmap's boxes) or else a [`RayGrid`] too, and a sensor read
/// there casts its rays through the pixels or walks them through the grid.
pub const CROWDED: usize = 32;

/// Thickness of the slabs that stand for the outer walls, mm (anything large will do).
const OUTER_SLAB_MM: f32 = 1000.0;

/// Margin of the bounding-disc test in [`Scene::clearance_mm`], mm: far above f32 rounding at
/// arena coordinates (≈ 10⁻⁴ mm).
const CLEARANCE_MARGIN_MM: f32 = 0.05;

/// What an obstacle is in the world file, for sensor models that treat kinds differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleKind {
    /// One of the arena's four outer walls.
    OuterWall,
    /// A `wall` or a `box` (or a KSim bitmap box): flat surfaces.
    Flat,
    /// A `cylinder`: a round post.
    Round,
}

/// A parry2d shape.
#[derive(Debug, Clone, Copy)]
pub enum Shape {
    /// A rectangle, by half extents.
    Cuboid(Cuboid),
    /// A disc.
    Ball(Ball),
}

/// One obstacle: a parry2d shape at a pose, plus the same geometry unpacked for the hot
/// path (the step queries it tens of times; the unpacked form skips parry's general pose
/// machinery and is checked against parry in the tests).
#[derive(Debug, Clone, Copy)]
pub struct Obstacle {
    /// The shape, in its own frame.
    pub shape: Shape,
    /// Where the shape is in the world.
    pub pose: Pose,
    /// What it is.
    pub kind: ObstacleKind,
    center: Vector,
    /// The shape's x axis in the world (cos, sin of its rotation).
    axis: Vector,
    /// Half extents for a cuboid; (radius, radius) for a ball.
    half: Vector,
    round: bool,
    /// Radius of the smallest disc about `center` that holds the shape, mm.
    bound_mm: f32,
    /// [`Obstacle::x_axis_in_world`], worked out once.
    x_axis: (Vector, bool),
}

/// Where a ray met an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance from the ray's origin, mm.
    pub distance_mm: f32,
    /// Outward unit normal of the surface at the hit point.
    pub normal: Vector,
}

impl Obstacle {
    fn new(shape: Shape, pose: Pose, kind: ObstacleKind) -> Self {
        let (half, round) = match shape {
            Shape::Cuboid(c) => (c.half_extents, false),
            Shape::Ball(b) => (Vector::splat(b.radius), true),
        };
        let axis = pose.rotation * Vector::X;
        let bound_mm = if round { half.x } else { half.length() };
        let mut o =
            Self { shape, pose, kind, center: pose.translation, axis, half, round, bound_mm, x_axis: (axis, false) };
        // (1, 0) of the shape's frame in the world: (ax, −ay) of (ax, ay) = the world's x in
        // the shape's frame, computed as that turn computes it (the same bits).
        let x = o.to_local_dir(Vector::X);
        let world_x = Vector::new(x.x, -x.y);
        let world_frame = world_x.x.to_bits() == 1.0f32.to_bits() && world_x.y.to_bits() == (-0.0f32).to_bits();
        o.x_axis = (world_x, world_frame);
        o
    }

    /// The shape's x axis in the world, (cos, sin) of its rotation, as the world's x axis
    /// turned into the shape's frame gives it (mirrored), and whether it is (1, −0) bit for
    /// bit: a box not turned, whose frame is the world's. Worked out when the obstacle is
    /// made, for the IR read, which needs it of every obstacle near.
    #[inline]
    pub fn x_axis_in_world(&self) -> (Vector, bool) {
        self.x_axis
    }

    /// The shape's centre in the world, mm.
    #[inline]
    pub fn center(&self) -> Vector {
        self.center
    }

    /// Radius of the smallest disc about [`Obstacle::center`] that holds the shape, mm (the
    /// half diagonal of a box): a ray that passes farther from the centre misses the shape.
    #[inline]
    pub fn bounding_radius_mm(&self) -> f32 {
        self.bound_mm
    }

    /// For a box whose sides run along the world's axes (every KSim bitmap box), its half
    /// extents along x and y, mm: rays can be tested against it without turning them.
    #[inline]
    pub fn aligned_half(&self) -> Option<Vector> {
        let (ax, ay) = (self.axis.x, self.axis.y);
        if self.round {
            None
        } else if ay == 0.0 && ax.abs() == 1.0 {
            Some(self.half)
        } else if ax == 0.0 && ay.abs() == 1.0 {
            Some(Vector::new(self.half.y, self.half.x))
        } else {
            None
        }
    }

    /// A round post of `radius_mm` centred at `center`, as the world's cylinders are: what
    /// another robot's body is to a robot's sensors and body (a team in one world).
    pub fn disc(center: Vector, radius_mm: f32) -> Self {
        Self::new(Shape::Ball(Ball::new(radius_mm)), Pose::translation(center.x, center.y), ObstacleKind::Round)
    }

    /// `v` in the shape's frame.
    #[inline]
    fn local(&self, v: Vector) -> Vector {
        Vector::new(v.x * self.axis.x + v.y * self.axis.y, v.y * self.axis.x - v.x * self.axis.y)
    }

    /// `v` from the shape's frame to the world.
    #[inline]
    fn world(&self, v: Vector) -> Vector {
        Vector::new(v.x * self.axis.x - v.y * self.axis.y, v.x * self.axis.y + v.y * self.axis.x)
    }

    /// `p` (world) in the shape's own frame.
    #[inline]
    pub fn to_local_point(&self, p: Vector) -> Vector {
        self.local(p - self.center)
    }

    /// Direction `d` (world) in the shape's own frame.
    #[inline]
    pub fn to_local_dir(&self, d: Vector) -> Vector {
        self.local(d)
    }

    /// The first hit of `ray` (unit direction) within `max_mm`. A ray that starts inside the
    /// solid hits at distance 0.
    #[inline]
    pub fn cast_ray(&self, ray: &Ray, max_mm: f32) -> Option<RayHit> {
        let h = self.cast_local_ray(self.to_local_point(ray.origin), self.local(ray.dir), max_mm)?;
        Some(RayHit { distance_mm: h.distance_mm, normal: self.world(h.normal) })
    }

    /// [`Obstacle::cast_ray`] with the ray already in the shape's frame (origin `o`, unit
    /// direction `d`): the sensor model moves each sensor into an obstacle's frame once and
    /// casts all its rays there. The normal is in the shape's frame too; a ray that starts
    /// inside gets the normal −d.
    #[inline]
    pub fn cast_local_ray(&self, o: Vector, d: Vector, max_mm: f32) -> Option<RayHit> {
        if self.round {
            let r = self.half.x;
            let along = o.dot(d);
            let c = o.length_squared() - r * r;
            if c <= 0.0 {
                return Some(RayHit { distance_mm: 0.0, normal: -d });
            }
            let disc = along * along - c;
            if along >= 0.0 || disc < 0.0 {
                return None;
            }
            let t = -along - disc.sqrt();
            return (t <= max_mm).then(|| RayHit { distance_mm: t, normal: (o + d * t) / r });
        }
        let (mut t_in, mut t_out, mut normal) = (f32::NEG_INFINITY, f32::INFINITY, Vector::ZERO);
        for (oa, da, ha, unit) in [(o.x, d.x, self.half.x, Vector::X), (o.y, d.y, self.half.y, Vector::Y)] {
            if da == 0.0 {
                if oa.abs() > ha {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / da;
            let (t1, t2) = ((-ha - oa) * inv, (ha - oa) * inv);
            let (near, far) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
            if near > t_in {
                t_in = near;
                normal = if da > 0.0 { -unit } else { unit };
            }
            t_out = t_out.min(far);
        }
        if t_out < t_in.max(0.0) || t_in > max_mm {
            return None;
        }
        if t_in <= 0.0 {
            return Some(RayHit { distance_mm: 0.0, normal: -d });
        }
        Some(RayHit { distance_mm: t_in, normal })
    }

    /// Distance from `p` to the shape, mm; 0 inside.
    #[inline]
    pub fn distance_mm(&self, p: Vector) -> f32 {
        let d = p - self.center;
        if self.round {
            return (d.length() - self.half.x).max(0.0);
        }
        let q = self.local(d).abs() - self.half;
        q.max(Vector::ZERO).length()
    }

    /// The shape's axis-aligned bounding box in the world: (lowest corner, highest corner).
    pub fn bounds(&self) -> (Vector, Vector) {
        let extent = if self.round {
            self.half
        } else {
            let (c, s) = (self.axis.x.abs(), self.axis.y.abs());
            Vector::new(c * self.half.x + s * self.half.y, s * self.half.x + c * self.half.y)
        };
        (self.center - extent, self.center + extent)
    }

    /// The point of the shape nearest to `p` (`p` itself inside).
    #[inline]
    pub fn nearest_point(&self, p: Vector) -> Vector {
        let d = p - self.center;
        if self.round {
            let len = d.length();
            return if len <= self.half.x { p } else { self.center + d * (self.half.x / len) };
        }
        let l = self.local(d);
        self.center + self.world(l.clamp(-self.half, self.half))
    }
}

/// The obstacles of a world and a grid over the arena: each cell lists the obstacles within
/// `reach_mm` of any point of the cell.
#[derive(Debug, Clone)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
    width_mm: f32,
    height_mm: f32,
    reach_mm: f32,
    inv_cell_mm: f32,
    cols: usize,
    rows: usize,
    /// `cell_start[c]..cell_start[c + 1]` indexes `cell_items` for cell `c` (row-major).
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    /// The same for [`Scene::clearance_mm`]: of each cell's list, only the obstacles that can
    /// be the nearest to a point of the cell, nearest first, each with a lower bound on its
    /// distance from any point of the cell, mm (see [`nearest_lists`]).
    nearest_start: Vec<u32>,
    nearest_items: Vec<u32>,
    nearest_low_mm: Vec<f32>,
    /// The fine grid for walking rays, when some cell is [`CROWDED`] and the scene has no
    /// `pixels`.
    ray_grid: Option<RayGrid>,
    /// The obstacles as a bitmap, when some cell is [`CROWDED`] and they are all boxes on
    /// the 2 mm lattice.
    pixels: Option<Pixels>,
}

impl Scene {
    /// Build the scene of `world`. A query at a point may rely on seeing every obstacle within
    /// `reach_mm` of it (robot radius + sensor range is what the simulator asks for).
    ///
    /// A cell lists an obstacle when the obstacle lies within `reach_mm` plus half the cell's
    /// diagonal of the cell's centre. Each obstacle is tested only against the cells its
    /// bounding box (grown by that distance and a millimetre more) overlaps, so building takes time
    /// in proportion to the area the obstacles cover, not to obstacles times cells; the lists
    /// are those of testing every cell, in obstacle order.
    pub fn new(world: &World, reach_mm: f32) -> Self {
        let obstacles = obstacles_of(world);
        let (width_mm, height_mm) = (world.arena.width_mm as f32, world.arena.height_mm as f32);
        // Cells of about a third of the reach keep lists short without making the grid huge.
        let cell_mm = (reach_mm / 3.0).max(5.0);
        let cols = ((width_mm / cell_mm).ceil() as usize).max(1);
        let rows = ((height_mm / cell_mm).ceil() as usize).max(1);
        let half_diagonal = cell_mm * std::f32::consts::FRAC_1_SQRT_2;
        let within = reach_mm + half_diagonal;
        // (cell, obstacle) pairs, obstacle by obstacle: sorted by cell below, stably.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (i, o) in obstacles.iter().enumerate() {
            let (lo, hi) = o.bounds();
            // Cell index ranges, a millimetre wider than needed each way against rounding (f32
            // resolves micrometres at the largest coordinates the world limits allow).
            let span = |lo: f32, hi: f32, n: usize| {
                let first = ((lo - within - 1.0) / cell_mm).floor();
                let last = ((hi + within + 1.0) / cell_mm).floor();
                // Float-to-int casts saturate: a range wholly outside the grid is empty.
                let first = first.max(0.0) as usize;
                let last = if last < 0.0 { None } else { Some((last as usize).min(n - 1)) };
                last.filter(|&l| l >= first).map(|l| first..=l)
            };
            let (Some(col_range), Some(row_range)) = (span(lo.x, hi.x, cols), span(lo.y, hi.y, rows)) else {
                continue;
            };
            for row in row_range {
                for col in col_range.clone() {
                    let centre = Vector::new((col as f32 + 0.5) * cell_mm, (row as f32 + 0.5) * cell_mm);
                    if o.distance_mm(centre) <= within {
                        pairs.push(((row * cols + col) as u32, i as u32));
                    }
                }
            }
        }
        let mut cell_start = vec![0u32; cols * rows + 1];
        for &(c, _) in &pairs {
            cell_start[c as usize + 1] += 1;
        }
        for c in 0..cols * rows {
            cell_start[c + 1] += cell_start[c];
        }
        let mut next: Vec<u32> = cell_start[..cols * rows].to_vec();
        let mut cell_items = vec![0u32; pairs.len()];
        for (c, i) in pairs {
            let at = &mut next[c as usize];
            cell_items[*at as usize] = i;
            *at += 1;
        }
        let inv_cell_mm = 1.0 / cell_mm;
        let (nearest_start, nearest_items, nearest_low_mm) =
            nearest_lists(&obstacles, (&cell_start, &cell_items), cols, cell_mm, reach_mm + 2.0 * half_diagonal);
        let crowded = cell_start.windows(2).any(|w| (w[1] - w[0]) as usize > CROWDED);
        let mut scene = Self {
            obstacles,
            width_mm,
            height_mm,
            reach_mm,
            inv_cell_mm,
            cols,
            rows,
            cell_start,
            cell_items,
            nearest_start,
            nearest_items,
            nearest_low_mm,
            ray_grid: None,
            pixels: None,
        };
        if crowded {
            let (lo, hi) = scene.ray_bounds(pixels::PIXEL_MM);
            scene.pixels = Pixels::new(&scene.obstacles, lo, hi);
            if scene.pixels.is_none() {
                scene.build_ray_grid();
            }
        }
        scene
    }

    /// The region where the rays of a robot inside the arena lie: they start within the
    /// body's radius of its centre and run less than the reach, so a margin of the reach and
    /// two cells of side `cell_mm` holds them.
    fn ray_bounds(&self, cell_mm: f32) -> (Vector, Vector) {
        let pad = Vector::splat(self.reach_mm + 2.0 * cell_mm);
        (-pad, Vector::new(self.width_mm, self.height_mm) + pad)
    }

    /// Build the [`RayGrid`] (none for a world too large for one) over [`Scene::ray_bounds`].
    fn build_ray_grid(&mut self) {
        let (lo, hi) = self.ray_bounds(ray_grid::CELL_MM);
        self.ray_grid = RayGrid::new(&self.obstacles, lo, hi);
    }

    /// The scene of `world` with a [`RayGrid`] even if no cell is crowded, and no [`Pixels`],
    /// for tests.
    #[cfg(test)]
    pub(crate) fn with_ray_grid(world: &World, reach_mm: f32) -> Self {
        let mut scene = Self::new(world, reach_mm);
        scene.pixels = None;
        scene.build_ray_grid();
        scene
    }

    /// The scene of `world` with [`Pixels`] even if no cell is crowded (`None` if its
    /// obstacles are not all boxes on the lattice), for tests.
    #[cfg(test)]
    pub(crate) fn with_pixels(world: &World, reach_mm: f32) -> Option<Self> {
        let mut scene = Self::new(world, reach_mm);
        let (lo, hi) = scene.ray_bounds(pixels::PIXEL_MM);
        scene.pixels = Some(Pixels::new(&scene.obstacles, lo, hi)?);
        Some(scene)
    }

    /// The scene's obstacles as a bitmap, built when some cell of the scene's grid is
    /// [`CROWDED`] and every obstacle is a box on the 2 mm lattice (a KSim world).
    pub fn pixels(&self) -> Option<&Pixels> {
        self.pixels.as_ref()
    }

    /// The fine grid for walking rays, built when some cell of the scene's grid is
    /// [`CROWDED`], the scene has no [`Scene::pixels`], and the world is not too large for
    /// one (see [`RayGrid::new`]).
    pub fn ray_grid(&self) -> Option<&RayGrid> {
        self.ray_grid.as_ref()
    }

    /// The grid's size: (cells, entries over all the cells' lists). Its memory is at most
    /// 12 bytes for each (the lists and their shorter copies for [`Scene::clearance_mm`], with
    /// a bound each),
    /// which the [world limits](crate::world::limits) keep bounded.
    pub fn grid_len(&self) -> (usize, usize) {
        (self.cols * self.rows, self.cell_items.len())
    }

    /// All obstacles, outer walls first.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The distance up to which [`Scene::near`] is complete, mm.
    pub fn reach_mm(&self) -> f32 {
        self.reach_mm
    }

    /// Arena size, mm.
    pub fn size_mm(&self) -> (f32, f32) {
        (self.width_mm, self.height_mm)
    }

    /// Indices of the obstacles that may lie within the reach of `p`: a superset of those that
    /// do. Points outside the arena use the nearest border cell.
    #[inline]
    pub fn near(&self, p: Vector) -> &[u32] {
        let col = cell_of(p.x * self.inv_cell_mm, self.cols);
        let row = cell_of(p.y * self.inv_cell_mm, self.rows);
        let c = row * self.cols + col;
        &self.cell_items[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    /// Distance from `p` to the nearest obstacle within reach, mm (`reach_mm` if none is).
    ///
    /// An obstacle whose bounding disc lies farther than the nearest found so far (by a
    /// margin far above f32 rounding) is not measured, nor, inside the grid, are those of the
    /// cell's list after the first that is certainly farther (the list is sorted by a lower
    /// bound on the distance): their distance could not be smaller, and the minimum, whatever
    /// the order, is the same number.
    pub fn clearance_mm(&self, p: Vector) -> f32 {
        let mut best = self.reach_mm;
        // With pixels, the nearest obstacle is nearer than their upper bound: starting there
        // prunes all but the few nearest, and the minimum is the same number.
        if let Some((lo_mm, hi_mm)) = self.pixels.as_ref().and_then(|px| px.distance_bounds_mm(p)) {
            if lo_mm > self.reach_mm + CLEARANCE_MARGIN_MM {
                return self.reach_mm;
            }
            best = best.min(hi_mm + CLEARANCE_MARGIN_MM);
        }
        let measure = |best: f32, i: u32| {
            let o = &self.obstacles[i as usize];
            let beyond = best + o.bound_mm + CLEARANCE_MARGIN_MM;
            if (o.center - p).length_squared() < beyond * beyond { best.min(o.distance_mm(p)) } else { best }
        };
        // Outside the grid, the border cell's whole list (the short one holds for the points
        // of the cell only).
        let Some(c) = self.cell_inside(p) else {
            return self.near(p).iter().fold(best, |best, &i| measure(best, i));
        };
        let (from, to) = (self.nearest_start[c] as usize, self.nearest_start[c + 1] as usize);
        for (&i, &low_mm) in self.nearest_items[from..to].iter().zip(&self.nearest_low_mm[from..to]) {
            if low_mm > best {
                break;
            }
            best = measure(best, i);
        }
        best
    }

    /// The cell of `p` when it lies inside the grid.
    #[inline]
    fn cell_inside(&self, p: Vector) -> Option<usize> {
        let (x, y) = (p.x * self.inv_cell_mm, p.y * self.inv_cell_mm);
        (x >= 0.0 && y >= 0.0 && x < self.cols as f32 && y < self.rows as f32)
            .then(|| cell_of(y, self.rows) * self.cols + cell_of(x, self.cols))
    }

    /// The nearest hit of a ray (unit direction, origin within reach of the grid) within
    /// `max_mm`, which must not exceed the reach.
    pub fn cast_ray(&self, ray: &Ray, max_mm: f32) -> Option<RayHit> {
        let mut best: Option<RayHit> = None;
        for &i in self.near(ray.origin) {
            let limit = best.map_or(max_mm, |b| b.distance_mm);
            if let Some(h) = self.obstacles[i as usize].cast_ray(ray, limit)
                && best.is_none_or(|b| h.distance_mm < b.distance_mm)
            {
                best = Some(h);
            }
        }
        best
    }
}

/// Of each cell's list (`lists`: starts and items, as [`Scene`] holds them, `cols` cells a
/// row of side `cell_mm`), the obstacles that can be the nearest to a point of the cell,
/// nearest the cell's centre first: with `n` the distance from the cell's centre to the
/// nearest obstacle of its list, every point `p` of the cell (within half a diagonal `h` of
/// the centre) has an obstacle within `n + h`, so its nearest lies within `n + 2h` of the
/// centre (with a margin far above f32 rounding). Once `n + 2h` reaches `all_mm` (the reach
/// plus a diagonal, past which no point of the cell looks), the whole list is kept. With each
/// obstacle, a lower bound on its distance from any point of the cell: its distance from the
/// centre less `h` and the margin (a distance changes by no more than the point moves).
fn nearest_lists(
    obstacles: &[Obstacle],
    lists: (&[u32], &[u32]),
    cols: usize,
    cell_mm: f32,
    all_mm: f32,
) -> (Vec<u32>, Vec<u32>, Vec<f32>) {
    let (cell_start, cell_items) = lists;
    let diagonal = cell_mm * std::f32::consts::SQRT_2;
    let mut start = Vec::with_capacity(cell_start.len());
    let (mut items, mut lows) = (Vec::new(), Vec::new());
    start.push(0);
    for (c, w) in cell_start.windows(2).enumerate() {
        let list = &cell_items[w[0] as usize..w[1] as usize];
        let centre = Vector::new(((c % cols) as f32 + 0.5) * cell_mm, ((c / cols) as f32 + 0.5) * cell_mm);
        let mut near: Vec<(f32, u32)> = list.iter().map(|&i| (obstacles[i as usize].distance_mm(centre), i)).collect();
        let keep = near.iter().map(|n| n.0).fold(f32::INFINITY, f32::min) + diagonal + CLEARANCE_MARGIN_MM;
        near.retain(|n| keep >= all_mm || n.0 <= keep);
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (distance_mm, i) in near {
            items.push(i);
            lows.push(distance_mm - 0.5 * diagonal - CLEARANCE_MARGIN_MM);
        }
        start.push(items.len() as u32);
    }
    (start, items, lows)
}

/// The cell of a coordinate `v` (in cells) along an axis of `n` cells: float-to-int casts
/// saturate, so a negative coordinate (or NaN) gives cell 0 and one beyond the grid its last.
/// Through `i32`, a conversion of one instruction (to `usize` it takes a dozen); a grid has far
/// fewer than 2³¹ cells a side.
#[inline(always)]
fn cell_of(v: f32, n: usize) -> usize {
    ((v as i32).max(0) as usize).min(n - 1)
}

fn obstacles_of(world: &World) -> Vec<Obstacle> {
    let (w, h) = (world.arena.width_mm as f32, world.arena.height_mm as f32);
    let s = OUTER_SLAB_MM;
    let slab = |cx: f32, cy: f32, hw: f32, hh: f32| {
        Obstacle::new(
            Shape::Cuboid(Cuboid::new(Vector::new(hw, hh))),
            Pose::translation(cx, cy),
            ObstacleKind::OuterWall,
        )
    };
    let mut out = vec![
        slab(-s / 2.0, h / 2.0, s / 2.0, h / 2.0 + s),
        slab(w + s / 2.0, h / 2.0, s / 2.0, h / 2.0 + s),
        slab(w / 2.0, -s / 2.0, w / 2.0 + s, s / 2.0),
        slab(w / 2.0, h + s / 2.0, w / 2.0 + s, s / 2.0),
    ];
    let boxes = world
        .walls
        .iter()
        .map(|wall| wall_as_box(wall.a, wall.b, wall.thickness_mm))
        .chain(world.boxes.iter().copied());
    for b in boxes {
        out.push(Obstacle::new(
            Shape::Cuboid(Cuboid::new(Vector::new(b.width_mm as f32 / 2.0, b.height_mm as f32 / 2.0))),
            Pose::new(Vector::new(b.center.x_mm as f32, b.center.y_mm as f32), b.angle_deg.to_radians() as f32),
            ObstacleKind::Flat,
        ));
    }
    for c in &world.cylinders {
        out.push(Obstacle::new(
            Shape::Ball(Ball::new(c.radius_mm as f32)),
            Pose::translation(c.center.x_mm as f32, c.center.y_mm as f32),
            ObstacleKind::Round,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Cylinder, Point, Wall};

    fn world() -> World {
        let mut w = World::empty(1000.0, 500.0);
        w.walls.push(Wall { a: Point::new(500.0, 0.0), b: Point::new(500.0, 300.0), thickness_mm: 10.0 });
        w.cylinders.push(Cylinder { center: Point::new(800.0, 250.0), radius_mm: 20.0 });
        w
    }

    #[test]
    fn rays_hit_walls_posts_and_the_outer_wall() {
        let s = Scene::new(&world(), 100.0);
        let east = Vector::new(1.0, 0.0);
        let h = s.cast_ray(&Ray::new(Vector::new(450.0, 100.0), east), 100.0).expect("wall");
        assert!((h.distance_mm - 45.0).abs() < 1e-3 && (h.normal - Vector::new(-1.0, 0.0)).length() < 1e-5);
        let h = s.cast_ray(&Ray::new(Vector::new(750.0, 250.0), east), 100.0).expect("post");
        assert!((h.distance_mm - 30.0).abs() < 1e-3);
        let h = s.cast_ray(&Ray::new(Vector::new(950.0, 100.0), east), 100.0).expect("outer wall");
        assert!((h.distance_mm - 50.0).abs() < 1e-3);
        assert!(s.cast_ray(&Ray::new(Vector::new(300.0, 250.0), east), 100.0).is_none());
    }

    #[test]
    fn hot_path_geometry_agrees_with_parry() {
        use parry2d::query::{PointQuery, RayCast};
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let shapes = [
            Obstacle::new(
                Shape::Cuboid(Cuboid::new(Vector::new(40.0, 10.0))),
                Pose::new(Vector::new(5.0, -3.0), 0.7),
                ObstacleKind::Flat,
            ),
            Obstacle::new(
                Shape::Cuboid(Cuboid::new(Vector::new(5.0, 25.0))),
                Pose::translation(0.0, 0.0),
                ObstacleKind::Flat,
            ),
            Obstacle::new(Shape::Ball(Ball::new(12.0)), Pose::translation(-4.0, 9.0), ObstacleKind::Round),
        ];
        for _ in 0..20_000 {
            let o = &shapes[rng.random_range(0..shapes.len())];
            let p = Vector::new(rng.random_range(-80.0..80.0), rng.random_range(-80.0..80.0));
            let a: f32 = rng.random_range(-3.2..3.2);
            let ray = Ray::new(p, Vector::new(crate::math::cos_f32(a), crate::math::sin_f32(a)));
            let (theirs, their_d) = match &o.shape {
                Shape::Cuboid(c) => {
                    (c.cast_ray_and_get_normal(&o.pose, &ray, 60.0, true), c.distance_to_point(&o.pose, p, true))
                }
                Shape::Ball(b) => {
                    (b.cast_ray_and_get_normal(&o.pose, &ray, 60.0, true), b.distance_to_point(&o.pose, p, true))
                }
            };
            let ours = o.cast_ray(&ray, 60.0);
            assert!((o.distance_mm(p) - their_d).abs() < 1e-3, "distance at {p:?}");
            match (ours, theirs) {
                (None, None) => {}
                (Some(h), Some(t)) => {
                    assert!((h.distance_mm - t.time_of_impact).abs() < 1e-3, "{h:?} vs {t:?}");
                    if h.distance_mm > 1e-3 {
                        assert!((h.normal - t.normal).length() < 1e-3, "{h:?} vs {t:?}");
                    }
                }
                (a, b) => {
                    // Only grazing rays (at a corner or tangent) may disagree.
                    let t = a.map(|h| h.distance_mm).or(b.map(|h| h.time_of_impact)).unwrap_or(0.0);
                    let q = ray.point_at(t);
                    assert!(o.distance_mm(q) < 1e-2, "{a:?} vs {b:?} for {ray:?}");
                }
            }
        }
    }

    /// The lists of testing every obstacle against every cell, as the scene was first built.
    fn every_cell_against_every_obstacle(s: &Scene) -> (Vec<u32>, Vec<u32>) {
        let cell_mm = 1.0 / s.inv_cell_mm;
        let within = s.reach_mm + cell_mm * std::f32::consts::FRAC_1_SQRT_2;
        let (mut start, mut items) = (Vec::new(), Vec::new());
        for row in 0..s.rows {
            for col in 0..s.cols {
                start.push(items.len() as u32);
                let centre = Vector::new((col as f32 + 0.5) * cell_mm, (row as f32 + 0.5) * cell_mm);
                for (i, o) in s.obstacles.iter().enumerate() {
                    if o.distance_mm(centre) <= within {
                        items.push(i as u32);
                    }
                }
            }
        }
        start.push(items.len() as u32);
        (start, items)
    }

    #[test]
    fn the_grid_is_the_one_of_testing_every_cell() {
        use crate::world::BoxObstacle;
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for case in 0..40 {
            // Now and then an arena as large as the world limits allow, for f32 rounding far out.
            let side = if case % 8 == 0 { 20_000.0 } else { 1500.0 };
            let (w, h) = (rng.random_range(1.0..side), rng.random_range(1.0..side));
            let mut world = World::empty(w, h);
            let coord = |rng: &mut rand_pcg::Pcg64Mcg, side: f64| rng.random_range(-side..2.0 * side);
            for _ in 0..rng.random_range(0..30) {
                let center = Point::new(coord(&mut rng, w), coord(&mut rng, h));
                match rng.random_range(0..3) {
                    0 => world.walls.push(Wall {
                        a: center,
                        b: Point::new(coord(&mut rng, w), coord(&mut rng, h)),
                        thickness_mm: rng.random_range(0.01..50.0),
                    }),
                    1 => world.boxes.push(BoxObstacle {
                        center,
                        width_mm: rng.random_range(0.01..800.0),
                        height_mm: rng.random_range(0.01..800.0),
                        angle_deg: rng.random_range(-720.0..720.0),
                    }),
                    _ => world.cylinders.push(Cylinder { center, radius_mm: rng.random_range(0.01..300.0) }),
                }
            }
            let reach = [62.5, 85.0, 10.0, 200.0][case % 4];
            let s = Scene::new(&world, reach);
            assert_eq!(
                (s.cell_start.clone(), s.cell_items.clone()),
                every_cell_against_every_obstacle(&s),
                "case {case}"
            );
        }
    }

    #[test]
    fn clearance_is_the_nearest_of_every_listed_obstacle() {
        // Skipping the obstacles whose bounding disc is farther than the nearest so far must
        // give the very number of measuring them all.
        use crate::world::BoxObstacle;
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let mut w = World::empty(500.0, 500.0);
        for _ in 0..300 {
            let center = Point::new(rng.random_range(0.0..500.0), rng.random_range(0.0..500.0));
            if rng.random_range(0..3) == 0 {
                w.cylinders.push(Cylinder { center, radius_mm: rng.random_range(0.5..10.0) });
            } else {
                let (width_mm, height_mm) = (rng.random_range(1.0..40.0), rng.random_range(1.0..40.0));
                w.boxes.push(BoxObstacle { center, width_mm, height_mm, angle_deg: rng.random_range(-90.0..90.0) });
            }
        }
        let s = Scene::new(&w, 155.0);
        for _ in 0..20_000 {
            let p = Vector::new(rng.random_range(-20.0..520.0), rng.random_range(-20.0..520.0));
            let all = s.near(p).iter().map(|&i| s.obstacles[i as usize].distance_mm(p)).fold(s.reach_mm, f32::min);
            assert_eq!(s.clearance_mm(p).to_bits(), all.to_bits(), "at {p:?}");
        }
    }

    #[test]
    fn clearance_matches_the_exact_world_geometry() {
        let w = world();
        let s = Scene::new(&w, 100.0);
        for (x, y) in [(450.0, 100.0), (505.0, 350.0), (760.0, 250.0), (30.0, 470.0), (250.0, 250.0)] {
            let exact = crate::world::geometry::clearance_mm(&w, Point::new(x, y)).min(100.0) as f32;
            assert!((s.clearance_mm(Vector::new(x as f32, y as f32)) - exact).abs() < 1e-3, "at ({x}, {y})");
        }
    }
}
