//! The instruction set the IR read runs on, chosen at run time: the best the CPU has, or the
//! one the environment variable `YAKS_SIMD` names (`scalar`, `sse2`, `avx2`, `avx512`).
//!
//! The kernels are the loops of `soa`, compiled once per level: the scalar level a lane at a
//! time, SSE2 (every x86-64 has it) and AVX2 eight lanes at a time, AVX-512 sixteen; and two
//! written with intrinsics: the pixel walks in lanes (`walk_avx2`, at the AVX2 and AVX-512
//! levels), whose turn the compiler left scalar, and each sensor's light at the AVX-512 level
//! (`light_avx512`), whose lanes the compiler regrouped through memory. Off
//! x86-64 the scalar level is the only one and goes eight lanes at a time: the compiler
//! vectorises that with the vectors every such CPU has (aarch64's NEON). Every
//! level performs the same IEEE operations in the same order on each lane (no fused
//! multiply-add: the compiler never contracts, and no level enables `fma`; no approximate
//! reciprocal or square root), so every level gives the same readings, bit for bit.
//!
//! This module holds all the `unsafe` of the read. Safety: a function compiled with
//! `#[target_feature(enable = ...)]` may use instructions the CPU lacks, so it may be called
//! only once the CPU is known to have them. Every call below is reached only through a
//! [`SimdLevel`] other than `Scalar` and `Sse2`, and the only ways to make one are
//! `SimdLevel::on_this_cpu`, which returns a level only after `is_x86_feature_detected!` has
//! confirmed its features. The exceptions: `non_negative_bits` uses SSE only, which every
//! x86-64 CPU has, and `opaque::read` an empty `asm!` statement, no instruction at all.

use std::sync::OnceLock;

use super::soa::{self, Rays, Target};
use super::{GeometricIr, Read};
use crate::robot::{IR_COUNT, ProximityRaw};
use crate::sim::SimRng;
use crate::sim::scene::pixels::Pixels;

/// The empty `asm!` statement that hides a pointer from the compiler (`opaque::read`), in a
/// file of its own so that `soa`, whose loops `simd` compiles per level, uses it without
/// `soa` and `simd` each depending on the other.
pub(super) mod opaque;

/// An instruction set the IR read can run on (see the module documentation). Every level
/// gives the same readings, bit for bit; only the speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct SimdLevel(Level);

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Level {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Sse2,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// A level that `YAKS_SIMD` or a caller asked for and cannot have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimdError {
    /// Not one of the names.
    #[error("YAKS_SIMD={0:?}: not a level (scalar, sse2, avx2 or avx512)")]
    Unknown(String),
    /// A level this CPU (or this build's architecture) does not have.
    #[error("YAKS_SIMD={0}: this CPU does not have it (it has: {1})")]
    Unsupported(String, String),
}

/// Lanes at a time of the scalar level: one on x86-64 (SSE2 has its own level), eight
/// elsewhere (see the module documentation).
const SCALAR_LANES: usize = if cfg!(target_arch = "x86_64") { 1 } else { 8 };

/// The level names, lowest first, as `YAKS_SIMD` spells them.
const NAMES: [&str; 4] = ["scalar", "sse2", "avx2", "avx512"];

impl SimdLevel {
    /// The lane-at-a-time level: every CPU has it.
    pub const SCALAR: Self = Self(Level::Scalar);

    /// The fastest level this CPU has.
    pub fn best() -> Self {
        Self::available().last().copied().unwrap_or(Self::SCALAR)
    }

    /// The levels this CPU has, lowest first.
    pub fn available() -> Vec<Self> {
        NAMES.iter().filter_map(|name| Self::on_this_cpu(name)).collect()
    }

    /// The level called `name` (`scalar`, `sse2`, `avx2`, `avx512`), if this CPU has it.
    pub fn checked(name: &str) -> Result<Self, SimdError> {
        if !NAMES.contains(&name) {
            return Err(SimdError::Unknown(name.to_string()));
        }
        Self::on_this_cpu(name).ok_or_else(|| {
            let have: Vec<&str> = Self::available().iter().map(|l| l.name()).collect();
            SimdError::Unsupported(name.to_string(), have.join(", "))
        })
    }

    /// The level called `name`, if it is one and this CPU has it: the only place a level
    /// above `Sse2` is made (see the module documentation).
    fn on_this_cpu(name: &str) -> Option<Self> {
        match name {
            "scalar" => Some(Self::SCALAR),
            #[cfg(target_arch = "x86_64")]
            "sse2" => Some(Self(Level::Sse2)),
            #[cfg(target_arch = "x86_64")]
            "avx2" if std::arch::is_x86_feature_detected!("avx2") => Some(Self(Level::Avx2)),
            #[cfg(target_arch = "x86_64")]
            "avx512" if std::arch::is_x86_feature_detected!("avx512f") => Some(Self(Level::Avx512)),
            _ => None,
        }
    }

    /// The level `YAKS_SIMD` asks for, or [`SimdLevel::best`] when it is unset or empty;
    /// read once per process. The command line reports an error here before anything runs.
    pub fn configured() -> Result<Self, SimdError> {
        static CONFIGURED: OnceLock<Result<SimdLevel, SimdError>> = OnceLock::new();
        CONFIGURED
            .get_or_init(|| match std::env::var("YAKS_SIMD") {
                Ok(name) if !name.is_empty() => Self::checked(&name.to_ascii_lowercase()),
                _ => Ok(Self::best()),
            })
            .clone()
    }

    /// The level a new model uses: [`SimdLevel::configured`], or the best this CPU has when
    /// `YAKS_SIMD` asks for one it cannot have (which the command line refuses first).
    pub fn active() -> Self {
        Self::configured().unwrap_or_else(|_| Self::best())
    }

    /// The level's name, as `YAKS_SIMD` spells it.
    pub fn name(self) -> &'static str {
        NAMES[self.0 as usize]
    }

    /// Fold `t` into `rays` (see `soa::fold`).
    #[inline]
    pub(super) fn fold(self, rays: &mut Rays, t: &Target, mask: u64) {
        match self.0 {
            Level::Scalar => soa::fold::<SCALAR_LANES>(rays, t, mask),
            #[cfg(target_arch = "x86_64")]
            Level::Sse2 => soa::fold::<8>(rays, t, mask),
            // SAFETY: an `Avx2` level exists only once the CPU is known to have AVX2 (see the
            // module documentation).
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => unsafe { x86::fold_avx2(rays, t, mask) },
            // SAFETY: likewise for AVX-512 (foundation).
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => unsafe { x86::fold_avx512(rays, t, mask) },
        }
    }

    /// Cast `rays` through `pixels` (see `Pixels::cast_lanes`), a chunk of lanes at a time as
    /// wide as the level's vectors.
    #[inline]
    pub(super) fn cast(self, pixels: &Pixels, rays: &mut Rays, range_mm: f32) -> Option<bool> {
        match self.0 {
            Level::Scalar => soa::cast::<SCALAR_LANES>(pixels, rays, range_mm),
            #[cfg(target_arch = "x86_64")]
            Level::Sse2 => soa::cast::<4>(pixels, rays, range_mm),
            // SAFETY: as in `fold`.
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => unsafe { x86::cast_avx2(pixels, rays, range_mm) },
            // SAFETY: as in `fold`.
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => unsafe { x86::cast_avx512(pixels, rays, range_mm) },
        }
    }

    /// `m`'s read (see `GeometricIr::read`) at this level. Every level's read is a function
    /// of its own, so that this is a jump to one: with the scalar and SSE2 reads inlined here,
    /// every read went through the large stack frame they need (some 25 instructions).
    #[inline(always)]
    pub(super) fn read(self, m: &GeometricIr, r: &Read<'_>, rng: &mut SimRng, out: &mut ProximityRaw) -> bool {
        match self.0 {
            Level::Scalar => read_scalar(m, r, rng, out),
            #[cfg(target_arch = "x86_64")]
            Level::Sse2 => read_sse2(m, r, rng, out),
            // SAFETY: as in `fold`.
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => unsafe { x86::read_avx2(m, r, rng, out) },
            // SAFETY: as in `fold`.
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => unsafe { x86::read_avx512(m, r, rng, out) },
        }
    }
}

/// The scalar level's read (see [`SimdLevel::read`]).
#[inline(never)]
fn read_scalar(m: &GeometricIr, r: &Read<'_>, rng: &mut SimRng, out: &mut ProximityRaw) -> bool {
    m.read::<SCALAR_LANES>((r, soa::sensor_light::<SCALAR_LANES>), rng, out)
}

/// The SSE2 level's read (see [`SimdLevel::read`]).
#[cfg(target_arch = "x86_64")]
#[inline(never)]
fn read_sse2(m: &GeometricIr, r: &Read<'_>, rng: &mut SimRng, out: &mut ProximityRaw) -> bool {
    m.read::<8>((r, soa::sensor_light::<8>), rng, out)
}

/// Bit `s` set where `room[s] >= 0.0` (NaN: clear), at every level: on x86-64 two SSE
/// compares and movemasks (an AVX level merges them into one), where the compiler's own
/// packing of the eight comparisons into bits took some 30 instructions.
#[inline(always)]
pub(super) fn non_negative_bits(room: &[f32; IR_COUNT]) -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cmpge_ps, _mm_movemask_ps, _mm_setr_ps, _mm_setzero_ps};
        // SAFETY: SSE is part of x86-64's baseline: every x86-64 CPU has it.
        let half =
            |r: &[f32]| unsafe { _mm_movemask_ps(_mm_cmpge_ps(_mm_setr_ps(r[0], r[1], r[2], r[3]), _mm_setzero_ps())) };
        let (lo, hi) = room.split_at(4);
        u64::from((half(lo) | half(hi) << 4) as u8)
    }
    #[cfg(not(target_arch = "x86_64"))]
    room.iter().enumerate().fold(0, |bits, (s, &r)| bits | (u64::from(r >= 0.0) << s))
}

impl Default for SimdLevel {
    /// [`SimdLevel::active`].
    fn default() -> Self {
        Self::active()
    }
}

/// The kernels compiled for AVX2 and AVX-512: the same loops, with the compiler free to use
/// those instruction sets (and only those: no `fma`).
#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::soa::{self, Rays, Target};
    use super::{GeometricIr, IR_COUNT, Pixels, ProximityRaw, Read, SimRng};
    #[cfg(test)]
    use crate::sim::scene::pixels::Walks;
    use crate::sim::scene::pixels::{JUMP_PIXELS, PADDED_BLOCK, Starts, Walker, incidence};
    use crate::sim::sensor::geometric::RAYS;

    #[target_feature(enable = "avx2")]
    pub(super) fn fold_avx2(rays: &mut Rays, t: &Target, mask: u64) {
        soa::fold::<8>(rays, t, mask);
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn fold_avx512(rays: &mut Rays, t: &Target, mask: u64) {
        soa::fold::<16>(rays, t, mask);
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn cast_avx2(pixels: &Pixels, rays: &mut Rays, range_mm: f32) -> Option<bool> {
        cast_in_lanes::<8>(pixels, rays, range_mm)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn cast_avx512(pixels: &Pixels, rays: &mut Rays, range_mm: f32) -> Option<bool> {
        cast_in_lanes::<16>(pixels, rays, range_mm)
    }

    /// Cast `rays` through `pixels` as `soa::cast` does, the walks in the 8 lanes of AVX2
    /// registers ([`walk_avx2`]), their starts `W` lanes at a time. Only for a CPU with AVX2
    /// (AVX-512 has it).
    #[inline(always)]
    fn cast_in_lanes<const W: usize>(pixels: &Pixels, rays: &mut Rays, range_mm: f32) -> Option<bool> {
        let n = soa::LANES.next_multiple_of(W);
        let Rays { ox, oy, dx, dy, dist, cos } = rays;
        // Safety: called only from `cast_avx2` and `cast_avx512`, which run only on a CPU
        // with AVX2 (see the module documentation).
        let walker: Walker =
            |squares, starts, live, d, range_mm, hits| unsafe { walk_avx2(squares, starts, live, d, range_mm, hits) };
        let (o, d, hits) = ((&ox[..n], &oy[..n]), (&dx[..n], &dy[..n]), (&mut dist[..n], &mut cos[..n]));
        pixels.cast_lanes::<W>(Some(walker), o, d, range_mm, hits, soa::LANES)
    }

    /// Eight walks in AVX2 registers (the tests' `Walks<8>` without its bookkeeping), a lane
    /// each: where in the bitmap's squares ahead its pixel and quadrant are (`Starts::at`),
    /// the distances along the ray to the next boundary between columns and between rows and
    /// between two boundaries per axis (mm), the boundaries per mm per axis, the index steps
    /// across them, and where the ray entered its pixel (mm) and whether across a boundary
    /// between columns (all ones) or not (0).
    #[derive(Clone, Copy)]
    struct Lanes8 {
        at: __m256i,
        next: [__m256; 2],
        delta: [__m256; 2],
        per_mm: [__m256; 2],
        step: [__m256i; 2],
        entered: __m256,
        across_x: __m256,
    }

    impl Lanes8 {
        /// One turn of every lane through `squares` (a bitmap's free squares ahead): the
        /// tests' `Walks::turn`, with the same IEEE operations in the same order on each lane
        /// (a select for each of its branches), and the 8 pixels read by 8 loads of a byte,
        /// their indices clamped to `squares` (a lane whose walk ended may have left it: its
        /// state is spent). The loads, not a gather: one turn waits on the pixels of the last,
        /// and on an AMD EPYC (Zen 3) the 8 loads, packed into one register and widened, with
        /// the shorter floor below, bring `chaos` to 0.92x the CPU time of the gather. Returns
        /// the lanes (bits) whose pixel was set, those whose walk ended, and each lane's
        /// `entered` and `across_x` from before the turn (a hit's).
        #[target_feature(enable = "avx2")]
        #[inline]
        fn turn(&mut self, squares: &[u8], range_mm: f32) -> (u32, u32, __m256, __m256) {
            // `if mask { a } else { b }` per lane.
            let pick = |mask: __m256, a: __m256, b: __m256| _mm256_blendv_ps(b, a, mask);
            let pick_i = |mask: __m256, a: __m256i, b: __m256i| _mm256_blendv_epi8(b, a, _mm256_castps_si256(mask));
            let at = self.at;
            let last = _mm256_set1_epi32(squares.len() as i32 - 1);
            let within = _mm256_min_epu32(at, last);
            // The lanes' indices two to a 64-bit half, each pixel's byte loaded into its place
            // of a 64-bit word, and the word widened to the 8 lanes.
            let (lo, hi) = (_mm256_castsi256_si128(within), _mm256_extracti128_si256::<1>(within));
            let pairs =
                [_mm_cvtsi128_si64(lo), _mm_extract_epi64::<1>(lo), _mm_cvtsi128_si64(hi), _mm_extract_epi64::<1>(hi)];
            let mut packed = 0u64;
            for (k, pair) in pairs.into_iter().enumerate() {
                for (half, index) in [pair as u32, (pair as u64 >> 32) as u32].into_iter().enumerate() {
                    // Safety: every index is at most `squares.len() - 1`.
                    let byte = unsafe { *squares.get_unchecked(index as usize) };
                    packed |= u64::from(byte) << (16 * k + 8 * half);
                }
            }
            let pixel = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(packed as i64));
            let one = _mm256_set1_epi32(1);
            let hit = _mm256_castsi256_ps(_mm256_cmpeq_epi32(pixel, _mm256_setzero_si256()));
            let jump = _mm256_castsi256_ps(_mm256_cmpgt_epi32(pixel, _mm256_set1_epi32(i32::from(JUMP_PIXELS))));
            let ahead = pick_i(jump, pixel, one);
            let beyond_i = _mm256_sub_epi32(ahead, one);
            // `beyond_i` as a float, converted from the pixel's square (+0 where no jump, as
            // from 0): the conversion starts before the select, one step sooner.
            let beyond = pick(jump, _mm256_cvtepi32_ps(_mm256_sub_epi32(pixel, one)), _mm256_setzero_ps());
            let [next_x, next_y] = self.next;
            let [delta_x, delta_y] = self.delta;
            let jump_x = pick(jump, _mm256_add_ps(next_x, _mm256_mul_ps(beyond, delta_x)), next_x);
            let jump_y = pick(jump, _mm256_add_ps(next_y, _mm256_mul_ps(beyond, delta_y)), next_y);
            let along_x = _mm256_cmp_ps::<_CMP_LT_OQ>(jump_x, jump_y);
            let end = pick(along_x, jump_x, jump_y);
            let other_next = pick(along_x, next_y, next_x);
            let x = _mm256_mul_ps(_mm256_sub_ps(end, other_next), pick(along_x, self.per_mm[1], self.per_mm[0]));
            let before = _mm256_cmp_ps::<_CMP_LT_OQ>(end, other_next);
            let counted =
                _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(end, other_next), _mm256_cmp_ps::<_CMP_LT_OQ>(x, beyond));
            // `floor_small` of the counted lanes' `x`, which lies in [0, 255) (the others' is
            // not used): a floor is exact, so AVX's rounding toward −∞ gives the same whole
            // number in 2 operations instead of 7, on the chain from pixel to pixel.
            let floor = _mm256_cvttps_epi32(_mm256_round_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(x));
            let crossed =
                pick_i(before, _mm256_setzero_si256(), pick_i(counted, _mm256_add_epi32(floor, one), beyond_i));
            let some = _mm256_castsi256_ps(_mm256_cmpgt_epi32(crossed, _mm256_setzero_si256()));
            let other_delta = pick(along_x, delta_y, delta_x);
            let other_moved = pick(
                some,
                _mm256_add_ps(other_next, _mm256_mul_ps(_mm256_cvtepi32_ps(crossed), other_delta)),
                other_next,
            );
            let main_moved = _mm256_add_ps(end, pick(along_x, delta_x, delta_y));
            self.next = [pick(along_x, main_moved, other_moved), pick(along_x, other_moved, main_moved)];
            let [step_x, step_y] = self.step;
            let moved = _mm256_add_epi32(
                _mm256_mullo_epi32(ahead, pick_i(along_x, step_x, step_y)),
                _mm256_mullo_epi32(crossed, pick_i(along_x, step_y, step_x)),
            );
            self.at = _mm256_add_epi32(at, moved);
            let read = (self.entered, self.across_x);
            (self.entered, self.across_x) = (end, along_x);
            let ends = _mm256_or_ps(hit, _mm256_cmp_ps::<_CMP_GE_OQ>(end, _mm256_set1_ps(range_mm)));
            (_mm256_movemask_ps(hit) as u32, _mm256_movemask_ps(ends) as u32, read.0, read.1)
        }
    }

    /// The [`Walker`] of the AVX2 and AVX-512 levels: eight walks in registers ([`Lanes8`]),
    /// each lane taking the next ray as soon as its own walk ends; the lanes that end in a
    /// turn take the next rays together, in lane order, their starts loaded 8 at a time and
    /// permuted into place. A lane with no ray left walks on to keep its place, its ends
    /// ignored. Kept in registers from turn to turn, the walks leave no store of a single
    /// lane for the next turn's vector loads to wait on (a store cannot pass its data on to
    /// a wider load).
    ///
    /// Between turns nothing branches on which lanes ended or hit, since that is as good as
    /// random from turn to turn: the new rays are blended in at every turn (none, when no lane
    /// ended), and each turn's hits are packed to the end of a log, written out to `dist`
    /// and `cos` once the walks are done (in KSim's `chaos`, 37 mispredicted branches a read
    /// fewer, by valgrind's model).
    #[target_feature(enable = "avx2")]
    pub(super) fn walk_avx2(
        squares: &[u8],
        starts: &Starts,
        live: usize,
        (dx, dy): (&[f32], &[f32]),
        range_mm: f32,
        (dist, cos): (&mut [f32], &mut [f32]),
    ) -> bool {
        // Row `f`, lane `l`: how many lanes below `l` the bits `f` name, the permute that
        // spreads consecutive rays over those lanes in order.
        const SPREAD: [[i32; 8]; 256] = {
            let mut rows = [[0; 8]; 256];
            let mut f = 0;
            while f < 256 {
                let mut l = 0;
                while l < 8 {
                    rows[f][l] = (f & ((1 << l) - 1)).count_ones() as i32;
                    l += 1;
                }
                f += 1;
            }
            rows
        };
        // Row `f`: the lanes whose bits `f` names, in order, then 0s: the permute that packs
        // those lanes to the front.
        const PACK: [[i32; 8]; 256] = {
            let mut rows = [[0; 8]; 256];
            let mut f = 0;
            while f < 256 {
                let (mut l, mut k) = (0, 0);
                while l < 8 {
                    if f & (1 << l) != 0 {
                        rows[f][k] = l;
                        k += 1;
                    }
                    l += 1;
                }
                f += 1;
            }
            rows
        };
        let (zero, zero_i) = (_mm256_setzero_ps(), _mm256_setzero_si256());
        let mut w = Lanes8 {
            at: zero_i,
            next: [zero; 2],
            delta: [zero; 2],
            per_mm: [zero; 2],
            step: [zero_i; 2],
            entered: zero,
            across_x: zero,
        };
        let lane_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        // The lowest of the lanes `ends` (bits), as many as there are rays left (`left`), start
        // rays `next`, `next + 1`, ... in lane order: where each starts, at its pixel's entry
        // 0 mm along it, every field blended in from the 8 starts from `next` (a block's arrays
        // hold 8 more than its rays). Returns the lanes that took a ray.
        let start = |w: &mut Lanes8, ray: &mut __m256i, ends: u32, left: usize, next: usize| {
            // Safety: a row of `SPREAD` is 8 integers; 8 lanes from `next` lie within the
            // arrays, `PADDED_BLOCK` long, since `next` is at most `BLOCK`.
            let spread = unsafe { _mm256_loadu_si256(SPREAD[ends as usize].as_ptr().cast()) };
            let ended = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(ends as i32), lane_bits), lane_bits);
            // A lane of `ends` takes a ray if fewer than `left` of `ends` lie below it.
            let m = _mm256_and_si256(ended, _mm256_cmpgt_epi32(_mm256_set1_epi32(left as i32), spread));
            let m_f = _mm256_castsi256_ps(m);
            let f = |v: &[f32; PADDED_BLOCK]| {
                _mm256_permutevar8x32_ps(unsafe { _mm256_loadu_ps(v[next..next + 8].as_ptr()) }, spread)
            };
            let i = |v: &[i32; PADDED_BLOCK]| {
                _mm256_permutevar8x32_epi32(unsafe { _mm256_loadu_si256(v[next..next + 8].as_ptr().cast()) }, spread)
            };
            w.at = _mm256_blendv_epi8(w.at, i(&starts.at), m);
            for axis in 0..2 {
                w.next[axis] = _mm256_blendv_ps(w.next[axis], f(&starts.next[axis]), m_f);
                w.delta[axis] = _mm256_blendv_ps(w.delta[axis], f(&starts.delta[axis]), m_f);
                w.per_mm[axis] = _mm256_blendv_ps(w.per_mm[axis], f(&starts.per_mm[axis]), m_f);
                w.step[axis] = _mm256_blendv_epi8(w.step[axis], i(&starts.step[axis]), m);
            }
            w.entered = _mm256_andnot_ps(m_f, w.entered);
            w.across_x = _mm256_andnot_ps(m_f, w.across_x);
            *ray = _mm256_blendv_epi8(*ray, _mm256_add_epi32(_mm256_set1_epi32(next as i32), spread), m);
            _mm256_movemask_ps(m_f) as u32
        };
        // Each lane's ray, the lanes walking one (bits), the next ray to start; the lanes
        // whose walk ended at the last turn (all, before the first), those that ended on a
        // set pixel, and every lane's entry into the pixel it read then.
        let (mut ray, mut active, mut next) = (zero_i, 0u32, 0usize);
        let (mut ends, mut hits, mut entered, mut across_x) = (0xff_u32, 0u32, zero, zero);
        // The hits so far, a ray each: its index, where it entered its set pixel (mm along
        // it), whether through a boundary between columns (all ones). A ray hits at most
        // once, so the first `logged` of at most `live` entries, 8 lanes past them, lie within
        // the arrays.
        let (mut log_ray, mut log_entered, mut log_across) =
            ([0i32; PADDED_BLOCK], [0.0f32; PADDED_BLOCK], [0u32; PADDED_BLOCK]);
        let mut logged = 0;
        loop {
            let found = hits & ends;
            // Safety: a row of `PACK` is 8 integers; 8 lanes from `logged` lie within the
            // logs (their bounds are checked).
            unsafe {
                let pack = _mm256_loadu_si256(PACK[found as usize].as_ptr().cast());
                let (rays, across) = (&mut log_ray[logged..logged + 8], &mut log_across[logged..logged + 8]);
                _mm256_storeu_si256(rays.as_mut_ptr().cast(), _mm256_permutevar8x32_epi32(ray, pack));
                _mm256_storeu_ps(log_entered[logged..logged + 8].as_mut_ptr(), _mm256_permutevar8x32_ps(entered, pack));
                _mm256_storeu_ps(across.as_mut_ptr().cast(), _mm256_permutevar8x32_ps(across_x, pack));
            }
            logged += found.count_ones() as usize;
            let fill = start(&mut w, &mut ray, ends, live - next, next);
            next += fill.count_ones() as usize;
            active = (active & !ends) | fill;
            if active == 0 {
                for ((&r, &entered_mm), &across) in log_ray.iter().zip(&log_entered).zip(&log_across).take(logged) {
                    let r = r as usize;
                    dist[r] = entered_mm;
                    // The ray's x or y by a mask, not a branch.
                    let d_across = f32::from_bits((dx[r].to_bits() & across) | (dy[r].to_bits() & !across));
                    cos[r] = incidence(entered_mm, d_across);
                }
                return logged != 0;
            }
            let turned;
            (hits, turned, entered, across_x) = w.turn(squares, range_mm);
            ends = turned & active;
        }
    }

    /// One [`Lanes8::turn`] of `w`'s lanes, from and back to memory: what the tests compare
    /// with `Walks::turn`.
    #[cfg(test)]
    #[target_feature(enable = "avx2")]
    pub(super) fn turn_avx2(w: &mut Walks<8>, squares: &[u8], range_mm: f32) -> (u32, u32) {
        // Safety: every load and store below is of 8 lanes of 4 bytes, to or from arrays of 8.
        let load = |v: &[f32; 8]| unsafe { _mm256_loadu_ps(v.as_ptr()) };
        let load_i = |v: &[i32; 8]| unsafe { _mm256_loadu_si256(v.as_ptr().cast()) };
        let store = |v: &mut [f32; 8], x: __m256| unsafe { _mm256_storeu_ps(v.as_mut_ptr(), x) };
        let store_i = |v: &mut [i32; 8], x: __m256i| unsafe { _mm256_storeu_si256(v.as_mut_ptr().cast(), x) };
        let across_x = w.across_x.map(|m| m as i32);
        let mut lanes = Lanes8 {
            at: load_i(&w.at),
            next: [load(&w.next[0]), load(&w.next[1])],
            delta: [load(&w.delta[0]), load(&w.delta[1])],
            per_mm: [load(&w.per_mm[0]), load(&w.per_mm[1])],
            step: [load_i(&w.step[0]), load_i(&w.step[1])],
            entered: load(&w.entered),
            across_x: _mm256_castsi256_ps(load_i(&across_x)),
        };
        let (hits, ends, entered, across_x) = lanes.turn(squares, range_mm);
        store_i(&mut w.at, lanes.at);
        for axis in 0..2 {
            store(&mut w.next[axis], lanes.next[axis]);
        }
        store(&mut w.read_entered, entered);
        store(&mut w.entered, lanes.entered);
        let mut across = [0i32; 8];
        store_i(&mut across, _mm256_castps_si256(across_x));
        w.read_across_x = across.map(|m| m as u32);
        store_i(&mut across, _mm256_castps_si256(lanes.across_x));
        w.across_x = across.map(|m| m as u32);
        (hits, ends)
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn read_avx2(m: &GeometricIr, r: &Read<'_>, rng: &mut SimRng, out: &mut ProximityRaw) -> bool {
        m.read::<8>((r, soa::sensor_light::<8>), rng, out)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn read_avx512(m: &GeometricIr, r: &Read<'_>, rng: &mut SimRng, out: &mut ProximityRaw) -> bool {
        // The closure has this function's features, so it may call `light_avx512`.
        m.read::<16>((r, |rays, strength, curve| light_avx512(rays, strength, curve)), rng, out)
    }

    /// `soa::sensor_light` in AVX-512 vectors: each ray's light in three vectors of 16 lanes,
    /// the same IEEE operations in the same order on each lane, then each sensor's five rays
    /// summed from 0 in ray order, eight sensors at once, the lanes of ray `j` of every sensor
    /// gathered from the three vectors by permutes. Left to the compiler, that gathering
    /// stored the lanes and read them back at offsets no store matched (a load spanning two
    /// stores waits for them to reach the cache).
    #[target_feature(enable = "avx512f")]
    pub(super) fn light_avx512(
        rays: &Rays,
        strength: &[f32; soa::PADDED],
        (offset_mm, taper): (f32, f32),
    ) -> [f32; IR_COUNT] {
        // Safety: 16 lanes from lane 16 k, k < 3, lie within the 48 of `v`.
        let load = |v: &[f32; soa::PADDED], k: usize| unsafe { _mm512_loadu_ps(v[16 * k..16 * k + 16].as_ptr()) };
        let (one, zero) = (_mm512_set1_ps(1.0), _mm512_setzero_ps());
        let (offset, taper) = (_mm512_set1_ps(offset_mm), _mm512_set1_ps(taper));
        // `max(a, b)` is `a > b ? a : b`, as the generic code's selects (NaN: b).
        let light = |k: usize| {
            let d = _mm512_add_ps(_mm512_max_ps(load(&rays.dist, k), one), offset);
            let falloff = _mm512_sub_ps(_mm512_div_ps(one, _mm512_mul_ps(d, d)), taper);
            _mm512_mul_ps(_mm512_mul_ps(load(strength, k), load(&rays.cos, k)), _mm512_max_ps(falloff, zero))
        };
        let lanes = [light(0), light(1), light(2)];
        let mut sum = zero;
        for j in 0..RAYS {
            // Lane s of the sum: lane n = s RAYS + j, from the first two vectors (n < 32) or
            // the last two (n ≥ 32, lane n − 16 of those).
            let n = |s: usize| (s * RAYS + j) as i32;
            let low: [i32; 16] = std::array::from_fn(|s| if s < IR_COUNT && n(s) < 32 { n(s) } else { 0 });
            let high: [i32; 16] = std::array::from_fn(|s| if s < IR_COUNT && n(s) >= 32 { n(s) - 16 } else { 0 });
            let from_high = (0..IR_COUNT).fold(0u16, |m, s| m | (u16::from(n(s) >= 32) << s));
            // Safety: 16 integers read from arrays of 16.
            let (low, high) = unsafe { (_mm512_loadu_epi32(low.as_ptr()), _mm512_loadu_epi32(high.as_ptr())) };
            let ray = _mm512_mask_blend_ps(
                from_high,
                _mm512_permutex2var_ps(lanes[0], low, lanes[1]),
                _mm512_permutex2var_ps(lanes[1], high, lanes[2]),
            );
            sum = _mm512_add_ps(sum, ray);
        }
        let mut out = [0.0f32; IR_COUNT];
        // Safety: 8 lanes written to an array of 8.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), _mm512_castps512_ps256(sum)) };
        out
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// A random unit direction, one in five along an axis.
    #[cfg(target_arch = "x86_64")]
    fn random_direction(rng: &mut SimRng) -> (f32, f32) {
        let a = rng.random_range(-3.2f32..3.2);
        let axes = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)];
        if rng.random_range(0..5) == 0 {
            axes[rng.random_range(0..4)]
        } else {
            (crate::math::cos_f32(a), crate::math::sin_f32(a))
        }
    }

    /// The pixel index's step across a boundary of an axis whose neighbouring pixel is `unit`
    /// away, along a direction whose component on it is `d`.
    #[cfg(target_arch = "x86_64")]
    fn index_step(d: f32, unit: i32) -> i32 {
        unit * i32::from(d > 0.0) - unit * i32::from(d < 0.0)
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_turn_of_the_pixel_walks_is_the_reference_turn_bit_for_bit() {
        use crate::sim::scene::pixels::Walks;
        if !is_x86_feature_detected!("avx2") {
            return;
        }
        // Walks in a bitmap of 100 columns whose pixels are set or free 1 to 9 pixels from a
        // set one, along random directions (one in five along an axis) from random points
        // of their pixels, some of them far along their rays.
        let mut rng = SimRng::seed_from_u64(8);
        let clear: Vec<u8> = (0..10_000).map(|_| rng.random_range(0..10)).collect();
        for _ in 0..20_000 {
            let mut walks = Walks::<8>::idle();
            for l in 0..8 {
                let (dx, dy) = random_direction(&mut rng);
                let delta = [2.0 / dx.abs(), 2.0 / dy.abs()];
                let far = rng.random_range(0.0..60.0f32);
                walks.at[l] = rng.random_range(0..10_000);
                for (axis, d) in [dx, dy].into_iter().enumerate() {
                    walks.delta[axis][l] = delta[axis];
                    walks.next[axis][l] = far + rng.random_range(0.0..1.0) * delta[axis];
                    walks.per_mm[axis][l] = d.abs() / 2.0;
                    walks.step[axis][l] = index_step(d, [1, 100][axis]);
                }
                walks.entered[l] = far;
                walks.across_x[l] = 0u32.wrapping_sub(rng.random_range(0..2));
            }
            let (mut want, mut got) = (walks, walks);
            let range_mm = rng.random_range(10.0..120.0);
            let ends = want.turn(&clear, range_mm);
            // Safety: the CPU has AVX2 (checked above).
            assert_eq!(unsafe { x86::turn_avx2(&mut got, &clear, range_mm) }, ends, "{walks:?}");
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "{walks:?}");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_walker_finds_what_the_reference_lanes_find_bit_for_bit() {
        use crate::sim::scene::pixels::{Starts, Walker, Walks, walk_in_lanes};
        if !is_x86_feature_detected!("avx2") {
            return;
        }
        // A bitmap of 100 x 100 pixels, set around its edge, its other pixels free 1 to 9
        // pixels from a set one but never farther than the edge (so no jump leaves it); then
        // blocks of 1 to 40 rays from random points of random pixels, along random
        // directions (one in five along an axis).
        let mut rng = SimRng::seed_from_u64(12);
        let cols: i32 = 100;
        let clear: Vec<u8> = (0..cols * cols)
            .map(|p| {
                let (c, r) = (p % cols, p / cols);
                let edge = c.min(r).min(cols - 1 - c).min(cols - 1 - r) as u8;
                rng.random_range(0..10).min(edge)
            })
            .collect();
        let reference: Walker =
            |clear, s, live, d, range, hits| walk_in_lanes::<8>(Walks::turn, clear, s, live, d, range, hits);
        for _ in 0..4_000 {
            let mut starts = Starts::zeroed();
            let (mut dx, mut dy) = (vec![0.0f32; 48], vec![0.0f32; 48]);
            for r in 0..48 {
                (dx[r], dy[r]) = random_direction(&mut rng);
                starts.at[r] = rng.random_range(1..cols - 1) + cols * rng.random_range(1..cols - 1);
                for (axis, d) in [dx[r], dy[r]].into_iter().enumerate() {
                    starts.delta[axis][r] = 2.0 / d.abs();
                    starts.next[axis][r] =
                        if d == 0.0 { f32::INFINITY } else { rng.random_range(0.0..1.0) * starts.delta[axis][r] };
                    starts.per_mm[axis][r] = d.abs() / 2.0;
                    starts.step[axis][r] = index_step(d, [1, cols][axis]);
                }
            }
            let live = rng.random_range(1..=40);
            let range_mm = rng.random_range(10.0..120.0);
            let run = |walker: Walker| {
                let (mut dist, mut cos) = (vec![range_mm; 48], vec![-1.0f32; 48]);
                let seen = walker(&clear, &starts, live, (&dx, &dy), range_mm, (&mut dist, &mut cos));
                (seen, dist.iter().chain(&cos).map(|v| v.to_bits()).collect::<Vec<u32>>())
            };
            // Safety: the CPU has AVX2 (checked above).
            let avx2: Walker =
                |clear, s, live, d, range, hits| unsafe { x86::walk_avx2(clear, s, live, d, range, hits) };
            assert_eq!(run(avx2), run(reference), "{live} rays");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx512_light_of_each_sensor_is_the_generic_one_bit_for_bit() {
        if !is_x86_feature_detected!("avx512f") {
            return;
        }
        // Rays with no hit, hits at 0, within 1 mm, across the range and beyond, infinite
        // and NaN distances, cosines 0 to 1 and −0, both robots' curves and strengths of
        // every lane (the padding's too): the sums of `soa::sensor_light`, bit for bit.
        let mut rng = SimRng::seed_from_u64(10);
        let special = [0.0, -0.0, 0.5, 1.0, 1.0f32.next_up(), 50.0, 120.0, f32::INFINITY, f32::NAN];
        for k in 0..20_000 {
            let (offset, range) = if k % 2 == 0 { (8.9f32, 120.0f32) } else { (0.0, 50.0) };
            let taper = 1.0 / ((range + offset) * (range + offset));
            let mut rays = Rays::new(range);
            let mut strength = [0.0f32; soa::PADDED];
            for (l, strength) in strength.iter_mut().enumerate() {
                rays.dist[l] = if rng.random_range(0..4) == 0 {
                    special[rng.random_range(0..special.len())]
                } else {
                    rng.random_range(0.0..range * 1.2)
                };
                rays.cos[l] =
                    if k % 3 == 0 { [0.0, -0.0, 1.0][rng.random_range(0..3)] } else { rng.random_range(0.0..1.0) };
                *strength = rng.random_range(0.0..200_000.0);
            }
            let bits = |v: [f32; IR_COUNT]| v.map(f32::to_bits);
            let want = bits(soa::sensor_light::<1>(&rays, &strength, (offset, taper)));
            assert_eq!(bits(soa::sensor_light::<8>(&rays, &strength, (offset, taper))), want);
            // Safety: the CPU has AVX-512 (checked above).
            assert_eq!(bits(unsafe { x86::light_avx512(&rays, &strength, (offset, taper)) }), want);
        }
    }

    #[test]
    fn the_bits_of_the_non_negative_rooms_are_those_of_the_comparisons() {
        // Signed zeros, infinities, NaNs and the smallest numbers either side of 0 among
        // random rooms: bit s set just where `room[s] >= 0.0`.
        let special = [0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, -f32::NAN, 1e-45, -1e-45, 3.0, -3.0];
        let mut rng = SimRng::seed_from_u64(4);
        for _ in 0..5000 {
            let room: [f32; IR_COUNT] = std::array::from_fn(|_| special[rng.random_range(0..special.len())]);
            let want = room.iter().enumerate().fold(0, |bits, (s, &r)| bits | (u64::from(r >= 0.0) << s));
            assert_eq!(non_negative_bits(&room), want, "{room:?}");
        }
    }
}
