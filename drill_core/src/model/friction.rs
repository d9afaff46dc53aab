//! Friction laws for the bit-rock contact and for the rig's brake, behind one trait.

use std::fmt::Debug;

/// A friction law: the torque a contact exerts against the rotation of the bit.
///
/// `scale` is the contact's torque level in N m (μ·WOB·Rb for bit-rock contact, the pad
/// friction times force times radius for the brake); a law shapes it by speed. `applied` is the
/// torque the rest of the string exerts on the bit at this instant, which laws with a real stick
/// phase need to hold the bit still with exactly the torque required, no more.
pub trait FrictionLaw: Send + Sync + Debug {
    /// Friction torque [N m], positive when it opposes positive rotation.
    fn torque(&self, omega: f64, scale: f64, applied: f64) -> f64;
    /// The name used in parameter files (`bit_rock.friction_law`).
    fn name(&self) -> &'static str;
    /// The torque and its partial derivatives at one point, for the stiff integrator's
    /// Jacobian. Where the law switches (stick band, saturation) they are those of the branch
    /// `torque` takes there: the error control, not the Jacobian, has to handle the switch.
    fn partials(&self, omega: f64, scale: f64, applied: f64) -> Partials;
}

/// A friction torque with its partial derivatives by speed, applied torque and scale.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Partials {
    pub torque: f64,
    pub d_omega: f64,
    pub d_applied: f64,
    pub d_scale: f64,
}

/// The thesis's velocity-weakening torque on bit (eqs. 3.6-3.7):
/// `Tf = Fb · 2 k̄ ω / (ω² + k̄²)`, peaking at `Fb` when `ω = k̄`.
///
/// It is smooth and odd, zero at rest: near ω = 0 it acts as a very stiff viscous damper
/// (slope 2·Fb/k̄), which is what lets the bit turn briefly backwards as in Fig. 3.13.
#[derive(Debug, Clone, Copy)]
pub struct ThesisTob {
    /// k̄ [rad/s], the velocity at which the torque peaks.
    pub velocity_threshold: f64,
}

impl FrictionLaw for ThesisTob {
    #[inline]
    fn torque(&self, omega: f64, scale: f64, _applied: f64) -> f64 {
        let k = self.velocity_threshold;
        scale * 2.0 * k * omega / (omega * omega + k * k)
    }
    fn name(&self) -> &'static str {
        "thesis_tob"
    }
    fn partials(&self, omega: f64, scale: f64, _applied: f64) -> Partials {
        let k = self.velocity_threshold;
        let den = omega * omega + k * k;
        let shape = 2.0 * k * omega / den;
        Partials {
            torque: self.torque(omega, scale, 0.0),
            d_omega: scale * 2.0 * k * (k * k - omega * omega) / (den * den),
            d_applied: 0.0,
            d_scale: shape,
        }
    }
}

/// Karnopp stick/slip with an exponential Stribeck curve and a viscous term.
///
/// Slipping: `sign(ω)·Tc·(1 + (r−1)·exp(−|ω|/vs)) + b·ω` with `Tc = scale`, static ratio `r`.
/// Sticking (|ω| below the stick band): the friction balances the applied torque up to the
/// static level `r·Tc`, so a stuck bit stays stuck until the string winds up enough to break it
/// free. The band makes the law usable by ODE solvers without event detection (Karnopp 1985).
#[derive(Debug, Clone, Copy)]
pub struct Karnopp {
    /// Static over Coulomb friction, ≥ 1 (μs/μc; 0.8/0.5 = 1.6 in Navarro-López & Cortés 2007).
    pub static_ratio: f64,
    /// vs [rad/s], decay speed of the Stribeck drop from static to Coulomb level.
    pub stribeck_velocity: f64,
    /// Half-width [rad/s] of the band around zero speed treated as sticking.
    pub stick_velocity: f64,
    /// b [N m s/rad], viscous part of the contact.
    pub viscous: f64,
}

impl FrictionLaw for Karnopp {
    #[inline]
    fn torque(&self, omega: f64, scale: f64, applied: f64) -> f64 {
        if scale == 0.0 {
            // No normal force (a released brake, no WOB): what the general case gives, without
            // its exp; the braked rig's sweep spends most of its steps here.
            return if omega.abs() < self.stick_velocity {
                0.0
            } else {
                self.viscous * omega
            };
        }
        let stat = self.static_ratio * scale;
        if omega.abs() < self.stick_velocity {
            applied.clamp(-stat, stat)
        } else {
            let level = scale
                * (1.0 + (self.static_ratio - 1.0) * (-omega.abs() / self.stribeck_velocity).exp());
            omega.signum() * level + self.viscous * omega
        }
    }
    fn name(&self) -> &'static str {
        "karnopp"
    }
    fn partials(&self, omega: f64, scale: f64, applied: f64) -> Partials {
        let torque = self.torque(omega, scale, applied);
        let r = self.static_ratio;
        if omega.abs() < self.stick_velocity {
            let stat = r * scale;
            // Holding: friction follows the applied torque; saturated: it follows the scale.
            return if scale == 0.0 {
                Partials::default()
            } else if applied.abs() < stat {
                Partials {
                    torque,
                    d_applied: 1.0,
                    ..Partials::default()
                }
            } else {
                Partials {
                    torque,
                    d_scale: applied.signum() * r,
                    ..Partials::default()
                }
            };
        }
        let decay = (-omega.abs() / self.stribeck_velocity).exp();
        Partials {
            torque,
            d_omega: -scale * (r - 1.0) * decay / self.stribeck_velocity + self.viscous,
            d_applied: 0.0,
            d_scale: omega.signum() * (1.0 + (r - 1.0) * decay),
        }
    }
}

/// Coulomb plus viscous friction, with the same stick band as [`Karnopp`] but no Stribeck drop:
/// the static level equals the Coulomb level.
#[derive(Debug, Clone, Copy)]
pub struct CoulombViscous {
    pub stick_velocity: f64,
    pub viscous: f64,
}

impl FrictionLaw for CoulombViscous {
    #[inline]
    fn torque(&self, omega: f64, scale: f64, applied: f64) -> f64 {
        Karnopp {
            static_ratio: 1.0,
            stribeck_velocity: 1.0,
            stick_velocity: self.stick_velocity,
            viscous: self.viscous,
        }
        .torque(omega, scale, applied)
    }
    fn name(&self) -> &'static str {
        "coulomb_viscous"
    }
    fn partials(&self, omega: f64, scale: f64, applied: f64) -> Partials {
        Karnopp {
            static_ratio: 1.0,
            stribeck_velocity: 1.0,
            stick_velocity: self.stick_velocity,
            viscous: self.viscous,
        }
        .partials(omega, scale, applied)
    }
}

crate::param_enum! {
    /// The laws a `*.friction_law` parameter can name.
    pub enum FrictionLawKind {
        ThesisTob = "thesis_tob",
        Karnopp = "karnopp",
        CoulombViscous = "coulomb_viscous",
    }
}

/// One of the laws a parameter file can name, as the plant holds it. An enum rather than an
/// `Arc<dyn FrictionLaw>`: the set is closed (the names above), the plant stays plain data with
/// no reference count to clone, and a call is a match instead of a vtable lookup (measured on
/// a stiff 100 s run: 1 % fewer instructions, the same results).
#[derive(Debug, Clone, Copy)]
pub enum NamedLaw {
    ThesisTob(ThesisTob),
    Karnopp(Karnopp),
    CoulombViscous(CoulombViscous),
}

impl NamedLaw {
    /// Whether the law exerts no torque at all without a normal force (zero scale), at any
    /// speed: a contact so unloaded, a released brake or a bit off bottom, then needs no
    /// evaluation. Not so for a law with a viscous term, which drags regardless.
    #[inline]
    pub fn is_free_unloaded(&self) -> bool {
        match self {
            NamedLaw::ThesisTob(_) => true,
            NamedLaw::Karnopp(l) => l.viscous == 0.0,
            NamedLaw::CoulombViscous(l) => l.viscous == 0.0,
        }
    }
}

impl FrictionLaw for NamedLaw {
    #[inline]
    fn torque(&self, omega: f64, scale: f64, applied: f64) -> f64 {
        match self {
            NamedLaw::ThesisTob(l) => l.torque(omega, scale, applied),
            NamedLaw::Karnopp(l) => l.torque(omega, scale, applied),
            NamedLaw::CoulombViscous(l) => l.torque(omega, scale, applied),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            NamedLaw::ThesisTob(l) => l.name(),
            NamedLaw::Karnopp(l) => l.name(),
            NamedLaw::CoulombViscous(l) => l.name(),
        }
    }
    #[inline]
    fn partials(&self, omega: f64, scale: f64, applied: f64) -> Partials {
        match self {
            NamedLaw::ThesisTob(l) => l.partials(omega, scale, applied),
            NamedLaw::Karnopp(l) => l.partials(omega, scale, applied),
            NamedLaw::CoulombViscous(l) => l.partials(omega, scale, applied),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn thesis_law_peaks_at_threshold_with_full_scale() {
        let law = ThesisTob {
            velocity_threshold: 0.3,
        };
        assert_relative_eq!(law.torque(0.3, 100.0, 0.0), 100.0, epsilon = 1e-12);
        assert!(law.torque(0.2, 100.0, 0.0) < 100.0);
        assert!(law.torque(0.4, 100.0, 0.0) < 100.0);
        assert_relative_eq!(law.torque(-2.0, 100.0, 0.0), -law.torque(2.0, 100.0, 0.0));
        assert_eq!(law.torque(0.0, 100.0, 0.0), 0.0);
    }

    #[test]
    fn karnopp_sticks_until_static_level_then_slips_lower() {
        let law = Karnopp {
            static_ratio: 1.6,
            stribeck_velocity: 1.0,
            stick_velocity: 0.01,
            viscous: 0.0,
        };
        // Stuck: friction cancels the applied torque exactly.
        assert_eq!(law.torque(0.0, 10.0, 12.0), 12.0);
        // Beyond the static level the friction saturates, so the bit breaks free.
        assert_eq!(law.torque(0.0, 10.0, 20.0), 16.0);
        // Slipping fast: Coulomb level; the Stribeck drop lies in between.
        assert_relative_eq!(law.torque(50.0, 10.0, 0.0), 10.0, epsilon = 1e-12);
        let mid = law.torque(1.0, 10.0, 0.0);
        assert!(mid > 10.0 && mid < 16.0);
        assert_eq!(law.torque(-50.0, 10.0, 0.0), -law.torque(50.0, 10.0, 0.0));
    }

    /// Central differences of `torque` away from the switches must match `partials`.
    #[test]
    fn partials_match_finite_differences_of_the_torque() {
        let laws: [&dyn FrictionLaw; 3] = [
            &ThesisTob {
                velocity_threshold: 0.3,
            },
            &Karnopp {
                static_ratio: 1.6,
                stribeck_velocity: 1.1,
                stick_velocity: 0.01,
                viscous: 0.7,
            },
            &CoulombViscous {
                stick_velocity: 0.01,
                viscous: 2.0,
            },
        ];
        // (omega, scale, applied): slipping both ways, near the peak, stuck below and at the
        // static level.
        let points = [
            (0.2, 100.0, 0.0),
            (-3.0, 50.0, 10.0),
            (0.31, 7.0, -2.0),
            (0.0, 10.0, 12.0),
            (0.005, 10.0, -30.0),
        ];
        for law in laws {
            for &(w, s, a) in &points {
                let p = law.partials(w, s, a);
                assert_eq!(p.torque, law.torque(w, s, a), "{}", law.name());
                let d = 1e-6;
                let fd = |f: &dyn Fn(f64) -> f64, x: f64| (f(x + d) - f(x - d)) / (2.0 * d);
                let dw = fd(&|x| law.torque(x, s, a), w);
                let da = fd(&|x| law.torque(w, s, x), a);
                let ds = fd(&|x| law.torque(w, x, a), s);
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-5 * (1.0 + x.abs().max(y.abs()));
                assert!(
                    close(p.d_omega, dw) && close(p.d_applied, da) && close(p.d_scale, ds),
                    "{} at {:?}: {:?} vs ({dw}, {da}, {ds})",
                    law.name(),
                    (w, s, a),
                    p
                );
            }
        }
    }

    /// What `is_free_unloaded` promises, checked on each law with and without a viscous term:
    /// at zero scale the torque and its partials by speed and applied torque vanish at every
    /// speed (the stick band's included), so the plant may skip the law.
    #[test]
    fn a_law_free_unloaded_exerts_nothing_at_zero_scale() {
        let karnopp = |viscous| Karnopp {
            static_ratio: 1.6,
            stribeck_velocity: 1.1,
            stick_velocity: 0.01,
            viscous,
        };
        let laws = [
            NamedLaw::ThesisTob(ThesisTob {
                velocity_threshold: 0.3,
            }),
            NamedLaw::Karnopp(karnopp(0.0)),
            NamedLaw::Karnopp(karnopp(0.7)),
            NamedLaw::CoulombViscous(CoulombViscous {
                stick_velocity: 0.01,
                viscous: 0.0,
            }),
            NamedLaw::CoulombViscous(CoulombViscous {
                stick_velocity: 0.01,
                viscous: 2.0,
            }),
        ];
        let free: Vec<bool> = laws.iter().map(NamedLaw::is_free_unloaded).collect();
        assert_eq!(free, [true, true, false, true, false]);
        for law in laws {
            let mut drags = false;
            for w in [-30.0, -0.5, -0.005, 0.0, 0.003, 0.3, 7.0] {
                for a in [-50.0, 0.0, 12.0] {
                    let p = law.partials(w, 0.0, a);
                    drags |= p.torque != 0.0 || p.d_omega != 0.0 || p.d_applied != 0.0;
                }
            }
            assert_eq!(drags, !law.is_free_unloaded(), "{law:?}");
        }
    }

    #[test]
    fn coulomb_viscous_adds_viscous_and_has_no_stribeck_drop() {
        let law = CoulombViscous {
            stick_velocity: 0.01,
            viscous: 2.0,
        };
        assert_relative_eq!(law.torque(1.0, 10.0, 0.0), 12.0);
        assert_relative_eq!(law.torque(0.02, 10.0, 0.0), 10.04);
        assert_eq!(law.torque(0.0, 10.0, 25.0), 10.0);
    }
}
