//! What a controller reads: the IR proximity sensors (the paper's 8 inputs), the ambient
//! light sensors, or both.

use crate::robot::{IR_COUNT, Proximity, ProximityRaw};

/// An ambient reading in the dark, raw (the Khepera's convention: lower = brighter).
const AMBIENT_DARK_RAW: f32 = 500.0;

/// How far the brightest ambient reading lies below [`AMBIENT_DARK_RAW`], raw: a lamp right
/// in front of a sensor reads about 50.
const AMBIENT_SPAN_RAW: f32 = 450.0;

/// Ambient-light readings normalised so that brighter is larger, in [0, 1], Khepera order:
/// [`brightness`] of the raw readings.
pub type Brightness = [f32; IR_COUNT];

/// The 8 raw ambient readings (about 500 in the dark, down to 50 at a lamp) as a network
/// input: `(500 − raw) / 450`, clamped to [0, 1], so 0 is darkness and 1 a lamp at the
/// sensor.
pub fn brightness(raw: &ProximityRaw) -> Brightness {
    raw.map(|r| ((AMBIENT_DARK_RAW - f32::from(r)) / AMBIENT_SPAN_RAW).clamp(0.0, 1.0))
}

/// Which readings a network takes as its inputs (`evolve --inputs`, the `.net` file's
/// `inputs` line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Inputs {
    /// The 8 IR proximity readings, raw / 1023 (the paper's network).
    #[default]
    Ir,
    /// The 8 ambient-light readings as [`brightness`].
    Light,
    /// 16 inputs: the 8 IR readings, then the 8 ambient ones.
    Both,
}

impl Inputs {
    /// Every kind, in the order of [`Inputs::name`]'s documentation.
    pub const ALL: [Inputs; 3] = [Inputs::Ir, Inputs::Light, Inputs::Both];

    /// The name on the command line and in a `.net` file: `ir`, `light`, `both`.
    pub fn name(self) -> &'static str {
        match self {
            Inputs::Ir => "ir",
            Inputs::Light => "light",
            Inputs::Both => "both",
        }
    }

    /// The kind named `name` ([`Inputs::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == name)
    }

    /// The network's input layer size: 8, 8 or 16.
    pub fn count(self) -> usize {
        match self {
            Inputs::Ir | Inputs::Light => IR_COUNT,
            Inputs::Both => 2 * IR_COUNT,
        }
    }

    /// Whether the ambient-light sensors must be read.
    pub fn ambient(self) -> bool {
        self != Inputs::Ir
    }
}

impl std::fmt::Display for Inputs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a robot's sensors read in a step, as a controller sees them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Senses {
    /// The proximity readings, normalised (raw / 1023).
    pub proximity: Proximity,
    /// The ambient readings as [`brightness`], when the controller asked for them
    /// ([`Inputs::ambient`]); `None` otherwise, and a controller then sees darkness.
    pub ambient: Option<Brightness>,
}

impl Senses {
    /// The input vector `inputs` makes of these readings, into `out` (at least
    /// [`Inputs::count`] long): IR first for [`Inputs::Both`].
    pub fn fill(&self, inputs: Inputs, out: &mut [f32]) {
        let light = self.ambient.unwrap_or_default();
        match inputs {
            Inputs::Ir => out[..IR_COUNT].copy_from_slice(&self.proximity),
            Inputs::Light => out[..IR_COUNT].copy_from_slice(&light),
            Inputs::Both => {
                out[..IR_COUNT].copy_from_slice(&self.proximity);
                out[IR_COUNT..2 * IR_COUNT].copy_from_slice(&light);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brightness_is_zero_in_the_dark_and_one_at_a_lamp() {
        assert_eq!(
            brightness(&[500, 525, 50, 20, 275, 0, 1023, 499]),
            [0.0, 0.0, 1.0, 1.0, 0.5, 1.0, 0.0, 1.0 / 450.0]
        );
        for i in Inputs::ALL {
            assert_eq!(Inputs::from_name(i.name()), Some(i));
        }
        let s = Senses { proximity: [0.5; 8], ambient: Some([1.0; 8]) };
        let mut out = [0.0; 16];
        s.fill(Inputs::Both, &mut out);
        assert_eq!((out[7], out[8]), (0.5, 1.0));
        s.fill(Inputs::Light, &mut out);
        assert_eq!(out[0], 1.0);
    }
}
