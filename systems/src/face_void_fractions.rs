//! The void fraction on every face of the staggered grid, worked out once per gas step.
//!
//! The momentum predictor, the pressure equation's coefficients, its right-hand side, the
//! velocity correction and the k–ε transport each read `ε` on the faces, several times per face
//! in all. Each value is [`GasFields::face_void_fraction`]'s, `ε_face = (ε_lo + ε_hi)/2` between
//! two cells and the one cell's `ε` on a boundary face, taken once while the void fraction is
//! fixed (within one gas step, or one k–ε step), so every reader gets the same bits as before.

use crate::gas_fields::GasFields;

/// `ε` on the faces normal to x, y and z, indexed as [`GasFields::velocity_component`].
#[derive(Clone, Debug, PartialEq)]
pub struct FaceVoidFractions([Vec<f64>; 3]);

impl FaceVoidFractions {
    /// The face values of `fields.void_fraction` now.
    pub fn of(fields: &GasFields) -> Self {
        let axis = |a: usize| {
            let mut values = vec![0.0; fields.velocity_component(a).len()];
            fields.grid.for_each_face(a, &mut values, |_, [i, j, k], value| {
                *value = fields.face_void_fraction(a, i, j, k);
            });
            values
        };
        Self([axis(0), axis(1), axis(2)])
    }

    /// `ε` on the faces normal to `axis` (0, 1, 2).
    #[inline]
    pub fn on(&self, axis: usize) -> &[f64] {
        &self.0[axis]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid_grid::FluidGrid;
    use glam::DVec3;

    /// Every face holds [`GasFields::face_void_fraction`] of its own index, bit for bit, on a grid
    /// with a different count along each axis (so a transposed index would read another cell)
    /// and a void fraction that differs in every cell.
    #[test]
    fn each_face_holds_its_own_mean() {
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.01),
            dims: [3, 4, 5],
        };
        let mut fields = GasFields::new(grid, 1.0);
        for (c, eps) in fields.void_fraction.iter_mut().enumerate() {
            *eps = 0.4 + 0.01 * c as f64 + 1e-9 * (c * c) as f64;
        }
        let faces = FaceVoidFractions::of(&fields);
        for a in 0..3 {
            let (d, _) = grid.face_layout(a);
            assert_eq!(faces.on(a).len(), d[0] * d[1] * d[2]);
            for k in 0..d[2] {
                for j in 0..d[1] {
                    for i in 0..d[0] {
                        let want = fields.face_void_fraction(a, i, j, k);
                        let got = faces.on(a)[fields.face_index(a, [i, j, k])];
                        assert_eq!(got.to_bits(), want.to_bits(), "axis {a}, face ({i}, {j}, {k})");
                    }
                }
            }
        }
    }
}
