//! Mutated bodies: 10 000 sources made from the two shipped bodies (and a third that uses the
//! hub, point masses, a torque at a station and variants, and 2 000 of a spatial body with a
//! hub and two appendages) by deleting, duplicating and swapping tokens or characters, putting
//! extreme numbers in, inserting punctuation or items, and truncating. Each goes through
//! `parse_declared` and, when a planar body parses, `body::integrate` (and `integrate_variant`
//! for each variant it declares), on a worker thread: no panic, no case slower than a bound (a
//! hang fails rather than blocks), every diagnostic at `path:line:col` inside the file, and
//! every accepted planar body physical. A spatial body that parses is checked for the shape the
//! parser promises (appendages with fields, force stations on declared appendages).

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};
use quasiflex_codegen::spec::{Declared, FieldKind, LoadKind, SpatialBodySpec};
use quasiflex_codegen::{body, dsl};
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

const SHIPPED: [&str; 2] = [
    include_str!("../../bodies/planar_beam.body"),
    include_str!("../../bodies/planar_beam_end.body"),
];

/// What the shipped bodies do not use: hub, point masses, a torque at a station, variants.
const ARM: &str = "/// A hub-mounted arm with a tip mass.
body HubArm {
    motion: planar;
    origin: at(x = 0.0);
    param L = 1.2;
    param rho_a = 0.9;
    param ei = 45.0;
    line x in 0.0 .. L;
    mass_per_length = rho_a * (1.0 - 0.3 * x / L);
    field w: transverse(y) = clamped_free_beam(modes = 3);
    strain_energy = 0.5 * ei * dx2(w) * dx2(w);
    hub(mass = 3.0, inertia = 0.05);
    mass tip: point(mass = 0.2) at x = L;
    variants: modes = [1, 2, 5];
    load torque: torque(z) at x = 0.0;
    load push: force(inertial_y) at x = L / 2.0;
}
";

/// A spatial body with every spatial item: origin, hub tensor, two appendages with fields of
/// the three kinds, the three loads, variants.
const CRAFT: &str = "/// A hub with two appendages.
body Craft {
    motion: spatial;
    origin: at([1.0, 0.0, 0.0]);
    param L = 6.0;
    param rho_a = 3.0;
    hub(mass = 400.0, center = [0.0, 0.0, 0.0],
        inertia = [[300.0, 5.0, 0.0], [5.0, 250.0, 0.0], [0.0, 0.0, 350.0]]);
    appendage right {
        root = [1.0, 0.0, 0.0];
        direction = x;
        line s in 0.0 .. L;
        mass_per_length = rho_a * (1.0 - 0.1 * s / L);
        polar_mass_moment = 0.4;
        field v: transverse(y) = clamped_free_beam(modes = 2);
        field w: transverse(z) = clamped_free_beam(modes = 2);
        field phi: torsion = clamped_free_rod(modes = 1);
        field u: axial = clamped_free_rod(modes = 1);
        strain_energy = 0.5 * 12000.0 * dx2(v) * dx2(v) + 0.5 * 1200.0 * dx2(w) * dx2(w)
            + 0.5 * 900.0 * dx(phi) * dx(phi) + 0.5 * 1.0e6 * dx(u) * dx(u);
    }
    appendage left {
        root = [-1.0, 0.0, 0.0];
        direction = -x;
        line r in 0.0 .. L;
        mass_per_length = rho_a;
        field vl: transverse(y) = polynomial(degree = 3);
        strain_energy = 0.5 * 12000.0 * dx2(vl) * dx2(vl);
    }
    load slew: torque(z);
    load push: force(body_z) at right(s = L);
    load g: gravity(inertial_z);
    variants: modes = [1, 3];
}
";

/// Names and items of spatial bodies, for the spatial seed only (the planar cases keep theirs).
const SPATIAL_NAMES: &[&str] = &[
    "s",
    "r",
    "right",
    "left",
    "appendage",
    "root",
    "direction",
    "polar_mass_moment",
    "torsion",
    "axial",
    "transverse",
    "gravity",
    "center",
    "inertia",
    "clamped_free_rod",
    "body_z",
    "inertial_z",
    "x",
    "y",
    "z",
    "planar",
    "spatial",
    "line",
    "field",
    "v",
    "phi",
];

const SPATIAL_ITEMS: &[&str] = &[
    "appendage a { root = [0.0, 1.0, 0.0]; direction = y; line t in 0.0 .. 1.0; \
     mass_per_length = 1.0; field q: transverse(x) = clamped_free_beam(modes = 1); \
     strain_energy = dx2(q) * dx2(q); }",
    "appendage b { }",
    "field k: torsion = clamped_free_rod(modes = 2);",
    "polar_mass_moment = 0.0;",
    "load f: force(inertial_x) at left(r = 1.0);",
    "load f: force(body_x) at right(s = 0.0);",
    "load t: torque(x) at s = 0.0;",
    "load g2: gravity(inertial_x);",
    "hub(mass = 1.0, inertia = 0.1);",
    "origin: at([0.0, 0.0]);",
    "root = [[1.0, 0.0, 0.0]];",
    "direction = -z;",
    "mass m: point(mass = 1.0) at s = 0.0;",
];

/// Time allowed for one case: above the slowest seen (0.2 s in release: `modes = 64` of
/// polynomials, integrated in full before M̂0 refuses them), far below a hang. Debug builds
/// are about 5 times slower.
const BOUND: Duration = if cfg!(debug_assertions) {
    Duration::from_secs(30)
} else {
    Duration::from_secs(1)
};

const EXTREMES: &[&str] = &[
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1.0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e400",
    "1e309",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "0.0 / 0.0",
    "1.0 / 0.0",
    "1e308 * 10.0",
    "64",
    "65",
    "100",
    "18446744073709551616",
    "1_000",
    "0x10",
    "1.0f32",
    "1e",
    ".5",
    "5.",
    "-",
];

const NAMES: &[&str] = &[
    "x", "L", "w", "dx", "dx2", "mass", "hub", "load", "variants", "point", "at", "in", "body",
    "modes", "sqrt", "powi", "exp", "inertia", "torque", "force", "é", "self", "_",
];

const PUNCT: &[&str] = &[
    "(", ")", "{", "}", "[", "]", ";", ":", ",", ".", "..", "=", "+", "-", "*", "/", "^", "%", "!",
    "#", "&", "|", "<", ">", "@", "$", "?", "~", "'", "\"", "\\", "::", "=>", "/*", "//",
];

const ITEMS: &[&str] = &[
    "mass m: point(mass = 1.0) at x = 0.0;",
    "mass m: point(mass = -1.0) at x = 0.0;",
    "hub(mass = 1.0, inertia = 0.1);",
    "variants: modes = [1, 2];",
    "variants: modes = [64, 1];",
    "load t: torque(z) at x = 0.0;",
    "param q = 1.0 / 0.0;",
    "strain_energy = 0.5 * dx(w) * dx(w);",
    "field v: transverse(y) = polynomial(degree = 3);",
];

/// One edit of the source.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteToken(usize),
    DuplicateToken(usize),
    SwapTokens(usize, usize),
    /// Replace the k-th number.
    Number(usize, usize),
    /// Replace the k-th identifier.
    Name(usize, usize),
    InsertPunct(usize, usize),
    InsertItem(usize, usize),
    DeleteChar(usize),
    DuplicateChar(usize),
    Truncate(usize),
    /// As `Name` and `InsertItem`, from the spatial lists.
    SpatialName(usize, usize),
    InsertSpatialItem(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let i = || 0usize..10_000;
    prop_oneof![
        1 => i().prop_map(Mutation::DeleteToken),
        1 => i().prop_map(Mutation::DuplicateToken),
        1 => (i(), i()).prop_map(|(a, b)| Mutation::SwapTokens(a, b)),
        3 => (i(), 0..EXTREMES.len()).prop_map(|(a, b)| Mutation::Number(a, b)),
        1 => (i(), 0..NAMES.len()).prop_map(|(a, b)| Mutation::Name(a, b)),
        1 => (i(), 0..PUNCT.len()).prop_map(|(a, b)| Mutation::InsertPunct(a, b)),
        1 => (i(), 0..ITEMS.len()).prop_map(|(a, b)| Mutation::InsertItem(a, b)),
        1 => i().prop_map(Mutation::DeleteChar),
        1 => i().prop_map(Mutation::DuplicateChar),
        1 => i().prop_map(Mutation::Truncate),
    ]
}

/// The planar edits, and names and items of spatial bodies.
fn spatial_mutation() -> impl Strategy<Value = Mutation> {
    let i = || 0usize..10_000;
    prop_oneof![
        6 => mutation(),
        1 => (i(), 0..SPATIAL_NAMES.len()).prop_map(|(a, b)| Mutation::SpatialName(a, b)),
        1 => (i(), 0..SPATIAL_ITEMS.len()).prop_map(|(a, b)| Mutation::InsertSpatialItem(a, b)),
    ]
}

/// Runs of identifier or number characters, runs of white space, and single other chars:
/// coarse tokens that edits keep whole.
fn tokens(src: &str) -> Vec<String> {
    let class = |c: char| {
        if c.is_alphanumeric() || c == '_' || c == '.' {
            0
        } else if c.is_whitespace() {
            1
        } else {
            2
        }
    };
    let mut out: Vec<String> = Vec::new();
    let mut last = None;
    for c in src.chars() {
        let k = class(c);
        match out.last_mut() {
            Some(t) if last == Some(k) && k != 2 => t.push(c),
            _ => out.push(c.to_string()),
        }
        last = Some(k);
    }
    out
}

fn is_number(t: &str) -> bool {
    t.starts_with(|c: char| c.is_ascii_digit())
}

fn is_name(t: &str) -> bool {
    t.starts_with(|c: char| c.is_alphabetic() || c == '_')
}

fn apply(src: &str, m: &Mutation) -> String {
    let mut t = tokens(src);
    if t.is_empty() {
        t.push(String::new());
    }
    let n = t.len();
    // The k-th token (mod count) of a kind, as an index into `t`.
    let nth = |t: &[String], k: usize, f: fn(&str) -> bool| {
        let idx: Vec<usize> = (0..t.len()).filter(|&i| f(&t[i])).collect();
        (!idx.is_empty()).then(|| idx[k % idx.len()])
    };
    let chars: Vec<char> = src.chars().collect();
    let c = chars.len().max(1);
    match *m {
        Mutation::DeleteToken(i) => {
            t.remove(i % n);
        }
        Mutation::DuplicateToken(i) => {
            let tok = t[i % n].clone();
            t.insert(i % n, tok);
        }
        Mutation::SwapTokens(a, b) => t.swap(a % n, b % n),
        Mutation::Number(k, v) => {
            if let Some(i) = nth(&t, k, is_number) {
                t[i] = EXTREMES[v].to_string();
            }
        }
        Mutation::Name(k, v) => {
            if let Some(i) = nth(&t, k, is_name) {
                t[i] = NAMES[v].to_string();
            }
        }
        Mutation::SpatialName(k, v) => {
            if let Some(i) = nth(&t, k, is_name) {
                t[i] = SPATIAL_NAMES[v].to_string();
            }
        }
        Mutation::InsertSpatialItem(i, p) => {
            t.insert(i % (n + 1), format!(" {} ", SPATIAL_ITEMS[p]))
        }
        Mutation::InsertPunct(i, p) => t.insert(i % (n + 1), PUNCT[p].to_string()),
        Mutation::InsertItem(i, p) => t.insert(i % (n + 1), format!(" {} ", ITEMS[p])),
        Mutation::DeleteChar(i) => {
            return chars
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i % c)
                .map(|(_, ch)| ch)
                .collect();
        }
        Mutation::DuplicateChar(i) => {
            let mut out = chars.clone();
            if let Some(&ch) = chars.get(i % c) {
                out.insert(i % c, ch);
            }
            return out.into_iter().collect();
        }
        Mutation::Truncate(i) => return chars[..i % c].iter().collect(),
    }
    t.concat()
}

/// Parses and integrates `src`; Err with what broke.
fn check(src: &str) -> Result<(), String> {
    let path = Path::new("m.body");
    let spec = match dsl::parse_declared(path, src) {
        Ok(Declared::Planar(spec)) => spec,
        Ok(Declared::Spatial(spec)) => {
            spatial_shape(&spec)?;
            return match body::integrate_spatial(&spec, src) {
                Ok(b) if b.m > 0.0 && b.m.is_finite() => Ok(()),
                Ok(b) => Err(format!("accepted a spatial body of mass {}", b.m)),
                Err(e) => located(&e, src),
            };
        }
        Err(e) => return located(&e, src),
    };
    // The body, then each variant it declares (as the builder will).
    let mut runs = vec![body::integrate(&spec, src)];
    runs.extend(
        spec.mode_variants
            .iter()
            .map(|&k| body::integrate_variant(&spec, k, src)),
    );
    runs.into_iter().try_for_each(|r| match r {
        Err(e) => located(&e, src),
        Ok(b) => {
            // Accepted means physical: positive mass and inertia, finite integrals, K with a
            // positive diagonal (it passed the Cholesky test).
            let finite = [b.m, b.s_o, b.i_o].iter().all(|v| v.is_finite())
                && b.m_qq.iter().chain(&b.k).flatten().all(|v| v.is_finite());
            if !(finite && b.m > 0.0 && b.i_o > 0.0 && (0..b.n_modes).all(|i| b.k[i][i] > 0.0)) {
                return Err(format!(
                    "accepted an unphysical body: m = {}, I_o = {}",
                    b.m, b.i_o
                ));
            }
            Ok(())
        }
    })
}

/// What the parser promises of an accepted spatial body: appendages with fields, field names
/// unique, torsion and axial fields along the line, forces on declared appendages at their own
/// coordinate, torques without a station.
fn spatial_shape(s: &SpatialBodySpec) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    if s.appendages.is_empty() {
        return Err("accepted a spatial body without appendages".into());
    }
    for a in &s.appendages {
        if a.fields.is_empty() {
            return Err(format!("accepted appendage `{}` without fields", a.name));
        }
        for f in &a.fields {
            if !names.insert(f.name.clone()) {
                return Err(format!("accepted field `{}` twice", f.name));
            }
            let along = f.direction == a.direction.0;
            if along != (f.kind != FieldKind::Transverse) {
                return Err(format!(
                    "field `{}` has direction {:?}",
                    f.name, f.direction
                ));
            }
            if f.kind == FieldKind::Torsion && a.polar_mass_moment.is_none() {
                return Err(format!(
                    "torsion field `{}` without polar_mass_moment",
                    f.name
                ));
            }
        }
    }
    for l in &s.loads {
        match &l.kind {
            LoadKind::Force {
                on: Some((app, _)), ..
            } if !s.appendages.iter().any(|a| a.name == *app) => {
                return Err(format!("force `{}` on unknown appendage `{app}`", l.name));
            }
            LoadKind::Force { on: None, .. } | LoadKind::Torque { at: Some(_), .. } => {
                return Err(format!("load `{}` has a planar station", l.name));
            }
            _ => {}
        }
    }
    Ok(())
}

/// Every diagnostic is inside the file and rendered as `m.body:line:col: error: ..`.
fn located(e: &quasiflex_codegen::error::SourceError, src: &str) -> Result<(), String> {
    if e.diagnostics.is_empty() {
        return Err("an error without diagnostics".into());
    }
    let text = e.to_string();
    for d in &e.diagnostics {
        let s = d.span;
        let inside = s.start <= s.end
            && s.end <= src.len()
            && src.is_char_boundary(s.start)
            && src.is_char_boundary(s.end);
        let head = format!("m.body:{}:{}: error: ", s.line, s.column);
        if !inside || s.line == 0 || s.column == 0 || !text.contains(&head) {
            return Err(format!("badly placed diagnostic {d:?} in\n{text}"));
        }
    }
    Ok(())
}

/// `check` on a worker thread, bounded in time; a panic or a timeout is an error.
fn bounded(src: String) -> Result<(), String> {
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let start = Instant::now();
        let r = check(&src);
        let _ = tx.send((r, start.elapsed()));
    });
    match rx.recv_timeout(BOUND) {
        Ok((r, t)) => {
            let _ = worker.join();
            r?;
            if t > BOUND {
                return Err(format!("took {t:?}"));
            }
            Ok(())
        }
        // The sender was dropped without a message: the worker panicked.
        Err(mpsc::RecvTimeoutError::Disconnected) => Err(match worker.join() {
            Err(p) => format!(
                "panicked: {}",
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            ),
            Ok(()) => "worker ended without a result".into(),
        }),
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no result within {BOUND:?}")),
    }
}

/// `cases` in release builds (CI: `cargo test --workspace --release`, about 10 s for all);
/// a tenth in debug builds (about 5 times slower per case), so that a plain `cargo test` stays
/// quick.
fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases: if cfg!(debug_assertions) {
            cases / 10
        } else {
            cases
        },
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(10_000, 0x00b0_d1e5))]
    /// 10 000 cases over the shipped bodies (release builds), one to four edits each.
    #[test]
    fn mutated_shipped_bodies_fail_cleanly(
        which in 0..2usize,
        edits in prop::collection::vec(mutation(), 1..=4),
    ) {
        let mut src = SHIPPED[which].to_string();
        for m in &edits {
            src = apply(&src, m);
        }
        if let Err(why) = bounded(src.clone()) {
            prop_assert!(false, "{why}\nsource:\n{src}");
        }
    }
}

proptest! {
    #![proptest_config(config(2_000, 0xa4a))]
    /// The items the shipped bodies lack, mutated the same way.
    #[test]
    fn mutated_arm_fails_cleanly(edits in prop::collection::vec(mutation(), 1..=4)) {
        let mut src = ARM.to_string();
        for m in &edits {
            src = apply(&src, m);
        }
        if let Err(why) = bounded(src.clone()) {
            prop_assert!(false, "{why}\nsource:\n{src}");
        }
    }
}

proptest! {
    #![proptest_config(config(2_000, 0x5_9ace))]
    /// The spatial body, mutated with the same edits and spatial names and items.
    #[test]
    fn mutated_spatial_body_fails_cleanly(edits in prop::collection::vec(spatial_mutation(), 1..=4)) {
        let mut src = CRAFT.to_string();
        for m in &edits {
            src = apply(&src, m);
        }
        if let Err(why) = bounded(src.clone()) {
            prop_assert!(false, "{why}\nsource:\n{src}");
        }
    }
}

/// The seeds themselves pass, and the mutations do what they say on a small input.
#[test]
fn seeds_are_valid_and_mutations_edit() {
    for src in SHIPPED.iter().chain([&ARM]) {
        assert_eq!(check(src), Ok(()));
        dsl::parse_body(Path::new("m.body"), src).expect("a valid seed");
    }
    assert_eq!(check(CRAFT), Ok(()));
    match dsl::parse_declared(Path::new("m.body"), CRAFT) {
        Ok(Declared::Spatial(s)) => assert_eq!(s.appendages.len(), 2),
        other => panic!("the spatial seed: {other:?}"),
    }
    assert_eq!(
        apply("field v: axial", &Mutation::SpatialName(2, 8)),
        "field v: torsion"
    );
    let s = "param a = 2.0;";
    assert_eq!(tokens(s), ["param", " ", "a", " ", "=", " ", "2.0", ";"]);
    assert_eq!(apply(s, &Mutation::Number(0, 5)), "param a = 1e308;");
    assert_eq!(apply(s, &Mutation::Name(1, 0)), "param x = 2.0;");
    assert_eq!(apply(s, &Mutation::DeleteToken(7)), "param a = 2.0");
    assert_eq!(apply(s, &Mutation::SwapTokens(0, 2)), "a param = 2.0;");
    assert_eq!(apply(s, &Mutation::DeleteChar(0)), "aram a = 2.0;");
    assert_eq!(apply(s, &Mutation::DuplicateChar(0)), "pparam a = 2.0;");
    assert_eq!(apply(s, &Mutation::Truncate(5)), "param");
}
