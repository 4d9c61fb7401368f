//! Which experiment a run, a network or an analysis is about: the paper's two (§4.1, §4.2)
//! and the two collective ones its §5 plans ("a group of robots able to display collective
//! behaviour"). Its own room, below the world (a world file may name its experiment), the controller (a `.net` file records the
//! experiment it was evolved for) and the evolution (which scores it: `evolve::fitness`), so
//! neither imports the other. So do [`ChampionScore`], how a world's champions are judged, and
//! [`FlockGain`], how its flock's fitness pays the group's travel.

/// Which experiment: the paper's §4.1 or §4.2, or a team's aggregation or flock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// §4.1: move fast and straight, away from walls. Per step V(1 − √Δv)(1 − i) with
    /// V = |V_L| + |V_R| and Δv = |V_L − V_R| (eqs 4.1–4.4).
    AvoidWalls,
    /// §4.2: stay away from walls, find zones. Per step (1 − i), plus the zone visits Z at the
    /// end (eqs 4.5–4.6); zones move when visited.
    Maze,
    /// A team scattered in a hall gathers, without collisions: per step the shrinking of the
    /// group's radius times the share of robots that have not hit (`evolve::fitness`).
    Aggregation,
    /// A team keeps together while its centre travels: per step cohesion × the centre's
    /// speed × the robots' (1 − i) (`evolve::fitness`).
    Flock,
}

impl Experiment {
    /// Every experiment, in the order of the command line's list.
    pub const ALL: [Experiment; 4] =
        [Experiment::AvoidWalls, Experiment::Maze, Experiment::Aggregation, Experiment::Flock];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::AvoidWalls => "avoid-walls",
            Experiment::Maze => "maze",
            Experiment::Aggregation => "aggregation",
            Experiment::Flock => "flock",
        }
    }

    /// The experiment of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// Whether the fitness is a team's, of the group's poses (aggregation, flock), rather than
    /// the mean of each robot's own.
    pub fn is_collective(self) -> bool {
        matches!(self, Experiment::Aggregation | Experiment::Flock)
    }
}

/// How a run's post-evaluated candidates are compared to choose each generation's champion,
/// and so the run's (`best.net`): a world's `champion-score` statement, the mean when it
/// has none. The scores are over the episodes of `Evaluator::post_episodes` (`trials` from
/// each start of the world).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChampionScore {
    /// The mean fitness over every episode: good on average over the starts.
    #[default]
    Mean,
    /// The mean fitness of the episodes from the candidate's worst start: good from every
    /// start, the champion of a world where one bad start makes a controller fail.
    WorstStart,
}

impl ChampionScore {
    /// Every way, in the order of the world format's list.
    pub const ALL: [ChampionScore; 2] = [ChampionScore::Mean, ChampionScore::WorstStart];

    /// The name used in world files.
    pub fn name(self) -> &'static str {
        match self {
            ChampionScore::Mean => "mean",
            ChampionScore::WorstStart => "worst-start",
        }
    }
}

/// How the flock's fitness pays the group's travel: a world's `flock-gain` statement, the
/// centre's speed when it has none (`evolve::fitness` gives the formulas).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FlockGain {
    /// Per step cohesion × the centre's speed over the window × the robots' (1 − i).
    #[default]
    Speed,
    /// The episode's mean of cohesion × the robots' (1 − i), times the centre's distance from
    /// its start at the end over the distance of the episode at full speed (Baldassarre, Nolfi
    /// and Parisi 2003: compactness and distance).
    Distance,
}

impl FlockGain {
    /// Every gain, in the order of the world format's list.
    pub const ALL: [FlockGain; 2] = [FlockGain::Speed, FlockGain::Distance];

    /// The name used in world files.
    pub fn name(self) -> &'static str {
        match self {
            FlockGain::Speed => "speed",
            FlockGain::Distance => "distance",
        }
    }
}
