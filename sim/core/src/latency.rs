//! Control latency: a delay line on the command (controller to rotors) and one on the
//! measurement (sensors to controller), each a whole number of control steps, with a random
//! jitter on the command's.
//!
//! A command computed at control step k reaches the rotors at step `k + command_steps + j_k`,
//! `j_k` uniform in `0..=jitter_steps` (seeded by the scenario's seed on its own stream), and is
//! held until a later one arrives. Commands are never reordered: one that would overtake an
//! earlier one arrives with it, and the later of the two is held. Until the first command
//! arrives the rotors fly the first command computed (the controller was running before
//! t = 0 and asked for the same). The controller at step k sees the measurement taken at step
//! `max(0, k - measurement_steps)`; the setpoint and the clock are not delayed. With every
//! field 0 (the default) nothing changes and no random number is drawn.

use std::collections::VecDeque;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::check::{Checked, Invalid};
use crate::limits::MAX_LATENCY_STEPS;

/// `[latency]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LatencyConfig {
    /// Control steps from the computation of a command to its application to the rotors (0:
    /// applied in the interval that follows its measurement, as without latency).
    pub command_steps: u32,
    /// Control steps from a measurement to the controller seeing it.
    pub measurement_steps: u32,
    /// Random extra command delay, uniform in 0..=jitter_steps control steps, drawn per
    /// command; commands are never reordered.
    pub jitter_steps: u32,
}

impl LatencyConfig {
    /// True when there is no latency at all.
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }
}

/// Checks the bounds: each field, and the longest command delay, at most
/// [`MAX_LATENCY_STEPS`].
pub fn validate(c: &LatencyConfig) -> Checked {
    let max = MAX_LATENCY_STEPS;
    for (key, v) in [
        ("latency.command_steps", c.command_steps),
        ("latency.measurement_steps", c.measurement_steps),
        ("latency.jitter_steps", c.jitter_steps),
    ] {
        if v > max {
            return Err(Invalid::new(
                key,
                format!("{v} control steps: at most {max} (MAX_LATENCY_STEPS)"),
            ));
        }
    }
    let longest = c.command_steps + c.jitter_steps;
    if longest > max {
        return Err(Invalid::new(
            "latency.jitter_steps",
            format!("command_steps + jitter_steps = {longest} control steps: at most {max} (MAX_LATENCY_STEPS)"),
        ));
    }
    Ok(())
}

/// The command delay line.
#[derive(Debug)]
pub struct CommandDelay<T> {
    steps: u64,
    jitter: u64,
    rng: Option<ChaCha8Rng>,
    /// Commands in flight with the step they arrive at, in order of arrival.
    in_flight: VecDeque<(u64, T)>,
    /// Arrival step of the last command sent.
    last_arrival: u64,
    /// Whether any command has been sent.
    started: bool,
}

impl<T> CommandDelay<T> {
    /// A delay line of `config`; the jitter draws from `rng` (unused without jitter).
    pub fn new(config: &LatencyConfig, rng: impl FnOnce() -> ChaCha8Rng) -> Self {
        let jitter = u64::from(config.jitter_steps);
        Self {
            steps: u64::from(config.command_steps),
            jitter,
            rng: (jitter > 0).then(rng),
            in_flight: VecDeque::new(),
            last_arrival: 0,
            started: false,
        }
    }

    /// Sends the command computed at step `k`; returns the command to hold over the interval
    /// that follows step `k`, if it changes: the latest command that has arrived by then (the
    /// first command itself while nothing has arrived yet).
    pub fn send(&mut self, k: u64, command: T) -> Option<T>
    where
        T: Clone,
    {
        let j = match self.rng.as_mut() {
            Some(rng) => rng.random_range(0..=self.jitter),
            None => 0,
        };
        let arrival = (k + self.steps + j).max(self.last_arrival);
        self.last_arrival = arrival;
        let first = (!self.started).then(|| command.clone());
        self.started = true;
        self.in_flight.push_back((arrival, command));
        let mut arrived = None;
        while self.in_flight.front().is_some_and(|(at, _)| *at <= k) {
            arrived = self.in_flight.pop_front().map(|(_, c)| c);
        }
        arrived.or(first)
    }

    /// Commands sent and not yet arrived.
    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }
}

/// The measurement delay line: what the controller sees `steps` control steps late.
#[derive(Debug)]
pub struct MeasurementDelay<T> {
    steps: usize,
    taken: VecDeque<T>,
}

impl<T> MeasurementDelay<T> {
    /// A line of `steps` control steps.
    pub fn new(steps: u32) -> Self {
        Self {
            steps: steps as usize,
            taken: VecDeque::with_capacity(if steps == 0 { 0 } else { steps as usize + 1 }),
        }
    }

    /// Takes the measurement of this step; returns the one the controller sees now (the
    /// oldest kept: `steps` steps old, or the first while fewer have been taken). Without a
    /// delay nothing is kept.
    pub fn take(&mut self, m: T) -> T
    where
        T: Copy,
    {
        if self.steps == 0 {
            return m;
        }
        self.taken.push_back(m);
        while self.taken.len() > self.steps + 1 {
            self.taken.pop_front();
        }
        self.taken[0]
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    fn line(command_steps: u32, jitter_steps: u32, seed: u64) -> CommandDelay<u64> {
        let c = LatencyConfig {
            command_steps,
            measurement_steps: 0,
            jitter_steps,
        };
        CommandDelay::new(&c, || ChaCha8Rng::seed_from_u64(seed))
    }

    /// The command held over each interval when command k is sent at step k.
    fn held(line: &mut CommandDelay<u64>, steps: u64) -> Vec<u64> {
        let mut now = None;
        (0..steps)
            .map(|k| {
                if let Some(c) = line.send(k, k) {
                    now = Some(c);
                }
                now.expect("a command is held from the first step")
            })
            .collect()
    }

    #[test]
    fn no_latency_holds_each_command_at_once() {
        assert_eq!(held(&mut line(0, 0, 1), 5), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_fixed_delay_shifts_the_commands_and_holds_the_first_before() {
        assert_eq!(held(&mut line(3, 0, 1), 8), vec![0, 0, 0, 0, 1, 2, 3, 4]);
    }

    #[test]
    fn jitter_delays_within_its_bounds_never_reorders_and_repeats_with_the_seed() {
        let (d, j) = (2u64, 3u64);
        let a = held(&mut line(d as u32, j as u32, 7), 400);
        assert_eq!(a, held(&mut line(d as u32, j as u32, 7), 400), "same seed, same delays");
        assert_ne!(
            a,
            held(&mut line(d as u32, j as u32, 8), 400),
            "another seed, other delays"
        );
        for (k, &c) in a.iter().enumerate() {
            let k = k as u64;
            // The command held at step k is at least d and at most d + j steps old (or the
            // first one, before anything arrived).
            assert!(
                c <= k.saturating_sub(d) && (c + d + j >= k || c == 0),
                "step {k} holds {c}"
            );
        }
        assert!(a.windows(2).all(|w| w[0] <= w[1]), "never reordered");
        // Every delay in 0..=j occurs (400 draws).
        let ages: std::collections::BTreeSet<u64> = a.iter().enumerate().skip(10).map(|(k, &c)| k as u64 - c).collect();
        assert_eq!(ages.first(), Some(&d));
        assert_eq!(ages.last(), Some(&(d + j)));
    }

    #[test]
    fn the_measurement_line_shows_the_reading_of_steps_ago() {
        let mut m = MeasurementDelay::new(2);
        let seen: Vec<u32> = (0..6).map(|k| m.take(k)).collect();
        assert_eq!(seen, vec![0, 0, 0, 1, 2, 3]);
        let mut m = MeasurementDelay::new(0);
        let seen: Vec<u32> = (0..3).map(|k| m.take(k)).collect();
        assert_eq!(seen, vec![0, 1, 2]);
    }

    #[test]
    fn bounds_name_the_key() {
        let c = LatencyConfig {
            command_steps: MAX_LATENCY_STEPS,
            measurement_steps: 0,
            jitter_steps: 1,
        };
        let e = validate(&c).unwrap_err();
        assert_eq!(e.key, "latency.jitter_steps");
        let c = LatencyConfig {
            measurement_steps: MAX_LATENCY_STEPS + 1,
            ..Default::default()
        };
        assert_eq!(validate(&c).unwrap_err().key, "latency.measurement_steps");
    }
}
