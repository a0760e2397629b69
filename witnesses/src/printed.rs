//! The seed's planar equations (17)–(23) transcribed literally, slips included, and a
//! term-by-term comparison with the correct forms of [`super::planar_beam`].
//!
//! Same signatures and key scheme as [`super::planar_beam`]. Differences from theory
//! (S4)–(S8) found in the printed text (correct form after the arrow):
//!
//! * (17) `+S_o sθ0 θ̈0` → `−S_o s0 θ̈0` (sign; theory §5.5 derives the minus).
//! * (18), (19): none.
//! * (20) `+2S_o cθ0 θ̇0 θ̇1` → `−2 S_o c0 θ̇0 θ̇1` (sign);
//!   `S_o(−cθ0 θ̇0 + …)θ1` → `−S_o c0 θ̈0 θ1` (θ̇0 printed for θ̈0; dimensionally wrong).
//! * (21) `−S_o sθ0 θ̈1` → `−S_o s0 θ̈0 θ1` (θ̈1 printed for θ̈0θ1; the printed equation has
//!   two θ̈1 terms); `+cθ0 S_o Φ̄ q̈` → `+c0 Φ̄ q̈` (extra factor S_o; dimensionally wrong).
//! * (22) `+S_o sθ0 R̈x1` → `−S_o s0 R̈x1` (sign).
//! * (23) right side has an extra `+Φ̄ᵀθ̈0` (no such term; `d_q` of 5.3 has only
//!   `−Φ̃ᵀθ̈0 + Φ̄ᵀs0 R̈x0 − Φ̄ᵀc0 R̈y0`).
//!
//! Every other printed term equals the theory term, including `M̄_o0`, `M̃_o0`, `Q̄`
//! (read as in theory §5.4).

use super::{Ctx, FirstOrder, PlanarBeamData, PlanarLoads, Term, ZeroOrder};
use std::collections::BTreeMap;

fn ctx0<'a>(data: &'a PlanarBeamData, z: &'a ZeroOrder, l: &'a PlanarLoads) -> Ctx<'a> {
    Ctx {
        data,
        z,
        f: None,
        l,
        row: None,
    }
}

fn ctx1<'a>(
    data: &'a PlanarBeamData,
    z: &'a ZeroOrder,
    f: &'a FirstOrder,
    l: &'a PlanarLoads,
) -> Ctx<'a> {
    Ctx {
        data,
        z,
        f: Some(f),
        l,
        row: None,
    }
}

/// Printed (17): `m R̈x0 + S_o sθ0 θ̈0 − S_o cθ0 θ̇0² = F_x0`.
pub fn eq17(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx0(data, z, l);
    vec![
        c.term(1.0, &["m", "ddRx0"]),
        c.term(1.0, &["S_o", "s0", "ddtheta0"]),
        c.term(-1.0, &["S_o", "c0", "dtheta0", "dtheta0"]),
        c.term(-1.0, &["F_x0"]),
    ]
}

/// Printed (18): `m R̈y0 + S_o cθ0 θ̈0 − S_o sθ0 θ̇0² = F_y0`.
pub fn eq18(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx0(data, z, l);
    vec![
        c.term(1.0, &["m", "ddRy0"]),
        c.term(1.0, &["S_o", "c0", "ddtheta0"]),
        c.term(-1.0, &["S_o", "s0", "dtheta0", "dtheta0"]),
        c.term(-1.0, &["F_y0"]),
    ]
}

/// Printed (19): `−S_o sθ0 R̈x0 + S_o cθ0 R̈y0 + I_o θ̈0 = M_o0`.
pub fn eq19(data: &PlanarBeamData, z: &ZeroOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx0(data, z, l);
    vec![
        c.term(-1.0, &["S_o", "s0", "ddRx0"]),
        c.term(1.0, &["S_o", "c0", "ddRy0"]),
        c.term(1.0, &["I_o", "ddtheta0"]),
        c.term(-1.0, &["M_o0"]),
    ]
}

/// Printed (20):
/// ```text
/// m R̈x1 − S_o sθ0 θ̈1 − sθ0 Φ̄q̈ + 2S_o cθ0 θ̇0 θ̇1 − 2cθ0 θ̇0 Φ̄q̇
/// + S_o(−cθ0 θ̇0 + sθ0 θ̇0²)θ1 + (θ̇0² sθ0 − θ̈0 cθ0)Φ̄q = F_x1
/// ```
pub fn eq20(data: &PlanarBeamData, z: &ZeroOrder, f: &FirstOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx1(data, z, f, l);
    vec![
        c.term(1.0, &["m", "ddRx1"]),
        c.term(-1.0, &["S_o", "s0", "ddtheta1"]),
        c.term(-1.0, &["s0", "Phi_bar*ddq"]),
        c.term(2.0, &["S_o", "c0", "dtheta0", "dtheta1"]),
        c.term(-2.0, &["c0", "dtheta0", "Phi_bar*dq"]),
        c.term(-1.0, &["S_o", "c0", "dtheta0", "theta1"]),
        c.term(1.0, &["S_o", "s0", "dtheta0", "dtheta0", "theta1"]),
        c.term(1.0, &["dtheta0", "dtheta0", "s0", "Phi_bar*q"]),
        c.term(-1.0, &["ddtheta0", "c0", "Phi_bar*q"]),
        c.term(-1.0, &["F_x1"]),
    ]
}

/// Printed (21):
/// ```text
/// m R̈y1 + S_o cθ0 θ̈1 − S_o sθ0 θ̈1 − 2S_o sθ0 θ̇0 θ̇1 − S_o cθ0 θ̇0² θ1
/// + cθ0 S_o Φ̄q̈ − 2θ̇0 sθ0 Φ̄q̇ − (θ̇0² cθ0 + θ̈0 sθ0)Φ̄q = F_y1
/// ```
pub fn eq21(data: &PlanarBeamData, z: &ZeroOrder, f: &FirstOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx1(data, z, f, l);
    vec![
        c.term(1.0, &["m", "ddRy1"]),
        c.term(1.0, &["S_o", "c0", "ddtheta1"]),
        c.term(-1.0, &["S_o", "s0", "ddtheta1"]),
        c.term(-2.0, &["S_o", "s0", "dtheta0", "dtheta1"]),
        c.term(-1.0, &["S_o", "c0", "dtheta0", "dtheta0", "theta1"]),
        c.term(1.0, &["c0", "S_o", "Phi_bar*ddq"]),
        c.term(-2.0, &["dtheta0", "s0", "Phi_bar*dq"]),
        c.term(-1.0, &["dtheta0", "dtheta0", "c0", "Phi_bar*q"]),
        c.term(-1.0, &["ddtheta0", "s0", "Phi_bar*q"]),
        c.term(-1.0, &["F_y1"]),
    ]
}

/// Printed (22):
/// ```text
/// S_o sθ0 R̈x1 + S_o cθ0 R̈y1 + I_o θ̈1 + Φ̃q̈
/// + [M̄_o0 − S_o(cθ0 R̈x0 + sθ0 R̈y0)]θ1 + [M̃_o0 − (cθ0 R̈x0 + sθ0 R̈y0)Φ̄]q = M_o1
/// ```
pub fn eq22(data: &PlanarBeamData, z: &ZeroOrder, f: &FirstOrder, l: &PlanarLoads) -> Vec<Term> {
    let c = ctx1(data, z, f, l);
    vec![
        c.term(1.0, &["S_o", "s0", "ddRx1"]),
        c.term(1.0, &["S_o", "c0", "ddRy1"]),
        c.term(1.0, &["I_o", "ddtheta1"]),
        c.term(1.0, &["Phi_tilde*ddq"]),
        c.term(1.0, &["Mbar_o0", "theta1"]),
        c.term(-1.0, &["S_o", "c0", "ddRx0", "theta1"]),
        c.term(-1.0, &["S_o", "s0", "ddRy0", "theta1"]),
        c.term(1.0, &["Mtilde_o0*q"]),
        c.term(-1.0, &["c0", "ddRx0", "Phi_bar*q"]),
        c.term(-1.0, &["s0", "ddRy0", "Phi_bar*q"]),
        c.term(-1.0, &["M_o1"]),
    ]
}

/// Printed (23), one row per mode (the extra `+Φ̄ᵀθ̈0` is on the printed right side):
/// ```text
/// −Φ̄ᵀsθ0 R̈x1 + Φ̄ᵀcθ0 R̈y1 + Φ̃ᵀθ̈1 + Mq̈
/// + (Q̄ − Φ̄ᵀcθ0 R̈x0 − Φ̄ᵀsθ0 R̈y0)θ1 + (K − θ̇0²M)q
/// = Q0 + Q1 − Φ̃ᵀθ̈0 + Φ̄ᵀθ̈0 + Φ̄ᵀsθ0 R̈x0 − Φ̄ᵀcθ0 R̈y0
/// ```
/// All terms moved left.
pub fn eq23(
    data: &PlanarBeamData,
    z: &ZeroOrder,
    f: &FirstOrder,
    l: &PlanarLoads,
) -> Vec<Vec<Term>> {
    (0..data.n())
        .map(|i| {
            let c = Ctx {
                row: Some(i),
                ..ctx1(data, z, f, l)
            };
            vec![
                c.term(-1.0, &["Phi_bar^T", "s0", "ddRx1"]),
                c.term(1.0, &["Phi_bar^T", "c0", "ddRy1"]),
                c.term(1.0, &["Phi_tilde^T", "ddtheta1"]),
                c.term(1.0, &["M*ddq"]),
                c.term(1.0, &["Qbar", "theta1"]),
                c.term(-1.0, &["Phi_bar^T", "c0", "ddRx0", "theta1"]),
                c.term(-1.0, &["Phi_bar^T", "s0", "ddRy0", "theta1"]),
                c.term(1.0, &["K*q"]),
                c.term(-1.0, &["dtheta0", "dtheta0", "M*q"]),
                c.term(-1.0, &["Q0"]),
                c.term(-1.0, &["Q1"]),
                c.term(1.0, &["Phi_tilde^T", "ddtheta0"]),
                c.term(-1.0, &["Phi_bar^T", "ddtheta0"]),
                c.term(-1.0, &["Phi_bar^T", "s0", "ddRx0"]),
                c.term(1.0, &["Phi_bar^T", "c0", "ddRy0"]),
            ]
        })
        .collect()
}

/// One difference between a correct (hand) equation and a printed one, matched by key.
#[derive(Clone, Debug, PartialEq)]
pub enum TermDiff {
    /// A correct term that the printed equation lacks.
    Missing { key: String, hand_value: f64 },
    /// A printed term with no correct counterpart.
    Extra { key: String, printed_value: f64 },
    /// Same key, opposite value.
    WrongSign {
        key: String,
        hand: f64,
        printed: f64,
    },
    /// Same key, another value (wrong numeric factor).
    WrongValue {
        key: String,
        hand: f64,
        printed: f64,
    },
}

impl TermDiff {
    /// `(kind, key)` — the structural content of the diff, for assertions.
    pub fn kind_key(&self) -> (&'static str, &str) {
        match self {
            TermDiff::Missing { key, .. } => ("Missing", key),
            TermDiff::Extra { key, .. } => ("Extra", key),
            TermDiff::WrongSign { key, .. } => ("WrongSign", key),
            TermDiff::WrongValue { key, .. } => ("WrongValue", key),
        }
    }
}

/// Terms merged by key (duplicate keys in one equation are summed), in first-seen order.
fn merged(terms: &[Term]) -> (Vec<String>, BTreeMap<String, f64>) {
    let mut order = Vec::new();
    let mut map = BTreeMap::new();
    for t in terms {
        if !map.contains_key(&t.key) {
            order.push(t.key.clone());
        }
        *map.entry(t.key.clone()).or_insert(0.0) += t.value;
    }
    (order, map)
}

/// Compare a correct equation with a printed one, matching terms by key.
///
/// Values `h`, `p` agree when `|h − p| ≤ tol·max(1, |h|, |p|)`; otherwise it is a
/// `WrongSign` if `|h + p|` is within the same bound, else a `WrongValue`. Output order:
/// hand terms in their order (Missing / WrongSign / WrongValue), then printed extras.
pub fn compare(hand: &[Term], printed: &[Term], tol: f64) -> Vec<TermDiff> {
    let (h_order, h) = merged(hand);
    let (p_order, p) = merged(printed);
    let mut out = Vec::new();
    for key in &h_order {
        let hv = h[key];
        match p.get(key) {
            None => out.push(TermDiff::Missing {
                key: key.clone(),
                hand_value: hv,
            }),
            Some(&pv) => {
                let bound = tol * 1f64.max(hv.abs()).max(pv.abs());
                if (hv - pv).abs() <= bound {
                } else if (hv + pv).abs() <= bound {
                    out.push(TermDiff::WrongSign {
                        key: key.clone(),
                        hand: hv,
                        printed: pv,
                    });
                } else {
                    out.push(TermDiff::WrongValue {
                        key: key.clone(),
                        hand: hv,
                        printed: pv,
                    });
                }
            }
        }
    }
    for key in &p_order {
        if !h.contains_key(key) {
            out.push(TermDiff::Extra {
                key: key.clone(),
                printed_value: p[key],
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::planar_beam as hand;
    use super::super::testutil::Rng;
    use super::*;

    fn random_case(seed: u64) -> (PlanarBeamData, ZeroOrder, FirstOrder, PlanarLoads) {
        let d = PlanarBeamData::theory_7_5();
        let mut r = Rng::new(seed);
        let z = ZeroOrder {
            theta: 3.0 * r.uniform(),
            dtheta: r.uniform(),
            ddtheta: r.uniform(),
            ddrx: r.uniform(),
            ddry: r.uniform(),
        };
        let f = FirstOrder {
            theta: r.uniform(),
            dtheta: r.uniform(),
            ddtheta: r.uniform(),
            ddrx: r.uniform(),
            ddry: r.uniform(),
            q: r.vec(3),
            dq: r.vec(3),
            ddq: r.vec(3),
        };
        let l = PlanarLoads {
            fx0: r.uniform(),
            fy0: r.uniform(),
            mo0: r.uniform(),
            q0: r.vec(3),
            fx1: r.uniform(),
            fy1: r.uniform(),
            mo1: r.uniform(),
            q1: r.vec(3),
            mbar_o0: r.uniform(),
            mtilde_o0: r.vec(3),
            qbar: r.vec(3),
        };
        (d, z, f, l)
    }

    fn kinds(diffs: &[TermDiff]) -> Vec<(&'static str, &str)> {
        diffs.iter().map(|d| d.kind_key()).collect()
    }

    #[test]
    fn printed_slips_are_exactly_the_documented_ones() {
        for seed in 1..20 {
            let (d, z, f, l) = random_case(seed);
            let tol = 1e-12;
            let c17 = compare(&hand::eq17(&d, &z, &l), &eq17(&d, &z, &l), tol);
            assert_eq!(kinds(&c17), [("WrongSign", "S_o*s0*ddtheta0")]);
            assert!(compare(&hand::eq18(&d, &z, &l), &eq18(&d, &z, &l), tol).is_empty());
            assert!(compare(&hand::eq19(&d, &z, &l), &eq19(&d, &z, &l), tol).is_empty());
            let c20 = compare(&hand::eq20(&d, &z, &f, &l), &eq20(&d, &z, &f, &l), tol);
            assert_eq!(
                kinds(&c20),
                [
                    ("WrongSign", "S_o*c0*dtheta0*dtheta1"),
                    ("Missing", "S_o*c0*ddtheta0*theta1"),
                    ("Extra", "S_o*c0*dtheta0*theta1"),
                ]
            );
            let c21 = compare(&hand::eq21(&d, &z, &f, &l), &eq21(&d, &z, &f, &l), tol);
            assert_eq!(
                kinds(&c21),
                [
                    ("Missing", "S_o*s0*ddtheta0*theta1"),
                    ("Missing", "c0*Phi_bar*ddq"),
                    ("Extra", "S_o*s0*ddtheta1"),
                    ("Extra", "S_o*c0*Phi_bar*ddq"),
                ]
            );
            let c22 = compare(&hand::eq22(&d, &z, &f, &l), &eq22(&d, &z, &f, &l), tol);
            assert_eq!(kinds(&c22), [("WrongSign", "S_o*s0*ddRx1")]);
            let (h23, p23) = (hand::eq23(&d, &z, &f, &l), eq23(&d, &z, &f, &l));
            assert_eq!(h23.len(), 3);
            for (h, p) in h23.iter().zip(&p23) {
                assert_eq!(
                    kinds(&compare(h, p, tol)),
                    [("Extra", "ddtheta0*Phi_bar^T")]
                );
            }
        }
    }

    #[test]
    fn compare_reports_values() {
        let t = |k: &str, v: f64| Term {
            key: k.into(),
            value: v,
        };
        let diffs = compare(
            &[t("a", 1.0), t("b", 2.0), t("c", 3.0), t("d", 4.0)],
            &[t("a", 1.0), t("b", -2.0), t("c", 6.0), t("e", 5.0)],
            1e-12,
        );
        assert_eq!(
            diffs,
            [
                TermDiff::WrongSign {
                    key: "b".into(),
                    hand: 2.0,
                    printed: -2.0
                },
                TermDiff::WrongValue {
                    key: "c".into(),
                    hand: 3.0,
                    printed: 6.0
                },
                TermDiff::Missing {
                    key: "d".into(),
                    hand_value: 4.0
                },
                TermDiff::Extra {
                    key: "e".into(),
                    printed_value: 5.0
                },
            ]
        );
    }
}
