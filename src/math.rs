//! The transcendental functions every result goes through: the same bits on every CPU.
//!
//! `f64::sin`, `f32::exp` and their kin call the platform's maths library, and glibc picks
//! its build when the program loads: on x86-64 one with fused multiply-adds where the CPU has
//! them, another where it does not. The two differ in the last bit of some results (glibc
//! 2.36: 5,442 of 8 million f64 sines and cosines of headings in (−π, π]), so a run could
//! change its bytes with the machine it runs on. These are the `libm` crate's instead (musl's
//! algorithms in plain Rust), but for the single-precision exponential, which is ours
//! ([`exp_f32`]): each does the same IEEE operations on every CPU, and Rust never
//! fuses a multiply and an add on its own, so one build gives one result everywhere.
//!
//! Every call goes through here, the pictures' too (one rule, no exceptions to remember):
//! `clippy.toml` refuses the standard library's versions. Angles are in radians.
//! `sqrt` needs nothing here: IEEE rounds it exactly on every CPU.

/// Sine and cosine of `x_rad`, as [`f64::sin_cos`].
#[inline]
pub fn sin_cos(x_rad: f64) -> (f64, f64) {
    libm::sincos(x_rad)
}

/// Sine and cosine of `x_rad`, as [`f32::sin_cos`].
#[inline]
pub fn sin_cos_f32(x_rad: f32) -> (f32, f32) {
    libm::sincosf(x_rad)
}

/// Sine of `x_rad`.
#[inline]
pub fn sin(x_rad: f64) -> f64 {
    libm::sin(x_rad)
}

/// Cosine of `x_rad`.
#[inline]
pub fn cos(x_rad: f64) -> f64 {
    libm::cos(x_rad)
}

/// Sine of `x_rad`, in single precision.
#[inline]
pub fn sin_f32(x_rad: f32) -> f32 {
    libm::sinf(x_rad)
}

/// Cosine of `x_rad`, in single precision.
#[inline]
pub fn cos_f32(x_rad: f32) -> f32 {
    libm::cosf(x_rad)
}

/// e to the power `x`.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// e to the power `x`, in single precision (the networks' sigmoid, six a step), within
/// 0.51 units in the last place.
///
/// Ours rather than `libm::expf`, whose FreeBSD algorithm divides and ran twice the
/// instructions of glibc's: the table method glibc uses too, in plain double operations.
/// x / ln 2 = k / 32 + r / 32 with k an integer and |r| ≤ 1/2; then e^x = 2^(k div 32) ·
/// 2^((k mod 32) / 32) · 2^(r / 32), the middle factor from a table, the last from its
/// cubic Taylor polynomial (relative error under 6·10⁻¹⁰, far below the single-precision
/// rounding at the end).
#[inline]
pub fn exp_f32(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    // e^x overflows single precision above 88.73 and underflows below -103.98.
    if x.abs() > 128.0 {
        return if x > 0.0 { f32::INFINITY } else { 0.0 };
    }
    let z = f64::from(x) * EXP_BY_32;
    let kd = z + EXP_ROUND;
    let k = kd.to_bits();
    let r = z - (kd - EXP_ROUND);
    // k's low five bits pick the table entry; the rest, shifted into the exponent field,
    // scales by 2^(k div 32) (the table entries have (k mod 32) << 47 taken off for this).
    let scale = f64::from_bits(EXP2_BY_32[(k % 32) as usize].wrapping_add(k << 47));
    let p = (EXP_C3 * r + EXP_C2) * (r * r) + (EXP_C1 * r + 1.0);
    (p * scale) as f32
}

/// `1 / (1 + exp_f32(x))` of each of four numbers in single precision, bit for bit: the
/// same operations, four lanes at a time (SSE2, which every x86-64 CPU has, on x86-64; else
/// one after another). A network layer's sigmoids (of −x), every step, where the compiler
/// left the four a chain of scalar calls.
#[inline]
pub fn recip_one_plus_exp_f32_x4(x: [f32; 4]) -> [f32; 4] {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of x86-64 itself: every x86-64 CPU has it.
    unsafe {
        sse2::recip_one_plus_exp_f32_x4(x)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x.map(|x| 1.0 / (1.0 + exp_f32(x)))
    }
}

/// 32 / ln 2: [`exp_f32`]'s x / ln 2 = k / 32 + r / 32 is x · this.
const EXP_BY_32: f64 = 32.0 / std::f64::consts::LN_2;
/// The Taylor coefficients of 2^(r / 32) = e^(r ln 2 / 32).
const EXP_C1: f64 = std::f64::consts::LN_2 / 32.0;
const EXP_C2: f64 = EXP_C1 * EXP_C1 / 2.0;
const EXP_C3: f64 = EXP_C1 * EXP_C1 * EXP_C1 / 6.0;
/// 1.5 · 2^52: adding it rounds a double below 2^51 in size to an integer, held in the low
/// bits of the sum.
const EXP_ROUND: f64 = 6_755_399_441_055_744.0;

#[cfg(target_arch = "x86_64")]
mod sse2 {
    //! [`super::recip_one_plus_exp_f32_x4`] in SSE2 intrinsics (the safety argument is at the call).
    use super::{EXP_BY_32, EXP_C1, EXP_C2, EXP_C3, EXP_ROUND, EXP2_BY_32};
    use std::arch::x86_64::*;

    /// [`super::recip_one_plus_exp_f32_x4`]: [`super::exp_f32`]'s operations on two pairs
    /// of doubles, the table read lane by lane, NaN and the ends past ±128 chosen by masks,
    /// then 1 / (1 + e) on the four singles.
    #[inline]
    #[target_feature(enable = "sse2")]
    pub(super) fn recip_one_plus_exp_f32_x4(x: [f32; 4]) -> [f32; 4] {
        let xs = _mm_set_ps(x[3], x[2], x[1], x[0]);
        let halves = [_mm_cvtps_pd(xs), _mm_cvtps_pd(_mm_movehl_ps(xs, xs))];
        let e = halves.map(|x| {
            let z = _mm_mul_pd(x, _mm_set1_pd(EXP_BY_32));
            let kd = _mm_add_pd(z, _mm_set1_pd(EXP_ROUND));
            let r = _mm_sub_pd(z, _mm_sub_pd(kd, _mm_set1_pd(EXP_ROUND)));
            let k = _mm_castpd_si128(kd);
            let k0 = _mm_cvtsi128_si64(k) as u64;
            let k1 = _mm_cvtsi128_si64(_mm_unpackhi_epi64(k, k)) as u64;
            let table = _mm_set_epi64x(EXP2_BY_32[(k1 % 32) as usize] as i64, EXP2_BY_32[(k0 % 32) as usize] as i64);
            let scale = _mm_castsi128_pd(_mm_add_epi64(table, _mm_slli_epi64::<47>(k)));
            let r2 = _mm_mul_pd(r, r);
            let high = _mm_mul_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(EXP_C3), r), _mm_set1_pd(EXP_C2)), r2);
            let low = _mm_add_pd(_mm_mul_pd(_mm_set1_pd(EXP_C1), r), _mm_set1_pd(1.0));
            _mm_cvtpd_ps(_mm_mul_pd(_mm_add_pd(high, low), scale))
        });
        let e = _mm_movelh_ps(e[0], e[1]);
        let nan = _mm_cmpunord_ps(xs, xs);
        let big = _mm_cmpgt_ps(_mm_andnot_ps(_mm_set1_ps(-0.0), xs), _mm_set1_ps(128.0));
        let end = _mm_and_ps(_mm_cmpgt_ps(xs, _mm_setzero_ps()), _mm_set1_ps(f32::INFINITY));
        let e = _mm_or_ps(_mm_and_ps(big, end), _mm_andnot_ps(big, e));
        let e = _mm_or_ps(_mm_and_ps(nan, xs), _mm_andnot_ps(nan, e));
        let one = _mm_set1_ps(1.0);
        let e = _mm_div_ps(one, _mm_add_ps(one, e));
        [
            _mm_cvtss_f32(e),
            _mm_cvtss_f32(_mm_shuffle_ps::<0b01>(e, e)),
            _mm_cvtss_f32(_mm_movehl_ps(e, e)),
            _mm_cvtss_f32(_mm_shuffle_ps::<0b11>(e, e)),
        ]
    }
}

/// The bits of 2^(i / 32), correctly rounded, less i << 47 (see [`exp_f32`]).
const EXP2_BY_32: [u64; 32] = [
    0x3ff0000000000000,
    0x3fefd9b0d3158574,
    0x3fefb5586cf9890f,
    0x3fef9301d0125b51,
    0x3fef72b83c7d517b,
    0x3fef54873168b9aa,
    0x3fef387a6e756238,
    0x3fef1e9df51fdee1,
    0x3fef06fe0a31b715,
    0x3feef1a7373aa9cb,
    0x3feedea64c123422,
    0x3feece086061892d,
    0x3feebfdad5362a27,
    0x3feeb42b569d4f82,
    0x3feeab07dd485429,
    0x3feea47eb03a5585,
    0x3feea09e667f3bcd,
    0x3fee9f75e8ec5f74,
    0x3feea11473eb0187,
    0x3feea589994cce13,
    0x3feeace5422aa0db,
    0x3feeb737b0cdc5e5,
    0x3feec49182a3f090,
    0x3feed503b23e255d,
    0x3feee89f995ad3ad,
    0x3feeff76f2fb5e47,
    0x3fef199bdd85529c,
    0x3fef3720dcef9069,
    0x3fef5818dcfba487,
    0x3fef7c97337b9b5f,
    0x3fefa4afa2a490da,
    0x3fefd0765b6e4540,
];

/// Natural logarithm of `x`.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Base-2 logarithm of `x`.
#[inline]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// Base-10 logarithm of `x`.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// Base-2 logarithm of `x`, in single precision.
#[inline]
pub fn log2_f32(x: f32) -> f32 {
    libm::log2f(x)
}

/// `base` to the power `exponent`, in single precision.
#[inline]
pub fn powf_f32(base: f32, exponent: f32) -> f32 {
    libm::powf(base, exponent)
}

/// `base` to the power `exponent`.
#[inline]
pub fn powf(base: f64, exponent: f64) -> f64 {
    libm::pow(base, exponent)
}

/// The angle of the vector (`x`, `y`) from the x axis, in (−π, π], as `y.atan2(x)`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// The angle of the vector (`x`, `y`) from the x axis, in single precision.
#[inline]
pub fn atan2_f32(y: f32, x: f32) -> f32 {
    libm::atan2f(y, x)
}

/// The length of the vector (`x`, `y`), without overflow or underflow on the way, as
/// `x.hypot(y)`.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// The length of the vector (`x`, `y`), in single precision.
#[inline]
pub fn hypot_f32(x: f32, y: f32) -> f32 {
    libm::hypotf(x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within two units in the last place of the platform's result: the functions are the
    /// ones named, not merely deterministic.
    #[test]
    fn agree_with_the_platform_to_the_last_bits() {
        #[allow(clippy::disallowed_methods)]
        fn platform(x: f64) -> [f64; 6] {
            [x.sin(), x.cos(), x.exp(), x.abs().ln(), x.atan2(0.7), x.hypot(3.0)]
        }
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        for i in -2000..=2000 {
            let x = f64::from(i) * 0.0041 + 1e-3;
            let (s, c) = sin_cos(x);
            let ours = [s, c, exp(x), ln(x.abs()), atan2(x, 0.7), hypot(x, 3.0)];
            for (k, (a, b)) in ours.iter().zip(platform(x)).enumerate() {
                assert!(ulps(*a, b) <= 2, "function {k} at {x}: {a} against {b}");
            }
            assert_eq!((sin(x), cos(x)), (s, c));
        }
    }

    /// Against the double-precision exponential rounded to single, over every 1117th
    /// single-precision number from -110 to 95 (two million of them) and the edges.
    #[test]
    fn the_single_precision_exponential_is_within_one_unit() {
        let ulps = |a: f32, b: f32| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let (mut off, mut all) = (0, 0);
        for bits in (0..=0x42be_0000u32).step_by(1117).chain((0x8000_0000..=0xc2dc_0000u32).step_by(1117)) {
            let x = f32::from_bits(bits);
            let want = exp(f64::from(x)) as f32;
            let got = exp_f32(x);
            assert!(ulps(got, want) <= 1, "exp_f32({x}) = {got}, want {want}");
            off += usize::from(got != want);
            all += 1;
        }
        // Off only where the exact value is within a hair of a rounding boundary.
        assert!(off * 1000 < all, "{off} of {all} off by one unit");
        println!("{off} of {all} off by one unit");
        assert_eq!(exp_f32(0.0), 1.0);
        assert_eq!(exp_f32(-0.0), 1.0);
        assert_eq!(exp_f32(1.0), std::f32::consts::E);
        assert_eq!(exp_f32(89.0), f32::INFINITY);
        assert_eq!(exp_f32(1e30), f32::INFINITY);
        assert_eq!(exp_f32(-104.0), 0.0);
        assert_eq!(exp_f32(f32::NEG_INFINITY), 0.0);
        assert!(exp_f32(f32::NAN).is_nan());
        assert!(exp_f32(-103.0) > 0.0, "a subnormal result");
    }

    /// Four at a time, each number's `1 / (1 + exp_f32(x))` bit for bit: every 4099th
    /// single-precision number (NaNs, infinities and the saturating ends among them), in
    /// every lane.
    #[test]
    fn the_sigmoids_four_at_a_time_are_the_one_at_a_time_bit_for_bit() {
        let xs: Vec<f32> = (0..=u32::MAX).step_by(4099).map(f32::from_bits).collect();
        for (i, chunk) in xs.windows(4).enumerate().step_by(3) {
            let four = recip_one_plus_exp_f32_x4([chunk[0], chunk[1], chunk[2], chunk[3]]);
            for (x, got) in chunk.iter().zip(four) {
                let one = 1.0 / (1.0 + exp_f32(*x));
                assert_eq!(got.to_bits(), one.to_bits(), "recip_one_plus_exp_f32_x4 at {x} (window {i})");
            }
        }
    }

    #[test]
    fn single_precision_agrees_too() {
        #[allow(clippy::disallowed_methods)]
        fn platform(x: f32) -> [f32; 4] {
            [x.sin(), x.cos(), x.exp(), x.atan2(-0.3)]
        }
        let ulps = |a: f32, b: f32| (a.to_bits() as i32 - b.to_bits() as i32).unsigned_abs();
        for i in -2000..=2000 {
            let x = i as f32 * 0.0041 + 1e-3;
            let (s, c) = sin_cos_f32(x);
            for (k, (a, b)) in [s, c, exp_f32(x), atan2_f32(x, -0.3)].iter().zip(platform(x)).enumerate() {
                assert!(ulps(*a, b) <= 2, "function {k} at {x}: {a} against {b}");
            }
            assert_eq!(cos_f32(x), c);
        }
        assert!((powf(2.0, 0.5) - std::f64::consts::SQRT_2).abs() < 1e-15);
        assert_eq!(log2(8.0), 3.0);
    }
}
