//! What a generated body is to everything that runs it, whatever its motion kind.
//!
//! The generator emits, per body, a unit type implementing [`Body`] and a [`BodyInfo`] constant:
//! names, sizes, load names, the stations and mode shapes that plots and tip outputs need, and
//! the glue that maps a scene's initial state into the body's coordinates. [`Body::simulate`]
//! is where the generated code names its concrete sizes (stable Rust cannot compute `2·NQ` in a
//! generic context); behind it the integration is monomorphised, so the object-safe interface
//! costs one virtual call per output time, not per step. A build script writes a [`Registry`]
//! of every body it generated, and [`include_bodies!`](crate::include_bodies) includes it.

use crate::model::Momentum;
use crate::scene::{Initial, ModelKind};
use crate::simulate::{Observer, Run, RunOutcome, SimulateError};

/// How the body frame moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionKind {
    /// In the plane: rigid coordinates `Rx, Ry, θ`.
    Planar,
    /// In space: position and orientation.
    Spatial,
}

/// What a generated body declares about itself. All slices are generated constants.
#[derive(Debug, Clone, Copy)]
pub struct BodyInfo {
    /// Registry name: the generated module (`planar_beam`, `planar_beam_n8`).
    pub name: &'static str,
    /// Registry name of the declaration this is a variant of (its `.body` file stem).
    pub base: &'static str,
    /// The body's name in its `.body` file (`PlanarBeam`).
    pub declared: &'static str,
    /// The `.body` file it was generated from, as the build script named it.
    pub source: &'static str,
    /// How the body frame moves.
    pub motion: MotionKind,
    /// Number of elastic coordinates.
    pub n_modes: usize,
    /// Number of rigid coordinates at the start of `y` (the elastic ones follow).
    pub rigid_coordinates: usize,
    /// Number of rigid quasi-velocities at the start of `x`.
    pub rigid_velocities: usize,
    /// Names of the full model's coordinates `y`, in order (CSV column names).
    pub coordinates: &'static [&'static str],
    /// Names of the full model's quasi-velocities `x`, in order.
    pub velocities: &'static [&'static str],
    /// Declared loads, in the order of the `u` slices.
    pub loads: &'static [&'static str],
    /// Characteristic length `ℓ` of the deflection ratio (theory §6.2), m.
    pub length: f64,
    /// Body-frame stations along the line, m, from one end to the other.
    pub stations: &'static [f64],
    /// Mode shapes at `stations`, row-major (`n_modes` values per station).
    pub mode_shapes: &'static [f64],
    /// Mode values at the line's end: tip deflection `= tip_modes · q`.
    pub tip_modes: &'static [f64],
    /// Mode slopes `∂φ/∂x` at `stations`, row-major like `mode_shapes` (theory §6.2: the linear
    /// field is valid while `|∂u/∂x| ≪ 1`).
    pub mode_slopes: &'static [f64],
    /// Lowest elastic frequency with the rigid motion held, rad/s: `√λ_min(K, M_qq)` (the
    /// free–free frequency in mean axes, the cantilever one in a root frame). The spin rule of
    /// theory §6.1 compares the spin with it.
    pub first_frequency: f64,
    /// Whether the body was generated with geometric stiffening (theory §6.1, G1); without it the
    /// spin rule applies.
    pub stiffening: bool,
}

impl BodyInfo {
    /// The elastic coordinates `q` of a full coordinate vector `y`.
    pub fn modal<'a>(&self, y: &'a [f64]) -> &'a [f64] {
        &y[self.rigid_coordinates..self.rigid_coordinates + self.n_modes]
    }

    /// Tip deflection `Φ(x_tip) q` of a full coordinate vector `y`, m.
    pub fn tip_deflection(&self, y: &[f64]) -> f64 {
        self.tip_modes
            .iter()
            .zip(self.modal(y))
            .map(|(phi, q)| phi * q)
            .sum()
    }

    /// `(max |Φ q|, max |Φ' q|)` over the stations for the elastic coordinates `q` (one per
    /// mode): the largest deflection, m, and slope of the linear deformation field (theory §6.2).
    /// NaN if any entry is NaN, so that a bad state never reads as small.
    pub fn deformation(&self, q: &[f64]) -> (f64, f64) {
        (
            self.max_field(self.mode_shapes, q),
            self.max_field(self.mode_slopes, q),
        )
    }

    /// `max_s |Σ_k table[s][k] q_k|` over the stations, each station's sum in four interleaved
    /// partial sums (independent additions the processor overlaps, instead of one dependent
    /// chain of `n`): a monitor's measure, equal to the plain sum to rounding.
    fn max_field(&self, table: &[f64], q: &[f64]) -> f64 {
        let n = self.n_modes.max(1);
        let q = &q[..n.min(q.len())];
        let mut worst = 0.0_f64;
        for row in table.chunks_exact(n).take(self.stations.len()) {
            let mut part = [0.0_f64; 4];
            let (rows, qs) = (row.chunks_exact(4), q.chunks_exact(4));
            let (row_rest, q_rest) = (rows.remainder(), qs.remainder());
            for (r, qk) in rows.zip(qs) {
                // Fixed-size views: no bounds checks, so the four lanes vectorise.
                let (r, qk): (&[f64; 4], &[f64; 4]) = (
                    r.try_into().expect("a chunk of four"),
                    qk.try_into().expect("a chunk of four"),
                );
                for i in 0..4 {
                    part[i] += r[i] * qk[i];
                }
            }
            let tail: f64 = row_rest.iter().zip(q_rest).map(|(r, q)| r * q).sum();
            let v = ((part[0] + part[1]) + (part[2] + part[3]) + tail).abs();
            // NaN is kept: a bad state never reads as small.
            worst = if v.is_nan() || worst.is_nan() {
                f64::NAN
            } else {
                worst.max(v)
            };
        }
        worst
    }

    /// Deflection `Φ(X_s) q` at every station of [`BodyInfo::stations`], m.
    pub fn deflection(&self, y: &[f64]) -> Vec<f64> {
        let q = self.modal(y);
        self.mode_shapes
            .chunks_exact(self.n_modes.max(1))
            .take(self.stations.len())
            .map(|row| row.iter().zip(q).map(|(phi, q)| phi * q).sum())
            .collect()
    }
}

/// A generated body, as the runtime and the command line use it. Implemented by generated code
/// only; everything the caller passes and receives is in the full model's coordinates.
///
/// The state slices of [`Body::state_energy`], [`Body::state_momentum`], [`Body::attitude`],
/// [`Body::attitude_error`] and [`Body::inertial_residuals`] must have the body's sizes (`info().coordinates.len()` and
/// `info().velocities.len()`; the rigid part's for the zero order); the generated code panics
/// otherwise. [`Body::simulate`] checks its initial state and returns an error instead.
pub trait Body: Sync + 'static {
    /// What the body declares.
    fn info(&self) -> &'static BodyInfo;

    /// The full model's `(y, x)` for a scene's initial block and modal state (`q`, `p` have
    /// one value per mode).
    fn initial_state(&self, initial: &Initial, q: &[f64], p: &[f64]) -> (Vec<f64>, Vec<f64>);

    /// Integrates `run` with the chosen model, reporting every output time to `observer` in
    /// the full model's coordinates (the perturbation solution reconstructed, the rigid one
    /// with zero deformation).
    fn simulate(
        &self,
        run: Run<'_>,
        observer: &mut Observer<'_>,
    ) -> Result<RunOutcome, SimulateError>;

    /// Whether the build generated `model` (a `.body` may list only some `orders`); running an
    /// absent one is [`SimulateError::NotGenerated`].
    fn generated(&self, model: ModelKind) -> bool {
        let _ = model;
        true
    }

    /// Total mechanical energy `E = T + V` of a full state, J.
    fn state_energy(&self, y: &[f64], x: &[f64]) -> f64;

    /// Inertial linear and angular momentum of a full state.
    fn state_momentum(&self, y: &[f64], x: &[f64]) -> Momentum;

    /// The attitude as one angle, rad: planar `θ`; spatial, the rotation angle from the
    /// identity ([`crate::attitude::rotation_angle_between`] of `IDENTITY` and `y[3..7]`), which
    /// says how far the body turned but not about what. Compare two attitudes with
    /// [`Body::attitude_error`], not by the difference of these.
    fn attitude(&self, y: &[f64]) -> f64;

    /// The attitude error between two coordinate vectors, rad. The default,
    /// `|attitude(ya) − attitude(yb)|`, is the planar one; a spatial body overrides it with the
    /// angle of the rotation between them
    /// ([`crate::attitude::rotation_angle_between`] over `y[3..7]`), which is zero only for
    /// equal attitudes.
    fn attitude_error(&self, ya: &[f64], yb: &[f64]) -> f64 {
        (self.attitude(ya) - self.attitude(yb)).abs()
    }

    /// Residuals of the zero- and first-order equations in inertial coordinates (theory §5.4,
    /// eqs. (17)–(23) for a planar body), from the compiled generated functions:
    /// `M0 ÿ0 − f0` then `M1 ÿ1 + D ẏ1 + K y1 − f1`. `zero` and `first` are `(y, ẏ, ÿ)`.
    /// `None` where the body has no such form.
    fn inertial_residuals(
        &self,
        _zero: [&[f64]; 3],
        _first: [&[f64]; 3],
        _u: &[f64],
    ) -> Option<Vec<f64>> {
        None
    }
}

/// Every body a build generated, by registry name (written by `Builder::bodies_in`).
#[derive(Clone, Copy)]
pub struct Registry {
    bodies: &'static [&'static dyn Body],
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Registry {
    /// A registry of these bodies (generated code calls this).
    pub const fn new(bodies: &'static [&'static dyn Body]) -> Self {
        Registry { bodies }
    }

    /// Every body, in the order the build generated them.
    pub fn bodies(&self) -> &'static [&'static dyn Body] {
        self.bodies
    }

    /// Registry names, in order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.bodies.iter().map(|b| b.info().name)
    }

    /// The body of this registry name.
    pub fn get(&self, name: &str) -> Option<&'static dyn Body> {
        self.bodies.iter().copied().find(|b| b.info().name == name)
    }

    /// The body generated from this `.body` file with its own mode count.
    pub fn by_source(&self, stem: &str) -> Option<&'static dyn Body> {
        self.get(stem).filter(|b| b.info().base == stem)
    }

    /// Every mode-count variant of the declaration `base` (itself included) without geometric
    /// stiffening, by mode count; of two with the same count the first generated is kept.
    /// [`Registry::variants_of`] gives a stiffened body's own family.
    pub fn variants(&self, base: &str) -> Vec<&'static dyn Body> {
        self.family(base, false)
    }

    /// Every mode-count variant of `body`'s declaration with `body`'s equations (the same
    /// stiffening: a stiffened and an unstiffened module of one mode count are different
    /// models), by mode count; of two with the same count the first generated is kept.
    pub fn variants_of(&self, body: &dyn Body) -> Vec<&'static dyn Body> {
        self.family(body.info().base, body.info().stiffening)
    }

    fn family(&self, base: &str, stiffening: bool) -> Vec<&'static dyn Body> {
        let mut out: Vec<&'static dyn Body> = Vec::new();
        for b in self.bodies.iter().copied() {
            let info = b.info();
            if info.base == base
                && info.stiffening == stiffening
                && !out.iter().any(|o| o.info().n_modes == info.n_modes)
            {
                out.push(b);
            }
        }
        out.sort_by_key(|b| b.info().n_modes);
        out
    }
}

/// Includes the bodies a build script generated with `quasiflex_codegen::Builder` (one module
/// per body and variant, and `REGISTRY`), under the lint policy for generated code: the
/// generated modules are warning-free under `#![deny(warnings, missing_docs)]`, and clippy's
/// style lints, which a user's crate may set stricter, do not apply to them.
///
/// ```ignore
/// quasiflex_runtime::include_bodies!();          // OUT_DIR/quasiflex_bodies.rs
/// quasiflex_runtime::include_bodies!("mine.rs"); // another registry file name
/// ```
#[macro_export]
macro_rules! include_bodies {
    () => {
        $crate::include_bodies!("quasiflex_bodies.rs");
    };
    ($registry:literal) => {
        #[allow(clippy::all, clippy::pedantic, clippy::nursery)]
        mod quasiflex_generated {
            include!(concat!(env!("OUT_DIR"), "/", $registry));
        }
        pub use quasiflex_generated::*;
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body of `stations` stations and `n` modes with pseudo-random shapes.
    fn info(stations: &'static [f64], shapes: &'static [f64], n: usize) -> BodyInfo {
        BodyInfo {
            name: "t",
            base: "t",
            declared: "T",
            source: "t.body",
            motion: MotionKind::Planar,
            n_modes: n,
            rigid_coordinates: 3,
            rigid_velocities: 3,
            coordinates: &[],
            velocities: &[],
            loads: &[],
            length: 1.0,
            stations,
            mode_shapes: shapes,
            tip_modes: &[],
            mode_slopes: shapes,
            first_frequency: 1.0,
            stiffening: false,
        }
    }

    fn leak(v: Vec<f64>) -> &'static [f64] {
        Box::leak(v.into_boxed_slice())
    }

    /// The interleaved sums are the plain per-station sums to rounding (mode counts with and
    /// without a remainder), and a NaN anywhere is NaN.
    #[test]
    fn deformation_is_the_plain_maximum() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (stations, n) in [(33, 16), (7, 4), (8, 1), (17, 5)] {
            let shapes: Vec<f64> = (0..stations * n).map(|_| next()).collect();
            let q: Vec<f64> = (0..n).map(|_| next() * 1e-3).collect();
            let plain = shapes
                .chunks_exact(n)
                .map(|row| row.iter().zip(&q).map(|(p, q)| p * q).sum::<f64>().abs())
                .fold(0.0_f64, f64::max);
            let body = info(leak(vec![0.0; stations]), leak(shapes), n);
            let (deflection, slope) = body.deformation(&q);
            let scale: f64 = q.iter().map(|v| v.abs()).sum();
            assert!(
                (deflection - plain).abs() <= 4.0 * f64::EPSILON * scale,
                "{stations} × {n}: {deflection} vs {plain}"
            );
            assert_eq!(slope, deflection);
            let mut bad = q.clone();
            bad[n - 1] = f64::NAN;
            assert!(body.deformation(&bad).0.is_nan());
        }
    }
}
