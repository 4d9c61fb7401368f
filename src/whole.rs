//! Whole-number options as the CLI's flags and the Python keywords both take them: one range
//! check and one message, so that a value outside its type's range (a negative count, a
//! number too large) is refused with the same words everywhere.

/// An integer type an option is read into, with its range.
pub trait Whole: TryFrom<i128> {
    /// The least value.
    const MIN: i128;
    /// The greatest value.
    const MAX: i128;
}

macro_rules! whole_types {
    ($($t:ty),*) => {$(
        impl Whole for $t {
            const MIN: i128 = <$t>::MIN as i128;
            const MAX: i128 = <$t>::MAX as i128;
        }
    )*};
}
whole_types!(u8, u16, u32, u64, usize, i32, i64);

/// A value that is not a whole number within its option's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("must be a whole number from {min} to {max}")]
pub struct NotWhole {
    /// The least value allowed.
    pub min: i128,
    /// The greatest value allowed.
    pub max: i128,
}

/// `value` as a `T`, or what is allowed.
///
/// # Errors
/// `value` is outside `T`'s range.
pub fn whole<T: Whole>(value: i128) -> Result<T, NotWhole> {
    T::try_from(value).map_err(|_| NotWhole { min: T::MIN, max: T::MAX })
}

/// `text` (decimal) as a `T`, or what is allowed: the value parser of the CLI's whole-number
/// flags (clap's own says "invalid digit found in string" for `-1`).
///
/// # Errors
/// `text` is not a whole number, or is outside `T`'s range.
pub fn parse_whole<T: Whole>(text: &str) -> Result<T, NotWhole> {
    text.parse::<i128>().map_err(|_| NotWhole { min: T::MIN, max: T::MAX }).and_then(whole)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_outside_the_type_says_what_is_allowed() {
        assert_eq!(parse_whole::<u32>("7"), Ok(7));
        assert_eq!(parse_whole::<i32>("-7"), Ok(-7));
        let u32_range = NotWhole { min: 0, max: 4_294_967_295 };
        for text in ["-1", "4294967296", "1.5", "", "seven"] {
            assert_eq!(parse_whole::<u32>(text), Err(u32_range), "{text:?}");
        }
        assert_eq!(
            whole::<u64>(-1).map_err(|e| e.to_string()),
            Err("must be a whole number from 0 to 18446744073709551615".into())
        );
    }
}
