//! Checkpoints: the complete state of a run, versioned and checksummed — the particles with the
//! forces they carry between steps, the neighbour list with its contact histories, the gas fields
//! with the turbulence, the step counter and how far the run's outputs had got (log, frames,
//! samples and the analyses' running sums). A run continued from one is bit for bit the run that
//! was not stopped. No random numbers are drawn while stepping (the insertion's seed is used up
//! before step 0 and its particles are in the checkpoint), so there is no generator state to keep.
//!
//! Layout: the 8 magic bytes `SPHFCKPT`, format version (u32 LE), payload length (u64 LE), CRC-32
//! of the payload (u32 LE), then the payload (postcard encoding of [`Checkpoint`]).
//!
//! Format 3 added the neighbour list's skin shares as the payload's last field. A format-2
//! payload is a format-3 payload without it, and is read with no shares (an empty list, one
//! byte of postcard), which the list takes for the one skin it was built with.

use crate::analysis::run_analysis::RunAnalysis;
use crate::output::atomic::write_atomic_verified;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};
use spheroflow_systems::components::{ContactForce, HydroForce};
use spheroflow_systems::contact_law::ContactHistory;
use spheroflow_systems::domain::Domain;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::neighbours::{NeighbourState, WallHistory};
use spheroflow_systems::shape::Shape;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"SPHFCKPT";
/// Version of the checkpoint layout this build writes and reads.
pub const FORMAT_VERSION: u32 = 3;

/// The oldest format this build reads: format 2, the same payload less the skin shares.
pub const OLDEST_READ_VERSION: u32 = 2;

/// Postcard's encoding of an empty list: its length, 0, as one varint byte.
const EMPTY_LIST: u8 = 0;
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
    /// Angular velocity (rad/s), as the integrator left it.
    pub angular_velocity: DVec3,
    /// Angular momentum (kg m²/s).
    pub angular_momentum: DVec3,
    /// Contact force and torque of the last step (the Verlet half kick needs them).
    pub contact: ContactForce,
    /// Hydrodynamic forces of the last coupling step (held until the next one).
    pub hydro: HydroForce,
}

impl ParticleRecord {
    /// Every value finite and the orientation a unit quaternion (to 1e-9): a record a run can
    /// have written.
    pub fn is_sound(&self) -> bool {
        let vectors = [
            self.position,
            self.velocity,
            self.angular_velocity,
            self.angular_momentum,
            self.contact.force,
            self.contact.torque,
            self.hydro.drag,
            self.hydro.pressure,
            self.hydro.lift,
            self.hydro.torque,
        ];
        vectors.iter().all(|v| v.is_finite()) && self.orientation.is_finite() && (self.orientation.length() - 1.0).abs() < 1e-9
    }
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
    /// The neighbour list exactly, for a run that continues (a new run from this state starts
    /// from the histories above and builds its own list).
    pub neighbours: NeighbourState,
    /// The gas, when the run has one.
    pub gas: Option<GasFields>,
    /// How far the run's outputs had got, when a run wrote the checkpoint.
    pub progress: Option<RunProgress>,
    /// The neighbour list's share of the skin of each particle, by array index (m): empty from a
    /// format-2 checkpoint, whose list was built with one skin. Last, so that a format-2 payload
    /// reads as one without it.
    pub neighbour_shares: Vec<f64>,
}

/// How far a run's outputs had got when it wrote a checkpoint, so that a continued run carries
/// on with them: the log is cut back to its length then, the frame collections list the frames
/// written by then, the sample file is cut back to its samples then, and the analyses continue
/// from their running sums.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunProgress {
    /// Bytes of `log.csv`.
    pub log_bytes: u64,
    /// Frames of `particles.pvd` (time, file).
    pub particle_frames: Vec<(f64, String)>,
    /// Frames of `gas.pvd` (time, file).
    pub gas_frames: Vec<(f64, String)>,
    /// Samples in `samples.bin`.
    pub samples: u64,
    /// The analyses made as the run sampled, when it makes them.
    pub analysis: Option<RunAnalysis>,
    /// The run ended because the bed came to rest (a final checkpoint): it is finished.
    pub came_to_rest: bool,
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
        if let Some((k, p)) = self.particles.iter().enumerate().find(|(_, p)| !p.is_sound()) {
            return Some(format!(
                "particle {k} has a value that is not finite or an orientation that is not a unit quaternion ({:?})",
                p.orientation
            ));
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

    /// Encode and write atomically to `path`: the file at `path` is replaced only once the new
    /// one is on disk and reads back the same (see [`write_atomic_verified`]).
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        self.write_to(&[path.to_path_buf()])
    }

    /// Encode once and write to each of `paths` in turn, as [`Self::write`] does.
    pub fn write_to(&self, paths: &[PathBuf]) -> Result<(), CheckpointError> {
        let first = paths.first().map(PathBuf::as_path).unwrap_or(Path::new(""));
        let payload = postcard::to_stdvec(self).map_err(|e| CheckpointError::Corrupt {
            path: first.to_path_buf(),
            reason: format!("cannot encode: {e}"),
        })?;
        let mut bytes = Vec::with_capacity(HEADER + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        for path in paths {
            write_atomic_verified(path, &bytes).map_err(|source| CheckpointError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        }
        Ok(())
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
        if !(OLDEST_READ_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(corrupt(format!(
                "format version {version}, this build reads versions {OLDEST_READ_VERSION} to {FORMAT_VERSION}"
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
        let decoded = if version == OLDEST_READ_VERSION {
            postcard::from_bytes(&[payload, &[EMPTY_LIST]].concat())
        } else {
            postcard::from_bytes(payload)
        };
        decoded.map_err(|e| corrupt(format!("cannot decode: {e}")))
    }
}
