//! The contact of `[environment]`: law, stiffness `k_e(t)`, friction and
//! surface motion, from the material preset and the keys that override it;
//! time profiles.

use forcectl_config::ConfigError;
use forcectl_sim::contact::{Friction, FrictionModel, NormalLaw};
use forcectl_sim::profile::{Piece, Profile, Segment};

use crate::context::Ctx;
use crate::schema::{
    EnvironmentSpec, FrictionModelKind, FrictionSpec, LawKind, PieceKind, ProfileSpec,
};

/// The contact behaviour of `[environment]`.
pub struct ContactParts {
    /// The normal-force law.
    pub law: NormalLaw,
    /// `k_e(t)`, N/m.
    pub stiffness: Profile,
    /// Friction along the surface.
    pub friction: Friction,
    /// Motion of the surface along its normal, m.
    pub offset: Profile,
}

/// A time profile at `path`, every value finite, `until` increasing.
pub fn profile(cx: &Ctx, path: &str, p: &ProfileSpec) -> Result<Profile, ConfigError> {
    let pieces = match p {
        ProfileSpec::Constant(v) => return Ok(Profile::Constant(cx.finite(path, *v)?)),
        ProfileSpec::Pieces(p) => p,
    };
    if pieces.is_empty() {
        return Err(cx.err(path, "needs at least one piece"));
    }
    let mut out = Vec::with_capacity(pieces.len());
    let mut last_until = f64::NEG_INFINITY;
    for (i, s) in pieces.iter().enumerate() {
        let at = format!("{path}[{i}]");
        let f = |name: &str, v: f64| cx.finite(&format!("{at}.{name}"), v);
        let piece = match s.piece {
            PieceKind::Constant { value } => Piece::Constant {
                value: f("value", value)?,
            },
            PieceKind::Sine {
                offset,
                amplitude,
                omega,
                phase,
            } => Piece::Sine {
                offset: f("offset", offset)?,
                amplitude: f("amplitude", amplitude)?,
                omega: f("omega", omega)?,
                phase: f("phase", phase)?,
            },
            PieceKind::SineExp {
                offset,
                amplitude,
                rate,
            } => Piece::SineExp {
                offset: f("offset", offset)?,
                amplitude: f("amplitude", amplitude)?,
                rate: f("rate", rate)?,
            },
            PieceKind::Exp { scale, rate, t0 } => Piece::Exp {
                scale: f("scale", scale)?,
                rate: f("rate", rate)?,
                t0: f("t0", t0)?,
            },
            PieceKind::Ramp { from, to, t0, t1 } => {
                let (t0, t1) = (f("t0", t0)?, f("t1", t1)?);
                if t1 < t0 {
                    return Err(cx.err(
                        &format!("{at}.t1"),
                        format!("must not be before t0 ({t0} s), got {t1} s"),
                    ));
                }
                Piece::Ramp {
                    from: f("from", from)?,
                    to: f("to", to)?,
                    t0,
                    t1,
                }
            }
        };
        if let Some(u) = s.until {
            cx.finite(&format!("{at}.until"), u)?;
            if !(u > 0.0) {
                return Err(cx.err(
                    &format!("{at}.until"),
                    format!("must be a time after the run's start (t = 0 s), got {u} s"),
                ));
            }
            if u <= last_until {
                return Err(cx.err(&format!("{at}.until"), "must increase from piece to piece"));
            }
            last_until = u;
        } else if i + 1 != pieces.len() {
            return Err(cx.err(&at, "every piece but the last needs `until`"));
        }
        out.push(Segment {
            until: s.until,
            piece,
        });
    }
    Ok(Profile::Piecewise(out))
}

/// Law, stiffness, friction and motion of `[environment]` (`duration`: the
/// run's, over which the stiffness must stay `>= 0`).
pub fn contact_parts(
    cx: &Ctx,
    e: &EnvironmentSpec,
    duration: f64,
) -> Result<ContactParts, ConfigError> {
    let material = match &e.material {
        Some(name) => Some(forcectl_sim::material::material(name).ok_or_else(|| {
            cx.err(
                "environment.material",
                format!(
                    "unknown material `{name}`; the presets are {}",
                    forcectl_sim::material::names().join(", ")
                ),
            )
        })?),
        None => None,
    };
    let required = |key: &str, v: Option<f64>, law: &str| -> Result<f64, ConfigError> {
        v.ok_or_else(|| {
            cx.err(
                &format!("environment.{key}"),
                format!("is required for law = \"{law}\""),
            )
        })
    };
    let law = match (e.law, material) {
        (Some(LawKind::MarhefkaOrin), _) => NormalLaw::MarhefkaOrin {
            rho: cx.non_negative("environment.rho", required("rho", e.rho, "marhefka_orin")?)?,
        },
        (Some(LawKind::HuntCrossley), _) => NormalLaw::HuntCrossley {
            exponent: cx.positive("environment.exponent", e.exponent.unwrap_or(1.5))?,
            lambda: cx.non_negative(
                "environment.lambda",
                required("lambda", e.lambda, "hunt_crossley")?,
            )?,
        },
        (Some(LawKind::Linear), _) => NormalLaw::Linear {
            damping: cx.non_negative("environment.damping", e.damping.unwrap_or(0.0))?,
        },
        (None, Some(m)) => match m.law() {
            NormalLaw::MarhefkaOrin { rho } => NormalLaw::MarhefkaOrin {
                rho: cx.non_negative("environment.rho", e.rho.unwrap_or(rho))?,
            },
            NormalLaw::HuntCrossley { exponent, lambda } => NormalLaw::HuntCrossley {
                exponent: cx.positive("environment.exponent", e.exponent.unwrap_or(exponent))?,
                lambda: cx.non_negative("environment.lambda", e.lambda.unwrap_or(lambda))?,
            },
            NormalLaw::Linear { damping } => NormalLaw::Linear {
                damping: cx.non_negative("environment.damping", e.damping.unwrap_or(damping))?,
            },
        },
        (None, None) => return Err(cx.err("environment", "needs `law` (or a `material` preset)")),
    };
    // a key of another law than the one in effect is an error, not ignored
    let foreign: &[(&str, bool)] = match law {
        NormalLaw::MarhefkaOrin { .. } => &[
            ("exponent", e.exponent.is_some()),
            ("lambda", e.lambda.is_some()),
            ("damping", e.damping.is_some()),
        ],
        NormalLaw::HuntCrossley { .. } => {
            &[("rho", e.rho.is_some()), ("damping", e.damping.is_some())]
        }
        NormalLaw::Linear { .. } => &[
            ("rho", e.rho.is_some()),
            ("exponent", e.exponent.is_some()),
            ("lambda", e.lambda.is_some()),
        ],
    };
    if let Some((key, _)) = foreign.iter().find(|(_, given)| *given) {
        return Err(cx.err(
            &format!("environment.{key}"),
            "does not belong to the contact law in effect",
        ));
    }
    let stiffness = match (&e.stiffness, material) {
        (Some(p), _) => profile(cx, "environment.stiffness", p)?,
        (None, Some(m)) => Profile::Constant(m.stiffness),
        (None, None) => {
            return Err(cx.err("environment", "needs `stiffness` (or a `material` preset)"))
        }
    };
    let k_min = stiffness.min_over(0.0, duration, 1e-3);
    if !(k_min >= 0.0) {
        return Err(cx.err(
            "environment.stiffness",
            format!("must not be negative during the run, reaches {k_min} N/m"),
        ));
    }
    let offset = match &e.offset {
        Some(o) => profile(cx, "environment.offset", o)?,
        None => Profile::Constant(0.0),
    };
    let friction = match (&e.friction, material) {
        (Some(f), _) => friction(cx, f)?,
        (None, Some(m)) => m.friction(),
        (None, None) => Friction::default(),
    };
    Ok(ContactParts {
        law,
        stiffness,
        friction,
        offset,
    })
}

/// `environment.friction`: μ, viscous friction, the model and its parameters.
fn friction(cx: &Ctx, f: &FrictionSpec) -> Result<Friction, ConfigError> {
    let (model, name, foreign) = match f.model {
        Some(FrictionModelKind::Bristle) => (
            FrictionModel::Bristle,
            "bristle",
            f.smoothing_speed.is_some().then_some("smoothing_speed"),
        ),
        None | Some(FrictionModelKind::Regularised) => (
            FrictionModel::Regularised,
            "regularised",
            f.stiffness.is_some().then_some("stiffness"),
        ),
    };
    if let Some(key) = foreign {
        return Err(cx.err(
            &format!("environment.friction.{key}"),
            format!("does not belong to the friction model in effect (`model = \"{name}\"`)"),
        ));
    }
    Ok(Friction {
        mu: cx.non_negative("environment.friction.mu", f.mu)?,
        viscous: cx.non_negative("environment.friction.viscous", f.viscous)?,
        smoothing_speed: match f.smoothing_speed {
            Some(s) => cx.positive("environment.friction.smoothing_speed", s)?,
            None => Friction::default_smoothing(),
        },
        model,
        stiffness: match f.stiffness {
            Some(s) => cx.positive("environment.friction.stiffness", s)?,
            None => f64::INFINITY,
        },
    })
}
