use super::*;
use crate::dalembert::{self, lumped_beam};
use crate::testutil::Rng;
use quasiflex_codegen::quadrature::GaussLegendre;

const PI: f64 = std::f64::consts::PI;

fn unit(v: V3) -> V3 {
    scale(1.0 / dot3(v, v).sqrt(), v)
}

fn random_quat(rng: &mut Rng) -> [f64; 4] {
    let e = rng.vec(4);
    let nrm = dot(&e, &e).sqrt();
    [e[0] / nrm, e[1] / nrm, e[2] / nrm, e[3] / nrm]
}

/// `y = (R, e, q)` with a random unit quaternion.
fn random_y(rng: &mut Rng, n: usize) -> Vec<f64> {
    let mut y = rng.vec(3);
    y.extend(random_quat(rng));
    y.extend(rng.vec(n).iter().map(|v| 0.2 * v));
    y
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

const L: f64 = 2.0;

/// Displacement of each of the 3 elastic coordinates at station `xi` of appendage `app`
/// (0: along +x from (1, 0, 0); 1: along −x from (−1, 0, 0)). Generic on purpose: every
/// mode has components along two or three axes and no mean-axis property.
fn appendage_modes(app: usize, xi: f64) -> Vec<V3> {
    let t = xi / L;
    if app == 0 {
        vec![
            [0.0, 0.3 * t * t * t, t * t],
            [0.0, 0.0, -0.1 * t * t],
            [0.02 * t, 0.0, 0.0],
        ]
    } else {
        vec![
            [0.0, 0.0, 0.15 * t * t],
            [-0.05 * t, t * t, 0.2 * t * t],
            [0.0, 0.0, 0.5 * t * t * t],
        ]
    }
}

fn appendage_point(app: usize, xi: f64) -> V3 {
    if app == 0 {
        [1.0 + xi, 0.0, 0.0]
    } else {
        [-1.0 - xi, 0.0, 0.0]
    }
}

/// A hub with products of inertia, two appendage rows of 6 Gauss points each (density
/// varying along the span), a rotary row
/// on each appendage (torsion mode 2 on +x), n = 3, and one load of every kind.
fn test_body() -> SpatialBody {
    // 2 panels of 3 Gauss points per appendage, the generator's composite rule.
    let stations = GaussLegendre::new(3).composite(0.0, L, 2);
    let dirs = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]];
    let mut points = Vec::new();
    let mut rotary = Vec::new();
    for (app, dir) in dirs.into_iter().enumerate() {
        points.extend(line_points(
            appendage_point(app, 0.0),
            dir,
            &stations,
            |xi| 1.5 + 0.1 * xi,
            |xi| appendage_modes(app, xi),
        ));
        rotary.extend(line_sections(
            dir,
            &stations,
            |_| 0.2,
            |xi| {
                if app == 0 {
                    vec![0.1 * xi / L, 0.0, (PI * xi / (2.0 * L)).sin()]
                } else {
                    vec![0.0, 0.2 * xi / L, 0.0]
                }
            },
        ));
    }
    let tip = |app: usize| (appendage_point(app, L), appendage_modes(app, L));
    SpatialBody {
        points,
        rotary,
        rigid: vec![RigidPart {
            mass: 12.0,
            center: [0.1, -0.05, 0.03],
            inertia: [[3.0, 0.2, -0.1], [0.2, 2.5, 0.15], [-0.1, 0.15, 3.5]],
        }],
        k: vec![
            vec![30.0, 2.0, 1.0],
            vec![2.0, 45.0, -3.0],
            vec![1.0, -3.0, 25.0],
        ],
        loads: vec![
            Load::BodyTorque {
                axis: unit([0.2, 0.3, 1.0]),
            },
            Load::FollowerForce {
                s0: tip(0).0,
                modes: tip(0).1,
                dir: unit([0.0, 0.3, 1.0]),
            },
            Load::InertialForce {
                s0: tip(1).0,
                modes: tip(1).1,
                dir: unit([1.0, 0.5, -0.2]),
            },
            Load::Gravity {
                dir: [0.0, 0.0, -1.0],
            },
        ],
    }
}

const U: [f64; 4] = [0.8, 0.5, 0.6, 1.5];

/// Newton–Euler for a rigid composite built by hand sums: rows are
/// `m a + ω̇×S + ω×(ω×S) − F`, `S×a + Jω̇ + ω×Jω − N`, `a = V̇ + ω×V`.
#[test]
fn rigid_body_residual_is_newton_euler_of_the_composite() {
    let mut rng = Rng::new(41);
    let hub = RigidPart {
        mass: 7.0,
        center: [0.3, -0.2, 0.1],
        inertia: [[2.0, 0.3, -0.2], [0.3, 1.5, 0.1], [-0.2, 0.1, 2.5]],
    };
    let points: Vec<MassPoint> = (0..6)
        .map(|_| MassPoint {
            mass: 1.0 + rng.uniform(),
            s0: v3(&rng.vec(3)).map(|v| 2.0 * v),
            modes: vec![],
        })
        .collect();
    let (s_f, dir_f, dir_i, tau) = (
        [0.5, 1.0, -0.4],
        [0.3, -0.7, 0.2],
        [1.0, 0.2, 0.4],
        [0.1, 0.2, 0.9],
    );
    let body = SpatialBody {
        points: points.clone(),
        rotary: vec![],
        rigid: vec![hub.clone()],
        k: vec![],
        loads: vec![
            Load::BodyTorque { axis: tau },
            Load::FollowerForce {
                s0: s_f,
                modes: vec![],
                dir: dir_f,
            },
            Load::InertialForce {
                s0: s_f,
                modes: vec![],
                dir: dir_i,
            },
            Load::Gravity {
                dir: [0.0, 0.0, -1.0],
            },
        ],
    };
    // Composite mass, first moment, inertia about O.
    let mut m = hub.mass;
    let mut s = scale(hub.mass, hub.center);
    let mut j = hub.inertia;
    let add_point = |mass: f64, r: V3, m: &mut f64, s: &mut V3, j: &mut M3| {
        *m += mass;
        *s = add(*s, scale(mass, r));
        for a in 0..3 {
            for b in 0..3 {
                let d = if a == b { dot3(r, r) } else { 0.0 };
                j[a][b] += mass * (d - r[a] * r[b]);
            }
        }
    };
    add_point(hub.mass, hub.center, &mut 0.0, &mut [0.0; 3], &mut j);
    for p in &points {
        add_point(p.mass, p.s0, &mut m, &mut s, &mut j);
    }
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let y = random_y(&mut rng, 0);
        let (x, xd, u) = (rng.vec(6), rng.vec(6), rng.vec(4));
        let (v, w, vd, wd) = (v3(&x), v3(&x[3..]), v3(&xd), v3(&xd[3..]));
        let a = add(vd, cross(w, v));
        let c = dcm(quat(&y));
        let g = mat_t_vec(&c, [0.0, 0.0, -u[3]]);
        let f_body = add(scale(u[1], dir_f), mat_t_vec(&c, scale(u[2], dir_i)));
        let force = add(f_body, scale(m, g));
        let moment = add(add(scale(u[0], tau), cross(s_f, f_body)), cross(s, g));
        let fr = add(add(scale(m, a), cross(wd, s)), cross(w, cross(w, s)));
        let nr = add(add(cross(s, a), mat_vec(&j, wd)), cross(w, mat_vec(&j, w)));
        let mut expect: Vec<f64> = (0..3).map(|i| fr[i] - force[i]).collect();
        expect.extend((0..3).map(|i| nr[i] - moment[i]));
        let r = residual(&body, &y, &x, &xd, &u);
        worst = worst.max(max_abs_diff(&r, &expect));
    }
    eprintln!("rigid composite: residual vs Newton–Euler worst {worst:e}");
    assert!(worst < 1e-12, "worst {worst:e}");
}

fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (random_y(rng, n), rng.vec(6 + n), rng.vec(6 + n))
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_the_slope_of_the_residual() {
    let body = test_body();
    let nx = 9;
    let mut rng = Rng::new(5);
    let (mut asym, mut slope, mut min_eig): (f64, f64, f64) = (0.0, 0.0, f64::INFINITY);
    for _ in 0..30 {
        let (y, x, xd) = random_state(&mut rng, 3);
        let m = mass_matrix(&body, &y);
        let mm = DMatrix::from_row_slice(nx, nx, &m);
        asym = asym.max((&mm - mm.transpose()).amax());
        min_eig = min_eig.min(mm.clone().symmetric_eigen().eigenvalues.min());
        assert!(mm.cholesky().is_some());
        let r1 = residual(&body, &y, &x, &xd, &U);
        let r0 = residual(&body, &y, &x, &vec![0.0; nx], &U);
        let mxd: Vec<f64> = (0..nx)
            .map(|i| dot(&m[i * nx..(i + 1) * nx], &xd))
            .collect();
        let d: Vec<f64> = r1.iter().zip(&r0).map(|(a, b)| a - b).collect();
        slope = slope.max(max_abs_diff(&d, &mxd));
    }
    eprintln!("M: asymmetry {asym:e}, min eigenvalue {min_eig:.6}, |Δr − M ẋ| {slope:e}");
    assert_eq!(asym, 0.0);
    assert!(min_eig > 1e-3, "min eigenvalue {min_eig}");
    assert!(slope < 1e-12, "slope {slope:e}");
}

/// Kinetic energy alone, `T = E − ½ qᵀKq`.
fn kinetic(body: &SpatialBody, y: &[f64], x: &[f64]) -> f64 {
    let q = &y[7..];
    let v: f64 = (0..body.n()).map(|i| 0.5 * q[i] * dot(&body.k[i], q)).sum();
    energy(body, y, x) - v
}

fn with(v: &[f64], i: usize, d: f64) -> Vec<f64> {
    let mut w = v.to_vec();
    w[i] += d;
    w
}

/// Independent of the d'Alembert sums row by row: Hamel's equations (theory (L5)
/// `d/dt ∂T/∂x + G(x) ∂T/∂x − [0; 0; ∂T/∂q] + Kq − Q` with every derivative of `T` by
/// finite differences of [`energy`] (T is quadratic in x and in q, so the stencils below are
/// exact up to rounding). Also `M` = the Hessian of `T` in `x`.
#[test]
fn residual_equals_hamel_equations_of_the_point_energy() {
    let body = test_body();
    let (n, nx) = (3, 9);
    let mut rng = Rng::new(17);
    let h = 1e-3;
    let (mut worst, mut worst_m): (f64, f64) = (0.0, 0.0);
    for _ in 0..10 {
        let (y, x, xd) = random_state(&mut rng, n);
        // ∂T/∂x_k at (y, x), central difference (exact for a quadratic).
        let dt_dx = |y: &[f64], x: &[f64], k: usize| {
            (kinetic(&body, y, &with(x, k, h)) - kinetic(&body, y, &with(x, k, -h))) / (2.0 * h)
        };
        let p = &x[6..];
        // Along the motion (q + τp, x + τẋ) ∂T/∂x is cubic in τ: the 5-point stencil is exact.
        let hh = 1e-2;
        let along = |tau: f64, k: usize| {
            let mut yt = y.clone();
            for i in 0..n {
                yt[7 + i] += tau * p[i];
            }
            let xt: Vec<f64> = x.iter().zip(&xd).map(|(a, b)| a + tau * b).collect();
            dt_dx(&yt, &xt, k)
        };
        let ddt: Vec<f64> = (0..nx)
            .map(|k| {
                (along(-2.0 * hh, k) - 8.0 * along(-hh, k) + 8.0 * along(hh, k)
                    - along(2.0 * hh, k))
                    / (12.0 * hh)
            })
            .collect();
        let g: Vec<f64> = (0..nx).map(|k| dt_dx(&y, &x, k)).collect();
        let (pb, hb) = (v3(&g[0..3]), v3(&g[3..6]));
        let (v, w) = (v3(&x[0..3]), v3(&x[3..6]));
        let gf = generalized_forces(&body, &y, &U);
        let mut hamel = vec![0.0; nx];
        let fr = cross(w, pb);
        let nr = add(cross(v, pb), cross(w, hb));
        for a in 0..3 {
            hamel[a] = ddt[a] + fr[a] - gf[a];
            hamel[3 + a] = ddt[3 + a] + nr[a] - gf[3 + a];
        }
        for i in 0..n {
            let dq = (kinetic(&body, &with(&y, 7 + i, h), &x)
                - kinetic(&body, &with(&y, 7 + i, -h), &x))
                / (2.0 * h);
            hamel[6 + i] = ddt[6 + i] - dq + dot(&body.k[i], &y[7..]) - gf[6 + i];
        }
        let r = residual(&body, &y, &x, &xd, &U);
        worst = worst.max(max_abs_diff(&r, &hamel) / max_abs(&r));

        let m = mass_matrix(&body, &y);
        for a in 0..nx {
            for b in 0..nx {
                let e = vec![0.0; nx];
                // ∂T/∂x_a is linear in x and zero at x = 0.
                let hess = dt_dx(&y, &with(&e, b, 1.0), a);
                worst_m = worst_m.max((hess - m[a * nx + b]).abs());
            }
        }
    }
    eprintln!("Hamel vs d'Alembert: worst relative {worst:e}; M vs Hessian of T {worst_m:e}");
    assert!(worst < 1e-9, "Hamel {worst:e}");
    assert!(worst_m < 1e-9, "Hessian {worst_m:e}");
}

/// Points in z = 0 with modes along y, ω along z, V in the plane: the spatial residual is the
/// planar d'Alembert's (body form and inertial form with θ ↔ e = (cos θ/2, 0, 0, sin θ/2)),
/// and the out-of-plane rows vanish.
#[test]
fn planar_restriction_equals_planar_dalembert() {
    let modes = |x: f64| vec![x * x, x * x * x, x.powi(4)];
    let pts = lumped_beam(12, 0.0, 1.0, 1.0, modes);
    let k = crate::PlanarBeamData::theory_7_5().k;
    // Inertial force along (fx, fy) at station xp, and gravity (gx, gy), both in plane.
    let xp = 0.7;
    let (fdir, gdir) = ([0.6, -0.8], [0.0, -1.0]);
    let lift = |phi: &[f64]| phi.iter().map(|v| [0.0, *v, 0.0]).collect::<Vec<V3>>();
    let body = SpatialBody {
        points: pts
            .iter()
            .map(|(m, x, phi)| MassPoint {
                mass: *m,
                s0: [*x, 0.0, 0.0],
                modes: lift(phi),
            })
            .collect(),
        rotary: vec![],
        rigid: vec![],
        k: k.clone(),
        loads: vec![
            Load::InertialForce {
                s0: [xp, 0.0, 0.0],
                modes: lift(&modes(xp)),
                dir: [fdir[0], fdir[1], 0.0],
            },
            Load::Gravity {
                dir: [gdir[0], gdir[1], 0.0],
            },
        ],
    };
    let rot = |th: f64, v: [f64; 2]| {
        let (s, c) = th.sin_cos();
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    };
    let mut rng = Rng::new(23);
    let (mut worst_body, mut worst_inertial, mut out_of_plane): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..50 {
        let th = 3.0 * rng.uniform();
        let (r, v, vd) = (rng.vec(2), rng.vec(3), rng.vec(3));
        let (q, p, pd, u) = (rng.vec(3), rng.vec(3), rng.vec(3), rng.vec(2));
        let mut y = vec![
            r[0],
            r[1],
            0.0,
            (0.5 * th).cos(),
            0.0,
            0.0,
            (0.5 * th).sin(),
        ];
        y.extend(&q);
        let mut x = vec![v[0], v[1], 0.0, 0.0, 0.0, v[2]];
        x.extend(&p);
        let mut xd = vec![vd[0], vd[1], 0.0, 0.0, 0.0, vd[2]];
        xd.extend(&pd);

        // Body form, no loads.
        let free = residual(&body, &y, &x, &xd, &[0.0, 0.0]);
        let planar = dalembert::body_residual(
            &pts,
            &k,
            [v[0], v[1], v[2]],
            [vd[0], vd[1], vd[2]],
            &q,
            &p,
            &pd,
            &[0.0; 6],
        );
        let pick = |r: &[f64]| [r[0], r[1], r[5], r[6], r[7], r[8]];
        worst_body = worst_body.max(max_abs_diff(&pick(&free), &planar));
        out_of_plane = out_of_plane.max(max_abs(&free[2..5]));

        // Inertial form with loads computed by hand from the planar kinematics.
        let rs = residual(&body, &y, &x, &xd, &u);
        out_of_plane = out_of_plane.max(max_abs(&rs[2..5]));
        let mut g = vec![r[0], r[1], th];
        g.extend(&q);
        let rdot = rot(th, [v[0], v[1]]);
        let mut gd = vec![rdot[0], rdot[1], v[2]];
        gd.extend(&p);
        let acc = rot(th, [vd[0] - v[2] * v[1], vd[1] + v[2] * v[0]]);
        let mut gdd = vec![acc[0], acc[1], vd[2]];
        gdd.extend(&pd);
        let fi = [u[0] * fdir[0], u[0] * fdir[1]];
        let gi = [u[1] * gdir[0], u[1] * gdir[1]];
        let (fb, gb) = (rot(-th, fi), rot(-th, gi));
        let phi_p = modes(xp);
        let w_p = dot(&phi_p, &q);
        let m_tot: f64 = pts.iter().map(|p| p.0).sum();
        let mut loads = vec![
            fi[0] + m_tot * gi[0],
            fi[1] + m_tot * gi[1],
            xp * fb[1] - w_p * fb[0],
        ];
        loads.extend(phi_p.iter().map(|ph| ph * fb[1]));
        for (m, xx, phi) in &pts {
            let w = dot(phi, &q);
            loads[2] += m * (xx * gb[1] - w * gb[0]);
            for i in 0..3 {
                loads[3 + i] += m * phi[i] * gb[1];
            }
        }
        let ri = dalembert::inertial_residual(&pts, &k, &g, &gd, &gdd, &loads);
        let rb = rot(th, [rs[0], rs[1]]);
        let mine = [rb[0], rb[1], rs[5], rs[6], rs[7], rs[8]];
        worst_inertial = worst_inertial.max(max_abs_diff(&mine, &ri));
    }
    eprintln!(
        "planar: body form {worst_body:e}, inertial form {worst_inertial:e}, out-of-plane rows {out_of_plane:e}"
    );
    assert!(
        worst_body < 1e-12 && worst_inertial < 1e-12,
        "{worst_body:e} {worst_inertial:e}"
    );
    assert!(out_of_plane < 1e-12, "{out_of_plane:e}");
}

/// `Ṙ = C V`, `Ċ = C ω̃` for the quaternion rate, `e·ė = 0`, `q̇ = p`.
#[test]
fn kinematics_move_c_with_omega() {
    let mut rng = Rng::new(3);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let (y, x, _) = random_state(&mut rng, 2);
        let yd = kinematics(&y, &x);
        let c = dcm(quat(&y));
        let rd = mat_vec(&c, v3(&x));
        worst = worst.max(max_abs_diff(&yd[0..3], &rd));
        worst = worst.max(max_abs_diff(&yd[7..], &x[6..]));
        worst = worst.max(dot(&y[3..7], &yd[3..7]).abs());
        let h = 1e-4;
        let at = |t: f64| dcm(std::array::from_fn(|i| y[3 + i] + t * yd[3 + i]));
        let (cp, cm) = (at(h), at(-h));
        let w = v3(&x[3..]);
        for b in 0..3 {
            let mut eb = [0.0; 3];
            eb[b] = 1.0;
            let cw = mat_vec(&c, cross(w, eb)); // column b of C ω̃
            for a in 0..3 {
                worst = worst.max(((cp[a][b] - cm[a][b]) / (2.0 * h) - cw[a]).abs());
            }
        }
    }
    eprintln!("kinematics worst {worst:e}");
    assert!(worst < 1e-9, "{worst:e}");
}

/// RK4 on `ẏ = kinematics`, `M ẋ = f`, the quaternion renormalised after each step.
fn rk4(body: &SpatialBody, z: &[f64], u: &[f64], h: f64) -> Vec<f64> {
    let ny = 7 + body.n();
    let rhs = |z: &[f64]| {
        let (y, x) = z.split_at(ny);
        let mut d = kinematics(y, x);
        d.extend(accelerations(body, y, x, u).expect("M positive definite"));
        d
    };
    let axpy = |a: f64, d: &[f64]| z.iter().zip(d).map(|(z, d)| z + a * d).collect::<Vec<_>>();
    let k1 = rhs(z);
    let k2 = rhs(&axpy(0.5 * h, &k1));
    let k3 = rhs(&axpy(0.5 * h, &k2));
    let k4 = rhs(&axpy(h, &k3));
    let mut out: Vec<f64> = (0..z.len())
        .map(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect();
    let nrm = dot(&out[3..7], &out[3..7]).sqrt();
    out[3..7].iter_mut().for_each(|e| *e /= nrm);
    out
}

fn initial_state() -> Vec<f64> {
    let e = unit4([0.9, 0.2, -0.3, 0.25]);
    let mut z = vec![0.5, -0.3, 0.2, e[0], e[1], e[2], e[3], 0.05, -0.04, 0.03];
    z.extend([0.1, -0.2, 0.05, 0.3, -0.5, 0.8, 0.2, -0.3, 0.4]);
    z
}

fn unit4(e: [f64; 4]) -> [f64; 4] {
    let n = dot(&e, &e).sqrt();
    e.map(|v| v / n)
}

/// `(times, states)` of `steps` RK4 steps of `h`.
fn trajectory(body: &SpatialBody, u: &[f64], h: f64, steps: usize) -> Vec<Vec<f64>> {
    let mut zs = vec![initial_state()];
    for _ in 0..steps {
        let next = rk4(body, zs.last().unwrap(), u, h);
        zs.push(next);
    }
    zs
}

/// Fourth-order central difference of samples `f` spaced `h` at interior index `k`.
fn rate(f: &[f64], k: usize, h: f64) -> f64 {
    (f[k - 2] - 8.0 * f[k - 1] + 8.0 * f[k + 1] - f[k + 2]) / (12.0 * h)
}

/// With every kind of load: `dE/dt = Q·x` along the trajectory, and the work over it.
#[test]
fn energy_rate_equals_power_of_the_loads() {
    let body = test_body();
    let (h, steps) = (2e-3, 500);
    let zs = trajectory(&body, &U, h, steps);
    let e: Vec<f64> = zs
        .iter()
        .map(|z| energy(&body, &z[..10], &z[10..]))
        .collect();
    let pw: Vec<f64> = zs
        .iter()
        .map(|z| dot(&generalized_forces(&body, &z[..10], &U), &z[10..]))
        .collect();
    let scale_p = max_abs(&pw);
    let worst = (2..steps - 1)
        .map(|k| (rate(&e, k, h) - pw[k]).abs())
        .fold(0.0, f64::max)
        / scale_p;
    // Work by Simpson's rule over the whole run.
    let work: f64 = (0..steps / 2)
        .map(|i| h / 3.0 * (pw[2 * i] + 4.0 * pw[2 * i + 1] + pw[2 * i + 2]))
        .sum();
    let de = e[steps] - e[0];
    eprintln!(
        "energy balance: max|P| {scale_p:.4}, |dE/dt − P|/max|P| {worst:e}; ΔE {de:.6e} vs work {work:.6e} (rel {:e})",
        (de - work).abs() / de.abs()
    );
    assert!(de.abs() > 0.1 * scale_p, "the loads must do work");
    assert!(worst < 1e-8, "{worst:e}");
    assert!((de - work).abs() < 1e-8 * de.abs());
}

/// Without loads: inertial linear and angular momentum and energy constant.
#[test]
fn free_body_conserves_momentum_and_energy() {
    let body = test_body();
    let (h, steps) = (2e-3, 500);
    let zs = trajectory(&body, &[0.0; 4], h, steps);
    let (y0, x0) = zs[0].split_at(10);
    let (p0, h0, e0) = (
        linear_momentum(&body, y0, x0),
        angular_momentum(&body, y0, x0),
        energy(&body, y0, x0),
    );
    let (mut dp, mut dh, mut de): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for z in &zs {
        let (y, x) = z.split_at(10);
        dp = dp.max(max_abs_diff(&linear_momentum(&body, y, x), &p0));
        dh = dh.max(max_abs_diff(&angular_momentum(&body, y, x), &h0));
        de = de.max((energy(&body, y, x) - e0).abs());
    }
    let (dp, dh, de) = (dp / max_abs(&p0), dh / max_abs(&h0), de / e0);
    // The elastic coordinates must actually move for this to test the coupling.
    let q_span = max_abs_diff(&zs[steps][7..10], &zs[0][7..10]);
    eprintln!("free body over 1 s: rel drift P {dp:e}, H {dh:e}, E {de:e}; q moved {q_span:.3}");
    assert!(q_span > 1e-2);
    assert!(dp < 1e-9 && dh < 1e-9 && de < 1e-9, "{dp:e} {dh:e} {de:e}");
}

/// With loads: `dP/dt` = the applied inertial force and `dH_O/dt` = its moment about the
/// inertial origin plus the couple, both summed by hand from the load points.
#[test]
fn momentum_rates_equal_applied_resultants() {
    let body = test_body();
    let (h, steps) = (2e-3, 200);
    let zs = trajectory(&body, &U, h, steps);
    let mut ps = Vec::new();
    let mut hs = Vec::new();
    let mut applied = Vec::new();
    for z in &zs {
        let (y, x) = z.split_at(10);
        ps.push(linear_momentum(&body, y, x));
        hs.push(angular_momentum(&body, y, x));
        let c = dcm(quat(y));
        let r0 = v3(y);
        let q = &y[7..];
        let at = |s0: V3, modes: &[V3]| add(r0, mat_vec(&c, add(s0, combine(modes, q))));
        let (mut f, mut mo) = ([0.0; 3], [0.0; 3]);
        for (load, uk) in body.loads.iter().zip(U) {
            match load {
                Load::BodyTorque { axis } => mo = add(mo, mat_vec(&c, scale(uk, *axis))),
                Load::FollowerForce { s0, modes, dir } => {
                    let fi = mat_vec(&c, scale(uk, *dir));
                    f = add(f, fi);
                    mo = add(mo, cross(at(*s0, modes), fi));
                }
                Load::InertialForce { s0, modes, dir } => {
                    let fi = scale(uk, *dir);
                    f = add(f, fi);
                    mo = add(mo, cross(at(*s0, modes), fi));
                }
                Load::Gravity { dir } => {
                    for p in &body.points {
                        let fi = scale(uk * p.mass, *dir);
                        f = add(f, fi);
                        mo = add(mo, cross(at(p.s0, &p.modes), fi));
                    }
                    for hub in &body.rigid {
                        let fi = scale(uk * hub.mass, *dir);
                        f = add(f, fi);
                        mo = add(mo, cross(at(hub.center, &[]), fi));
                    }
                }
            }
        }
        applied.push([f, mo]);
    }
    let (mut wp, mut wh): (f64, f64) = (0.0, 0.0);
    let (mut sp, mut sh): (f64, f64) = (0.0, 0.0);
    for a in 0..3 {
        let pa: Vec<f64> = ps.iter().map(|p| p[a]).collect();
        let ha: Vec<f64> = hs.iter().map(|p| p[a]).collect();
        for (k, [f, mo]) in applied.iter().enumerate().take(steps - 1).skip(2) {
            wp = wp.max((rate(&pa, k, h) - f[a]).abs());
            wh = wh.max((rate(&ha, k, h) - mo[a]).abs());
            sp = sp.max(f[a].abs());
            sh = sh.max(mo[a].abs());
        }
    }
    eprintln!(
        "momentum rates: |dP/dt − F|/max|F| {:e}, |dH/dt − M|/max|M| {:e}",
        wp / sp,
        wh / sh
    );
    assert!(wp < 1e-8 * sp && wh < 1e-8 * sh, "{wp:e} {wh:e}");
}

fn rk4_euler(j: M3, w: V3, h: f64) -> V3 {
    let f = |w: V3| euler_rigid_rates(j, w);
    let k1 = f(w);
    let k2 = f(add(w, scale(0.5 * h, k1)));
    let k3 = f(add(w, scale(0.5 * h, k2)));
    let k4 = f(add(w, scale(h, k3)));
    std::array::from_fn(|i| w[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The closed-form precession (oblate and prolate, i.e. both senses) against RK4 of Euler's
/// equations over 100 s; Euler's equations against the witness's own accelerations.
#[test]
fn axisymmetric_precession_matches_euler_equations() {
    let h = 0.01;
    let mut worst: f64 = 0.0;
    for (i_t, i_a) in [(2.0, 3.0), (3.0, 1.2)] {
        let j = [[i_t, 0.0, 0.0], [0.0, i_t, 0.0], [0.0, 0.0, i_a]];
        let w0 = [0.3, -0.2, 1.1];
        let mut w = w0;
        for step in 1..=10_000 {
            w = rk4_euler(j, w, h);
            if step % 100 == 0 {
                let t = step as f64 * h;
                worst = worst.max(max_abs_diff(&w, &axisymmetric_precession(i_t, i_a, w0, t)));
            }
        }
        // The transverse part turns through several revolutions, so a wrong sense would show.
        assert!(((i_a - i_t) / i_t * w0[2] * 100.0).abs() > 4.0 * PI);
    }
    eprintln!("precession vs RK4 over 100 s: worst {worst:e}");
    assert!(worst < 1e-9, "{worst:e}");

    // A lone hub at O with products of inertia: the witness's ω̇ are Euler's, V̇ = 0.
    let j = [[3.0, 0.2, -0.1], [0.2, 2.5, 0.15], [-0.1, 0.15, 3.5]];
    let body = SpatialBody {
        rigid: vec![RigidPart {
            mass: 5.0,
            center: [0.0; 3],
            inertia: j,
        }],
        ..Default::default()
    };
    let w = [0.4, -0.7, 1.3];
    let y = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let xd = accelerations(&body, &y, &[0.0, 0.0, 0.0, w[0], w[1], w[2]], &[]).unwrap();
    let d = max_abs_diff(&xd[3..], &euler_rigid_rates(j, w)).max(max_abs(&xd[..3]));
    assert!(d < 1e-14, "{d:e}");
}

/// theory §6.3's λ against the eigenvalues of the linearised Euler equations (Jacobian of
/// `euler_rigid_rates` by central differences, exact for a quadratic) and the growth of RK4
/// from a small perturbation.
#[test]
fn intermediate_axis_growth_is_the_linearised_eigenvalue() {
    let (i1, i2, i3, om) = (2.5, 5.0, 6.5, 1.0);
    let lam = intermediate_axis_growth(i1, i2, i3, om);
    assert!((lam - 0.480384).abs() < 5e-7, "{lam}");
    let spectrum = |ia: [f64; 3], axis: usize| {
        let j = [[ia[0], 0.0, 0.0], [0.0, ia[1], 0.0], [0.0, 0.0, ia[2]]];
        let mut w0 = [0.0; 3];
        w0[axis] = om;
        let h = 1e-3;
        let jac = nalgebra::Matrix3::from_fn(|a, b| {
            let mut wp = w0;
            let mut wm = w0;
            wp[b] += h;
            wm[b] -= h;
            (euler_rigid_rates(j, wp)[a] - euler_rigid_rates(j, wm)[a]) / (2.0 * h)
        });
        let ev = jac.complex_eigenvalues();
        ev.iter().map(|c| c.re).fold(f64::NEG_INFINITY, f64::max)
    };
    let re_max = spectrum([i1, i2, i3], 1);
    eprintln!("intermediate axis: λ {lam:.9}, max Re eig {re_max:.9}");
    assert!((re_max - lam).abs() < 1e-9);
    // Minor and major axis spin: neutral (λ = 0 and the spectrum on the imaginary axis).
    for (ia, axis) in [([i2, i1, i3], 1), ([i1, i3, i2], 1)] {
        assert_eq!(intermediate_axis_growth(ia[0], ia[1], ia[2], om), 0.0);
        assert!(spectrum(ia, axis).abs() < 1e-9);
    }
    // The nonlinear equations grow at λ while the perturbation stays small.
    let j = [[i1, 0.0, 0.0], [0.0, i2, 0.0], [0.0, 0.0, i3]];
    let (h, mut w) = (1e-3, [1e-10, om, 1e-10]);
    let mut logs = Vec::new();
    for step in 1..=20_000 {
        w = rk4_euler(j, w, h);
        if step % 5000 == 0 {
            logs.push((w[0] * w[0] + w[2] * w[2]).sqrt().ln());
        }
    }
    let fitted = (logs[3] - logs[1]) / 10.0;
    eprintln!("fitted growth over t ∈ [10, 20] s: {fitted:.9}");
    assert!((fitted - lam).abs() < 1e-4 * lam, "{fitted}");
}

/// `line_points` integrates: mass `∫ρA`, first moment `∫ρA (root + ξ dir)` exactly for the
/// linear density; `line_sections` carries `∫ρI_p`.
#[test]
fn line_helpers_integrate_the_span() {
    let stations = GaussLegendre::new(3).composite(0.0, L, 2);
    let (root, dir) = ([1.0, 0.5, -0.2], unit([0.6, 0.8, 0.0]));
    let pts = line_points(root, dir, &stations, |xi| 1.5 + 0.1 * xi, |_| vec![]);
    let m: f64 = pts.iter().map(|p| p.mass).sum();
    let s = pts
        .iter()
        .fold([0.0; 3], |a, p| add(a, scale(p.mass, p.s0)));
    let (m_exact, ximom) = (1.5 * L + 0.05 * L * L, 0.75 * L * L + 0.1 * L.powi(3) / 3.0);
    let s_exact = add(scale(m_exact, root), scale(ximom, dir));
    assert!((m - m_exact).abs() < 1e-14);
    assert!(max_abs_diff(&s, &s_exact) < 1e-14);
    let jp: f64 = line_sections(dir, &stations, |_| 0.2, |_| vec![])
        .iter()
        .map(|r| r.jp)
        .sum();
    assert!((jp - 0.2 * L).abs() < 1e-15);
}

/// `compose_rotation(e, π)` is `C(e) exp(π̃)` (Rodrigues), unit, and `perturbed_y` has
/// `dC/dε = C0 π̃1`, `dR/dε = R1`, `q = ε q1`.
#[test]
fn body_fixed_small_rotation() {
    let mut rng = Rng::new(29);
    let mut worst: f64 = 0.0;
    for mag in [1e-9, 1e-5, 0.3, 2.5] {
        let e = random_quat(&mut rng);
        let pi = scale(mag, unit(v3(&rng.vec(3))));
        let th = dot3(pi, pi).sqrt();
        let (a, b) = (th.sin() / th, (1.0 - th.cos()) / (th * th));
        let c0 = dcm(e);
        let rod = |v: V3| {
            add(
                add(v, scale(a, cross(pi, v))),
                scale(b, cross(pi, cross(pi, v))),
            )
        };
        let cp = dcm(compose_rotation(e, pi));
        for col in 0..3 {
            let mut ec = [0.0; 3];
            ec[col] = 1.0;
            let want = mat_vec(&c0, rod(ec));
            for row in 0..3 {
                worst = worst.max((cp[row][col] - want[row]).abs());
            }
        }
        let q = compose_rotation(e, pi);
        worst = worst.max((dot(&q, &q) - 1.0).abs());
    }
    assert!(worst < 1e-15, "{worst:e}");

    let mut y0 = rng.vec(3);
    y0.extend(random_quat(&mut rng));
    let y1 = rng.vec(8);
    let h = 1e-5;
    let (yp, ym) = (perturbed_y(&y0, &y1, h), perturbed_y(&y0, &y1, -h));
    let (cp, cm, c0) = (dcm(quat(&yp)), dcm(quat(&ym)), dcm(quat(&y0)));
    let pi1 = v3(&y1[3..6]);
    let mut d: f64 = 0.0;
    for col in 0..3 {
        let mut ec = [0.0; 3];
        ec[col] = 1.0;
        let want = mat_vec(&c0, cross(pi1, ec));
        for row in 0..3 {
            d = d.max(((cp[row][col] - cm[row][col]) / (2.0 * h) - want[row]).abs());
        }
    }
    for i in 0..3 {
        d = d.max(((yp[i] - ym[i]) / (2.0 * h) - y1[i]).abs());
    }
    assert_eq!(yp.len(), 9);
    assert!(max_abs_diff(&yp[7..], &[h * y1[6], h * y1[7]]) < 1e-20);
    assert!(d < 1e-9, "{d:e}");
}
