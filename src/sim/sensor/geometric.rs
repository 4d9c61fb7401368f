//! The geometric IR model: rays over each sensor's emission cone against the scene, mapped
//! to a 10-bit reading by a response curve fitted to a real Khepera.
//!
//! Each sensor casts [`RAYS`] rays spread evenly over ±[`CONE_HALF_ANGLE_DEG`] about its
//! axis. A ray that meets an obstacle at distance `d` (mm, from the sensor on the body's
//! edge) with incidence cosine `cos θ` brings back
//!
//! ```text
//! s = w · cos θ · A · (1 / (max(d, 1) + d₀)² − 1 / (range + d₀)²)        (d < range, else 0)
//! ```
//!
//! the inverse-square fall-off of reflected light with Lambert's cosine, tapered so a ray
//! leaving the range brings back exactly 0 (no jump). The offset `d₀` places the light's
//! apparent source behind the sensor's window (0 for the Khepera I fit, about 9.6 mm for
//! the Khepera II's, whose response falls off more slowly than `1/d²`). The weights `w` are a Gaussian lobe
//! over the cone (`exp(−½ (α/σ)²)`, normalised to sum 1). A sensor reads
//! `max(Σ s − B, 0)`: the threshold `B` is why the real sensor drops to its noise floor a few
//! centimetres out where `1/d²` alone would not. Noise ([`IrNoise`]) is applied to that, and
//! the result is clipped to 0..=1023 (the 10-bit ceiling: the real sensor saturates within
//! about 15 mm of a wall).
//!
//! Only the nearest hit of each ray counts (obstacles occlude). Obstacles of every kind use
//! the same curve: the scene has no colours or materials.
//!
//! A read holds its 40 rays as a structure of arrays (`soa`) and folds each obstacle within
//! reach into all of them at once, a slab test for a box and a quadratic for a disc, with no
//! branch per ray, so that the compiler vectorises it; `simd` compiles the read once per
//! instruction set and picks one at run time ([`SimdLevel`], `YAKS_SIMD`). Every level gives
//! the same readings, bit for bit; they stay within 1 raw of plain ray casts through
//! [`Scene::cast_ray`] (the tests' reference, `oracle`).

use parry2d::math::Vector;
use rand::Rng;

use super::{SensorModel, SensorUnits};
use crate::math;
use crate::robot::{IR_COUNT, IR_RAW_MAX, ProximityRaw};
use crate::sim::float::floor_small;
use crate::sim::scene::ray_grid::RayGrid;
use crate::sim::scene::{CROWDED, Obstacle, Shape};

use crate::sim::{Body, Model, Pose, Scene, SimRng};

/// Rays per sensor. 5 fits the wall table as well as 7 or 9 (MAE within 0.1 raw) and sees
/// posts as well as 7; 3 leaves gaps between rays that a post can hide in.
pub const RAYS: usize = 5;

/// Half-angle of the emission cone, degrees: the rays sit at 0, ±30°, ±60° off the axis.
/// The real sensor answers to a wall up to about ±60° off its axis (the wall table).
pub const CONE_HALF_ANGLE_DEG: f32 = 60.0;

/// Calibrated width of the Gaussian lobe over the cone, degrees (see [`IrCurve`]): fitted
/// on the Khepera I table, the only data with the sensor turned away from the wall, and
/// shared by both robots' curves.
pub const WEIGHT_SIGMA_DEG: f32 = 28.49;

/// Calibrated strength `A` of the returned light, raw units · mm² (see [`IrCurve::KHEPERA_I`]).
pub const GAIN_RAW_MM2: f32 = 784_990.0;

/// Calibrated detection threshold `B`, raw units (see [`IrCurve::KHEPERA_I`]).
pub const THRESHOLD_RAW: f32 = 213.2;

/// Range of the Khepera I rays, mm from the sensor: the response is tapered to exactly 0 there.
pub const RANGE_MM: f32 = 50.0;

/// Calibrated strength `A` of the Khepera II curve, raw units · mm² (see [`IrCurve::KHEPERA_II`]).
pub const K2_GAIN_RAW_MM2: f32 = 420_274.0;

/// Calibrated threshold `B` of the Khepera II curve, raw units (see [`IrCurve::KHEPERA_II`]).
pub const K2_THRESHOLD_RAW: f32 = 0.39;

/// Calibrated distance offset `d₀` of the Khepera II curve, mm (see [`IrCurve::KHEPERA_II`]).
pub const K2_OFFSET_MM: f32 = 8.90;

/// Range of the Khepera II rays, mm from the sensor (see [`IrCurve::KHEPERA_II`]).
pub const K2_RANGE_MM: f32 = 120.0;

/// Per-sensor light multipliers of the Khepera that recorded the Evorobot wall table
/// (Khepera order), fitted with the shared curve fixed: its sensors differ by a factor of 3
/// (sensor 3 is weak, 5 and 7 are strong). For reproducing that one robot; the default
/// model treats all sensors alike.
pub const EVOROBOT_UNIT_GAINS: [f32; IR_COUNT] = [1.012, 0.949, 0.796, 0.55, 1.075, 1.765, 0.925, 1.893];

/// The response curve and cone of [`GeometricIr`]: one calibration per robot,
/// [`IrCurve::KHEPERA_I`] and [`IrCurve::KHEPERA_II`] ([`IrCurve::default`], the paper's robot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrCurve {
    /// Half-angle of the cone the rays are spread over, degrees.
    pub cone_half_angle_deg: f32,
    /// Width σ of the Gaussian weight over the cone, degrees.
    pub weight_sigma_deg: f32,
    /// Strength `A` of the returned light, raw units · mm².
    pub gain_raw_mm2: f32,
    /// Threshold `B` subtracted from the summed light, raw units.
    pub threshold_raw: f32,
    /// Range of the rays, mm from the sensor (> 1).
    pub range_mm: f32,
    /// Offset `d₀` added to every ray's distance in the response, mm (≥ 0).
    pub offset_mm: f32,
}

impl IrCurve {
    /// The Khepera I: fitted by `tools/fit-ir.py` to the Evorobot wall table
    /// (`khepera-wall.sample`, recorded on a real Khepera I: 8 sensors × 180 orientations ×
    /// 20 gaps of 5..43 mm). The script rebuilds each situation analytically (the body
    /// before an infinite straight wall: 3,600 poses, 28,800 readings) and minimises the mean
    /// absolute error of the raw readings over σ, A and B by Nelder–Mead from several starts,
    /// on the Khepera I body (27.5 mm radius); the ray count, cone and range are fixed by
    /// choice (the error hardly depends on them). Result: MAE 26.2 raw units over the whole
    /// table (its own sensors differ from each other by more than that), 14.9 with
    /// [`EVOROBOT_UNIT_GAINS`]. It reads 0 beyond a gap of about 33 mm, as the table does.
    /// This robot's sensors see only about 3 cm, not the paper's 5.
    pub const KHEPERA_I: Self = Self {
        cone_half_angle_deg: CONE_HALF_ANGLE_DEG,
        weight_sigma_deg: WEIGHT_SIGMA_DEG,
        gain_raw_mm2: GAIN_RAW_MM2,
        threshold_raw: THRESHOLD_RAW,
        range_mm: RANGE_MM,
        offset_mm: 0.0,
    };

    /// The Khepera II: fitted by `tools/fit-ir.py` to the RoadNarrows white-paper
    /// calibration of a Khepera II (RoadNarrows' rnr-sdk, `KheCmdBase.py`: 1000 raw at 10 mm, 450
    /// at 20, 190 at 40, 150 at 50, ... 80 at 100 mm, 1023 below 8 mm) less its far-field
    /// floor (80 raw at 100 mm, the level RoadNarrows treats as no object), a sensor facing
    /// a flat wall. A, B and d₀ are fitted (σ and the cone are the Khepera I fit's: that
    /// calibration has no turned-away readings); the range is chosen so the curve reaches 0
    /// smoothly after the table's last point. Result: MAE 1.1 raw over the 12 points (largest
    /// error 5 raw, at 100 mm); it reads 192 at 30 mm, 70 at 50 mm (the paper's "detects a
    /// white paper up to about 5 cm"), 29 at 70 mm and 0 from about 120 mm.
    pub const KHEPERA_II: Self = Self {
        cone_half_angle_deg: CONE_HALF_ANGLE_DEG,
        weight_sigma_deg: WEIGHT_SIGMA_DEG,
        gain_raw_mm2: K2_GAIN_RAW_MM2,
        threshold_raw: K2_THRESHOLD_RAW,
        range_mm: K2_RANGE_MM,
        offset_mm: K2_OFFSET_MM,
    };

    /// The calibration of `model`'s sensors.
    pub fn for_model(model: Model) -> Self {
        match model {
            Model::KheperaI => Self::KHEPERA_I,
            Model::KheperaII => Self::KHEPERA_II,
        }
    }
}

impl Default for IrCurve {
    fn default() -> Self {
        Self::KHEPERA_II
    }
}

/// Sensor noise: `v · (1 + relative · u) + a`, with `u` uniform in [−1, 1] and `a` uniform
/// in [`additive_min_raw`, `additive_max_raw`], then rounded and clipped to 0..=1023.
///
/// [`IrNoise::default`] ([`IrNoise::CALIBRATED`]): ±10 % (sd ≈ 6 %; the wall table's
/// scatter between neighbouring orientations bounds the real noise at about 10 % sd) and
/// −10..+12 raw, which rounded and clipped at 0 reproduces the table's floor far from walls:
/// 0 about half the time (table: 47 %), otherwise 1..12, mean ≈ 3.3.
///
/// [`additive_min_raw`]: IrNoise::additive_min_raw
/// [`additive_max_raw`]: IrNoise::additive_max_raw
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrNoise {
    /// Relative amplitude of the multiplicative noise (0.1 = ±10 %).
    pub relative: f32,
    /// Lower end of the additive noise, raw units.
    pub additive_min_raw: f32,
    /// Upper end of the additive noise, raw units.
    pub additive_max_raw: f32,
}

impl IrNoise {
    /// No noise: readings are a function of the pose, and no random number is drawn.
    pub const NONE: Self = Self { relative: 0.0, additive_min_raw: 0.0, additive_max_raw: 0.0 };

    /// The calibrated noise (see the type's documentation).
    pub const CALIBRATED: Self = Self { relative: 0.1, additive_min_raw: -10.0, additive_max_raw: 12.0 };

    /// Whether this is no noise at all.
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// `v` with noise from 64 random bits: the top 24 for the factor, the next 24 for the
    /// offset (one draw per sensor).
    #[inline]
    pub(crate) fn apply(&self, v: f32, bits: u64) -> f32 {
        const SCALE: f32 = 1.0 / (1u32 << 24) as f32;
        // 24-bit integers: through i32, exactly (a conversion that vectorises, unlike u64's).
        let u = ((bits >> 40) as i32) as f32 * SCALE;
        let a = (((bits >> 16) & 0xFF_FFFF) as i32) as f32 * SCALE;
        v * (1.0 + self.relative * (2.0 * u - 1.0))
            + self.additive_min_raw
            + (self.additive_max_raw - self.additive_min_raw) * a
    }
}

impl Default for IrNoise {
    fn default() -> Self {
        Self::CALIBRATED
    }
}

/// Ray-cast IR model calibrated on a real Khepera (see the module documentation).
///
/// [`GeometricIr::default`] is the calibrated model with the calibrated noise. Built once
/// and shared; a read allocates nothing.
#[derive(Debug, Clone)]
pub struct GeometricIr {
    /// Noise applied to every reading.
    pub noise: IrNoise,
    /// Multiplier of the light each sensor receives, Khepera order (1 = the shared curve).
    pub sensor_gain: [f32; IR_COUNT],
    curve: IrCurve,
    /// (cos, sin) of each ray's angle off the sensor axis.
    offsets: [(f32, f32); RAYS],
    /// A · w for each ray, lane by lane (see `soa`: ray `j` of every sensor in lane
    /// `s · RAYS + j`), raw units · mm²; 0 past the last lane.
    lane_strength: [f32; soa::PADDED],
    /// 1 / (range + d₀)², 1/mm²: the response's taper.
    taper: f32,
    /// The instruction set of the read.
    simd: SimdLevel,
    /// Facing angle of each sensor of the standard Khepera layout, and each lane's ray
    /// direction in the body's frame for that layout (x forward, unit), so a read needs no
    /// trigonometry but the heading's (bodies with other facings are computed on the fly).
    facing: [f32; IR_COUNT],
    body_dx: [f32; soa::PADDED],
    body_dy: [f32; soa::PADDED],
}

impl Default for GeometricIr {
    /// The Khepera II's calibrated model with the calibrated noise.
    fn default() -> Self {
        Self::for_model(Model::KheperaII)
    }
}

/// `obstacle` as the lanes see it from a robot's centre `centre`, or `None` when it is `reach`
/// mm away or more (it can meet no ray).
#[inline]
fn target(obstacle: &Obstacle, centre: Vector, reach: f32) -> Option<soa::Target> {
    if (obstacle.nearest_point(centre) - centre).length_squared() >= reach * reach {
        return None;
    }
    let c = obstacle.center();
    let (x, world_frame) = obstacle.x_axis_in_world();
    let (half, round) = match &obstacle.shape {
        Shape::Cuboid(b) => (b.half_extents, false),
        Shape::Ball(b) => (Vector::splat(b.radius), true),
    };
    let aligned = !round && world_frame;
    Some(soa::Target { cx: c.x, cy: c.y, ax: x.x, ay: x.y, hx: half.x, hy: half.y, round, aligned })
}

/// One read's inputs (see [`GeometricIr::proximity_with`]).
struct Read<'a> {
    scene: &'a Scene,
    others: &'a [Obstacle],
    body: &'a Body,
    pose: &'a Pose,
    units: &'a SensorUnits,
    crowded: usize,
}

impl GeometricIr {
    /// A model with `curve` and `noise`, all sensor gains 1.
    pub fn new(curve: IrCurve, noise: IrNoise) -> Self {
        let half = curve.cone_half_angle_deg.to_radians();
        let sigma = curve.weight_sigma_deg.to_radians();
        let mut offsets = [(1.0, 0.0); RAYS];
        let mut weights = [1.0f32; RAYS];
        for (j, (o, w)) in offsets.iter_mut().zip(&mut weights).enumerate() {
            let alpha = if RAYS > 1 { half * (2.0 * j as f32 / (RAYS - 1) as f32 - 1.0) } else { 0.0 };
            let (s, c) = math::sin_cos_f32(alpha);
            *o = (c, s);
            *w = if sigma > 0.0 { math::exp_f32(-0.5 * (alpha / sigma).powi(2)) } else { f32::from(alpha == 0.0) };
        }
        let total: f32 = weights.iter().sum::<f32>().max(f32::MIN_POSITIVE);
        let strength = weights.map(|w| curve.gain_raw_mm2 * w / total);
        let facing = Body::default().sensors.map(|s| s.direction_rad);
        let (body_dx, body_dy) = body_dirs(&offsets, &facing);
        let range = curve.range_mm.max(1.0);
        let mut lane_strength = [0.0; soa::PADDED];
        for (l, w) in lane_strength.iter_mut().take(soa::LANES).enumerate() {
            *w = strength[l % RAYS];
        }
        Self {
            noise,
            sensor_gain: [1.0; IR_COUNT],
            curve: IrCurve { range_mm: range, ..curve },
            offsets,
            lane_strength,
            taper: 1.0 / (range + curve.offset_mm).powi(2),
            simd: SimdLevel::active(),
            facing,
            body_dx,
            body_dy,
        }
    }

    /// The calibrated model of `model`'s sensors, with the calibrated noise.
    pub fn for_model(model: Model) -> Self {
        Self::new(IrCurve::for_model(model), IrNoise::CALIBRATED)
    }

    /// The Khepera I model (fitted to the Evorobot table), with the calibrated noise.
    pub fn khepera1() -> Self {
        Self::for_model(Model::KheperaI)
    }

    /// The Khepera II model without noise: readings depend on the pose only.
    pub fn noise_free() -> Self {
        Self::new(IrCurve::default(), IrNoise::NONE)
    }

    /// The Khepera I curve with [`EVOROBOT_UNIT_GAINS`]: the individual robot that recorded
    /// the Evorobot table, sensor by sensor, with the calibrated noise.
    pub fn evorobot_unit() -> Self {
        Self { sensor_gain: EVOROBOT_UNIT_GAINS, ..Self::khepera1() }
    }

    /// This model with `noise` instead.
    pub fn with_noise(self, noise: IrNoise) -> Self {
        Self { noise, ..self }
    }

    /// The response curve and cone.
    pub fn curve(&self) -> &IrCurve {
        &self.curve
    }

    /// The instruction set of the read ([`SimdLevel::active`] when the model was made).
    pub fn simd(&self) -> SimdLevel {
        self.simd
    }

    /// This model reading with the instruction set `simd` (the readings are the same, bit for
    /// bit, whatever the level).
    pub fn with_simd(self, simd: SimdLevel) -> Self {
        Self { simd, ..self }
    }

    /// The light a ray brings back from distance `d` mm, per unit strength and before the
    /// incidence cosine: `1 / (max(d, 1) + d₀)² − 1 / (range + d₀)²`, never negative.
    #[cfg(test)]
    fn falloff(&self, d: f32) -> f32 {
        let d = d.max(1.0) + self.curve.offset_mm;
        (1.0 / (d * d) - self.taper).max(0.0)
    }
}

/// Each lane's ray direction in the body's frame (x forward, unit) for sensors facing
/// `facing` (radians): the ray's offset from its sensor's axis turned by the facing. Lanes past
/// the last point forward.
fn body_dirs(offsets: &[(f32, f32); RAYS], facing: &[f32; IR_COUNT]) -> ([f32; soa::PADDED], [f32; soa::PADDED]) {
    let (mut dx, mut dy) = ([1.0; soa::PADDED], [0.0; soa::PADDED]);
    for (s, f) in facing.iter().enumerate() {
        let (fs, fc) = math::sin_cos_f32(*f);
        for (j, &(c, sn)) in offsets.iter().enumerate() {
            (dx[s * RAYS + j], dy[s * RAYS + j]) = (c * fc - sn * fs, sn * fc + c * fs);
        }
    }
    (dx, dy)
}

/// [`body_dirs`] out of line, for a body whose sensors face other ways than the standard
/// layout: rare, and inlined, its trigonometry would be computed on every read.
#[cold]
#[inline(never)]
fn body_dirs_cold(offsets: &[(f32, f32); RAYS], body: &Body) -> ([f32; soa::PADDED], [f32; soa::PADDED]) {
    body_dirs(offsets, &body.sensors.map(|s| s.direction_rad))
}

/// Whether the ray from a sensor along `dir` (unit) certainly misses, within `max_mm`, a disc
/// of radius `bound` (mm, the margin included) whose centre lies `to_centre` from the sensor:
/// the ray passes beside it, the disc lies behind the sensor, or the disc's nearest point
/// along the ray is beyond `max_mm`. A walk (`walk`) decides with it which obstacles other
/// than boxes along the axes a ray meets.
#[inline(always)]
pub(super) fn misses_disc(dir: Vector, to_centre: Vector, bound: f32, max_mm: f32) -> bool {
    let along = dir.dot(to_centre);
    (dir.x * to_centre.y - dir.y * to_centre.x).abs() > bound || along < -bound || along - bound > max_mm
}

/// Margin of the disc culling, mm: far above f32 rounding at arena coordinates (≈ 10⁻⁴ mm).
const BOUND_MARGIN_MM: f32 = 0.01;

/// Round a non-negative reading to the nearest integer and clip it to 0..=1023 (`f32::round`
/// is a library call; this is two instructions).
#[inline]
pub(crate) fn to_raw(v: f32) -> u16 {
    (v.clamp(0.0, f32::from(IR_RAW_MAX)) + 0.5) as u16
}

/// [`to_raw`] of each of the eight readings, the same numbers for every `f32` (NaN reads 0),
/// without a conversion the compiler must saturate lane by lane: `r`, the reading clipped
/// (NaN to 0) plus ½, lies in [½, 1023½], and its integer part is [`floor_small`]'s.
/// Branch-free, so the eight go at once in a vector (22 instructions with AVX2 instead of 51).
#[inline(always)]
fn to_raw_all(v: &[f32; IR_COUNT]) -> ProximityRaw {
    let top = f32::from(IR_RAW_MAX);
    let mut whole = [0i32; IR_COUNT];
    for (w, &v) in whole.iter_mut().zip(v) {
        let clipped = if v > 0.0 { v } else { 0.0 };
        *w = floor_small((if clipped < top { clipped } else { top }) + 0.5).0;
    }
    whole.map(|w| w as u16)
}

impl SensorModel for GeometricIr {
    /// Obstacle by obstacle, in the scene's order, every ray at once (`soa`: the 40 rays as
    /// lanes of vectors, at the [`SimdLevel`] the model was made with): each nearby obstacle
    /// is examined once whatever the number of obstacles, and an obstacle that no sensor's
    /// wedge meets (`cull`) costs no ray anything. Where the robot's list is [`CROWDED`],
    /// each ray is cast through the scene's pixels instead ([`Scene::pixels`], a KSim
    /// bitmap), or else the rays are first walked through the scene's ray grid and only the
    /// obstacles they meet are folded (`walk`).
    fn proximity(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        self.proximity_with(scene, &[], body, pose, &SensorUnits::IDEAL, rng, out, CROWDED);
    }

    fn proximity_among(
        &self,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
        pose: &Pose,
        units: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        self.proximity_with(scene, others, body, pose, units, rng, out, CROWDED);
    }

    fn range_mm(&self) -> f32 {
        self.curve.range_mm
    }
}

impl GeometricIr {
    /// Each sensor's position (world frame, mm) into `origins`, and the rays, lane by lane,
    /// with no hit yet, for a robot with centre `centre` (mm) at `pose`. The rays turn from
    /// the body's frame with the heading's sine and cosine, the only trigonometry of a read.
    #[inline(always)]
    fn place_sensors(
        &self,
        (centre, body, pose): (Vector, &Body, &Pose),
        origins: &mut [Vector; IR_COUNT],
    ) -> soa::Rays {
        let (sh, ch) = math::sin_cos_f32(pose.heading_rad as f32);
        for (origin, sensor) in origins.iter_mut().zip(&body.sensors) {
            let p = sensor.position;
            *origin = centre + Vector::new(ch * p.x - sh * p.y, sh * p.x + ch * p.y);
        }
        let cold;
        // The standard layout's facings, bit for bit, all eight tested at once (no branch a
        // sensor); a facing of −0 where the table has +0 takes the other way, to the same
        // directions.
        let differ =
            body.sensors.iter().zip(&self.facing).fold(0, |d, (s, f)| d | (s.direction_rad.to_bits() ^ f.to_bits()));
        let (bx, by) = if differ == 0 {
            (&self.body_dx, &self.body_dy)
        } else {
            cold = body_dirs_cold(&self.offsets, body);
            (&cold.0, &cold.1)
        };
        let mut rays = soa::Rays::new(self.curve.range_mm);
        for l in 0..soa::PADDED {
            rays.dx[l] = ch * bx[l] - sh * by[l];
            rays.dy[l] = sh * bx[l] + ch * by[l];
        }
        let (ox, _) = rays.ox.as_chunks_mut::<RAYS>();
        let (oy, _) = rays.oy.as_chunks_mut::<RAYS>();
        for ((ox, oy), origin) in ox.iter_mut().zip(oy).zip(origins.iter()) {
            (*ox, *oy) = ([origin.x; RAYS], [origin.y; RAYS]);
        }
        rays
    }

    /// A crowded read's nearest hits: cast through the scene's [`Pixels`] when it has them,
    /// else the rays walked through its [`RayGrid`] ([`GeometricIr::fold_walked`]). Returns
    /// whether any obstacle was seen, or `None`, having changed nothing, when the scene has
    /// neither or a ray leaves them: then the caller folds the whole list.
    ///
    /// [`Pixels`]: crate::sim::scene::pixels::Pixels
    #[inline(never)]
    fn fold_crowded(
        &self,
        scene: &Scene,
        centre_reach: (Vector, f32),
        origins: &[Vector; IR_COUNT],
        rays: &mut soa::Rays,
    ) -> Option<bool> {
        let Some(pixels) = scene.pixels() else {
            let dirs = rays.dirs();
            return self.fold_walked(scene.ray_grid()?, scene.obstacles(), centre_reach, origins, &dirs, rays);
        };
        self.simd.cast(pixels, rays, self.curve.range_mm)
    }

    /// Fold the scene's obstacles that the rays meet, walked through `grid` (see `walk`), in
    /// the scene's order, each into the sensors whose rays met it (those within `reach` mm of
    /// `centre`, as the whole list's fold would). Returns whether any was within reach, or
    /// `None`, having folded nothing, when a ray leaves the grid: then the caller folds the
    /// whole list.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn fold_walked(
        &self,
        grid: &RayGrid,
        obstacles: &[Obstacle],
        (centre, reach): (Vector, f32),
        origins: &[Vector; IR_COUNT],
        dirs: &[[Vector; RAYS]; IR_COUNT],
        rays: &mut soa::Rays,
    ) -> Option<bool> {
        walk::with_walked(|w| {
            if !w.walk(grid, obstacles.len(), origins, dirs, self.curve.range_mm) {
                return None;
            }
            let mut seen = false;
            for (i, mask) in w.met() {
                if let Some(t) = target(&obstacles[i], centre, reach) {
                    seen = true;
                    self.simd.fold(rays, &t, mask);
                }
            }
            Some(seen)
        })
    }

    /// The reading among the scene's obstacles and `others` (other robots' bodies), folded
    /// in after the scene's: with no others, exactly [`SensorModel::proximity`].
    ///
    /// A read walks its rays when the robot's list is longer than `crowded` (and the scene has
    /// a ray grid); it returns whether it did.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn proximity_with(
        &self,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
        pose: &Pose,
        units: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
        crowded: usize,
    ) -> bool {
        self.simd.read(self, &Read { scene, others, body, pose, units, crowded }, rng, out)
    }

    /// [`GeometricIr::proximity_with`] with the lanes `W` at a time (see `soa`) and each
    /// sensor's light from `sensor_light` (`soa::sensor_light`, or the level's own), inlined
    /// into each level's kernel (`simd`).
    #[inline(always)]
    fn read<const W: usize>(
        &self,
        (r, sensor_light): (&Read<'_>, soa::SensorLight),
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) -> bool {
        let Read { scene, others, body, pose, units, crowded } = *r;
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let range = self.curve.range_mm;
        let reach = body.radius_mm() + range;
        let obstacles = scene.obstacles();
        let listed = scene.near(centre);
        let nearby = || listed.iter().map(|&i| &obstacles[i as usize]).chain(others);
        // `seen`: some obstacle lies within reach. One that meets no sensor's rays is skipped
        // unexamined, so whether it is within reach is settled below only if that matters.
        let (mut seen, mut skipped, mut walked) = (false, false, false);
        // With no obstacle listed near, the robot in the open reads noise alone: the sensors
        // are not even placed (no trigonometry).
        if listed.is_empty() && others.is_empty() {
            self.readings((None, sensor_light), units, rng, out);
            return false;
        }
        let mut origins = [Vector::ZERO; IR_COUNT];
        let mut rays = self.place_sensors((centre, body, pose), &mut origins);
        // In a crowded place, only the obstacles along the rays (see `walk`), still in the
        // scene's order; elsewhere, or when a ray leaves the walk's grid, the whole list.
        if listed.len() > crowded
            && let Some(any) = self.fold_crowded(scene, (centre, reach), &origins, &mut rays)
        {
            (walked, seen) = (true, any);
        }
        let scene_part = if walked { &[][..] } else { listed };
        let wedges = cull::Wedges::new(&origins, &rays, range, self.curve.cone_half_angle_deg);
        for o in scene_part.iter().map(|&i| &obstacles[i as usize]).chain(others) {
            let mut mask = cull::Wedges::ALL;
            // An obstacle larger than the range (an outer wall, a long wall) meets a ray of
            // nearly every sensor: not worth the tests.
            if o.bounding_radius_mm() < range {
                // Wholly beyond reach (with a margin): beyond every sensor's range, and
                // `within` would find it out of reach too.
                let far = reach + o.bounding_radius_mm() + cull::CULL_MARGIN_MM;
                if (o.center() - centre).length_squared() >= far * far {
                    continue;
                }
                mask = wedges.mask(o);
                if mask == 0 {
                    skipped = true;
                    continue;
                }
            }
            let Some(t) = target(o, centre, reach) else { continue };
            seen = true;
            soa::fold::<W>(&mut rays, &t, mask);
        }
        // A walk meets only the obstacles along the rays, so it may miss one within reach that
        // no ray meets. That matters only to a curve whose threshold is negative: otherwise a
        // read with no ray's hit reads 0 whether anything is within reach or not.
        if !seen && (skipped || (walked && self.curve.threshold_raw < 0.0)) {
            seen = nearby().any(|o| target(o, centre, reach).is_some());
        }
        self.readings((seen.then_some(&rays), sensor_light), units, rng, out);
        walked
    }

    /// The readings from the rays' nearest hits, `None` when nothing is within reach (or
    /// the sensors were not placed: nothing was listed near), with noise.
    #[inline(always)]
    fn readings(
        &self,
        (rays, sensor_light): (Option<&soa::Rays>, soa::SensorLight),
        units: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        // Sensor by sensor, each step a loop over the eight of them (which vectorises).
        let mut v = [0.0f32; IR_COUNT];
        // With nothing within reach no light is computed at all (a negative threshold would
        // otherwise read as light).
        if let Some(rays) = rays {
            let light = sensor_light(rays, &self.lane_strength, (self.curve.offset_mm, self.taper));
            for (v, (light, gain)) in v.iter_mut().zip(light.iter().zip(&self.sensor_gain)) {
                *v = (light * gain - self.curve.threshold_raw).max(0.0);
            }
        }
        for (s, v) in v.iter_mut().enumerate() {
            *v = units.apply(s, *v);
        }
        if !self.noise.is_none() {
            let bits: [u64; IR_COUNT] = std::array::from_fn(|_| rng.next_u64());
            for (s, (v, bits)) in v.iter_mut().zip(bits).enumerate() {
                *v = units.noise_of(s, &self.noise).apply(*v, bits);
            }
        }
        *out = to_raw_all(&v);
    }
}

mod cull;
mod simd;
mod soa;
mod walk;

pub use simd::{SimdError, SimdLevel};

#[cfg(test)]
mod oracle;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Point, Wall, World};
    use rand::SeedableRng;

    /// 80 short walls in a row, 2.5 mm each: many small obstacles within reach at once.
    fn crowded_row() -> World {
        let mut crowded = World::empty(1000.0, 1000.0);
        for i in 0..80 {
            let x = 400.0 + 2.5 * f64::from(i);
            crowded.walls.push(Wall { a: Point::new(x, 540.0), b: Point::new(x + 2.5, 540.0), thickness_mm: 4.0 });
        }
        crowded
    }

    /// A box at an angle, a wall at an angle and two posts: faces, corners and discs.
    fn mixed_world() -> World {
        let mut mixed = World::empty(600.0, 600.0);
        mixed.boxes.push(crate::world::BoxObstacle {
            center: Point::new(200.0, 200.0),
            width_mm: 120.0,
            height_mm: 60.0,
            angle_deg: 30.0,
        });
        mixed.walls.push(Wall { a: Point::new(350.0, 100.0), b: Point::new(500.0, 250.0), thickness_mm: 10.0 });
        mixed.cylinders.push(crate::world::Cylinder { center: Point::new(420.0, 420.0), radius_mm: 20.0 });
        mixed.cylinders.push(crate::world::Cylinder { center: Point::new(480.0, 470.0), radius_mm: 8.0 });
        mixed
    }

    /// Every world of a folder, by file name.
    fn worlds_in(dir: &std::path::Path, prefix: &str) -> Vec<(String, World)> {
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "world"))
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| {
                let (w, _) = crate::world::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                (format!("{prefix}{}", p.file_stem().unwrap_or_default().to_string_lossy()), w)
            })
            .collect()
    }

    /// Worlds for the oracle: every shipped one, a crowded row of short walls, boxes at
    /// angles with walls and posts, and every KSim world when `$YAKS_KSIM_WORLDS` (default:
    /// the upstream files beside the repository) holds them; without them a SKIPPED line,
    /// and under CI (`CI` set) a failure.
    fn oracle_worlds() -> Vec<(String, World)> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut worlds = worlds_in(&root.join("worlds"), "");
        let ksim = std::env::var_os("YAKS_KSIM_WORLDS")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| root.join("../shared/worlds-upstream/ksim2/WORLD"));
        if ksim.join("chaos.world").is_file() {
            worlds.extend(worlds_in(&ksim, "ksim "));
        } else {
            let why = format!("no KSim worlds in {} (set YAKS_KSIM_WORLDS)", ksim.display());
            assert!(std::env::var_os("CI").is_none(), "{why}");
            use std::io::Write as _;
            let test = std::thread::current().name().unwrap_or("a test").to_string();
            let _ = writeln!(std::io::stderr().lock(), "SKIPPED: {test}: {why}");
        }
        worlds.push(("crowded".into(), crowded_row()));
        worlds.push(("mixed".into(), mixed_world()));
        worlds
    }

    /// Both robots, with and without noise, and the Evorobot unit's gains.
    fn oracle_models() -> [(Body, GeometricIr); 4] {
        [
            (Body::default(), GeometricIr::noise_free()),
            (Body::default(), GeometricIr::default()),
            (Body::new(Model::KheperaI), GeometricIr::khepera1()),
            (Body::new(Model::KheperaI), GeometricIr::evorobot_unit().with_noise(IrNoise::NONE)),
        ]
    }

    /// A pose anywhere in a `w` x `h` mm arena or up to 20 mm outside it, at any heading.
    fn random_pose(rng: &mut SimRng, w: f64, h: f64) -> Pose {
        use rand::RngExt;
        Pose {
            x_mm: rng.random_range(-20.0..w + 20.0),
            y_mm: rng.random_range(-20.0..h + 20.0),
            heading_rad: rng.random_range(-3.2..3.2),
        }
    }

    /// Another robot's body 10..60 mm from `pose` at a random bearing, every third read `k`.
    fn maybe_other(rng: &mut SimRng, body: &Body, pose: &Pose, k: usize) -> Vec<Obstacle> {
        use rand::RngExt;
        if !k.is_multiple_of(3) {
            return Vec::new();
        }
        let (a, r) = (rng.random_range(-3.2f64..3.2), rng.random_range(10.0..60.0) + 2.0 * f64::from(body.radius_mm()));
        let at = Vector::new((pose.x_mm + r * math::cos(a)) as f32, (pose.y_mm + r * math::sin(a)) as f32);
        vec![Obstacle::disc(at, body.radius_mm())]
    }

    #[test]
    fn boxes_not_turned_and_the_outer_walls_are_in_the_worlds_frame() {
        // The boxes that the fold takes without turning its rays' starts: every box and outer
        // wall at angle 0 (the avoid-walls blocks, a KSim bitmap's boxes), not one turned.
        let scene = Scene::new(&mixed_world(), 200.0);
        let mut straight = World::empty(600.0, 600.0);
        straight.walls.push(Wall { a: Point::new(100.0, 300.0), b: Point::new(400.0, 300.0), thickness_mm: 20.0 });
        let straight = Scene::new(&straight, 200.0);
        let far = Vector::new(300.0, 300.0);
        let aligned = |o: &Obstacle| target(o, far, 1e6).expect("within reach").aligned;
        let kinds: Vec<_> = scene.obstacles().iter().map(|o| (o.kind, aligned(o))).collect();
        use crate::sim::scene::ObstacleKind::{Flat, OuterWall, Round};
        let expect = [(OuterWall, true), (OuterWall, true), (OuterWall, true), (OuterWall, true)];
        assert_eq!(kinds[..4], expect);
        assert_eq!(kinds[4..], [(Flat, false), (Flat, false), (Round, false), (Round, false)]);
        assert!(aligned(&straight.obstacles()[4]), "a wall drawn along x");
    }

    #[test]
    fn every_level_reads_the_same_bits() {
        // Random poses (inside obstacles too) in every shipped and KSim world, the crowded row
        // and the mixed world, both robots, with and without noise, the Evorobot unit, and
        // every third read another robot's body near, walked and not: every instruction set
        // this CPU has gives the scalar level's readings and draws, bit for bit.
        use rand::RngExt;
        let levels = SimdLevel::available();
        assert_eq!(levels[0], SimdLevel::SCALAR);
        #[cfg(target_arch = "x86_64")]
        assert!(levels.len() >= 2, "SSE2 is on every x86-64: {levels:?}");
        let models = oracle_models();
        let mut rng = SimRng::seed_from_u64(11);
        let (mut nonzero, mut reads) = (0, 0);
        for (name, world) in oracle_worlds() {
            let (w, h) = (world.arena.width_mm, world.arena.height_mm);
            for (body, m) in &models {
                let scene = Scene::with_ray_grid(&world, body.scene_reach_mm(m));
                for k in 0..120 {
                    let pose = random_pose(&mut rng, w, h);
                    let others = maybe_other(&mut rng, body, &pose, k);
                    let crowded = if k.is_multiple_of(2) { CROWDED } else { usize::MAX };
                    let seed: u64 = rng.random();
                    let read = |level: SimdLevel| {
                        let (mut r, mut out) = (SimRng::seed_from_u64(seed), [0; IR_COUNT]);
                        let m = m.clone().with_simd(level);
                        m.proximity_with(&scene, &others, body, &pose, &SensorUnits::IDEAL, &mut r, &mut out, crowded);
                        (out, r.random::<u64>())
                    };
                    let want = read(SimdLevel::SCALAR);
                    for &level in &levels[1..] {
                        assert_eq!(read(level), want, "{}: {name}, {pose:?}", level.name());
                    }
                    nonzero += usize::from(want.0.iter().any(|&v| v > 0));
                    reads += 1;
                }
            }
        }
        assert!(nonzero * 3 > reads, "{nonzero} of {reads}");
    }

    #[test]
    fn the_read_is_within_1_raw_of_plain_ray_casts() {
        // Random poses (inside obstacles too) in every shipped and KSim world, the crowded row
        // and the mixed world, both robots, with and without noise, the Evorobot unit: the
        // read, at the best level, within 1 raw of casting every ray through Scene::cast_ray
        // (the same noise draws).
        use rand::RngExt;
        let models = oracle_models();
        let mut rng = SimRng::seed_from_u64(13);
        let (mut nonzero, mut reads) = (0, 0);
        for (name, world) in oracle_worlds() {
            let (w, h) = (world.arena.width_mm, world.arena.height_mm);
            for (body, m) in &models {
                let m = m.clone().with_simd(SimdLevel::best());
                let scene = Scene::with_ray_grid(&world, body.scene_reach_mm(&m));
                for _ in 0..150 {
                    let pose = random_pose(&mut rng, w, h);
                    let seed: u64 = rng.random();
                    let (mut a, mut b) = (SimRng::seed_from_u64(seed), SimRng::seed_from_u64(seed));
                    let (mut read, mut plain) = ([0; IR_COUNT], [0; IR_COUNT]);
                    m.proximity(&scene, body, &pose, &mut a, &mut read);
                    m.plain_read(&scene, body, &pose, &mut b, &mut plain);
                    for (x, y) in read.iter().zip(&plain) {
                        assert!(x.abs_diff(*y) <= 1, "{name}, {pose:?}: {read:?} vs {plain:?}");
                    }
                    nonzero += usize::from(read.iter().any(|&v| v > 0));
                    reads += 1;
                }
            }
        }
        assert!(nonzero * 3 > reads, "{nonzero} of {reads}");
    }

    #[test]
    fn walking_the_rays_gives_the_readings_of_the_whole_list() {
        // Every read walked, short lists too, in every oracle world with a ray grid (rotated
        // boxes, walls at angles, posts, the crowded row, KSim bitmaps), both robots, with and
        // without noise, the Evorobot unit, and other robots' bodies near: the same readings
        // and the same draws, bit for bit, as folding the whole list.
        use rand::RngExt;
        let models = oracle_models();
        let mut rng = SimRng::seed_from_u64(12);
        let (mut walked, mut nonzero, mut reads) = (0, 0, 0);
        for (name, world) in oracle_worlds() {
            let (w, h) = (world.arena.width_mm, world.arena.height_mm);
            for (body, m) in &models {
                let scene = Scene::with_ray_grid(&world, body.scene_reach_mm(m));
                for k in 0..600 {
                    let pose = random_pose(&mut rng, w, h);
                    // Every third read with a robot's body 10..60 mm away.
                    let others = maybe_other(&mut rng, body, &pose, k);
                    let (mut a, mut b) = (SimRng::seed_from_u64(rng.random()), SimRng::seed_from_u64(0));
                    b.clone_from(&a);
                    let (mut walk, mut list) = ([0; IR_COUNT], [0; IR_COUNT]);
                    walked += usize::from(m.proximity_with(
                        &scene,
                        &others,
                        body,
                        &pose,
                        &SensorUnits::IDEAL,
                        &mut a,
                        &mut walk,
                        0,
                    ));
                    assert!(!m.proximity_with(
                        &scene,
                        &others,
                        body,
                        &pose,
                        &SensorUnits::IDEAL,
                        &mut b,
                        &mut list,
                        usize::MAX
                    ));
                    assert_eq!(walk, list, "{name}, {pose:?}");
                    assert_eq!(a.random::<u64>(), b.random::<u64>(), "the same draws");
                    nonzero += usize::from(walk.iter().any(|&v| v > 0));
                    reads += 1;
                }
            }
        }
        // Most reads walk; the open halls (aggregation, flock) leave many random poses with
        // nothing in reach, which need no walk.
        assert!(walked * 10 > reads * 7 && nonzero * 3 > reads, "{walked} walked, {nonzero} seen of {reads}");
    }

    #[test]
    fn a_body_whose_sensors_face_other_ways_reads_with_its_own_facings() {
        // Sensor 2 turned a quarter to the left and sensor 3's facing −0 (the table's +0 with
        // another sign: the same directions): within 1 raw of plain ray casts with the body's
        // own facings, and sensor 2 reads otherwise than the standard body's.
        let mut body = Body::default();
        body.sensors[2].direction_rad += std::f32::consts::FRAC_PI_2;
        body.sensors[3].direction_rad = -0.0;
        let m = GeometricIr::noise_free();
        let scene = Scene::new(&mixed_world(), body.scene_reach_mm(&m));
        let mut rng = SimRng::seed_from_u64(9);
        let mut differ = 0;
        for _ in 0..3000 {
            let pose = random_pose(&mut rng, 600.0, 600.0);
            let (mut read, mut plain, mut standard) = ([0; IR_COUNT], [0; IR_COUNT], [0; IR_COUNT]);
            m.proximity(&scene, &body, &pose, &mut rng, &mut read);
            m.plain_read(&scene, &body, &pose, &mut rng, &mut plain);
            m.proximity(&scene, &Body::default(), &pose, &mut rng, &mut standard);
            for (x, y) in read.iter().zip(&plain) {
                assert!(x.abs_diff(*y) <= 1, "{pose:?}: {read:?} vs {plain:?}");
            }
            assert_eq!(read[3], standard[3], "{pose:?}");
            differ += usize::from(read[2] != standard[2]);
        }
        assert!(differ > 300, "{differ}");
    }

    #[test]
    fn the_readings_round_as_to_raw_does() {
        // Every reading through `to_raw_all` is `to_raw`'s: a sweep across the range and
        // beyond in steps of 1/1024 (every half way included), the values next to each half
        // way, random bit patterns (NaN, infinities, subnormals) and the edges.
        use rand::RngExt;
        let mut rng = SimRng::seed_from_u64(3);
        let mut values: Vec<f32> = (-2048..1_100_000).map(|i| i as f32 / 1024.0).collect();
        for k in 0..=1024 {
            let half = k as f32 + 0.5;
            values.extend([half.next_down(), half, half.next_up()]);
        }
        values.extend((0..200_000).map(|_| f32::from_bits(rng.random())));
        values.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, f32::MIN_POSITIVE, 1023.0, 1e30, -1e30]);
        for chunk in values.chunks_exact(IR_COUNT) {
            let v: [f32; IR_COUNT] = chunk.try_into().expect("eight");
            assert_eq!(to_raw_all(&v), v.map(to_raw), "{v:?}");
        }
    }

    #[test]
    fn weights_follow_the_fit() {
        // tools/fit-ir.py prints these normalised weights for the committed σ.
        let m = GeometricIr::khepera1();
        let w = m.lane_strength[..RAYS].iter().map(|s| s / GAIN_RAW_MM2).collect::<Vec<_>>();
        for (got, want) in w.iter().zip([0.046, 0.2427, 0.4226, 0.2427, 0.046]) {
            assert!((got - want).abs() < 2e-4, "{w:?}");
        }
    }

    #[test]
    fn the_fast_path_agrees_with_plain_ray_casts() {
        // Boxes at angles, walls, posts, corners: culling and the face shortcut must not
        // change a reading (compared with casting every ray through Scene::cast_ray).
        let mut world = mixed_world();
        world.walls.push(Wall { a: Point::new(100.0, 450.0), b: Point::new(300.0, 450.0), thickness_mm: 6.0 });
        let m = GeometricIr::noise_free();
        let body = Body::default();
        let scene = Scene::new(&world, body.scene_reach_mm(&m));
        let mut rng = SimRng::seed_from_u64(4);
        use rand::RngExt;
        let mut seen = 0;
        for _ in 0..20_000 {
            let pose = Pose {
                x_mm: rng.random_range(0.0..600.0),
                y_mm: rng.random_range(0.0..600.0),
                heading_rad: rng.random_range(-3.2..3.2),
            };
            let (mut fast, mut slow) = ([0; IR_COUNT], [0; IR_COUNT]);
            m.proximity(&scene, &body, &pose, &mut rng, &mut fast);
            m.plain_read(&scene, &body, &pose, &mut rng, &mut slow);
            for (a, b) in fast.iter().zip(&slow) {
                assert!(a.abs_diff(*b) <= 1, "{pose:?}: {fast:?} vs {slow:?}");
            }
            seen += usize::from(fast.iter().any(|&v| v > 0));
        }
        assert!(seen > 5_000, "{seen}");
    }

    #[test]
    fn crowded_scenes_give_the_same_readings() {
        // 80 short walls in a row make a crowded read (the rays are walked); it must agree
        // with the plain read of the same geometry (one long wall on the same line).
        let crowded = crowded_row();
        let mut simple = World::empty(1000.0, 1000.0);
        simple.walls.push(Wall { a: Point::new(400.0, 540.0), b: Point::new(600.0, 540.0), thickness_mm: 4.0 });
        let m = GeometricIr::noise_free();
        let body = Body::default();
        let reach = body.scene_reach_mm(&m);
        let (a, b) = (Scene::new(&crowded, reach), Scene::new(&simple, reach));
        let mut rng = SimRng::seed_from_u64(1);
        for heading in [0.0f64, 1.0, 2.0, 3.0] {
            let pose = Pose { x_mm: 500.0, y_mm: 490.0, heading_rad: heading };
            let (mut ra, mut rb) = ([0; IR_COUNT], [0; IR_COUNT]);
            m.proximity(&a, &body, &pose, &mut rng, &mut ra);
            m.proximity(&b, &body, &pose, &mut rng, &mut rb);
            for (x, y) in ra.iter().zip(&rb) {
                assert!(x.abs_diff(*y) <= 1, "{ra:?} vs {rb:?}");
            }
            assert!(ra.iter().any(|&v| v > 0), "the wall is seen: {ra:?}");
        }
    }
}
