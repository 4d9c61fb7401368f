//! The checkpoint of an evolution: the state after a generation, as text, rewritten
//! atomically after every generation so an interrupted run resumes where it stopped.
//!
//! ```text
//! yaks-checkpoint 1
//! generation 17                 <- the next generation to evaluate
//! genes 46
//! best 12 0.5321 w1 w2 ...      <- generation, fitness, weights (absent before the first)
//! individual w1 w2 ...          <- one line per individual, population order
//! ```
//! The random state is implied: generation g's generator is seeded from (run seed, g).
//! Weights are written in Rust's shortest exact form, so they read back bit for bit.

use std::fmt::Write as _;
use std::path::Path;

use super::evolution::{Best, State};

/// Why a checkpoint could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What happened.
        source: std::io::Error,
    },
    /// The text is not a checkpoint.
    #[error("{path}:{line}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// The checkpoint text of `state`.
pub fn write(state: &State) -> String {
    let genes = state.population.first().map_or(0, Vec::len);
    let mut s = format!("yaks-checkpoint 1\ngeneration {}\ngenes {genes}\n", state.generation);
    if let Some(b) = &state.best {
        let _ = write!(s, "best {} {}", b.generation, b.fitness);
        push_weights(&mut s, &b.genome);
    }
    for g in &state.population {
        s.push_str("individual");
        push_weights(&mut s, g);
    }
    s
}

fn push_weights(s: &mut String, w: &[f32]) {
    for v in w {
        let _ = write!(s, " {v}");
    }
    s.push('\n');
}

/// Read a checkpoint's text; `path` names it in errors.
pub fn parse(path: &str, text: &str) -> Result<State, CheckpointError> {
    let bad = |line: usize, message: String| CheckpointError::Invalid { path: path.into(), line, message };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty());
    match lines.next() {
        Some((_, "yaks-checkpoint 1")) => {}
        Some((n, l)) => return Err(bad(n, format!("expected `yaks-checkpoint 1`, found `{l}`"))),
        None => return Err(bad(1, "the checkpoint is empty".into())),
    }
    let mut field = |key: &str| -> Result<(usize, u64), CheckpointError> {
        let (n, l) = lines.next().ok_or_else(|| bad(0, format!("missing `{key}`")))?;
        let v = l.strip_prefix(key).map(str::trim).ok_or_else(|| bad(n, format!("expected `{key} N`")))?;
        v.parse().map(|v| (n, v)).map_err(|_| bad(n, format!("`{v}` is not a whole number")))
    };
    let (_, generation) = field("generation")?;
    let (_, genes) = field("genes")?;
    let generation = u32::try_from(generation).map_err(|_| bad(2, "generation out of range".into()))?;
    let mut state = State { generation, population: Vec::new(), best: None, last_best: None };
    for (n, l) in lines {
        let mut words = l.split_whitespace();
        let weights = |words: std::str::SplitWhitespace<'_>| -> Result<Vec<f32>, CheckpointError> {
            let w: Vec<f32> = words
                .map(|t| {
                    t.parse::<f32>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(n, format!("`{t}` is not a weight")))
                })
                .collect::<Result<_, _>>()?;
            if w.len() as u64 != genes {
                return Err(bad(n, format!("{} weights where the checkpoint says {genes}", w.len())));
            }
            Ok(w)
        };
        match words.next() {
            Some("individual") => state.population.push(weights(words)?),
            Some("best") if state.best.is_none() => {
                let generation =
                    words.next().and_then(|t| t.parse().ok()).ok_or_else(|| bad(n, "bad best generation".into()))?;
                let fitness =
                    words.next().and_then(|t| t.parse().ok()).ok_or_else(|| bad(n, "bad best fitness".into()))?;
                state.best = Some(Best { genome: weights(words)?, fitness, generation });
            }
            other => return Err(bad(n, format!("unexpected `{}`", other.unwrap_or("")))),
        }
    }
    if state.population.is_empty() {
        return Err(bad(0, "the checkpoint holds no individuals".into()));
    }
    Ok(state)
}

/// Write `state` to `path` atomically: a temporary file in the same folder, then a rename,
/// so a crash leaves either the old or the new checkpoint, never half of one.
pub fn save(path: &Path, state: &State) -> Result<(), CheckpointError> {
    write_atomically(path, &write(state))
        .map_err(|source| CheckpointError::Io { path: path.display().to_string(), source })
}

/// Read the checkpoint at `path`.
pub fn load(path: &Path) -> Result<State, CheckpointError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CheckpointError::Io { path: shown.clone(), source })?;
    parse(&shown, &text)
}

/// Replace `path` with `text` atomically.
pub fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let state = State {
            generation: 17,
            population: vec![vec![0.1, -1.0 / 3.0, f32::MIN_POSITIVE], vec![1e-30, 7.0, -0.0]],
            best: Some(Best { genome: vec![0.5, 0.25, -2.0], fitness: 0.123_456_789_012_345_67, generation: 12 }),
            last_best: None,
        };
        let back = parse("c", &write(&state)).expect("parse");
        assert_eq!(back, state);
        assert!(parse("c", "yaks-checkpoint 2\n").is_err());
        assert!(parse("c", "yaks-checkpoint 1\ngeneration 1\ngenes 2\nindividual 1 x\n").is_err());
        assert!(parse("c", "yaks-checkpoint 1\ngeneration 1\ngenes 2\nindividual 1\n").is_err());
    }
}
