//! The generated runtime glue of the shipped bodies: the registry, the split and
//! reconstruction of theory §4.6, the two coordinate forms' energy and momentum, and the
//! tabulated mode shapes against the generator's own quadrature points.

use nalgebra::SVector;
use quasiflex_bodies::REGISTRY;
use quasiflex_bodies::planar_beam_end::{PlanarBeamEnd, PlanarBeamEndInertial};
use quasiflex_runtime::{Body, FullModel, Reconstruct};

#[test]
fn registry_round_trips_and_variants_are_ordered() {
    for name in REGISTRY.names() {
        assert_eq!(REGISTRY.get(name).unwrap().info().name, name);
    }
    assert!(REGISTRY.get("nope").is_none());
    let modes: Vec<usize> = REGISTRY
        .variants("planar_beam")
        .iter()
        .map(|b| b.info().n_modes)
        .collect();
    // The variants, then the reference (`reference: modes = 32;`, the full model alone).
    assert_eq!(modes, [1, 2, 4, 8, 16, 32]);
}

#[test]
fn length_is_the_beam_length() {
    // ℓ = √(12 I_c / m) is a uniform beam's length, whatever the frame's origin: the planar
    // beams are 2 m, the spin-up beam 10 m (bodies with a hub or in space have other ℓ).
    for b in REGISTRY.bodies() {
        let want = match b.info().base {
            "spin_arm" => 10.0,
            "planar_beam" | "planar_beam_end" => 2.0,
            _ => continue,
        };
        assert!((b.info().length - want).abs() < 1e-12, "{}", b.info().name);
    }
}

#[test]
fn split_then_reconstruct_is_identity() {
    let y = SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64 + 0.3);
    let x = SVector::<f64, 7>::from_fn(|i, _| -0.2 * i as f64 + 1.0);
    let (mut y0, mut x0) = (SVector::zeros(), SVector::zeros());
    let (mut y1, mut x1) = (SVector::zeros(), SVector::zeros());
    let b = PlanarBeamEnd;
    b.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
    assert_eq!(y1.fixed_rows::<3>(0).norm(), 0.0);
    assert_eq!(x1.fixed_rows::<3>(0).norm(), 0.0);
    let (mut yr, mut xr) = (SVector::zeros(), SVector::zeros());
    b.reconstruct(&y0, &x0, &y1, &x1, &mut yr, &mut xr);
    assert_eq!((yr, xr), (y, x));
}

#[test]
fn inertial_energy_and_momentum_match_quasi() {
    // Same physical state in both coordinate sets: V = Cᵀ Ṙ.
    let y = SVector::<f64, 7>::from_column_slice(&[0.3, -0.2, 0.7, 0.01, -0.02, 0.005, 0.001]);
    let xq = SVector::<f64, 7>::from_column_slice(&[0.4, -0.1, 1.3, 0.2, -0.1, 0.3, 0.05]);
    let (s, c) = y[2].sin_cos();
    let mut xi = xq;
    xi[0] = c * xq[0] - s * xq[1];
    xi[1] = s * xq[0] + c * xq[1];
    let (eq, ei) = (
        FullModel::energy(&PlanarBeamEnd, &y, &xq),
        FullModel::energy(&PlanarBeamEndInertial, &y, &xi),
    );
    assert!((eq - ei).abs() < 1e-12 * eq.abs(), "{eq} {ei}");
    assert_eq!(eq, PlanarBeamEnd.state_energy(y.as_slice(), xq.as_slice()));
    let (mq, mi) = (
        FullModel::momentum(&PlanarBeamEnd, &y, &xq),
        FullModel::momentum(&PlanarBeamEndInertial, &y, &xi),
    );
    for k in 0..3 {
        assert!((mq.linear[k] - mi.linear[k]).abs() < 1e-12);
        assert!((mq.angular[k] - mi.angular[k]).abs() < 1e-12);
    }
}

/// The tabulated shapes are the φ the generator integrated: at the tip they are `PHI_TIP`,
/// and interpolating the table's end-origin polynomial modes (ξ², …, ξ⁵, exact under a
/// quintic fit) reproduces φ at the mid-span station.
#[test]
fn mode_shapes_end_at_the_tip_values() {
    for b in REGISTRY.bodies() {
        let info = b.info();
        let n = info.n_modes;
        if info.motion == quasiflex_runtime::MotionKind::Spatial {
            // One block of stations per appendage and axis; the tip is the first block's end.
            let k = quasiflex_codegen::glue::STATIONS - 1;
            assert_eq!(
                &info.mode_shapes[k * n..(k + 1) * n],
                info.tip_modes,
                "{}",
                info.name
            );
            continue;
        }
        let last = &info.mode_shapes[(info.stations.len() - 1) * n..];
        for (a, t) in last.iter().zip(info.tip_modes) {
            assert!(
                (a - t).abs() <= 1e-12 * t.abs().max(1.0),
                "{}: {a} vs {t}",
                info.name
            );
        }
        let y: Vec<f64> = (0..3 + n).map(|k| if k >= 3 { 1.0 } else { 0.0 }).collect();
        let tip: f64 = info.tip_modes.iter().sum();
        assert_eq!(info.tip_deflection(&y), tip);
        assert_eq!(
            *info.deflection(&y).last().unwrap(),
            last.iter().sum::<f64>()
        );
    }
    // End origin, polynomial modes φ_i = ξ^(i+2) (not normalised): exact values.
    let info = REGISTRY.get("planar_beam_end").unwrap().info();
    let mid = info.stations.len() / 2;
    assert!((info.stations[mid] - 1.0).abs() < 1e-15);
    for i in 0..4 {
        let want = 0.5f64.powi(i as i32 + 2);
        assert!((info.mode_shapes[mid * 4 + i] - want).abs() < 1e-14);
    }
}
