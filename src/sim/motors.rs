//! The wheels' motors as a real Khepera's differ from ideal ones: unequal wheels and a speed
//! that follows the command with a lag; and the spread of a robot's units and motors around
//! its description, drawn once an episode, so that evolution does not fit one exact robot.
//!
//! The Khepera's speed controller runs at 100 Hz and brings each wheel to the commanded speed
//! within a few tens of milliseconds, not at once. Modelled as a first-order response: a
//! wheel's speed `v` follows the target `u` (the command times the wheel's gain) as
//! `dv/dt = (u − v) / τ`, integrated exactly within a step. The encoders count what the
//! motors turn (gain and lag included); the motor noise is slip between wheels and floor, so
//! the body moves by that, and the counters do not see it.

use rand::{RngExt, SeedableRng};

use super::SimRng;
use super::sensor::SensorUnits;
use crate::math;
use crate::robot::IR_COUNT;

/// A robot's two motors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motors {
    /// Speed each wheel turns per unit of command, left and right (1: as commanded).
    pub gain: [f64; 2],
    /// Time constant τ of the wheels' response to a new speed, seconds (0: instantaneous).
    pub time_constant_s: f64,
}

impl Motors {
    /// Ideal motors: equal wheels that reach every command at once.
    pub const IDEAL: Self = Self { gain: [1.0, 1.0], time_constant_s: 0.0 };
}

impl Default for Motors {
    fn default() -> Self {
        Self::IDEAL
    }
}

/// A wheel over `dt_s` seconds from speed `now` toward `target` (any unit per second) with
/// time constant `tau_s`: its mean speed over the span, and its speed at the end. With
/// `tau_s` ≤ 0 both are `target` exactly.
pub fn respond(now: f64, target: f64, tau_s: f64, dt_s: f64) -> (f64, f64) {
    if tau_s <= 0.0 || dt_s <= 0.0 {
        return (target, target);
    }
    let decay = math::exp(-dt_s / tau_s);
    let gap = now - target;
    (target + gap * tau_s / dt_s * (1.0 - decay), target + gap * decay)
}

/// How far a robot's sensors and motors may stray from its description in one episode: each
/// quantity is drawn uniform within ± its spread, independently, once an episode. All zero:
/// every episode is the described robot (and nothing is drawn).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Variation {
    /// Relative spread of each sensor's gain (0.1: gain × (1 ± 0.1)).
    pub sensor_gain: f32,
    /// Spread of each sensor's offset, raw units (10: offset ± 10).
    pub sensor_offset_raw: f32,
    /// Relative spread of each wheel's gain.
    pub wheel_gain: f64,
    /// Relative spread of the motors' time constant (0.5: τ × (1 ± 0.5)).
    pub time_constant: f64,
}

impl Variation {
    /// No variation.
    pub const NONE: Self = Self { sensor_gain: 0.0, sensor_offset_raw: 0.0, wheel_gain: 0.0, time_constant: 0.0 };

    /// The spread `evolve --variation typical` uses: about what tells two Kheperas apart (sensor
    /// gains ±15 %, offsets ±15 raw, wheels ±3 %, the lag ±50 %).
    pub const TYPICAL: Self = Self { sensor_gain: 0.15, sensor_offset_raw: 15.0, wheel_gain: 0.03, time_constant: 0.5 };

    /// Read `none`, `typical` ([`Variation::TYPICAL`]) or spreads by name,
    /// `gain=F,offset=RAW,wheels=F,lag=F` (any of them, in any order; the others 0).
    ///
    /// # Errors
    /// What is not understood, or a spread [`Variation::is_valid`] refuses.
    pub fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        let v = match text {
            "none" | "off" => Self::NONE,
            "typical" | "on" => Self::TYPICAL,
            _ => {
                let mut v = Self::NONE;
                for part in text.split(',') {
                    let (name, value) = part.split_once('=').ok_or_else(|| {
                        format!("`{part}`: expected none, typical, or gain=F,offset=RAW,wheels=F,lag=F")
                    })?;
                    let value: f64 = value.trim().parse().map_err(|_| format!("`{part}`: not a number"))?;
                    match name.trim() {
                        "gain" => v.sensor_gain = value as f32,
                        "offset" => v.sensor_offset_raw = value as f32,
                        "wheels" => v.wheel_gain = value,
                        "lag" => v.time_constant = value,
                        other => return Err(format!("unknown spread `{other}`: gain, offset, wheels or lag")),
                    }
                }
                v
            }
        };
        if v.is_valid() {
            Ok(v)
        } else {
            Err(format!(
                "`{text}`: each spread must be a finite number from 0, below 1 for gain, wheels and lag, below 1024 for offset"
            ))
        }
    }

    /// Whether this is no variation at all.
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// Whether every spread is finite, non-negative, and keeps gains and the lag positive.
    pub fn is_valid(&self) -> bool {
        let ok = |x: f64, max: f64| x.is_finite() && (0.0..max).contains(&x);
        ok(f64::from(self.sensor_gain), 1.0)
            && ok(f64::from(self.sensor_offset_raw), 1024.0)
            && ok(self.wheel_gain, 1.0)
            && ok(self.time_constant, 1.0)
    }

    /// The units and motors of one episode's robot, drawn around `units` and `motors` from
    /// a stream of the episode `seed`'s own (so an episode without variation draws nothing
    /// and is what it always was).
    pub fn draw(&self, units: &SensorUnits, motors: &Motors, seed: u64) -> (SensorUnits, Motors) {
        if self.is_none() {
            return (*units, *motors);
        }
        let mut rng = SimRng::seed_from_u64(crate::seed::stream_seed(seed, crate::seed::Stream::Variation));
        let mut spread = |s: f64| if s > 0.0 { rng.random_range(-s..=s) } else { 0.0 };
        let mut u = *units;
        for s in 0..IR_COUNT {
            u.gain[s] *= 1.0 + spread(f64::from(self.sensor_gain)) as f32;
            u.offset_raw[s] += spread(f64::from(self.sensor_offset_raw)) as f32;
        }
        let mut m = *motors;
        for g in &mut m.gain {
            *g *= 1.0 + spread(self.wheel_gain);
        }
        m.time_constant_s *= 1.0 + spread(self.time_constant);
        (u, m)
    }
}

impl std::fmt::Display for Variation {
    /// `none`, or the spreads as [`Variation::parse`] reads them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_none() {
            return f.write_str("none");
        }
        write!(
            f,
            "gain={},offset={},wheels={},lag={}",
            self.sensor_gain, self.sensor_offset_raw, self.wheel_gain, self.time_constant
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_response_integrates_the_first_order_lag() {
        assert_eq!(respond(3.0, 10.0, 0.0, 0.1), (10.0, 10.0));
        // From rest toward 10 with τ = 40 ms over 100 ms: mean 10 (1 − 0.4 (1 − e^−2.5)).
        let (mean, end) = respond(0.0, 10.0, 0.04, 0.1);
        assert!((mean - 10.0 * (1.0 - 0.4 * (1.0 - math::exp(-2.5f64)))).abs() < 1e-12, "{mean}");
        assert!((end - 10.0 * (1.0 - math::exp(-2.5f64))).abs() < 1e-12, "{end}");
        // Ten pieces of 10 ms travel what one piece of 100 ms does.
        let (mut v, mut travel) = (0.0, 0.0);
        for _ in 0..10 {
            let (m, e) = respond(v, 10.0, 0.04, 0.01);
            travel += m * 0.01;
            v = e;
        }
        assert!((travel - mean * 0.1).abs() < 1e-12 && (v - end).abs() < 1e-12);
    }

    #[test]
    fn variation_draws_within_its_spread_and_none_draws_nothing() {
        let (u, m) = Variation::NONE.draw(&SensorUnits::IDEAL, &Motors::IDEAL, 5);
        assert_eq!((u, m), (SensorUnits::IDEAL, Motors::IDEAL));
        let base = Motors { gain: [1.0, 1.0], time_constant_s: 0.04 };
        let v = Variation::TYPICAL;
        let mut differ = 0;
        for seed in 0..200 {
            let (u, m) = v.draw(&SensorUnits::IDEAL, &base, seed);
            assert!(u.gain.iter().all(|g| (0.85..=1.15).contains(g)), "{u:?}");
            assert!(u.offset_raw.iter().all(|o| (-15.0..=15.0).contains(o)), "{u:?}");
            assert!(m.gain.iter().all(|g| (0.97..=1.03).contains(g)), "{m:?}");
            assert!((0.02..=0.06).contains(&m.time_constant_s), "{m:?}");
            assert_eq!(v.draw(&SensorUnits::IDEAL, &base, seed), (u, m), "a seed draws one robot");
            differ += usize::from(u != v.draw(&SensorUnits::IDEAL, &base, seed + 1000).0);
        }
        assert_eq!(differ, 200);
        assert!(v.is_valid() && !Variation { wheel_gain: -0.1, ..v }.is_valid());
        assert!(!Variation { sensor_gain: f32::NAN, ..v }.is_valid());
    }

    #[test]
    fn variation_reads_what_it_writes() {
        for v in [Variation::NONE, Variation::TYPICAL, Variation { wheel_gain: 0.02, ..Variation::NONE }] {
            assert_eq!(Variation::parse(&v.to_string()), Ok(v));
        }
        assert_eq!(Variation::parse("typical"), Ok(Variation::TYPICAL));
        assert_eq!(Variation::parse("lag=0.3"), Ok(Variation { time_constant: 0.3, ..Variation::NONE }));
        assert!(Variation::parse("gain=2").is_err());
        assert!(Variation::parse("speed=1").unwrap_err().contains("unknown spread"));
        assert!(Variation::parse("gain").is_err());
    }
}
