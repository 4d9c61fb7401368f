//! The checks the fuzz targets run on each input, shared with `tests/fuzz_regressions.rs`,
//! which replays every input the fuzzer ever found (`tools/fuzz/regressions/TARGET/`).
//! Each check panics only on a real defect: a parser panicking, or an accepted input that a
//! later stage (simulation, drawing, writing back) cannot handle.

#![allow(dead_code)]

use yaks::controller::NetFile;
use yaks::evolve::checkpoint as ckpt;
use yaks::evolve::config::RunConfig;
use yaks::khepera::protocol::{Command, LineFramer, decode_reply};
use yaks::render::csv::{parse_log, parse_trajectory};
use yaks::render::{PictureOptions, fitness_svg, path_fit, svg_to_png, world_svg};
use yaks::robot::Robot;
use yaks::sim::sensor::{GeometricIr, SensorModel};
use yaks::sim::{Body, Model, RobotSpec, Scene, SimConfig, SimRobot, StartChoice};
use yaks::world::World;

/// Any bytes as a world file (either format, detected as `world check` does). A world that is
/// accepted must also build its scene, run a few simulated steps, print its diagnostics and draw
/// (SVG and PNG): `world check` ok means every command runs it.
pub fn world(data: &[u8]) {
    let world = match yaks::world::parse_bytes("fuzz.world", data) {
        Ok((world, _)) => world,
        Err(diagnostics) => {
            let _ = diagnostics.to_string();
            return;
        }
    };
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::new(Model::KheperaII).radius_mm() + ir.range_mm());
    if let Ok(mut robot) = SimRobot::new(&world, &scene, &ir, SimConfig::default(), StartChoice::Random, 1) {
        let _ = robot.set_speed_units(10, 7);
        for _ in 0..5 {
            let _ = robot.step();
        }
    }
    let svg = world_svg(&world, &[], &PictureOptions::default());
    let _ = svg_to_png(&svg, 0.25);
    // `world convert` output must read back, but for a KSim world with no room for the robot,
    // which imports (to be drawn) and which the Yaks-style format refuses (`convert` says so).
    if world.starts.is_empty() && yaks::world::limits::free_place(&world).is_none() {
        return;
    }
    let text = yaks::world::yaks_style::write(&world);
    if let Err(d) = yaks::world::parse_bytes("converted.world", text.as_bytes()) {
        panic!("an accepted world, written out, does not read back:\n{d}\n{text}");
    }
}

/// Any text as a Khepera Simulator 2.0 world, whatever the format detection would say.
pub fn ksim(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        match yaks::world::ksim::parse("fuzz.world", text) {
            Ok(world) => {
                let _ = yaks::world::yaks_style::write(&world);
            }
            Err(diagnostics) => {
                let _ = diagnostics.to_string();
            }
        }
    }
}

/// Any bytes as a `.net` file; one that loads must write back to a file that loads the same.
pub fn netfile(data: &[u8]) {
    if let Ok(net) = NetFile::parse_bytes(data) {
        let again = NetFile::parse(&net.write()).expect("a written .net reads back");
        assert_eq!(again.write(), net.write());
    }
}

/// Any text as a trajectory CSV and as an evolution log; a trajectory that reads must draw.
pub fn csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(t) = parse_trajectory("fuzz.csv", "fuzz".into(), text) {
        let world = World::empty(1000.0, 1000.0);
        let _ = path_fit(&world, &t);
        let svg = world_svg(&world, std::slice::from_ref(&t), &PictureOptions::default());
        let _ = svg_to_png(&svg, 0.25);
    }
    if let Ok(log) = parse_log("log.csv", "fuzz".into(), text) {
        let _ = fitness_svg(std::slice::from_ref(&log), &Default::default());
    }
}

/// Any text as an evolution checkpoint; one that reads must write back to the same state.
pub fn checkpoint(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(state) = ckpt::parse("checkpoint", text) {
        let again = ckpt::parse("checkpoint", &ckpt::write(&state)).expect("a written checkpoint reads back");
        assert_eq!(ckpt::write(&again), ckpt::write(&state));
    }
}

/// Any text as a run folder's `config`; one that reads must write back to the same settings.
pub fn config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // A config from before the robot lines names a robot file's copy: any robot will do.
    let copy = |_: &str| Ok(RobotSpec::khepera2());
    if let Ok(config) = RunConfig::from_text(text, copy) {
        let again = RunConfig::from_text(&config.to_text(), copy).expect("a written config reads back");
        assert_eq!(again.to_text(), config.to_text());
    }
}

/// Any bytes on the serial line: framed into lines both ways, parsed as commands (the fake
/// robot's side) and decoded as the reply to each kind of command (the driver's side).
pub fn protocol(data: &[u8]) {
    let expected = [
        Command::ReadProximity,
        Command::SetSpeed { left: 1, right: -1 },
        Command::ReadSpeed,
        Command::ReadPosition,
        Command::ReadVersion,
        Command::ReadAmbient,
    ];
    for framer in [LineFramer::for_replies(), LineFramer::for_commands()] {
        let mut framer = framer;
        for line in framer.push(data).into_iter().flatten() {
            if let Ok(command) = Command::parse(&line) {
                let _ = command.encode();
            }
            for e in &expected {
                if let Ok(reply) = decode_reply(e, &line) {
                    let _ = reply.encode();
                }
            }
        }
    }
}
