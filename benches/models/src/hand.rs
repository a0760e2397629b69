//! The hand-derived model: theory (S2) written out by hand for speed with fixed-size matrices,
//! generic over the mode count.
//!
//! Stable Rust cannot write `SMatrix<f64, {N + 3}, …>`, so the type carries both `N` (modes)
//! and `NQ = N + 3` (coordinates), checked at compile time. It is written for general
//! symmetric `M` and `K`, as (S2) states them: it does not know that mass-normalised
//! clamped–free modes make both diagonal (the generator does, from the constants).
//! Loads: one couple `τ = u[0]` about z (`N = τ`, `Q = 0`, theory §3.2), as the benchmark bodies
//! declare.

use crate::BeamIntegrals;
use nalgebra::{SMatrix, SVector};
use quasiflex_runtime::model::{FullModel, Momentum};

/// The planar beam of theory §5.1, body frame at `x = 0`, in quasi-coordinates
/// `y = (Rx, Ry, θ, q)`, `x = (Vx, Vy, ω, p)`.
#[derive(Debug, Clone)]
pub struct Hand<const N: usize, const NQ: usize> {
    m: f64,
    s_o: f64,
    i_o: f64,
    phi_bar: SVector<f64, N>,
    phi_tilde: SVector<f64, N>,
    m_qq: SMatrix<f64, N, N>,
    k: SMatrix<f64, N, N>,
}

impl<const N: usize, const NQ: usize> Hand<N, NQ> {
    /// Fails to compile unless `NQ = N + 3` (3 rigid coordinates).
    const SIZES_AGREE: () = assert!(NQ == N + 3, "NQ must be N + 3");

    /// The model of a body with integrals `b`.
    pub fn new(b: &BeamIntegrals<N>) -> Self {
        let () = Self::SIZES_AGREE;
        Self {
            m: b.m,
            s_o: b.s_o,
            i_o: b.i_o,
            phi_bar: SVector::from(b.phi_bar),
            phi_tilde: SVector::from(b.phi_tilde),
            m_qq: SMatrix::from_fn(|i, j| b.m_qq[i][j]),
            k: SMatrix::from_fn(|i, j| b.k[i][j]),
        }
    }
}

impl<const N: usize, const NQ: usize> FullModel<NQ, NQ> for Hand<N, NQ> {
    /// `Ṙ = C V`, `θ̇ = ω`, `q̇ = p` (K5).
    fn kinematics(&self, y: &SVector<f64, NQ>, x: &SVector<f64, NQ>, ydot: &mut SVector<f64, NQ>) {
        let (s, c) = y[2].sin_cos();
        ydot[0] = c * x[0] - s * x[1];
        ydot[1] = s * x[0] + c * x[1];
        ydot[2] = x[2];
        ydot.fixed_rows_mut::<N>(3).copy_from(&x.fixed_rows::<N>(3));
    }

    /// The coefficients of `(V̇x, V̇y, ω̇, ṗ)` in (S2):
    /// `[[m, 0, −Φ̄q, 0], [0, m, S_o, Φ̄], [−Φ̄q, S_o, I_o + qᵀMq, Φ̃], [0, Φ̄ᵀ, Φ̃ᵀ, M]]`.
    #[inline]
    fn mass_matrix(&self, y: &SVector<f64, NQ>, m: &mut SMatrix<f64, NQ, NQ>) {
        let q = y.fixed_rows::<N>(3);
        let phi_q = self.phi_bar.dot(&q);
        m[(0, 0)] = self.m;
        m[(1, 1)] = self.m;
        m[(0, 2)] = -phi_q;
        m[(2, 0)] = -phi_q;
        m[(1, 2)] = self.s_o;
        m[(2, 1)] = self.s_o;
        m[(2, 2)] = self.i_o + q.dot(&(self.m_qq * q));
        for i in 0..N {
            m[(1, 3 + i)] = self.phi_bar[i];
            m[(3 + i, 1)] = self.phi_bar[i];
            m[(2, 3 + i)] = self.phi_tilde[i];
            m[(3 + i, 2)] = self.phi_tilde[i];
        }
        m.fixed_view_mut::<N, N>(3, 3).copy_from(&self.m_qq);
    }

    /// Everything of (S2) but the acceleration terms, moved to the right, with
    /// `a_x = V̇x − ωVy`, `a_y = V̇y + ωVx`:
    /// `f_x = ω(m Vy + S_o ω + 2Φ̄p)`, `f_y = ω(−m Vx + ωΦ̄q)`,
    /// `f_θ = τ − ω(S_o Vx + Vy Φ̄q + 2qᵀMp)`, `f_q = −Kq + ω²Mq − ωVx Φ̄ᵀ`.
    #[inline]
    fn forcing(
        &self,
        y: &SVector<f64, NQ>,
        x: &SVector<f64, NQ>,
        u: &[f64],
        f: &mut SVector<f64, NQ>,
    ) {
        let q = y.fixed_rows::<N>(3);
        let p = x.fixed_rows::<N>(3);
        let (vx, vy, w) = (x[0], x[1], x[2]);
        let phi_q = self.phi_bar.dot(&q);
        // M q once: it gives both qᵀMp (M symmetric) and the centrifugal term ω²Mq.
        let mq = self.m_qq * q;
        f[0] = w * (self.m * vy + self.s_o * w + 2.0 * self.phi_bar.dot(&p));
        f[1] = w * (-self.m * vx + w * phi_q);
        f[2] = u[0] - w * (self.s_o * vx + vy * phi_q + 2.0 * mq.dot(&p));
        let fq = mq * (w * w) - self.k * q - self.phi_bar * (w * vx);
        f.fixed_rows_mut::<N>(3).copy_from(&fq);
    }

    /// `½ xᵀ M(q) x + ½ qᵀ K q` (C1).
    fn energy(&self, y: &SVector<f64, NQ>, x: &SVector<f64, NQ>) -> f64 {
        let mut m = SMatrix::<f64, NQ, NQ>::zeros();
        self.mass_matrix(y, &mut m);
        let q = y.fixed_rows::<N>(3);
        0.5 * x.dot(&(m * x)) + 0.5 * q.dot(&(self.k * q))
    }

    /// `P_I = C P_b`, `H_O = R × P_I + H_b` with, from (T5),
    /// `P_b = (m Vx − ωΦ̄q, m Vy + ωS_o + Φ̄p)`, `H_b = S_o Vy − Φ̄q Vx + (I_o + qᵀMq)ω + Φ̃p`.
    fn momentum(&self, y: &SVector<f64, NQ>, x: &SVector<f64, NQ>) -> Momentum {
        let q = y.fixed_rows::<N>(3);
        let p = x.fixed_rows::<N>(3);
        let (vx, vy, w) = (x[0], x[1], x[2]);
        let phi_q = self.phi_bar.dot(&q);
        let pbx = self.m * vx - w * phi_q;
        let pby = self.m * vy + w * self.s_o + self.phi_bar.dot(&p);
        let (s, c) = y[2].sin_cos();
        let (px, py) = (c * pbx - s * pby, s * pbx + c * pby);
        let hb = self.s_o * vy - phi_q * vx
            + (self.i_o + q.dot(&(self.m_qq * q))) * w
            + self.phi_tilde.dot(&p);
        Momentum {
            linear: [px, py, 0.0],
            angular: [0.0, 0.0, y[0] * py - y[1] * px + hb],
        }
    }
}

/// The zero- and first-order terms of the same body (theory §4.4–4.5 applied to (S2) by hand:
/// `q = p = 0` for zero order, the derivatives of `E = M(y)ẋ − f` at that motion for first
/// order). `x0 = (Vx0, Vy0, ω0)`, `xd0` its rate; first-order states `y1 = (Rx1, Ry1, θ1, q1)`,
/// `x1 = (Vx1, Vy1, ω1, p1)`, with `M̂0 ẋ1 + D x1 + K̂ y1 = d`.
impl<const N: usize, const NQ: usize> Hand<N, NQ> {
    /// `M0 = [[m, 0, 0], [0, m, S_o], [0, S_o, I_o]]`.
    pub fn zero_mass(&self) -> SMatrix<f64, 3, 3> {
        SMatrix::<f64, 3, 3>::new(
            self.m, 0.0, 0.0, 0.0, self.m, self.s_o, 0.0, self.s_o, self.i_o,
        )
    }

    /// `f0 = (ω(m Vy + S_o ω), −m ω Vx, τ − ω S_o Vx)`.
    pub fn zero_forcing(&self, x0: &SVector<f64, 3>, u: &[f64]) -> SVector<f64, 3> {
        let (vx, vy, w) = (x0[0], x0[1], x0[2]);
        SVector::<f64, 3>::new(
            w * (self.m * vy + self.s_o * w),
            -self.m * w * vx,
            u[0] - w * self.s_o * vx,
        )
    }

    /// `D = −∂f/∂x` at `q = p = 0`: rows `(0, −mω, −(mVy + 2S_oω), −2ωΦ̄)`,
    /// `(mω, 0, mVx, 0)`, `(ωS_o, 0, S_oVx, 0)` and `(ωΦ̄ᵀ, 0, VxΦ̄ᵀ, 0)`.
    pub fn first_damping(&self, x0: &SVector<f64, 3>) -> SMatrix<f64, NQ, NQ> {
        let (vx, vy, w) = (x0[0], x0[1], x0[2]);
        let mut d = SMatrix::<f64, NQ, NQ>::zeros();
        d[(0, 1)] = -self.m * w;
        d[(0, 2)] = -(self.m * vy + 2.0 * self.s_o * w);
        d[(1, 0)] = self.m * w;
        d[(1, 2)] = self.m * vx;
        d[(2, 0)] = w * self.s_o;
        d[(2, 2)] = self.s_o * vx;
        for i in 0..N {
            d[(0, 3 + i)] = -2.0 * w * self.phi_bar[i];
            d[(3 + i, 0)] = w * self.phi_bar[i];
            d[(3 + i, 2)] = vx * self.phi_bar[i];
        }
        d
    }

    /// `K̂ = ∂E/∂y` at `q = p = 0` (only the `q1` columns: nothing depends on `R`, `θ`):
    /// rows `−ω̇Φ̄`, `−ω²Φ̄`, `(ωVy − V̇x)Φ̄` and `K − ω²M`.
    pub fn first_stiffness(
        &self,
        x0: &SVector<f64, 3>,
        xd0: &SVector<f64, 3>,
    ) -> SMatrix<f64, NQ, NQ> {
        let (vy, w) = (x0[1], x0[2]);
        let (vxd, wd) = (xd0[0], xd0[2]);
        let mut k = SMatrix::<f64, NQ, NQ>::zeros();
        for i in 0..N {
            k[(0, 3 + i)] = -wd * self.phi_bar[i];
            k[(1, 3 + i)] = -w * w * self.phi_bar[i];
            k[(2, 3 + i)] = (w * vy - vxd) * self.phi_bar[i];
        }
        k.fixed_view_mut::<N, N>(3, 3)
            .copy_from(&(self.k - self.m_qq * (w * w)));
        k
    }

    /// `d = −E(z0)`: zero in the rigid rows, `−Φ̄ᵀ(V̇y + ωVx) − Φ̃ᵀω̇` in the elastic ones.
    pub fn first_forcing(&self, x0: &SVector<f64, 3>, xd0: &SVector<f64, 3>) -> SVector<f64, NQ> {
        let (vx, w) = (x0[0], x0[2]);
        let (vyd, wd) = (xd0[1], xd0[2]);
        let mut d = SVector::<f64, NQ>::zeros();
        d.fixed_rows_mut::<N>(3)
            .copy_from(&(-(self.phi_bar * (vyd + w * vx) + self.phi_tilde * wd)));
        d
    }
}
