//! The `[initial]` block of either motion kind: its file form, the checks that need no body
//! (lengths, finite values, a block that mixes planar and spatial keys, the quaternion's norm),
//! the checks against the body's motion kind, and the spatial state it maps to.

use super::{Initial, Scene, SceneError, num};
use crate::attitude::{IDENTITY, Quat, quat_from_axis_angle};
use crate::body::{BodyInfo, MotionKind};
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// How far from unit norm a scene's `quaternion` may be (it is normalised); beyond this it is
/// more likely a typo than rounding in the digits written.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// An attitude as a rotation by `angle` (rad) about `axis` (inertial components, normalised;
/// must not be zero), from the inertial axes to the body's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisAngle {
    /// The rotation axis `[x, y, z]`.
    pub axis: Vec<f64>,
    /// The angle, rad.
    pub angle: f64,
}

/// `omega` as written: a number (planar) or an array (spatial).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum OmegaValue {
    Scalar(f64),
    Vector(Vec<f64>),
}

impl<'de> Deserialize<'de> for OmegaValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OmegaValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<OmegaValue, E> {
                Ok(OmegaValue::Scalar(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<OmegaValue, E> {
                Ok(OmegaValue::Scalar(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<OmegaValue, E> {
                Ok(OmegaValue::Scalar(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<OmegaValue, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(OmegaValue::Vector(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl Serialize for OmegaValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Scalar(w) => s.serialize_f64(*w),
            Self::Vector(w) => w.serialize(s),
        }
    }
}

/// `[initial]` as written: what was given and what was not.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInitial {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    r: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    theta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    v: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    omega: Option<OmegaValue>,
    #[serde(default)]
    q: Vec<f64>,
    #[serde(default)]
    p: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    attitude: Option<AxisAngle>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quaternion: Option<Vec<f64>>,
}

impl From<RawInitial> for Initial {
    fn from(raw: RawInitial) -> Self {
        let (omega, omega_body) = match raw.omega {
            Some(OmegaValue::Scalar(w)) => (w, None),
            Some(OmegaValue::Vector(w)) => (0.0, Some(w)),
            None => (0.0, None),
        };
        // An omitted position or velocity has the length of the block's kind.
        let spatial = omega_body.is_some()
            || raw.attitude.is_some()
            || raw.quaternion.is_some()
            || [&raw.r, &raw.v]
                .iter()
                .any(|a| a.as_ref().is_some_and(|a| a.len() == 3));
        let zeros = || vec![0.0; if spatial { 3 } else { 2 }];
        Initial {
            r: raw.r.unwrap_or_else(zeros),
            theta: raw.theta.unwrap_or(0.0),
            v: raw.v.unwrap_or_else(zeros),
            omega,
            q: raw.q,
            p: raw.p,
            omega_body,
            attitude: raw.attitude,
            quaternion: raw.quaternion,
        }
    }
}

impl From<Initial> for RawInitial {
    fn from(i: Initial) -> Self {
        let spatial = i.is_spatial();
        let omega = match i.omega_body {
            Some(w) => Some(OmegaValue::Vector(w)),
            None if spatial && i.omega == 0.0 => None,
            None => Some(OmegaValue::Scalar(i.omega)),
        };
        RawInitial {
            r: Some(i.r),
            theta: (!spatial || i.theta != 0.0).then_some(i.theta),
            v: Some(i.v),
            omega,
            q: i.q,
            p: i.p,
            attitude: i.attitude,
            quaternion: i.quaternion,
        }
    }
}

impl Initial {
    /// Whether the block is a spatial body's: an attitude, a quaternion, `omega` as an array,
    /// or a three-component `r` or `v`.
    pub fn is_spatial(&self) -> bool {
        self.omega_body.is_some()
            || self.attitude.is_some()
            || self.quaternion.is_some()
            || self.r.len() == 3
            || self.v.len() == 3
    }

    /// The initial attitude as a unit quaternion (scalar first): `quaternion` normalised, else
    /// `attitude`'s axis and angle, else the identity. A zero quaternion (which parsing
    /// refuses) gives the identity.
    pub fn unit_quaternion(&self) -> Quat {
        if let Some(e) = &self.quaternion
            && e.len() == 4
        {
            let mut e = [e[0], e[1], e[2], e[3]];
            let n2: f64 = e.iter().map(|v| v * v).sum();
            if !(n2 > 0.0 && n2.is_finite()) {
                return IDENTITY;
            }
            crate::attitude::quat_normalise(&mut e);
            return e;
        }
        if let Some(a) = &self.attitude
            && a.axis.len() == 3
        {
            return quat_from_axis_angle(&[a.axis[0], a.axis[1], a.axis[2]], a.angle);
        }
        IDENTITY
    }
}

/// The full spatial state `(y, x)` of a scene's initial block, in the spatial state layout:
/// `y = (R, e, q)` (`7 + n_modes`), `x = (V, ω, p)` (`6 + n_modes`), `e` the unit quaternion of
/// [`Initial::unit_quaternion`]. Missing components are zero; `q` and `p` are the modal state
/// (as [`Scene::initial_q`] and [`Scene::initial_p`] expand it). Generated spatial glue calls
/// this from [`crate::Body::initial_state`].
pub fn spatial_initial(
    initial: &Initial,
    n_modes: usize,
    q: &[f64],
    p: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let mut y = vec![0.0; 7 + n_modes];
    let mut x = vec![0.0; 6 + n_modes];
    for (k, v) in initial.r.iter().take(3).enumerate() {
        y[k] = *v;
    }
    y[3..7].copy_from_slice(&initial.unit_quaternion());
    for (k, v) in initial.v.iter().take(3).enumerate() {
        x[k] = *v;
    }
    for (k, v) in initial.omega_body.iter().flatten().take(3).enumerate() {
        x[3 + k] = *v;
    }
    for (k, v) in q.iter().take(n_modes).enumerate() {
        y[7 + k] = *v;
    }
    for (k, v) in p.iter().take(n_modes).enumerate() {
        x[6 + k] = *v;
    }
    (y, x)
}

/// How a spatial body's attitude is written, for messages.
const ATTITUDE_FORMS: &str =
    "`attitude = { axis = [x, y, z], angle = .. }` or `quaternion = [e0, e1, e2, e3]`";

impl Scene {
    /// Whether the key was written in the file; without a source (a scene built in code or
    /// deserialised directly), `fallback`.
    fn written(&self, key: &str, fallback: bool) -> bool {
        if self.source.text.is_empty() {
            fallback
        } else {
            self.source.entries.contains_key(key)
        }
    }

    /// The first key that makes `[initial]` a planar body's: `theta`, or `omega` as a number.
    fn planar_key(&self) -> Option<&'static str> {
        let i = &self.initial;
        if self.written("initial.theta", i.theta != 0.0) {
            Some("initial.theta")
        } else if i.omega_body.is_none() && self.written("initial.omega", i.omega != 0.0) {
            Some("initial.omega")
        } else {
            None
        }
    }

    /// The first key that makes `[initial]` a spatial body's: an attitude, a quaternion, or
    /// `omega` as an array.
    fn spatial_key(&self) -> Option<&'static str> {
        let i = &self.initial;
        [
            ("initial.attitude", i.attitude.is_some()),
            ("initial.quaternion", i.quaternion.is_some()),
            ("initial.omega", i.omega_body.is_some()),
        ]
        .into_iter()
        .find(|(_, given)| *given)
        .map(|(k, _)| k)
    }

    /// The checks of `[initial]` that need no body (part of parsing): lengths, finite values,
    /// one kind of motion, a unit quaternion and a non-zero axis.
    pub(super) fn check_initial(&self, path: &str) -> Result<(), SceneError> {
        let bad = |key: &str, reason: String| Err(self.invalid(path, key, reason));
        let i = &self.initial;
        let (planar, spatial) = (self.planar_key(), self.spatial_key());
        for (key, v) in [("initial.r", &i.r), ("initial.v", &i.v)] {
            match v.len() {
                2 | 3 => {}
                n => bad(
                    key,
                    format!(
                        "expected 2 values `[x, y]` (a planar body) or 3 `[x, y, z]` (a spatial one), got {n}"
                    ),
                )?,
            }
        }
        if let Some(w) = &i.omega_body
            && w.len() != 3
        {
            bad(
                "initial.omega",
                format!(
                    "expected a number (a planar body's rate) or 3 values `[ωx, ωy, ωz]` (a spatial body's, rad/s, body components), got {} values",
                    w.len()
                ),
            )?;
        }
        if let Some(e) = &i.quaternion
            && e.len() != 4
        {
            bad(
                "initial.quaternion",
                format!(
                    "expected 4 values `[e0, e1, e2, e3]` (scalar first), got {}",
                    e.len()
                ),
            )?;
        }
        if let Some(a) = &i.attitude
            && a.axis.len() != 3
        {
            bad(
                "initial.attitude.axis",
                format!(
                    "expected 3 values `[x, y, z]` (the rotation axis), got {}",
                    a.axis.len()
                ),
            )?;
        }
        if i.attitude.is_some() && i.quaternion.is_some() {
            bad(
                "initial.quaternion",
                "the attitude is given twice: keep either `attitude` or `quaternion`".into(),
            )?;
        }
        if let (Some(planar), Some(spatial)) = (planar, spatial) {
            let name = spatial.trim_start_matches("initial.");
            let reason = if planar == "initial.theta" {
                format!(
                    "`theta` is a planar body's angle, but `{name}` is a spatial body's: give a spatial attitude as {ATTITUDE_FORMS} alone"
                )
            } else {
                format!(
                    "a number is a planar body's rate, but `{name}` is a spatial body's: write `omega = [ωx, ωy, ωz]` (rad/s, body components)"
                )
            };
            bad(planar, reason)?;
        }
        // Three values beside a planar key: the planar message, as before spatial scenes
        // existed. (Omitted, they are three zeros only in a block with a spatial key.)
        if planar.is_some() {
            for (key, v) in [("initial.r", &i.r), ("initial.v", &i.v)] {
                if v.len() == 3 && self.written(key, true) {
                    bad(
                        key,
                        "expected 2 values `[x, y]` (the motion is planar), got 3".into(),
                    )?;
                }
            }
        }
        // A spatial block: `r` and `v`, where written, have three components.
        let three = [("initial.r", &i.r), ("initial.v", &i.v)]
            .into_iter()
            .find(|(_, v)| v.len() == 3)
            .map(|(k, _)| k);
        if let Some(by) = spatial.or(three) {
            for (key, v) in [("initial.r", &i.r), ("initial.v", &i.v)] {
                if v.len() == 2 && self.written(key, v.iter().any(|x| *x != 0.0)) {
                    bad(
                        key,
                        format!(
                            "expected 3 values `[x, y, z]` (`{}` makes the motion spatial), got 2",
                            by.trim_start_matches("initial.")
                        ),
                    )?;
                }
            }
        }
        let mut scalars = vec![
            ("initial.theta".to_string(), i.theta),
            ("initial.omega".to_string(), i.omega),
        ];
        if let Some(a) = &i.attitude {
            scalars.push(("initial.attitude.angle".to_string(), a.angle));
        }
        let mut arrays = vec![
            ("initial.r", i.r.as_slice()),
            ("initial.v", i.v.as_slice()),
            ("initial.q", i.q.as_slice()),
            ("initial.p", i.p.as_slice()),
        ];
        arrays.extend(i.omega_body.as_deref().map(|w| ("initial.omega", w)));
        arrays.extend(i.quaternion.as_deref().map(|e| ("initial.quaternion", e)));
        arrays.extend(
            i.attitude
                .as_ref()
                .map(|a| ("initial.attitude.axis", a.axis.as_slice())),
        );
        let elements = arrays.iter().flat_map(|(k, a)| {
            a.iter()
                .enumerate()
                .map(move |(j, &v)| (format!("{k}[{j}]"), v))
        });
        for (key, v) in scalars.into_iter().chain(elements) {
            if !v.is_finite() {
                bad(&key, format!("must be a finite number, got {}", num(v)))?;
            }
        }
        if let Some(e) = &i.quaternion {
            let n = e.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n == 0.0 {
                bad(
                    "initial.quaternion",
                    "is zero, which is no attitude: a unit quaternion, scalar first; the identity is `[1.0, 0.0, 0.0, 0.0]`".into(),
                )?;
            }
            if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                bad(
                    "initial.quaternion",
                    format!(
                        "has norm {}: expected a unit quaternion `[e0, e1, e2, e3]`, scalar first (to {QUATERNION_NORM_TOLERANCE:e}; it is then normalised), e.g. `[1.0, 0.0, 0.0, 0.0]`; for a rotation about an axis write `attitude = {{ axis = [x, y, z], angle = .. }}`",
                        num(n)
                    ),
                )?;
            }
        }
        if let Some(a) = &i.attitude
            && a.axis.iter().all(|v| *v == 0.0)
        {
            bad(
                "initial.attitude.axis",
                "is zero: the rotation axis needs a direction, e.g. `[0.0, 0.0, 1.0]`".into(),
            )?;
        }
        Ok(())
    }

    /// [`Scene::validate`] against the body `info` describes, and its motion kind: a planar
    /// body refuses an attitude, a quaternion, `omega` as an array and three-component `r`,
    /// `v`; a spatial one refuses `theta`, `omega` as a number and two-component `r`, `v`.
    /// Every error points at the value.
    pub fn validate_body(&self, path: &str, info: &BodyInfo) -> Result<(), SceneError> {
        self.validate(path, info.n_modes, info.loads)?;
        self.validate_motion(path, info.motion)
    }

    /// The motion-kind half of [`Scene::validate_body`].
    pub fn validate_motion(&self, path: &str, motion: MotionKind) -> Result<(), SceneError> {
        let bad = |key: &str, reason: String| Err(self.invalid(path, key, reason));
        let (i, body) = (&self.initial, &self.body);
        match motion {
            MotionKind::Planar => {
                if let Some(key) = self.spatial_key() {
                    let (name, instead) = match key {
                        "initial.omega" => (
                            "`omega` as an array is a spatial body's rate",
                            "give the rate about z as a number, e.g. `omega = 1.0`",
                        ),
                        "initial.attitude" => (
                            "`attitude` is a spatial body's",
                            "give the angle as `theta = ..` (rad)",
                        ),
                        _ => (
                            "`quaternion` is a spatial body's",
                            "give the angle as `theta = ..` (rad)",
                        ),
                    };
                    bad(
                        key,
                        format!("the body `{body}` is planar: {name}; {instead}"),
                    )?;
                }
                for (key, v) in [("initial.r", &i.r), ("initial.v", &i.v)] {
                    if v.len() != 2 {
                        bad(
                            key,
                            format!(
                                "expected 2 values `[x, y]` (the body `{body}` is planar), got {}",
                                v.len()
                            ),
                        )?;
                    }
                }
            }
            MotionKind::Spatial => {
                match self.planar_key() {
                    Some("initial.theta") => bad(
                        "initial.theta",
                        format!(
                            "the body `{body}` is spatial: `theta` is a planar body's angle; give the attitude as {ATTITUDE_FORMS}"
                        ),
                    )?,
                    Some(key) => bad(
                        key,
                        format!(
                            "the body `{body}` is spatial: its rate is `omega = [ωx, ωy, ωz]` (rad/s, body components), not a number"
                        ),
                    )?,
                    None => {}
                }
                for (key, v) in [("initial.r", &i.r), ("initial.v", &i.v)] {
                    let given = self.written(key, v.iter().any(|x| *x != 0.0));
                    if v.len() != 3 && given {
                        bad(
                            key,
                            format!(
                                "expected 3 values `[x, y, z]` (the body `{body}` is spatial), got {}",
                                v.len()
                            ),
                        )?;
                    }
                }
            }
        }
        Ok(())
    }
}
