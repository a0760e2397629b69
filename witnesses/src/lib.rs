//! quasiflex-witnesses: hand-written reference equations for the planar free beam (theory
//! section 5) and independent witnesses for them. Nothing here is generated; it is the oracle
//! the generated code is checked against, and it is its own crate so that `quasiflex check`
//! (and a user's crate, which links the command line) needs none of the shipped bodies.
//!
//! Must not touch: the generator (`quasiflex-codegen`, a test-only dependency for its
//! quadrature) or the runtime; a witness that used either would no longer be independent.
//!
//! * [`planar_beam`] — the correct zero- and first-order equations (S4)–(S8), the load
//!   residual `d_q` (5.3) and the exact nonlinear equations (S2), (S3).
//! * [`printed`] — the seed's equations (17)–(23) exactly as printed, slips included, and
//!   a term-by-term comparison.
//! * [`dalembert`] — the same mechanics from lumped material points (virtual work), without
//!   Lagrange's equations or body integrals.
//! * [`corotational`] — a co-rotational finite-element cantilever on a prescribed hub, the
//!   mode-free witness for geometric stiffening and the spin-up benchmark (theory §6.1).
//!
//! # Term keys
//! An equation is returned as the additive terms of `LHS − RHS = 0`. Each [`Term`] is a
//! monomial: a numeric coefficient (sign and integer factor, e.g. `-2`) times a product of
//! *factors*. The key is the canonical product of the factors; the value is the coefficient
//! times the product of the factor values. A key never carries a sign or a number.
//!
//! Factors (in canonical order; a factor repeated `k` times is written `f^k`):
//! 1. body constants `m`, `S_o`, `I_o`;
//! 2. scalar loads `F_x0`, `F_y0`, `M_o0`, `F_x1`, `F_y1`, `M_o1`, `Mbar_o0`;
//! 3. trigonometry of the zero-order angle `s0` = sin θ0, `c0` = cos θ0;
//! 4. zero-order rates `dtheta0`, `ddtheta0`, `ddRx0`, `ddRy0`;
//! 5. first-order quantities `theta1`, `dtheta1`, `ddtheta1`, `ddRx1`, `ddRy1`;
//! 6. at most one vector structure, last. In scalar equations these are sums over modes:
//!    `Phi_bar*q`, `Phi_bar*dq`, `Phi_bar*ddq`, `Phi_tilde*ddq`, `Mtilde_o0*q`. In the modal
//!    rows (23) they are the row-`i` entry of `Phi_bar^T`, `Phi_tilde^T`, `M*ddq`, `M*q`,
//!    `K*q`, `Q0`, `Q1`, `Qbar`.
//!
//! Factors are sorted into this order whatever order they were written in, so a printed
//! `c θ0 S_o Φ̄ q̈` has key `S_o*c0*Phi_bar*ddq`. Consequences: a term printed correctly has
//! the same key and value as the correct one; a sign slip has the same key and the opposite
//! value; a wrong or extra factor (θ̇0 for θ̈0, an extra `S_o`, θ̈1 for θ̈0θ1) changes the key,
//! so it shows as one term missing and one term extra. `(K − θ̇0²M)q` is two terms,
//! `K*q` and `dtheta0^2*M*q`.
//!
//! `theory §x.y` and `theory (label)` in this crate cite `docs/theory.md`.

// The witnesses' fields and rows are named after theory's symbols.
#![allow(missing_docs)]

pub mod corotational;
pub mod dalembert;
pub mod planar_beam;
pub mod printed;
pub mod spatial;
pub mod witness;

/// Body integrals of the planar beam, theory (S1): `m = ∫dm`, `s_o = S_o = ∫x dm`,
/// `i_o = I_o = ∫x² dm`, `phi_bar = Φ̄ = ∫φ dm`, `phi_tilde = Φ̃ = ∫xφ dm`,
/// `m_qq = M = ∫φᵀφ dm` (n×n), `k = K` (n×n).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarBeamData {
    pub m: f64,
    pub s_o: f64,
    pub i_o: f64,
    pub phi_bar: Vec<f64>,
    pub phi_tilde: Vec<f64>,
    pub m_qq: Vec<Vec<f64>>,
    pub k: Vec<Vec<f64>>,
}

impl PlanarBeamData {
    /// Number of elastic coordinates.
    pub fn n(&self) -> usize {
        self.phi_bar.len()
    }

    /// theory §7.5: uniform beam `L = ρA = EI = 1`, origin at the end, `φ_i = x^{i+1}`.
    pub fn theory_7_5() -> Self {
        let n = 3;
        let idx = |i: usize| (i + 1) as f64; // 1-based mode number
        Self {
            m: 1.0,
            s_o: 0.5,
            i_o: 1.0 / 3.0,
            phi_bar: (0..n).map(|i| 1.0 / (idx(i) + 2.0)).collect(),
            phi_tilde: (0..n).map(|i| 1.0 / (idx(i) + 3.0)).collect(),
            m_qq: (0..n)
                .map(|i| (0..n).map(|j| 1.0 / (idx(i) + idx(j) + 3.0)).collect())
                .collect(),
            k: (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            let (a, b) = (idx(i), idx(j));
                            a * (a + 1.0) * b * (b + 1.0) / (a + b - 1.0)
                        })
                        .collect()
                })
                .collect(),
        }
    }
}

/// Zero-order rigid motion: θ0, θ̇0, θ̈0, R̈x0, R̈y0 (inertial components).
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroOrder {
    pub theta: f64,
    pub dtheta: f64,
    pub ddtheta: f64,
    pub ddrx: f64,
    pub ddry: f64,
}

/// First-order motion: θ1, θ̇1, θ̈1, R̈x1, R̈y1 and the (first-order) elastic q, q̇, q̈.
#[derive(Clone, Debug, PartialEq)]
pub struct FirstOrder {
    pub theta: f64,
    pub dtheta: f64,
    pub ddtheta: f64,
    pub ddrx: f64,
    pub ddry: f64,
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    pub ddq: Vec<f64>,
}

/// Generalised loads in inertial coordinates. Zero-order part and first-order part; the
/// load-linearisation coefficients of theory §5.4 (bar M_o0, tilde M_o0, bar Q — zero for
/// loads given as functions of time).
///
/// Contract: the moment about `o` and the modal load, expanded about the zero-order motion,
/// are `M_o = mo0 + mo1 − mbar_o0·θ1 − mtilde_o0·q` and `Q = q0 + q1 − qbar·θ1`, i.e.
/// `mbar_o0 = −∂M_o/∂θ`, `mtilde_o0 = −∂M_o/∂q`, `qbar = −∂Q/∂θ` at `q = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarLoads {
    pub fx0: f64,
    pub fy0: f64,
    pub mo0: f64,
    pub q0: Vec<f64>,
    pub fx1: f64,
    pub fy1: f64,
    pub mo1: f64,
    pub q1: Vec<f64>,
    pub mbar_o0: f64,
    pub mtilde_o0: Vec<f64>,
    pub qbar: Vec<f64>,
}

impl PlanarLoads {
    /// No loads at all, `n` elastic coordinates.
    pub fn zero(n: usize) -> Self {
        Self {
            fx0: 0.0,
            fy0: 0.0,
            mo0: 0.0,
            q0: vec![0.0; n],
            fx1: 0.0,
            fy1: 0.0,
            mo1: 0.0,
            q1: vec![0.0; n],
            mbar_o0: 0.0,
            mtilde_o0: vec![0.0; n],
            qbar: vec![0.0; n],
        }
    }
}

/// One additive term of an equation written as LHS − RHS = 0 (key scheme: module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Term {
    pub key: String,
    pub value: f64,
}

/// Sum of the terms: the residual of the equation.
pub fn residual(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.value).sum()
}

/// Canonical order of the factors (module docs). Vector structures must come last and
/// there is at most one per term.
const SCALAR_FACTORS: [&str; 21] = [
    "m", "S_o", "I_o", "F_x0", "F_y0", "M_o0", "F_x1", "F_y1", "M_o1", "Mbar_o0", "s0", "c0",
    "dtheta0", "ddtheta0", "ddRx0", "ddRy0", "theta1", "dtheta1", "ddtheta1", "ddRx1", "ddRy1",
];
const VECTOR_FACTORS: [&str; 13] = [
    "Phi_bar*q",
    "Phi_bar*dq",
    "Phi_bar*ddq",
    "Phi_tilde*ddq",
    "Mtilde_o0*q",
    "Phi_bar^T",
    "Phi_tilde^T",
    "M*ddq",
    "M*q",
    "K*q",
    "Q0",
    "Q1",
    "Qbar",
];

fn rank(f: &str) -> usize {
    SCALAR_FACTORS
        .iter()
        .chain(VECTOR_FACTORS.iter())
        .position(|g| *g == f)
        .unwrap_or_else(|| panic!("unknown factor {f:?}"))
}

/// Canonical key of a product of factors (module docs).
pub fn canonical_key(factors: &[&str]) -> String {
    let mut fs: Vec<&str> = factors.to_vec();
    fs.sort_by_key(|f| rank(f));
    let n_vec = fs.iter().filter(|f| VECTOR_FACTORS.contains(f)).count();
    assert!(n_vec <= 1, "more than one vector structure in {factors:?}");
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < fs.len() {
        let mut j = i;
        while j < fs.len() && fs[j] == fs[i] {
            j += 1;
        }
        parts.push(if j - i == 1 {
            fs[i].to_string()
        } else {
            format!("{}^{}", fs[i], j - i)
        });
        i = j;
    }
    parts.join("*")
}

/// Everything a factor can be evaluated from. `row` selects the mode for the modal rows.
pub(crate) struct Ctx<'a> {
    pub data: &'a PlanarBeamData,
    pub z: &'a ZeroOrder,
    pub f: Option<&'a FirstOrder>,
    pub l: &'a PlanarLoads,
    pub row: Option<usize>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn mat_row_dot(a: &[Vec<f64>], i: usize, x: &[f64]) -> f64 {
    dot(&a[i], x)
}

impl Ctx<'_> {
    fn first(&self) -> &FirstOrder {
        self.f.expect("first-order factor in a zero-order equation")
    }

    fn row(&self) -> usize {
        self.row.expect("modal-row factor outside a modal row")
    }

    fn factor(&self, name: &str) -> f64 {
        let (d, z, l) = (self.data, self.z, self.l);
        match name {
            "m" => d.m,
            "S_o" => d.s_o,
            "I_o" => d.i_o,
            "F_x0" => l.fx0,
            "F_y0" => l.fy0,
            "M_o0" => l.mo0,
            "F_x1" => l.fx1,
            "F_y1" => l.fy1,
            "M_o1" => l.mo1,
            "Mbar_o0" => l.mbar_o0,
            "s0" => z.theta.sin(),
            "c0" => z.theta.cos(),
            "dtheta0" => z.dtheta,
            "ddtheta0" => z.ddtheta,
            "ddRx0" => z.ddrx,
            "ddRy0" => z.ddry,
            "theta1" => self.first().theta,
            "dtheta1" => self.first().dtheta,
            "ddtheta1" => self.first().ddtheta,
            "ddRx1" => self.first().ddrx,
            "ddRy1" => self.first().ddry,
            "Phi_bar*q" => dot(&d.phi_bar, &self.first().q),
            "Phi_bar*dq" => dot(&d.phi_bar, &self.first().dq),
            "Phi_bar*ddq" => dot(&d.phi_bar, &self.first().ddq),
            "Phi_tilde*ddq" => dot(&d.phi_tilde, &self.first().ddq),
            "Mtilde_o0*q" => dot(&l.mtilde_o0, &self.first().q),
            "Phi_bar^T" => d.phi_bar[self.row()],
            "Phi_tilde^T" => d.phi_tilde[self.row()],
            "M*ddq" => mat_row_dot(&d.m_qq, self.row(), &self.first().ddq),
            "M*q" => mat_row_dot(&d.m_qq, self.row(), &self.first().q),
            "K*q" => mat_row_dot(&d.k, self.row(), &self.first().q),
            "Q0" => l.q0[self.row()],
            "Q1" => l.q1[self.row()],
            "Qbar" => l.qbar[self.row()],
            _ => panic!("unknown factor {name:?}"),
        }
    }

    /// The term `coeff · Π factors`, keyed canonically.
    pub fn term(&self, coeff: f64, factors: &[&str]) -> Term {
        Term {
            key: canonical_key(factors),
            value: coeff * factors.iter().map(|f| self.factor(f)).product::<f64>(),
        }
    }
}

#[cfg(test)]
pub(crate) mod testutil {
    /// Deterministic xorshift generator for reproducible "random" states.
    pub struct Rng(u64);
    impl Rng {
        pub fn new(seed: u64) -> Self {
            Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }
        /// Uniform in [-1, 1).
        pub fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        pub fn vec(&mut self, n: usize) -> Vec<f64> {
            (0..n).map(|_| self.uniform()).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_canonical_and_sign_free() {
        assert_eq!(canonical_key(&["ddtheta0", "s0", "S_o"]), "S_o*s0*ddtheta0");
        assert_eq!(
            canonical_key(&["Phi_bar*ddq", "S_o", "c0"]),
            "S_o*c0*Phi_bar*ddq"
        );
        assert_eq!(
            canonical_key(&["dtheta0", "S_o", "dtheta0", "c0"]),
            "S_o*c0*dtheta0^2"
        );
        assert_ne!(
            canonical_key(&["S_o", "c0", "dtheta0", "theta1"]),
            canonical_key(&["S_o", "c0", "ddtheta0", "theta1"])
        );
    }

    #[test]
    fn theory_7_5_stiffness() {
        let d = PlanarBeamData::theory_7_5();
        let k = [[4.0, 6.0, 8.0], [6.0, 12.0, 18.0], [8.0, 18.0, 28.8]];
        for (row, want) in d.k.iter().zip(&k) {
            for (a, b) in row.iter().zip(want) {
                assert!((a - b).abs() < 1e-14);
            }
        }
        assert!((d.m_qq[0][0] - 0.2).abs() < 1e-15);
    }
}
