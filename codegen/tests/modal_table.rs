//! Modal tables: a table that samples the analytic clamped-free appendage
//! of `bodies/spacecraft.body` at N elements (trapezoidal lumped masses, closed-form
//! frequencies) gives a body whose integrals and derived full model approach the analytic
//! body's at second order in the node spacing; the committed example table is exactly that
//! sample at N = 100; generation from a table is deterministic and the build reruns on it.

// Index loops over modes and matrices read like the formulas.
#![allow(clippy::needless_range_loop)]

use quasiflex_codegen::Builder;
use quasiflex_codegen::body::table::{ColumnKind, parse_table, write_table};
use quasiflex_codegen::body::{SpatialIntegrals, integrate_spatial};
use quasiflex_codegen::lagrange::SpatialModel;
use quasiflex_codegen::spec::{Axis, Declared, FieldKind, SpatialBodySpec};
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn spatial(path: &Path, src: &str) -> SpatialBodySpec {
    match quasiflex_codegen::dsl::parse_declared(path, src).unwrap() {
        Declared::Spatial(s) => s,
        Declared::Planar(_) => panic!("planar"),
    }
}

fn integrals_of(path: &Path) -> SpatialIntegrals {
    let src = std::fs::read_to_string(path).unwrap();
    integrate_spatial(&spatial(path, &src), &src).unwrap_or_else(|e| panic!("{e}"))
}

/// The analytic appendage of `spacecraft.body`.
const L: f64 = 6.0;
const RHO_A: f64 = 3.0;
const EI_Y: f64 = 12000.0;
const EI_Z: f64 = 1200.0;
const GJ: f64 = 900.0;
const RHO_IP: f64 = 0.4;

/// The example table: the analytic appendage's mass-normalised bending modes (4 along y, 4
/// along z) and its torsion mode `sin(πs/2L)` at `n + 1` equally spaced nodes, element-lumped
/// (trapezoidal) masses and polar moments, and the closed-form frequencies
/// `ω_k = (β_kL)² √(EI/ρA) / L²`, `ω_t = (π/2L) √(GJ/ρI_p)`.
fn sample(n: usize) -> String {
    let analytic = integrals_of(&repo("bodies/spacecraft.body"));
    let right = &analytic.appendages[0];
    assert_eq!(right.name, "right");
    let h = L / n as f64;
    let s: Vec<f64> = (0..=n).map(|j| L * j as f64 / n as f64).collect();
    let lumped = |per_length: f64| -> Vec<f64> {
        (0..=n)
            .map(|j| per_length * if j == 0 || j == n { 0.5 * h } else { h })
            .collect()
    };
    let roots = quasiflex_codegen::modes::clamped_free_roots(4);
    let mut modes = Vec::new();
    let mut freqs = Vec::new();
    for f in &right.fields {
        let axis = match (f.kind, f.dir[1] != 0.0) {
            (FieldKind::Transverse, true) => Axis::Y,
            (FieldKind::Transverse, false) => Axis::Z,
            _ => Axis::X,
        };
        let kind = ColumnKind { kind: f.kind, axis };
        for i in 0..f.coords.len() {
            let v: Vec<f64> = s.iter().map(|&x| f.modes.eval(x).phi[i]).collect();
            modes.push((kind, v));
            freqs.push(match (f.kind, kind.axis) {
                (FieldKind::Torsion, _) => std::f64::consts::PI / (2.0 * L) * (GJ / RHO_IP).sqrt(),
                (_, Axis::Y) => roots[i] * roots[i] / (L * L) * (EI_Y / RHO_A).sqrt(),
                _ => roots[i] * roots[i] / (L * L) * (EI_Z / RHO_A).sqrt(),
            });
        }
    }
    let head = [
        "The clamped-free appendage of bodies/spacecraft.body (rho_a = 3 kg/m, L = 6 m,"
            .to_string(),
        "EI_y = 12000, EI_z = 1200, GJ = 900 N m^2, rho_ip = 0.4 kg m) sampled at".to_string(),
        format!(
            "{} nodes: trapezoidal lumped masses (kg) and polar moments (kg m^2),",
            n + 1
        ),
        "mass-normalised bending modes, torsion sin(pi s / 2L), closed-form frequencies."
            .to_string(),
        format!("Written by codegen/tests/modal_table.rs (sample({n}))."),
    ];
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    write_table(
        &head,
        &s,
        &lumped(RHO_A),
        Some(&lumped(RHO_IP)),
        &modes,
        &freqs,
    )
}

/// `bodies/variants/spacecraft_table.body` reading `table` (written to a fresh folder).
fn table_body(table: &str) -> (tempfile::TempDir, PathBuf, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("tables")).unwrap();
    std::fs::create_dir_all(dir.path().join("variants")).unwrap();
    std::fs::write(dir.path().join("tables/appendage.csv"), table).unwrap();
    let src = std::fs::read_to_string(repo("bodies/variants/spacecraft_table.body")).unwrap();
    let path = dir.path().join("variants/spacecraft_table.body");
    std::fs::write(&path, &src).unwrap();
    (dir, path, src)
}

fn rel_max(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn flat(m: &[Vec<f64>]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        a + (b - a) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn derive(b: &SpatialIntegrals) -> SpatialModel {
    let names: Vec<String> = b.loads.iter().map(|l| l.name.clone()).collect();
    quasiflex_codegen::lagrange::derive_spatial(b, &names).unwrap()
}

/// M and f of the derived full model at `(y, x, u)`, evaluated symbolically (the arena
/// performs the emitted code's operations).
fn full(model: &SpatialModel, y: &[f64], x: &[f64], u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let a = &model.arena;
    let q = &model.quasi;
    let mut env = vec![0.0; a.n_syms()];
    for (s, v) in q.syms.y.iter().zip(y).chain(q.syms.x.iter().zip(x)) {
        env[s.index()] = *v;
    }
    for (s, v) in model.load_syms.iter().zip(u) {
        env[s.index()] = *v;
    }
    for c in &model.consts {
        env[c.sym.index()] = c.value;
    }
    (
        a.eval_many(&q.mass, &env).unwrap(),
        a.eval_many(&q.forcing, &env).unwrap(),
    )
}

/// Random states: a unit quaternion, modal coordinates of 5 cm, rates up to 0.5, loads up
/// to 50.
fn states(n: usize, count: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut rng = Rng(0x7ab1_e000_0000_0001);
    (0..count)
        .map(|_| {
            let mut y: Vec<f64> = (0..7 + n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let norm = y[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
            y[3..7].iter_mut().for_each(|v| *v /= norm);
            y[7..].iter_mut().for_each(|v| *v *= 0.05);
            let x: Vec<f64> = (0..6 + n).map(|_| rng.uniform(-0.5, 0.5)).collect();
            let u: Vec<f64> = (0..2).map(|_| rng.uniform(-50.0, 50.0)).collect();
            (y, x, u)
        })
        .collect()
}

/// Least-squares slope of log(err) against log(n).
fn slope(ns: &[usize], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = ns.iter().map(|&n| (n as f64).ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let k = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / k, ys.iter().sum::<f64>() / k);
    let num: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    num / den
}

/// The table body's integrals and derived full model approach the analytic body's as the
/// table is refined: second order in the node spacing (trapezoidal lumping).
#[test]
fn a_refined_table_converges_to_the_analytic_body() {
    let analytic = integrals_of(&repo("bodies/spacecraft.body"));
    let am = derive(&analytic);
    let n = analytic.n_modes;
    let st = states(n, 6);
    let reference: Vec<_> = st.iter().map(|(y, x, u)| full(&am, y, x, u)).collect();
    let ns = [25, 50, 100, 200];
    let (mut e_int, mut e_m, mut e_f, mut e_k, mut e_phi) =
        (vec![], vec![], vec![], vec![], vec![]);
    for &nn in &ns {
        let (_dir, path, _) = table_body(&sample(nn));
        let t = integrals_of(&path);
        assert_eq!(t.n_modes, n);
        assert_eq!(t.coord_names, analytic.coord_names);
        assert_eq!(t.mode_dirs, analytic.mode_dirs);
        assert_eq!(t.points.len(), 2 * (nn + 1));
        // Mass, first moment, inertia about the origin and the modal mass together.
        let mut a_int = vec![analytic.m];
        a_int.extend(analytic.s_o);
        a_int.extend(analytic.inertia_o.iter().flatten());
        let mut t_int = vec![t.m];
        t_int.extend(t.s_o);
        t_int.extend(t.inertia_o.iter().flatten());
        let e_mass = rel_max(&t_int, &a_int).max(rel_max(&flat(&t.m_qq), &flat(&analytic.m_qq)));
        e_int.push(e_mass);
        e_k.push(rel_max(&flat(&t.k), &flat(&analytic.k)));
        // A station between nodes: the interpolated shapes.
        let (pa, _) = analytic.appendages[0].shapes(4.3, n);
        let (pt, _) = t.appendages[0].shapes(4.3, n);
        e_phi.push(rel_max(&pt, &pa));
        let tm = derive(&t);
        let (mut wm, mut wf) = (0.0f64, 0.0f64);
        for ((y, x, u), (ma, fa)) in st.iter().zip(&reference) {
            let (mt, ft) = full(&tm, y, x, u);
            wm = wm.max(rel_max(&mt, ma));
            wf = wf.max(rel_max(&ft, fa));
        }
        e_m.push(wm);
        e_f.push(wf);
        eprintln!(
            "N = {nn:3}: integrals {e_mass:.2e}, K {:.2e}, φ(4.3) {:.2e}, M {wm:.2e}, f {wf:.2e}",
            e_k.last().unwrap(),
            e_phi.last().unwrap()
        );
    }
    let slopes = [
        slope(&ns, &e_int),
        slope(&ns, &e_k),
        slope(&ns, &e_m),
        slope(&ns, &e_f),
        slope(&ns, &e_phi),
    ];
    eprintln!(
        "slopes: integrals {:.3}, K {:.3}, M {:.3}, f {:.3}, φ(4.3) {:.3}",
        slopes[0], slopes[1], slopes[2], slopes[3], slopes[4]
    );
    for s in &slopes[..4] {
        assert!((-2.1..=-1.9).contains(s), "{slopes:?}");
    }
    // Hermite pieces on second-order slopes: third order between nodes.
    assert!(slopes[4] < -2.8, "{slopes:?}");
    let finest = [e_int[3], e_k[3], e_m[3], e_f[3]];
    eprintln!("finest (N = 200): {finest:?}");
    assert!(finest.iter().all(|e| *e < 2e-4), "{finest:?}");
}

/// `bodies/tables/appendage.csv` is exactly `sample(100)`, and the example body reading it
/// has the analytic body's structure and, at that spacing, its integrals to 1e-3.
#[test]
fn the_committed_table_is_the_sampled_appendage() {
    // `QUASIFLEX_WRITE_TABLE=1` rewrites it first (after a change of the sampling).
    if std::env::var_os("QUASIFLEX_WRITE_TABLE").is_some() {
        std::fs::write(repo("bodies/tables/appendage.csv"), sample(100)).unwrap();
    }
    let committed = std::fs::read_to_string(repo("bodies/tables/appendage.csv")).unwrap();
    assert!(
        committed == sample(100),
        "bodies/tables/appendage.csv is not sample(100); rewrite it with \
         QUASIFLEX_WRITE_TABLE=1 cargo test -p quasiflex-codegen --release --test modal_table"
    );
    let t = integrals_of(&repo("bodies/variants/spacecraft_table.body"));
    let a = integrals_of(&repo("bodies/spacecraft.body"));
    assert_eq!(t.coord_names, a.coord_names);
    assert!((t.m - a.m).abs() < 1e-12 * a.m, "{} vs {}", t.m, a.m);
    assert!(rel_max(&flat(&t.k), &flat(&a.k)) < 1e-3);
    assert_eq!(t.tables.len(), 2);
    assert!(t.tables[0].path.ends_with("bodies/tables/appendage.csv"));
}

/// The writer and the parser agree: the sample parses back to its own numbers.
#[test]
fn a_written_table_parses_back_exactly() {
    let text = sample(7);
    let t = parse_table(Path::new("t.csv"), &text).unwrap();
    assert_eq!(t.s.len(), 8);
    assert_eq!(t.s[7], 6.0);
    assert_eq!(t.mass[0], RHO_A * (0.5 * (L / 7.0)));
    assert_eq!(t.polar.as_ref().unwrap()[3], RHO_IP * (L / 7.0));
    assert_eq!(t.modes.len(), 9);
    assert_eq!(t.modes[8].kind.kind, FieldKind::Torsion);
    let again = write_table(
        &[
            "The clamped-free appendage of bodies/spacecraft.body (rho_a = 3 kg/m, L = 6 m,",
            "EI_y = 12000, EI_z = 1200, GJ = 900 N m^2, rho_ip = 0.4 kg m) sampled at",
            "8 nodes: trapezoidal lumped masses (kg) and polar moments (kg m^2),",
            "mass-normalised bending modes, torsion sin(pi s / 2L), closed-form frequencies.",
            "Written by codegen/tests/modal_table.rs (sample(7)).",
        ],
        &t.s,
        &t.mass,
        t.polar.as_deref(),
        &t.modes
            .iter()
            .map(|m| (m.kind, m.values.clone()))
            .collect::<Vec<_>>(),
        match &t.stiffness {
            quasiflex_codegen::body::table::TableStiffness::Frequencies(w) => w,
            _ => panic!("frequencies"),
        },
    );
    assert_eq!(again, text);
}

/// Frequencies in Hz and a stiffness matrix give the same K as rad/s: `diag(ω² m_k)`.
#[test]
fn stiffness_from_hz_and_from_a_matrix() {
    let base = sample(20);
    let (_d0, p0, _) = table_body(&base);
    let k0 = integrals_of(&p0).k;
    // The same frequencies in Hz.
    let mut lines: Vec<String> = base.lines().map(str::to_string).collect();
    let fi = lines
        .iter()
        .position(|l| l.starts_with("frequency_rad_s"))
        .unwrap();
    let w: Vec<f64> = lines[fi]
        .split(',')
        .skip(3)
        .map(|c| c.trim().parse().unwrap())
        .collect();
    let hz: Vec<String> = w
        .iter()
        .map(|v| format!("{:?}", v / (2.0 * std::f64::consts::PI)))
        .collect();
    lines[fi] = format!("frequency_hz, , , {}", hz.join(", "));
    let (_d1, p1, _) = table_body(&(lines.join("\n") + "\n"));
    let k1 = integrals_of(&p1).k;
    assert!(rel_max(&flat(&k1), &flat(&k0)) < 1e-14);
    // The table's own K block as a stiffness matrix, with a coupling between the first two
    // y modes (symmetric, still positive definite): K is the matrix as given.
    let mut block: Vec<Vec<f64>> = (0..9).map(|i| k0[i][..9].to_vec()).collect();
    block[0][1] = 0.25 * block[0][0];
    block[1][0] = block[0][1];
    let rows: Vec<String> = block
        .iter()
        .map(|r| {
            let v: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
            format!("stiffness, , , {}", v.join(", "))
        })
        .collect();
    lines[fi] = rows.join("\n");
    let (_d2, p2, _) = table_body(&(lines.join("\n") + "\n"));
    let k2 = integrals_of(&p2).k;
    for i in 0..9 {
        for j in 0..9 {
            assert_eq!(k2[i][j], block[i][j]);
            assert_eq!(k2[9 + i][9 + j], block[i][j]);
        }
    }
}

/// `table(modes = k)` takes the first k columns of the kind; a mode-count variant does so
/// for every field.
#[test]
fn a_field_takes_the_first_columns_of_its_kind() {
    let (_dir, path, src) = table_body(&sample(20));
    let full = integrals_of(&path);
    let fewer = src.replace(
        "field wr: transverse(z) = table;",
        "field wr: transverse(z) = table(modes = 2);",
    );
    std::fs::write(&path, &fewer).unwrap();
    let t = integrals_of(&path);
    assert_eq!(t.n_modes, 16);
    // wr_0, wr_1 are the full body's, with their stiffness; tr_0 follows them.
    for (i, j) in [(4, 4), (5, 5), (6, 8)] {
        assert_eq!(t.k[i][i], full.k[j][j]);
    }
    let spec = spatial(&path, &src).with_modes(1);
    let v = integrate_spatial(&spec, &src).unwrap();
    assert_eq!(v.n_modes, 6);
    assert_eq!(v.k[1][1], full.k[4][4]);
}

/// Same table bytes, same generated bytes; the module's header names the table and its hash.
#[test]
fn generation_from_a_table_is_deterministic() {
    let path = repo("bodies/variants/spacecraft_table.body");
    let src = std::fs::read_to_string(&path).unwrap();
    let (a, _) = quasiflex_codegen::generate_source(&path, &src).unwrap();
    let (b, _) = quasiflex_codegen::generate_source(&path, &src).unwrap();
    assert!(a == b, "two generations differ");
    let table = std::fs::read(repo("bodies/tables/appendage.csv")).unwrap();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &x in &table {
        h ^= u64::from(x);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let line = format!("bodies/tables/appendage.csv (fnv1a {h:016x})");
    assert!(
        a.contains("Appendage `right` from the modal table "),
        "{}",
        &a[..600]
    );
    assert!(a.contains(&line), "{}", &a[..600]);
}

/// A small body with one tabled appendage: the build lists its table among the paths it
/// reruns on (also when the table is broken), and generates it.
#[test]
fn the_build_reruns_on_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let bodies = dir.path().join("bodies");
    std::fs::create_dir_all(bodies.join("tables")).unwrap();
    let table =
        "s, mass, transverse_z\nfrequency_hz, , 1.5\n0.0, 0.5, 0.0\n1.0, 1.0, 0.3\n2.0, 0.5, 1.0\n";
    std::fs::write(bodies.join("tables/boom.csv"), table).unwrap();
    let body = "body Boom {\n    motion: spatial;\n    hub(mass = 10.0, center = [0.0, 0.0, 0.0], \
                inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);\n    \
                appendage a {\n        root = [0.5, 0.0, 0.0];\n        direction = x;\n        \
                line s in 0.0 .. 2.0;\n        modal_table = \"tables/boom.csv\";\n        \
                field w: transverse(z) = table;\n    }\n    load push: force(body_z) at a(s = 1.5);\n}\n";
    std::fs::write(bodies.join("boom.body"), body).unwrap();
    let builder = Builder::new()
        .bodies_in(&bodies)
        .out_dir(dir.path().join("out"))
        .cargo_metadata(false);
    let rerun = builder.rerun_paths().unwrap();
    assert_eq!(
        rerun,
        [
            bodies.clone(),
            bodies.join("boom.body"),
            bodies.join("tables/boom.csv")
        ]
    );
    let done = builder.generate().unwrap();
    assert_eq!(done[0].module, "boom");
    let code = std::fs::read_to_string(&done[0].path).unwrap();
    assert!(code.contains("from the modal table"), "{}", &code[..400]);
    // K = ω² Σ m φ² = (2π·1.5)² (1.0·0.09 + 0.5·1.0).
    let b = integrals_of(&bodies.join("boom.body"));
    let want = (2.0 * std::f64::consts::PI * 1.5f64).powi(2) * 0.59;
    assert!(
        (b.k[0][0] - want).abs() < 1e-12 * want,
        "{} vs {want}",
        b.k[0][0]
    );
    // The hub and the three nodes.
    assert!((b.m - 12.0).abs() < 1e-12);
    // A broken table keeps its rerun line, so that mending it rebuilds.
    std::fs::write(
        bodies.join("tables/boom.csv"),
        "s, mass, transverse_z\n0.0, x, 1\n",
    )
    .unwrap();
    assert!(
        builder
            .rerun_paths()
            .unwrap()
            .contains(&bodies.join("tables/boom.csv"))
    );
    let e = builder.generate().unwrap_err().to_string();
    assert!(e.contains("tables/boom.csv:2:6: error"), "{e}");
}

/// The syntax: `modal_table = "..";` with its string's place, `table` fields of every kind,
/// and the path resolved against the `.body` file's folder.
#[test]
fn the_declaration_names_its_table() {
    let rel = Path::new("bodies/variants/spacecraft_table.body");
    let src = std::fs::read_to_string(repo("bodies/variants/spacecraft_table.body")).unwrap();
    let spec = spatial(rel, &src);
    let r = &spec.appendages[0];
    let t = r.modal_table.as_ref().unwrap();
    assert_eq!(t.path, "../tables/appendage.csv");
    assert_eq!(
        &src[t.span.start..t.span.end],
        "\"../tables/appendage.csv\""
    );
    assert_eq!((t.span.line, t.span.column), (16, 23));
    assert_eq!(r.polar_mass_moment, None);
    let families: Vec<_> = r.fields.iter().map(|f| (f.kind, f.family)).collect();
    let table = quasiflex_codegen::spec::Family::Table { modes: None };
    assert_eq!(
        families,
        [
            (FieldKind::Transverse, table),
            (FieldKind::Transverse, table),
            (FieldKind::Torsion, table)
        ]
    );
    assert_eq!(
        spec.tables(),
        [
            PathBuf::from("bodies/tables/appendage.csv"),
            PathBuf::from("bodies/tables/appendage.csv")
        ]
    );
    // `..` beyond the body's folder stays.
    assert_eq!(
        t.resolve(Path::new("x.body")),
        Path::new("../tables/appendage.csv")
    );
}
