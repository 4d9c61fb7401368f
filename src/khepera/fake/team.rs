//! The Yaks TCP simulator protocol: a team of simulated Kheperas in one world, each driven
//! by the fake Khepera's command interpreter, plus the Yaks commands (UNICEN's page, the
//! protocol reference §8.3):
//!
//! * `*n` selects robot `n` (0-based) for the host that sends it, reply `*n`; an unknown
//!   robot gets `z,No robot n (robots 0 to N-1)` and the selection stays.
//! * `#E` → `#e,<energy>`: the robot's energy, 0..=1, three decimals ([`sim::Team::energy`]:
//!   spent by driving, refilled inside a zone).
//! * `#G` → `#g,<0|1>`: 1 if the robot's body touched a zone within the last step
//!   ([`sim::Team::ground`]): while it is inside one, and for the step that entered a zone
//!   even when that zone moved away at once (a relocated zone).
//! * `#C` → `#c,<heading>`: the compass, whole degrees 0..=359 counter-clockwise from the
//!   arena's +x axis.
//!
//! Every other line goes to the selected robot's [`FakeKhepera`], the same interpreter as
//! `fake-khepera`'s. Each host starts with robot 0 selected; one host may drive every robot
//! with `*n`, or each robot have its own host.
//!
//! Lockstep: the world takes a step when every robot has been given its speeds (`D`) for
//! the step; readings (`N`) are those of the last step. With several robots, a host's `D`
//! is refused (`z,lockstep team of N robots: select one first, *0 to *N-1`) until it has
//! selected a robot: a host that knows nothing of the team would drive robot 0 of a world
//! that never steps. Real time: before every line the
//! server moves every robot by the wall time since it last moved, robot after robot.

use std::collections::BTreeMap;
use std::convert::Infallible;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use super::robot::{Clock, ContinuousRobot, FakeKhepera};
use super::server::Brain;
use crate::khepera::protocol::{Command, Reply};
use crate::robot::MAX_SPEED_LIMIT;
use crate::robot::{ProximityRaw, Robot, StepOutcome};
use crate::sim::sensor::SensorModel;
use crate::sim::{self, Body, Scene, SimConfig, StartChoice, StartError};
use crate::world::World;

/// The world of a team, shared by its robots' interpreters.
#[derive(Debug)]
struct Shared {
    team: sim::Team<'static>,
    /// Lockstep: which robots have been given their speeds for the coming step.
    given: Vec<bool>,
}

/// One robot of a team, as its interpreter sees it: the [`Robot`] of [`FakeKhepera`].
#[derive(Debug)]
pub struct Member {
    shared: Arc<Mutex<Shared>>,
    index: usize,
}

impl Member {
    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Robot for Member {
    type Error = Infallible;

    fn proximity_raw(&mut self) -> Result<ProximityRaw, Infallible> {
        Ok(self.lock().team.proximity(self.index))
    }

    fn ambient_raw(&mut self) -> Result<ProximityRaw, Infallible> {
        Ok(self.lock().team.ambient_raw(self.index))
    }

    fn set_speed_units(&mut self, left: i32, right: i32) -> Result<(), Infallible> {
        self.lock().team.set_speed_units(self.index, left, right);
        Ok(())
    }

    fn max_speed(&self) -> i32 {
        self.lock().team.max_speed()
    }

    /// This robot's speeds are given for the step: the world steps once every robot's are.
    fn step(&mut self) -> Result<StepOutcome, Infallible> {
        let mut shared = self.lock();
        shared.given[self.index] = true;
        let mut hit = false;
        if shared.given.iter().all(|&g| g) {
            hit = shared.team.step()[self.index];
            shared.given.fill(false);
        }
        Ok(StepOutcome { hit })
    }
}

impl ContinuousRobot for Member {
    fn advance_s(&mut self, dt_s: f64) -> Result<(), Infallible> {
        self.lock().team.advance_member_s(self.index, dt_s);
        Ok(())
    }

    fn read_proximity_raw(&mut self) -> Result<ProximityRaw, Infallible> {
        Ok(self.lock().team.read_proximity_raw(self.index))
    }

    fn wheel_travel_pulses(&self) -> (f64, f64) {
        self.lock().team.wheel_travel_pulses(self.index)
    }
}

/// A team served over the Yaks protocol (see the module documentation).
#[derive(Debug)]
pub struct Team {
    shared: Arc<Mutex<Shared>>,
    robots: Vec<FakeKhepera<Member>>,
    /// Each host's selected robot (absent: robot 0).
    selected: BTreeMap<u64, usize>,
}

/// What a line asks of the team.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum YaksCommand {
    /// `*n`.
    Select(u64),
    /// `#E`.
    Energy,
    /// `#G`.
    Ground,
    /// `#C`.
    Compass,
    /// `*` or `#` followed by something else.
    Unknown,
}

/// The Yaks command of a line, `None` for a Khepera command (anything else).
fn yaks_command(line: &[u8]) -> Option<YaksCommand> {
    let end = line.iter().rposition(|&b| b != b'\r' && b != b'\n').map_or(0, |i| i + 1);
    let line = &line[..end];
    match line.split_first() {
        Some((b'*', digits)) => Some(
            std::str::from_utf8(digits)
                .ok()
                .filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
                .and_then(|d| d.parse().ok())
                .map_or(YaksCommand::Unknown, YaksCommand::Select),
        ),
        Some((b'#', rest)) => Some(match rest {
            [b'E' | b'e'] => YaksCommand::Energy,
            [b'G' | b'g'] => YaksCommand::Ground,
            [b'C' | b'c'] => YaksCommand::Compass,
            _ => YaksCommand::Unknown,
        }),
        _ => None,
    }
}

/// A line and CR LF, as every reply ends.
fn line(text: &str) -> Vec<u8> {
    format!("{text}\r\n").into_bytes()
}

impl Team {
    /// Robots in the team.
    pub fn len(&self) -> usize {
        self.robots.len()
    }

    /// Whether the team is empty (never).
    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// Robot `i`'s interpreter.
    pub fn robot(&self, i: usize) -> &FakeKhepera<Member> {
        &self.robots[i]
    }

    /// Run `f` on the team's world (poses, zones, energy).
    pub fn with_team<T>(&self, f: impl FnOnce(&sim::Team<'static>) -> T) -> T {
        f(&self.shared.lock().unwrap_or_else(|p| p.into_inner()).team)
    }

    /// Whether host `connection` must select a robot (`*n`) before its `D` is taken: in a
    /// lockstep team of several robots, where a host that drives only robot 0 (unaware of
    /// the team) would freeze the world, waiting for the others' speeds.
    fn needs_selection(&self, connection: u64) -> bool {
        self.robots.len() > 1 && self.robots[0].clock() == Clock::Lockstep && !self.selected.contains_key(&connection)
    }

    /// The reply to one line from host `connection` at `now`.
    pub fn answer(&mut self, connection: u64, text: &[u8], now: Instant) -> Option<Vec<u8>> {
        for r in &mut self.robots {
            let Ok(()) = r.catch_up_to(now);
        }
        let selected = self.selected.get(&connection).copied().unwrap_or(0);
        let Some(command) = yaks_command(text) else {
            if self.needs_selection(connection) && matches!(Command::parse(text), Ok(Command::SetSpeed { .. })) {
                let n = self.robots.len();
                return Some(
                    Reply::Error(format!(
                        "lockstep team of {n} robots: select one first, *0 to *{} (drive --robot K)",
                        n - 1
                    ))
                    .encode(),
                );
            }
            let Ok(reply) = self.robots[selected].answer(text, now);
            return reply.map(|r| r.encode());
        };
        let shared = self.shared.lock().unwrap_or_else(|p| p.into_inner());
        let team = &shared.team;
        Some(match command {
            YaksCommand::Select(n) => match usize::try_from(n).ok().filter(|&n| n < self.robots.len()) {
                Some(n) => {
                    drop(shared);
                    self.selected.insert(connection, n);
                    // A `D` after a selection is a new command, not a retry of the last one.
                    self.robots[n].hang_up();
                    line(&format!("*{n}"))
                }
                None => Reply::Error(format!("No robot {n} (robots 0 to {})", self.robots.len() - 1)).encode(),
            },
            YaksCommand::Energy => line(&format!("#e,{:.3}", team.energy(selected))),
            YaksCommand::Ground => line(&format!("#g,{}", u8::from(team.ground(selected)))),
            YaksCommand::Compass => {
                let deg = team.pose(selected).heading_rad.to_degrees().rem_euclid(360.0).round() as u32 % 360;
                line(&format!("#c,{deg}"))
            }
            YaksCommand::Unknown => Reply::CommandNotFound.encode(),
        })
    }
}

impl Brain for Team {
    fn answer_on(&mut self, connection: u64, line: &[u8], now: Instant) -> Option<Vec<u8>> {
        self.answer(connection, line, now)
    }

    fn hang_up_on(&mut self, connection: u64) {
        let selected = self.selected.remove(&connection).unwrap_or(0);
        self.robots[selected].hang_up();
    }

    fn steps(&self) -> u64 {
        self.robots.iter().map(FakeKhepera::steps).min().unwrap_or(0)
    }

    fn speeds(&self) -> (i32, i32) {
        self.robots[0].speeds()
    }
}

/// A team of `robots` fake Kheperas in `world`, built as [`super::simulated`] builds one
/// (the world, scene and model leaked; full speed the BIOS's 127): robot 0 is the robot
/// [`super::simulated`] would make with the same arguments, so a team of one in lockstep
/// gives the same episode.
pub fn team(
    world: World,
    ir: Box<dyn SensorModel>,
    config: SimConfig,
    robots: usize,
    start: StartChoice,
    seed: u64,
    clock: Clock,
) -> Result<Team, StartError> {
    let ir: &'static dyn SensorModel = Box::leak(ir);
    let world: &'static World = Box::leak(Box::new(world));
    let scene: &'static Scene = Box::leak(Box::new(Scene::new(world, Body::new(config.model).scene_reach_mm(ir))));
    let config = SimConfig { max_speed: MAX_SPEED_LIMIT, ..config };
    let team = sim::Team::new(world, scene, ir, config, robots, start, seed)?;
    let n = team.len();
    let shared = Arc::new(Mutex::new(Shared { team, given: vec![false; n] }));
    let robots = (0..n).map(|index| FakeKhepera::new(Member { shared: Arc::clone(&shared), index }, clock)).collect();
    Ok(Team { shared, robots, selected: BTreeMap::new() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::sensor::GeometricIr;

    /// A team of `robots` in the world `text`, from start 0.
    fn served(text: &str, config: SimConfig, robots: usize, clock: Clock) -> Team {
        let world = crate::world::parse_bytes("t", text.as_bytes()).expect("world").0;
        team(world, Box::new(GeometricIr::default()), config, robots, StartChoice::Index(0), 1, clock).expect("start")
    }

    /// Two robots in an empty 1 m arena, facing +x, robot 0 inside a zone, robot 1 not.
    fn two(clock: Clock) -> Team {
        let text = "arena 1000 1000\nstart 200 500 0\nstart 700 500 0\nzone 200 500 60\n";
        served(text, SimConfig::default(), 2, clock)
    }

    fn say(t: &mut Team, connection: u64, text: &str) -> String {
        let reply = t.answer(connection, text.as_bytes(), Instant::now()).expect("a reply");
        String::from_utf8(reply).expect("text").trim_end().to_string()
    }

    #[test]
    fn selection_ground_compass_and_errors() {
        let mut t = two(Clock::Lockstep);
        assert_eq!(say(&mut t, 1, "#G"), "#g,1");
        assert_eq!(say(&mut t, 1, "*1"), "*1");
        assert_eq!(say(&mut t, 1, "#G"), "#g,0");
        assert_eq!(say(&mut t, 1, "#C"), "#c,0");
        // Another host has its own selection.
        assert_eq!(say(&mut t, 2, "#G"), "#g,1");
        assert_eq!(say(&mut t, 1, "*2"), "z,No robot 2 (robots 0 to 1)");
        assert_eq!(say(&mut t, 1, "#G"), "#g,0", "the selection stays");
        assert_eq!(say(&mut t, 1, "*x"), "Command not found");
        assert_eq!(say(&mut t, 1, "#Q"), "Command not found");
        assert_eq!(say(&mut t, 1, "E"), "e,0,0");
        assert_eq!(say(&mut t, 1, "#E"), "#e,1.000");
    }

    #[test]
    fn lockstep_steps_when_every_robot_has_its_speeds() {
        let mut t = two(Clock::Lockstep);
        assert_eq!(
            say(&mut t, 1, "D,-5,5"),
            "z,lockstep team of 2 robots: select one first, *0 to *1 (drive --robot K)"
        );
        assert_eq!(say(&mut t, 1, "*0"), "*0");
        assert_eq!(say(&mut t, 1, "D,-5,5"), "d");
        assert_eq!(t.with_team(|s| s.pose(0).heading_rad), 0.0, "robot 1 has no speeds yet");
        assert_eq!(say(&mut t, 1, "*1"), "*1");
        assert_eq!(say(&mut t, 1, "D,10,10"), "d");
        let (h, x) = t.with_team(|s| (s.pose(0).heading_rad, s.pose(1).x_mm));
        assert!(h > 0.0 && x > 700.0, "{h} {x}");
        // The compass turns with robot 0 (counter-clockwise), energy drains with driving.
        assert_eq!(say(&mut t, 1, "*0"), "*0");
        let deg: u32 = say(&mut t, 1, "#C")[3..].parse().expect("degrees");
        assert_eq!(f64::from(deg), h.to_degrees().round());
        // The same speeds again after a selection are a new step, not a retry.
        assert_eq!(say(&mut t, 1, "D,-5,5"), "d");
        assert_eq!(say(&mut t, 1, "*1"), "*1");
        assert_eq!(say(&mut t, 1, "D,10,10"), "d");
        assert_eq!(t.with_team(|s| s.steps(1)), 2);
        let energy: f64 = say(&mut t, 1, "#E")[3..].parse().expect("energy");
        // 2 steps of 0.1 s at 10 units: 16.7 mm rolled, of 10 m.
        assert!((energy - (1.0 - 16.667 / 10_000.0)).abs() < 1e-3, "{energy}");
    }

    /// The position counters count what the wheels turned: in lockstep nothing until the
    /// world steps, then each robot's own step, whichever robot's `D` stepped the world.
    #[test]
    fn lockstep_odometry_follows_the_world() {
        let mut t = two(Clock::Lockstep);
        assert_eq!(say(&mut t, 1, "*0"), "*0");
        assert_eq!(say(&mut t, 1, "D,10,10"), "d");
        assert_eq!(say(&mut t, 1, "H"), "h,0,0", "the world has not stepped");
        assert_eq!(say(&mut t, 1, "D,10,10"), "d");
        assert_eq!(say(&mut t, 1, "H"), "h,0,0", "robot 1 still has no speeds");
        assert_eq!(say(&mut t, 1, "*1"), "*1");
        assert_eq!(say(&mut t, 1, "D,5,-5"), "d");
        // 10 units for 10 slices of 10 ms; 5 for robot 1.
        assert_eq!(say(&mut t, 1, "H"), "h,50,-50");
        assert_eq!(say(&mut t, 1, "*0"), "*0");
        assert_eq!(say(&mut t, 1, "H"), "h,100,100", "robot 0 moved when robot 1's D stepped the world");
        assert_eq!(say(&mut t, 1, "G,7,7"), "g");
        assert_eq!(say(&mut t, 1, "H"), "h,7,7");
    }

    #[test]
    fn energy_refills_in_a_zone() {
        let mut t = two(Clock::Lockstep);
        // Robot 0 turns in place inside the zone: it spends 4.2 mm a step and gains 0.01.
        for _ in 0..5 {
            say(&mut t, 1, "*0");
            say(&mut t, 1, "D,-5,5");
            say(&mut t, 1, "*1");
            say(&mut t, 1, "D,-5,5");
        }
        assert_eq!(say(&mut t, 1, "#E"), format!("#e,{:.3}", 1.0 - 5.0 * 4.1667 / 10_000.0));
        assert_eq!(say(&mut t, 1, "*0"), "*0");
        assert_eq!(say(&mut t, 1, "#E"), "#e,1.000", "full: refilled as fast as spent, capped at 1");
        t.with_team(|s| assert!(s.ground(0) && !s.ground(1)));
    }

    /// A relocated zone moves away in the step that enters it: the ground sensor still
    /// reads 1 for that step, and the step refills the energy.
    #[test]
    fn ground_sees_the_entry_into_a_zone_that_moves_away() {
        let text = "arena 1000 1000\nstart 400 500 0\nzone 600 500 60\n";
        let config = SimConfig { relocate_zones: true, motor_noise: 0.0, ..SimConfig::default() };
        let mut t = served(text, config, 1, Clock::Lockstep);
        let mut grounds = Vec::new();
        for _ in 0..9 {
            assert_eq!(say(&mut t, 1, "D,20,20"), "d");
            // A line to the robot between two `D`s, so the second is not a retry.
            assert!(say(&mut t, 1, "N").starts_with("n,"));
            grounds.push(say(&mut t, 1, "#G"));
        }
        // 16.7 mm a step: the body (35 mm) touches the zone (60 mm) after 105 mm, at step 7.
        let mut want = vec!["#g,0"; 9];
        want[6] = "#g,1";
        assert_eq!(grounds, want);
        let (visits, centre) = t.with_team(|s| (s.zone_visits(), s.zones().states()[0].center));
        assert_eq!(visits, 1);
        assert!(centre.distance(parry2d::math::Vector::new(600.0, 500.0)) > 1.0, "the zone moved: {centre:?}");
        // 9 steps spent, one refilled (0.1 s at 0.1 a second).
        let energy: f64 = say(&mut t, 1, "#E")[3..].parse().expect("energy");
        assert!((energy - (1.0 - 9.0 * 16.667 / 10_000.0 + 0.01)).abs() < 1e-3, "{energy}");
    }
}
