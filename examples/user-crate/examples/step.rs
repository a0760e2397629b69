//! The arm under a sampled controller, stepped by hand: the runtime's [`Solver`] as a user's
//! own loop drives it. A PD law on the hub angle, `τ = kp (θ_ref − θ) − kd ω`, limited to
//! ±0.8 N m, is sampled at 100 Hz and held between samples (a zero-order hold): at each sample
//! the loop reads the state, sets the held torque, restarts the integrator (the right-hand
//! side jumps) and advances to the next sample, which Dormand–Prince lands on exactly because
//! it is the stop time.
//!
//! Checked as it runs (CI runs it): the arm settles at the reference, and the change of energy
//! equals the work of the held torques, `Σ τ_k (Δθ + φ'(0)·Δq)` over the samples, to the
//! integrator's tolerance (7.9e-8 of the work at rtol 1e-12; 6.5e-6 at rtol 1e-10, so the gap
//! is the integration's and converges away).
//!
//! `cargo run --release --example step` (in `examples/user-crate`).

use quasiflex_runtime::{Dopri5, Integrator, Loads, Solver};

quasiflex_runtime::include_bodies!();

/// The motor torque, held between samples.
struct Held(f64);

impl Loads for Held {
    fn len(&self) -> usize {
        1
    }
    fn eval_into(&self, _t: f64, u: &mut [f64]) {
        u[0] = self.0;
    }
}

fn main() {
    use arm::{DPHI_AT_MOTOR, N_MODES, NQ};
    let (theta_ref, kp, kd, limit) = (0.5, 5.6, 3.9, 0.8);
    let (sample, duration): (f64, f64) = (0.01, 8.0);
    let ode = arm::FullOde::new(arm::Arm, Held(0.0), Some(arm::LOAD_NAMES.len()))
        .expect("one load, the motor");
    // At rest, undeformed: z = [Rx, Ry, θ, q; Vx, Vy, ω, p].
    let z0 = quasiflex_runtime::nalgebra::SVector::<f64, { 2 * NQ }>::zeros();
    let mut solver = Dopri5::new(1e-12, 1e-14)
        .solver(ode, 0.0, z0, 0.0)
        .expect("valid settings");
    let energy0 = solver.system().energy(solver.state());
    let (mut work, mut peak_tip) = (0.0, 0.0_f64);
    let samples = (duration / sample).round() as usize;
    for k in 1..=samples {
        let z = *solver.state();
        let (theta, omega) = (z[2], z[NQ + 2]);
        let torque = (kp * (theta_ref - theta) - kd * omega).clamp(-limit, limit);
        solver.system_mut().loads.0 = torque;
        solver.restart();
        let t = k as f64 * sample;
        solver.set_stop_time(t).expect("after now");
        let z1 = solver.advance_to(t).unwrap_or_else(|e| panic!("{e}"));
        // The torque's work over the sample: the hub section turns by Δθ + φ'(0)·Δq.
        let turn = (z1[2] - theta)
            + (0..N_MODES)
                .map(|i| DPHI_AT_MOTOR[i] * (z1[3 + i] - z[3 + i]))
                .sum::<f64>();
        work += torque * turn;
        peak_tip = peak_tip.max(arm::INFO.tip_deflection(z1.as_slice()).abs());
    }
    let z = *solver.state();
    let energy = solver.system().energy(&z);
    let balance = (energy - energy0 - work).abs() / work.abs();
    let stats = solver.stats();
    println!(
        "t = {:.2} s: theta = {:.6} rad (reference {theta_ref}), omega = {:.2e} rad/s, \
         peak tip deflection = {peak_tip:.3e} m, energy change - work = {balance:.1e} of the \
         work, {} steps ({} rejected), {} samples",
        solver.time(),
        z[2],
        z[NQ + 2],
        stats.steps,
        stats.rejected,
        samples
    );
    assert_eq!(solver.time(), duration, "the last sample is landed on");
    assert!((z[2] - theta_ref).abs() < 1e-3, "settled at the reference");
    assert!(balance < 1e-6, "the energy balance closes");
}
