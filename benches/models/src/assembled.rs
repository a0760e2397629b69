//! The run-time-assembled model: what a flexible-body library without code generation does.
//!
//! The body integrals arrive at run time as dynamic vectors and matrices; every call assembles
//! the mass matrix of theory (T3) in the planar embedding of 5.1 block by block, evaluates the
//! velocity terms of (E1)–(E3) (i.e. (S2)) with dynamic matrix–vector products, and solves
//! with nalgebra's dynamic Cholesky. Written from theory, not from the generated code.
//! Loads: one couple `τ = u[0]` about z (`N = τ`, `Q = 0`), as the benchmark bodies declare.

use crate::BeamIntegrals;
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// The planar beam of theory §5.1 with run-time integrals, in quasi-coordinates
/// `y = (Rx, Ry, θ, q)`, `x = (Vx, Vy, ω, p)`, both of length `3 + n`.
#[derive(Debug, Clone)]
pub struct Assembled {
    m: f64,
    s_o: f64,
    i_o: f64,
    phi_bar: DVector<f64>,
    phi_tilde: DVector<f64>,
    m_qq: DMatrix<f64>,
    k: DMatrix<f64>,
}

/// Buffers reused between calls, so that [`Assembled::rhs_into`] does not allocate: a fair
/// baseline, as a careful library would keep them.
#[derive(Debug, Clone)]
pub struct Workspace {
    mass: DMatrix<f64>,
    mq: DVector<f64>,
}

impl Assembled {
    /// The model of a body with integrals `b`, converted to dynamic storage (the constants
    /// of a generated module stand in for integrals a library would compute at start-up).
    pub fn new<const N: usize>(b: &BeamIntegrals<N>) -> Self {
        Self {
            m: b.m,
            s_o: b.s_o,
            i_o: b.i_o,
            phi_bar: DVector::from_column_slice(&b.phi_bar),
            phi_tilde: DVector::from_column_slice(&b.phi_tilde),
            m_qq: DMatrix::from_fn(N, N, |i, j| b.m_qq[i][j]),
            k: DMatrix::from_fn(N, N, |i, j| b.k[i][j]),
        }
    }

    /// Number of elastic coordinates `n`.
    pub fn modes(&self) -> usize {
        self.phi_bar.len()
    }

    /// Length `3 + n` of `y` and `x`.
    pub fn dim(&self) -> usize {
        3 + self.modes()
    }

    /// Buffers sized for this model.
    pub fn workspace(&self) -> Workspace {
        Workspace {
            mass: DMatrix::zeros(self.dim(), self.dim()),
            mq: DVector::zeros(self.modes()),
        }
    }

    /// `M(q)` of (T3) with `m I = m I₂`, `s̄ = (S_o, Φ̄q, 0)` (so `s̃̄` gives the `∓Φ̄q`, `S_o`
    /// couplings of V and ω), `J_zz(q) = I_o + qᵀMq`, `Ĵ(q)_z = Φ̃`, `Φ̄ = e_y Φ̄`; every entry
    /// of `mass` is written. `y.len() == mass.nrows() == 3 + n`.
    pub fn mass_matrix(&self, y: &DVector<f64>, mass: &mut DMatrix<f64>, mq: &mut DVector<f64>) {
        let n = self.modes();
        let q = y.rows(3, n);
        mq.gemv(1.0, &self.m_qq, &q, 0.0);
        let phi_q = self.phi_bar.dot(&q);
        mass.fill(0.0);
        // Rigid 3×3 block: translation, first moment of the deformed body, inertia J_zz(q).
        mass[(0, 0)] = self.m;
        mass[(1, 1)] = self.m;
        mass[(0, 2)] = -phi_q;
        mass[(2, 0)] = -phi_q;
        mass[(1, 2)] = self.s_o;
        mass[(2, 1)] = self.s_o;
        mass[(2, 2)] = self.i_o + q.dot(mq);
        // Rigid–elastic coupling: Φ̄ on the V_y row, Φ̃ on the ω row, and their transposes.
        mass.view_mut((1, 3), (1, n)).tr_copy_from(&self.phi_bar);
        mass.view_mut((2, 3), (1, n)).tr_copy_from(&self.phi_tilde);
        mass.view_mut((3, 1), (n, 1)).copy_from(&self.phi_bar);
        mass.view_mut((3, 2), (n, 1)).copy_from(&self.phi_tilde);
        mass.view_mut((3, 3), (n, n)).copy_from(&self.m_qq);
    }

    /// `f(y, x, u)` of `M ẋ = f`: (E1)–(E3) without the `ẋ` terms, moved to the right. In the
    /// plane (`ω = ω e_z`, `Γ = 0`, `c = 0`, `K_ω = ω²M`, `J̇ω = 2ω qᵀMp e_z`):
    /// `f_x = ω(m Vy + S_o ω + 2Φ̄p)`, `f_y = ω(ωΦ̄q − m Vx)`,
    /// `f_θ = τ − ω(S_o Vx + Vy Φ̄q + 2qᵀMp)`, `f_q = ω²Mq − Kq − ωVx Φ̄ᵀ`.
    pub fn forcing(
        &self,
        y: &DVector<f64>,
        x: &DVector<f64>,
        u: &[f64],
        f: &mut DVector<f64>,
        mq: &mut DVector<f64>,
    ) {
        let n = self.modes();
        let q = y.rows(3, n);
        let p = x.rows(3, n);
        let (vx, vy, w) = (x[0], x[1], x[2]);
        mq.gemv(1.0, &self.m_qq, &q, 0.0);
        let phi_q = self.phi_bar.dot(&q);
        // (E1): m ω × V, ω × (ω × s̄) and 2 ω × Φ̄p, with the sign of the right-hand side.
        f[0] = w * (self.m * vy + self.s_o * w + 2.0 * self.phi_bar.dot(&p));
        f[1] = w * (w * phi_q - self.m * vx);
        // (E2): s̄ × a's ω × V part, J̇ω = 2ω qᵀMp; ω × Jω = 0 and ω × Ĵp = 0 in the plane.
        f[2] = u[0] - w * (self.s_o * vx + vy * phi_q + 2.0 * mq.dot(&p));
        // (E3): centrifugal softening K_ω q = ω²Mq, elastic −Kq, Φ̄ᵀ(ω × V), in place:
        // fq = Φ̄, then fq = Kq + ωVx Φ̄, then fq = ω²Mq − fq.
        let mut fq = f.rows_mut(3, n);
        fq.copy_from(&self.phi_bar);
        fq.gemv(1.0, &self.k, &q, w * vx);
        fq.axpy(w * w, mq, -1.0);
    }

    /// `ẋ = M⁻¹ f` into `xdot` without allocating; `false` if `M` is not positive definite.
    pub fn rhs_into(
        &self,
        ws: &mut Workspace,
        y: &DVector<f64>,
        x: &DVector<f64>,
        u: &[f64],
        xdot: &mut DVector<f64>,
    ) -> bool {
        self.mass_matrix(y, &mut ws.mass, &mut ws.mq);
        self.forcing(y, x, u, xdot, &mut ws.mq);
        // nalgebra's Cholesky takes the matrix by value; take the buffer and get it back.
        let mass = std::mem::replace(&mut ws.mass, DMatrix::zeros(0, 0));
        match Cholesky::<f64, Dyn>::new(mass) {
            Some(chol) => {
                chol.solve_mut(xdot);
                ws.mass = chol.unpack();
                true
            }
            None => {
                ws.mass = DMatrix::zeros(self.dim(), self.dim());
                false
            }
        }
    }

    /// `ẋ = M(y)⁻¹ f(y, x, u)`, allocating every temporary, as the simplest library call does.
    /// `None` if `M` is not positive definite.
    pub fn rhs(&self, y: &DVector<f64>, x: &DVector<f64>, u: &[f64]) -> Option<DVector<f64>> {
        let mut ws = self.workspace();
        let mut xdot = DVector::zeros(self.dim());
        self.rhs_into(&mut ws, y, x, u, &mut xdot).then_some(xdot)
    }
}

/// The zero- and first-order terms assembled at run time (the same hand derivation as
/// [`crate::hand::Hand`]'s, on dynamic storage): `M̂0 ẋ1 + D x1 + K̂ y1 = d` about the rigid
/// motion `x0 = (Vx0, Vy0, ω0)` with rate `xd0`. Every entry of the outputs is written.
impl Assembled {
    /// `f0 = (ω(m Vy + S_o ω), −m ω Vx, τ − ω S_o Vx)` into `f` (length 3).
    pub fn zero_forcing(&self, x0: &[f64; 3], u: &[f64], f: &mut DVector<f64>) {
        let [vx, vy, w] = *x0;
        f[0] = w * (self.m * vy + self.s_o * w);
        f[1] = -self.m * w * vx;
        f[2] = u[0] - w * self.s_o * vx;
    }

    /// `D = −∂f/∂x` at `q = p = 0`, `(3 + n)²`.
    pub fn first_damping(&self, x0: &[f64; 3], d: &mut DMatrix<f64>) {
        let [vx, vy, w] = *x0;
        d.fill(0.0);
        d[(0, 1)] = -self.m * w;
        d[(0, 2)] = -(self.m * vy + 2.0 * self.s_o * w);
        d[(1, 0)] = self.m * w;
        d[(1, 2)] = self.m * vx;
        d[(2, 0)] = w * self.s_o;
        d[(2, 2)] = self.s_o * vx;
        // Loops, not `&phi_bar * w`: no temporaries, as a careful library would write it.
        for (i, &phi) in self.phi_bar.iter().enumerate() {
            d[(0, 3 + i)] = -2.0 * w * phi;
            d[(3 + i, 0)] = w * phi;
            d[(3 + i, 2)] = vx * phi;
        }
    }

    /// `K̂ = ∂E/∂y` at `q = p = 0`, `(3 + n)²`: `q1` columns only.
    pub fn first_stiffness(&self, x0: &[f64; 3], xd0: &[f64; 3], k: &mut DMatrix<f64>) {
        let [_, vy, w] = *x0;
        let [vxd, _, wd] = *xd0;
        let n = self.modes();
        k.fill(0.0);
        for (i, &phi) in self.phi_bar.iter().enumerate() {
            k[(0, 3 + i)] = -wd * phi;
            k[(1, 3 + i)] = -w * w * phi;
            k[(2, 3 + i)] = (w * vy - vxd) * phi;
        }
        let mut kq = k.view_mut((3, 3), (n, n));
        kq.copy_from(&self.k);
        kq.zip_apply(&self.m_qq, |kij, mij| *kij -= w * w * mij);
    }

    /// `d = −E(z0)`, length `3 + n`.
    pub fn first_forcing(&self, x0: &[f64; 3], xd0: &[f64; 3], d: &mut DVector<f64>) {
        let [vx, _, w] = *x0;
        let [_, vyd, wd] = *xd0;
        let n = self.modes();
        d.fill(0.0);
        let mut dq = d.rows_mut(3, n);
        dq.copy_from(&self.phi_bar);
        dq *= -(vyd + w * vx);
        dq.axpy(-wd, &self.phi_tilde, 1.0);
    }
}
