//! The witness against closed forms, conservation, convergence and the benchmark.
use super::*;

fn kane_beam(elements: usize) -> Beam {
    SpinUp::kane_1987(6.0).beam(elements)
}

/// Clamped-free first mode of Euler–Bernoulli, `x ∈ [0, L]`: deflection and slope.
fn mode1(x: f64, l: f64) -> (f64, f64) {
    let b = 1.875_104_068_711_961 / l;
    let sig = 0.734_095_513_758_102;
    let z = b * x;
    (
        z.cosh() - z.cos() - sig * (z.sinh() - z.sin()),
        b * (z.sinh() + z.sin() - sig * (z.cosh() - z.cos())),
    )
}

/// Beam dofs with a first-mode deflection of tip amplitude `amp` (m), placed without
/// stretching the chords (a purely transverse offset would strain them by slope²/2 and
/// start a violent axial vibration): chord i rises by the mode's increment, keeps length
/// l0; nodal rotations are the mode's slope angles.
fn deflected(beam: &Beam, amp: f64) -> DVector<f64> {
    let mut d = DVector::zeros(beam.dofs());
    let (l0, scale) = (beam.le(), amp / mode1(beam.length, beam.length).0);
    let (mut x, mut y, mut w_prev) = (0.0, 0.0, 0.0);
    for i in 1..=beam.elements {
        let (w, s) = mode1(i as f64 * l0, beam.length);
        let dy = scale * (w - w_prev);
        x += (l0 * l0 - dy * dy).sqrt();
        y += dy;
        w_prev = w;
        d[3 * (i - 1)] = x;
        d[3 * (i - 1) + 1] = y;
        d[3 * (i - 1) + 2] = (scale * s).atan();
    }
    d
}

/// Mean angular frequency (rad/s) from the upward and downward zero crossings of a
/// sampled signal (linear interpolation between samples).
fn crossing_frequency(t: &[f64], y: &[f64]) -> f64 {
    let mut cross = Vec::new();
    for i in 1..y.len() {
        if (y[i - 1] < 0.0) != (y[i] < 0.0) {
            let f = y[i - 1] / (y[i - 1] - y[i]);
            cross.push(t[i - 1] + f * (t[i] - t[i - 1]));
        }
    }
    assert!(cross.len() >= 4, "too few crossings: {}", cross.len());
    let k = (cross.len() - 1) as f64;
    PI * k / (cross[cross.len() - 1] - cross[0])
}

/// Rotating-frame tip deflection history at constant spin `omega` from a rigidly
/// rotating, slightly deflected start.
fn spinning_tip(beam: &Beam, omega: f64, amp: f64, dt: f64, t_end: f64) -> (Vec<f64>, Vec<f64>) {
    let d0 = deflected(beam, amp);
    let mut v0 = DVector::zeros(beam.dofs());
    for i in 0..beam.elements {
        v0[3 * i] = -omega * d0[3 * i + 1];
        v0[3 * i + 1] = omega * d0[3 * i];
        v0[3 * i + 2] = omega;
    }
    let (mut ts, mut ys) = (Vec::new(), Vec::new());
    integrate(beam, &|t| omega * t, d0, v0, dt, t_end, 1.0, &mut |s| {
        ts.push(s.t);
        ys.push(beam.tip_in_hub_frame(&s.d, s.theta).1);
    })
    .unwrap();
    (ts, ys)
}

#[test]
fn tangent_is_the_jacobian_of_the_force() {
    let beam = kane_beam(4);
    let mut d = deflected(&beam, 2.0);
    for (i, v) in d.iter_mut().enumerate() {
        *v += 0.01 * ((i as f64) * 1.3).sin();
    }
    let theta = 7.3; // more than a turn: the wrapping must not matter
    let (f, k) = beam.internal(&d, theta, true);
    let k = k.unwrap();
    let h = 1e-7;
    for j in 0..beam.dofs() {
        let mut dp = d.clone();
        dp[j] += h;
        let mut dm = d.clone();
        dm[j] -= h;
        let col =
            (beam.internal(&dp, theta, false).0 - beam.internal(&dm, theta, false).0) / (2.0 * h);
        let err = (col - k.column(j)).amax();
        assert!(err < 1e-5 * k.amax(), "column {j}: {err:e}");
    }
    // The force is the gradient of the strain energy.
    for j in 0..beam.dofs() {
        let mut dp = d.clone();
        dp[j] += h;
        let mut dm = d.clone();
        dm[j] -= h;
        let g = (beam.strain_energy(&dp, theta) - beam.strain_energy(&dm, theta)) / (2.0 * h);
        assert!((g - f[j]).abs() < 1e-5 * f.amax(), "dof {j}");
    }
}

#[test]
fn rigid_rotation_is_strain_free() {
    let beam = kane_beam(5);
    let th = 40.0_f64; // many turns
    let mut d = DVector::zeros(beam.dofs());
    for i in 1..=beam.elements {
        let x = i as f64 * beam.le();
        d[3 * (i - 1)] = x * th.cos();
        d[3 * (i - 1) + 1] = x * th.sin();
        d[3 * (i - 1) + 2] = th;
    }
    let (f, _) = beam.internal(&d, th, false);
    assert!(f.amax() < 1e-6, "{}", f.amax());
    assert!(beam.strain_energy(&d, th) < 1e-12);
}

#[test]
fn hub_law_is_smooth_at_t_s() {
    let s = SpinUp::kane_1987(6.0);
    let (a, b) = (s.hub(s.t_s - 1e-9), s.hub(s.t_s));
    assert!((a.0 - b.0).abs() < 1e-7 && (a.1 - b.1).abs() < 1e-7 && (a.2 - b.2).abs() < 1e-7);
    assert!((b.0 - 45.0).abs() < 1e-12 && b.1 == 6.0 && b.2 == 0.0);
    // θ̇ and θ̈ are the derivatives of θ (central differences).
    for &t in &[1.0, 7.5, 14.0, 17.0] {
        let h = 1e-5;
        let (p, m) = (s.hub(t + h), s.hub(t - h));
        let c = s.hub(t);
        assert!(((p.0 - m.0) / (2.0 * h) - c.1).abs() < 1e-6);
        assert!(((p.1 - m.1) / (2.0 * h) - c.2).abs() < 1e-6);
    }
}

/// Non-rotating cantilever, first-mode start of 1 mm at the tip, 10 elements,
/// dt = 0.01 s over 20 s (≈ 12 periods): the zero-crossing frequency against
/// `1.8751² √(EI/(ρA L⁴)) = 3.7977 rad/s`. Measured −0.10 % (the mass discretisation;
/// average acceleration adds a period elongation of only (ω dt)²/12 ≈ 1e-4).
#[test]
fn first_frequency_matches_euler_bernoulli() {
    let beam = kane_beam(10);
    let w0 =
        1.875_104_068_711_961_f64.powi(2) * (beam.ei / (beam.rho_a * beam.length.powi(4))).sqrt();
    let (ts, ys) = spinning_tip(&beam, 0.0, 1e-3, 0.01, 20.0);
    let rel = crossing_frequency(&ts, &ys) / w0 - 1.0;
    println!("ω0: closed form {w0}, measured relative error {rel:e}");
    assert!(rel.abs() < 2e-3, "relative error {rel:e}");
}

/// Small vibration about steady spin Ω (rigidly rotating start, 1 mm first-mode offset,
/// 10 elements, dt = 0.005 s, 20 s), frequency in the hub frame. In the plane of rotation
/// the centrifugal softening −Ω²M partly cancels the tension stiffening, so Southwell's
/// cantilever coefficient 1.193 (hub radius 0) becomes 0.193: `ω² ≈ ω0² + 0.193 Ω²`
/// (theory §6.1, "(k − 1)Ω² in-plane"; the 1.193 applies to out-of-plane bending).
/// Measured: Ω = 2: 3.8915 rad/s vs Southwell 3.8980 (−0.17 %); Ω = 4: 4.1440 vs 4.1846
/// (−0.97 %; Southwell is a Rayleigh upper estimate whose error grows with Ω). Without
/// tension stiffening, `ω² = ω0² − Ω²` would diverge at Ω = ω0 = 3.80.
#[test]
fn centrifugal_stiffening_follows_southwell_in_plane() {
    let beam = kane_beam(10);
    let w0 =
        1.875_104_068_711_961_f64.powi(2) * (beam.ei / (beam.rho_a * beam.length.powi(4))).sqrt();
    for (om, tol) in [(2.0, 5e-3), (4.0, 1.5e-2)] {
        let (ts, ys) = spinning_tip(&beam, om, 1e-3, 0.005, 20.0);
        let w = crossing_frequency(&ts, &ys);
        let southwell = (w0 * w0 + 0.193 * om * om).sqrt();
        let rel = w / southwell - 1.0;
        println!("Ω = {om}: ω = {w}, Southwell in-plane {southwell}, relative {rel:e}");
        assert!(rel.abs() < tol, "Ω = {om}: ω = {w}, Southwell {southwell}");
        assert!(w > w0, "Ω = {om}: no stiffening, ω = {w}");
    }
}

/// Total energy (kinetic + strain, J) every step of a free vibration with the hub held
/// fixed from a first-mode start of tip amplitude `amp` (m), 8 elements, dt = 0.01 s;
/// `None` if Newton fails.
fn free_energy(amp: f64, rho_inf: f64, t_end: f64) -> Result<Vec<f64>, FeError> {
    let beam = kane_beam(8);
    let m = beam.mass();
    let mut energy = Vec::new();
    integrate(
        &beam,
        &|_| 0.0,
        deflected(&beam, amp),
        DVector::zeros(beam.dofs()),
        0.01,
        t_end,
        rho_inf,
        &mut |s| energy.push(0.5 * s.v.dot(&(&m * &s.v)) + beam.strain_energy(&s.d, 0.0)),
    )?;
    Ok(energy)
}

fn max_drift(e: &[f64]) -> f64 {
    e.iter().map(|x| (x / e[0] - 1.0).abs()).fold(0.0, f64::max)
}

/// Hub held fixed, 40 s ≈ 24 periods. Average acceleration (ρ∞ = 1) from a 0.1 m tip
/// deflection conserves the total energy to 1.1e-7 (measured). ρ∞ = 0.9 from a 1 m
/// deflection (slope 0.14 rad, visibly nonlinear) loses 1.8 % (measured): the energy the
/// geometric nonlinearity pumps into the unresolved axial modes, which ρ∞ < 1 damps.
#[test]
fn energy_is_conserved_with_the_hub_fixed() {
    let e = free_energy(0.1, 1.0, 40.0).unwrap();
    let e9 = free_energy(1.0, 0.9, 40.0).unwrap();
    let (d, d9) = (max_drift(&e), max_drift(&e9));
    println!(
        "energy: ρ∞ = 1: E0 = {} J drift {d:e}; ρ∞ = 0.9: E0 = {} J drift {d9:e}",
        e[0], e9[0]
    );
    assert!(e[0] > 0.1 && d < 1e-4, "E0 = {}, drift {d:e}", e[0]);
    assert!(e9[0] > 10.0 && d9 < 2.5e-2, "E0 = {}, drift {d9:e}", e9[0]);
    assert!(e9.last().unwrap() < &e9[0]);
}

/// Average acceleration is not unconditionally stable on this nonlinear stiff system:
/// from a 1 m deflection the energy stays within 1e-5 for 4 s, then the unresolved axial
/// modes (ω dt ≈ 10²) blow up and Newton fails (Crisfield & Shi 1994 describe the same
/// for co-rotational beams). This is why the benchmark runs use ρ∞ < 1.
#[test]
fn average_acceleration_blows_up_at_large_amplitude() {
    match free_energy(1.0, 1.0, 10.0) {
        Err(FeError::NewtonFailed { t, .. }) => {
            println!("ρ∞ = 1, 1 m: Newton failed at t = {t}");
            assert!(t > 2.0 && t < 10.0, "t = {t}");
        }
        other => panic!(
            "expected a Newton failure, got {:?}",
            other.map(|e| max_drift(&e))
        ),
    }
}

fn max_diff(a: &[Sample], b: &[Sample]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            assert!((x.t - y.t).abs() < 1e-9);
            (x.tip_deflection - y.tip_deflection).abs()
        })
        .fold(0.0, f64::max)
}

/// Spin-up at Ω_s = 6 rad/s to 20 s, tip deflection sampled every 0.1 s, ρ∞ = 0.9:
/// the largest difference over the run when halving dt (8 elements) and when doubling
/// the mesh (dt = 0.01 s). Measured: dt 0.02 → 0.01 → 0.005: 2.7 mm, 0.68 mm; mesh
/// 4 → 8 → 16: 12.4 mm, 3.1 mm (both ratios 4.0: second order in dt and in h), against a
/// lag of 0.576 m. Asserted: the differences shrink, and below 1 mm / 4 mm.
#[test]
fn spin_up_converges_in_dt_and_mesh() {
    let s = SpinUp::kane_1987(6.0);
    let run = |n: usize, dt: f64| s.simulate(n, dt, 20.0, 0.1).unwrap();
    let (d1, d2, d3) = (run(8, 0.02), run(8, 0.01), run(8, 0.005));
    let (dt_a, dt_b) = (max_diff(&d1, &d2), max_diff(&d2, &d3));
    let (m1, m3) = (run(4, 0.01), run(16, 0.01));
    let (h_a, h_b) = (max_diff(&m1, &d2), max_diff(&d2, &m3));
    println!("dt: 0.02→0.01 {dt_a:e}, 0.01→0.005 {dt_b:e}; mesh: 4→8 {h_a:e}, 8→16 {h_b:e}");
    assert!(dt_b < dt_a && h_b < h_a);
    assert!(dt_b < 1e-3 && h_b < 4e-3);
}

/// The benchmark at Ω_s = 4, 6, 10 rad/s (10 elements, dt = 0.01 s, ρ∞ = 0.9; see
/// [`SpinUp::kane_1987`] for why not 1): bounded, lagging (negative) during spin-up,
/// back near zero with a small oscillation after T_s. The lag is checked against the
/// quasi-static estimate — the tip deflection of the cantilever under the peak
/// tangential inertia load `ρA θ̈max x`, `θ̈max = 2Ω_s/T_s`, i.e. `11 ρA θ̈max L⁴/(120 EI)`,
/// reduced by the in-plane Southwell stiffening at the rate Ω_s/2 reached at T_s/2:
/// 0.42/0.40 m (Ω_s = 4), 0.63/0.56 m (6), 1.05/0.87 m (10). Measured minima −0.401,
/// −0.576, −0.863 m near t = 6.5–7 s, post-T_s |y| ≤ 4–7 mm; at 32 elements, dt =
/// 0.0025 s: −0.4002, −0.5740, −0.8584 m (test `spin_up_table`). Published figures (Simo &
/// Vu-Quoc 1986, Kane et al. 1987: a lag of a few tenths of a metre at 6 rad/s, back
/// near zero after T_s) are consistent; their exact curves were not available here.
#[test]
fn spin_up_benchmark() {
    for (om, lo, hi) in [(4.0, -0.45, -0.35), (6.0, -0.65, -0.5), (10.0, -1.0, -0.75)] {
        let s = SpinUp::kane_1987(om);
        let out = s.simulate(10, 0.01, 20.0, 0.05).unwrap();
        let min = out
            .iter()
            .map(|s| s.tip_deflection)
            .fold(f64::INFINITY, f64::min);
        let max = out
            .iter()
            .map(|s| s.tip_deflection)
            .fold(f64::NEG_INFINITY, f64::max);
        let post = out
            .iter()
            .filter(|x| x.t >= s.t_s)
            .map(|s| s.tip_deflection.abs())
            .fold(0.0, f64::max);
        let w0sq = 1.875_104_068_711_961_f64.powi(4) * s.ei / (s.rho_a * s.length.powi(4));
        let qs = out
            .iter()
            .map(|x| {
                let (_, w, a) = s.hub(x.t);
                11.0 * s.rho_a * a * s.length.powi(5)
                    / (120.0 * s.ei)
                    / (1.0 + 0.193 * w * w / w0sq)
            })
            .fold(0.0, f64::max);
        println!("Ω_s = {om}: min {min}, max {max}, post-T_s max |y| {post}, estimate {qs}");
        assert!(min > lo && min < hi, "Ω_s = {om}: min {min}");
        assert!((min / -qs - 1.0).abs() < 0.05, "Ω_s = {om}: {min} vs −{qs}");
        assert!(max < 0.05 * -min, "Ω_s = {om}: overshoot {max}");
        assert!(post < 0.02 * -min, "Ω_s = {om}: post-T_s {post}");
        // Steady stretch of a spinning bar, ρA Ω² L³/(3 EA) (axial waves are fast, the
        // deflection small): 2.29e-4, 5.14e-4, 1.43e-3 m.
        let axial = out.last().unwrap().tip_axial;
        let bar = s.rho_a * om * om * s.length.powi(3) / (3.0 * s.ea);
        assert!(
            (axial / bar - 1.0).abs() < 0.02,
            "Ω_s = {om}: axial {axial} vs {bar}"
        );
    }
}

/// The report's table (not a check): minimum, its time and the largest |y| after T_s
/// for Ω_s = 4, 6, 10 at increasing resolution. Run with `--ignored --nocapture`.
#[test]
#[ignore]
fn spin_up_table() {
    for (n, dt) in [(10, 0.01), (16, 0.005), (32, 0.0025)] {
        for om in [4.0, 6.0, 10.0] {
            let s = SpinUp::kane_1987(om);
            let out = s.simulate(n, dt, 20.0, 0.01).unwrap();
            let min = out
                .iter()
                .min_by(|a, b| a.tip_deflection.total_cmp(&b.tip_deflection))
                .unwrap();
            let post = out
                .iter()
                .filter(|x| x.t >= s.t_s)
                .map(|x| x.tip_deflection.abs())
                .fold(0.0, f64::max);
            let axial = out.last().unwrap().tip_axial;
            println!(
                "n {n} dt {dt} Ω_s {om}: min {:.5} m at {:.2} s, post-T_s max |y| {:.5} m, axial(20 s) {:.3e} m",
                min.tip_deflection, min.t, post, axial
            );
        }
    }
}
