//! The reactor box and its six plane walls (SPEC §2, walls).

use bevy_ecs::resource::Resource;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The axis-aligned box `[min, max]` that holds the particles; its faces are the walls
/// (the bottom face, `z = min.z`, is the gas distributor).
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Lower corner (m).
    pub min: DVec3,
    /// Upper corner (m).
    pub max: DVec3,
}

/// One face of the box: the plane `x[axis] = coordinate` with the box on the side of `inward`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// Normal axis (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// Position of the plane along its axis (m).
    pub coordinate: f64,
    /// +1 for the lower face of an axis, −1 for the upper one.
    pub inward: f64,
}

impl Wall {
    /// Signed distance of `p` from the plane, positive inside the box.
    #[inline]
    pub fn distance(&self, p: DVec3) -> f64 {
        self.inward * (p[self.axis] - self.coordinate)
    }

    /// Unit normal pointing into the box.
    #[inline]
    pub fn inward_normal(&self) -> DVec3 {
        let mut n = DVec3::ZERO;
        n[self.axis] = self.inward;
        n
    }
}

impl Domain {
    /// Edge lengths of the box.
    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    /// The six faces: x−, x+, y−, y+, z− (bottom), z+ (top).
    pub fn walls(&self) -> [Wall; 6] {
        let face = |axis: usize, upper: bool| Wall {
            axis,
            coordinate: if upper { self.max[axis] } else { self.min[axis] },
            inward: if upper { -1.0 } else { 1.0 },
        };
        [
            face(0, false),
            face(0, true),
            face(1, false),
            face(1, true),
            face(2, false),
            face(2, true),
        ]
    }

    /// Whether `p` lies inside the box (faces included).
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}
