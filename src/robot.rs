//! The one interface every controller is run through, in simulation or on the real robot.
//!
//! Both backends quantise as the Khepera does: proximity readings are integers 0..=1023
//! (higher = closer), wheel speeds are integer pulse units (1 unit = 1 encoder pulse per
//! 10 ms; a pulse is 1/12 mm, so 1 unit is about 8 mm/s). Controllers see the normalised
//! values, so a network meets the same numbers in the simulator and on the robot.

/// Number of IR proximity / ambient-light sensors, in the Khepera order: 0 left 90°, 1 left
/// 45°, 2 front left, 3 front right, 4 right 45°, 5 right 90°, 6 back right, 7 back left.
pub const IR_COUNT: usize = 8;

/// Largest raw proximity or ambient reading (10-bit).
pub const IR_RAW_MAX: u16 = 1023;

/// One control step, seconds.
pub const STEP_S: f64 = 0.1;

/// Distance per encoder pulse, mm (Khepera I and II).
pub const PULSE_MM: f64 = 1.0 / 12.0;

/// The time a speed unit is per, s: a wheel at speed v turns v encoder pulses in it.
pub const SPEED_UNIT_S: f64 = 0.01;

/// Speed of 1 pulse unit, mm/s: one pulse per 10 ms.
pub const UNIT_MM_PER_S: f64 = PULSE_MM * 100.0;

/// Default full speed, pulse units (Yaks and KSim use ±10).
pub const DEFAULT_MAX_SPEED: i32 = 10;

/// Largest full speed, pulse units (pulses per 10 ms, about 1 m/s): the Khepera's practical
/// wheel speed limit for `D`, above which its behaviour is undocumented. The one limit of every
/// full speed: the simulator's, the driver's and the fake robot's.
pub const MAX_SPEED_LIMIT: i32 = 127;

/// A full speed outside 1..=[`MAX_SPEED_LIMIT`] pulse units (held wide: a front end may be
/// given a number no `i32` holds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("full speed must be 1 to {MAX_SPEED_LIMIT} pulse units, not {0}")]
pub struct MaxSpeedError(pub i128);

/// `max_speed` if it is a full speed a robot can have, 1..=[`MAX_SPEED_LIMIT`] pulse units: the
/// one check of every front end's full speed (flags, Python, robot files).
///
/// # Errors
/// It is not.
pub fn check_max_speed(max_speed: i32) -> Result<i32, MaxSpeedError> {
    if (1..=MAX_SPEED_LIMIT).contains(&max_speed) { Ok(max_speed) } else { Err(MaxSpeedError(max_speed.into())) }
}

/// `max_speed` brought into 1..=[`MAX_SPEED_LIMIT`]: what the simulator and the driver run at
/// when given a full speed no front end checked.
pub fn clamp_max_speed(max_speed: i32) -> i32 {
    max_speed.clamp(1, MAX_SPEED_LIMIT)
}

/// Raw proximity readings, Khepera order.
pub type ProximityRaw = [u16; IR_COUNT];

/// Normalised proximity readings in [0, 1] (raw / 1023), Khepera order.
pub type Proximity = [f32; IR_COUNT];

/// Normalise raw readings to [0, 1].
pub fn normalise(raw: &ProximityRaw) -> Proximity {
    raw.map(|r| f32::from(r.min(IR_RAW_MAX)) / f32::from(IR_RAW_MAX))
}

/// A wheel speed in [-0.5, 0.5] (0.5 = full speed forward, as in the paper) to pulse units,
/// rounded to the nearest unit, with full speed = `max_speed` units. Out-of-range and NaN
/// speeds are clamped (NaN stops the wheel).
pub fn speed_to_units(speed: f32, max_speed: i32) -> i32 {
    if speed.is_nan() {
        return 0;
    }
    round_to_i32(speed.clamp(-0.5, 0.5) * 2.0 * max_speed as f32)
}

/// `x.round() as i32` (halves away from zero) for `|x| ≤ 2³¹`, without `f32::round`'s
/// library call (a robot-step rounds two speeds): `x` less its truncation is exact there
/// (below 2²⁴ the two share a binade or the truncation is 0; above, `x` is a whole number).
#[inline]
fn round_to_i32(x: f32) -> i32 {
    let whole = x as i32;
    let frac = x - whole as f32;
    whole.saturating_add(i32::from(frac >= 0.5) - i32::from(frac <= -0.5))
}

/// Wheel speeds of which one at least is not a finite number.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("wheel speeds must be finite numbers, not ({0}, {1})")]
pub struct SpeedError(pub f32, pub f32);

/// `(left, right)` if both are finite: the one check of the wheel speeds a caller gives
/// (Python's `Simulator.step`, `BatchSimulator.step`, `Khepera.set_speeds`), where NaN or
/// an infinity is a mistake to report, not a speed to clamp.
///
/// # Errors
/// One of them is NaN or infinite.
pub fn check_speeds(left: f32, right: f32) -> Result<(f32, f32), SpeedError> {
    if left.is_finite() && right.is_finite() { Ok((left, right)) } else { Err(SpeedError(left, right)) }
}

/// What happened during one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepOutcome {
    /// The robot touched an obstacle during the step (and stopped at the contact).
    pub hit: bool,
}

/// A Khepera: read the sensors, set the wheels, advance one 100 ms control step.
pub trait Robot {
    /// What can go wrong (nothing, for the simulator).
    type Error: std::error::Error + Send + Sync + 'static;

    /// The 8 proximity readings, 0..=1023, as measured at the start of the current step.
    fn proximity_raw(&mut self) -> Result<ProximityRaw, Self::Error>;

    /// The 8 ambient-light readings, 0..=1023 (about 500 in the dark, lower = brighter).
    fn ambient_raw(&mut self) -> Result<ProximityRaw, Self::Error>;

    /// Set the wheel speeds in pulse units; values beyond ±[`Robot::max_speed`] are clamped.
    fn set_speed_units(&mut self, left: i32, right: i32) -> Result<(), Self::Error>;

    /// Full speed, pulse units: what a speed of 0.5 becomes.
    fn max_speed(&self) -> i32;

    /// Advance one control step: the simulator integrates 100 ms, the real robot waits for the tick.
    fn step(&mut self) -> Result<StepOutcome, Self::Error>;

    /// The proximity readings normalised to [0, 1].
    fn proximity(&mut self) -> Result<Proximity, Self::Error> {
        self.proximity_raw().map(|r| normalise(&r))
    }

    /// Set the wheel speeds in [-0.5, 0.5]; returns the pulse units sent.
    fn set_speeds(&mut self, left: f32, right: f32) -> Result<(i32, i32), Self::Error> {
        let m = self.max_speed();
        let (l, r) = (speed_to_units(left, m), speed_to_units(right, m));
        self.set_speed_units(l, r)?;
        Ok((l, r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_quantise_to_pulse_units() {
        assert_eq!(speed_to_units(0.5, 10), 10);
        assert_eq!(speed_to_units(-0.5, 10), -10);
        assert_eq!(speed_to_units(0.26, 10), 5);
        assert_eq!(speed_to_units(0.24, 10), 5);
        assert_eq!(speed_to_units(0.22, 10), 4);
        assert_eq!(speed_to_units(3.0, 127), 127);
        assert_eq!(speed_to_units(f32::NAN, 10), 0);
        assert!((UNIT_MM_PER_S - 8.333).abs() < 1e-3);
    }

    #[test]
    fn rounding_is_f32_round() {
        // Halves, their neighbours, whole numbers and the ends of the range.
        let mut xs = vec![0.0f32, -0.0, 2f32.powi(31), -(2f32.powi(31)), 2f32.powi(24), 8_388_607.5];
        for i in -300..=300 {
            let h = i as f32 + 0.5;
            xs.extend([h, h.next_up(), h.next_down(), i as f32, (i as f32).next_up(), (i as f32).next_down()]);
            xs.push(i as f32 * 0.37);
        }
        for x in xs.into_iter().flat_map(|x| [x, -x]) {
            assert_eq!(round_to_i32(x), x.round() as i32, "{x}");
        }
        for max_speed in [1, 10, 20, 127, i32::MAX] {
            for i in -600..=600 {
                let speed = i as f32 / 1000.0;
                let expect = (speed.clamp(-0.5, 0.5) * 2.0 * max_speed as f32).round() as i32;
                assert_eq!(speed_to_units(speed, max_speed), expect, "{speed} {max_speed}");
            }
        }
    }

    #[test]
    fn only_finite_speeds_pass_the_check() {
        assert_eq!(check_speeds(0.5, -3.0), Ok((0.5, -3.0)));
        let nan = check_speeds(f32::NAN, 0.1).unwrap_err();
        assert_eq!(nan.to_string(), "wheel speeds must be finite numbers, not (NaN, 0.1)");
        assert!(check_speeds(0.0, f32::INFINITY).is_err());
    }

    #[test]
    fn readings_normalise_by_1023() {
        let n = normalise(&[0, 1023, 2000, 511, 0, 0, 0, 1]);
        assert_eq!(n[0], 0.0);
        assert_eq!(n[1], 1.0);
        assert_eq!(n[2], 1.0);
        assert!((n[3] - 0.4995).abs() < 1e-3);
    }
}
