//! Named material presets for contact: effective stiffness at a tool tip,
//! damping and friction.
//!
//! How the numbers were chosen (assumptions, stated so they can be argued
//! with): the effective normal stiffness of a rigid round tool tip of
//! contact radius `a = 5 mm` pressed into a material of Young's modulus `E`
//! and Poisson ratio `ν` is the flat-punch value `k_s = 2·E·a/(1 − ν²)`
//! (Johnson, *Contact Mechanics*, 1985, §3.4). In series with it sits the
//! tool, force sensor and wrist, taken as `k_t = 2·10⁶ N/m` (an ATI-Delta-class
//! sensor with a short aluminium tool); the preset is `k = k_s·k_t/(k_s + k_t)`,
//! rounded. Moduli (typical handbook values): polyurethane sponge ~30 kPa,
//! expanded polystyrene (EPS, ~20 kg/m³) ~5 MPa, rubber ~5 MPa, pine across
//! the grain ~0.5 GPa, soda-lime glass 70 GPa, steel 200 GPa. Damping is the
//! Hunt-Crossley/Marhefka-Orin form `f = k·δ + ρ·δ·δ̇` with `ρ = 1.5·α·k`
//! (Hunt & Crossley 1975; Marhefka & Orin 1999), `α` (s/m) larger for lossy
//! foams than for glass and steel. Dry-friction coefficients are for a steel
//! (or polished aluminium) tip on the material, dry, from common engineering
//! tables (glass 0.2-0.5, steel 0.4-0.8 dry, wood 0.2-0.6, rubber 0.6-1.0,
//! foams 0.5-0.7): a middle value is taken. The sponge, polystyrene, wood
//! and glass presets are the four surfaces of [LlamaPA10] (Fig. 7.17).

use crate::contact::{Friction, NormalLaw};

/// A contact material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Preset name.
    pub name: &'static str,
    /// Effective normal stiffness `k_e`, N/m.
    pub stiffness: f64,
    /// Hunt-Crossley damping factor `α`, s/m (`ρ = 1.5·α·k_e`).
    pub alpha: f64,
    /// Dry friction coefficient `μ`.
    pub mu: f64,
    /// Viscous friction along the surface, N·s/m.
    pub viscous: f64,
}

impl Material {
    /// The normal law of this material: Marhefka-Orin (Hunt-Crossley with
    /// exponent 1), `ρ = 1.5·α·k_e`, N·s/m².
    pub fn law(&self) -> NormalLaw {
        NormalLaw::MarhefkaOrin {
            rho: 1.5 * self.alpha * self.stiffness,
        }
    }

    /// Coulomb plus viscous friction of this material.
    pub fn friction(&self) -> Friction {
        Friction {
            mu: self.mu,
            viscous: self.viscous,
            ..Friction::default()
        }
    }
}

/// Every preset.
pub const MATERIALS: [Material; 7] = [
    // [LlamaPA10]'s sponge. k: PU foam E ≈ 30 kPa, ν ≈ 0.3: k_s = 2·3e4·5e-3/0.91
    // ≈ 330 N/m (≪ k_t), rounded to 300. α = 2 s/m: the lossiest preset (an
    // open-cell foam dissipates most of the work of compressing it).
    Material {
        name: "sponge",
        stiffness: 3.0e2,
        alpha: 2.0,
        mu: 0.6,
        viscous: 5.0,
    },
    // [LlamaPA10]'s expanded polystyrene. k: EPS ~20 kg/m³, E ≈ 5 MPa, ν ≈ 0.1:
    // k_s ≈ 5.05e4 N/m, in series with k_t: 4.9e4, rounded to 5e4 (the test
    // below). α = 0.8 s/m: a closed-cell foam, crushable, less lossy than the sponge.
    Material {
        name: "polystyrene",
        stiffness: 5.0e4,
        alpha: 0.8,
        mu: 0.5,
        viscous: 1.0,
    },
    // k: E ≈ 5 MPa, ν ≈ 0.5: k_s ≈ 6.7e4 N/m, rounded to 6.5e4. α = 0.5 s/m.
    Material {
        name: "rubber",
        stiffness: 6.5e4,
        alpha: 0.5,
        mu: 0.8,
        viscous: 1.0,
    },
    // [LlamaPA10]'s ¾ in. wood board. k: pine across the grain E ≈ 0.5 GPa,
    // ν ≈ 0.3: k_s ≈ 5.5e6 N/m, in series with k_t = 2e6: 1.47e6, rounded down
    // to 1.4e6. α = 0.3 s/m: wood is markedly more lossy than glass or metal.
    Material {
        name: "wood",
        stiffness: 1.4e6,
        alpha: 0.3,
        mu: 0.4,
        viscous: 0.0,
    },
    // [LlamaPA10]'s ¼ in. glass. k: soda-lime E = 70 GPa, ν ≈ 0.22: k_s ≈ 7.4e8
    // N/m, so the tool/sensor/wrist k_t = 2e6 sets the preset (k ≈ 1.99e6).
    // α = 0.08 s/m: the least lossy preset, the bottom of the 0.08-0.32 s/m
    // Hunt & Crossley (1975) report for impacts of hard solids (steel, bronze,
    // ivory); the foams' and wood's larger α are ASSUMED, ordered by how lossy
    // the materials are.
    Material {
        name: "glass",
        stiffness: 2.0e6,
        alpha: 0.08,
        mu: 0.3,
        viscous: 0.0,
    },
    // k: E = 200 GPa: k_s ≫ k_t, so k = k_t = 2e6. α = 0.1 s/m (hard metal).
    Material {
        name: "steel",
        stiffness: 2.0e6,
        alpha: 0.1,
        mu: 0.5,
        viscous: 0.0,
    },
    // k: E = 70 GPa: k_s ≫ k_t, so k = k_t = 2e6. α = 0.1 s/m (hard metal).
    Material {
        name: "aluminium",
        stiffness: 2.0e6,
        alpha: 0.1,
        mu: 0.6,
        viscous: 0.0,
    },
];

/// The preset called `name` (case-insensitive), or `None`.
pub fn material(name: &str) -> Option<Material> {
    MATERIALS
        .iter()
        .find(|m| m.name.eq_ignore_ascii_case(name))
        .copied()
}

/// The names of the presets, for error messages.
pub fn names() -> Vec<&'static str> {
    MATERIALS.iter().map(|m| m.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_ordered_and_found() {
        let s = material("Sponge").unwrap();
        let g = material("glass").unwrap();
        assert!(s.stiffness < material("polystyrene").unwrap().stiffness);
        assert!(material("wood").unwrap().stiffness < g.stiffness);
        assert!(material("cheese").is_none());
        // flat punch, a = 5 mm: EPS 2·5e6·5e-3/(1−0.1²) ≈ 5.05e4 N/m
        assert!((2.0 * 5e6 * 5e-3 / (1.0 - 0.01) - 5.0e4f64).abs() / 5.0e4 < 0.02);
        assert!(matches!(g.law(), NormalLaw::MarhefkaOrin { rho } if rho > 0.0));
        assert_eq!(names().len(), MATERIALS.len());
    }
}
