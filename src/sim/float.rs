//! A float's floor that vectorises: the pixel cast's start (each lane's column and row) and
//! the IR read's rounding to raw units (eight readings at once) both take a floor of a small,
//! non-negative float per lane, which the saturating `as i32` would convert lane by lane,
//! with a fix-up for NaN and overflow each.

/// 2²³: adding it to a float in [0, 2²³) rounds that to a whole number, which then fills the
/// mantissa.
const TWO_23: f32 = 8_388_608.0;

/// The floor of `v`, in [0, 2²²) (a point inside a bitmap, in pixels; a reading plus ½), as
/// an integer and as a float, with float operations and a bit cast only. The float is
/// `(v as i32) as f32` exactly, the integer `v as i32`.
#[inline(always)]
pub(crate) fn floor_small(v: f32) -> (i32, f32) {
    // The nearest whole number (exact: `v + 2²³` lies in [2²³, 2²⁴), where floats are the
    // whole numbers), less one where that is above `v`.
    let nearest = (v + TWO_23) - TWO_23;
    let down = nearest - if nearest > v { 1.0 } else { 0.0 };
    ((down + TWO_23).to_bits() as i32 - TWO_23.to_bits() as i32, down)
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;

    #[test]
    fn floor_is_the_truncation_through_i32_over_its_range() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let edges = [0.0, 0.5, 1.0, 1.5, 2.5, 1.0 - f32::EPSILON, 2_047.999_9, 4_194_303.5, 4_194_303.8];
        let random =
            (0..100_000).map(|k| if k % 2 == 0 { rng.random_range(0.0..4096.0) } else { rng.random_range(0.0..4.2e6) });
        for v in edges.into_iter().chain(random).chain((1..4096).map(|k| k as f32)) {
            for v in [v, f32::from_bits(v.to_bits().saturating_sub(1)), f32::from_bits(v.to_bits() + 1)] {
                let (i, f) = floor_small(v);
                assert_eq!((i, f.to_bits()), (v as i32, (v as i32 as f32).to_bits()), "{v}");
            }
        }
    }
}
