//! The symbolic engine: a hash-consed arena of expression nodes.
//!
//! Every node lives once in an [`Arena`]; building the same expression twice returns the same
//! [`Id`], so common subexpressions are shared by construction and code emission only has to
//! decide which shared nodes deserve a `let`. Children are always created before their
//! parents, so ids are a topological order (evaluation and emission walk them ascending).
//!
//! Canonical forms are enforced on construction: sums and products are n-ary, flattened and
//! sorted by id, like terms (`x + x = 2*x`) and like factors (`x*x = x^2`) are collected,
//! constants are folded, and 0/1 identities applied. Nothing more: no expansion unless asked
//! for ([`Arena::expand`]), no trigonometric identities beyond [`Arena::reduce_sin_squares`].
//! Determinism: no output order is ever taken from a hash map.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::hash::BuildHasherDefault;

/// A node of the arena. Ids grow with creation, so a node's children have smaller ids.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(u32);

impl Id {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A symbol (a named scalar: a state, an input, a body constant).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Sym(u32);

impl Sym {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Elementary functions the engine knows (all that admissible functions and rotations need).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Fun {
    Sin,
    Cos,
    Sqrt,
    Sinh,
    Cosh,
    Exp,
}

impl Fun {
    pub fn name(self) -> &'static str {
        match self {
            Fun::Sin => "sin",
            Fun::Cos => "cos",
            Fun::Sqrt => "sqrt",
            Fun::Sinh => "sinh",
            Fun::Cosh => "cosh",
            Fun::Exp => "exp",
        }
    }

    pub fn apply(self, x: f64) -> f64 {
        match self {
            Fun::Sin => x.sin(),
            Fun::Cos => x.cos(),
            Fun::Sqrt => x.sqrt(),
            Fun::Sinh => x.sinh(),
            Fun::Cosh => x.cosh(),
            Fun::Exp => x.exp(),
        }
    }
}

/// The node kinds. Invariants (checked by [`Arena::check`]):
/// `Add`/`Mul` have at least two operands, sorted by id, at most one constant which comes first
/// (and is not 0 in a sum, not 0 or 1 in a product); no operand of a sum is a sum, no operand
/// of a product is a product; `Pow` has an exponent other than 0 and 1 and a base that is not
/// a constant, product or power.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// An `f64` by its bits (`-0.0` is stored as `0.0`).
    Const(u64),
    Sym(Sym),
    Add(Box<[Id]>),
    Mul(Box<[Id]>),
    Pow(Id, i32),
    Call(Fun, Id),
}

impl Node {
    /// The node's children, in order.
    pub fn children(&self) -> &[Id] {
        match self {
            Node::Const(_) | Node::Sym(_) => &[],
            Node::Add(xs) | Node::Mul(xs) => xs,
            Node::Pow(b, _) | Node::Call(_, b) => std::slice::from_ref(b),
        }
    }
}

type FixedState = BuildHasherDefault<std::collections::hash_map::DefaultHasher>;

/// The expression arena: nodes, the memo table for hash-consing, the symbol table and the
/// derivative cache.
#[derive(Clone, Default)]
pub struct Arena {
    nodes: Vec<Node>,
    memo: HashMap<Node, Id, FixedState>,
    sym_names: Vec<String>,
    sym_by_name: HashMap<String, Sym, FixedState>,
    /// Free symbols of each node as a bit set (words of 64 symbols).
    free: Vec<Box<[u64]>>,
    diff_memo: HashMap<(Id, Sym), Id, FixedState>,
}

impl std::fmt::Debug for Arena {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Arena({} nodes, {} symbols)",
            self.nodes.len(),
            self.sym_names.len()
        )
    }
}

/// `x^k` for `k ≥ 1` as the emitted code computes it: products for squares and cubes.
fn pow_pos(x: f64, k: i32) -> f64 {
    match k {
        1 => x,
        2 => x * x,
        3 => x * x * x,
        _ => x.powi(k),
    }
}

fn norm_bits(x: f64) -> u64 {
    if x == 0.0 {
        0.0f64.to_bits()
    } else {
        x.to_bits()
    }
}

impl Arena {
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes created so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    pub fn n_syms(&self) -> usize {
        self.sym_names.len()
    }

    pub fn sym_name(&self, s: Sym) -> &str {
        &self.sym_names[s.index()]
    }

    /// The symbol called `name`, if one was declared.
    pub fn find_sym(&self, name: &str) -> Option<Sym> {
        self.sym_by_name.get(name).copied()
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.memo.get(&node) {
            return id;
        }
        let mut free: Vec<u64> = Vec::new();
        match &node {
            Node::Sym(s) => {
                let w = s.index() / 64;
                free.resize(w + 1, 0);
                free[w] |= 1 << (s.index() % 64);
            }
            _ => {
                for c in node.children() {
                    let cf = &self.free[c.index()];
                    if cf.len() > free.len() {
                        free.resize(cf.len(), 0);
                    }
                    for (a, b) in free.iter_mut().zip(cf.iter()) {
                        *a |= *b;
                    }
                }
            }
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("expression arena exceeds 2^32 nodes"));
        self.nodes.push(node.clone());
        self.free.push(free.into_boxed_slice());
        self.memo.insert(node, id);
        id
    }

    // ---------------------------------------------------------------- construction

    /// A constant. Non-finite values are allowed in the arena (a fold may produce them); the
    /// emitter refuses to print them.
    pub fn num(&mut self, x: f64) -> Id {
        self.intern(Node::Const(norm_bits(x)))
    }

    pub fn zero(&mut self) -> Id {
        self.num(0.0)
    }

    pub fn one(&mut self) -> Id {
        self.num(1.0)
    }

    /// Declares (or finds) the symbol `name` and returns it.
    pub fn symbol(&mut self, name: &str) -> Sym {
        if let Some(&s) = self.sym_by_name.get(name) {
            return s;
        }
        let s = Sym(u32::try_from(self.sym_names.len()).expect("too many symbols"));
        self.sym_names.push(name.to_string());
        self.sym_by_name.insert(name.to_string(), s);
        s
    }

    /// The expression consisting of symbol `s`.
    pub fn sym(&mut self, s: Sym) -> Id {
        self.intern(Node::Sym(s))
    }

    /// Declares symbol `name` and returns its expression.
    pub fn var(&mut self, name: &str) -> Id {
        let s = self.symbol(name);
        self.sym(s)
    }

    /// The value of a constant node.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(*b)),
            _ => None,
        }
    }

    pub fn is_zero(&self, id: Id) -> bool {
        self.as_const(id) == Some(0.0)
    }

    /// Splits a term into (numeric coefficient, rest): `3*x*y` → (3, `x*y`).
    fn split_coeff(&mut self, id: Id) -> (f64, Option<Id>) {
        match self.node(id).clone() {
            Node::Const(b) => (f64::from_bits(b), None),
            Node::Mul(xs) => match self.as_const(xs[0]) {
                Some(c) => {
                    let rest = if xs.len() == 2 {
                        xs[1]
                    } else {
                        self.intern(Node::Mul(xs[1..].to_vec().into_boxed_slice()))
                    };
                    (c, Some(rest))
                }
                None => (1.0, Some(id)),
            },
            _ => (1.0, Some(id)),
        }
    }

    /// `c * base` for a base that is not a constant, kept canonical.
    fn scale(&mut self, c: f64, base: Id) -> Id {
        if c == 1.0 {
            return base;
        }
        let cid = self.num(c);
        let mut ops = vec![cid];
        match self.node(base) {
            Node::Mul(xs) => ops.extend_from_slice(xs),
            _ => ops.push(base),
        }
        self.intern(Node::Mul(ops.into_boxed_slice()))
    }

    /// The n-ary sum of `terms`, canonical.
    pub fn add(&mut self, terms: &[Id]) -> Id {
        let mut flat = Vec::with_capacity(terms.len());
        for &t in terms {
            match self.node(t) {
                Node::Add(xs) => flat.extend_from_slice(xs),
                _ => flat.push(t),
            }
        }
        let mut constant = 0.0;
        let mut by_base: BTreeMap<Id, f64> = BTreeMap::new();
        for t in flat {
            match self.split_coeff(t) {
                (c, None) => constant += c,
                (c, Some(b)) => *by_base.entry(b).or_insert(0.0) += c,
            }
        }
        let mut ops = Vec::with_capacity(by_base.len() + 1);
        for (b, c) in by_base {
            if c != 0.0 {
                ops.push(self.scale(c, b));
            }
        }
        ops.sort();
        if constant != 0.0 || !constant.is_finite() {
            let k = self.num(constant);
            ops.insert(0, k);
        }
        match ops.len() {
            0 => self.zero(),
            1 => ops[0],
            _ => self.intern(Node::Add(ops.into_boxed_slice())),
        }
    }

    pub fn add2(&mut self, a: Id, b: Id) -> Id {
        self.add(&[a, b])
    }

    /// The n-ary product of `factors`, canonical.
    pub fn mul(&mut self, factors: &[Id]) -> Id {
        let mut flat = Vec::with_capacity(factors.len());
        for &f in factors {
            match self.node(f) {
                Node::Mul(xs) => flat.extend_from_slice(xs),
                _ => flat.push(f),
            }
        }
        let mut constant = 1.0;
        let mut by_base: BTreeMap<Id, i32> = BTreeMap::new();
        for f in flat {
            match self.node(f) {
                Node::Const(b) => constant *= f64::from_bits(*b),
                Node::Pow(b, k) => *by_base.entry(*b).or_insert(0) += *k,
                _ => *by_base.entry(f).or_insert(0) += 1,
            }
        }
        if constant == 0.0 {
            return self.zero();
        }
        let mut ops = Vec::with_capacity(by_base.len() + 1);
        for (b, k) in by_base {
            match k {
                0 => {}
                1 => ops.push(b),
                _ => ops.push(self.intern(Node::Pow(b, k))),
            }
        }
        ops.sort();
        if ops.is_empty() {
            return self.num(constant);
        }
        if ops.len() == 1 && constant == 1.0 {
            return ops[0];
        }
        if constant != 1.0 {
            let k = self.num(constant);
            ops.insert(0, k);
        }
        self.intern(Node::Mul(ops.into_boxed_slice()))
    }

    pub fn mul2(&mut self, a: Id, b: Id) -> Id {
        self.mul(&[a, b])
    }

    pub fn neg(&mut self, a: Id) -> Id {
        let m1 = self.num(-1.0);
        self.mul(&[m1, a])
    }

    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let ib = self.pow(b, -1);
        self.mul(&[a, ib])
    }

    /// `c * a` for a numeric `c`.
    pub fn scaled(&mut self, c: f64, a: Id) -> Id {
        let k = self.num(c);
        self.mul(&[k, a])
    }

    /// `base ^ k` for an integer `k`.
    pub fn pow(&mut self, base: Id, k: i32) -> Id {
        if k == 0 {
            return self.one();
        }
        if k == 1 {
            return base;
        }
        match self.node(base).clone() {
            Node::Const(b) => self.num(f64::from_bits(b).powi(k)),
            Node::Pow(b, j) => {
                let e = j.checked_mul(k).expect("integer power overflows i32");
                self.pow(b, e)
            }
            Node::Mul(xs) => {
                let ps: Vec<Id> = xs.iter().map(|&x| self.pow(x, k)).collect();
                self.mul(&ps)
            }
            _ => self.intern(Node::Pow(base, k)),
        }
    }

    /// An elementary function of `arg`, folded on constants and with odd/even symmetry
    /// applied to negated arguments (`sin(-x) = -sin(x)`, `cos(-x) = cos(x)`).
    pub fn call(&mut self, f: Fun, arg: Id) -> Id {
        if let Some(x) = self.as_const(arg) {
            let v = f.apply(x);
            if v.is_finite() {
                return self.num(v);
            }
        }
        if matches!(f, Fun::Sin | Fun::Cos | Fun::Sinh | Fun::Cosh) {
            // A constant argument whose value overflows (sinh(1e3)) is left unfolded: `rest`
            // is `None` then, and the call is kept as it is.
            if let (c, Some(rest)) = self.split_coeff(arg)
                && c < 0.0
            {
                let pos = self.scale(-c, rest);
                let inner = self.intern(Node::Call(f, pos));
                return match f {
                    Fun::Sin | Fun::Sinh => self.neg(inner),
                    _ => inner,
                };
            }
        }
        self.intern(Node::Call(f, arg))
    }

    pub fn sin(&mut self, a: Id) -> Id {
        self.call(Fun::Sin, a)
    }

    pub fn cos(&mut self, a: Id) -> Id {
        self.call(Fun::Cos, a)
    }

    pub fn sqrt(&mut self, a: Id) -> Id {
        self.call(Fun::Sqrt, a)
    }

    // ---------------------------------------------------------------- queries

    /// Whether symbol `s` occurs in `e`.
    pub fn contains(&self, e: Id, s: Sym) -> bool {
        let w = s.index() / 64;
        self.free[e.index()]
            .get(w)
            .is_some_and(|bits| bits & (1 << (s.index() % 64)) != 0)
    }

    /// The free symbols of `e`, ascending.
    pub fn free_syms(&self, e: Id) -> Vec<Sym> {
        let mut out = Vec::new();
        for (w, bits) in self.free[e.index()].iter().enumerate() {
            for b in 0..64 {
                if bits & (1 << b) != 0 {
                    out.push(Sym((w * 64 + b) as u32));
                }
            }
        }
        out
    }

    /// All nodes reachable from `roots`, ascending (a topological order).
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            stack.extend_from_slice(self.node(id).children());
        }
        seen.iter()
            .enumerate()
            .filter(|(_, s)| **s)
            .map(|(i, _)| Id(i as u32))
            .collect()
    }

    /// Number of distinct nodes reachable from `roots` (the size of the shared DAG).
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        self.reachable(roots).len()
    }

    /// Checks the arena's invariants; returns the first violation found.
    pub fn check(&self) -> Result<(), String> {
        for (i, n) in self.nodes.iter().enumerate() {
            let id = Id(i as u32);
            if self.memo.get(n) != Some(&id) {
                return Err(format!(
                    "node {i} is not in the memo table under its own id"
                ));
            }
            for c in n.children() {
                if c.index() >= i {
                    return Err(format!("node {i} has child {} created after it", c.index()));
                }
            }
            match n {
                Node::Add(xs) | Node::Mul(xs) => {
                    if xs.len() < 2 {
                        return Err(format!("node {i}: n-ary node with {} operands", xs.len()));
                    }
                    let is_add = matches!(n, Node::Add(_));
                    for (k, x) in xs.iter().enumerate() {
                        let child = self.node(*x);
                        if matches!(child, Node::Const(_)) && k != 0 {
                            return Err(format!("node {i}: constant operand not first"));
                        }
                        if is_add && matches!(child, Node::Add(_)) {
                            return Err(format!("node {i}: nested sum"));
                        }
                        if !is_add && matches!(child, Node::Mul(_)) {
                            return Err(format!("node {i}: nested product"));
                        }
                    }
                    let rest = if matches!(self.node(xs[0]), Node::Const(_)) {
                        &xs[1..]
                    } else {
                        &xs[..]
                    };
                    if rest.windows(2).any(|w| w[0] >= w[1]) {
                        return Err(format!("node {i}: operands not sorted or not unique"));
                    }
                }
                Node::Pow(b, k) => {
                    if *k == 0 || *k == 1 {
                        return Err(format!("node {i}: power with exponent {k}"));
                    }
                    if matches!(self.node(*b), Node::Const(_) | Node::Mul(_) | Node::Pow(..)) {
                        return Err(format!("node {i}: power of a constant, product or power"));
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    // ---------------------------------------------------------------- calculus

    /// The partial derivative `∂e/∂s`, memoised per (node, symbol).
    pub fn diff(&mut self, e: Id, s: Sym) -> Id {
        if !self.contains(e, s) {
            return self.zero();
        }
        if let Some(&d) = self.diff_memo.get(&(e, s)) {
            return d;
        }
        let d = match self.node(e).clone() {
            Node::Const(_) => self.zero(),
            Node::Sym(t) => {
                if t == s {
                    self.one()
                } else {
                    self.zero()
                }
            }
            Node::Add(xs) => {
                let ds: Vec<Id> = xs.iter().map(|&x| self.diff(x, s)).collect();
                self.add(&ds)
            }
            Node::Mul(xs) => {
                let mut terms = Vec::new();
                for i in 0..xs.len() {
                    if !self.contains(xs[i], s) {
                        continue;
                    }
                    let di = self.diff(xs[i], s);
                    let mut fs: Vec<Id> = Vec::with_capacity(xs.len());
                    fs.extend(
                        xs.iter()
                            .enumerate()
                            .filter(|(j, _)| *j != i)
                            .map(|(_, &x)| x),
                    );
                    fs.push(di);
                    terms.push(self.mul(&fs));
                }
                self.add(&terms)
            }
            Node::Pow(b, k) => {
                let db = self.diff(b, s);
                let bk = self.pow(b, k - 1);
                let kk = self.num(f64::from(k));
                self.mul(&[kk, bk, db])
            }
            Node::Call(f, a) => {
                let da = self.diff(a, s);
                let outer = match f {
                    Fun::Sin => self.cos(a),
                    Fun::Cos => {
                        let sa = self.sin(a);
                        self.neg(sa)
                    }
                    Fun::Sqrt => {
                        let r = self.sqrt(a);
                        let ir = self.pow(r, -1);
                        self.scaled(0.5, ir)
                    }
                    Fun::Sinh => self.call(Fun::Cosh, a),
                    Fun::Cosh => self.call(Fun::Sinh, a),
                    Fun::Exp => e,
                };
                self.mul(&[outer, da])
            }
        };
        self.diff_memo.insert((e, s), d);
        d
    }

    /// Substitutes expressions for symbols (simultaneously), rebuilding canonically.
    pub fn subs(&mut self, e: Id, map: &BTreeMap<Sym, Id>) -> Id {
        let mut memo = HashMap::with_hasher(FixedState::default());
        self.subs_memo(e, map, &mut memo)
    }

    /// `subs` over several roots sharing one memo table.
    pub fn subs_all(&mut self, es: &[Id], map: &BTreeMap<Sym, Id>) -> Vec<Id> {
        let mut memo = HashMap::with_hasher(FixedState::default());
        es.iter()
            .map(|&e| self.subs_memo(e, map, &mut memo))
            .collect()
    }

    fn subs_memo(
        &mut self,
        e: Id,
        map: &BTreeMap<Sym, Id>,
        memo: &mut HashMap<Id, Id, FixedState>,
    ) -> Id {
        if !map.keys().any(|&s| self.contains(e, s)) {
            return e;
        }
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.node(e).clone() {
            Node::Const(_) => e,
            Node::Sym(s) => map.get(&s).copied().unwrap_or(e),
            Node::Add(xs) => {
                let ys: Vec<Id> = xs.iter().map(|&x| self.subs_memo(x, map, memo)).collect();
                self.add(&ys)
            }
            Node::Mul(xs) => {
                let ys: Vec<Id> = xs.iter().map(|&x| self.subs_memo(x, map, memo)).collect();
                self.mul(&ys)
            }
            Node::Pow(b, k) => {
                let nb = self.subs_memo(b, map, memo);
                self.pow(nb, k)
            }
            Node::Call(f, a) => {
                let na = self.subs_memo(a, map, memo);
                self.call(f, na)
            }
        };
        memo.insert(e, r);
        r
    }

    /// The first-order directional derivative that the perturbation split is built on:
    /// with `base` a substitution giving the expansion point `y0` and `dir` the perturbation
    /// `y1` of each varied symbol, `f(y0 + ε y1) = f0 + ε f1 + O(ε²)` with
    /// `f0 = f(y0)`, `f1 = Σ_s ∂f/∂s(y0) · y1_s`. Returns `(f0, f1)`.
    pub fn linearize(&mut self, f: Id, base: &BTreeMap<Sym, Id>, dir: &[(Sym, Id)]) -> (Id, Id) {
        let f0 = self.subs(f, base);
        let mut terms = Vec::with_capacity(dir.len());
        for &(s, d) in dir {
            if !self.contains(f, s) || self.is_zero(d) {
                continue;
            }
            let df = self.diff(f, s);
            let df0 = self.subs(df, base);
            terms.push(self.mul2(df0, d));
        }
        let f1 = self.add(&terms);
        (f0, f1)
    }

    /// The time derivative by the chain rule over declared states:
    /// `d/dt f = Σ (∂f/∂s) · rate(s)` for each `(s, rate)` pair.
    pub fn time_derivative(&mut self, f: Id, rates: &[(Sym, Id)]) -> Id {
        let mut terms = Vec::new();
        for &(s, r) in rates {
            if self.contains(f, s) {
                let d = self.diff(f, s);
                terms.push(self.mul2(d, r));
            }
        }
        self.add(&terms)
    }

    // ---------------------------------------------------------------- algebra

    /// Polynomial expansion: products and positive integer powers of sums are distributed,
    /// recursively (function arguments included). Negative powers are left as they are.
    pub fn expand(&mut self, e: Id) -> Id {
        let mut memo = HashMap::with_hasher(FixedState::default());
        self.expand_memo(e, &mut memo)
    }

    fn terms_of(&self, e: Id) -> Vec<Id> {
        match self.node(e) {
            Node::Add(xs) => xs.to_vec(),
            _ => vec![e],
        }
    }

    fn expand_memo(&mut self, e: Id, memo: &mut HashMap<Id, Id, FixedState>) -> Id {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.node(e).clone() {
            Node::Const(_) | Node::Sym(_) => e,
            Node::Add(xs) => {
                let ys: Vec<Id> = xs.iter().map(|&x| self.expand_memo(x, memo)).collect();
                self.add(&ys)
            }
            Node::Mul(xs) => {
                let mut acc = vec![self.one()];
                for &x in xs.iter() {
                    let ex = self.expand_memo(x, memo);
                    acc = self.distribute(&acc, ex);
                }
                self.add(&acc)
            }
            Node::Pow(b, k) => {
                let eb = self.expand_memo(b, memo);
                if k > 0 && matches!(self.node(eb), Node::Add(_)) {
                    let mut acc = vec![self.one()];
                    for _ in 0..k {
                        acc = self.distribute(&acc, eb);
                    }
                    self.add(&acc)
                } else {
                    self.pow(eb, k)
                }
            }
            Node::Call(f, a) => {
                let ea = self.expand_memo(a, memo);
                self.call(f, ea)
            }
        };
        memo.insert(e, r);
        r
    }

    /// `Σ acc_i · Σ terms(x)` as a flat list of products.
    fn distribute(&mut self, acc: &[Id], x: Id) -> Vec<Id> {
        let xt = self.terms_of(x);
        let mut out = Vec::with_capacity(acc.len() * xt.len());
        for &a in acc {
            for &t in &xt {
                out.push(self.mul2(a, t));
            }
        }
        // Collect like terms as we go so that repeated products do not blow up.
        let s = self.add(&out);
        self.terms_of(s)
    }

    /// Splits an expression, polynomial in the symbols `vars`, into monomials:
    /// `e = Σ coeff_k · Π vars^exps_k`. The expression is expanded first; a term in which a
    /// variable occurs other than as an integer power factor is an error (it is not polynomial
    /// in `vars`). Output is ordered by exponent vector.
    pub fn monomials(&mut self, e: Id, vars: &[Sym]) -> Result<Vec<(Vec<i32>, Id)>, String> {
        let ex = self.expand(e);
        let mut by_exps: BTreeMap<Vec<i32>, Vec<Id>> = BTreeMap::new();
        for t in self.terms_of(ex) {
            let factors = match self.node(t) {
                Node::Mul(xs) => xs.to_vec(),
                _ => vec![t],
            };
            let mut exps = vec![0i32; vars.len()];
            let mut rest = Vec::new();
            for f in factors {
                let (base, k) = match self.node(f) {
                    Node::Pow(b, k) => (*b, *k),
                    _ => (f, 1),
                };
                let pos = match self.node(base) {
                    Node::Sym(s) => vars.iter().position(|v| v == s),
                    _ => None,
                };
                match pos {
                    Some(p) => exps[p] += k,
                    None => {
                        if let Some(v) = vars.iter().find(|&&v| self.contains(f, v)) {
                            return Err(format!(
                                "term `{}` is not polynomial in `{}`",
                                self.display(t),
                                self.sym_name(*v)
                            ));
                        }
                        rest.push(f);
                    }
                }
            }
            let c = self.mul(&rest);
            by_exps.entry(exps).or_default().push(c);
        }
        let mut out = Vec::with_capacity(by_exps.len());
        for (exps, cs) in by_exps {
            let c = self.add(&cs);
            if !self.is_zero(c) {
                out.push((exps, c));
            }
        }
        Ok(out)
    }

    /// The coefficient of `s^k` in `e`, polynomial in `s` (see [`Arena::monomials`]).
    pub fn coeff(&mut self, e: Id, s: Sym, k: i32) -> Result<Id, String> {
        let ms = self.monomials(e, &[s])?;
        Ok(ms
            .into_iter()
            .find(|(ex, _)| ex[0] == k)
            .map(|(_, c)| c)
            .unwrap_or_else(|| self.zero()))
    }

    /// Canonical form modulo `sin²u + cos²u = 1`: in the expanded expression every `sin(u)^k`
    /// with `k ≥ 2` becomes `sin(u)^(k mod 2) · (1 − cos(u)²)^(k div 2)`, then the result is
    /// expanded again so that the cancellations happen.
    pub fn reduce_sin_squares(&mut self, e: Id) -> Id {
        let mut cur = self.expand(e);
        loop {
            let mut changed = false;
            let mut map_terms = Vec::new();
            for t in self.terms_of(cur) {
                let factors = match self.node(t) {
                    Node::Mul(xs) => xs.to_vec(),
                    _ => vec![t],
                };
                let mut new_f = Vec::with_capacity(factors.len());
                for f in factors {
                    if let Node::Pow(b, k) = *self.node(f)
                        && let Node::Call(Fun::Sin, u) = *self.node(b)
                        && k >= 2
                    {
                        changed = true;
                        let c = self.call(Fun::Cos, u);
                        let c2 = self.pow(c, 2);
                        let one = self.one();
                        let one_minus = self.sub(one, c2);
                        new_f.push(self.pow(one_minus, k / 2));
                        new_f.push(self.pow(b, k % 2));
                        continue;
                    }
                    new_f.push(f);
                }
                map_terms.push(self.mul(&new_f));
            }
            if !changed {
                return cur;
            }
            let s = self.add(&map_terms);
            cur = self.expand(s);
        }
    }

    /// Greedy factoring of sums (a multivariate Horner form): in a sum, the factor shared by
    /// the most terms is pulled out, `a·x + b·x + c = x·(a + b) + c`, recursively, so that
    /// expanded equations are emitted with fewer multiplications and read as grouped terms.
    /// Ties go to the smaller id, so the result is deterministic. Value-preserving up to
    /// round-off (it reassociates sums and products).
    pub fn factor(&mut self, e: Id) -> Id {
        let mut memo = HashMap::with_hasher(FixedState::default());
        self.factor_memo(e, &mut memo)
    }

    fn factor_memo(&mut self, e: Id, memo: &mut HashMap<Id, Id, FixedState>) -> Id {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.node(e).clone() {
            Node::Const(_) | Node::Sym(_) => e,
            Node::Add(xs) => self.factor_terms(xs.to_vec(), memo),
            Node::Mul(xs) => {
                let ys: Vec<Id> = xs.iter().map(|&x| self.factor_memo(x, memo)).collect();
                self.mul(&ys)
            }
            Node::Pow(b, k) => {
                let fb = self.factor_memo(b, memo);
                self.pow(fb, k)
            }
            Node::Call(f, a) => {
                let fa = self.factor_memo(a, memo);
                self.call(f, fa)
            }
        };
        memo.insert(e, r);
        r
    }

    /// The non-constant factor bases of a term (each once).
    fn bases_of(&self, t: Id) -> Vec<Id> {
        let fs: Vec<Id> = match self.node(t) {
            Node::Mul(xs) => xs.to_vec(),
            _ => vec![t],
        };
        fs.into_iter()
            .filter(|&f| !matches!(self.node(f), Node::Const(_)))
            .map(|f| match self.node(f) {
                Node::Pow(b, k) if *k > 0 => *b,
                _ => f,
            })
            .filter(|&b| !matches!(self.node(b), Node::Add(_)))
            .collect()
    }

    fn factor_terms(&mut self, terms: Vec<Id>, memo: &mut HashMap<Id, Id, FixedState>) -> Id {
        let mut count: BTreeMap<Id, usize> = BTreeMap::new();
        for &t in &terms {
            for b in self.bases_of(t) {
                *count.entry(b).or_default() += 1;
            }
        }
        // The most shared base; BTreeMap order makes ties go to the smaller id.
        let best = count
            .iter()
            .fold(None, |acc: Option<(Id, usize)>, (&b, &c)| match acc {
                Some((_, bc)) if bc >= c => acc,
                _ => Some((b, c)),
            });
        match best {
            Some((b, c)) if c >= 2 => {
                let inv = self.pow(b, -1);
                let (mut with, mut without) = (Vec::new(), Vec::new());
                for t in terms {
                    if self.bases_of(t).contains(&b) {
                        with.push(self.mul2(t, inv));
                    } else {
                        without.push(t);
                    }
                }
                let inner_sum = self.add(&with);
                let inner = match self.node(inner_sum) {
                    Node::Add(xs) => {
                        let xs = xs.to_vec();
                        self.factor_terms(xs, memo)
                    }
                    _ => self.factor_memo(inner_sum, memo),
                };
                let grouped = self.mul2(b, inner);
                let rest = if without.is_empty() {
                    self.zero()
                } else {
                    self.factor_terms(without, memo)
                };
                self.add2(grouped, rest)
            }
            _ => {
                let fs: Vec<Id> = terms.iter().map(|&t| self.factor_memo(t, memo)).collect();
                self.add(&fs)
            }
        }
    }

    // ---------------------------------------------------------------- evaluation

    /// Evaluates `roots` with symbol values `env[sym.index()]` (symbols beyond `env` are an
    /// error reported as NaN-free `Err`). Shared nodes are evaluated once.
    pub fn eval_many(&self, roots: &[Id], env: &[f64]) -> Result<Vec<f64>, String> {
        let order = self.reachable(roots);
        let mut val: HashMap<Id, f64, FixedState> =
            HashMap::with_capacity_and_hasher(order.len(), FixedState::default());
        for id in order {
            let v = match self.node(id) {
                Node::Const(b) => f64::from_bits(*b),
                Node::Sym(s) => *env
                    .get(s.index())
                    .ok_or_else(|| format!("no value for symbol `{}`", self.sym_name(*s)))?,
                Node::Add(xs) => xs.iter().map(|x| val[x]).sum(),
                Node::Mul(xs) => {
                    // Same operations, in the same order, as the emitted code: numerator
                    // factors left to right, then one division by the product of the
                    // negative powers.
                    let mut num: Option<f64> = None;
                    let mut den: Option<f64> = None;
                    for x in xs.iter() {
                        match self.node(*x) {
                            Node::Pow(b, k) if *k < 0 => {
                                let d = pow_pos(val[b], -k);
                                den = Some(den.map_or(d, |v| v * d));
                            }
                            _ => num = Some(num.map_or(val[x], |v| v * val[x])),
                        }
                    }
                    let n = num.unwrap_or(1.0);
                    den.map_or(n, |d| n / d)
                }
                Node::Pow(b, k) => {
                    if *k < 0 {
                        1.0 / pow_pos(val[b], -k)
                    } else {
                        pow_pos(val[b], *k)
                    }
                }
                Node::Call(f, a) => f.apply(val[a]),
            };
            val.insert(id, v);
        }
        Ok(roots.iter().map(|r| val[r]).collect())
    }

    /// Evaluates one expression (see [`Arena::eval_many`]).
    pub fn eval(&self, e: Id, env: &[f64]) -> Result<f64, String> {
        Ok(self.eval_many(&[e], env)?[0])
    }

    // ---------------------------------------------------------------- printing

    /// A readable infix form, e.g. `m*ddrx - S_o*sin(theta)*ddtheta`.
    pub fn display(&self, e: Id) -> String {
        let mut s = String::new();
        self.write_expr(&mut s, e, 0);
        s
    }

    /// Precedence: 0 sum, 1 product, 2 power/atom.
    fn write_expr(&self, out: &mut String, e: Id, ctx: u8) {
        match self.node(e) {
            Node::Const(b) => {
                let x = f64::from_bits(*b);
                if x < 0.0 && ctx > 0 {
                    let _ = write!(out, "({x:?})");
                } else {
                    let _ = write!(out, "{x:?}");
                }
            }
            Node::Sym(s) => out.push_str(self.sym_name(*s)),
            Node::Add(xs) => {
                if ctx > 0 {
                    out.push('(');
                }
                for (k, &t) in xs.iter().enumerate() {
                    let (neg, body) = self.negated_term(t);
                    if k == 0 {
                        if neg {
                            out.push('-');
                        }
                    } else {
                        out.push_str(if neg { " - " } else { " + " });
                    }
                    match body {
                        Some((c, rest)) => self.write_scaled(out, c, rest),
                        None => self.write_expr(out, t, 1),
                    }
                }
                if ctx > 0 {
                    out.push(')');
                }
            }
            Node::Mul(_) => {
                let (neg, body) = self.negated_term(e);
                let wrap = neg && ctx > 0;
                if wrap {
                    out.push('(');
                }
                if neg {
                    out.push('-');
                }
                match body {
                    Some((c, rest)) => self.write_scaled(out, c, rest),
                    None => self.write_product(out, e),
                }
                if wrap {
                    out.push(')');
                }
            }
            Node::Pow(b, k) => {
                self.write_expr(out, *b, 2);
                if *k < 0 {
                    let _ = write!(out, "^({k})");
                } else {
                    let _ = write!(out, "^{k}");
                }
            }
            Node::Call(f, a) => {
                out.push_str(f.name());
                out.push('(');
                self.write_expr(out, *a, 0);
                out.push(')');
            }
        }
    }

    /// For a term with a negative leading constant: `(true, Some((|c|, rest factors)))`.
    fn negated_term(&self, t: Id) -> (bool, Option<(f64, Vec<Id>)>) {
        match self.node(t) {
            Node::Mul(xs) => match self.as_const(xs[0]) {
                Some(c) if c < 0.0 => (true, Some((-c, xs[1..].to_vec()))),
                _ => (false, None),
            },
            Node::Const(b) if f64::from_bits(*b) < 0.0 => {
                (true, Some((-f64::from_bits(*b), vec![])))
            }
            _ => (false, None),
        }
    }

    fn write_scaled(&self, out: &mut String, c: f64, rest: Vec<Id>) {
        let mut first = true;
        if c != 1.0 || rest.is_empty() {
            let _ = write!(out, "{c:?}");
            first = false;
        }
        for f in rest {
            if !first {
                out.push('*');
            }
            first = false;
            self.write_expr(out, f, 1);
        }
    }

    fn write_product(&self, out: &mut String, e: Id) {
        for (k, &f) in self.node(e).children().iter().enumerate() {
            if k > 0 {
                out.push('*');
            }
            self.write_expr(out, f, 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Arena, Id, Id, Sym) {
        let mut a = Arena::new();
        let x = a.var("x");
        let y = a.var("y");
        let sx = a.find_sym("x").unwrap();
        (a, x, y, sx)
    }

    #[test]
    fn like_terms_and_factors_collect() {
        let (mut a, x, y, _) = setup();
        let xx = a.add(&[x, x]);
        assert_eq!(a.display(xx), "2.0*x");
        let x2 = a.mul(&[x, x]);
        assert_eq!(a.display(x2), "x^2");
        let e = a.add(&[x, y, x]);
        let two_x = a.scaled(2.0, x);
        let e2 = a.add(&[y, two_x]);
        assert_eq!(e, e2, "hash-consing gives one node for one canonical form");
        let z = a.sub(x, x);
        assert!(a.is_zero(z));
        let one = a.div(x, x);
        assert_eq!(a.as_const(one), Some(1.0));
        let m = a.mul(&[x, y]);
        let m0 = a.mul(&[m, z]);
        assert!(a.is_zero(m0));
        a.check().unwrap();
    }

    #[test]
    fn constants_fold_and_signs_print() {
        let (mut a, x, y, _) = setup();
        let c = a.num(3.0);
        let d = a.num(4.0);
        let s = a.add(&[c, d]);
        assert_eq!(a.as_const(s), Some(7.0));
        let e = a.sub(x, y);
        assert_eq!(a.display(e), "x - y");
        let nx = a.neg(x);
        let e = a.mul(&[nx, y]);
        assert_eq!(a.display(e), "-x*y");
        let sn = a.sin(nx);
        assert_eq!(a.display(sn), "-sin(x)");
        let cn = a.cos(nx);
        let cx = a.cos(x);
        assert_eq!(cn, cx);
    }

    /// Regression: `sinh` of a negative constant whose value overflows used to hit an
    /// `expect` (the fold is skipped for non-finite values, so there is no symbolic rest).
    #[test]
    fn overflowing_constant_calls_stay_unfolded() {
        let mut a = Arena::new();
        let c = a.num(-1000.0);
        let e = a.call(Fun::Sinh, c);
        assert!(matches!(a.node(e), Node::Call(Fun::Sinh, _)));
        assert_eq!(a.eval(e, &[]).unwrap(), f64::NEG_INFINITY);
    }

    #[test]
    fn derivatives_follow_the_rules() {
        let (mut a, x, y, sx) = setup();
        let s = a.sin(x);
        let e = a.mul(&[s, y]);
        let d = a.diff(e, sx);
        assert_eq!(a.display(d), "y*cos(x)");
        let p = a.pow(x, 3);
        let dp = a.diff(p, sx);
        assert_eq!(a.display(dp), "3.0*x^2");
        let r = a.sqrt(x);
        let dr = a.diff(r, sx);
        let v = a.eval(dr, &[4.0, 0.0]).unwrap();
        assert!((v - 0.25).abs() < 1e-15);
    }

    #[test]
    fn expand_and_coefficients() {
        let (mut a, x, y, sx) = setup();
        let s = a.add2(x, y);
        let sq = a.pow(s, 2);
        let ex = a.expand(sq);
        assert_eq!(a.coeff(ex, sx, 1).map(|c| a.display(c)).unwrap(), "2.0*y");
        assert_eq!(a.coeff(ex, sx, 2).map(|c| a.display(c)).unwrap(), "1.0");
        let ms = a.monomials(sq, &[sx]).unwrap();
        assert_eq!(ms.len(), 3);
    }

    #[test]
    fn sin_squares_reduce() {
        let (mut a, x, y, _) = setup();
        let s = a.sin(x);
        let c = a.cos(x);
        let s2 = a.pow(s, 2);
        let c2 = a.pow(c, 2);
        let e = a.add(&[s2, c2]);
        let e = a.mul2(e, y);
        let r = a.reduce_sin_squares(e);
        assert_eq!(r, y);
    }

    #[test]
    fn linearize_is_the_directional_derivative() {
        let (mut a, x, y, sx) = setup();
        // f = x^2 y at x0 = 1 + ε x1.
        let x2 = a.pow(x, 2);
        let f = a.mul2(x2, y);
        let x1 = a.var("x1");
        let one = a.one();
        let base = BTreeMap::from([(sx, one)]);
        let (f0, f1) = a.linearize(f, &base, &[(sx, x1)]);
        assert_eq!(a.display(f0), "y");
        assert_eq!(a.display(f1), "2.0*y*x1");
    }
}
