//! Fault injection for the fake Khepera: what a real serial line and a real robot do to a
//! driver, on demand and reproducibly (one seeded generator per connection).
//!
//! The spec is a comma-separated list of items (`protocol/README.md` §13 is the reference):
//!
//! | item | effect |
//! |---|---|
//! | `pace` | send replies at the baud rate's wire time, after waiting the command's wire time |
//! | `banner` | print the reset banner whenever a host opens the pty or connects |
//! | `delay=MS[@P]` | delay a reply by MS milliseconds (every reply, or each with probability P) |
//! | `drop=P` | drop each reply byte with probability P |
//! | `garble=P` | replace each reply byte by a random byte with probability P |
//! | `split=N` | write replies in pieces of at most N bytes, 2 ms apart |
//! | `stray=P` | before a reply, insert a stray line with probability P |
//! | `lose=P` | lose a command with probability P: never executed, never answered |
//! | `drop-reply=P` | execute a command but lose its whole reply with probability P |
//! | `mute-after=N` | answer the first N commands of a connection, then nothing (still executing them) |
//! | `silent` | never answer (`mute-after=0`) |
//! | `seed=S` | seed of the fault generator (default 1) |

use std::io::{self, Write};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};

use super::robot::RESET_BANNER;
use crate::khepera::protocol::{StopBits, wire_time};

/// The pause between the pieces of a split reply.
pub const SPLIT_GAP: Duration = Duration::from_millis(2);

/// Stray lines a robot might print between replies: the banner after a brown-out reset,
/// noise, a half line.
const STRAY_LINES: [&str; 4] = [RESET_BANNER[0], RESET_BANNER[1], "#?~", "n,12,8"];

/// The faults to inject. [`FaultSpec::default`] injects none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaultSpec {
    /// Pace reply bytes at the wire time.
    pub pace: bool,
    /// Print the reset banner on every connection.
    pub banner: bool,
    /// Delay replies: how long, and the probability (1 = every reply).
    pub delay: Option<(Duration, f64)>,
    /// Probability of dropping each reply byte.
    pub drop: f64,
    /// Probability of garbling each reply byte.
    pub garble: f64,
    /// Largest piece of a split reply, bytes.
    pub split: Option<usize>,
    /// Probability of a stray line before a reply.
    pub stray: f64,
    /// Probability of losing a command.
    pub lose: f64,
    /// Probability of losing a whole reply.
    pub drop_reply: f64,
    /// Answer only this many commands per connection.
    pub mute_after: Option<u64>,
    /// Seed of the generator.
    pub seed: u64,
}

/// A fault spec that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FaultSpecError {
    /// An item name that is not one of the faults.
    #[error(
        "unknown fault {0:?}: use pace, banner, delay=MS[@P], drop=P, garble=P, split=N, stray=P, lose=P, \
         drop-reply=P, mute-after=N, silent, seed=S"
    )]
    Unknown(String),
    /// A value missing, present where none is taken, or not a number in range.
    #[error("fault {item:?}: {reason}")]
    BadValue {
        /// The item.
        item: String,
        /// What is wrong.
        reason: &'static str,
    },
}

impl FaultSpec {
    /// Whether this spec injects nothing.
    pub fn is_none(&self) -> bool {
        FaultSpec { seed: self.seed, ..FaultSpec::default() } == *self
    }
}

impl std::str::FromStr for FaultSpec {
    type Err = FaultSpecError;

    /// Parse `pace,delay=30@0.2,drop=0.01` etc. (items in any order; the empty string and
    /// `none` inject nothing).
    fn from_str(text: &str) -> Result<Self, FaultSpecError> {
        let mut spec = FaultSpec { seed: 1, ..FaultSpec::default() };
        for item in text.split(',').map(str::trim).filter(|i| !i.is_empty() && *i != "none") {
            let (name, value) = match item.split_once('=') {
                Some((n, v)) => (n.trim(), Some(v.trim())),
                None => (item, None),
            };
            let bad = |reason| FaultSpecError::BadValue { item: item.to_string(), reason };
            let probability = |v: Option<&str>| -> Result<f64, FaultSpecError> {
                let v = v.ok_or(bad("needs a probability, e.g. =0.05"))?;
                v.parse::<f64>().ok().filter(|p| (0.0..=1.0).contains(p)).ok_or(bad("the probability must be in 0..=1"))
            };
            let count = |v: Option<&str>| -> Result<u64, FaultSpecError> {
                v.ok_or(bad("needs a whole number"))?.parse::<u64>().map_err(|_| bad("not a whole number"))
            };
            let flag = |v: Option<&str>| if v.is_some() { Err(bad("takes no value")) } else { Ok(true) };
            match name {
                "pace" => spec.pace = flag(value)?,
                "banner" => spec.banner = flag(value)?,
                "silent" => {
                    flag(value)?;
                    spec.mute_after = Some(0);
                }
                "delay" => {
                    let v = value.ok_or(bad("needs milliseconds, e.g. delay=30 or delay=150@0.1"))?;
                    let (ms, p) = match v.split_once('@') {
                        Some((ms, p)) => (ms, probability(Some(p))?),
                        None => (v, 1.0),
                    };
                    let ms = ms.trim().parse::<u64>().map_err(|_| bad("the delay must be whole milliseconds"))?;
                    spec.delay = Some((Duration::from_millis(ms), p));
                }
                "drop" => spec.drop = probability(value)?,
                "garble" => spec.garble = probability(value)?,
                "stray" => spec.stray = probability(value)?,
                "lose" => spec.lose = probability(value)?,
                "drop-reply" => spec.drop_reply = probability(value)?,
                "split" => {
                    let n = count(value)?;
                    spec.split =
                        Some(usize::try_from(n).ok().filter(|n| *n > 0).ok_or(bad("pieces must be 1 byte or more"))?);
                }
                "mute-after" => spec.mute_after = Some(count(value)?),
                "seed" => spec.seed = count(value)?,
                _ => return Err(FaultSpecError::Unknown(item.to_string())),
            }
        }
        Ok(spec)
    }
}

/// The faults of one connection: the spec, its generator and the commands answered so far.
#[derive(Debug)]
pub struct Injector {
    spec: FaultSpec,
    rng: crate::sim::SimRng,
    baud: u32,
    stop_bits: StopBits,
    answered: u64,
}

impl Injector {
    /// Faults for a connection on a line at `baud` (for pacing).
    pub fn new(spec: FaultSpec, baud: u32, stop_bits: StopBits) -> Self {
        let rng = crate::sim::SimRng::seed_from_u64(spec.seed);
        Self { spec, rng, baud, stop_bits, answered: 0 }
    }

    /// The spec.
    pub fn spec(&self) -> &FaultSpec {
        &self.spec
    }

    fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && (p >= 1.0 || self.rng.random::<f64>() < p)
    }

    /// Whether the next command is lost on its way to the robot.
    pub fn lose_command(&mut self) -> bool {
        let p = self.spec.lose;
        self.chance(p)
    }

    /// The reset banner lines with CR LF, if the spec prints it on a connection.
    pub fn banner(&self) -> Option<Vec<u8>> {
        self.spec.banner.then(|| RESET_BANNER.iter().flat_map(|l| format!("{l}\r\n").into_bytes()).collect())
    }

    /// Send `reply` (already encoded, with CR LF) for a command line of `command_bytes` bytes
    /// received at `received`, with the faults applied.
    pub fn send(
        &mut self,
        out: &mut dyn Write,
        reply: &[u8],
        command_bytes: usize,
        received: Instant,
    ) -> io::Result<()> {
        self.answered += 1;
        if self.spec.mute_after.is_some_and(|n| self.answered > n) {
            return Ok(());
        }
        let p = self.spec.drop_reply;
        if self.chance(p) {
            return Ok(());
        }
        if let Some((delay, p)) = self.spec.delay
            && self.chance(p)
        {
            std::thread::sleep(delay);
        }
        let mut bytes = Vec::with_capacity(reply.len() + 64);
        let p = self.spec.stray;
        if self.chance(p) {
            let line = STRAY_LINES[self.rng.random_range(0..STRAY_LINES.len())];
            bytes.extend_from_slice(line.as_bytes());
            bytes.extend_from_slice(b"\r\n");
        }
        for &b in reply {
            let (drop, garble) = (self.spec.drop, self.spec.garble);
            if self.chance(drop) {
                continue;
            }
            bytes.push(if self.chance(garble) { self.rng.random::<u8>() } else { b });
        }
        if self.spec.pace {
            // The command took its wire time to arrive: the reply cannot start before that.
            let start = received + wire_time(command_bytes, self.baud, self.stop_bits);
            sleep_until(start);
            let start = Instant::now().max(start);
            for (i, b) in bytes.iter().enumerate() {
                sleep_until(start + wire_time(i + 1, self.baud, self.stop_bits));
                out.write_all(std::slice::from_ref(b))?;
            }
            return out.flush();
        }
        match self.spec.split {
            Some(n) => {
                for (i, piece) in bytes.chunks(n).enumerate() {
                    if i > 0 {
                        std::thread::sleep(SPLIT_GAP);
                    }
                    out.write_all(piece)?;
                    out.flush()?;
                }
                Ok(())
            }
            None => {
                out.write_all(&bytes)?;
                out.flush()
            }
        }
    }
}

fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now {
        std::thread::sleep(t - now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse() {
        let s: FaultSpec = "pace, banner,delay=30@0.5,drop=0.01,garble=0.02,split=3,stray=0.1,lose=0.05,drop-reply=0.2,mute-after=7,seed=9"
            .parse()
            .expect("spec");
        assert!(s.pace && s.banner);
        assert_eq!(s.delay, Some((Duration::from_millis(30), 0.5)));
        assert_eq!((s.drop, s.garble, s.stray, s.lose, s.drop_reply), (0.01, 0.02, 0.1, 0.05, 0.2));
        assert_eq!((s.split, s.mute_after, s.seed), (Some(3), Some(7), 9));
        let d: FaultSpec = "delay=5".parse().expect("spec");
        assert_eq!(d.delay, Some((Duration::from_millis(5), 1.0)));
        assert_eq!("silent".parse::<FaultSpec>().expect("spec").mute_after, Some(0));
        assert!("".parse::<FaultSpec>().expect("spec").is_none());
        assert!("none".parse::<FaultSpec>().expect("spec").is_none());
    }

    #[test]
    fn bad_specs_say_why() {
        for bad in ["fast", "drop", "drop=2", "split=0", "pace=1", "delay=x", "delay=5@3", "mute-after=-1"] {
            assert!(bad.parse::<FaultSpec>().is_err(), "{bad}");
        }
        let e = "fast".parse::<FaultSpec>().expect_err("unknown");
        assert!(e.to_string().contains("drop-reply=P"), "{e}");
    }

    #[test]
    fn pacing_takes_the_wire_time() {
        let spec = FaultSpec { pace: true, ..FaultSpec::default() };
        let mut inj = Injector::new(spec, 38400, StopBits::Two);
        let mut out = Vec::new();
        let reply = b"n,1000,1000,1000,1000,1000,1000,1000,1000\r\n";
        let t = Instant::now();
        inj.send(&mut out, reply, 2, t).expect("send");
        let took = t.elapsed();
        assert_eq!(out, reply);
        // 45 bytes at 38400 8N2: 12.9 ms.
        assert!(took >= Duration::from_micros(12_890), "{took:?}");
    }
}
