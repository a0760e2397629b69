//! Spatial bodies in motion: the torque-free rigid body's invariants over 100 turns and the
//! axisymmetric precession in closed form, the first-order matrices as finite-difference
//! Jacobians of the full model, the spatial arm under a z slew against the same arm declared
//! planar, and the free flexible spacecraft (invariants; perturbation against full as the
//! deflection is scaled).

use quasiflex_bodies::REGISTRY;
use quasiflex_bodies::hand::spatial as witness;
use quasiflex_bodies::hand::witness::Rng;
use quasiflex_runtime::nalgebra::{SMatrix, SVector};
use quasiflex_runtime::simulate::{Observation, Run, RunOutcome, Scheme};
use quasiflex_runtime::{IntegratorSpec, LoadProfile, LoadSet, ModelKind, Scene};
use std::ops::ControlFlow;
use std::path::Path;

/// One sample of a run: `(t, y, x)`.
type Trace = Vec<(f64, Vec<f64>, Vec<f64>)>;

fn scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(format!("scenes/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    Scene::from_toml_str(&text, &path.display().to_string()).unwrap()
}

fn run(
    scene: &Scene,
    model: ModelKind,
    y: &[f64],
    x: &[f64],
    loads: LoadSet,
) -> (Trace, RunOutcome) {
    let b = REGISTRY.get(&scene.module()).unwrap();
    let t_out = scene.output_times();
    let mut out = Vec::new();
    let mut observer = |o: &Observation<'_>| {
        out.push((o.t, o.y.to_vec(), o.x.to_vec()));
        ControlFlow::Continue(())
    };
    let outcome = b
        .simulate(
            Run {
                model,
                scheme: Scheme::Spec(scene.integrator),
                loads,
                y,
                x,
                t_out: &t_out,
                prescribed: scene.prescribed,
                validity: scene.validity,
            },
            &mut observer,
        )
        .unwrap();
    (out, outcome)
}

fn scene_run(scene: &Scene, model: ModelKind) -> (Trace, RunOutcome) {
    let b = REGISTRY.get(&scene.module()).unwrap();
    let info = b.info();
    let (y, x) = b.initial_state(
        &scene.initial,
        &scene.initial_q(info.n_modes),
        &scene.initial_p(info.n_modes),
    );
    run(scene, model, &y, &x, scene.load_set(info.loads))
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Rigid spacecraft, torque-free, 100 turns (`scenes/torque_free.toml`): energy and the inertial
/// angular momentum to 1e-10 relative, the quaternion's norm to 1e-10 after projection, and the
/// norm error before it reported.
#[test]
fn torque_free_rigid_body_keeps_its_invariants_over_100_turns() {
    let sc = scene("torque_free");
    let b = REGISTRY.get("spacecraft").unwrap();
    let (trace, outcome) = scene_run(&sc, ModelKind::Rigid);
    let (y0, x0) = (&trace[0].1, &trace[0].2);
    let e0 = b.state_energy(y0, x0);
    let h0 = b.state_momentum(y0, x0).angular;
    let (mut de, mut dh, mut dn) = (0.0f64, 0.0f64, 0.0f64);
    for (_, y, x) in &trace {
        de = de.max((b.state_energy(y, x) - e0).abs() / e0);
        let h = b.state_momentum(y, x).angular;
        dh = dh.max(norm(&[h[0] - h0[0], h[1] - h0[1], h[2] - h0[2]]) / norm(&h0));
        dn = dn.max((norm(&y[3..7]) - 1.0).abs());
    }
    let before = outcome.max_norm_error(b.info()).unwrap();
    eprintln!(
        "torque-free, 100 turns: |ΔE|/E = {de:.1e}, |ΔH|/|H| = {dh:.1e}, | |e| − 1 | = {dn:.1e} \
         (before projection up to {before:.1e}), {} steps",
        outcome.stats.steps
    );
    assert!((trace.last().unwrap().0 - 2094.3951023931954).abs() < 1e-9);
    assert!(
        de < 1e-10 && dh < 1e-10 && dn < 1e-10,
        "{de:.1e} {dh:.1e} {dn:.1e}"
    );
    assert!(before > 0.0 && before < 1e-9, "{before:.1e}");
}

/// The spinner's rigid composite is axisymmetric about z: its body-frame ω precesses at
/// `(I_a − I_t)/I_t · ω_z` (closed form), to 1e-9 over 100 s.
#[test]
fn axisymmetric_precession_matches_the_closed_form() {
    let b = REGISTRY.get("spinner").unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("spinner.body");
    let src = std::fs::read_to_string(&path).unwrap();
    let spec = match quasiflex_codegen::dsl::parse_declared(&path, &src).unwrap() {
        quasiflex_codegen::spec::Declared::Spatial(s) => s,
        _ => unreachable!(),
    };
    let ints = quasiflex_codegen::body::integrate_spatial(&spec, &src).unwrap();
    // Central inertia: J_c = J_o − m(|c|²I − ccᵀ), c = S/m (on the axis here).
    let c: Vec<f64> = ints.s_o.iter().map(|s| s / ints.m).collect();
    let i_t = ints.inertia_o[0][0] - ints.m * (c[1] * c[1] + c[2] * c[2]);
    let i_a = ints.inertia_o[2][2] - ints.m * (c[0] * c[0] + c[1] * c[1]);
    assert!((ints.inertia_o[0][0] - ints.inertia_o[1][1]).abs() < 1e-12 * i_t);
    let mut sc = scene("torque_free");
    sc.body = "spinner".into();
    sc.duration = 100.0;
    let w0 = [0.05, -0.02, 1.0];
    let mut y = vec![0.0; 7 + 4];
    y[3] = 1.0;
    let mut x = vec![0.0; 6 + 4];
    x[3..6].copy_from_slice(&w0);
    let (trace, _) = run(&sc, ModelKind::Rigid, &y, &x, sc.load_set(b.info().loads));
    let mut worst = 0.0f64;
    for (t, _, x) in &trace {
        let want = witness::axisymmetric_precession(i_t, i_a, w0, *t);
        worst = worst.max(norm(&[x[3] - want[0], x[4] - want[1], x[5] - want[2]]));
    }
    eprintln!(
        "precession: I_t = {i_t:.6}, I_a = {i_a:.6}, max |ω − closed form| = {worst:.1e} rad/s"
    );
    assert!(worst < 1e-9, "{worst:.1e}");
}

/// The arm declared in space and in the plane, a sine-pulse torque about z from rest, full
/// models: the same attitude and y-bending to 1e-10, and the out-of-plane coordinates stay
/// zero (planar is the spatial case with the out-of-plane rates at zero).
#[test]
fn z_slew_of_the_spatial_arm_equals_the_planar_arm() {
    let mut sc = scene("torque_free");
    sc.duration = 4.0;
    sc.output_interval = 0.01;
    sc.integrator = IntegratorSpec::Dopri5 {
        rtol: 1e-12,
        atol: 1e-14,
        h_max: None,
        max_steps: None,
    };
    let profile = LoadProfile::SinePulse {
        amplitude: 0.5,
        period: 2.0,
        start: 0.0,
    };
    let loads = LoadSet::new(vec![profile]);
    sc.body = "arm_spatial".into();
    let mut ys = vec![0.0; 7 + 7];
    ys[3] = 1.0;
    let (spatial, _) = run(&sc, ModelKind::Full, &ys, &[0.0; 6 + 7], loads.clone());
    sc.body = "arm_planar".into();
    let (planar, _) = run(&sc, ModelKind::Full, &[0.0; 7], &[0.0; 7], loads);
    let (mut d_theta, mut d_q, mut off, mut peak) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for ((_, ys, _), (_, yp, _)) in spatial.iter().zip(&planar) {
        let theta = 2.0 * ys[6].atan2(ys[3]);
        d_theta = d_theta.max((theta - yp[2]).abs());
        for k in 0..4 {
            d_q = d_q.max((ys[7 + k] - yp[3 + k]).abs());
            peak = peak.max(yp[3 + k].abs());
        }
        off = off.max(
            ys[11..]
                .iter()
                .chain(&ys[4..6])
                .fold(0.0f64, |m, v| m.max(v.abs())),
        );
    }
    let theta_end = planar.last().unwrap().1[2];
    eprintln!(
        "z slew: θ_end = {theta_end:.6} rad, max |Δθ| = {d_theta:.1e} rad, max |Δq| = {d_q:.1e} \
         (peak q {peak:.2e}), out-of-plane max {off:.1e}"
    );
    assert!(theta_end > 0.1);
    assert!(
        d_theta < 1e-10 && d_q < 1e-10 * peak.max(1.0) && off < 1e-14,
        "{d_theta:.1e} {d_q:.1e} {off:.1e}"
    );
}

/// The first-order matrices of the offset spacecraft (S ≠ 0, Φ̄ ≠ 0, all four load kinds) are
/// the Jacobians of the full residual `E = M(y) ẋ − f(y, x, u)` at the zero-order motion, taken
/// by central differences along `(R1, π1, q1)` (the attitude as `e0 ⊗ exp(π1/2)`), `x1` and
/// `ẋ1`, to 1e-7 relative at random states; the zero order is the full model at
/// `q = p = 0`, and `d` is minus the elastic residual there.
#[test]
fn first_order_matrices_are_jacobians_of_the_full_model() {
    use quasiflex_bodies::spacecraft_offset as m;
    const NY: usize = m::NY;
    const NX: usize = m::NX;
    const N: usize = m::N_MODES;
    let mut rng = Rng(0xf1_0000_0000_0012);
    let residual = |y: &[f64], x: &[f64], xd: &[f64], u: &[f64]| -> Vec<f64> {
        let ys = SVector::<f64, NY>::from_column_slice(y);
        let xs = SVector::<f64, NX>::from_column_slice(x);
        let (mut mm, mut f) = (SMatrix::<f64, NX, NX>::zeros(), SVector::<f64, NX>::zeros());
        m::full_mass(&ys, &mut mm);
        m::full_forcing(&ys, &xs, u, &mut f);
        (mm * SVector::<f64, NX>::from_column_slice(xd) - f)
            .as_slice()
            .to_vec()
    };
    let quat_mul = |a: &[f64], b: [f64; 4]| -> [f64; 4] {
        [
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ]
    };
    let mut worst = [0.0f64; 5];
    for _ in 0..20 {
        let mut y0 = [0.0; 7];
        for v in &mut y0 {
            *v = rng.uniform(-1.0, 1.0);
        }
        let nrm = norm(&y0[3..7]);
        for v in &mut y0[3..7] {
            *v /= nrm;
        }
        let x0: Vec<f64> = (0..6).map(|_| rng.uniform(-0.5, 0.5)).collect();
        let xd0: Vec<f64> = (0..6).map(|_| rng.uniform(-0.5, 0.5)).collect();
        let u: Vec<f64> = (0..m::LOAD_NAMES.len())
            .map(|_| rng.uniform(-20.0, 20.0))
            .collect();
        // The full state at the zero-order motion.
        let mut y = vec![0.0; NY];
        y[..7].copy_from_slice(&y0);
        let mut x = vec![0.0; NX];
        x[..6].copy_from_slice(&x0);
        let mut xd = vec![0.0; NX];
        xd[..6].copy_from_slice(&xd0);
        let (sy0, sx0, sxd0) = (
            SVector::<f64, 7>::from_column_slice(&y0),
            SVector::<f64, 6>::from_column_slice(&x0),
            SVector::<f64, 6>::from_column_slice(&xd0),
        );
        let (mut m1, mut d1, mut k1, mut f1) = (
            SMatrix::<f64, NX, NX>::zeros(),
            SMatrix::<f64, NX, NX>::zeros(),
            SMatrix::<f64, NX, { 6 + N }>::zeros(),
            SVector::<f64, NX>::zeros(),
        );
        m::first_mass(&sy0, &mut m1);
        m::first_damping(&sy0, &sx0, &sxd0, &u, &mut d1);
        m::first_stiffness(&sy0, &sx0, &sxd0, &u, &mut k1);
        m::first_forcing(&sy0, &sx0, &sxd0, &u, &mut f1);
        // E is linear in ẋ and quadratic in x, so central differences are exact there up to
        // rounding for any step: large steps keep the rounding small. Along y, fourth-order
        // differences.
        let (h_xd, h_x, h) = (1.0, 1e-2, 1e-3);
        let e_at = |y: &[f64], x: &[f64], xd: &[f64]| residual(y, x, xd, &u);
        let scale = |col: &[f64]| col.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        // ẋ1 and x1 directions.
        for c in 0..NX {
            for (mat, which, slot) in [(&m1, 2, 0), (&d1, 1, 1)] {
                let (mut xp, mut xm, mut dp, mut dm) =
                    (x.clone(), x.clone(), xd.clone(), xd.clone());
                let step = if which == 1 { h_x } else { h_xd };
                if which == 1 {
                    xp[c] += step;
                    xm[c] -= step;
                } else {
                    dp[c] += step;
                    dm[c] -= step;
                }
                let (ep, em) = (e_at(&y, &xp, &dp), e_at(&y, &xm, &dm));
                let fd: Vec<f64> = ep
                    .iter()
                    .zip(&em)
                    .map(|(a, b)| (a - b) / (2.0 * step))
                    .collect();
                let s = scale(&fd);
                for r in 0..NX {
                    worst[slot] = worst[slot].max((mat[(r, c)] - fd[r]).abs() / s);
                }
            }
        }
        // y1 directions: R1, π1 (rotation), q1.
        for c in 0..6 + N {
            let shifted = |d: f64| -> Vec<f64> {
                let mut yy = y.clone();
                match c {
                    0..=2 => yy[c] += d,
                    3..=5 => {
                        let mut pi = [0.0; 3];
                        pi[c - 3] = d;
                        let a = norm(&pi);
                        let d = [
                            (0.5 * a).cos(),
                            pi[0] / a * (0.5 * a).sin(),
                            pi[1] / a * (0.5 * a).sin(),
                            pi[2] / a * (0.5 * a).sin(),
                        ];
                        yy[3..7].copy_from_slice(&quat_mul(&y0[3..7], d));
                    }
                    _ => yy[c + 1] += d,
                }
                yy
            };
            let e = |k: f64| e_at(&shifted(k * h), &x, &xd);
            let (e2, e1, em1, em2) = (e(2.0), e(1.0), e(-1.0), e(-2.0));
            let fd: Vec<f64> = (0..NX)
                .map(|r| (-e2[r] + 8.0 * e1[r] - 8.0 * em1[r] + em2[r]) / (12.0 * h))
                .collect();
            let s = scale(&fd);
            for r in 0..NX {
                worst[2] = worst[2].max((k1[(r, c)] - fd[r]).abs() / s);
            }
        }
        // d = −E(z0) in the elastic rows; the zero order is the full model's rigid rows.
        let e0 = e_at(&y, &x, &xd);
        let s = scale(&e0);
        for r in 0..NX {
            let want = if r < 6 { 0.0 } else { -e0[r] };
            worst[3] = worst[3].max((f1[r] - want).abs() / s);
        }
        let (mut mz, mut fz) = (SMatrix::<f64, 6, 6>::zeros(), SVector::<f64, 6>::zeros());
        m::zero_mass(&sy0, &mut mz);
        m::zero_forcing(&sy0, &sx0, &u, &mut fz);
        let ez = mz * sxd0 - fz;
        for r in 0..6 {
            worst[4] = worst[4].max((ez[r] - e0[r]).abs() / s);
        }
    }
    eprintln!(
        "first order vs differences of the full model: M1 {:.1e}, D1 {:.1e}, K1 {:.1e}, d {:.1e}, zero order {:.1e}",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
    assert!(worst[..3].iter().all(|w| *w < 1e-7), "{worst:?}");
    assert!(worst[3] < 1e-13 && worst[4] < 1e-13, "{worst:?}");
}

/// The free spacecraft with its right tip deflected 2 cm along z (`scenes/free_flex.toml`):
/// the full model keeps energy, linear and angular momentum to 1e-8; the perturbation model
/// approaches it as the deflection ε is scaled down, at the order reported (theory: O(ε²)).
#[test]
fn free_flex_invariants_and_perturbation_order() {
    let sc = scene("free_flex");
    let b = REGISTRY.get("spacecraft").unwrap();
    let info = b.info();
    let (full, _) = scene_run(&sc, ModelKind::Full);
    let (y0, x0) = (&full[0].1, &full[0].2);
    let (e0, m0) = (b.state_energy(y0, x0), b.state_momentum(y0, x0));
    let (mut de, mut dp, mut dh) = (0.0f64, 0.0f64, 0.0f64);
    for (_, y, x) in &full {
        let mo = b.state_momentum(y, x);
        de = de.max((b.state_energy(y, x) - e0).abs() / e0);
        let d: Vec<f64> = (0..3).map(|k| mo.linear[k] - m0.linear[k]).collect();
        dp = dp.max(norm(&d) / m0.linear_norm().max(m0.angular_norm() / info.length));
        let d: Vec<f64> = (0..3).map(|k| mo.angular[k] - m0.angular[k]).collect();
        dh = dh.max(norm(&d) / m0.angular_norm());
    }
    eprintln!("free flex, full model: |ΔE|/E = {de:.1e}, |ΔP| = {dp:.1e}, |ΔH|/|H| = {dh:.1e}");
    assert!(de < 1e-8 && dp < 1e-8 && dh < 1e-8);

    // Perturbation vs full at deflections ε·(2 cm), ε = 1, ½, ¼.
    let q0 = sc.initial_q(info.n_modes);
    let mut errs = Vec::new();
    for s in [1.0, 0.5, 0.25] {
        let q: Vec<f64> = q0.iter().map(|v| v * s).collect();
        let (y, x) = b.initial_state(&sc.initial, &q, &sc.initial_p(info.n_modes));
        let loads = sc.load_set(info.loads);
        let (f, _) = run(&sc, ModelKind::Full, &y, &x, loads.clone());
        let (p, _) = run(&sc, ModelKind::Perturbation, &y, &x, loads);
        let (mut dq, mut da) = (0.0f64, 0.0f64);
        for ((_, yf, _), (_, yp, _)) in f.iter().zip(&p) {
            for k in 7..yf.len() {
                dq = dq.max((yf[k] - yp[k]).abs());
            }
            da = da.max(b.attitude_error(yf, yp));
        }
        errs.push((s, dq, da));
    }
    let slope = |i: usize, j: usize, pick: fn(&(f64, f64, f64)) -> f64| {
        (pick(&errs[i]) / pick(&errs[j])).ln() / (errs[i].0 / errs[j].0).ln()
    };
    let (sq1, sq2) = (slope(0, 1, |e| e.1), slope(1, 2, |e| e.1));
    let (sa1, sa2) = (slope(0, 1, |e| e.2), slope(1, 2, |e| e.2));
    eprintln!(
        "perturbation − full (max over 20 s): {errs:?}; slopes q {sq1:.2}, {sq2:.2}; attitude {sa1:.2}, {sa2:.2}"
    );
    assert!(sq1 > 1.8 && sq2 > 1.8 && sa1 > 1.8 && sa2 > 1.8);
}

/// Least-squares slope of `ln |v|` against `t` over `[t0, t1]`.
fn growth(trace: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let pts: Vec<(f64, f64)> = trace
        .iter()
        .filter(|(t, _)| *t >= t0 && *t <= t1)
        .map(|(t, v)| (*t, v.abs().ln()))
        .collect();
    let n = pts.len() as f64;
    let (st, sl) = pts.iter().fold((0.0, 0.0), |(a, b), (t, l)| (a + t, b + l));
    let (mt, ml) = (st / n, sl / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), (t, l)| {
        (a + (t - mt) * (l - ml), b + (t - mt) * (t - mt))
    });
    num / den
}

/// Spin about the intermediate axis (`scenes/tumble.toml`): the rigid composite's transverse
/// rate grows at theory §6.3's `λ = ω √((I_y − I_x)(I_z − I_y)/(I_x I_z))` (fitted over the linear
/// phase, within 1 %); the frozen-coefficient spectrum of the first-order system about the
/// steady spin gives the flexible body's rate, which the full model's fitted growth matches
/// within 1 %.
#[test]
fn tumble_grows_at_the_rigid_and_the_flexible_rates() {
    use quasiflex_bodies::spacecraft as m;
    use quasiflex_runtime::linalg::Factorization;
    use quasiflex_runtime::model::{FirstOrderModel, OperatingPoint};
    use quasiflex_runtime::spectral;
    let sc = scene("tumble");
    // The rigid composite about its mass centre (the hub's centre: the appendages balance),
    // the sections' polar mass moment included (it turns with the frame about x).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("spacecraft.body");
    let src = std::fs::read_to_string(&path).unwrap();
    let spec = match quasiflex_codegen::dsl::parse_declared(&path, &src).unwrap() {
        quasiflex_codegen::spec::Declared::Spatial(s) => s,
        _ => unreachable!(),
    };
    let ints = quasiflex_codegen::body::integrate_spatial(&spec, &src).unwrap();
    assert!(ints.s_o.iter().all(|s| s.abs() < 1e-12));
    let rot = |c: usize| {
        let mut e = [0; 3];
        e[c] = 2;
        ints.rot_moment(e, &[])
    };
    // The sections' inertia is jp·D Dᵀ: it adds ∫D_c² dJ_p to the (c, c) entry.
    let (ix, iy, iz) = (
        ints.inertia_o[0][0] + rot(0),
        ints.inertia_o[1][1] + rot(1),
        ints.inertia_o[2][2] + rot(2),
    );
    assert!((ix - 304.8).abs() < 1e-9 && (iy - 934.0).abs() < 1e-9 && (iz - 1034.0).abs() < 1e-9);
    let lambda = witness::intermediate_axis_growth(ix, iy, iz, 0.3);
    let transverse = |trace: &Trace| -> Vec<(f64, f64)> {
        trace
            .iter()
            .map(|(t, _, x)| (*t, x[3].hypot(x[5])))
            .collect()
    };
    let (rigid, _) = scene_run(&sc, ModelKind::Rigid);
    let fitted_rigid = growth(&transverse(&rigid), 20.0, 60.0);

    // Frozen coefficients about the steady spin.
    let y0 = SVector::<f64, 7>::from_column_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let x0 = SVector::<f64, 6>::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.3, 0.0]);
    let xd0 = SVector::<f64, 6>::zeros();
    let u = [0.0; 2];
    let at = OperatingPoint {
        t: 0.0,
        y0: &y0,
        x0: &x0,
        xdot0: &xd0,
        u: &u,
    };
    let mut m0 = SMatrix::<f64, { 6 + m::N_MODES }, { 6 + m::N_MODES }>::zeros();
    FirstOrderModel::mass_matrix(&m::Model, &mut m0);
    let f = Factorization::symmetric(m0).unwrap();
    let a = spectral::first_order_matrix(&m::Model, &f, &at).unwrap();
    let all: Vec<usize> = (0..a.nrows()).collect();
    let flexible = spectral::eigenvalues(&a, &all)
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let (full, _) = scene_run(&sc, ModelKind::Full);
    let fitted_full = growth(&transverse(&full), 20.0, 60.0);
    let (pert, outcome) = scene_run(&sc, ModelKind::Perturbation);
    let fitted_pert = growth(&transverse(&pert), 20.0, 60.0);
    eprintln!(
        "tumble: rigid λ = {lambda:.6} (closed form), fitted {fitted_rigid:.6}; flexible rate \
         (spectrum) {flexible:.6}, full fitted {fitted_full:.6}, perturbation fitted \
         {fitted_pert:.6}; violations {:?}",
        outcome.violations
    );
    assert!((fitted_rigid / lambda - 1.0).abs() < 0.01);
    assert!((fitted_full / flexible - 1.0).abs() < 0.01);
    assert!((fitted_pert / flexible - 1.0).abs() < 0.01);
}

/// The spacecraft's 30° slew (`scenes/spacecraft_slew.toml`), both models: the hub turns 30°
/// within 2e-5 rad, the appendages' residual vibration after the pulse and the hub's pointing
/// error are small, and the perturbation model follows the full one (figures in docs/guide/results.md).
#[test]
fn spacecraft_slew_figures() {
    let sc = scene("spacecraft_slew");
    let b = REGISTRY.get("spacecraft").unwrap();
    let info = b.info();
    let (full, _) = scene_run(&sc, ModelKind::Full);
    let (pert, _) = scene_run(&sc, ModelKind::Perturbation);
    let target = std::f64::consts::PI / 6.0;
    let about_z = |y: &[f64]| 2.0 * y[6].atan2(y[3]);
    let (mut pointing, mut residual, mut peak, mut d_att, mut d_tip) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for ((t, yf, _), (_, yp, _)) in full.iter().zip(&pert) {
        let tip = info.tip_deflection(yf);
        peak = peak.max(tip.abs());
        if *t > 40.5 {
            pointing = pointing.max((about_z(yf) - target).abs());
            residual = residual.max(tip.abs());
        }
        d_att = d_att.max(b.attitude_error(yf, yp));
        d_tip = d_tip.max((tip - info.tip_deflection(yp)).abs());
    }
    eprintln!(
        "slew: final angle {:.9} rad (30° = {target:.9}), pointing error after the pulse {pointing:.3e} \
         rad, residual tip vibration {residual:.3e} m (peak {peak:.3e} m), perturbation − full: \
         attitude {d_att:.2e} rad, tip {d_tip:.2e} m",
        about_z(&full.last().unwrap().1)
    );
    assert!(pointing < 2e-5 && residual < 1e-5 && peak > 1e-4);
    assert!(d_att < 1e-8 && d_tip < 1e-10);
}
