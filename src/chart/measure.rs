//! One chart run and its errors against the reference trace.

use super::cases::Case;
use crate::record::Sink;
use crate::run::simulate;
use anyhow::Context;
use quasiflex_runtime::attitude::rotation_angle_between;
use quasiflex_runtime::{Body, IntegratorSpec, ModelKind, MotionKind, Observation, Scene, Scheme};
use std::time::Instant;

/// The attitude at one output time, as the errors need it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attitude {
    /// Planar: θ, rad.
    Angle(f64),
    /// Spatial: the unit quaternion `e` (scalar first). No scalar angle will do: two attitudes
    /// the same angle from the identity may be far apart.
    Quaternion([f64; 4]),
}

impl Attitude {
    /// The attitude of the full coordinates `y` of `body`.
    pub fn of(body: &dyn Body, y: &[f64]) -> Self {
        match body.info().motion {
            MotionKind::Planar => Attitude::Angle(body.attitude(y)),
            MotionKind::Spatial => Attitude::Quaternion([y[3], y[4], y[5], y[6]]),
        }
    }

    /// The attitude error, rad: planar `|θa − θb|`; spatial the angle of the rotation between
    /// the two attitudes (what the generated `Body::attitude_error` computes, from the
    /// quaternions alone, so that variants with other mode counts compare). NaN for two
    /// attitudes of different motion kinds.
    pub fn error(&self, other: &Attitude) -> f64 {
        match (self, other) {
            (Attitude::Angle(a), Attitude::Angle(b)) => (a - b).abs(),
            (Attitude::Quaternion(a), Attitude::Quaternion(b)) => rotation_angle_between(a, b),
            _ => f64::NAN,
        }
    }
}

/// Records only what the errors need: the attitude and the tip deflection at each output time.
#[derive(Default, Clone)]
pub struct Trace {
    pub t: Vec<f64>,
    pub attitude: Vec<Attitude>,
    pub tip: Vec<f64>,
}

impl Trace {
    /// The largest |tip| (m), at least the smallest positive number: the scale of tip errors.
    pub fn tip_scale(&self) -> f64 {
        self.tip
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE)
    }

    /// The largest attitude error against `other` over the output times both reached, rad.
    pub fn attitude_error(&self, other: &Trace) -> f64 {
        self.attitude
            .iter()
            .zip(&other.attitude)
            .map(|(a, b)| a.error(b))
            .fold(0.0, f64::max)
    }
}

/// A run whose tip error exceeds this many times the reference's largest |tip| has diverged.
pub const DIVERGED_TIP: f64 = 10.0;
/// A run whose attitude error exceeds this (rad) has diverged, for the chart.
pub const DIVERGED_THETA: f64 = 1.0;

impl Sink for Trace {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        let y = o.y;
        self.t.push(o.t);
        self.attitude.push(Attitude::of(body, y));
        self.tip.push(body.info().tip_deflection(y));
        Ok(())
    }
}

/// One row of `work_precision.csv`.
pub struct Row {
    pub case: Case,
    /// Elastic coordinates of the run's variant (modes over all its fields).
    pub modes: usize,
    /// The variant's registry name.
    pub body: &'static str,
    pub result: Result<Measured, String>,
}

pub struct Measured {
    pub tip_err: f64,
    /// Against the full model with the run's own mode count (integrator and model error only;
    /// NaN when that full model is not generated).
    pub tip_err_same: f64,
    pub tip_rel: f64,
    pub theta_err: f64,
    /// The attitude error against the same full model as `tip_err_same`.
    pub theta_err_same: f64,
    pub wall: f64,
    pub rhs: usize,
    pub steps: usize,
}

pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs one case once and measures its errors; [`time_case`] adds the timing repeats.
pub fn measure(
    scene: &Scene,
    path: &str,
    body: &dyn Body,
    case: Case,
    reference: &Trace,
    same_modes: Option<&Trace>,
    tip_scale: f64,
) -> Result<Measured, String> {
    let mut trace = Trace::default();
    let start = Instant::now();
    let sim = simulate(scene, path, body, case.model, case.scheme, &mut trace);
    let wall = start.elapsed().as_secs_f64();
    let sim = sim.map_err(|e| {
        let msg = format!("{e:#}");
        // Drop the scene path prefix: the row already says what ran.
        msg.split_once("integration failed: ")
            .map_or(msg.clone(), |(_, r)| r.to_string())
    })?;
    let stats = sim.stats;
    if trace.tip.len() != reference.tip.len() {
        return Err(format!(
            "stopped after {} of {} output times",
            trace.tip.len(),
            reference.tip.len()
        ));
    }
    let tip_err = max_diff(&trace.tip, &reference.tip);
    let theta_err = trace.attitude_error(reference);
    if !(tip_err.is_finite() && theta_err.is_finite()) {
        return Err("non-finite error".into());
    }
    if tip_err > DIVERGED_TIP * tip_scale || theta_err > DIVERGED_THETA {
        return Err(format!(
            "diverged: tip error {tip_err:.1e} m (max|tip| {tip_scale:.1e} m), attitude error {theta_err:.1e} rad"
        ));
    }
    Ok(Measured {
        tip_err,
        tip_err_same: same_modes.map_or(f64::NAN, |s| max_diff(&trace.tip, &s.tip)),
        theta_err_same: same_modes.map_or(f64::NAN, |s| trace.attitude_error(s)),
        tip_rel: tip_err / tip_scale,
        theta_err,
        wall,
        rhs: stats.rhs_evals,
        steps: stats.steps,
    })
}

/// One more timed run of a case that succeeded (its result is not needed again).
pub fn time_case(scene: &Scene, path: &str, body: &dyn Body, case: Case) -> Option<f64> {
    let mut trace = Trace::default();
    let start = Instant::now();
    simulate(scene, path, body, case.model, case.scheme, &mut trace).ok()?;
    Some(start.elapsed().as_secs_f64())
}

pub fn reference_trace(
    scene: &Scene,
    path: &str,
    body: &dyn Body,
    spec: IntegratorSpec,
) -> anyhow::Result<(Trace, f64)> {
    let mut trace = Trace::default();
    let start = Instant::now();
    simulate(
        scene,
        path,
        body,
        ModelKind::Full,
        Scheme::Spec(spec),
        &mut trace,
    )
    .with_context(|| format!("reference run ({spec:?})"))?;
    Ok((trace, start.elapsed().as_secs_f64()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quasiflex_runtime::attitude::{quat_exp, quat_from_axis_angle, quat_mul};

    fn spatial_trace(e: &[[f64; 4]]) -> Trace {
        Trace {
            t: (0..e.len()).map(|k| k as f64).collect(),
            attitude: e.iter().map(|&q| Attitude::Quaternion(q)).collect(),
            tip: vec![0.0; e.len()],
        }
    }

    /// Two spatial traces that differ by known rotations give those angles, whatever the
    /// attitudes; the angle from the identity (the planar measure's analogue) would not.
    #[test]
    fn spatial_error_is_the_rotation_angle_between_the_attitudes() {
        let axis = [0.36, -0.48, 0.8]; // unit
        let a: Vec<[f64; 4]> = (0..5)
            .map(|k| quat_from_axis_angle(&axis, 0.4 + 0.5 * k as f64))
            .collect();
        // b = a ⊗ exp(π/2) with |π| = δ_k about axes that are not `axis`.
        let deltas = [1e-9, 3e-6, 2e-3, 0.25, 1.5];
        let b: Vec<[f64; 4]> = a
            .iter()
            .zip(deltas)
            .enumerate()
            .map(|(k, (e, d))| {
                let n = [(k as f64).cos(), (k as f64).sin(), 0.0];
                quat_mul(e, &quat_exp(&[d * n[0], d * n[1], d * n[2]]))
            })
            .collect();
        let (ta, tb) = (spatial_trace(&a), spatial_trace(&b));
        for k in 0..5 {
            let e = ta.attitude[k].error(&tb.attitude[k]);
            assert!(
                (e - deltas[k]).abs() <= 2e-15 * deltas[k].max(1.0),
                "{k}: {e} vs {}",
                deltas[k]
            );
            // The same attitude with the quaternion's sign flipped is no error.
            let neg = Attitude::Quaternion(a[k].map(|v| -v));
            assert!(ta.attitude[k].error(&neg) < 1e-15);
        }
        assert!((ta.attitude_error(&tb) - 1.5).abs() < 1e-14);
        // A turn of 0.3 rad about z against one of 0.3 rad about x: the same angle from the
        // identity, yet 0.3·√2 rad apart to first order (exactly 2 asin(sin 0.15·√(1 + cos² 0.15))).
        let z = quat_from_axis_angle(&[0.0, 0.0, 1.0], 0.3);
        let x = quat_from_axis_angle(&[1.0, 0.0, 0.0], 0.3);
        let exact = 2.0 * ((0.15f64).sin() * (1.0 + (0.15f64).cos().powi(2)).sqrt()).asin();
        let e = Attitude::Quaternion(z).error(&Attitude::Quaternion(x));
        assert!((e - exact).abs() < 1e-15, "{e} vs {exact}");
        assert!((e - 0.3 * 2f64.sqrt()).abs() < 1e-2);
    }

    /// The chart's spatial measure is the generated body's own `attitude_error`, and the trace
    /// records the quaternion of the full coordinates.
    #[test]
    fn spatial_attitude_agrees_with_the_body() {
        let body = quasiflex_bodies::REGISTRY.get("spacecraft").unwrap();
        let ny = body.info().coordinates.len();
        let state = |e: [f64; 4], q: f64| -> Vec<f64> {
            let mut y = vec![q; ny];
            y[..3].copy_from_slice(&[1.0, -2.0, 0.5]);
            y[3..7].copy_from_slice(&e);
            y
        };
        for k in 0..20 {
            let s = k as f64;
            let ea = quat_from_axis_angle(&[s.cos(), s.sin(), 0.3], 0.1 * s);
            let eb = quat_mul(&ea, &quat_exp(&[1e-3 * s, -2e-2, 0.1 * s.sin()]));
            let (ya, yb) = (state(ea, 1e-3 * s), state(eb, -1e-3));
            let (a, b) = (Attitude::of(body, &ya), Attitude::of(body, &yb));
            assert_eq!(a, Attitude::Quaternion(ea));
            assert_eq!(a.error(&b), body.attitude_error(&ya, &yb), "{k}");
        }
        // Planar bodies keep θ.
        let planar = quasiflex_bodies::REGISTRY.get("planar_beam").unwrap();
        let mut y = vec![0.0; planar.info().coordinates.len()];
        y[2] = 0.7;
        assert_eq!(
            Attitude::of(planar, &y),
            Attitude::Angle(planar.attitude(&y))
        );
        // Attitudes of two motion kinds do not compare.
        assert!(
            Attitude::Angle(0.0)
                .error(&Attitude::Quaternion(ea_id()))
                .is_nan()
        );
    }

    fn ea_id() -> [f64; 4] {
        [1.0, 0.0, 0.0, 0.0]
    }
}
