//! The faces and cells around one face of the staggered grid that the momentum predictor's terms
//! read ([`crate::vans`], [`crate::viscous_stress`], [`crate::conservative_convection`]).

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
