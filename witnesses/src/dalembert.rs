//! The planar beam from lumped material points: d'Alembert / virtual work, no Lagrangian,
//! no body integrals. An independent witness for [`super::planar_beam`].
//!
//! A point is `(mass, X, φ)`: undeformed position `X` on the body x-axis, transverse
//! displacement `w = φ·q` along body y. Its inertial position is `R_P = R + C(θ)(X, w)`,
//! `C = [[c, −s], [s, c]]`.

use super::PlanarBeamData;

/// A lumped material point: `(mass, X, φ(X))`.
pub type Point = (f64, f64, Vec<f64>);

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `C(θ) v`.
fn rot(th: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = th.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// `C(θ) E v` with `E = [[0, −1], [1, 0]]` (`E v = e_z × v`), so `∂(C v)/∂θ = C E v`.
fn rot_e(th: f64, v: [f64; 2]) -> [f64; 2] {
    rot(th, [-v[1], v[0]])
}

/// Gauss–Legendre rule with `n` points on `[−1, 1]`: `(nodes, weights)`, exact for
/// polynomials of degree `≤ 2n − 1`. Newton iteration on `P_n` from Chebyshev guesses.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            // Three-term recurrence gives P_n(z) and P_{n-1}(z).
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Lump a beam `x ∈ [a, b]` of line density `mu` into `n` Gauss–Legendre points with mode
/// shapes `phi(x)`.
pub fn lumped_beam(n: usize, a: f64, b: f64, mu: f64, phi: impl Fn(f64) -> Vec<f64>) -> Vec<Point> {
    let (xs, ws) = gauss_legendre(n);
    let half = 0.5 * (b - a);
    xs.iter()
        .zip(&ws)
        .map(|(&t, &w)| {
            let x = a + half * (t + 1.0);
            (mu * w * half, x, phi(x))
        })
        .collect()
}

/// The integrals (S1) of a lumped body (sums over points), with stiffness `k`.
pub fn beam_data(points: &[Point], k: &[Vec<f64>]) -> PlanarBeamData {
    let n = points[0].2.len();
    let mut d = PlanarBeamData {
        m: 0.0,
        s_o: 0.0,
        i_o: 0.0,
        phi_bar: vec![0.0; n],
        phi_tilde: vec![0.0; n],
        m_qq: vec![vec![0.0; n]; n],
        k: k.to_vec(),
    };
    for (m, x, phi) in points {
        d.m += m;
        d.s_o += m * x;
        d.i_o += m * x * x;
        for i in 0..n {
            d.phi_bar[i] += m * phi[i];
            d.phi_tilde[i] += m * x * phi[i];
            for j in 0..n {
                d.m_qq[i][j] += m * phi[i] * phi[j];
            }
        }
    }
    d
}

/// Body position `s = (X, w)`, its rates `(0, ẇ)`, `(0, ẅ)` of a point.
fn body_pos(pt: &Point, q: &[f64], qd: &[f64], qdd: &[f64]) -> ([f64; 2], f64, f64) {
    let phi = &pt.2;
    ([pt.1, dot(phi, q)], dot(phi, qd), dot(phi, qdd))
}

/// Inertial velocity `Ṙ_P = Ṙ + θ̇ C E s + C(0, ẇ)`.
fn point_velocity(pt: &Point, g: &[f64], gd: &[f64]) -> ([f64; 2], [f64; 2]) {
    let n = pt.2.len();
    let (s, wd, _) = body_pos(pt, &g[3..3 + n], &gd[3..3 + n], &gd[3..3 + n]);
    let th = g[2];
    let a = rot_e(th, s);
    let b = rot(th, [0.0, wd]);
    let pos = rot(th, s);
    (
        [g[0] + pos[0], g[1] + pos[1]],
        [gd[0] + gd[2] * a[0] + b[0], gd[1] + gd[2] * a[1] + b[1]],
    )
}

/// Generalised-coordinate residual by virtual work, `g = (R_x, R_y, θ, q…)`:
/// row `j = Σ m R̈_P·∂R_P/∂g_j + (K q)_j [elastic rows] − Q_j`, with the point acceleration
/// `R̈_P = R̈ + (θ̈ C E − θ̇² C) s + 2 θ̇ C E (0, ẇ) + C (0, ẅ)` and
/// `∂R_P/∂R = I`, `∂R_P/∂θ = C E s`, `∂R_P/∂q_j = C e_y φ_j`.
/// `gen_forces = [F_x, F_y, M_o, Q…]` (inertial forces, moment about `o`, modal loads).
pub fn inertial_residual(
    points: &[Point],
    k: &[Vec<f64>],
    g: &[f64],
    gd: &[f64],
    gdd: &[f64],
    gen_forces: &[f64],
) -> Vec<f64> {
    let n = k.len();
    let (th, thd, thdd) = (g[2], gd[2], gdd[2]);
    let q = &g[3..3 + n];
    let mut r = vec![0.0; 3 + n];
    for pt in points {
        let m = pt.0;
        let (s, wd, wdd) = body_pos(pt, q, &gd[3..3 + n], &gdd[3..3 + n]);
        let ce_s = rot_e(th, s);
        let c_s = rot(th, s);
        let ce_wd = rot_e(th, [0.0, wd]);
        let c_wdd = rot(th, [0.0, wdd]);
        let acc: [f64; 2] = std::array::from_fn(|i| {
            gdd[i] + thdd * ce_s[i] - thd * thd * c_s[i] + 2.0 * thd * ce_wd[i] + c_wdd[i]
        });
        let ey = rot(th, [0.0, 1.0]);
        r[0] += m * acc[0];
        r[1] += m * acc[1];
        r[2] += m * (acc[0] * ce_s[0] + acc[1] * ce_s[1]);
        let a_ey = acc[0] * ey[0] + acc[1] * ey[1];
        for j in 0..n {
            r[3 + j] += m * a_ey * pt.2[j];
        }
    }
    for j in 0..n {
        r[3 + j] += dot(&k[j], q);
    }
    for (ri, fi) in r.iter_mut().zip(gen_forces) {
        *ri -= fi;
    }
    r
}

/// Body-frame residual, theory (E1)–(E3) from point accelerations (1.2):
/// `a_P = a + ω̇ × s + ω × (ω × s) + 2 ω × Φp + Φṗ`, `a = V̇ + ω × V`;
/// rows `Σ m a_P − F^b` (x, y), `Σ (s × m a_P)_z − M_o`, `Σ m φ_j a_{P,y} + (Kq)_j − Q_j`.
/// `v = (V_x, V_y, ω)`, `vd` its derivative, `p = q̇`, `pd = ṗ`;
/// `loads_body = [F^b_x, F^b_y, M_o, Q…]`.
#[allow(clippy::too_many_arguments)]
pub fn body_residual(
    points: &[Point],
    k: &[Vec<f64>],
    v: [f64; 3],
    vd: [f64; 3],
    q: &[f64],
    p: &[f64],
    pd: &[f64],
    loads_body: &[f64],
) -> Vec<f64> {
    let n = k.len();
    let (w, wd) = (v[2], vd[2]);
    let a = [vd[0] - w * v[1], vd[1] + w * v[0]];
    let mut r = vec![0.0; 3 + n];
    for pt in points {
        let m = pt.0;
        let (s, up, upd) = body_pos(pt, q, p, pd);
        // ω × u = ω(−u_y, u_x) in the plane.
        let ap = [
            a[0] - wd * s[1] - w * w * s[0] - 2.0 * w * up,
            a[1] + wd * s[0] - w * w * s[1] + upd,
        ];
        r[0] += m * ap[0];
        r[1] += m * ap[1];
        r[2] += m * (s[0] * ap[1] - s[1] * ap[0]);
        for j in 0..n {
            r[3 + j] += m * pt.2[j] * ap[1];
        }
    }
    for j in 0..n {
        r[3 + j] += dot(&k[j], q);
    }
    for (ri, fi) in r.iter_mut().zip(loads_body) {
        *ri -= fi;
    }
    r
}

/// `E = ½ Σ m |Ṙ_P|² + ½ qᵀ K q`.
pub fn energy(points: &[Point], k: &[Vec<f64>], g: &[f64], gd: &[f64]) -> f64 {
    let n = k.len();
    let q = &g[3..3 + n];
    let t: f64 = points
        .iter()
        .map(|pt| {
            let (_, v) = point_velocity(pt, g, gd);
            0.5 * pt.0 * (v[0] * v[0] + v[1] * v[1])
        })
        .sum();
    let v: f64 = (0..n).map(|i| 0.5 * q[i] * dot(&k[i], q)).sum();
    t + v
}

/// Inertial linear momentum `P_I = Σ m Ṙ_P`.
pub fn linear_momentum(points: &[Point], g: &[f64], gd: &[f64]) -> [f64; 2] {
    let mut p = [0.0; 2];
    for pt in points {
        let (_, v) = point_velocity(pt, g, gd);
        p[0] += pt.0 * v[0];
        p[1] += pt.0 * v[1];
    }
    p
}

/// Angular momentum about the inertial origin `O` (z component): `H_O = Σ m R_P × Ṙ_P`.
pub fn angular_momentum_about_origin(points: &[Point], g: &[f64], gd: &[f64]) -> f64 {
    points
        .iter()
        .map(|pt| {
            let (r, v) = point_velocity(pt, g, gd);
            pt.0 * (r[0] * v[1] - r[1] * v[0])
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::super::planar_beam::{
        d_q, eq17, eq18, eq19, eq20, eq21, eq22, eq23, full_residual, full_residual_body,
        zero_elastic_residual,
    };
    use super::super::testutil::Rng;
    use super::super::{FirstOrder, PlanarLoads, ZeroOrder, residual};
    use super::*;

    fn modes_7_5(x: f64) -> Vec<f64> {
        vec![x * x, x * x * x, x * x * x * x]
    }

    fn beam_7_5() -> (Vec<Point>, PlanarBeamData) {
        let d = PlanarBeamData::theory_7_5();
        (lumped_beam(12, 0.0, 1.0, 1.0, modes_7_5), d)
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Richardson-extrapolated central difference of `f(ε)` at 0.
    fn deriv(f: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
        let cd = |h: f64| -> Vec<f64> {
            let (a, b) = (f(h), f(-h));
            a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect()
        };
        let (d1, d2) = (cd(h), cd(h / 2.0));
        d1.iter()
            .zip(&d2)
            .map(|(a, b)| (4.0 * b - a) / 3.0)
            .collect()
    }

    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..=12 {
            let (x, w) = gauss_legendre(n);
            for deg in 0..(2 * n) {
                let num: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!(
                    (num - exact).abs() < 1e-14,
                    "n={n} deg={deg}: {num} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn lumped_integrals_equal_theory_7_5() {
        let (pts, d) = beam_7_5();
        let l = beam_data(&pts, &d.k);
        assert!((l.m - d.m).abs() < 1e-14);
        assert!((l.s_o - d.s_o).abs() < 1e-14);
        assert!((l.i_o - d.i_o).abs() < 1e-14);
        assert!(max_abs_diff(&l.phi_bar, &d.phi_bar) < 1e-14);
        assert!(max_abs_diff(&l.phi_tilde, &d.phi_tilde) < 1e-14);
        for i in 0..3 {
            assert!(max_abs_diff(&l.m_qq[i], &d.m_qq[i]) < 1e-14);
        }
    }

    #[test]
    fn full_residual_equals_dalembert() {
        let (pts, d) = beam_7_5();
        let mut rng = Rng::new(7);
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let mut g = rng.vec(6);
            g[2] *= 3.0;
            let (gd, gdd, f) = (rng.vec(6), rng.vec(6), rng.vec(6));
            let a = full_residual(&d, &g, &gd, &gdd, (f[0], f[1], f[2], &f[3..]));
            let b = inertial_residual(&pts, &d.k, &g, &gd, &gdd, &f);
            worst = worst.max(max_abs_diff(&a, &b));
        }
        eprintln!("full vs d'Alembert worst {worst:e}");
        assert!(worst < 1e-12, "worst {worst:e}");
    }

    #[test]
    fn body_form_equals_dalembert_and_inertial_form() {
        let (pts, d) = beam_7_5();
        let mut rng = Rng::new(11);
        for _ in 0..50 {
            let (v, vd, q, f) = (rng.vec(6), rng.vec(6), rng.vec(3), rng.vec(6));
            let a = full_residual_body(&d, &v, &vd, &q, (f[0], f[1], f[2], &f[3..]));
            let b = body_residual(
                &pts,
                &d.k,
                [v[0], v[1], v[2]],
                [vd[0], vd[1], vd[2]],
                &q,
                &v[3..],
                &vd[3..],
                &f,
            );
            assert!(max_abs_diff(&a, &b) < 1e-12);

            // Same motion in inertial coordinates: Ṙ = C V, R̈ = C a, a = V̇ + ω × V;
            // translational rows are C·(body rows), the others coincide.
            let th = 3.0 * rng.uniform();
            let rdot = rot(th, [v[0], v[1]]);
            let acc = rot(th, [vd[0] - v[2] * v[1], vd[1] + v[2] * v[0]]);
            let fi = rot(th, [f[0], f[1]]);
            let mut g = vec![rng.uniform(), rng.uniform(), th];
            g.extend_from_slice(&q);
            let mut gd = vec![rdot[0], rdot[1], v[2]];
            gd.extend_from_slice(&v[3..]);
            let mut gdd = vec![acc[0], acc[1], vd[2]];
            gdd.extend_from_slice(&vd[3..]);
            let r = full_residual(&d, &g, &gd, &gdd, (fi[0], fi[1], f[2], &f[3..]));
            let rb = rot(th, [a[0], a[1]]);
            let mut expect = vec![rb[0], rb[1]];
            expect.extend_from_slice(&a[2..]);
            assert!(max_abs_diff(&r, &expect) < 1e-12);
        }
    }

    /// A point force of fixed inertial direction `(F_x, F_y)` at station `x_p` plus
    /// time-given extra moment and modal load: `[F_x, F_y, M_o, Q…]` at state `g`.
    fn point_force_loads(
        g: &[f64],
        fxy: [f64; 2],
        x_p: f64,
        m_ext: f64,
        q_ext: &[f64],
    ) -> Vec<f64> {
        let (s, c) = g[2].sin_cos();
        let phi_p = modes_7_5(x_p);
        let w_p = dot(&phi_p, &g[3..6]);
        let fbx = c * fxy[0] + s * fxy[1];
        let fby = -s * fxy[0] + c * fxy[1];
        let mut out = vec![fxy[0], fxy[1], x_p * fby - w_p * fbx + m_ext];
        out.extend((0..3).map(|i| phi_p[i] * fby + q_ext[i]));
        out
    }

    #[test]
    fn zero_and_first_order_parts_of_full_model_equal_hand_equations() {
        let (_, d) = beam_7_5();
        let mut rng = Rng::new(3);
        let mut worst0: f64 = 0.0;
        let mut worst1: f64 = 0.0;
        for _ in 0..30 {
            let (z, f) = zero_first(&mut rng);
            let (f0, f1) = (
                [rng.uniform(), rng.uniform()],
                [rng.uniform(), rng.uniform()],
            );
            let (m0, m1) = (rng.uniform(), rng.uniform());
            let (q0e, q1e) = (rng.vec(3), rng.vec(3));
            let x_p = 0.5 * (rng.uniform() + 1.0);
            let res = |e: f64| {
                let [g, gd, gdd] = perturbed(&z, &f, e);
                let fe = [f0[0] + e * f1[0], f0[1] + e * f1[1]];
                let qe: Vec<f64> = (0..3).map(|i| q0e[i] + e * q1e[i]).collect();
                let ld = point_force_loads(&g, fe, x_p, m0 + e * m1, &qe);
                full_residual(&d, &g, &gd, &gdd, (ld[0], ld[1], ld[2], &ld[3..]))
            };

            // Loads split as in the PlanarLoads contract, from the point-force formulas.
            let (s0, c0) = z.theta.sin_cos();
            let phi_p = modes_7_5(x_p);
            let fperp = |fv: [f64; 2]| -s0 * fv[0] + c0 * fv[1];
            let fpar = c0 * f0[0] + s0 * f0[1];
            let loads = PlanarLoads {
                fx0: f0[0],
                fy0: f0[1],
                mo0: x_p * fperp(f0) + m0,
                q0: (0..3).map(|i| phi_p[i] * fperp(f0) + q0e[i]).collect(),
                fx1: f1[0],
                fy1: f1[1],
                mo1: x_p * fperp(f1) + m1,
                q1: (0..3).map(|i| phi_p[i] * fperp(f1) + q1e[i]).collect(),
                mbar_o0: x_p * fpar,
                mtilde_o0: phi_p.iter().map(|p| p * fpar).collect(),
                qbar: phi_p.iter().map(|p| p * fpar).collect(),
            };

            let zero = res(0.0);
            let mut hand0 = vec![
                residual(&eq17(&d, &z, &loads)),
                residual(&eq18(&d, &z, &loads)),
                residual(&eq19(&d, &z, &loads)),
            ];
            // Zero-order elastic row = f_in − Q0 = −d_q.
            let (fin, dq) = (zero_elastic_residual(&d, &z), d_q(&d, &z, &loads));
            assert!((0..3).all(|i| (fin[i] - loads.q0[i] + dq[i]).abs() < 1e-15));
            hand0.extend(dq.iter().map(|v| -v));
            worst0 = worst0.max(max_abs_diff(&zero, &hand0));

            let de = deriv(res, 1e-3);
            // eq23 carries the zero-order elastic residual (−d_q) as well.
            let mut num1 = de[..3].to_vec();
            num1.extend((0..3).map(|i| de[3 + i] + zero[3 + i]));
            let mut hand1 = vec![
                residual(&eq20(&d, &z, &f, &loads)),
                residual(&eq21(&d, &z, &f, &loads)),
                residual(&eq22(&d, &z, &f, &loads)),
            ];
            hand1.extend(eq23(&d, &z, &f, &loads).iter().map(|row| residual(row)));
            worst1 = worst1.max(max_abs_diff(&num1, &hand1));
        }
        eprintln!("zero-order worst {worst0:e}, first-order worst {worst1:e}");
        assert!(worst0 < 1e-13, "zero order {worst0:e}");
        assert!(worst1 < 1e-10, "first order {worst1:e}");
    }

    fn zero_first(rng: &mut Rng) -> (ZeroOrder, FirstOrder) {
        let z = ZeroOrder {
            theta: 3.0 * rng.uniform(),
            dtheta: 2.0 * rng.uniform(),
            ddtheta: rng.uniform(),
            ddrx: rng.uniform(),
            ddry: rng.uniform(),
        };
        let f = FirstOrder {
            theta: rng.uniform(),
            dtheta: rng.uniform(),
            ddtheta: rng.uniform(),
            ddrx: rng.uniform(),
            ddry: rng.uniform(),
            q: rng.vec(3),
            dq: rng.vec(3),
            ddq: rng.vec(3),
        };
        (z, f)
    }

    /// `g(ε) = g0 + ε g1` and its rates for a zero-order motion plus a perturbation.
    fn perturbed(z: &ZeroOrder, f: &FirstOrder, e: f64) -> [Vec<f64>; 3] {
        let tail = |v: &[f64]| v.iter().map(|x| e * x).collect::<Vec<f64>>();
        let mut g = vec![0.7 + 0.1 * e, -0.4 + 0.3 * e, z.theta + e * f.theta];
        g.extend(tail(&f.q));
        let mut gd = vec![0.3 + e * 0.1, -0.2 + e * 0.4, z.dtheta + e * f.dtheta];
        gd.extend(tail(&f.dq));
        let mut gdd = vec![
            z.ddrx + e * f.ddrx,
            z.ddry + e * f.ddry,
            z.ddtheta + e * f.ddtheta,
        ];
        gdd.extend(tail(&f.ddq));
        [g, gd, gdd]
    }

    /// theory §7.4: in mean axes (o at the mass centre, modes orthogonal to the rigid fields)
    /// the first-order equations decouple. Witness: the d'Alembert residual, not (S3).
    #[test]
    fn mean_axis_body_decouples() {
        let pts = lumped_beam(12, -0.5, 0.5, 1.0, |x| {
            vec![
                x * x - 1.0 / 12.0,
                x * x * x - 0.15 * x,
                x.powi(4) - 1.0 / 80.0,
            ]
        });
        let k = vec![
            vec![50.0, 5.0, 1.0],
            vec![5.0, 80.0, 2.0],
            vec![1.0, 2.0, 120.0],
        ];
        let d = beam_data(&pts, &k);
        assert!(d.s_o.abs() < 1e-15);
        assert!(
            d.phi_bar
                .iter()
                .chain(&d.phi_tilde)
                .all(|v| v.abs() < 1e-15)
        );
        let mut rng = Rng::new(5);
        for _ in 0..20 {
            let (z, f) = zero_first(&mut rng);
            let (l0, l1) = (rng.vec(6), rng.vec(6));
            let res = |e: f64| {
                let [g, gd, gdd] = perturbed(&z, &f, e);
                let ld: Vec<f64> = (0..6).map(|i| l0[i] + e * l1[i]).collect();
                inertial_residual(&pts, &k, &g, &gd, &gdd, &ld)
            };
            let (r0, de) = (res(0.0), deriv(res, 1e-3));
            let mq = |i: usize| {
                dot(&d.m_qq[i], &f.ddq) + dot(&k[i], &f.q)
                    - z.dtheta * z.dtheta * dot(&d.m_qq[i], &f.q)
            };
            let mut expect = vec![
                d.m * f.ddrx - l1[0],
                d.m * f.ddry - l1[1],
                d.i_o * f.ddtheta - l1[2],
            ];
            expect.extend((0..3).map(|i| mq(i) - l1[3 + i]));
            assert!(max_abs_diff(&de, &expect) < 1e-10);
            assert!(max_abs_diff(&r0[3..], &[-l0[3], -l0[4], -l0[5]]) < 1e-14);

            // The hand equations keep only the decoupled terms.
            let mut loads = PlanarLoads::zero(3);
            (loads.fx1, loads.fy1, loads.mo1) = (l1[0], l1[1], l1[2]);
            (loads.q0, loads.q1) = (l0[3..].to_vec(), l1[3..].to_vec());
            let live = |t: &[crate::Term]| {
                let mut v: Vec<String> = t
                    .iter()
                    .filter(|t| t.value.abs() > 1e-13)
                    .map(|t| t.key.clone())
                    .collect();
                v.sort();
                v
            };
            assert_eq!(live(&eq20(&d, &z, &f, &loads)), ["F_x1", "m*ddRx1"]);
            assert_eq!(live(&eq21(&d, &z, &f, &loads)), ["F_y1", "m*ddRy1"]);
            assert_eq!(live(&eq22(&d, &z, &f, &loads)), ["I_o*ddtheta1", "M_o1"]);
            for row in eq23(&d, &z, &f, &loads) {
                assert_eq!(live(&row), ["K*q", "M*ddq", "Q0", "Q1", "dtheta0^2*M*q"]);
            }
        }
    }

    /// The printed first-order equations fail the same witness (they are not the
    /// ε-derivative of the full model); the correct ones pass it above.
    #[test]
    fn printed_first_order_fails_the_witness() {
        use super::super::printed;
        let (_, d) = beam_7_5();
        let mut rng = Rng::new(9);
        let (z, f) = zero_first(&mut rng);
        let loads = PlanarLoads::zero(3);
        let res = |e: f64| {
            let [g, gd, gdd] = perturbed(&z, &f, e);
            full_residual(&d, &g, &gd, &gdd, (0.0, 0.0, 0.0, &[0.0; 3]))
        };
        let (r0, de) = (res(0.0), deriv(res, 1e-3));
        let p = [
            residual(&printed::eq20(&d, &z, &f, &loads)),
            residual(&printed::eq21(&d, &z, &f, &loads)),
            residual(&printed::eq22(&d, &z, &f, &loads)),
        ];
        for i in 0..3 {
            assert!((p[i] - de[i]).abs() > 1e-3, "printed row {i} passes");
        }
        for (i, row) in printed::eq23(&d, &z, &f, &loads).iter().enumerate() {
            assert!((residual(row) - de[3 + i] - r0[3 + i]).abs() > 1e-3);
        }
    }

    /// A smooth path: `g(t) = a + b t + c t² + e t³` and its two derivatives.
    fn path(cf: &[Vec<f64>; 4], t: f64) -> [Vec<f64>; 3] {
        let n = cf[0].len();
        let g = (0..n).map(|i| cf[0][i] + t * (cf[1][i] + t * (cf[2][i] + t * cf[3][i])));
        let gd = (0..n).map(|i| cf[1][i] + t * (2.0 * cf[2][i] + 3.0 * t * cf[3][i]));
        let gdd = (0..n).map(|i| 2.0 * cf[2][i] + 6.0 * t * cf[3][i]);
        [g.collect(), gd.collect(), gdd.collect()]
    }

    /// Energy and momenta from point velocities: their rates are the power and the
    /// resultants of the d'Alembert residual with no loads; closed forms from (S1).
    #[test]
    fn energy_and_momenta_balance() {
        let (pts, d) = beam_7_5();
        let k = &d.k;
        let mut rng = Rng::new(21);
        for _ in 0..20 {
            let cf = [rng.vec(6), rng.vec(6), rng.vec(6), rng.vec(6)];
            let t = 0.5 * rng.uniform();
            let [g, gd, gdd] = path(&cf, t);
            let r = inertial_residual(&pts, k, &g, &gd, &gdd, &[0.0; 6]);
            let at = |s: f64| {
                let [g, gd, _] = path(&cf, t + s);
                let p = linear_momentum(&pts, &g, &gd);
                vec![
                    energy(&pts, k, &g, &gd),
                    p[0],
                    p[1],
                    angular_momentum_about_origin(&pts, &g, &gd),
                ]
            };
            let rates = deriv(at, 1e-3);
            let power = dot(&gd, &r);
            let h_rate = g[0] * r[1] - g[1] * r[0] + r[2];
            assert!(max_abs_diff(&rates, &[power, r[0], r[1], h_rate]) < 1e-9);

            // Closed forms with body components V = Cᵀ Ṙ, ω = θ̇, p = q̇.
            let v = rot(-g[2], [gd[0], gd[1]]);
            let (w, q, p) = (gd[2], &g[3..], &gd[3..]);
            let (pq, pp) = (dot(&d.phi_bar, q), dot(&d.phi_bar, p));
            let mv =
                |x: &[f64], y: &[f64]| -> f64 { (0..3).map(|i| x[i] * dot(&d.m_qq[i], y)).sum() };
            let pb = rot(g[2], [d.m * v[0] - w * pq, d.m * v[1] + w * d.s_o + pp]);
            let pi = linear_momentum(&pts, &g, &gd);
            assert!(max_abs_diff(&pi, &pb) < 1e-13);
            let t_kin = 0.5
                * (d.m * (v[0] * v[0] + v[1] * v[1]) - 2.0 * v[0] * w * pq
                    + w * w * (d.i_o + mv(q, q))
                    + mv(p, p)
                    + 2.0 * v[1] * (w * d.s_o + pp)
                    + 2.0 * w * dot(&d.phi_tilde, p));
            let e = t_kin + 0.5 * (0..3).map(|i| q[i] * dot(&k[i], q)).sum::<f64>();
            assert!((energy(&pts, k, &g, &gd) - e).abs() < 1e-13);
        }
    }
}
