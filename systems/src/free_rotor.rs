//! Exact free rotation of a symmetric top (body inertia `diag(I_t, I_t, I_a)`).
//!
//! With `I⁻¹ = 1/I_t + (1/I_a − 1/I_t) e₃e₃ᵀ` (`e₃` the lab-frame body axis), the angular velocity
//! is `ω = L/I_t + (1/I_a − 1/I_t)(L·e₃) e₃`. For torque-free motion `L` and `L·e₃` are constant, so
//! the rotation after time `t` is `R(t) = exp(t [L/I_t]×) R₀ exp(t (1/I_a − 1/I_t)(L·e₃) [ẑ]×)`:
//! a lab-frame turn about `L` by `|L| t / I_t` after a body-frame spin about `ẑ`. The two factors
//! commute with each other's generator, so this is exact, and the splitting
//! *half kick – free rotor – half kick* (SPEC §3) is symmetric and time-reversible.

use crate::shape::MassProperties;
use glam::{DQuat, DVec3};

/// Orientation after a torque-free interval `dt` with lab-frame angular momentum `l`.
#[inline]
pub fn rotate(orientation: DQuat, l: DVec3, inertia: &MassProperties, dt: f64) -> DQuat {
    let l_len = l.length();
    if l_len == 0.0 {
        return orientation;
    }
    let axis = orientation * DVec3::Z;
    let lab = DQuat::from_axis_angle(l / l_len, l_len * dt / inertia.transverse);
    let spin_rate = (1.0 / inertia.axial - 1.0 / inertia.transverse) * l.dot(axis);
    let body = DQuat::from_axis_angle(DVec3::Z, spin_rate * dt);
    (lab * orientation * body).normalize()
}

/// Lab-frame angular velocity `ω = I⁻¹ L` of a body with orientation `orientation`.
#[inline]
pub fn angular_velocity(orientation: DQuat, l: DVec3, inertia: &MassProperties) -> DVec3 {
    let axis = orientation * DVec3::Z;
    l / inertia.transverse + (1.0 / inertia.axial - 1.0 / inertia.transverse) * l.dot(axis) * axis
}
