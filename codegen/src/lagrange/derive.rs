//! The derivation of a planar body's equations, stage by stage: point symbols and body
//! constants, the quasi-coordinate and inertial forms, each form's zero/first-order split, the
//! energies in ε and the momenta, factoring for emission, the build-time solves and the full
//! model's Jacobian.

use super::consts::{Consts, PointSyms, Source};
use super::energy::{expand_energies, momentum};
use super::form::{build_form, first_order_part};
use super::inertial::inertial_form;
use super::jacobian::full_jacobian;
use super::quasi::quasi_form;
use super::rigid::RigidMotion;
use super::solve::{first_order_accel, perturbation_rates, schur_solve};
use super::spatial::{SpatialPointSyms, spatial_quasi_form};
use super::{Form, PlanarModel, SpatialModel, ids};
use crate::body::{BodyIntegrals, SpatialIntegrals};
use crate::expr::{Arena, Sym};

/// Derives every equation of a planar body from its integrals.
pub fn derive_planar(
    body: &BodyIntegrals,
    load_names_in_order: &[String],
) -> Result<PlanarModel, String> {
    let n = body.n_modes;
    let mut a = Arena::new();
    let mut c = Consts::new(Source::Planar(body));
    let g = match body.foreshortening {
        Some(_) => {
            let mut g = Vec::with_capacity(n * n);
            for i in 0..n {
                for j in 0..n {
                    g.push(a.symbol(&format!("g_{}_{}", i.min(j), i.max(j))));
                }
            }
            g
        }
        None => Vec::new(),
    };
    let pts = PointSyms {
        x: a.symbol("X"),
        phi: (0..n).map(|i| a.symbol(&format!("phi_{i}"))).collect(),
        g,
    };
    let xp = a.sym(pts.x);
    let phis = ids(&mut a, &pts.phi);

    // Loads: one magnitude symbol each.
    let load_syms: Vec<Sym> = load_names_in_order
        .iter()
        .map(|l| a.symbol(&format!("u_{l}")))
        .collect();

    let quasi_eqs = quasi_form(&mut a, &mut c, &pts, body, &load_syms, xp, &phis)?;
    let inertial_eqs = inertial_form(&mut a, &mut c, &pts, body, &load_syms, &quasi_eqs)?;
    let (t_quasi, potential) = (quasi_eqs.t, quasi_eqs.potential);
    let quasi = build_form(
        &mut a,
        RigidMotion::Planar,
        quasi_eqs.syms.clone(),
        quasi_eqs.rows.clone(),
        quasi_eqs.kin.clone(),
        t_quasi,
    );
    let inertial = build_form(
        &mut a,
        RigidMotion::Planar,
        inertial_eqs.syms,
        inertial_eqs.rows,
        inertial_eqs.kin,
        inertial_eqs.t,
    );

    // ---------------- energies in ε and momenta
    let energies = expand_energies(&mut a, RigidMotion::Planar, &quasi, t_quasi, potential);
    let momentum = momentum(&mut a, &mut c, &pts, &quasi_eqs)?;

    // What is emitted is factored (grouped sums, fewer multiplications); the residual rows
    // stay expanded, one monomial per term, for `expand` and the checks.
    let mut quasi = quasi;
    let mut inertial = inertial;
    for form in [&mut quasi, &mut inertial] {
        factor_for_emission(&mut a, form);
    }

    let schur = schur_solve(&mut a, &c.list, &quasi, n);
    let momentum_1 = momentum.map(|m| first_order_part(&mut a, RigidMotion::Planar, &quasi, m));
    quasi.first.accel = first_order_accel(&mut a, &c.list, &quasi);
    let perturbation_rates = perturbation_rates(&mut a, &c.list, &quasi);
    let full_jacobian = full_jacobian(&mut a, &quasi);

    Ok(PlanarModel {
        arena: a,
        name: body.name.clone(),
        n_modes: n,
        load_names: load_names_in_order.to_vec(),
        load_syms,
        consts: c.list,
        inertial,
        quasi,
        potential,
        energies,
        momentum,
        momentum_1,
        schur,
        perturbation_rates,
        full_jacobian,
    })
}

/// Derives every equation of a spatial body from its integrals: the same stages as the
/// plane's (Hamel's rows in vector form, the zero/first-order split by the expansion of
/// [`super::form`], the build-time solves, the Jacobian), with the quaternion attitude.
pub fn derive_spatial(
    body: &SpatialIntegrals,
    load_names_in_order: &[String],
) -> Result<SpatialModel, String> {
    let n = body.n_modes;
    let mut a = Arena::new();
    let mut c = Consts::new(Source::Spatial(body));
    let pts = SpatialPointSyms::new(&mut a, n);
    let load_syms: Vec<Sym> = load_names_in_order
        .iter()
        .map(|l| a.symbol(&format!("u_{l}")))
        .collect();
    let eqs = spatial_quasi_form(&mut a, &mut c, &pts, body, &load_syms)?;
    let motion = RigidMotion::Spatial;
    let mut quasi = build_form(&mut a, motion, eqs.syms.clone(), eqs.rows, eqs.kin, eqs.t);
    let energies = expand_energies(&mut a, motion, &quasi, eqs.t, eqs.potential);
    factor_for_emission(&mut a, &mut quasi);
    let momentum_1 = eqs
        .momentum
        .iter()
        .map(|&m| first_order_part(&mut a, motion, &quasi, m))
        .collect();
    quasi.first.accel = first_order_accel(&mut a, &c.list, &quasi);
    let perturbation_rates = perturbation_rates(&mut a, &c.list, &quasi);
    let full_jacobian = full_jacobian(&mut a, &quasi);
    Ok(SpatialModel {
        arena: a,
        name: body.name.clone(),
        n_modes: n,
        load_names: load_names_in_order.to_vec(),
        load_syms,
        consts: c.list,
        quasi,
        potential: eqs.potential,
        energies,
        momentum: eqs.momentum,
        momentum_1,
        perturbation_rates,
        full_jacobian,
    })
}

/// Factors what a form emits (grouped sums, fewer multiplications); its residual rows stay
/// expanded, one monomial per term, for `expand` and the checks.
fn factor_for_emission(a: &mut Arena, form: &mut Form) {
    for v in [
        &mut form.mass,
        &mut form.forcing,
        &mut form.zero.forcing,
        &mut form.zero.elastic_load,
        &mut form.first.damping,
        &mut form.first.stiffness,
        &mut form.first.forcing,
    ] {
        for e in v.iter_mut() {
            *e = a.factor(*e);
        }
    }
}
