//! What the witnesses are compared on: random states of the zero- and first-order motion,
//! the generalised loads of declared point loads written from theory §5.4 (not from the
//! generator), and the hand and printed equations (17)–(23) evaluated at a state.

use super::{FirstOrder, PlanarBeamData, PlanarLoads, Term, ZeroOrder, planar_beam, printed};

/// A deterministic xorshift generator, so every run checks the same states.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// `n` values uniform in `[-s, s)`.
    pub fn vector(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-s, s)).collect()
    }
}

/// One state at which the equations are compared: zero-order motion (with inertial position
/// and velocity), first-order motion, and load magnitudes.
#[derive(Clone, Debug)]
pub struct Sample {
    pub z: ZeroOrder,
    /// Rx0, Ry0 and their rates.
    pub r0: [f64; 2],
    pub dr0: [f64; 2],
    pub f: FirstOrder,
    /// Rx1, Ry1 and their rates (they enter no equation of a free body; kept for the
    /// generated functions' arguments).
    pub r1: [f64; 2],
    pub dr1: [f64; 2],
    pub u: Vec<f64>,
}

impl Sample {
    /// A random state: angles anywhere, rates and accelerations of order one, elastic
    /// coordinates small.
    pub fn random(rng: &mut Rng, n: usize, n_loads: usize) -> Self {
        let z = ZeroOrder {
            theta: rng.uniform(-3.2, 3.2),
            dtheta: rng.uniform(-2.0, 2.0),
            ddtheta: rng.uniform(-3.0, 3.0),
            ddrx: rng.uniform(-3.0, 3.0),
            ddry: rng.uniform(-3.0, 3.0),
        };
        let r0 = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let dr0 = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let f = FirstOrder {
            theta: rng.uniform(-0.1, 0.1),
            dtheta: rng.uniform(-0.3, 0.3),
            ddtheta: rng.uniform(-1.0, 1.0),
            ddrx: rng.uniform(-1.0, 1.0),
            ddry: rng.uniform(-1.0, 1.0),
            q: rng.vector(n, 0.05),
            dq: rng.vector(n, 0.5),
            ddq: rng.vector(n, 5.0),
        };
        let r1 = [rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)];
        let dr1 = [rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)];
        Sample {
            z,
            r0,
            dr0,
            f,
            r1,
            dr1,
            u: rng.vector(n_loads, 5.0),
        }
    }

    /// Zero-order `(y0, ẏ0, ÿ0)` in inertial coordinates `(Rx, Ry, θ)`.
    pub fn zero_inertial(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        (
            [self.r0[0], self.r0[1], self.z.theta],
            [self.dr0[0], self.dr0[1], self.z.dtheta],
            [self.z.ddrx, self.z.ddry, self.z.ddtheta],
        )
    }

    /// First-order `(y1, ẏ1, ÿ1)` in inertial coordinates `(Rx, Ry, θ, q)`.
    pub fn first_inertial(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut y = vec![self.r1[0], self.r1[1], self.f.theta];
        y.extend(&self.f.q);
        let mut yd = vec![self.dr1[0], self.dr1[1], self.f.dtheta];
        yd.extend(&self.f.dq);
        let mut ydd = vec![self.f.ddrx, self.f.ddry, self.f.ddtheta];
        ydd.extend(&self.f.ddq);
        (y, yd, ydd)
    }
}

/// Direction of a declared point force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceDirection {
    InertialX,
    InertialY,
    /// Follower forces along body x / y.
    BodyX,
    BodyY,
}

/// A declared load, as the hand derivation needs it.
#[derive(Clone, Debug, PartialEq)]
pub enum PointLoad {
    /// A couple about z: on the body as a whole (`dphi` empty), or applied at a station where
    /// the mode slopes are `dphi` (it then also does work on the element's rotation).
    Torque { dphi: Vec<f64> },
    /// A point force at body station `x` where the modes take the values `phi`.
    Force {
        dir: ForceDirection,
        x: f64,
        phi: Vec<f64>,
    },
}

/// Generalised loads of unit-free magnitudes `u` (theory §3.2 and 5.4), in the convention of
/// [`PlanarLoads`]: a torque adds to `M_o0` (and, applied at a station, `φ'(x_P) τ` to `Q0`); a force of fixed inertial direction gives
/// `M̄_o0 = x_P f∥`, `M̃_o0 = φ_P f∥`, `Q̄ = φ_Pᵀ f∥` (f∥ its component along body x); a
/// follower force turns with θ (first-order `F_x1`, `F_y1`) and, along body x, changes its
/// lever arm with the deflection (`M̃_o0 = φ_P f_bx`).
pub fn planar_loads(
    loads: &[PointLoad],
    theta0: f64,
    theta1: f64,
    u: &[f64],
    n: usize,
) -> PlanarLoads {
    let mut l = PlanarLoads::zero(n);
    let (sn, cs) = theta0.sin_cos();
    for (load, &u) in loads.iter().zip(u) {
        match load {
            PointLoad::Torque { dphi } => {
                l.mo0 += u;
                for (q, s) in l.q0.iter_mut().zip(dphi) {
                    *q += s * u;
                }
            }
            PointLoad::Force { dir, x, phi } => {
                let (fx, fy) = match dir {
                    ForceDirection::InertialX => (u, 0.0),
                    ForceDirection::InertialY => (0.0, u),
                    ForceDirection::BodyX => (cs * u, sn * u),
                    ForceDirection::BodyY => (-sn * u, cs * u),
                };
                l.fx0 += fx;
                l.fy0 += fy;
                match dir {
                    ForceDirection::InertialX | ForceDirection::InertialY => {
                        let f_par = cs * fx + sn * fy;
                        let f_perp = -sn * fx + cs * fy;
                        l.mo0 += x * f_perp;
                        l.mbar_o0 += x * f_par;
                        for (i, &ph) in phi.iter().enumerate().take(n) {
                            l.q0[i] += ph * f_perp;
                            l.mtilde_o0[i] += ph * f_par;
                            l.qbar[i] += ph * f_par;
                        }
                    }
                    ForceDirection::BodyX | ForceDirection::BodyY => {
                        l.fx1 += -fy * theta1;
                        l.fy1 += fx * theta1;
                        let (fbx, fby) = if *dir == ForceDirection::BodyX {
                            (u, 0.0)
                        } else {
                            (0.0, u)
                        };
                        l.mo0 += x * fby;
                        for (i, &ph) in phi.iter().enumerate().take(n) {
                            l.q0[i] += ph * fby;
                            l.mtilde_o0[i] += ph * fbx;
                        }
                    }
                }
            }
        }
    }
    l
}

/// The seven equations (17)–(23) as term lists, in order: three zero-order rows, three
/// first-order rigid rows, then one row per mode.
pub struct Rows {
    pub zero: Vec<Vec<Term>>,
    pub first: Vec<Vec<Term>>,
}

/// The hand-derived (correct) equations at a sample.
pub fn hand_rows(d: &PlanarBeamData, s: &Sample, l: &PlanarLoads) -> Rows {
    let zero = vec![
        planar_beam::eq17(d, &s.z, l),
        planar_beam::eq18(d, &s.z, l),
        planar_beam::eq19(d, &s.z, l),
    ];
    let mut first = vec![
        planar_beam::eq20(d, &s.z, &s.f, l),
        planar_beam::eq21(d, &s.z, &s.f, l),
        planar_beam::eq22(d, &s.z, &s.f, l),
    ];
    first.extend(planar_beam::eq23(d, &s.z, &s.f, l));
    Rows { zero, first }
}

/// The printed equations at a sample.
pub fn printed_rows(d: &PlanarBeamData, s: &Sample, l: &PlanarLoads) -> Rows {
    let zero = vec![
        printed::eq17(d, &s.z, l),
        printed::eq18(d, &s.z, l),
        printed::eq19(d, &s.z, l),
    ];
    let mut first = vec![
        printed::eq20(d, &s.z, &s.f, l),
        printed::eq21(d, &s.z, &s.f, l),
        printed::eq22(d, &s.z, &s.f, l),
    ];
    first.extend(printed::eq23(d, &s.z, &s.f, l));
    Rows { zero, first }
}

/// The size of an equation's terms, against which a difference is judged.
pub fn magnitude(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.value.abs()).sum()
}
