//! Checkpoints: the complete particle state and contact histories, versioned and checksummed.
//!
//! Layout: the 8 magic bytes `SPHFCKPT`, format version (u32 LE), payload length (u64 LE), CRC-32
//! of the payload (u32 LE), then the payload (postcard encoding of [`Checkpoint`]).

use crate::atomic::write_atomic;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};
use spheroflow_systems::components::ContactForce;
use spheroflow_systems::contact_law::ContactHistory;
use spheroflow_systems::domain::Domain;
use spheroflow_systems::neighbours::WallHistory;
use spheroflow_systems::shape::Shape;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"SPHFCKPT";
/// Version of the checkpoint layout this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 8 + 4;

/// One particle's state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleRecord {
    /// Shape.
    pub shape: Shape,
    /// Centre (m).
    pub position: DVec3,
    /// Orientation.
    pub orientation: DQuat,
    /// Velocity (m/s).
    pub velocity: DVec3,
    /// Angular momentum (kg m²/s).
    pub angular_momentum: DVec3,
    /// Contact force and torque of the last step (the Verlet half kick needs them).
    pub contact: ContactForce,
}

/// Everything needed to continue from a state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// DEM steps completed.
    pub step: u64,
    /// Time step of the run that wrote it (s).
    pub time_step: f64,
    /// Solid density (kg/m³).
    pub density: f64,
    /// Particles, in index order.
    pub particles: Vec<ParticleRecord>,
    /// Histories of listed particle pairs `(first, second, history)`.
    pub pair_history: Vec<(u32, u32, ContactHistory)>,
    /// Histories of listed particle–wall pairs `(particle, wall, history)`.
    pub wall_history: Vec<(u32, u8, WallHistory)>,
}

/// Why a checkpoint could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// I/O failure.
    #[error("checkpoint {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// Not a checkpoint, from another version, truncated or corrupted.
    #[error("checkpoint {}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl Checkpoint {
    /// Why this checkpoint cannot start a run of particles `shape` of `density` in `domain`, if
    /// it cannot: other particles, centres outside the box, or histories that name particles or
    /// walls that do not exist.
    pub fn mismatch(&self, shape: &Shape, density: f64, domain: &Domain) -> Option<String> {
        if self.particles.is_empty() {
            return Some("holds no particles".into());
        }
        if let Some(p) = self.particles.iter().find(|p| p.shape != *shape) {
            return Some(format!("its particles are {:?}, the scenario's are {:?}", p.shape, shape));
        }
        if self.density != density {
            return Some(format!("its density is {} kg/m³, the scenario's {density} kg/m³", self.density));
        }
        if let Some(p) = self.particles.iter().find(|p| !domain.contains(p.position)) {
            return Some(format!("a particle centre {} lies outside the scenario's box", p.position));
        }
        let n = self.particles.len() as u32;
        let sorted_pairs = self.pair_history.windows(2).all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1));
        let sorted_walls = self.wall_history.windows(2).all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1));
        let pairs_exist = self.pair_history.iter().all(|&(i, j, _)| i < j && j < n);
        let walls_exist = self.wall_history.iter().all(|&(i, w, _)| i < n && w < 6);
        if !(sorted_pairs && sorted_walls && pairs_exist && walls_exist) {
            return Some("its contact histories name particles or walls that do not exist".into());
        }
        None
    }

    /// Encode and write atomically to `path`.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let payload = postcard::to_stdvec(self).map_err(|e| CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason: format!("cannot encode: {e}"),
        })?;
        let mut bytes = Vec::with_capacity(HEADER + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        write_atomic(path, &bytes).map_err(|source| CheckpointError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Read and verify the checkpoint at `path`.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let corrupt = |reason: String| CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason,
        };
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err(corrupt("not a spheroflow checkpoint (bad magic bytes)".into()));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(corrupt(format!(
                "format version {version}, this build reads version {FORMAT_VERSION}"
            )));
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        let crc = u32::from_le_bytes(bytes[20..24].try_into().expect("4 bytes"));
        let payload = &bytes[HEADER..];
        if payload.len() as u64 != len {
            return Err(corrupt(format!("truncated: {} payload bytes, header says {len}", payload.len())));
        }
        if crc32fast::hash(payload) != crc {
            return Err(corrupt("checksum mismatch: the file is corrupted".into()));
        }
        postcard::from_bytes(payload).map_err(|e| corrupt(format!("cannot decode: {e}")))
    }
}
