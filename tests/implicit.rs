//! The implicit schemes on the generated full model :
//!
//! - explicit RK4 on the undamped beam becomes unstable at `h ω_max = 2√2` (bisection, n = 4
//!   and n = 16, `ω_max` from the generalised eigenvalues of the generated `K` and `M`), while
//!   the trapezoidal rule, generalized-α and exponential RK4 keep the energy bounded at 100×
//!   that step;
//! - generalized-α damps the highest mode per step by the closed-form spectral radius of its
//!   amplification matrix (→ `ρ∞` as `hω → ∞`);
//! - the trapezoidal rule's energy error on the free spinning beam (`scenes/spin.toml`) falls
//!   as h²;
//! - Newton on the generated Jacobian converges quadratically;
//! - the trapezoidal run of `scenes/slew.toml` on `planar_beam_n16` at 100× RK4's limit agrees
//!   with Dormand–Prince to second order.

use nalgebra::{Complex, DMatrix, SMatrix, SVector};
use quasiflex_runtime::implicit::AlphaParameters;
use quasiflex_runtime::{
    ExpRk4, FullModel, FullOde, GeneralizedAlpha, IntegrateError, Integrator, LoadProfile, LoadSet,
    Rk4, Scene,
};
use std::ops::ControlFlow;

const RK4_LIMIT: f64 = 2.828_427_124_746_190_3; // 2√2

fn zero_loads(n: usize) -> LoadSet {
    LoadSet::new(vec![LoadProfile::zero(); n])
}

/// The highest generalised eigenpair of `K v = ω² M v` for the full model at rest: `M` the
/// generated mass matrix at `y = 0`, `K` the generated modal stiffness in the elastic block.
/// `v` is `M`-normalised.
fn highest_mode<const NQ: usize>(
    mass: impl Fn(&SVector<f64, NQ>, &mut SMatrix<f64, NQ, NQ>),
    k_modal: &[Vec<f64>],
) -> (f64, SVector<f64, NQ>) {
    let mut m = SMatrix::<f64, NQ, NQ>::zeros();
    mass(&SVector::zeros(), &mut m);
    let mut k = DMatrix::<f64>::zeros(NQ, NQ);
    for (i, row) in k_modal.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            k[(3 + i, 3 + j)] = *v;
        }
    }
    let md = DMatrix::from_column_slice(NQ, NQ, m.as_slice());
    let l = md.clone().cholesky().expect("M is positive definite").l();
    let li = l.clone().try_inverse().unwrap();
    let a = &li * &k * li.transpose();
    let eig = a.symmetric_eigen();
    let (imax, &w2) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    let v = li.transpose() * eig.eigenvectors.column(imax);
    (w2.sqrt(), SVector::from_column_slice(v.as_slice()))
}

type Trajectory<const N: usize> = Result<Vec<SVector<f64, N>>, IntegrateError>;

/// States at `steps` equal steps of `h` (every step observed), or the integrator's error.
fn run<M: FullModel<NQ, NQ>, const NQ: usize, const N: usize>(
    model: M,
    loads: LoadSet,
    z0: SVector<f64, N>,
    h: f64,
    steps: usize,
    integ: &impl Integrator,
) -> Trajectory<N> {
    let mut ode = FullOde::<M, LoadSet, NQ, NQ, N>::new(model, loads, None).unwrap();
    let t_out: Vec<f64> = (1..=steps).map(|i| i as f64 * h).collect();
    let mut out = vec![z0];
    integ.integrate(&mut ode, 0.0, z0, &t_out, |_, z| {
        out.push(*z);
        ControlFlow::Continue(())
    })?;
    Ok(out)
}

fn energy<M: FullModel<NQ, NQ>, const NQ: usize, const N: usize>(
    model: &M,
    z: &SVector<f64, N>,
) -> f64 {
    model.energy(
        &z.fixed_rows::<NQ>(0).into_owned(),
        &z.fixed_rows::<NQ>(NQ).into_owned(),
    )
}

/// The beam at rest, deflected by `amp` in its highest mode (small: the motion is linear).
fn top_mode_state<const NQ: usize, const N: usize>(
    v: &SVector<f64, NQ>,
    amp: f64,
) -> SVector<f64, N> {
    let mut z = SVector::<f64, N>::zeros();
    z.fixed_rows_mut::<NQ>(0).copy_from(&(v * amp));
    z
}

/// RK4's stability boundary in `h ω_max`, by bisection on "energy grew over 400 steps", and
/// the energies of the other schemes after 200 steps at 100× the boundary.
fn rk4_boundary_and_implicit_stability<M, const NQ: usize, const N: usize>(
    name: &str,
    model: M,
    n_loads: usize,
    omega: f64,
    v: &SVector<f64, NQ>,
) where
    M: FullModel<NQ, NQ> + Copy,
{
    let z0: SVector<f64, N> = top_mode_state(v, 1e-6);
    let e0 = energy(&model, &z0);
    let unstable = |hw: f64| {
        let h = hw / omega;
        match run::<M, NQ, N>(model, zero_loads(n_loads), z0, h, 400, &Rk4::new(h)) {
            Ok(zs) => energy(&model, zs.last().unwrap()) > e0,
            Err(_) => true,
        }
    };
    let (mut lo, mut hi) = (1.0, 4.0);
    assert!(!unstable(lo) && unstable(hi), "{name}: bracket");
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let boundary = 0.5 * (lo + hi);
    eprintln!(
        "{name}: ω_max = {omega:.3} rad/s, RK4 unstable above h ω_max = {boundary:.5} (2√2 = {RK4_LIMIT:.5})"
    );
    assert!(
        (boundary / RK4_LIMIT - 1.0).abs() < 0.02,
        "{name}: boundary {boundary}"
    );

    let h = 100.0 * boundary / omega;
    let explicit = run::<M, NQ, N>(model, zero_loads(n_loads), z0, h, 200, &Rk4::new(h));
    assert!(
        explicit.map_or(true, |zs| energy(&model, zs.last().unwrap()) > 1e6 * e0),
        "{name}: RK4 at 100× its limit"
    );
    let trapezoidal = GeneralizedAlpha::trapezoidal(h);
    let alpha = GeneralizedAlpha::new(h, 0.8);
    let exp = ExpRk4::new(h);
    let schemes: [(&str, &dyn Fn() -> Trajectory<N>); 3] = [
        ("trapezoidal", &|| {
            run::<M, NQ, N>(model, zero_loads(n_loads), z0, h, 200, &trapezoidal)
        }),
        ("generalized-α 0.8", &|| {
            run::<M, NQ, N>(model, zero_loads(n_loads), z0, h, 200, &alpha)
        }),
        ("exponential RK4", &|| {
            run::<M, NQ, N>(model, zero_loads(n_loads), z0, h, 200, &exp)
        }),
    ];
    for (scheme, go) in schemes {
        let zs = go().unwrap_or_else(|e| panic!("{name} {scheme}: {e}"));
        let worst = zs
            .iter()
            .map(|z| energy(&model, z) / e0)
            .fold(0.0_f64, f64::max);
        let last = energy(&model, zs.last().unwrap()) / e0;
        eprintln!("{name} {scheme} at h = {h:.3e} s: largest E/E0 = {worst:.12}, last {last:.6e}");
        assert!(
            worst <= 1.0 + 1e-6,
            "{name} {scheme}: energy grew to {worst} E0"
        );
    }
}

#[test]
fn rk4_is_stable_below_2_sqrt_2_and_the_implicit_schemes_far_beyond() {
    use quasiflex_bodies::{planar_beam as m4, planar_beam_n16 as m16};
    let k4: Vec<Vec<f64>> = m4::K.iter().map(|r| r.to_vec()).collect();
    let (w4, v4) = highest_mode::<7>(m4::full_mass, &k4);
    rk4_boundary_and_implicit_stability::<_, 7, 14>("n = 4", m4::Model, 2, w4, &v4);
    let k16: Vec<Vec<f64>> = m16::K.iter().map(|r| r.to_vec()).collect();
    let (w16, v16) = highest_mode::<19>(m16::full_mass, &k16);
    rk4_boundary_and_implicit_stability::<_, 19, 38>("n = 16", m16::Model, 2, w16, &v16);
}

/// The spectral radius of generalized-α's amplification matrix on `ż = λz` with `x = hλ`,
/// state `(z, hż)`: `z₊ (α_m/γ − α_f x) = (α_m/γ + (1 − α_f) x) z + (α_m/γ − 1) hż`,
/// `hż₊ = (1 − 1/γ) hż + (z₊ − z)/γ`; its eigenvalues in closed form.
fn spectral_radius(rho_inf: f64, x: Complex<f64>) -> f64 {
    let p = AlphaParameters::new(rho_inf);
    let r = p.alpha_m / p.gamma;
    let d = Complex::new(r, 0.0) - x * p.alpha_f;
    let a11 = (x * (1.0 - p.alpha_f) + r) / d;
    let a12 = Complex::new(r - 1.0, 0.0) / d;
    let a21 = (a11 - 1.0) / p.gamma;
    let a22 = a12 / p.gamma + (1.0 - 1.0 / p.gamma);
    let tr = a11 + a22;
    let det = a11 * a22 - a12 * a21;
    let s = (tr * tr - det * 4.0).sqrt();
    ((tr + s) / 2.0).norm().max(((tr - s) / 2.0).norm())
}

#[test]
fn generalized_alpha_damps_the_highest_mode_by_its_spectral_radius() {
    use quasiflex_bodies::planar_beam as m;
    let k: Vec<Vec<f64>> = m::K.iter().map(|r| r.to_vec()).collect();
    let (omega, v) = highest_mode::<7>(m::full_mass, &k);
    let mut mass = SMatrix::<f64, 7, 7>::zeros();
    m::full_mass(&SVector::zeros(), &mut mass);
    // Modal amplitude and rate of the highest mode, and |ω a + i ȧ|, which a mode's
    // eigen-coordinate multiplies by |μ| per step once the other root has died out.
    let size = |z: &SVector<f64, 14>| {
        let a = v.dot(&(mass * z.fixed_rows::<7>(0)));
        let b = v.dot(&(mass * z.fixed_rows::<7>(7)));
        // hypot: the squares would underflow long before the amplitude does.
        (omega * a).hypot(b)
    };
    // The closed form tends to ρ∞ like 1/√(hω) (checked at 1e12, where no run can go).
    for rho in [0.0, 0.5, 0.8] {
        let r = spectral_radius(rho, Complex::new(0.0, 1e12));
        assert!((r - rho).abs() < 1e-5, "ρ∞ = {rho}: {r}");
    }
    for (rho, hw, n1, n2) in [
        (0.8, 10.0, 200, 300),
        (0.8, 1e4, 1500, 2000),
        (0.5, 10.0, 200, 300),
        (0.5, 1e4, 700, 900),
        (0.0, 10.0, 200, 300),
    ] {
        let h = hw / omega;
        let mut scheme = GeneralizedAlpha::new(h, rho);
        // The amplitude falls through hundreds of decades: only a relative tolerance fits.
        scheme.newton.atol = 1e-300;
        let zs = run::<_, 7, 14>(
            m::Model,
            zero_loads(2),
            top_mode_state(&v, 1e-6),
            h,
            n2,
            &scheme,
        )
        .unwrap();
        let measured = (size(&zs[n2]) / size(&zs[n1])).powf(1.0 / (n2 - n1) as f64);
        let theory = spectral_radius(rho, Complex::new(0.0, hw));
        eprintln!("ρ∞ = {rho}, hω = {hw:e}: measured {measured:.9}, closed form {theory:.9}");
        assert!(
            (measured - theory).abs() < 1e-6,
            "ρ∞ = {rho}, hω = {hw}: {measured} vs {theory}"
        );
        assert!(theory < 1.0);
    }
}

#[test]
fn trapezoidal_energy_error_falls_as_h_squared_on_the_free_spin() {
    use quasiflex_bodies::planar_beam as m;
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/spin.toml")).unwrap();
    let scene = Scene::from_toml_str(&text, "scenes/spin.toml").unwrap();
    assert!(scene.loads.is_empty(), "the free spin has no loads");
    let mut z0 = SVector::<f64, 14>::zeros();
    z0[7 + 2] = scene.initial.omega;
    for (k, q) in scene.initial_q(4).iter().enumerate() {
        z0[3 + k] = *q;
    }
    let e0 = energy(&m::Model, &z0);
    let hs = [4e-3, 2e-3, 1e-3];
    let mut errors = Vec::new();
    for &h in &hs {
        let steps = (scene.duration / h).round() as usize;
        let zs = run::<_, 7, 14>(
            m::Model,
            zero_loads(2),
            z0,
            h,
            steps,
            &GeneralizedAlpha::trapezoidal(h),
        )
        .unwrap();
        let err = zs
            .iter()
            .map(|z| (energy(&m::Model, z) / e0 - 1.0).abs())
            .fold(0.0_f64, f64::max);
        // No drift: the error of the last second is no larger than the largest of the first.
        let per_second = steps / scene.duration.round() as usize;
        let first = zs[..per_second]
            .iter()
            .map(|z| (energy(&m::Model, z) / e0 - 1.0).abs())
            .fold(0.0_f64, f64::max);
        let last = zs[zs.len() - per_second..]
            .iter()
            .map(|z| (energy(&m::Model, z) / e0 - 1.0).abs())
            .fold(0.0_f64, f64::max);
        eprintln!(
            "trapezoidal h = {h:e}: max |E/E0 − 1| = {err:.3e} (first second {first:.3e}, last {last:.3e})"
        );
        assert!(
            last <= 1.5 * first,
            "h = {h}: energy drifts ({first:e} → {last:e})"
        );
        errors.push(err);
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 2.0).abs() < 0.2,
            "energy error order {order} ({errors:?})"
        );
    }
}

/// Full Newton on the generated Jacobian: once in its basin the correction is squared each
/// iteration (order estimate `log(s₃/s₂)/log(s₂/s₁) ≈ 2`); a frozen Jacobian from the start of
/// the step converges only linearly on the same step (more iterations).
#[test]
fn newton_converges_quadratically_with_the_generated_jacobian() {
    use quasiflex_bodies::planar_beam as m;
    use quasiflex_runtime::Refresh;
    let mut z = SVector::<f64, 14>::zeros();
    z[7 + 2] = 3.0; // ω, rad/s: strong centrifugal coupling
    z[3] = 0.02; // first mode, m
    z[7 + 3] = 1.0;
    let h = 0.05;
    let loads = || LoadSet::new(vec![LoadProfile::Constant { value: 2.0 }; 2]);
    let mut ode = FullOde::<m::Model, LoadSet, 7, 7, 14>::new(m::Model, loads(), None).unwrap();
    let mut scheme = GeneralizedAlpha::new(h, 0.8);
    scheme.newton.rtol = 1e-14;
    scheme.newton.atol = 1e-16;
    scheme.newton.max_iterations = 30;
    scheme.newton.refresh = Refresh::EveryIteration;
    let (z1, full) = scheme.newton_trace(&mut ode, 0.0, &z, h).unwrap();
    eprintln!("full Newton corrections (in tolerances): {}", sci(&full));
    assert!(full.len() <= 6, "{full:?}");
    // Each correction about the square of the last (in absolute terms, the tolerance scale
    // being fixed): order ln(s₃/s₂)/ln(s₂/s₁) ≈ 2 over every triple.
    assert!(full.len() >= 4, "{full:?}");
    for w in full.windows(3) {
        let order = (w[2] / w[1]).ln() / (w[1] / w[0]).ln();
        eprintln!("convergence order {order:.2}");
        assert!(order > 1.7, "order {order} ({full:?})");
    }

    // The same step with modified Newton (Jacobian of the start state, kept): the same
    // solution, linear convergence.
    scheme.newton.refresh = Refresh::WhenSlow;
    let mut ode2 = FullOde::<m::Model, LoadSet, 7, 7, 14>::new(m::Model, loads(), None).unwrap();
    let (z2, modified) = scheme.newton_trace(&mut ode2, 0.0, &z, h).unwrap();
    eprintln!("modified Newton corrections: {}", sci(&modified));
    assert!(modified.len() > full.len(), "{modified:?} vs {full:?}");
    assert!((z1 - z2).amax() < 1e-10 * z1.amax(), "{z1} {z2}");
}

/// `scenes/slew.toml` on the 16-mode beam, full model: the trapezoidal rule at 100× RK4's
/// stability limit (h ω_max = 283) against Dormand–Prince at rtol 1e-10, at every 0.5 s.
/// The rigid motion (θ, ω) converges at order 2; the elastic modes are not resolved at that
/// step (h ω₁ ≈ 2.4) and are not asked to be.
#[test]
fn trapezoidal_slew_at_100x_rk4_limit_agrees_with_dormand_prince_at_order_2() {
    use quasiflex_bodies::planar_beam_n16 as m;
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml")).unwrap();
    let scene = Scene::from_toml_str(&text, "scenes/slew.toml").unwrap();
    let k: Vec<Vec<f64>> = m::K.iter().map(|r| r.to_vec()).collect();
    let (omega, _) = highest_mode::<19>(m::full_mass, &k);
    let rk4_limit = RK4_LIMIT / omega;
    let t_out: Vec<f64> = (1..=12).map(|i| 0.5 * i as f64).collect();
    assert_eq!(*t_out.last().unwrap(), scene.duration);
    let loads = || scene.load_set(&m::LOAD_NAMES);
    let z0 = SVector::<f64, 38>::zeros(); // at rest, undeformed, as the scene says
    assert!(scene.initial.theta == 0.0 && scene.initial.omega == 0.0);
    type Ode = FullOde<m::Model, LoadSet, 19, 19, 38>;
    type Z = SVector<f64, 38>;
    let go = |integ: &dyn Fn(&mut Ode, &mut Vec<Z>)| {
        let mut ode =
            FullOde::<m::Model, LoadSet, 19, 19, 38>::new(m::Model, loads(), None).unwrap();
        let mut out = Vec::new();
        integ(&mut ode, &mut out);
        out
    };
    let record = |out: &mut Vec<SVector<f64, 38>>, z: &SVector<f64, 38>| {
        out.push(*z);
        ControlFlow::Continue(())
    };
    let reference = go(&|ode, out| {
        quasiflex_runtime::Dopri5::new(1e-10, 1e-13)
            .integrate(ode, 0.0, z0, &t_out, |_, z| record(out, z))
            .unwrap();
    });
    assert!(
        (reference.last().unwrap()[2] - 1.0).abs() < 0.05,
        "the slew turns ~1 rad"
    );
    let mut errors = Vec::new();
    for steps_per_output in [19, 38, 76] {
        let h = 0.5 / steps_per_output as f64;
        let zs = go(&|ode, out| {
            GeneralizedAlpha::trapezoidal(h)
                .integrate(ode, 0.0, z0, &t_out, |_, z| record(out, z))
                .unwrap();
        });
        let err = zs
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a[2] - b[2]).abs().max((a[19 + 2] - b[19 + 2]).abs()))
            .fold(0.0_f64, f64::max);
        eprintln!(
            "slew n = 16, trapezoidal h = {h:.4e} s ({:.0}× RK4's limit): max |Δθ|, |Δω| = {err:.3e}",
            h / rk4_limit
        );
        errors.push(err);
    }
    assert!(0.5 / 19.0 > 100.0 * rk4_limit);
    assert!(errors[0] < 1e-3, "{errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 2.0).abs() < 0.3, "order {order} ({errors:?})");
    }
}

fn sci(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
    s.join(", ")
}

/// One run through the object-safe `Body::simulate` (what `quasiflex run` does), the total
/// motion's θ and tip deflection at every output.
fn simulate(
    body: &dyn quasiflex_runtime::Body,
    model: quasiflex_runtime::ModelKind,
    scheme: quasiflex_runtime::Scheme,
    scene: &Scene,
    t_out: &[f64],
) -> Vec<(f64, f64)> {
    let info = body.info();
    let (y, x) = body.initial_state(&scene.initial, &[], &[]);
    let mut out = Vec::new();
    body.simulate(
        quasiflex_runtime::Run {
            model,
            scheme,
            loads: scene.load_set(info.loads),
            y: &y,
            x: &x,
            t_out,
            prescribed: Default::default(),
            validity: Default::default(),
        },
        &mut |o: &quasiflex_runtime::Observation<'_>| {
            out.push((o.y[2], info.tip_deflection(o.y)));
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    out
}

fn max_diff(a: &[(f64, f64)], b: &[(f64, f64)]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0, 0.0), |(t, d), (p, q)| {
        (
            f64::max(t, (p.0 - q.0).abs()),
            f64::max(d, (p.1 - q.1).abs()),
        )
    })
}

/// The perturbation model with an implicit spec runs split: `trapezoidal` is the split
/// trapezoid bit for bit, `generalized_alpha` at ρ∞ = 1 is it to round-off, and at ρ∞ = 0.8 it
/// converges at order 2 to Dormand–Prince on the same model (first second of the slew).
#[test]
fn perturbation_model_runs_the_implicit_specs_split() {
    use quasiflex_runtime::{IntegratorSpec, ModelKind, Scheme};
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml")).unwrap();
    let scene = Scene::from_toml_str(&text, "scenes/slew.toml").unwrap();
    let body = quasiflex_bodies::planar_beam::PlanarBeam;
    let t_out: Vec<f64> = (1..=100).map(|i| 0.01 * i as f64).collect();
    let run = |scheme| simulate(&body, ModelKind::Perturbation, scheme, &scene, &t_out);
    let h = 2e-3;
    let split = run(Scheme::Split { h });
    assert_eq!(
        run(Scheme::Spec(IntegratorSpec::Trapezoidal { step: h })),
        split
    );
    let alpha1 = run(Scheme::Spec(IntegratorSpec::GeneralizedAlpha {
        step: h,
        rho_inf: 1.0,
    }));
    let (dt, dd) = max_diff(&alpha1, &split);
    assert!(
        dt < 1e-13 && dd < 1e-15,
        "ρ∞ = 1 vs the trapezoid: {dt:e} rad, {dd:e} m"
    );

    let reference = run(Scheme::Spec(IntegratorSpec::Dopri5 {
        rtol: 1e-12,
        atol: 1e-15,
        h_max: None,
        max_steps: None,
    }));
    // Steps at which the highest mode (805 rad/s) is resolved, h ω₄ ≤ 0.2: at coarser ones
    // the tip error is that of unresolved modes, not yet in the h² regime (measured flat at
    // 4.6e-9 m over h = 4e-3 … 1e-3 s, as for the split trapezoid, and of order 1.5 from
    // 5e-4 to 2.5e-4).
    let errors: Vec<f64> = [2.5e-4, 1.25e-4, 6.25e-5]
        .iter()
        .map(|&h| {
            let r = run(Scheme::Spec(IntegratorSpec::GeneralizedAlpha {
                step: h,
                rho_inf: 0.8,
            }));
            max_diff(&r, &reference).1
        })
        .collect();
    eprintln!(
        "split generalized-α 0.8, tip errors at h = 2.5e-4, 1.25e-4, 6.25e-5 s: {}",
        sci(&errors)
    );
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 2.0).abs() < 0.3, "order {order} ({errors:?})");
    }
}

/// The full model with an implicit spec through `Body::simulate` is the integrator on the
/// generated `FullOde`, bit for bit.
#[test]
fn full_model_runs_the_implicit_specs_through_simulate() {
    use quasiflex_runtime::{IntegratorSpec, ModelKind, Scheme};
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml")).unwrap();
    let scene = Scene::from_toml_str(&text, "scenes/slew.toml").unwrap();
    let body = quasiflex_bodies::planar_beam::PlanarBeam;
    let t_out: Vec<f64> = (1..=50).map(|i| 0.02 * i as f64).collect();
    let spec = IntegratorSpec::GeneralizedAlpha {
        step: 5e-3,
        rho_inf: 0.5,
    };
    let got = simulate(&body, ModelKind::Full, Scheme::Spec(spec), &scene, &t_out);
    let mut ode =
        FullOde::<_, LoadSet, 7, 7, 14>::new(body, scene.load_set(&["torque", "push"]), None)
            .unwrap();
    let mut want = Vec::new();
    GeneralizedAlpha::new(5e-3, 0.5)
        .integrate(&mut ode, 0.0, SVector::zeros(), &t_out, |_, z| {
            let tip: f64 = quasiflex_bodies::planar_beam::PHI_TIP
                .iter()
                .zip(z.iter().skip(3))
                .map(|(p, q)| p * q)
                .sum();
            want.push((z[2], tip));
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(got.len(), want.len());
    let (dt, dd) = max_diff(&got, &want);
    assert!(dt == 0.0 && dd < 1e-18, "{dt:e} {dd:e}");
}

/// The rigid model has no generated Jacobian of its own (the zero-order ODE): the implicit
/// schemes fall back to central differences and still converge at order 2 (slew, 2 s).
#[test]
fn rigid_model_runs_the_implicit_specs_on_differences() {
    use quasiflex_runtime::{IntegratorSpec, ModelKind, Scheme};
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml")).unwrap();
    let scene = Scene::from_toml_str(&text, "scenes/slew.toml").unwrap();
    let body = quasiflex_bodies::planar_beam::PlanarBeam;
    let t_out: Vec<f64> = (1..=20).map(|i| 0.1 * i as f64).collect();
    let run = |scheme| simulate(&body, ModelKind::Rigid, scheme, &scene, &t_out);
    let reference = run(Scheme::Spec(IntegratorSpec::Dopri5 {
        rtol: 1e-12,
        atol: 1e-15,
        h_max: None,
        max_steps: None,
    }));
    let errors: Vec<f64> = [2e-2, 1e-2, 5e-3]
        .iter()
        .map(|&h| {
            max_diff(
                &run(Scheme::Spec(IntegratorSpec::Trapezoidal { step: h })),
                &reference,
            )
            .0
        })
        .collect();
    eprintln!(
        "rigid slew, trapezoidal θ errors at h = 2e-2, 1e-2, 5e-3 s: {}",
        sci(&errors)
    );
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 2.0).abs() < 0.3, "order {order} ({errors:?})");
    }
}
