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
    K2_OFFSET_MM, K2_RANGE_MM, K2_THRESHOLD_RAW, RANGE_MM, RAYS, THRESHOLD_RAW, WEIGHT_SIGMA_DEG,
};
pub use light::ambient;
pub use sampled::{SampleError, SampleTable, SampledIr};

use super::scene::Obstacle;
use super::{Body, Pose, Scene, SimRng};
use crate::robot::ProximityRaw;

/// A proximity sensor model.
pub trait SensorModel: Send + Sync + std::fmt::Debug {
    /// The raw proximity readings of a robot with `body` at `pose` in `scene`.
    fn proximity(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw);

    /// The raw proximity readings with other robots' bodies, `others` ([`Obstacle::disc`]s),
    /// standing in `scene` too: each is one more round obstacle under the same model.
    /// `others` must hold every body within the body's radius plus [`SensorModel::range_mm`]
    /// of `pose` (more do no harm). With no others this is [`SensorModel::proximity`],
    /// noise draws included. The default ignores `others`: a model that cannot see robots.
    fn proximity_among(
        &self,
        scene: &Scene,
        others: &[Obstacle],
        body: &Body,
        pose: &Pose,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        let _ = others;
        self.proximity(scene, body, pose, rng, out);
    }

    /// How far from the body's edge the model can see anything, mm: the scene must be built
    /// with at least body radius + this reach.
    fn range_mm(&self) -> f32;
}
