//! The faces and cells around one face of the staggered grid that the momentum predictor's terms
//! read ([`crate::vans`], [`crate::viscous_stress`], [`crate::conservative_convection`]).

use crate::gas_fields::GasFields;
/// The stencil of the face `idx` of velocity component `a`: the face's own value, its neighbours
/// along each axis `b` (below and above, ghost values beyond a boundary), the faces two steps
/// away where they lie in the grid (the far points of the second-order schemes), and the two
/// cells it separates (`hi == lo` for a top face, whose other side is the outlet).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FaceStencil {
    /// The velocity component.
    pub a: usize,
    /// The face's index.
    pub idx: [usize; 3],
    /// The void fraction on the face ([`GasFields::face_void_fraction`]).
    pub eps: f64,
    /// The cell below the face along `a`.
    pub lo: [usize; 3],
    /// The cell above the face along `a` (`lo` for a top face).
    pub hi: [usize; 3],
    /// `u_a` on the face.
    pub here: f64,
    /// `u_a` on the faces below and above along each axis.
    pub neighbours: [[f64; 2]; 3],
    /// `u_a` on the faces two below and two above along each axis (`None` outside the grid).
    pub far: [[Option<f64>; 2]; 3],
}

impl FaceStencil {
    /// The cells beyond `lo` and `hi` across the edge on side `side` (−1 below, +1 above) along
    /// `b ≠ a` of this face's control volume, or `None` where that edge lies on a boundary.
    pub fn across(&self, fields: &GasFields, b: usize, side: isize) -> Option<[[usize; 3]; 2]> {
        let m = self.lo[b] as isize + side;
        (0..fields.grid.dims[b] as isize).contains(&m).then(|| {
            let (mut lo, mut hi) = (self.lo, self.hi);
            lo[b] = m as usize;
            hi[b] = m as usize;
            [lo, hi]
        })
    }

    /// A cell field on that edge: the mean of the four cells around it, or of `lo` and `hi` on a
    /// boundary.
    pub fn edge_mean(&self, fields: &GasFields, field: &[f64], b: usize, side: isize) -> f64 {
        let g = &fields.grid;
        let at = |c: [usize; 3]| field[g.flat(c[0], c[1], c[2])];
        match self.across(fields, b, side) {
            Some([lo_across, hi_across]) => 0.25 * (at(self.lo) + at(self.hi) + at(lo_across) + at(hi_across)),
            None => 0.5 * (at(self.lo) + at(self.hi)),
        }
    }

    /// `u_b` on the two `b`-faces that meet that edge, the one of `lo` and the one of `hi`.
    pub fn edge_velocities(&self, fields: &GasFields, b: usize, side: isize) -> [f64; 2] {
        let m = self.lo[b] + usize::from(side > 0);
        [self.lo, self.hi].map(|c| {
            let mut f = c;
            f[b] = m;
            fields.velocity_component(b)[fields.face_index(b, f)]
        })
    }
}
