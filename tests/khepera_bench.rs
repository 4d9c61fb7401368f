//! Benchmark (ignored by `cargo test`): the serial backend's per-step cost on a pty with
//! the fake pacing bytes at the baud rate's wire time, and how well the 100 ms tick holds.
//!
//! ```text
//! cargo test --release --test khepera_bench -- --ignored --nocapture
//! ```
//!
//! Prints, per baud rate: N and D round trips (p50, p99) against their wire time, the
//! overhead above it, and the tick jitter (p50, p99, worst) over the run.
#![cfg(feature = "cli")]

mod khepera_common;

use std::time::Duration;

use khepera_common::*;
use yaks::controller::control_step;
use yaks::khepera::driver::{DriverConfig, KheperaRobot};
use yaks::khepera::fake::{Clock, FaultSpec, ServeOptions};
use yaks::khepera::protocol::{Command, StopBits, wire_time};
use yaks::khepera::ticker::quantile;

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn bench(baud: u32, steps: u64) {
    let faults: FaultSpec = "pace".parse().expect("spec");
    let server = fake_server_options(Clock::RealTime, ServeOptions { faults, baud, ..ServeOptions::default() });
    let config = DriverConfig { baud, ..DriverConfig::default() };
    let mut robot = KheperaRobot::open(server.pty_path(), config).expect("open");
    robot.record_round_trips(true);
    let mut c = controller();
    robot.restart_clock();
    // Bytes on the wire per step, from what was exchanged: `N\n` + `n,v0,...,v7\r\n`, and
    // `D,l,r\n` + `d\r\n`.
    let mut wire = Vec::new();
    for _ in 0..steps {
        let s = control_step(&mut robot, &mut c).expect("step");
        let raw = s.raw;
        let n_bytes = 2 + 1 + raw.iter().map(|v| 1 + v.to_string().len()).sum::<usize>() + 2;
        let d_bytes = format!("D,{},{}\n", s.units.0, s.units.1).len() + 3;
        wire.push((wire_time(n_bytes, baud, StopBits::Two), wire_time(d_bytes, baud, StopBits::Two)));
    }
    robot.stop().expect("stop");
    let trips = robot.round_trips();
    let of = |pred: fn(&Command) -> bool| -> Vec<Duration> {
        trips.iter().filter(|(c, _)| pred(c)).map(|(_, d)| *d).collect()
    };
    let n = of(|c| matches!(c, Command::ReadProximity));
    let d = of(|c| matches!(c, Command::SetSpeed { .. }));
    let ticks = robot.tick_stats();
    println!("baud {baud}, {steps} steps at 100 ms, fake pacing bytes (8N2):");
    for (name, v, w) in
        [("N", &n, wire.iter().map(|w| w.0).collect::<Vec<_>>()), ("D", &d, wire.iter().map(|w| w.1).collect())]
    {
        let over: Vec<Duration> = v.iter().zip(&w).map(|(rtt, wire)| rtt.saturating_sub(*wire)).collect();
        println!(
            "  {name} round trip: p50 {:.2} ms, p99 {:.2} ms; wire time p50 {:.2} ms; overhead p50 {:.2} ms, p99 {:.2} ms",
            ms(quantile(v, 0.5)),
            ms(quantile(v, 0.99)),
            ms(quantile(&w, 0.5)),
            ms(quantile(&over, 0.5)),
            ms(quantile(&over, 0.99)),
        );
    }
    let step: Vec<Duration> = n.iter().zip(&d).map(|(a, b)| *a + *b).collect();
    println!("  N + D per step: p50 {:.2} ms, p99 {:.2} ms", ms(quantile(&step, 0.5)), ms(quantile(&step, 0.99)));
    println!(
        "  tick jitter: p50 {:.3} ms, p99 {:.3} ms, worst {:.3} ms; late {} of {}; retries {}",
        ms(ticks.jitter_quantile(0.5)),
        ms(ticks.jitter_quantile(0.99)),
        ms(ticks.worst_jitter),
        ticks.late,
        ticks.ticks,
        robot.stats().retries
    );
    assert_eq!(ticks.late, 0, "a step must fit well inside 100 ms");
}

#[test]
#[ignore = "a 20 s timing benchmark; run with --ignored --nocapture"]
fn per_step_overhead_on_a_paced_pty() {
    bench(38400, 150);
    bench(9600, 50);
}
