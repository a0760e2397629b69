//! Rust emission: named sets of expressions become functions that fill `&mut` fixed-size
//! `nalgebra` matrices and vectors.
//!
//! Every non-leaf node used more than once in a function becomes one `let` (the arena's
//! hash-consing has already found the sharing), structural zeros are never written except
//! by starting from zeros or from a `const` of the output's state-free entries (all-constant
//! matrices are just that `const`), and literals print with
//! exact round trip. Signatures and hand-written items are assembled with `quote`; the
//! expression trees (most of a file's bytes) are built as `syn` nodes directly (`ast`), so
//! they are not tokenised only to be parsed again before `prettyplease` formats the file. The
//! output is deterministic byte for byte: every order comes from node ids or declaration
//! order.

mod ast;

use crate::expr::{Arena, Id, Node, Sym};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::str::FromStr;
use syn::Expr;

/// Why emission failed (all are generator bugs or degenerate input, never user syntax).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmitError {
    #[error("non-finite constant {value} in `{function}`")]
    NonFinite { function: String, value: f64 },
    #[error("symbol `{symbol}` used in `{function}` is neither an argument nor a constant")]
    UnboundSymbol { function: String, symbol: String },
    #[error("output `{output}` of `{function}` has {got} entries, its shape wants {want}")]
    ShapeMismatch {
        function: String,
        output: String,
        got: usize,
        want: usize,
    },
    #[error("the generated code does not parse: {0}")]
    Syntax(String),
}

/// The shape of an output or argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A returned `f64`.
    Scalar,
    /// `SVector<f64, n>`.
    Vector(usize),
    /// `SMatrix<f64, rows, cols>`, entries given row-major.
    Matrix(usize, usize),
    /// `&[f64]` (arguments only; e.g. load magnitudes).
    Slice(usize),
}

impl Shape {
    pub fn len(&self) -> usize {
        match *self {
            Shape::Scalar => 1,
            Shape::Vector(n) | Shape::Slice(n) => n,
            Shape::Matrix(r, c) => r * c,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A function argument whose components bind symbols (`None`: component unused here).
#[derive(Clone, Debug)]
pub struct Arg {
    pub name: String,
    pub shape: Shape,
    pub syms: Vec<Option<Sym>>,
}

/// A named output: entries row-major.
#[derive(Clone, Debug)]
pub struct Output {
    pub name: String,
    pub shape: Shape,
    pub entries: Vec<Id>,
}

/// One function to emit.
#[derive(Clone, Debug)]
pub struct FnSpec {
    pub name: String,
    pub doc: String,
    pub args: Vec<Arg>,
    pub outputs: Vec<Output>,
}

/// Operation counts of emitted code (what one call costs, before the compiler's own work).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    pub adds: usize,
    pub muls: usize,
    pub divs: usize,
    pub calls: usize,
    pub lets: usize,
}

impl std::ops::AddAssign for OpCount {
    fn add_assign(&mut self, o: OpCount) {
        self.adds += o.adds;
        self.muls += o.muls;
        self.divs += o.divs;
        self.calls += o.calls;
        self.lets += o.lets;
    }
}

impl fmt::Display for OpCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} adds, {} muls, {} divs, {} calls, {} shared subexpressions",
            self.adds, self.muls, self.divs, self.calls, self.lets
        )
    }
}

/// One item of the file: hand-assembled tokens (parsed when the file is rendered) or an item
/// already built as a tree (the emitted functions and their constants).
enum Piece {
    Tokens(TokenStream),
    Built(Box<syn::Item>),
}

/// A generated Rust file under construction.
#[derive(Default)]
pub struct RustModule {
    header: Vec<String>,
    items: Vec<Piece>,
    /// How body constants are spelled in code (`PHI_BAR[2]`), as parsed expressions.
    const_paths: BTreeMap<Sym, Result<Expr, String>>,
    ops: Vec<(String, OpCount)>,
    /// Per function, in the order of `ops`: its operations with nothing shared.
    unshared: Vec<f64>,
    /// Per function: its bytes in the rendered file.
    fn_bytes: Vec<(String, usize)>,
}

/// A float literal that round-trips exactly (`{:?}` is the shortest exact form; it uses an
/// exponent for very large or small magnitudes instead of hundreds of digits).
pub fn float_lit(x: f64) -> Result<TokenStream, f64> {
    let lit = float_literal(x.abs()).ok_or(x)?;
    Ok(if x < 0.0 { quote!(-#lit) } else { quote!(#lit) })
}

/// The literal of a finite non-negative `x` (see [`float_lit`]).
fn float_literal(x: f64) -> Option<Literal> {
    if !x.is_finite() {
        return None;
    }
    let mut s = format!("{x:?}");
    if !s.contains('.') && !s.contains('e') {
        s.push_str(".0");
    }
    if s.contains('e') && !s.contains('.') {
        // `1e-300` is a valid float literal, but keep one form: mantissa with a dot.
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        s = format!("{m}.0e{e}");
    }
    Literal::from_str(&s).ok()
}

/// [`float_lit`] of every value, for the constant `name` (named in the error).
pub fn float_lits(name: &str, values: &[f64]) -> Result<Vec<TokenStream>, EmitError> {
    each_finite(name, values, float_lit)
}

/// `form` of every value, the first non-finite one an error naming the constant `name`.
fn each_finite<T>(
    name: &str,
    values: &[f64],
    form: fn(f64) -> Result<T, f64>,
) -> Result<Vec<T>, EmitError> {
    values
        .iter()
        .map(|&v| form(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|value| EmitError::NonFinite {
            function: name.into(),
            value,
        })
}

fn usize_lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// The type in expression position (`SMatrix::<f64, 3, 3>`).
fn shape_path(shape: Shape) -> TokenStream {
    match shape {
        Shape::Vector(n) => {
            let n = usize_lit(n);
            quote!(SVector::<f64, #n>)
        }
        Shape::Matrix(r, c) => {
            let (r, c) = (usize_lit(r), usize_lit(c));
            quote!(SMatrix::<f64, #r, #c>)
        }
        _ => quote!(f64),
    }
}

fn shape_type(shape: Shape) -> TokenStream {
    match shape {
        Shape::Scalar => quote!(f64),
        Shape::Vector(n) => {
            let n = usize_lit(n);
            quote!(SVector<f64, #n>)
        }
        Shape::Matrix(r, c) => {
            let (r, c) = (usize_lit(r), usize_lit(c));
            quote!(SMatrix<f64, #r, #c>)
        }
        Shape::Slice(_) => quote!([f64]),
    }
}

impl RustModule {
    /// A module whose file starts with the given header lines (`// ` is prepended).
    pub fn new(header: &[String]) -> Self {
        RustModule {
            header: header.to_vec(),
            ..Default::default()
        }
    }

    /// Declares how a constant symbol is written in emitted code.
    pub fn bind_const(&mut self, s: Sym, path: TokenStream) {
        let parsed = match ast::indexed_name(&path) {
            Some(e) => Ok(e),
            None => syn::parse2::<Expr>(path.clone())
                .map_err(|e| format!("constant path `{path}`: {e}")),
        };
        self.const_paths.insert(s, parsed);
    }

    /// Adds hand-assembled items (constants, trait impls).
    pub fn item(&mut self, t: TokenStream) {
        self.items.push(Piece::Tokens(t));
    }

    /// `pub const NAME: f64 = value;` with a doc line.
    pub fn const_scalar(&mut self, name: &str, value: f64, doc: &str) -> Result<(), EmitError> {
        let id = format_ident!("{}", name);
        let v = float_lit(value).map_err(|value| EmitError::NonFinite {
            function: name.into(),
            value,
        })?;
        self.items.push(Piece::Tokens(
            quote! { #[doc = #doc] pub const #id: f64 = #v; },
        ));
        Ok(())
    }

    /// `pub const NAME: [f64; N] = [...];`
    pub fn const_array(&mut self, name: &str, values: &[f64], doc: &str) -> Result<(), EmitError> {
        let id = format_ident!("{}", name);
        let n = usize_lit(values.len());
        let value = array(float_exprs(name, values)?);
        self.const_item(
            quote! { #[doc = #doc] pub const #id: [f64; #n] = 0.0; },
            value,
        )
    }

    /// `pub const NAME: [[f64; C]; R] = [...];` (row-major, as one reads a matrix).
    pub fn const_table(
        &mut self,
        name: &str,
        rows: &[Vec<f64>],
        doc: &str,
    ) -> Result<(), EmitError> {
        let id = format_ident!("{}", name);
        let r = usize_lit(rows.len());
        let c = usize_lit(rows.first().map_or(0, |x| x.len()));
        let rs = rows
            .iter()
            .map(|row| Ok(array(float_exprs(name, row)?)))
            .collect::<Result<Vec<_>, EmitError>>()?;
        self.const_item(
            quote! { #[doc = #doc] pub const #id: [[f64; #c]; #r] = 0.0; },
            array(rs),
        )
    }

    /// The `const` item of `template` (whose value is a placeholder) with `value`: large
    /// tables are built as trees rather than tokens to be parsed again.
    fn const_item(&mut self, template: TokenStream, value: Expr) -> Result<(), EmitError> {
        let mut item: syn::ItemConst = parse(template)?;
        *item.expr = value;
        self.items
            .push(Piece::Built(Box::new(syn::Item::Const(item))));
        Ok(())
    }

    /// Operation counts of every function emitted so far, in order.
    pub fn op_counts(&self) -> &[(String, OpCount)] {
        &self.ops
    }

    /// Total operation count.
    pub fn total_ops(&self) -> OpCount {
        let mut t = OpCount::default();
        for (_, c) in &self.ops {
            t += *c;
        }
        t
    }

    /// Emits one function. Matrices whose entries are all numeric constants become a `const`
    /// item next to the function (named `<FUNCTION>_<OUTPUT>`), which the function copies.
    pub fn function(&mut self, arena: &Arena, spec: &FnSpec) -> Result<OpCount, EmitError> {
        for o in &spec.outputs {
            if o.entries.len() != o.shape.len() {
                return Err(EmitError::ShapeMismatch {
                    function: spec.name.clone(),
                    output: o.name.clone(),
                    got: o.entries.len(),
                    want: o.shape.len(),
                });
            }
        }
        let mut em = FnEmitter::new(arena, spec, &self.const_paths);
        let item = em.emit(&mut self.items)?;
        self.items.push(Piece::Built(Box::new(item)));
        self.ops.push((spec.name.clone(), em.ops));
        self.unshared.push(em.unshared);
        Ok(em.ops)
    }

    /// The formatted file. Takes the items: render a module once.
    pub fn render(&mut self) -> Result<String, EmitError> {
        let mut out = String::new();
        for h in &self.header {
            out.push_str("// ");
            out.push_str(h);
            out.push('\n');
        }
        out.push('\n');
        // Item by item (prettyplease prints a file as its items one after the other), so
        // that each emitted function's share of the file is known.
        self.fn_bytes.clear();
        for piece in std::mem::take(&mut self.items) {
            let (items, function) = match piece {
                Piece::Tokens(t) => {
                    let file: syn::File =
                        syn::parse2(t).map_err(|e| EmitError::Syntax(e.to_string()))?;
                    (file.items, None)
                }
                Piece::Built(item) => {
                    let function = match &*item {
                        syn::Item::Fn(f) => Some(f.sig.ident.to_string()),
                        _ => None,
                    };
                    (vec![*item], function)
                }
            };
            let text = prettyplease::unparse(&syn::File {
                shebang: None,
                frontmatter: None,
                attrs: Vec::new(),
                items,
            });
            if let Some(name) = function {
                self.fn_bytes.push((name, text.len()));
            }
            out.push_str(&text);
        }
        Ok(out)
    }

    /// Per emitted function: its operations as emitted (after sharing), as a tree (every
    /// shared subexpression written out where it is used: before sharing) and its bytes in
    /// the rendered file (0 before [`RustModule::render`]).
    pub fn function_stats(&self) -> Vec<FnStats> {
        self.ops
            .iter()
            .zip(&self.unshared)
            .map(|((name, ops), &unshared)| FnStats {
                name: name.clone(),
                ops: *ops,
                unshared,
                bytes: self
                    .fn_bytes
                    .iter()
                    .find(|(n, _)| n == name)
                    .map_or(0, |(_, b)| *b),
            })
            .collect()
    }
}

/// Size of one emitted function, see [`RustModule::function_stats`].
#[derive(Clone, Debug, PartialEq)]
pub struct FnStats {
    pub name: String,
    pub ops: OpCount,
    /// Arithmetic operations (adds, multiplications, divisions, calls) with nothing shared;
    /// a float because a DAG's tree can be astronomically large.
    pub unshared: f64,
    pub bytes: usize,
}

/// Emission state for one function.
struct FnEmitter<'a> {
    arena: &'a Arena,
    spec: &'a FnSpec,
    const_paths: &'a BTreeMap<Sym, Result<Expr, String>>,
    /// Nodes bound to a local name (`let`s and argument components).
    names: HashMap<Id, Ident>,
    ops: OpCount,
    unshared: f64,
}

impl<'a> FnEmitter<'a> {
    fn new(
        arena: &'a Arena,
        spec: &'a FnSpec,
        const_paths: &'a BTreeMap<Sym, Result<Expr, String>>,
    ) -> Self {
        FnEmitter {
            arena,
            spec,
            const_paths,
            names: HashMap::new(),
            ops: OpCount::default(),
            unshared: 0.0,
        }
    }

    fn emit(&mut self, items: &mut Vec<Piece>) -> Result<syn::Item, EmitError> {
        let a = self.arena;
        let fname = format_ident!("{}", self.spec.name);
        let doc = &self.spec.doc;

        // Entries are state-free (numbers, named body constants and arithmetic, no calls:
        // the compiler can evaluate them in a `const`) or state-dependent; only the latter are
        // computed in the body, so only they are roots.
        let state_free = self.state_free_nodes();
        let mut free_masks: Vec<Vec<bool>> = Vec::new();
        let mut roots = Vec::new();
        for o in &self.spec.outputs {
            let mask: Vec<bool> = o
                .entries
                .iter()
                .map(|&e| matches!(o.shape, Shape::Matrix(..) | Shape::Vector(_)) && state_free[&e])
                .collect();
            roots.extend(
                o.entries
                    .iter()
                    .zip(&mask)
                    .filter(|(e, f)| !**f && !a.is_zero(**e))
                    .map(|(e, _)| *e),
            );
            free_masks.push(mask);
        }

        // Use counts over the DAG (a square or cube counts its base twice or thrice, since it
        // is written as a product).
        let order = a.reachable(&roots);
        let mut uses: HashMap<Id, usize> = HashMap::new();
        for &r in &roots {
            *uses.entry(r).or_default() += 1;
        }
        for &id in &order {
            match a.node(id) {
                Node::Pow(b, k) if (2..=3).contains(&k.abs()) => {
                    *uses.entry(*b).or_default() += k.unsigned_abs() as usize
                }
                n => {
                    for &c in n.children() {
                        *uses.entry(c).or_default() += 1;
                    }
                }
            }
        }

        self.unshared = self.tree_ops(&order, &roots);

        // Arguments: bind the components that are used.
        let mut params = Vec::new();
        let mut body = Vec::new();
        let sym_nodes: HashMap<Sym, Id> = order
            .iter()
            .filter_map(|&id| match a.node(id) {
                Node::Sym(s) => Some((*s, id)),
                _ => None,
            })
            .collect();
        for arg in &self.spec.args {
            let an = format_ident!("{}", arg.name);
            let ty = shape_type(arg.shape);
            let any_used = arg.syms.iter().flatten().any(|s| sym_nodes.contains_key(s));
            let an_used = if any_used {
                an.clone()
            } else {
                format_ident!("_{}", arg.name)
            };
            params.push(match arg.shape {
                Shape::Scalar => quote!(#an_used: f64),
                _ => quote!(#an_used: &#ty),
            });
            for (k, s) in arg.syms.iter().enumerate() {
                let Some(s) = s else { continue };
                let Some(&id) = sym_nodes.get(s) else {
                    continue;
                };
                let local = format_ident!("{}", a.sym_name(*s));
                let k = usize_lit(k);
                body.push(stmt(match arg.shape {
                    Shape::Scalar => quote!(let #local = #an;),
                    _ => quote!(let #local = #an[#k];),
                })?);
                self.names.insert(id, local);
            }
        }

        // Shared subexpressions, in id (topological) order.
        let mut n_lets = 0usize;
        for &id in &order {
            let shared = uses.get(&id).copied().unwrap_or(0) >= 2;
            let leaf = matches!(a.node(id), Node::Const(_) | Node::Sym(_));
            if shared && !leaf {
                let rhs = self.expr(id, 0)?;
                let name = format_ident!("t{}", n_lets);
                n_lets += 1;
                let mut local = stmt(quote!(let #name = 0.0;))?;
                if let syn::Stmt::Local(syn::Local {
                    init: Some(init), ..
                }) = &mut local
                {
                    *init.expr = rhs;
                }
                body.push(local);
                self.names.insert(id, name);
            }
        }
        self.ops.lets = n_lets;

        // Outputs.
        let mut ret = None;
        for (o, mask) in self.spec.outputs.iter().zip(&free_masks) {
            let on = format_ident!("{}", o.name);
            let ty = shape_type(o.shape);
            match o.shape {
                Shape::Scalar => {
                    let e = self.expr(o.entries[0], 0)?;
                    ret = Some(e);
                }
                Shape::Vector(_) | Shape::Matrix(..) => {
                    params.push(quote!(#on: &mut #ty));
                    let cols = match o.shape {
                        Shape::Matrix(_, c) => c,
                        _ => 1,
                    };
                    let all_free = mask.iter().all(|&f| f);
                    let base_nonzero = o
                        .entries
                        .iter()
                        .zip(mask)
                        .any(|(&e, &f)| f && !a.is_zero(e));
                    if base_nonzero {
                        // One copy of a `const` replaces zero-filling and constant writes.
                        let suffix = if all_free { "" } else { "_BASE" };
                        let cname = format_ident!(
                            "{}_{}{}",
                            self.spec.name.to_uppercase(),
                            o.name.to_uppercase(),
                            suffix
                        );
                        let rows = o.entries.len() / cols;
                        let mut columns = Vec::new();
                        for c in 0..cols {
                            let mut col = Vec::new();
                            for r in 0..rows {
                                let k = r * cols + c;
                                if mask[k] {
                                    let saved = std::mem::take(&mut self.names);
                                    let e = self.expr(o.entries[k], 0);
                                    self.names = saved;
                                    col.push(e?);
                                } else {
                                    col.push(ast::lit(Literal::f64_unsuffixed(0.0)));
                                }
                            }
                            columns.push(array(col));
                        }
                        let tpath = shape_path(o.shape);
                        let cdoc = if all_free {
                            format!(
                                "The constant `{}` output of [`{}`].",
                                o.name, self.spec.name
                            )
                        } else {
                            format!(
                                "The state-free entries of the `{}` output of [`{}`] (the others are 0 here and written by the function).",
                                o.name, self.spec.name
                            )
                        };
                        let mut item: syn::ItemConst = parse(quote! {
                            #[doc = #cdoc]
                            pub const #cname: #ty = 0.0;
                        })?;
                        let storage: Expr =
                            parse(quote!(::quasiflex_runtime::nalgebra::ArrayStorage))?;
                        let from: Expr = parse(quote!(#tpath::from_array_storage))?;
                        *item.expr = call(from, vec![call(storage, vec![array(columns)])]);
                        items.push(Piece::Built(Box::new(syn::Item::Const(item))));
                        body.push(stmt(quote!(*#on = #cname;))?);
                    } else if o.entries.iter().any(|&e| a.is_zero(e)) {
                        let tpath = shape_path(o.shape);
                        body.push(stmt(quote!(*#on = #tpath::zeros();))?);
                    }
                    for (k, &e) in o.entries.iter().enumerate() {
                        if mask[k] || a.is_zero(e) {
                            continue;
                        }
                        let v = self.expr(e, 0)?;
                        let idx = match o.shape {
                            Shape::Matrix(..) => {
                                let (r, c) = (usize_lit(k / cols), usize_lit(k % cols));
                                quote!((#r, #c))
                            }
                            _ => {
                                let k = usize_lit(k);
                                quote!(#k)
                            }
                        };
                        let mut assign = stmt(quote!(#on[#idx] = 0.0;))?;
                        if let syn::Stmt::Expr(Expr::Assign(x), _) = &mut assign {
                            *x.right = v;
                        }
                        body.push(assign);
                    }
                }
                Shape::Slice(_) => {
                    return Err(EmitError::ShapeMismatch {
                        function: self.spec.name.clone(),
                        output: o.name.clone(),
                        got: o.entries.len(),
                        want: 0,
                    });
                }
            }
        }
        let sig_ret = if ret.is_some() {
            quote!(-> f64)
        } else {
            quote!()
        };
        if let Some(tail) = ret {
            body.push(syn::Stmt::Expr(tail, None));
        }
        // Inputs and outputs are all parameters; Clippy's default limit is 7.
        let allow = if params.len() > 7 {
            quote!(#[allow(clippy::too_many_arguments)])
        } else {
            quote!()
        };
        let mut f: syn::ItemFn = parse(quote! {
            #[doc = #doc]
            #[inline]
            #allow
            pub fn #fname(#(#params),*) #sig_ret {}
        })?;
        f.block.stmts = body;
        Ok(syn::Item::Fn(f))
    }

    /// The operations of `roots` written as trees, counted as [`FnEmitter::expr`] counts
    /// them (a square or cube repeats its base); `order` is their DAG, children first.
    fn tree_ops(&self, order: &[Id], roots: &[Id]) -> f64 {
        let a = self.arena;
        let mut cost: HashMap<Id, f64> = HashMap::with_capacity(order.len());
        let power = |cost: &HashMap<Id, f64>, b: &Id, k: i32| {
            let k = k.abs();
            if k <= 3 {
                f64::from(k - 1) + f64::from(k) * cost[b]
            } else {
                1.0 + cost[b]
            }
        };
        for &id in order {
            let c = match a.node(id) {
                Node::Const(_) | Node::Sym(_) => 0.0,
                Node::Add(xs) => xs.iter().fold((xs.len() - 1) as f64, |t, x| t + cost[x]),
                Node::Mul(xs) => {
                    let factors: Vec<&Id> =
                        xs.iter().filter(|x| a.as_const(**x).is_none()).collect();
                    let has_coeff = factors.len() < xs.len()
                        && a.as_const(xs[0]).is_some_and(|c| c.abs() != 1.0);
                    let (mut num, mut den, mut inner) = (usize::from(has_coeff), 0usize, 0.0);
                    for f in factors {
                        match a.node(*f) {
                            Node::Pow(b, k) if *k < 0 => {
                                den += 1;
                                inner += power(&cost, b, *k);
                            }
                            _ => {
                                num += 1;
                                inner += cost[f];
                            }
                        }
                    }
                    let muls = num.max(1) - 1 + den.saturating_sub(1);
                    muls as f64 + f64::from(u8::from(den > 0)) + inner
                }
                Node::Pow(b, k) => power(&cost, b, *k) + f64::from(u8::from(*k < 0)),
                Node::Call(_, x) => 1.0 + cost[x],
            };
            cost.insert(id, c);
        }
        roots.iter().fold(0.0, |t, r| t + cost[r])
    }

    /// For every node under the outputs, whether the compiler can evaluate it: no calls, only
    /// constant symbols. One pass over the shared DAG (children precede parents in `reachable`).
    fn state_free_nodes(&self) -> HashMap<Id, bool> {
        let a = self.arena;
        let entries: Vec<Id> = self
            .spec
            .outputs
            .iter()
            .flat_map(|o| o.entries.iter().copied())
            .collect();
        let mut free: HashMap<Id, bool> = HashMap::new();
        for id in a.reachable(&entries) {
            let node = a.node(id);
            let here = match node {
                Node::Call(..) => false,
                Node::Sym(s) => self.const_paths.contains_key(s),
                _ => node.children().iter().all(|c| free[c]),
            };
            free.insert(id, here);
        }
        free
    }

    fn unbound(&self, s: Sym) -> EmitError {
        EmitError::UnboundSymbol {
            function: self.spec.name.clone(),
            symbol: self.arena.sym_name(s).to_string(),
        }
    }

    fn lit(&self, x: f64) -> Result<Expr, EmitError> {
        float_expr(x).map_err(|value| EmitError::NonFinite {
            function: self.spec.name.clone(),
            value,
        })
    }

    /// An atom: a bound name, a constant path, or a parenthesised expression.
    fn atom(&mut self, id: Id) -> Result<Expr, EmitError> {
        self.expr(id, 2)
    }

    /// The tree of `id` in a context of precedence `ctx` (0 sum, 1 product, 2 atom/receiver).
    fn expr(&mut self, id: Id, ctx: u8) -> Result<Expr, EmitError> {
        if let Some(n) = self.names.get(&id) {
            return Ok(ast::name(n));
        }
        let a = self.arena;
        match a.node(id) {
            Node::Const(b) => {
                let x = f64::from_bits(*b);
                let l = self.lit(x)?;
                Ok(if x < 0.0 && ctx > 0 { ast::paren(l) } else { l })
            }
            Node::Sym(s) => match self.const_paths.get(s) {
                Some(Ok(p)) => Ok(p.clone()),
                Some(Err(e)) => Err(EmitError::Syntax(e.clone())),
                None => Err(self.unbound(*s)),
            },
            Node::Add(xs) => {
                let mut t: Option<Expr> = None;
                for &x in xs.iter() {
                    let (neg, mag) = self.split_sign(x);
                    let term = match mag {
                        Some(m) => self.product(m.0, &m.1, 1)?,
                        None => self.expr(x, 1)?,
                    };
                    t = Some(match t {
                        None if neg => ast::neg(term),
                        None => term,
                        Some(acc) => {
                            self.ops.adds += 1;
                            ast::binary(acc, if neg { ast::sub() } else { ast::add() }, term)
                        }
                    });
                }
                let t = t.unwrap_or_else(|| ast::lit(Literal::f64_unsuffixed(0.0)));
                Ok(if ctx > 0 { ast::paren(t) } else { t })
            }
            Node::Mul(xs) => {
                let (c, rest) = match a.as_const(xs[0]) {
                    Some(c) => (c, xs[1..].to_vec()),
                    None => (1.0, xs.to_vec()),
                };
                if c < 0.0 {
                    let inner = ast::neg(self.product(-c, &rest, 1)?);
                    Ok(if ctx > 0 { ast::paren(inner) } else { inner })
                } else {
                    self.product(c, &rest, ctx)
                }
            }
            Node::Pow(b, k) => {
                let k = *k;
                if k < 0 {
                    let den = self.power(*b, -k, 2)?;
                    self.ops.divs += 1;
                    let t = ast::binary(one(), ast::div(), den);
                    return Ok(if ctx > 0 { ast::paren(t) } else { t });
                }
                self.power(*b, k, ctx)
            }
            Node::Call(f, x) => {
                let recv = self.atom(*x)?;
                self.ops.calls += 1;
                Ok(ast::method(recv, format_ident!("{}", f.name()), Vec::new()))
            }
        }
    }

    /// `b^k` for `k ≥ 1`: products for squares and cubes (the base is a `let` or a leaf then,
    /// see the use counts), `powi` beyond.
    fn power(&mut self, b: Id, k: i32, ctx: u8) -> Result<Expr, EmitError> {
        let base = self.atom(b)?;
        if k == 1 {
            return Ok(base);
        }
        if k <= 3 {
            self.ops.muls += (k - 1) as usize;
            let mut t = base.clone();
            for _ in 1..k {
                t = ast::binary(t, ast::mul(), base.clone());
            }
            return Ok(if ctx > 1 { ast::paren(t) } else { t });
        }
        self.ops.calls += 1;
        Ok(ast::method(
            base,
            format_ident!("powi"),
            vec![ast::lit(Literal::i32_unsuffixed(k))],
        ))
    }

    /// `(true, Some((|c|, factors)))` for a product with a negative coefficient or a negative
    /// constant.
    fn split_sign(&self, id: Id) -> (bool, Option<(f64, Vec<Id>)>) {
        let a = self.arena;
        if self.names.contains_key(&id) {
            return (false, None);
        }
        match a.node(id) {
            Node::Mul(xs) => match a.as_const(xs[0]) {
                Some(c) if c < 0.0 => (true, Some((-c, xs[1..].to_vec()))),
                _ => (false, None),
            },
            Node::Const(b) if f64::from_bits(*b) < 0.0 => {
                (true, Some((-f64::from_bits(*b), vec![])))
            }
            _ => (false, None),
        }
    }

    /// `c * f1 * f2 / (d1 * d2)` for a non-negative `c`.
    fn product(&mut self, c: f64, factors: &[Id], ctx: u8) -> Result<Expr, EmitError> {
        let a = self.arena;
        let mut num = Vec::new();
        let mut den = Vec::new();
        if c != 1.0 || factors.is_empty() {
            num.push(self.lit(c)?);
        }
        for &f in factors {
            match a.node(f) {
                Node::Pow(b, k) if *k < 0 && !self.names.contains_key(&f) => {
                    den.push(self.power(*b, -k, 2)?);
                }
                _ => num.push(self.expr(f, 1)?),
            }
        }
        if num.is_empty() {
            num.push(one());
        }
        self.ops.muls += num.len().saturating_sub(1) + den.len().saturating_sub(1);
        let mut it = num.into_iter();
        let mut t = it.next().unwrap_or_else(one);
        for n in it {
            t = ast::binary(t, ast::mul(), n);
        }
        if !den.is_empty() {
            self.ops.divs += 1;
            let mut it = den.into_iter();
            let mut d = it.next().unwrap_or_else(one);
            let several = it.len() > 0;
            for n in it {
                d = ast::binary(d, ast::mul(), n);
            }
            if several {
                d = ast::paren(d);
            }
            t = ast::binary(t, ast::div(), d);
        }
        let multi = factors.len() + usize::from(c != 1.0) > 1;
        Ok(if ctx > 1 && multi { ast::paren(t) } else { t })
    }
}

fn one() -> Expr {
    ast::lit(Literal::f64_unsuffixed(1.0))
}

/// [`float_expr`] of every value, for the constant `name` (named in the error).
fn float_exprs(name: &str, values: &[f64]) -> Result<Vec<Expr>, EmitError> {
    each_finite(name, values, float_expr)
}

/// [`float_lit`] as an expression tree.
fn float_expr(x: f64) -> Result<Expr, f64> {
    let l = float_literal(x.abs()).ok_or(x)?;
    let e = ast::lit(l);
    Ok(if x < 0.0 { ast::neg(e) } else { e })
}

fn parse<T: syn::parse::Parse>(t: TokenStream) -> Result<T, EmitError> {
    syn::parse2(t).map_err(|e| EmitError::Syntax(e.to_string()))
}

fn stmt(t: TokenStream) -> Result<syn::Stmt, EmitError> {
    parse(t)
}

fn array(elems: Vec<Expr>) -> Expr {
    Expr::Array(syn::ExprArray {
        attrs: Vec::new(),
        bracket_token: Default::default(),
        elems: elems.into_iter().collect(),
    })
}

fn call(func: Expr, args: Vec<Expr>) -> Expr {
    Expr::Call(syn::ExprCall {
        attrs: Vec::new(),
        func: Box::new(func),
        paren_token: Default::default(),
        args: args.into_iter().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip_and_never_print_hundreds_of_digits() {
        for x in [1e-300, 2.5, 0.1, 1e21, 123456789.125, 5e-324, -3.0] {
            let s = float_lit(x).unwrap().to_string().replace(' ', "");
            assert!(s.len() < 30, "{s}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s}");
        }
        assert!(float_lit(f64::NAN).is_err());
        assert!(float_lit(f64::INFINITY).is_err());
    }

    #[test]
    fn shared_nodes_become_lets_and_zeros_are_not_written() {
        let mut a = Arena::new();
        let x = a.symbol("x");
        let y = a.symbol("y");
        let xe = a.sym(x);
        let ye = a.sym(y);
        let s = a.add2(xe, ye);
        let sn = a.sin(s);
        let e1 = a.mul2(sn, xe);
        let e2 = a.mul2(sn, ye);
        let z = a.zero();
        let mut m = RustModule::new(&["test".into()]);
        let ops = m
            .function(
                &a,
                &FnSpec {
                    name: "f".into(),
                    doc: "doc".into(),
                    args: vec![Arg {
                        name: "v".into(),
                        shape: Shape::Vector(2),
                        syms: vec![Some(x), Some(y)],
                    }],
                    outputs: vec![Output {
                        name: "out".into(),
                        shape: Shape::Vector(3),
                        entries: vec![e1, z, e2],
                    }],
                },
            )
            .unwrap();
        let text = m.render().unwrap();
        assert!(text.contains("let t0 = (x + y).sin();"), "{text}");
        assert!(
            text.contains("*out = SVector::<f64, 3>::zeros();"),
            "{text}"
        );
        assert!(!text.contains("out[1]"), "{text}");
        assert_eq!(ops.calls, 1);
        assert_eq!(ops.lets, 1);

        // Shared: one add, one sin, two muls. Written out: (x + y).sin() twice, each times a
        // symbol: two adds, two sins, two muls. The function's bytes are its slice of the file.
        let stats = m.function_stats();
        assert_eq!(stats.len(), 1);
        assert_eq!(ops.adds + ops.muls + ops.divs + ops.calls, 4);
        assert_eq!(stats[0].unshared, 6.0);
        let start = text
            .find("///doc")
            .or_else(|| text.find("/// doc"))
            .unwrap();
        assert_eq!(stats[0].bytes, text.len() - start, "{text}");
    }
}
