//! The transcendental functions every result goes through: the same bits on every CPU.
//!
//! `f64::sin`, `f32::exp` and their kin call the platform's maths library, and glibc picks
//! its build when the program loads: on x86-64 one with fused multiply-adds where the CPU has
//! them, another where it does not. The two differ in the last bit of some results (glibc
//! 2.36: 5,442 of 8 million f64 sines and cosines of headings in (−π, π]), so a run could
//! change its bytes with the machine it runs on. These are the `libm` crate's instead (musl's
//! algorithms in plain Rust): each does the same IEEE operations on every CPU, and Rust never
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

/// e to the power `x`, in single precision (the networks' sigmoid).
#[inline]
pub fn exp_f32(x: f32) -> f32 {
    libm::expf(x)
}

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
