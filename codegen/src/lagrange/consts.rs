//! Body constants (named entries of the body's integral tables, structural zeros pruned) and
//! integrals over the body of integrands polynomial in a material point's station and mode
//! values.

use super::BodyConst;
use crate::body::{BodyIntegrals, SpatialIntegrals};
use crate::expr::{Arena, Id, Sym};
use std::collections::BTreeMap;

/// The integrals the constants are read from.
#[derive(Clone, Copy)]
pub(super) enum Source<'b> {
    Planar(&'b BodyIntegrals),
    Spatial(&'b SpatialIntegrals),
}

/// Builds body constants from the quadrature, pruning structural zeros.
pub(super) struct Consts<'b> {
    pub(super) source: Source<'b>,
    pub(super) list: Vec<BodyConst>,
    pub(super) by_key: BTreeMap<(String, Vec<usize>), Id>,
}

impl<'b> Consts<'b> {
    pub(super) fn new(source: Source<'b>) -> Self {
        Consts {
            source,
            list: Vec::new(),
            by_key: BTreeMap::new(),
        }
    }

    /// The planar body (the planar derivation's tables only exist for it).
    pub(super) fn planar(&self) -> &'b BodyIntegrals {
        match self.source {
            Source::Planar(b) => b,
            Source::Spatial(_) => unreachable!("a planar table asked of a spatial body"),
        }
    }

    fn spatial(&self) -> &'b SpatialIntegrals {
        match self.source {
            Source::Spatial(b) => b,
            Source::Planar(_) => unreachable!("a spatial table asked of a planar body"),
        }
    }

    /// `∫ X^e0 Y^e1 Z^e2 Π φ_modes dm` of a spatial body as a named constant: `M_TOTAL`,
    /// `S_O[c]`, `SS_O[i][j]` (`∫ s_i s_j dm`, hub included), `PHI_BAR[k]`, `PHI_S[c][k]`
    /// (`∫ s_c φ_k dm`), `M_PP[k][l]`, and `MOMENT_X.Y.Z.` beyond.
    pub(super) fn moment3(
        &mut self,
        a: &mut Arena,
        e: [u32; 3],
        modes: &[usize],
    ) -> Result<Id, String> {
        let v = self.spatial().moment(e, modes)?;
        let mut ms = modes.to_vec();
        ms.sort_unstable();
        let axes = axes_of(e);
        Ok(match (axes.as_slice(), ms.as_slice()) {
            ([], []) => self.get(a, "M_TOTAL", &[], v),
            ([c], []) => self.get(a, "S_O", &[*c], v),
            ([i, j], []) => self.get(a, "SS_O", &[*i, *j], v),
            ([], [k]) => self.get(a, "PHI_BAR", &[*k], v),
            ([c], [k]) => self.get(a, "PHI_S", &[*c, *k], v),
            ([], [k, l]) => self.get(a, "M_PP", &[*k, *l], v),
            _ => {
                let table = format!("MOMENT_X{}Y{}Z{}", e[0], e[1], e[2]);
                self.get(a, &table, &ms, v)
            }
        })
    }

    /// `∫ D^e Π ψ_modes dJ_p` (rotary inertia of the sections about their axes `D`):
    /// `JP_DD[i][j]`, `JP_DPSI[c][k]`, `JP_PSI[k][l]`.
    pub(super) fn rot_moment3(
        &mut self,
        a: &mut Arena,
        e: [u32; 3],
        modes: &[usize],
    ) -> Result<Id, String> {
        let v = self.spatial().rot_moment(e, modes);
        let mut ms = modes.to_vec();
        ms.sort_unstable();
        let axes = axes_of(e);
        match (axes.as_slice(), ms.as_slice()) {
            ([i, j], []) => Ok(self.get(a, "JP_DD", &[*i, *j], v)),
            ([c], [k]) => Ok(self.get(a, "JP_DPSI", &[*c, *k], v)),
            ([], [k, l]) => Ok(self.get(a, "JP_PSI", &[*k, *l], v)),
            ([], []) => Ok(self.get(a, "JP_TOTAL", &[], v)),
            _ => Err("a rotary integrand beyond second degree".into()),
        }
    }

    /// A named constant, or the number 0 for a structural zero (the body integrals return
    /// those as exact zeros, see `BodyIntegrals::moment`).
    pub(super) fn get(&mut self, a: &mut Arena, table: &str, index: &[usize], value: f64) -> Id {
        if value == 0.0 {
            return a.zero();
        }
        let key = (table.to_string(), index.to_vec());
        if let Some(&id) = self.by_key.get(&key) {
            return id;
        }
        let mut name = table.to_string();
        for i in index {
            name.push('_');
            name.push_str(&i.to_string());
        }
        let sym = a.symbol(&name);
        self.list.push(BodyConst {
            sym,
            value,
            table: table.to_string(),
            index: index.to_vec(),
        });
        let id = a.sym(sym);
        self.by_key.insert(key, id);
        id
    }

    /// `∫ X^k Π φ_modes dm` as a named constant (theory (S1) names where there is one).
    fn moment(&mut self, a: &mut Arena, k: u32, modes: &[usize]) -> Id {
        let (v, _) = self.planar().moment(k, modes);
        let mut ms = modes.to_vec();
        ms.sort_unstable();
        match (k, ms.as_slice()) {
            (0, []) => self.get(a, "M_TOTAL", &[], v),
            (1, []) => self.get(a, "S_O", &[], v),
            // The hub's rotary inertia rotates with the frame: it adds to ∫X²dm wherever that
            // appears (only beside ω² in T and ω in H), see the module notes.
            (2, []) => {
                let hub = self.planar().hub_inertia;
                self.get(a, "I_O", &[], v + hub)
            }
            (0, [i]) => self.get(a, "PHI_BAR", &[*i], v),
            (1, [i]) => self.get(a, "PHI_TILDE", &[*i], v),
            (0, [i, j]) => self.get(a, "M_QQ", &[*i, *j], v),
            _ => {
                let table = format!("MOMENT_X{k}");
                self.get(a, &table, &ms, v)
            }
        }
    }
}

impl Consts<'_> {
    /// `∫ X^k G_ij dm` as a named constant (`FORE_X<k>[i][j]`).
    fn fore_moment(&mut self, a: &mut Arena, k: u32, i: usize, j: usize) -> Id {
        let fore = self
            .planar()
            .foreshortening
            .as_ref()
            .expect("foreshortening symbols only exist for a body with its tables");
        let (v, _) = self.planar().fore_moment(fore, k, i, j);
        self.get(a, &format!("FORE_X{k}"), &[i, j], v)
    }
}

/// The axis index of each factor of `X^e0 Y^e1 Z^e2` (`[2, 0, 1]` → `[0, 0, 2]`).
fn axes_of(e: [u32; 3]) -> Vec<usize> {
    e.iter()
        .enumerate()
        .flat_map(|(c, &k)| std::iter::repeat_n(c, k as usize))
        .collect()
}

/// The material-point symbols of the integrand: station `X`, mode values `φ_i` and, for a body
/// with geometric stiffening, the foreshortening `G_ij` (`g[i * n + j]`, one symbol for the
/// pair `i ≤ j`; empty otherwise).
pub(super) struct PointSyms {
    pub(super) x: Sym,
    pub(super) phi: Vec<Sym>,
    pub(super) g: Vec<Sym>,
}

impl PointSyms {
    /// The distinct foreshortening symbols and their `(i, j)`, `i ≤ j`.
    fn g_pairs(&self) -> Vec<(Sym, usize, usize)> {
        let n = self.phi.len();
        let mut out = Vec::new();
        if self.g.is_empty() {
            return out;
        }
        for i in 0..n {
            for j in i..n {
                out.push((self.g[i * n + j], i, j));
            }
        }
        out
    }
}

/// The point's axial displacement `u = −½ Σ G_ij q_i q_j` of the foreshortening (theory §6.1),
/// or `None` for a body without geometric stiffening. `g` are the `G_ij` at the point, `n×n`.
pub(super) fn foreshortening(a: &mut Arena, g: &[Id], q: &[Id]) -> Option<Id> {
    if g.is_empty() {
        return None;
    }
    let n = q.len();
    let mut terms = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            terms.push(a.mul(&[g[i * n + j], q[i], q[j]]));
        }
    }
    let s = a.add(&terms);
    Some(a.scaled(-0.5, s))
}

/// The terms of `e` of total degree ≤ `max` in `vars` (the elastic coordinates and rates):
/// with the foreshortening the kinetic energy is kept to second order in the deformation, the
/// order to which the displacement field itself is consistent.
pub(super) fn truncate_degree(a: &mut Arena, e: Id, vars: &[Sym], max: i32) -> Result<Id, String> {
    let monos = a.monomials(e, vars)?;
    let mut terms = Vec::with_capacity(monos.len());
    for (exps, coef) in monos {
        if exps.iter().sum::<i32>() > max {
            continue;
        }
        let mut factors = vec![coef];
        for (&v, &k) in vars.iter().zip(&exps) {
            if k != 0 {
                let s = a.sym(v);
                factors.push(a.pow(s, k));
            }
        }
        terms.push(a.mul(&factors));
    }
    Ok(a.add(&terms))
}

/// `∫ f dm` for an integrand polynomial in the point symbols.
pub(super) fn integrate(
    a: &mut Arena,
    c: &mut Consts,
    pts: &PointSyms,
    f: Id,
) -> Result<Id, String> {
    let mut vars = vec![pts.x];
    vars.extend_from_slice(&pts.phi);
    let pairs = pts.g_pairs();
    vars.extend(pairs.iter().map(|p| p.0));
    let n = pts.phi.len();
    let monos = a.monomials(f, &vars)?;
    let mut terms = Vec::with_capacity(monos.len());
    for (exps, coef) in monos {
        if exps.iter().any(|&e| e < 0) {
            return Err("negative power of a point coordinate in an integrand".into());
        }
        let k = exps[0] as u32;
        let mut modes = Vec::new();
        for (i, &e) in exps[1..1 + n].iter().enumerate() {
            for _ in 0..e {
                modes.push(i);
            }
        }
        let g: Vec<(usize, usize)> = exps[1 + n..]
            .iter()
            .zip(&pairs)
            .flat_map(|(&e, &(_, i, j))| std::iter::repeat_n((i, j), e as usize))
            .collect();
        let m = match (g.as_slice(), modes.is_empty()) {
            ([], _) => c.moment(a, k, &modes),
            ([(i, j)], true) => c.fore_moment(a, k, *i, *j),
            _ => {
                return Err(
                    "an integrand beyond second order in the foreshortening (a product of G with \
                     mode values or with itself) is not tabulated"
                        .into(),
                );
            }
        };
        terms.push(a.mul2(m, coef));
    }
    Ok(a.add(&terms))
}

/// The mode values at a load's station as named constants (`PHI_AT_<LOAD>[i]`).
pub(super) fn station_modes(a: &mut Arena, c: &mut Consts, name: &str, phi: &[f64]) -> Vec<Id> {
    let table = format!("PHI_AT_{}", name.to_uppercase());
    phi.iter()
        .enumerate()
        .map(|(i, &v)| c.get(a, &table, &[i], v))
        .collect()
}

/// The foreshortening `G_ij` at a load's station as named constants (`FORE_AT_<LOAD>`), `n×n`;
/// empty without geometric stiffening.
pub(super) fn station_fore(a: &mut Arena, c: &mut Consts, name: &str, k: usize) -> Vec<Id> {
    let Some(fore) = c.planar().foreshortening.as_ref() else {
        return Vec::new();
    };
    let g = fore.loads[k].clone();
    let n = c.planar().n_modes;
    let table = format!("FORE_AT_{}", name.to_uppercase());
    (0..n * n)
        .map(|ij| {
            let (i, j) = (ij / n, ij % n);
            c.get(a, &table, &[i.min(j), i.max(j)], g[ij])
        })
        .collect()
}

/// Modal loads `φ_i'(x_P) τ` of a couple applied at a station (none for a couple on the body
/// as a whole).
pub(super) fn couple_modal_load(
    a: &mut Arena,
    c: &mut Consts,
    name: &str,
    at: Option<&(f64, Vec<f64>)>,
    u: Id,
) -> Vec<Id> {
    let Some((_, dphi)) = at else {
        return Vec::new();
    };
    let table = format!("DPHI_AT_{}", name.to_uppercase());
    dphi.iter()
        .enumerate()
        .map(|(i, &v)| {
            let k = c.get(a, &table, &[i], v);
            a.mul2(k, u)
        })
        .collect()
}
