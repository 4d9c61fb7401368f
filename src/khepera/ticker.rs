//! The 100 ms control tick on the real robot, and a way to interrupt it (a signal).
//!
//! The network was evolved with 100 ms steps, so on the robot a step must last 100 ms of
//! wall time whatever the serial round trips cost. The ticker sleeps until absolute
//! deadlines `origin + k · period`, so sleep overshoot and slow steps do not accumulate into
//! drift (a loop of `sleep(100 ms)` after the work would run slow by the work's duration
//! every step). When a step overruns by more than a whole period, the missed deadlines are
//! skipped rather than run back to back: the robot should act on fresh readings, not catch
//! up on stale ones.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// A flag that wakes a sleeping ticker: set by the signal thread, checked by the control loop.
/// Cloning shares the flag.
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    inner: Arc<(Mutex<bool>, Condvar)>,
}

impl Interrupt {
    /// A flag not set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Set the flag and wake every waiter. Safe to call from a signal-handling thread.
    pub fn trigger(&self) {
        let (lock, cvar) = &*self.inner;
        *lock.lock().unwrap_or_else(|p| p.into_inner()) = true;
        cvar.notify_all();
    }

    /// Whether the flag is set.
    pub fn is_set(&self) -> bool {
        *self.inner.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Sleep until `deadline` or until the flag is set; `true` if it was set.
    pub fn sleep_until(&self, deadline: Instant) -> bool {
        let (lock, cvar) = &*self.inner;
        let mut set = lock.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            if *set {
                return true;
            }
            let now = Instant::now();
            if now >= deadline {
                return false;
            }
            set = cvar.wait_timeout(set, deadline - now).unwrap_or_else(|p| p.into_inner()).0;
        }
    }
}

/// How well the ticks kept time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TickStats {
    /// Ticks waited for.
    pub ticks: u64,
    /// Ticks whose deadline had already passed when the step's work was done (the serial
    /// round trips took longer than the period).
    pub late: u64,
    /// Deadlines skipped because a step overran by more than a whole period.
    pub skipped: u64,
    /// Worst jitter: how far after its deadline a step started.
    pub worst_jitter: Duration,
    /// Every tick's jitter, in order (for percentiles).
    pub jitters: Vec<Duration>,
}

impl TickStats {
    /// The `q`-quantile (0..=1) of the jitters, nearest rank; zero without ticks.
    pub fn jitter_quantile(&self, q: f64) -> Duration {
        quantile(&self.jitters, q)
    }
}

/// The `q`-quantile (0..=1) of `values`, nearest rank; zero for none.
pub fn quantile(values: &[Duration], q: f64) -> Duration {
    if values.is_empty() {
        return Duration::ZERO;
    }
    let mut sorted = values.to_vec();
    sorted.sort_unstable();
    let rank = (q.clamp(0.0, 1.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Why a tick did not complete.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// Deadline-based ticks: tick k is due at `origin + k · period`.
#[derive(Debug, Clone)]
pub struct Ticker {
    period: Duration,
    origin: Instant,
    due: u64,
    stats: TickStats,
}

impl Ticker {
    /// Ticks every `period` from now; a zero period never waits (for a lockstep fake robot,
    /// where the world advances at each `D`, not with the clock).
    pub fn new(period: Duration) -> Self {
        Self { period, origin: Instant::now(), due: 0, stats: TickStats::default() }
    }

    /// The period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// Count ticks from now again (call just before a control loop starts), keeping the stats.
    pub fn restart(&mut self) {
        self.origin = Instant::now();
        self.due = 0;
    }

    /// What the ticks did so far.
    pub fn stats(&self) -> &TickStats {
        &self.stats
    }

    /// Wait for the next deadline (or return at once if it has passed); `interrupt` cuts the
    /// wait short.
    pub fn wait(&mut self, interrupt: Option<&Interrupt>) -> Result<(), Interrupted> {
        if interrupt.is_some_and(Interrupt::is_set) {
            return Err(Interrupted);
        }
        self.stats.ticks += 1;
        if self.period.is_zero() {
            self.stats.jitters.push(Duration::ZERO);
            return Ok(());
        }
        self.due += 1;
        let deadline = self.deadline(self.due);
        let now = Instant::now();
        let started = if now >= deadline {
            self.stats.late += 1;
            // Skip the deadlines that have passed too, so the next tick is in the future.
            let behind = ((now - self.origin).as_nanos() / self.period.as_nanos()) as u64;
            if behind > self.due {
                self.stats.skipped += behind - self.due;
                self.due = behind;
            }
            now
        } else {
            let woken = match interrupt {
                Some(i) => i.sleep_until(deadline),
                None => {
                    std::thread::sleep(deadline - now);
                    false
                }
            };
            if woken {
                return Err(Interrupted);
            }
            Instant::now()
        };
        let jitter = started.saturating_duration_since(deadline);
        self.stats.worst_jitter = self.stats.worst_jitter.max(jitter);
        self.stats.jitters.push(jitter);
        Ok(())
    }

    fn deadline(&self, tick: u64) -> Instant {
        let nanos = self.period.as_nanos().saturating_mul(u128::from(tick));
        self.origin + Duration::from_nanos(u64::try_from(nanos).unwrap_or(u64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_do_not_drift_and_late_ticks_skip() {
        // Periods long enough that a loaded machine (a 4 ms step taking ten times as long)
        // still keeps every deadline.
        let mut t = Ticker::new(Duration::from_millis(40));
        let start = Instant::now();
        for _ in 0..5 {
            std::thread::sleep(Duration::from_millis(4));
            t.wait(None).expect("no interrupt");
        }
        let elapsed = start.elapsed();
        assert!(elapsed >= Duration::from_millis(200) && elapsed < Duration::from_millis(320), "{elapsed:?}");
        assert_eq!(t.stats().late, 0, "{:?}", t.stats());
        // A step of 140 ms: late, and the deadlines it overran are skipped.
        std::thread::sleep(Duration::from_millis(140));
        t.wait(None).expect("no interrupt");
        assert_eq!(t.stats().late, 1);
        assert!(t.stats().skipped >= 2, "{:?}", t.stats());
        assert!(t.stats().worst_jitter >= Duration::from_millis(80));
    }

    #[test]
    fn interrupt_cuts_a_wait_short() {
        let mut t = Ticker::new(Duration::from_secs(5));
        let i = Interrupt::new();
        let j = i.clone();
        let h = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            j.trigger();
        });
        let began = Instant::now();
        assert_eq!(t.wait(Some(&i)), Err(Interrupted));
        assert!(began.elapsed() < Duration::from_secs(1));
        h.join().expect("thread");
        assert_eq!(t.wait(Some(&i)), Err(Interrupted));
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let v: Vec<Duration> = (1..=100).map(Duration::from_millis).collect();
        assert_eq!(quantile(&v, 0.5), Duration::from_millis(50));
        assert_eq!(quantile(&v, 0.99), Duration::from_millis(99));
        assert_eq!(quantile(&v, 1.0), Duration::from_millis(100));
        assert_eq!(quantile(&[], 0.5), Duration::ZERO);
    }
}
