//! Spherocylinder geometry and mass properties (SPEC §1).
//!
//! A spherocylinder is a cylinder of radius `R` and shaft length `l` capped by two hemispheres;
//! its total length is `L = l + 2R`. A sphere is the spherocylinder with `l = 0`.

use bevy_ecs::component::Component;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The shape of one particle: a spherocylinder of cylinder radius `radius` (R) and shaft length
/// `shaft` (l), in metres. The body axis is the body-frame z axis.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// Cylinder and cap radius `R` (m).
    pub radius: f64,
    /// Shaft length `l` of the cylindrical part (m); zero for a sphere.
    pub shaft: f64,
}

impl Shape {
    /// The spherocylinder of total length `length` (`L = l + 2R`) and width `diameter` (`2R`).
    pub fn from_length_and_diameter(length: f64, diameter: f64) -> Self {
        Self {
            radius: 0.5 * diameter,
            shaft: length - diameter,
        }
    }

    /// Half the shaft length, `l/2`: the end-sphere centres sit at `r ± (l/2) u`.
    pub fn half_shaft(&self) -> f64 {
        0.5 * self.shaft
    }

    /// Total length `L = l + 2R`.
    pub fn length(&self) -> f64 {
        self.shaft + 2.0 * self.radius
    }

    /// Width `2R`.
    pub fn width(&self) -> f64 {
        2.0 * self.radius
    }

    /// Aspect ratio `L / 2R`.
    pub fn aspect_ratio(&self) -> f64 {
        self.length() / self.width()
    }

    /// Volume `V = πR²l + 4/3 πR³`.
    pub fn volume(&self) -> f64 {
        let r = self.radius;
        PI * r * r * self.shaft + 4.0 / 3.0 * PI * r * r * r
    }

    /// Surface area `S = 2πRl + 4πR²`.
    pub fn surface(&self) -> f64 {
        let r = self.radius;
        2.0 * PI * r * self.shaft + 4.0 * PI * r * r
    }

    /// Volume-equivalent diameter `d_v = (6V/π)^(1/3)`.
    pub fn volume_equivalent_diameter(&self) -> f64 {
        (6.0 * self.volume() / PI).cbrt()
    }

    /// Sphericity `Φ = π d_v² / S`.
    pub fn sphericity(&self) -> f64 {
        let dv = self.volume_equivalent_diameter();
        PI * dv * dv / self.surface()
    }

    /// Mass and principal moments of inertia for solid density `density` (kg/m³).
    pub fn mass_properties(&self, density: f64) -> MassProperties {
        let r = self.radius;
        let l = self.shaft;
        let cylinder = density * PI * r * r * l;
        let caps = density * 4.0 / 3.0 * PI * r * r * r;
        // SPEC §1: I_a = m_c R²/2 + 2/5 m_h R²
        let axial = cylinder * r * r / 2.0 + 0.4 * caps * r * r;
        // SPEC §1: I_t = m_c (3R² + l²)/12 + m_h (2R²/5 + l²/4 + 3lR/8)
        let transverse = cylinder * (3.0 * r * r + l * l) / 12.0 + caps * (0.4 * r * r + l * l / 4.0 + 3.0 * l * r / 8.0);
        MassProperties::new(cylinder + caps, axial, transverse)
    }
}

/// Mass `m = ρ_p V` and the body-frame inertia tensor `diag(I_t, I_t, I_a)` of a particle.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassProperties {
    /// Mass `m` (kg).
    pub mass: f64,
    /// Moment of inertia about the body axis, `I_a` (kg m²).
    pub axial: f64,
    /// Moment of inertia about any axis through the centre normal to the body axis, `I_t` (kg m²).
    pub transverse: f64,
    /// `1/m`, kept so that the integrator multiplies instead of dividing.
    pub inverse_mass: f64,
    /// `1/I_a`.
    pub inverse_axial: f64,
    /// `1/I_t`.
    pub inverse_transverse: f64,
}

impl MassProperties {
    /// Mass properties from mass `m` and principal moments `I_a`, `I_t`.
    pub fn new(mass: f64, axial: f64, transverse: f64) -> Self {
        Self {
            mass,
            axial,
            transverse,
            inverse_mass: 1.0 / mass,
            inverse_axial: 1.0 / axial,
            inverse_transverse: 1.0 / transverse,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper particle of SPEC §1 (R = 1.5 mm, L = 12 mm, ρ_p = 1395 kg/m³) against the SPEC's
    /// listed values, each to half a unit of its last quoted digit (the rounding of the listing).
    #[test]
    fn paper_particle_matches_spec_values() {
        let s = Shape::from_length_and_diameter(0.012, 0.003);
        let close = |a: f64, quoted: f64, last_digit: f64| (a - quoted).abs() <= 0.5 * last_digit;
        assert!(close(s.volume(), 7.7754e-8, 1e-12), "V = {}", s.volume());
        assert!(close(s.surface(), 1.13097e-4, 1e-9), "S = {}", s.surface());
        assert!(close(s.volume_equivalent_diameter(), 5.2955e-3, 1e-7));
        assert!(close(s.sphericity(), 0.7790, 1e-4));
        assert!(close(s.mass_properties(1395.0).mass, 1.0847e-4, 1e-8));
        assert_eq!(s.aspect_ratio(), 4.0);
    }

    /// A sphere (l = 0) has Φ = 1, d_v = 2R and I = 2/5 m R² about every axis (exact to rounding).
    #[test]
    fn sphere_limit() {
        let s = Shape::from_length_and_diameter(0.004, 0.004);
        assert!((s.sphericity() - 1.0).abs() < 1e-14);
        assert!((s.volume_equivalent_diameter() - 0.004).abs() < 1e-15);
        let m = s.mass_properties(2500.0);
        let i = 0.4 * m.mass * 0.002 * 0.002;
        assert!((m.axial - i).abs() < 1e-14 * i);
        assert!((m.transverse - i).abs() < 1e-14 * i);
    }

    /// Transverse inertia against an independent numerical integration of `∫ (x² + z²) dm` over
    /// the solid (midpoint rule on a fine grid); the grid error bounds the tolerance at 1e-3.
    #[test]
    fn transverse_inertia_by_quadrature() {
        let s = Shape::from_length_and_diameter(0.012, 0.003);
        let (r, h) = (s.radius, s.half_shaft());
        let n = 120;
        let (dx, dz) = (2.0 * r / n as f64, 2.0 * (h + r) / (4 * n) as f64);
        let (mut mass, mut inertia) = (0.0, 0.0);
        for ix in 0..n {
            let x = -r + (ix as f64 + 0.5) * dx;
            for iy in 0..n {
                let y = -r + (iy as f64 + 0.5) * dx;
                for iz in 0..4 * n {
                    let z = -h - r + (iz as f64 + 0.5) * dz;
                    let zc = z.clamp(-h, h);
                    if x * x + y * y + (z - zc) * (z - zc) <= r * r {
                        let dm = dx * dx * dz;
                        mass += dm;
                        inertia += dm * (x * x + z * z);
                    }
                }
            }
        }
        let m = s.mass_properties(1.0);
        assert!(((mass - m.mass) / m.mass).abs() < 1e-3);
        assert!(((inertia - m.transverse) / m.transverse).abs() < 1e-3);
    }
}
