//! How one seed becomes the seed of each random stream: [`stream_seed`] of a seed and a
//! [`Stream`], the purpose of the stream (an evolution episode of a run, a generation's
//! breeding, a team member of an episode, an episode's sensor noise, ...). Every stream is a
//! pure function of its seed and its purpose, never of the order or the thread that draws
//! it, so the same seed gives the same bytes whatever the thread count.
//!
//! The mixing is SplitMix64's (Steele, Lea and Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014): its finaliser spreads every bit of its input over the output.
//! Each purpose keeps the derivation it always had, so runs, analyses and trajectories made
//! by earlier versions are reproduced bit for bit.

/// SplitMix64's increment, the golden ratio's 64-bit fraction.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;
/// The odd multiplier that spreads each index folded into a stream's state.
const INDEX_MULTIPLIER: u64 = 0xD1B5_4A32_D192_ED03;
/// Mixed into a run's seed for its post-evaluation episodes, so they differ from every
/// evolution episode's.
const POST_EVALUATION_SALT: u64 = 0x5057_4556_414C_0001;
/// Mixed into `analyze`'s master seed for its episodes.
const ANALYSIS_SALT: u64 = 0x5DEE_CE66_D1CE_4E5B;

/// What a random stream is for, with the indices that tell it apart from its siblings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// One evolution episode of a run: its generation (0-based), its individual (index in
    /// the population) and its trial.
    Evolution {
        /// The generation, 0-based.
        generation: u64,
        /// The individual's index in the population.
        individual: u64,
        /// The trial of its evaluation.
        trial: u64,
    },
    /// One post-evaluation episode of a run: the same for every champion of the run, so they
    /// are judged on exactly the same episodes.
    PostEvaluation {
        /// The start's index (the world's file order).
        start: u64,
        /// The trial from that start.
        trial: u64,
    },
    /// The first generation's random population of a run.
    InitialPopulation,
    /// The selection, crossover and mutation that breed generation `generation + 1` from
    /// generation `generation` (0-based).
    Breeding {
        /// The generation bred from, 0-based.
        generation: u32,
    },
    /// One episode of `analyze`: its start and its trial.
    Analysis {
        /// The start's index.
        start: u64,
        /// The trial from that start.
        trial: u64,
    },
    /// The random starts `analyze` draws for a world without any.
    AnalysisStarts,
    /// Robot `index` of a team's episode: robot 0 has the episode's own seed, so a team of
    /// one is the lone robot.
    TeamMember {
        /// The robot's index in the team.
        index: usize,
    },
    /// A team's placement `attempt` (1, 2, ...) in a world whose `scatter` radius the
    /// placement from the episode's own seed did not reach: the seed its robots are then
    /// placed (and driven) from.
    Scatter {
        /// The placement, from 1.
        attempt: u64,
    },
    /// An episode's ambient-light noise.
    Ambient,
    /// An episode's sensor-reading noise.
    Readings,
    /// The robot an episode draws under a variation (its sensor units and motors): a stream
    /// of its own, so an episode without variation draws nothing and is what it always was.
    Variation,
}

/// The seed of the stream `stream` derived from `seed` (a run's seed for the evolution's
/// streams, `analyze`'s master seed, an episode's seed for the episode's own streams).
pub fn stream_seed(seed: u64, stream: Stream) -> u64 {
    match stream {
        Stream::Evolution { generation, individual, trial } => fold(seed ^ GOLDEN, &[generation, individual, trial]),
        Stream::PostEvaluation { start, trial } => {
            fold(seed ^ POST_EVALUATION_SALT ^ GOLDEN, &[u64::MAX, start, trial])
        }
        Stream::InitialPopulation => splitmix(seed ^ 0x5EED_0000_0000_0001),
        Stream::Breeding { generation } => splitmix(seed ^ splitmix(u64::from(generation) + 1)),
        Stream::Analysis { start, trial } => fold(splitmix(seed ^ ANALYSIS_SALT), &[start, trial]),
        Stream::AnalysisStarts => splitmix(seed ^ 0x57A2_75EE_D5EE_D000),
        Stream::TeamMember { index: 0 } => seed,
        Stream::TeamMember { index } => finalise(seed ^ (index as u64).wrapping_mul(GOLDEN)),
        Stream::Scatter { attempt } => fold(seed ^ 0x5CA7_7E12_0F1E_D5EE, &[attempt]),
        Stream::Ambient => seed ^ 0xA3B1_95C4_D2E7_F601,
        Stream::Readings => seed ^ 0x5E4D_17C2_9B08_A36F,
        Stream::Variation => seed ^ 0x7A51_C0DE_4E3F_9B21,
    }
}

/// `state` with each of `indices` mixed in, in order.
fn fold(state: u64, indices: &[u64]) -> u64 {
    indices.iter().fold(state, |h, v| splitmix(h ^ v.wrapping_mul(INDEX_MULTIPLIER)))
}

/// SplitMix64: one step of its state, then its finaliser.
fn splitmix(z: u64) -> u64 {
    finalise(z.wrapping_add(GOLDEN))
}

/// SplitMix64's finaliser (Stafford's Mix13): every input bit reaches every output bit.
fn finalise(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_keep_the_seeds_they_always_had() {
        // SplitMix64's first output from state 0 (its reference implementation).
        assert_eq!(splitmix(0), 0xE220_A839_7B1D_CDAF);
        let s = Stream::Evolution { generation: 2, individual: 3, trial: 0 };
        assert_eq!(stream_seed(1, s), stream_seed(1, s), "a pure function");
        assert_ne!(stream_seed(1, s), stream_seed(1, Stream::Evolution { generation: 2, individual: 3, trial: 1 }));
        assert_ne!(stream_seed(1, s), stream_seed(1, Stream::Evolution { generation: 3, individual: 2, trial: 0 }));
        assert_ne!(stream_seed(1, s), stream_seed(2, s));
        assert_eq!(stream_seed(7, Stream::TeamMember { index: 0 }), 7, "a team of one is the lone robot");
        let members: std::collections::BTreeSet<u64> =
            (0..1000).map(|index| stream_seed(9, Stream::TeamMember { index })).collect();
        assert_eq!(members.len(), 1000);
        // The seeds of the derivations every earlier run used (runs resume, fixtures replay).
        let pinned = [
            (Stream::Evolution { generation: 2, individual: 3, trial: 1 }, 0x9844_d0dc_2289_8fa1),
            (Stream::PostEvaluation { start: 2, trial: 1 }, 0x37e7_e266_12bf_7776),
            (Stream::Analysis { start: 2, trial: 1 }, 0x273b_10a9_56c3_e241),
            (Stream::TeamMember { index: 3 }, 0x382f_f84c_b272_81e9),
            (Stream::Breeding { generation: 4 }, 0xe17b_6d14_7da1_82da),
            (Stream::InitialPopulation, 0xc218_1359_4726_5b09),
            (Stream::AnalysisStarts, 0x95c0_dbf8_7365_f675),
            (Stream::Ambient, 1 ^ 0xA3B1_95C4_D2E7_F601),
        ];
        for (stream, seed) in pinned {
            assert_eq!(stream_seed(1, stream), seed, "{stream:?}");
        }
        let post = stream_seed(1, Stream::PostEvaluation { start: 3, trial: 0 });
        assert_ne!(post, stream_seed(1, Stream::Evolution { generation: u64::MAX, individual: 3, trial: 0 }));
    }
}
