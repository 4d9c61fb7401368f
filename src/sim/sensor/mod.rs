//! IR proximity and ambient-light sensor models.
//!
//! A model turns the robot's pose in a scene into the 8 raw readings (0..=1023, Khepera
//! order) the real robot would report, noise included. Models are shared, read-only, by
//! every episode; randomness comes from the episode's own generator.

mod geometric;
mod light;
mod sampled;

pub use geometric::{
    CONE_HALF_ANGLE_DEG, EVOROBOT_UNIT_GAINS, GAIN_RAW_MM2, GeometricIr, IrCurve, IrNoise, K2_GAIN_RAW_MM2,
    K2_OFFSET_MM, K2_RANGE_MM, K2_THRESHOLD_RAW, RANGE_MM, RAYS, SimdError, SimdLevel, THRESHOLD_RAW, WEIGHT_SIGMA_DEG,
};
pub use light::{Lamps, ambient, blocks_segment};
pub use sampled::{SampleError, SampleTable, SampledIr};

use super::scene::Obstacle;
use super::{Body, Pose, Scene, SimRng};
use crate::robot::{IR_COUNT, ProximityRaw};

/// One robot's own sensor units: what sets each of its eight sensors apart from the model's
/// ideal sensor. A model's signal `v` (raw units, after its threshold, before noise) becomes
/// `gain · v + offset_raw` before the noise and the 10-bit clip: a real Khepera's sensors
/// differ by ±10–20 % in gain, and far from anything each reads a floor of its own (tens of
/// raw, up to about 80 on a Khepera II in a lit room) that the ideal model does not have.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorUnits {
    /// Multiplier of each sensor's signal, Khepera order (1: the model's sensor).
    pub gain: [f32; IR_COUNT],
    /// Reading of each sensor with nothing in range, raw units, Khepera order (0: the model's).
    pub offset_raw: [f32; IR_COUNT],
    /// Scale of the model's noise on each sensor, Khepera order (1: the model's noise; 2:
    /// twice as wide, both its relative and its additive part).
    pub noise: [f32; IR_COUNT],
}

impl SensorUnits {
    /// The model's own sensors: gain 1, no offset. Readings are bit for bit the model's.
    pub const IDEAL: Self = Self { gain: [1.0; IR_COUNT], offset_raw: [0.0; IR_COUNT], noise: [1.0; IR_COUNT] };

    /// Sensor `s`'s reading of signal `v`, before noise.
    #[inline]
    pub fn apply(&self, s: usize, v: f32) -> f32 {
        v * self.gain[s] + self.offset_raw[s]
    }

    /// The noise on sensor `s`: the model's `noise`, scaled by the sensor's own (at scale 1,
    /// exactly the model's).
    #[inline]
    pub fn noise_of(&self, s: usize, noise: &IrNoise) -> IrNoise {
        let k = self.noise[s];
        IrNoise {
            relative: noise.relative * k,
            additive_min_raw: noise.additive_min_raw * k,
            additive_max_raw: noise.additive_max_raw * k,
        }
    }
}

impl Default for SensorUnits {
    fn default() -> Self {
        Self::IDEAL
    }
}

/// A proximity sensor model.
pub trait SensorModel: Send + Sync + std::fmt::Debug {
    /// The raw proximity readings of a robot with `body` at `pose` in `scene`.
    fn proximity(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw);

    /// The raw proximity readings of a robot whose sensors are `units`, with other robots'
    /// bodies, `others` ([`Obstacle::disc`]s), standing in `scene` too: each is one more
    /// round obstacle under the same model. `others` must hold every body within the body's
    /// radius plus [`SensorModel::range_mm`] of `pose` (more do no harm). With no others and
    /// [`SensorUnits::IDEAL`] this is [`SensorModel::proximity`], noise draws included.
    #[allow(clippy::too_many_arguments)]
    fn proximity_among(
        &self,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
        pose: &Pose,
        units: &SensorUnits,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    );

    /// How far from the body's edge the model can see anything, mm: the scene must be built
    /// with at least body radius + this reach.
    fn range_mm(&self) -> f32;
}
