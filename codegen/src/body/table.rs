//! Modal tables: an appendage's nodes, lumped masses and mode shapes exported from a
//! finite-element model, as CSV an exporter writes in a few lines.
//!
//! ```text
//! # comment lines start with `#`; blank lines are skipped
//! s, mass, polar_mass_moment, transverse_y, transverse_y, transverse_z, torsion
//! frequency_rad_s, , , 3.4917, 21.882, 1.1042, 28.634
//! 0.0, 0.1, 0.0133, 0.0, 0.0, 0.0, 0.0
//! 0.2, 0.2, 0.0267, 0.0021, -0.0125, 0.0021, 0.0524
//! ..
//! ```
//!
//! The header names the columns: `s` (the node's line coordinate, m, in the appendage's
//! `line`), `mass` (its lumped mass, kg), optionally `polar_mass_moment` (its lumped polar mass
//! moment about the line's axis, kg m², needed by torsion columns), then one column per mode,
//! named by its one field kind: `transverse_x|y|z` (displacement along that body axis, m per
//! unit coordinate), `torsion` (rotation about the line's axis, rad) or `axial` (along it). A
//! mode moving the line in more than one of these at once (a coupled FE mode) cannot be
//! written: each column is one kind. Then either one row `frequency_rad_s` or `frequency_hz`
//! (one per mode, positive: the appendage is clamped at its root), giving `K = diag(ω_k² m_k)`
//! with `m_k = Σ_j m_j φ_kj²` (torsion: `Σ_j J_j ψ_kj²`), or one `stiffness` row per mode (the
//! modal stiffness matrix's rows, symmetric positive definite); their `s`, `mass` and polar
//! cells are empty. Then one row per node, `s` strictly increasing. Shapes are used as given
//! (not normalised). Every problem is reported at its line and column of the table, all at
//! once.

use super::eval::shown;
use crate::error::SourceError;
use crate::spec::{Axis, FieldKind, SrcSpan};

/// The motion a mode column describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColumnKind {
    pub kind: FieldKind,
    /// For transverse columns the body axis of the displacement (unused otherwise).
    pub axis: Axis,
}

impl ColumnKind {
    /// The header name, `transverse_y`, `torsion`, `axial`.
    pub fn name(self) -> &'static str {
        match (self.kind, self.axis) {
            (FieldKind::Transverse, Axis::X) => "transverse_x",
            (FieldKind::Transverse, Axis::Y) => "transverse_y",
            (FieldKind::Transverse, Axis::Z) => "transverse_z",
            (FieldKind::Torsion, _) => "torsion",
            (FieldKind::Axial, _) => "axial",
        }
    }

    fn parse(s: &str) -> Option<ColumnKind> {
        let t = |axis| ColumnKind {
            kind: FieldKind::Transverse,
            axis,
        };
        Some(match s {
            "transverse_x" => t(Axis::X),
            "transverse_y" => t(Axis::Y),
            "transverse_z" => t(Axis::Z),
            "torsion" => ColumnKind {
                kind: FieldKind::Torsion,
                axis: Axis::X,
            },
            "axial" => ColumnKind {
                kind: FieldKind::Axial,
                axis: Axis::X,
            },
            _ => return None,
        })
    }
}

/// One mode: its kind, its value at every node, where its header cell is.
#[derive(Clone, Debug, PartialEq)]
pub struct TableMode {
    pub kind: ColumnKind,
    pub values: Vec<f64>,
    pub header: SrcSpan,
}

/// Where the stiffness comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum TableStiffness {
    /// Circular frequencies, rad/s (a `frequency_hz` row is converted), one per mode.
    Frequencies(Vec<f64>),
    /// The modal stiffness matrix, one row per mode.
    Matrix(Vec<Vec<f64>>),
}

/// A parsed modal table (checked on its own; against its appendage in `body::spatial`).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalTable {
    /// Node positions along the line, strictly increasing.
    pub s: Vec<f64>,
    /// Where each node's `s` cell is.
    pub s_cells: Vec<SrcSpan>,
    /// Lumped masses, kg (≥ 0, positive in sum).
    pub mass: Vec<f64>,
    /// Lumped polar mass moments, kg m² (≥ 0), when the column is there.
    pub polar: Option<Vec<f64>>,
    pub modes: Vec<TableMode>,
    pub stiffness: TableStiffness,
    /// The label cell of the frequency row or the first stiffness row.
    pub stiffness_span: SrcSpan,
}

/// A cell: its trimmed text and its span (the trimmed text's, or the empty place of an
/// empty cell).
struct Cell<'a> {
    text: &'a str,
    span: SrcSpan,
}

/// The cells of one line starting at byte `start` of the file, on line `line`.
fn cells(line_text: &str, start: usize, line: usize) -> Vec<Cell<'_>> {
    let mut out = Vec::new();
    let mut from = 0;
    for piece in line_text.split(',') {
        let lead = piece.len() - piece.trim_start().len();
        let text = piece.trim();
        let at = from + lead;
        let column = line_text[..at].chars().count() + 1;
        out.push(Cell {
            text,
            span: SrcSpan {
                start: start + at,
                end: start + at + text.len(),
                line,
                column,
            },
        });
        from += piece.len() + 1;
    }
    out
}

/// The empty span just after a line's last character (where a missing cell goes).
fn line_end(line_text: &str, start: usize, line: usize) -> SrcSpan {
    SrcSpan {
        start: start + line_text.len(),
        end: start + line_text.len(),
        line,
        column: line_text.chars().count() + 1,
    }
}

/// The span of the first byte that is not UTF-8 in `bytes`, if any.
pub fn invalid_utf8(bytes: &[u8]) -> Option<SrcSpan> {
    let e = std::str::from_utf8(bytes).err()?;
    let good = &bytes[..e.valid_up_to()];
    let text = std::str::from_utf8(good).unwrap_or("");
    let line_start = text.rfind('\n').map_or(0, |i| i + 1);
    Some(SrcSpan {
        start: e.valid_up_to(),
        end: e.valid_up_to(),
        line: text.matches('\n').count() + 1,
        column: text[line_start..].chars().count() + 1,
    })
}

fn number(c: &Cell, what: &str, err: &mut SourceError) -> Option<f64> {
    match c.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Some(v),
        Ok(_) => {
            err.push(
                c.span,
                format!("{what} must be a finite number, not `{}`", c.text),
            );
            None
        }
        Err(_) if c.text.is_empty() => {
            err.push(c.span, format!("{what} is missing: the cell is empty"));
            None
        }
        Err(_) => {
            err.push(
                c.span,
                format!(
                    "{what} is not a number: `{}` (write a decimal number such as `0.25` or \
                     `-1.5e-3`)",
                    c.text
                ),
            );
            None
        }
    }
}

/// Column names of the nodes' part of the header, in order.
const NODE_COLUMNS: [&str; 3] = ["s", "mass", "polar_mass_moment"];

const EXAMPLE_HEADER: &str = "`s, mass, polar_mass_moment, transverse_y, transverse_z, torsion`";

/// Parses and checks a table's text (`path` is the name in messages).
pub fn parse_table(path: &std::path::Path, text: &str) -> Result<ModalTable, SourceError> {
    let mut err = SourceError::new(path, text);
    // Lines that carry data, with their byte offset and 1-based number.
    let mut lines = Vec::new();
    let mut offset = 0;
    for (i, raw) in text.split('\n').enumerate() {
        let l = raw.strip_suffix('\r').unwrap_or(raw);
        let t = l.trim();
        if !t.is_empty() && !t.starts_with('#') {
            lines.push((l, offset, i + 1));
        }
        offset += raw.len() + 1;
    }
    let end = SrcSpan {
        start: text.len(),
        end: text.len(),
        line: text.matches('\n').count() + 1,
        column: 1,
    };
    let Some(&(hl, hs, hn)) = lines.first() else {
        err.push(
            end,
            format!(
                "the modal table is empty; its first row names the columns, as in {EXAMPLE_HEADER}"
            ),
        );
        return Err(err);
    };
    let header = cells(hl, hs, hn);
    // Node columns, then mode columns.
    let mut node_cols = 0;
    for (k, want) in NODE_COLUMNS.iter().enumerate() {
        match header.get(k) {
            Some(c) if c.text == *want => node_cols += 1,
            Some(c) if k < 2 => {
                err.push(
                    c.span,
                    format!(
                        "expected the column `{want}` here, found `{}`; the header starts \
                         `s, mass` (then optionally `polar_mass_moment`) and names one column \
                         per mode, as in {EXAMPLE_HEADER}",
                        c.text
                    ),
                );
                return Err(err);
            }
            _ => break,
        }
    }
    let has_polar = node_cols == 3;
    let mut modes: Vec<TableMode> = Vec::new();
    for c in &header[node_cols..] {
        match ColumnKind::parse(c.text) {
            Some(kind) => modes.push(TableMode {
                kind,
                values: Vec::new(),
                header: c.span,
            }),
            None => err.push(
                c.span,
                format!(
                    "unknown mode column `{}`; a mode column names its one field kind: \
                     `transverse_x`, `transverse_y`, `transverse_z`, `torsion` or `axial` (a \
                     mode coupling several kinds cannot be tabulated: each column is one kind)",
                    c.text
                ),
            ),
        }
    }
    if header.len() == node_cols && err.is_empty() {
        err.push(
            line_end(hl, hs, hn),
            format!("the table has no mode column; name one per mode after `s, mass`, as in {EXAMPLE_HEADER}"),
        );
    }
    if !has_polar && let Some(m) = modes.iter().find(|m| m.kind.kind == FieldKind::Torsion) {
        err.push(
            m.header,
            "a torsion mode needs the nodes' polar mass moments: add the column \
             `polar_mass_moment` (kg m^2 per node) after `mass`",
        );
    }
    if !err.is_empty() {
        return Err(err);
    }
    let width = header.len();
    let nm = modes.len();
    let mut freqs: Option<(Vec<f64>, bool)> = None;
    let mut matrix: Vec<Vec<f64>> = Vec::new();
    let mut label_span = None;
    let (mut s, mut s_cells, mut mass, mut polar) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &(l, start, n) in &lines[1..] {
        let row = cells(l, start, n);
        if row.len() != width {
            let at = if row.len() > width {
                row[width].span
            } else {
                line_end(l, start, n)
            };
            err.push(
                at,
                format!(
                    "this row has {} cells, the header {width}: every row has one cell per \
                     column (empty node cells in the `frequency_..` and `stiffness` rows)",
                    row.len()
                ),
            );
            continue;
        }
        let label = row[0].text;
        if matches!(label, "frequency_rad_s" | "frequency_hz" | "stiffness") {
            let kind_seen = if freqs.is_some() {
                Some("a frequency row")
            } else if !matrix.is_empty() {
                Some("stiffness rows")
            } else {
                None
            };
            if !s.is_empty() {
                err.push(
                    row[0].span,
                    format!("`{label}` after the nodes' rows: the frequency or stiffness rows come right after the header"),
                );
                continue;
            }
            let is_matrix = label == "stiffness";
            if let Some(seen) = kind_seen
                && (!is_matrix || freqs.is_some())
            {
                err.push(
                    row[0].span,
                    format!(
                        "the table already has {seen}; give either one `frequency_rad_s` (or \
                         `frequency_hz`) row or one `stiffness` row per mode"
                    ),
                );
                continue;
            }
            label_span.get_or_insert(row[0].span);
            for c in &row[1..node_cols] {
                if !c.text.is_empty() {
                    err.push(
                        c.span,
                        format!("the `{label}` row has no node values: leave this cell empty"),
                    );
                }
            }
            let vals: Vec<Option<f64>> = row[node_cols..]
                .iter()
                .zip(&modes)
                .enumerate()
                .map(|(k, (c, _))| number(c, &format!("`{label}` of mode {}", k + 1), &mut err))
                .collect();
            if is_matrix {
                matrix.push(vals.iter().map(|v| v.unwrap_or(f64::NAN)).collect());
            } else {
                let hz = label == "frequency_hz";
                let mut out = Vec::new();
                for (c, v) in row[node_cols..].iter().zip(&vals) {
                    if let Some(v) = *v {
                        if v <= 0.0 {
                            err.push(
                                c.span,
                                format!(
                                    "a modal frequency must be positive (it is {}): the \
                                     appendage is clamped at its root, its rigid motion is the \
                                     body's own",
                                    shown(v)
                                ),
                            );
                        }
                        out.push(if hz {
                            2.0 * std::f64::consts::PI * v
                        } else {
                            v
                        });
                    }
                }
                freqs = Some((out, hz));
            }
            continue;
        }
        let Some(sv) = number(&row[0], "the node's `s`", &mut err) else {
            continue;
        };
        if let Some(&prev) = s.last()
            && sv <= prev
        {
            err.push(
                row[0].span,
                format!(
                    "the nodes' `s` must increase from row to row ({} follows {})",
                    shown(sv),
                    shown(prev)
                ),
            );
        }
        s.push(sv);
        s_cells.push(row[0].span);
        let m = number(&row[1], "the node's `mass`", &mut err).unwrap_or(0.0);
        if m < 0.0 {
            err.push(
                row[1].span,
                format!("a lumped mass must not be negative (it is {})", shown(m)),
            );
        }
        mass.push(m);
        if has_polar {
            let j = number(&row[2], "the node's `polar_mass_moment`", &mut err).unwrap_or(0.0);
            if j < 0.0 {
                err.push(
                    row[2].span,
                    format!(
                        "a lumped polar mass moment must not be negative (it is {})",
                        shown(j)
                    ),
                );
            }
            polar.push(j);
        }
        for (k, (c, mode)) in row[node_cols..].iter().zip(&mut modes).enumerate() {
            let v = number(c, &format!("the value of mode {}", k + 1), &mut err);
            mode.values.push(v.unwrap_or(0.0));
        }
    }
    let last = lines.last().map_or(end, |&(l, st, n)| line_end(l, st, n));
    if s.len() < 2 && err.is_empty() {
        err.push(
            last,
            format!(
                "the table has {} node row(s); an appendage needs at least two nodes, the \
                 first at its line's start and the last at its end",
                s.len()
            ),
        );
    }
    if err.is_empty() && mass.iter().sum::<f64>() <= 0.0 {
        err.push(
            s_cells[0],
            "the nodes' lumped masses are all zero: the appendage needs mass",
        );
    }
    let stiffness = match (freqs, matrix.is_empty()) {
        (Some((f, _)), _) => TableStiffness::Frequencies(f),
        (None, false) => {
            let at = label_span.unwrap_or(end);
            if matrix.len() != nm {
                err.push(
                    at,
                    format!(
                        "the table has {} `stiffness` row(s) and {nm} mode(s): give one row per \
                         mode",
                        matrix.len()
                    ),
                );
            } else if err.is_empty() {
                let scale = (0..nm).fold(0.0f64, |m, i| m.max(matrix[i][i].abs()));
                let symmetric = (0..nm)
                    .all(|i| (0..nm).all(|j| (matrix[i][j] - matrix[j][i]).abs() <= 1e-12 * scale));
                if !symmetric {
                    err.push(at, "the modal stiffness matrix must be symmetric");
                } else if super::cholesky(&matrix).is_none() {
                    err.push(
                        at,
                        "the modal stiffness matrix must be positive definite: the appendage \
                         is clamped at its root, every mode stores strain energy",
                    );
                }
            }
            TableStiffness::Matrix(matrix)
        }
        (None, true) => {
            if err.is_empty() {
                err.push(
                    lines.get(1).map_or(last, |&(_, st, n)| SrcSpan {
                        start: st,
                        end: st,
                        line: n,
                        column: 1,
                    }),
                    "the table gives no stiffness: after the header add a row \
                     `frequency_rad_s, , , ω_1, ω_2, ..` (or `frequency_hz`), or one row \
                     `stiffness, , , k_i1, k_i2, ..` per mode",
                );
            }
            TableStiffness::Matrix(Vec::new())
        }
    };
    if !err.is_empty() {
        return Err(err);
    }
    Ok(ModalTable {
        s,
        s_cells,
        mass,
        polar: has_polar.then_some(polar),
        modes,
        stiffness,
        stiffness_span: label_span.unwrap_or(end),
    })
}

/// Writes a table in the format [`parse_table`] reads: `comment` lines (each prefixed with
/// `# `), the header, a `frequency_rad_s` row, one row per node. Numbers are written with
/// Rust's shortest round-trip form, so parsing gives back the same `f64`s.
pub fn write_table(
    comment: &[&str],
    s: &[f64],
    mass: &[f64],
    polar: Option<&[f64]>,
    modes: &[(ColumnKind, Vec<f64>)],
    frequencies_rad_s: &[f64],
) -> String {
    let mut out = String::new();
    for c in comment {
        out.push_str(&format!("# {c}\n"));
    }
    let mut head = vec!["s", "mass"];
    if polar.is_some() {
        head.push("polar_mass_moment");
    }
    head.extend(modes.iter().map(|(k, _)| k.name()));
    out.push_str(&head.join(", "));
    out.push('\n');
    let blanks = if polar.is_some() { ", , , " } else { ", , " };
    out.push_str("frequency_rad_s");
    out.push_str(blanks);
    let f: Vec<String> = frequencies_rad_s.iter().map(|v| format!("{v:?}")).collect();
    out.push_str(&f.join(", "));
    out.push('\n');
    for j in 0..s.len() {
        let mut row = vec![format!("{:?}", s[j]), format!("{:?}", mass[j])];
        if let Some(p) = polar {
            row.push(format!("{:?}", p[j]));
        }
        row.extend(modes.iter().map(|(_, v)| format!("{:?}", v[j])));
        out.push_str(&row.join(", "));
        out.push('\n');
    }
    out
}
