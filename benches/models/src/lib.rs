//! quasiflex-bench: three implementations of the same full planar beam model, for per-call
//! benchmarks and as independent checks of one another.
//!
//! Owns the benchmark bodies (`bodies/*.body`: a uniform clamped–free beam with its body frame
//! at the clamped end, so S_o, Φ̄, Φ̃ ≠ 0, with 1 to 32 modes), their generated modules
//! ([`generated`]), the run-time-assembled model ([`assembled`]: dynamic matrices, what a
//! library without code generation does) and the hand-derived fixed-size model ([`hand`]).
//! Both non-generated models are written from theory (S2), (T3), (E1)–(E3), never from the
//! generated code, so that agreement is evidence. It must not contain physics other crates need.

pub mod assembled;
pub mod hand;

use nalgebra::{SMatrix, SVector};
use quasiflex_runtime::linalg::Factorization;
use quasiflex_runtime::model::FullModel;

/// The body integrals of a planar beam (theory (S1), as plain arrays so that every model can be
/// built from the same numbers. Units: kg, kg m, kg m², N/m.
#[derive(Debug, Clone, Copy)]
pub struct BeamIntegrals<const N: usize> {
    /// `m = ∫dm`.
    pub m: f64,
    /// `S_o = ∫x dm`.
    pub s_o: f64,
    /// `I_o = ∫x² dm`.
    pub i_o: f64,
    /// `Φ̄ = ∫φ dm` (1×n).
    pub phi_bar: [f64; N],
    /// `Φ̃ = ∫x φ dm` (1×n).
    pub phi_tilde: [f64; N],
    /// Modal mass `M = ∫φᵀφ dm` (n×n, symmetric positive definite), row-major.
    pub m_qq: [[f64; N]; N],
    /// Stiffness `K` (n×n, symmetric), row-major.
    pub k: [[f64; N]; N],
}

/// The generated modules of `bodies/beam_<n>.body`, one per mode count; each names its body
/// type `Model` as well.
pub mod generated {
    quasiflex_runtime::include_bodies!();
}

/// The body integrals of a generated module as the generator computed them (the input of the
/// other two models): `integrals_of!(generated::beam_4)`.
#[macro_export]
macro_rules! integrals_of {
    ($m:path) => {{
        use $m as g;
        $crate::BeamIntegrals {
            m: g::M_TOTAL,
            s_o: g::S_O,
            i_o: g::I_O,
            phi_bar: g::PHI_BAR,
            phi_tilde: g::PHI_TILDE,
            m_qq: g::M_QQ,
            k: g::K,
        }
    }};
}

/// The full right-hand side `ẋ = M(y)⁻¹ f(y, x, u)` of any fixed-size model: mass matrix,
/// forcing, [`Factorization`] (Cholesky, LU fallback), solve. The generated and the hand model
/// go through exactly this function, so their timings differ only in the terms.
/// `None` if `M(y)` is singular or not finite.
#[inline]
pub fn full_rhs<const NQ: usize, M: FullModel<NQ, NQ>>(
    model: &M,
    y: &SVector<f64, NQ>,
    x: &SVector<f64, NQ>,
    u: &[f64],
) -> Option<SVector<f64, NQ>> {
    let mut m = SMatrix::<f64, NQ, NQ>::zeros();
    model.mass_matrix(y, &mut m);
    let mut f = SVector::<f64, NQ>::zeros();
    model.forcing(y, x, u, &mut f);
    Factorization::symmetric(m)?.solve_mut(&mut f);
    Some(f)
}

/// [`full_rhs`] with nalgebra's fixed-size Cholesky called directly, without the runtime's
/// finiteness and symmetry checks: the same pipeline as [`assembled::Assembled::rhs_into`],
/// so that comparison measures the terms and the storage, not the checks.
/// `None` if `M(y)` is not positive definite.
#[inline]
pub fn full_rhs_cholesky<const NQ: usize, M: FullModel<NQ, NQ>>(
    model: &M,
    y: &SVector<f64, NQ>,
    x: &SVector<f64, NQ>,
    u: &[f64],
) -> Option<SVector<f64, NQ>> {
    let mut m = SMatrix::<f64, NQ, NQ>::zeros();
    model.mass_matrix(y, &mut m);
    let mut f = SVector::<f64, NQ>::zeros();
    model.forcing(y, x, u, &mut f);
    m.cholesky()?.solve_mut(&mut f);
    Some(f)
}

/// A small deterministic generator (splitmix64) for reproducible test and benchmark states;
/// avoids a dependency for a few random numbers.
#[derive(Debug, Clone)]
pub struct SplitMix(u64);

impl SplitMix {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A random state `(y, x, u)` of plausible size: `R` within 1 m, any `θ`, modal coordinates
/// within ±0.05 (tip deflections of a few cm for mass-normalised modes), velocities within
/// ±1 m/s, ±1 rad/s, ±1 /s, torque within ±10 N m.
pub fn sample_state<const NQ: usize>(
    rng: &mut SplitMix,
) -> (SVector<f64, NQ>, SVector<f64, NQ>, [f64; 1]) {
    let y = SVector::<f64, NQ>::from_fn(|i, _| match i {
        0 | 1 => rng.uniform(-1.0, 1.0),
        2 => rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        _ => rng.uniform(-0.05, 0.05),
    });
    let x = SVector::<f64, NQ>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    (y, x, [rng.uniform(-10.0, 10.0)])
}
