//! Which of the paper's two experiments a run, a network or an analysis is about. Its own
//! room, below both the controller (a `.net` file records the experiment it was evolved for)
//! and the evolution (which scores it: `evolve::fitness`), so neither imports the other.

/// Which experiment: the paper's §4.1 or §4.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// §4.1: move fast and straight, away from walls. Per step V(1 − √Δv)(1 − i) with
    /// V = |V_L| + |V_R| and Δv = |V_L − V_R| (eqs 4.1–4.4).
    AvoidWalls,
    /// §4.2: stay away from walls, find zones. Per step (1 − i), plus the zone visits Z at the
    /// end (eqs 4.5–4.6); zones move when visited.
    Maze,
}

impl Experiment {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::AvoidWalls => "avoid-walls",
            Experiment::Maze => "maze",
        }
    }

    /// The experiment a world is for when nothing else says: the maze if it has zones (the
    /// maze's fitness counts visits to them), else avoid walls.
    pub fn of_world(world: &crate::world::World) -> Self {
        if world.zones.is_empty() { Experiment::AvoidWalls } else { Experiment::Maze }
    }

    /// The experiment of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Experiment::AvoidWalls, Experiment::Maze].into_iter().find(|e| e.name() == name)
    }
}
