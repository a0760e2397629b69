//! Load profiles: prescribed magnitudes `u(t)` of a body's declared loads.
//!
//! A profile gives one scalar magnitude per load (N for forces, N m for torques); the body's
//! generated code knows each load's direction and point of application.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Magnitude of one load as a function of time. Scene files select the variant with `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LoadProfile {
    /// `u(t) = value`.
    Constant {
        /// Magnitude.
        value: f64,
    },
    /// `u(t) = 0` for `t < start`, `amplitude` from `start` on.
    Step {
        /// Magnitude after the step.
        amplitude: f64,
        /// Switching time, s.
        #[serde(default)]
        start: f64,
    },
    /// Smooth rest-to-rest bang-bang on `[start, start + duration]`: `+amplitude` in the first
    /// half, `−amplitude` in the second, each half rising and falling with versine ramps
    /// `½(1 − cos(π s / ramp))` of length `ramp`; zero outside. The profile is antisymmetric
    /// about the midpoint, so `∫u dt = 0` (a rigid body under it ends at rest) and `u`, `u̇` are
    /// continuous. `ramp` defaults to `duration / 4`, which makes each half one versine pulse
    /// `½(1 − cos(4π τ / duration))`; it must satisfy `0 < ramp ≤ duration / 4`.
    BangBang {
        /// Peak magnitude.
        amplitude: f64,
        /// Start time, s.
        #[serde(default)]
        start: f64,
        /// Total duration of both pulses, s.
        duration: f64,
        /// Ramp length, s (default `duration / 4`).
        #[serde(default)]
        ramp: Option<f64>,
    },
    /// `u(t) = offset + amplitude · sin(2π frequency (t − start) + phase)` for `t ≥ start`,
    /// `0` before.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
        /// Constant offset.
        #[serde(default)]
        offset: f64,
        /// Start time, s.
        #[serde(default)]
        start: f64,
    },
    /// Piecewise-linear interpolation of `[t, u]` points (strictly increasing `t`), held at the
    /// first and last values outside the table.
    Table {
        /// `[t, u]` pairs.
        points: Vec<[f64; 2]>,
    },
}

impl LoadProfile {
    /// Zero load.
    pub fn zero() -> Self {
        Self::Constant { value: 0.0 }
    }

    /// Check the parameters; the message names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("{name} must be finite, got {v}"))
            }
        };
        match self {
            Self::Constant { value } => finite("value", *value),
            Self::Step { amplitude, start } => {
                finite("amplitude", *amplitude)?;
                finite("start", *start)
            }
            Self::BangBang {
                amplitude,
                start,
                duration,
                ramp,
            } => {
                finite("amplitude", *amplitude)?;
                finite("start", *start)?;
                if !(duration.is_finite() && *duration > 0.0) {
                    return Err(format!("duration must be positive, got {duration}"));
                }
                if let Some(r) = ramp
                    && !(*r > 0.0 && *r <= duration / 4.0 * (1.0 + 1e-12))
                {
                    return Err(format!(
                        "ramp must be in (0, duration/4 = {}], got {r}",
                        duration / 4.0
                    ));
                }
                Ok(())
            }
            Self::Sine {
                amplitude,
                frequency,
                phase,
                offset,
                start,
            } => {
                finite("amplitude", *amplitude)?;
                finite("frequency", *frequency)?;
                finite("phase", *phase)?;
                finite("offset", *offset)?;
                finite("start", *start)
            }
            Self::Table { points } => {
                if points.is_empty() {
                    return Err("points must not be empty".into());
                }
                for (i, p) in points.iter().enumerate() {
                    if !(p[0].is_finite() && p[1].is_finite()) {
                        return Err(format!("points[{i}] must be finite"));
                    }
                    if i > 0 && !(p[0] > points[i - 1][0]) {
                        return Err(format!("points[{i}]: times must be strictly increasing"));
                    }
                }
                Ok(())
            }
        }
    }

    /// The magnitude `u(t)`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Self::Constant { value } => *value,
            Self::Step { amplitude, start } => {
                if t >= *start {
                    *amplitude
                } else {
                    0.0
                }
            }
            Self::BangBang {
                amplitude,
                start,
                duration,
                ramp,
            } => {
                let tau = t - start;
                if tau <= 0.0 || tau >= *duration {
                    return 0.0;
                }
                let half = 0.5 * duration;
                let r = ramp.unwrap_or(duration / 4.0);
                let (s, sign) = if tau < half {
                    (tau, 1.0)
                } else {
                    (tau - half, -1.0)
                };
                // Distance from the nearer end of the half-pulse decides the ramp.
                let d = s.min(half - s);
                let shape = if d >= r {
                    1.0
                } else {
                    0.5 * (1.0 - (PI * d / r).cos())
                };
                sign * amplitude * shape
            }
            Self::Sine {
                amplitude,
                frequency,
                phase,
                offset,
                start,
            } => {
                if t < *start {
                    0.0
                } else {
                    offset + amplitude * (2.0 * PI * frequency * (t - start) + phase).sin()
                }
            }
            Self::Table { points } => {
                let first = points[0];
                let last = points[points.len() - 1];
                if t <= first[0] {
                    return first[1];
                }
                if t >= last[0] {
                    return last[1];
                }
                // First point with time > t; the table is sorted.
                let j = points.partition_point(|p| p[0] <= t);
                let (a, b) = (points[j - 1], points[j]);
                a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
            }
        }
    }

    /// Times at which the profile or one of its first two derivatives jumps (a fourth-order
    /// step across such a point loses order; the integrators end steps there).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Self::Constant { .. } => vec![],
            Self::Step { start, .. } => vec![*start],
            Self::BangBang {
                start,
                duration,
                ramp,
                ..
            } => {
                let (mid, end) = (start + 0.5 * duration, start + duration);
                match ramp {
                    // Shorter ramps meet the flat top with a jump in ü; at the default length
                    // the two ramps of a half meet at their common peak, smoothly.
                    Some(r) if *r < 0.25 * duration => {
                        vec![*start, start + r, mid - r, mid, mid + r, end - r, end]
                    }
                    _ => vec![*start, mid, end],
                }
            }
            Self::Sine { start, .. } => vec![*start],
            Self::Table { points } => points.iter().map(|p| p[0]).collect(),
        }
    }
}

/// Anything that fills the load magnitudes `u(t)` of a model, in the model's load order.
pub trait Loads {
    /// Number of loads.
    fn len(&self) -> usize;
    /// Whether there are no loads.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Write `u(t)` into `u` (`u.len() == self.len()`). Must not allocate.
    fn eval_into(&self, t: f64, u: &mut [f64]);
    /// Times at which a load or its derivative jumps, sorted (none by default).
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// No loads at all.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoLoads;

impl Loads for NoLoads {
    fn len(&self) -> usize {
        0
    }
    fn eval_into(&self, _t: f64, _u: &mut [f64]) {}
}

/// One profile per declared load, in the body's declaration order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadSet {
    /// The profiles.
    pub profiles: Vec<LoadProfile>,
}

impl LoadSet {
    /// A set from profiles in the body's load order.
    pub fn new(profiles: Vec<LoadProfile>) -> Self {
        Self { profiles }
    }

    /// All breakpoints of all profiles, sorted, without duplicates.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.profiles.iter().flat_map(|p| p.breakpoints()).collect();
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }
}

impl Loads for LoadSet {
    fn len(&self) -> usize {
        self.profiles.len()
    }
    fn breakpoints(&self) -> Vec<f64> {
        LoadSet::breakpoints(self)
    }
    fn eval_into(&self, t: f64, u: &mut [f64]) {
        for (ui, p) in u.iter_mut().zip(&self.profiles) {
            *ui = p.value(t);
        }
    }
}

impl<F: Fn(f64, &mut [f64])> Loads for (usize, F) {
    fn len(&self) -> usize {
        self.0
    }
    fn eval_into(&self, t: f64, u: &mut [f64]) {
        (self.1)(t, u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn bang_bang_is_rest_to_rest_and_smooth() {
        for ramp in [None, Some(0.5)] {
            let p = LoadProfile::BangBang {
                amplitude: 5.0,
                start: 1.0,
                duration: 4.0,
                ramp,
            };
            p.validate().unwrap();
            assert_eq!(p.value(0.5), 0.0);
            assert_eq!(p.value(5.5), 0.0);
            assert_relative_eq!(p.value(2.0), 5.0, epsilon = 1e-12);
            assert_relative_eq!(p.value(4.0), -5.0, epsilon = 1e-12);
            // ∫u = 0 and ∫∫u = −A·(duration/2)²·(shape area): midpoint rule.
            let n = 400_000;
            let dt = 6.0 / n as f64;
            let (mut v, mut jump) = (0.0, 0.0_f64);
            let mut prev = p.value(0.0);
            for i in 0..n {
                let t = (i as f64 + 0.5) * dt;
                let u = p.value(t);
                v += u * dt;
                jump = jump.max((u - prev).abs());
                prev = u;
            }
            assert!(v.abs() < 1e-9, "∫u = {v}");
            assert!(jump < 1e-3, "continuity: largest jump {jump}");
        }
        let bad = LoadProfile::BangBang {
            amplitude: 1.0,
            start: 0.0,
            duration: 4.0,
            ramp: Some(1.5),
        };
        assert!(bad.validate().unwrap_err().contains("ramp"));
    }

    #[test]
    fn bang_bang_declares_where_its_second_derivative_jumps() {
        let profile = |ramp| LoadProfile::BangBang {
            amplitude: 5.0,
            start: 1.0,
            duration: 4.0,
            ramp,
        };
        assert_eq!(profile(None).breakpoints(), vec![1.0, 3.0, 5.0]);
        assert_eq!(
            profile(Some(0.5)).breakpoints(),
            vec![1.0, 1.5, 2.5, 3.0, 3.5, 4.5, 5.0]
        );
        // One-sided second differences either side of a point: ü jumps by ~1e2 at each
        // declared point (ramp curvature ½(π/r)²·A), while across a smooth point it changes
        // by O(d). The default ramps meet at their common peak: no jump there.
        let jump = |p: &LoadProfile, b: f64| {
            let d = 1e-4;
            let left = (p.value(b - 2.0 * d) - 2.0 * p.value(b - d) + p.value(b)) / (d * d);
            let right = (p.value(b) - 2.0 * p.value(b + d) + p.value(b + 2.0 * d)) / (d * d);
            (right - left).abs()
        };
        for ramp in [None, Some(0.5)] {
            let p = profile(ramp);
            for b in p.breakpoints() {
                assert!(
                    jump(&p, b) > 10.0,
                    "{ramp:?}: ü is continuous at the declared {b}"
                );
            }
        }
        assert!(
            jump(&profile(None), 2.0) < 0.1,
            "the default ramps meet smoothly"
        );
        assert!(jump(&profile(Some(0.5)), 2.0) < 0.1, "flat top");
    }

    #[test]
    fn step_sine_table() {
        let s = LoadProfile::Step {
            amplitude: 2.0,
            start: 1.0,
        };
        assert_eq!((s.value(0.999), s.value(1.0)), (0.0, 2.0));
        let w = LoadProfile::Sine {
            amplitude: 2.0,
            frequency: 0.25,
            phase: 0.0,
            offset: 1.0,
            start: 0.0,
        };
        assert_relative_eq!(w.value(1.0), 3.0, epsilon = 1e-14);
        let t = LoadProfile::Table {
            points: vec![[0.0, 0.0], [1.0, 2.0], [3.0, -2.0]],
        };
        t.validate().unwrap();
        assert_eq!(t.value(-1.0), 0.0);
        assert_relative_eq!(t.value(0.5), 1.0);
        assert_relative_eq!(t.value(2.0), 0.0);
        assert_eq!(t.value(1.0), 2.0);
        assert_eq!(t.value(9.0), -2.0);
        let unsorted = LoadProfile::Table {
            points: vec![[0.0, 0.0], [0.0, 1.0]],
        };
        assert!(unsorted.validate().is_err());
    }
}
