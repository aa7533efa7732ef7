//! The drag closure of SPEC §5 (Mema 2019, Eqs. 9–12): the Hölzer & Sommerfeld (2008) drag
//! coefficient of a spherocylinder at incidence `α`, with the Di Felice (1994) voidage correction.
//!
//! All functions are pure. A particle's drag is `F_D = K_p v'` with the coefficient `K_p ≥ 0`
//! finite at every slip, zero slip included, so the gas solver can treat the exchange
//! semi-implicitly (SPEC §4).

use crate::elliptic::complete_elliptic_e;
use crate::shape::Shape;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// The gas the particles are in (SPEC §4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GasProperties {
    /// Density `ρ_f` (kg/m³); default 1.2.
    pub density: f64,
    /// Dynamic viscosity `μ_f` (Pa s); default 1.8e-5 (the paper gives none).
    pub viscosity: f64,
}

impl Default for GasProperties {
    fn default() -> Self {
        Self {
            density: 1.2,
            viscosity: 1.8e-5,
        }
    }
}

/// Which slip speed the closures' Reynolds number is built from (SPEC §5, key `reynolds`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReynoldsConvention {
    /// `Re = ρ_f d_v |v'| / μ_f`, the paper's definition (default).
    #[default]
    Particle,
    /// `Re = ρ_f d_v ε_f |v'| / μ_f`, built on the superficial slip as CFDEMcoupling and MFiX do.
    Superficial,
}

impl ReynoldsConvention {
    /// The Reynolds number of this convention from the particle Reynolds number
    /// `ρ_f d_v |v'| / μ_f` and the voidage `ε_f` at the particle.
    pub fn apply(self, particle_reynolds: f64, voidage: f64) -> f64 {
        match self {
            Self::Particle => particle_reynolds,
            Self::Superficial => particle_reynolds * voidage,
        }
    }
}

/// How the lengthwise sphericity `Φ∥` is obtained (SPEC §5, key `lengthwise`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LengthwiseSphericity {
    /// `Φ∥ = (π d_v²/4) / (S/2 − A∥)` with the mean longitudinal projection `A∥` (default).
    #[default]
    Exact,
    /// `Φ∥ = Φ⊥`, the shortcut MFiX takes.
    Crosswise,
}

/// A name that is none of an option's variants, from parsing it as text.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {option} `{given}` (expected {expected})")]
pub struct UnknownVariant {
    /// The option being parsed.
    pub option: &'static str,
    /// The text given.
    pub given: String,
    /// The accepted names.
    pub expected: &'static str,
}

impl FromStr for ReynoldsConvention {
    type Err = UnknownVariant;

    /// The variant names as serde writes them: `Particle`, `Superficial`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "Particle" => Ok(Self::Particle),
            "Superficial" => Ok(Self::Superficial),
            _ => Err(UnknownVariant {
                option: "Reynolds convention",
                given: s.to_owned(),
                expected: "Particle or Superficial",
            }),
        }
    }
}

impl FromStr for LengthwiseSphericity {
    type Err = UnknownVariant;

    /// The variant names as serde writes them: `Exact`, `Crosswise`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "Exact" => Ok(Self::Exact),
            "Crosswise" => Ok(Self::Crosswise),
            _ => Err(UnknownVariant {
                option: "lengthwise sphericity",
                given: s.to_owned(),
                expected: "Exact or Crosswise",
            }),
        }
    }
}

impl fmt::Display for ReynoldsConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

impl fmt::Display for LengthwiseSphericity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The drag closure's options (SPEC §5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DragOptions {
    /// Reynolds number convention.
    pub reynolds: ReynoldsConvention,
    /// Lengthwise sphericity model.
    pub lengthwise: LengthwiseSphericity,
}

/// Reynolds number of a particle of volume-equivalent diameter `diameter` at slip speed
/// `slip_speed = |v'|` in voidage `voidage`: `ρ_f d_v |v'| / μ_f`, times `ε_f` for
/// [`ReynoldsConvention::Superficial`] (Mema 2019, after Eq. 10).
pub fn reynolds_number(gas: &GasProperties, diameter: f64, slip_speed: f64, voidage: f64, convention: ReynoldsConvention) -> f64 {
    convention.apply(gas.density * diameter * slip_speed / gas.viscosity, voidage)
}

/// Incidence angle `α = acos(|u·v'| / |v'|) ∈ [0, π/2]` between the unit axis `axis` and the
/// slip `slip` (0: axis along the flow, π/2: broadside).
///
/// Evaluated as `atan2(|u × v'|, |u·v'|)`, the same angle, because `acos` turns the rounding of
/// `|u·v̂| ≈ 1` into an error of `√(2·1e-16) ≈ 1.5e-8` rad where `atan2` stays at 1e-16, and the
/// lift and torque fits rise steeply from α = 0 (as `sin(α)^0.7` for the Zastawny torque at
/// Re = 1): a rod along the flow then gets ~1e-11 of their scale instead of ~1e-5.
/// Exactly 0 for parallel and π/2 for perpendicular vectors. Zero slip has no direction; it
/// gets `α = 0`, at which lift and torque vanish (the drag is zero anyway).
pub fn incidence_angle(axis: DVec3, slip: DVec3) -> f64 {
    axis.cross(slip).length().atan2(axis.dot(slip).abs())
}

/// Area the spherocylinder projects on a plane normal to the flow at incidence `alpha`,
/// `A⊥ = πR² + 2Rl |sin α|` (Mema 2019, Eq. 12).
pub fn crosswise_projected_area(shape: &Shape, alpha: f64) -> f64 {
    crosswise_area_at_sine(shape, alpha.sin())
}

/// [`crosswise_projected_area`] from `sin α`.
fn crosswise_area_at_sine(shape: &Shape, sine: f64) -> f64 {
    let r = shape.radius;
    PI * r * r + 2.0 * r * shape.shaft * sine.abs()
}

/// Mean area the spherocylinder projects on the planes that contain the flow direction,
/// `A∥ = πR² + (4/π) R l E(sin²α)` (Mema 2019, Eq. 12; E from [`complete_elliptic_e`]): the
/// projection on a plane of normal `n` is `πR² + 2Rl √(1 − (u·n)²)`, and `u·n = sin α cos φ` as
/// `n` turns by `φ` about the flow.
pub fn lengthwise_projected_area(shape: &Shape, alpha: f64) -> f64 {
    lengthwise_area_at_sine(shape, alpha.sin())
}

/// [`lengthwise_projected_area`] from `sin α`.
fn lengthwise_area_at_sine(shape: &Shape, sine: f64) -> f64 {
    let r = shape.radius;
    PI * r * r + 4.0 / PI * r * shape.shaft * complete_elliptic_e(sine.powi(2))
}

/// The three sphericities of the Hölzer–Sommerfeld drag coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphericities {
    /// Sphericity `Φ = π d_v² / S` (SPEC §1).
    pub sphericity: f64,
    /// Crosswise sphericity `Φ⊥ = (π d_v²/4) / A⊥`.
    pub crosswise: f64,
    /// Lengthwise sphericity `Φ∥ = (π d_v²/4) / (S/2 − A∥)`, or `Φ⊥` under
    /// [`LengthwiseSphericity::Crosswise`].
    pub lengthwise: f64,
}

impl Sphericities {
    /// The sphericities of `shape` at incidence `alpha` (Mema 2019, Eqs. 10–12).
    pub fn new(shape: &Shape, alpha: f64, lengthwise: LengthwiseSphericity) -> Self {
        ShapeDrag::new(shape).sphericities(alpha, lengthwise)
    }
}

/// What the drag closure needs of a shape that does not depend on the flow, worked out once:
/// `d_v`, the sphere section `π d_v²/4`, `S/2`, `Φ` and the terms of `Re C_D` that depend on `Φ`
/// alone (`16/√Φ`, `Φ^¾`, `10^(0.4 (−log10 Φ)^0.2)`). Each is the expression the per-particle
/// closure would evaluate, so a drag from it is bit for bit the drag from the shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeDrag {
    /// The shape.
    pub shape: Shape,
    /// `d_v` (m).
    pub diameter: f64,
    sphere_section: f64,
    half_surface: f64,
    sphericity: f64,
    terms: SphericityTerms,
}

/// The terms of `Re C_D` that depend on `Φ` alone.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SphericityTerms {
    sixteen_over_root: f64,
    power_three_quarters: f64,
    shape_factor: f64,
}

impl SphericityTerms {
    fn of(sphericity: f64) -> Self {
        Self {
            sixteen_over_root: 16.0 / sphericity.sqrt(),
            power_three_quarters: sphericity.powf(0.75),
            // Φ ≤ 1 for every body; the clamp keeps a sphere's Φ = 1 + 1 ulp from a NaN power.
            shape_factor: 10f64.powf(0.4 * (-sphericity.log10()).max(0.0).powf(0.2)),
        }
    }

    /// `Re · C_D` of Hölzer & Sommerfeld (2008), finite at `Re = 0`:
    /// `8/√Φ∥ + 16/√Φ + 3 √Re / Φ^¾ + 0.42 Re · 10^(0.4 (−log10 Φ)^0.2) / Φ⊥`.
    fn cd_times_re(&self, re: f64, s: &Sphericities) -> f64 {
        8.0 / s.lengthwise.sqrt()
            + self.sixteen_over_root
            + 3.0 * re.sqrt() / self.power_three_quarters
            + 0.42 * re * self.shape_factor / s.crosswise
    }
}

impl ShapeDrag {
    /// The flow-independent part of the closure for `shape`.
    pub fn new(shape: &Shape) -> Self {
        let diameter = shape.volume_equivalent_diameter();
        let sphericity = shape.sphericity();
        Self {
            shape: *shape,
            diameter,
            sphere_section: PI * diameter * diameter / 4.0,
            half_surface: 0.5 * shape.surface(),
            sphericity,
            terms: SphericityTerms::of(sphericity),
        }
    }

    /// The sphericities at incidence `alpha` (Mema 2019, Eqs. 10–12), both areas from one `sin α`.
    pub fn sphericities(&self, alpha: f64, lengthwise: LengthwiseSphericity) -> Sphericities {
        let sine = alpha.sin();
        let crosswise = self.sphere_section / crosswise_area_at_sine(&self.shape, sine);
        let lengthwise = match lengthwise {
            LengthwiseSphericity::Exact => self.sphere_section / (self.half_surface - lengthwise_area_at_sine(&self.shape, sine)),
            LengthwiseSphericity::Crosswise => crosswise,
        };
        Sphericities {
            sphericity: self.sphericity,
            crosswise,
            lengthwise,
        }
    }

    /// The drag on a particle of this shape (see [`drag`]).
    pub fn drag(&self, gas: &GasProperties, options: &DragOptions, axis: DVec3, slip: DVec3, voidage: f64) -> Drag {
        let dv = self.diameter;
        let reynolds = reynolds_number(gas, dv, slip.length(), voidage, options.reynolds);
        let incidence = incidence_angle(axis, slip);
        let sphericities = self.sphericities(incidence, options.lengthwise);
        let chi = di_felice_exponent(reynolds);
        let convention_voidage = options.reynolds.apply(1.0, voidage);
        let coefficient =
            PI / 8.0 * gas.viscosity * dv * voidage.powf(2.0 - chi) * self.terms.cd_times_re(reynolds, &sphericities) / convention_voidage;
        Drag {
            diameter: dv,
            reynolds,
            incidence,
            chi,
            coefficient,
            force: coefficient * slip,
        }
    }
}

/// `Re · C_D` of Hölzer & Sommerfeld (2008) for sphericities `s` (see [`holzer_sommerfeld_cd`]).
fn holzer_sommerfeld_cd_times_re(re: f64, s: &Sphericities) -> f64 {
    SphericityTerms::of(s.sphericity).cd_times_re(re, s)
}

/// Drag coefficient of Hölzer & Sommerfeld (2008) (Mema 2019, Eq. 10):
///
/// `C_D = 8/(Re √Φ∥) + 16/(Re √Φ) + 3/(√Re Φ^¾) + 0.42 · 10^(0.4 (−log10 Φ)^0.2) / Φ⊥`.
///
/// For a sphere (`Φ = Φ⊥ = Φ∥ = 1`) this is `24/Re + 3/√Re + 0.42`. `+∞` at `Re = 0`.
pub fn holzer_sommerfeld_cd(re: f64, s: &Sphericities) -> f64 {
    holzer_sommerfeld_cd_times_re(re, s) / re
}

/// Di Felice (1994) exponent of the voidage correction `ε_f^(2−χ)` (Mema 2019, Eq. 11):
/// `χ = 3.7 − 0.65 exp(−(1.5 − log10 Re)² / 2)`, between 3.05 (at Re ≈ 31.6) and 3.7 (Re → 0 or
/// ∞; exactly 3.7 at `Re = 0`, where `log10 Re = −∞`).
pub fn di_felice_exponent(re: f64) -> f64 {
    let x = 1.5 - re.log10();
    3.7 - 0.65 * (-0.5 * x * x).exp()
}

/// One particle's drag and the numbers it was built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// Volume-equivalent diameter `d_v` of the particle (m).
    pub diameter: f64,
    /// Reynolds number in the chosen convention.
    pub reynolds: f64,
    /// Incidence angle `α` (rad).
    pub incidence: f64,
    /// Di Felice exponent `χ(Re)`.
    pub chi: f64,
    /// `K_p = ½ C_D ρ_f ε_f^(2−χ) (π/4) d_v² |v'|` (kg/s), so that `F_D = K_p v'`. Finite and
    /// positive at every slip: at `|v'| → 0` it tends to the Stokes-regime value
    /// `(π/8) μ_f d_v ε_f^(2−χ) (8/√Φ∥ + 16/√Φ) / ε_c` (`ε_c = ε_f` under the superficial
    /// convention, else 1), `3π μ_f d_v` for a sphere in clear gas.
    pub coefficient: f64,
    /// Drag force `F_D = ½ C_D ρ_f ε_f^(2−χ) (π/4) d_v² |v'| v'` on the particle (N).
    pub force: DVec3,
}

/// The drag on a particle of shape `shape` with unit axis `axis`, slip `slip = v_f − v_p` and
/// voidage `voidage ∈ (0, 1]` at its position (Mema 2019, Eqs. 9–12; Hölzer & Sommerfeld 2008;
/// Di Felice 1994).
///
/// `K_p` is computed as `(π/8) μ_f d_v ε_f^(2−χ) (Re C_D) / ε_c` (the same number as
/// `½ C_D ρ_f ε_f^(2−χ) (π/4) d_v² |v'|`, since `|v'| = Re μ_f / (ρ_f d_v ε_c)`), which stays
/// finite at zero slip where `C_D` does not.
pub fn drag(shape: &Shape, gas: &GasProperties, options: &DragOptions, axis: DVec3, slip: DVec3, voidage: f64) -> Drag {
    ShapeDrag::new(shape).drag(gas, options, axis, slip, voidage)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// The paper particle of SPEC §1: R = 1.5 mm, L = 12 mm.
    fn paper_particle() -> Shape {
        Shape::from_length_and_diameter(0.012, 0.003)
    }

    /// `x` rounds to `quoted`, given to the digit `last_digit`: within half a unit of it.
    fn rounds_to(x: f64, quoted: f64, last_digit: f64) -> bool {
        (x - quoted).abs() <= 0.5 * last_digit
    }

    /// The SPEC §5 check values for the paper particle, each to half a unit of its last quoted
    /// digit (the rounding of the listing): C_D(Re = 100, α = 45°) = 1.5310,
    /// C_D(Re = 1000, α = 90°) = 1.3150, χ(100) = 3.1264.
    #[test]
    fn spec_check_values() {
        let shape = paper_particle();
        let s45 = Sphericities::new(&shape, 45f64.to_radians(), LengthwiseSphericity::Exact);
        let s90 = Sphericities::new(&shape, 90f64.to_radians(), LengthwiseSphericity::Exact);
        let (cd45, cd90) = (holzer_sommerfeld_cd(100.0, &s45), holzer_sommerfeld_cd(1000.0, &s90));
        assert!(rounds_to(cd45, 1.5310, 1e-4), "C_D(100, 45°) = {cd45}");
        assert!(rounds_to(cd90, 1.3150, 1e-4), "C_D(1000, 90°) = {cd90}");
        assert!(rounds_to(di_felice_exponent(100.0), 3.1264, 1e-4));
    }

    /// Sphere limit: for l = 0 every sphericity is 1 at every incidence (the projections are all
    /// πR², S/2 − A∥ = πR²), and C_D is Hölzer–Sommerfeld's sphere curve
    /// `8/Re + 16/Re + 3/√Re + 0.42 = 24/Re + 3/√Re + 0.42`, from Stokes to Newton regime.
    /// Rounding only: 1e-14 relative.
    #[test]
    fn sphere_limit() {
        let sphere = Shape::from_length_and_diameter(0.004, 0.004);
        for deg in [0.0, 30.0, 60.0, 90.0] {
            let s = Sphericities::new(&sphere, f64::to_radians(deg), LengthwiseSphericity::Exact);
            for phi in [s.sphericity, s.crosswise, s.lengthwise] {
                assert!((phi - 1.0).abs() < 1e-14, "α = {deg}°: {s:?}");
            }
            for re in [0.01_f64, 0.1, 1.0, 10.0, 100.0, 1000.0, 1e4, 1e5] {
                let want = 24.0 / re + 3.0 / re.sqrt() + 0.42;
                let got = holzer_sommerfeld_cd(re, &s);
                assert!((got - want).abs() <= 1e-14 * want, "Re = {re}: {got} vs {want}");
            }
        }
    }

    /// χ at Re = 1, 10, 1000 by hand: `3.7 − 0.65 e^(−1.125)` = 3.488975896217073 at Re = 1 and
    /// 1000 (log10 Re = 0 and 3, both 1.5 from the centre), `3.7 − 0.65 e^(−0.125)` =
    /// 3.1263770133200133 at Re = 10 (and 100); the minimum 3.05 at Re = 10^1.5; the limit 3.7 at
    /// Re = 0 without NaN. (e^(−1.125) = 0.32465246735834974, e^(−0.125) = 0.8824969025845955.)
    /// Rounding only: 1e-14.
    #[test]
    fn di_felice_hand_values() {
        let cases = [
            (1.0, 3.488_975_896_217_073),
            (10.0, 3.126_377_013_320_013_3),
            (100.0, 3.126_377_013_320_013_3),
            (1000.0, 3.488_975_896_217_073),
            (10f64.powf(1.5), 3.05),
            (0.0, 3.7),
        ];
        for (re, chi) in cases {
            assert!((di_felice_exponent(re) - chi).abs() < 1e-14, "χ({re}) = {}", di_felice_exponent(re));
        }
    }

    /// Re of the paper particle at |v'| = 1 m/s in the default gas, from the SPEC's d_v =
    /// 5.2955 mm: 1.2 · 5.2955e-3 / 1.8e-5 = 353.0333, give or take the 5e-8 m half-unit of
    /// d_v's last digit, i.e. ±0.0034; the superficial convention at ε_f = 0.4 multiplies it by
    /// 0.4 (rounding only).
    #[test]
    fn reynolds_number_by_hand() {
        let dv = paper_particle().volume_equivalent_diameter();
        let gas = GasProperties::default();
        let re = reynolds_number(&gas, dv, 1.0, 0.4, ReynoldsConvention::Particle);
        assert!((re - 353.0333).abs() <= 0.0034, "Re = {re}");
        let superficial = reynolds_number(&gas, dv, 1.0, 0.4, ReynoldsConvention::Superficial);
        assert!((superficial - 0.4 * re).abs() < 1e-12);
    }

    /// Incidence: along the slip (either way) exactly 0, across it exactly π/2, at 45° and 60°
    /// those angles (the sign of u or v' does not matter), zero slip 0. A unit axis that rounding
    /// leaves a hair off a parallel slip (`v' = −3u` for u = (0, 0.6, 0.8)) gets α ≲ 1e-15, not
    /// the 1.5e-8 of `acos`. Else rounding only: 1e-15.
    #[test]
    fn incidence_angles() {
        let u = DVec3::Z;
        assert_eq!(incidence_angle(u, DVec3::new(0.0, 0.0, 3.0)), 0.0);
        assert_eq!(incidence_angle(u, DVec3::new(0.0, 0.0, -3.0)), 0.0);
        let tilted = DVec3::new(0.0, 0.6, 0.8);
        assert!(incidence_angle(tilted, -3.0 * tilted) < 1e-15);
        assert_eq!(incidence_angle(u, DVec3::new(2.0, 1.0, 0.0)), FRAC_PI_2);
        let diagonal = DVec3::new(1.0, 0.0, 1.0);
        assert!((incidence_angle(u, diagonal) - PI / 4.0).abs() < 1e-15);
        assert!((incidence_angle(-u, diagonal) - PI / 4.0).abs() < 1e-15);
        let sixty = DVec3::new(3f64.sqrt(), 0.0, -1.0);
        assert!((incidence_angle(u, sixty) - PI / 3.0).abs() < 1e-15);
        assert_eq!(incidence_angle(u, DVec3::ZERO), 0.0);
    }

    /// Projections at the two ends by plain geometry: along the flow (α = 0) the rod shows a disc
    /// across it, `A⊥ = πR²`, and its side view in every plane containing the flow,
    /// `A∥ = πR² + 2Rl` (E(0) = π/2); broadside (α = 90°) `A⊥ = πR² + 2Rl`, and
    /// `A∥ = πR² + (4/π) Rl` (E(1) = 1: the side view `2Rl|sin φ|` averaged over the turn φ).
    /// Rounding only: 1e-15 relative.
    #[test]
    fn projected_areas_at_the_ends() {
        let shape = paper_particle();
        let (r, l) = (shape.radius, shape.shaft);
        let disc = PI * r * r;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b;
        assert!(close(crosswise_projected_area(&shape, 0.0), disc));
        assert!(close(lengthwise_projected_area(&shape, 0.0), disc + 2.0 * r * l));
        assert!(close(crosswise_projected_area(&shape, FRAC_PI_2), disc + 2.0 * r * l));
        assert!(close(lengthwise_projected_area(&shape, FRAC_PI_2), disc + 4.0 / PI * r * l));
    }

    /// `lengthwise: Crosswise` sets Φ∥ = Φ⊥ exactly and leaves Φ and Φ⊥ as they are; for the rod
    /// at 45° it lowers C_D's Stokes term slightly (Φ⊥ = 0.84190 > Φ∥ = 0.83858, hand-computed
    /// from the areas).
    #[test]
    fn crosswise_shortcut() {
        let shape = paper_particle();
        let a = 45f64.to_radians();
        let exact = Sphericities::new(&shape, a, LengthwiseSphericity::Exact);
        let shortcut = Sphericities::new(&shape, a, LengthwiseSphericity::Crosswise);
        assert_eq!(shortcut.lengthwise, shortcut.crosswise);
        assert_eq!((shortcut.sphericity, shortcut.crosswise), (exact.sphericity, exact.crosswise));
        assert!(rounds_to(exact.crosswise, 0.84190, 1e-5) && rounds_to(exact.lengthwise, 0.83858, 1e-5));
        assert!(holzer_sommerfeld_cd(1.0, &shortcut) < holzer_sommerfeld_cd(1.0, &exact));
    }

    /// The force is `K_p v'`, along the slip, and equals Eq. 9 term by term,
    /// `½ C_D ρ_f ε_f^(2−χ) (π/4) d_v² |v'| v'` with C_D, χ at the particle's Re, in both Reynolds
    /// conventions and for several slips and voidages. Two orders of the same arithmetic: 1e-13.
    #[test]
    fn force_is_equation_9() {
        let shape = paper_particle();
        let gas = GasProperties::default();
        let dv = shape.volume_equivalent_diameter();
        let axis = DVec3::new(0.0, 0.6, 0.8);
        for reynolds in [ReynoldsConvention::Particle, ReynoldsConvention::Superficial] {
            let options = DragOptions {
                reynolds,
                lengthwise: LengthwiseSphericity::Exact,
            };
            for slip in [DVec3::new(0.0, 0.0, 0.001), DVec3::new(0.3, -0.2, 1.5), DVec3::new(-4.0, 0.0, 0.5)] {
                for voidage in [1.0, 0.7, 0.35] {
                    let d = drag(&shape, &gas, &options, axis, slip, voidage);
                    let speed = slip.length();
                    let eps_c = if reynolds == ReynoldsConvention::Superficial {
                        voidage
                    } else {
                        1.0
                    };
                    let re = gas.density * dv * eps_c * speed / gas.viscosity;
                    assert!((d.reynolds - re).abs() <= 1e-14 * re);
                    let s = Sphericities::new(&shape, incidence_angle(axis, slip), LengthwiseSphericity::Exact);
                    let cd = holzer_sommerfeld_cd(re, &s);
                    let chi = di_felice_exponent(re);
                    let want = 0.5 * cd * gas.density * voidage.powf(2.0 - chi) * PI / 4.0 * dv * dv * speed * slip;
                    assert!(
                        (d.force - want).length() <= 1e-13 * want.length(),
                        "{reynolds:?}, v' {slip}, ε {voidage}"
                    );
                    assert_eq!(d.force, d.coefficient * slip);
                    assert!(d.force.cross(slip).length() <= 1e-15 * d.force.length() * speed && d.force.dot(slip) > 0.0);
                }
            }
        }
    }

    /// Zero slip: no force, and every number finite — Re = 0, α = 0, χ = 3.7 and K_p at its Stokes
    /// value `(π/8) μ d_v ε^(2−χ) (8/√Φ∥ + 16/√Φ)` (÷ ε under the superficial convention). For a
    /// sphere in clear gas that is Stokes' `3π μ d` (rounding: 1e-14). K_p is continuous there:
    /// at |v'| = 1e-9 m/s (Re = 3.5e-7) it is within 1e-3 of the limit (the next term is
    /// `3√Re/Φ^¾ / (8/√Φ∥ + 16/√Φ)` ≈ 1e-4).
    #[test]
    fn zero_slip_is_finite_and_stokes() {
        let gas = GasProperties::default();
        let sphere = Shape::from_length_and_diameter(0.003, 0.003);
        let d = drag(&sphere, &gas, &DragOptions::default(), DVec3::Z, DVec3::ZERO, 1.0);
        assert_eq!((d.reynolds, d.incidence, d.chi, d.force), (0.0, 0.0, 3.7, DVec3::ZERO));
        let stokes = 3.0 * PI * gas.viscosity * 0.003;
        assert!(
            (d.coefficient - stokes).abs() <= 1e-14 * stokes,
            "K_p = {}, 3πμd = {stokes}",
            d.coefficient
        );

        let rod = paper_particle();
        for reynolds in [ReynoldsConvention::Particle, ReynoldsConvention::Superficial] {
            let options = DragOptions {
                reynolds,
                lengthwise: LengthwiseSphericity::Exact,
            };
            let at_rest = drag(&rod, &gas, &options, DVec3::X, DVec3::ZERO, 0.5);
            assert!(at_rest.coefficient.is_finite() && at_rest.force == DVec3::ZERO);
            let s = Sphericities::new(&rod, 0.0, LengthwiseSphericity::Exact);
            let eps_c = reynolds.apply(1.0, 0.5);
            let limit = PI / 8.0
                * gas.viscosity
                * rod.volume_equivalent_diameter()
                * 0.5f64.powf(2.0 - 3.7)
                * (8.0 / s.lengthwise.sqrt() + 16.0 / s.sphericity.sqrt())
                / eps_c;
            assert!((at_rest.coefficient - limit).abs() <= 1e-14 * limit);
            let creeping = drag(&rod, &gas, &options, DVec3::X, DVec3::new(1e-9, 0.0, 0.0), 0.5);
            assert!((creeping.coefficient - limit).abs() <= 1e-3 * limit);
        }
    }

    /// The voidage enters, under the particle convention, only through `ε^(2−χ)`: the ratio of the
    /// forces at ε = 0.5 and ε = 1 is `0.5^(2−χ(Re))` (Re does not change with ε there). And
    /// turning the axis end for end (`u → −u`) gives the identical drag.
    #[test]
    fn voidage_factor_and_axis_reversal() {
        let (shape, gas, options) = (paper_particle(), GasProperties::default(), DragOptions::default());
        let (u, slip) = (DVec3::new(0.48, 0.6, 0.64), DVec3::new(0.1, 0.2, 2.0));
        let clear = drag(&shape, &gas, &options, u, slip, 1.0);
        let dense = drag(&shape, &gas, &options, u, slip, 0.5);
        let ratio = dense.force.length() / clear.force.length();
        assert!((ratio - 0.5f64.powf(2.0 - clear.chi)).abs() <= 1e-14 * ratio);
        assert_eq!(drag(&shape, &gas, &options, -u, slip, 0.5), dense);
    }

    /// The sum `Re C_D` is the coefficient times Re to rounding (1e-15 relative), and is finite
    /// at Re = 0 where C_D is +∞.
    #[test]
    fn cd_times_re_is_finite_at_zero() {
        let s = Sphericities::new(&paper_particle(), 0.7, LengthwiseSphericity::Exact);
        for re in [1e-3, 0.5, 20.0, 3000.0] {
            let (a, b) = (holzer_sommerfeld_cd_times_re(re, &s), re * holzer_sommerfeld_cd(re, &s));
            assert!((a - b).abs() <= 1e-15 * a);
        }
        let at_zero = holzer_sommerfeld_cd_times_re(0.0, &s);
        assert!(at_zero.is_finite() && at_zero > 0.0);
        assert_eq!(holzer_sommerfeld_cd(0.0, &s), f64::INFINITY);
    }

    /// The text names of the options are the serde variant names, both ways; anything else is
    /// refused with the accepted names in the message.
    #[test]
    fn option_names_round_trip() {
        for c in [ReynoldsConvention::Particle, ReynoldsConvention::Superficial] {
            assert_eq!(c.to_string().parse::<ReynoldsConvention>(), Ok(c));
        }
        for l in [LengthwiseSphericity::Exact, LengthwiseSphericity::Crosswise] {
            assert_eq!(l.to_string().parse::<LengthwiseSphericity>(), Ok(l));
        }
        let e = "particle".parse::<ReynoldsConvention>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown Reynolds convention `particle` (expected Particle or Superficial)"
        );
        assert!("exact".parse::<LengthwiseSphericity>().is_err());
    }
}
