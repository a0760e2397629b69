//! Mode shapes φ_i(X) at evenly spaced stations along a shipped line body, for drawing its
//! deflected centre line.
//!
//! The generated modules expose φ only at the tip and the load stations, so the shapes come
//! from the same place the generator got them: the body's `.body` file (bundled here), parsed
//! and integrated by `quasiflex_codegen` with the mode count of the variant, and evaluated with
//! `codegen::modes::ModeSet` scaled like the generator's (mass-normalised beam modes). The
//! result is checked against the generated `PHI_TIP` of the body the caller ran.

use anyhow::{Context, anyhow, bail};
use quasiflex_codegen::spec::Family;
use quasiflex_codegen::{body, dsl, modes::ModeSet};
use std::path::Path;

/// The shipped `.body` sources, by registry name of the base body.
const SOURCES: &[(&str, &str)] = &[
    ("planar_beam", include_str!("../bodies/planar_beam.body")),
    (
        "planar_beam_end",
        include_str!("../bodies/planar_beam_end.body"),
    ),
];

/// `planar_beam_n8` → (`planar_beam`, Some(8)); `planar_beam` → (`planar_beam`, None).
pub fn split_variant(name: &str) -> (&str, Option<usize>) {
    if let Some((base, n)) = name.rsplit_once("_n")
        && let Ok(n) = n.parse::<usize>()
    {
        return (base, Some(n));
    }
    (name, None)
}

/// φ_i at stations along the body, in body-frame coordinates `X = x − x_o`.
#[derive(Clone, Debug)]
pub struct Shapes {
    /// Body-frame coordinate of each station, m, from one end of the line to the other.
    pub x: Vec<f64>,
    /// `phi[s][i]`: mode i at station s.
    pub phi: Vec<Vec<f64>>,
}

impl Shapes {
    /// Deflection `Σ φ_i(X) q_i` at every station for modal coordinates `q`.
    pub fn deflection(&self, q: &[f64]) -> Vec<f64> {
        self.phi
            .iter()
            .map(|p| p.iter().zip(q).map(|(a, b)| a * b).sum())
            .collect()
    }
}

/// The mode shapes of the registry body `name` at `stations ≥ 2` evenly spaced points;
/// `phi_tip` (the generated `PHI_TIP`) must agree with them at the line's end.
pub fn mode_shapes(name: &str, stations: usize, phi_tip: &[f64]) -> anyhow::Result<Shapes> {
    let (base, modes) = split_variant(name);
    let source = SOURCES
        .iter()
        .find(|(n, _)| *n == base)
        .map(|(_, s)| *s)
        .ok_or_else(|| anyhow!("no bundled .body source for `{name}`"))?;
    let file = format!("bodies/{base}.body");
    let mut spec = dsl::parse_body(Path::new(&file), source)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("parsing {file}"))?;
    if spec.fields.len() != 1 {
        bail!("{file}: expected one transverse field");
    }
    if let Some(k) = modes {
        let f = &mut spec.fields[0].family;
        *f = match *f {
            Family::FreeFreeBeam { .. } => Family::FreeFreeBeam { modes: k },
            Family::ClampedFreeBeam { .. } => Family::ClampedFreeBeam { modes: k },
            Family::Polynomial { .. } => Family::Polynomial { modes: k },
        };
    }
    let family = spec.fields[0].family;
    let integrals = body::integrate(&spec, source)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("integrating {file}"))?;
    let (a, b) = integrals.line;
    let mut set = ModeSet::new(family, a, b);
    // The generator's scaling, recovered from its tip values (φ_i(b) ≠ 0 for every family).
    let raw_tip = set.eval(b).phi;
    let scales: Vec<f64> = integrals
        .tip
        .1
        .iter()
        .zip(&raw_tip)
        .map(|(s, r)| s / r)
        .collect();
    set.set_scales(scales);
    let n = integrals.n_modes;
    if phi_tip.len() != n {
        bail!(
            "`{name}`: the generated body has {} modes, its .body file {n}",
            phi_tip.len()
        );
    }
    let tip = set.eval(b).phi;
    for (i, (g, s)) in phi_tip.iter().zip(&tip).enumerate() {
        if (g - s).abs() > 1e-9 * g.abs().max(1.0) {
            bail!("`{name}`: mode {i} at the tip is {s} here but {g} in the generated module");
        }
    }
    let stations = stations.max(2);
    let x_o = integrals.origin_station;
    let (mut xs, mut phi) = (Vec::new(), Vec::new());
    for s in 0..stations {
        let x = a + (b - a) * s as f64 / (stations - 1) as f64;
        xs.push(x - x_o);
        phi.push(set.eval(x).phi);
    }
    Ok(Shapes { x: xs, phi })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_split() {
        assert_eq!(split_variant("planar_beam_n16"), ("planar_beam", Some(16)));
        assert_eq!(split_variant("planar_beam_end"), ("planar_beam_end", None));
        assert_eq!(
            split_variant("planar_beam_end_n2"),
            ("planar_beam_end", Some(2))
        );
    }

    /// The shapes agree with the generator's quadrature points (the φ its integrals used).
    #[test]
    fn shapes_match_the_generator_at_its_quadrature_points() {
        for (name, n) in [
            ("planar_beam", 4),
            ("planar_beam_n8", 8),
            ("planar_beam_end", 4),
        ] {
            let (base, modes) = split_variant(name);
            let src = SOURCES.iter().find(|(b, _)| *b == base).unwrap().1;
            let mut spec = dsl::parse_body(Path::new("x.body"), src).unwrap();
            if let Some(k) = modes {
                spec.fields[0].family = match spec.fields[0].family {
                    Family::FreeFreeBeam { .. } => Family::FreeFreeBeam { modes: k },
                    f => f,
                };
            }
            let ints = body::integrate(&spec, src).unwrap();
            let sh = mode_shapes(name, 2, &ints.tip.1).unwrap();
            assert_eq!(sh.phi[0].len(), n);
            let (a, b) = ints.line;
            let mut set = ModeSet::new(spec.fields[0].family, a, b);
            let raw = set.eval(b).phi;
            set.set_scales(ints.tip.1.iter().zip(&raw).map(|(s, r)| s / r).collect());
            for p in &ints.points {
                let v = set.eval(p.x + ints.origin_station).phi;
                for (u, w) in v.iter().zip(&p.phi) {
                    assert!((u - w).abs() < 1e-9, "{name}: {u} vs {w}");
                }
            }
        }
    }

    #[test]
    fn wrong_tip_is_an_error() {
        assert!(mode_shapes("planar_beam", 5, &[1.0, 2.0, 3.0, 4.0]).is_err());
    }
}
