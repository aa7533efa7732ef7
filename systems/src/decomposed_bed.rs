//! A bed split over processes (issue 14): each process advances the particles of its block of
//! [`Decomposition`] and holds, as ghosts, copies of the particles of other blocks within the
//! listing reach of its own.
//!
//! The step is the serial one with three additions, all in the `Neighbours` phase:
//!
//! - **Ghost refresh**, every step: each process sends the geometry and motion of the particles
//!   it owns that are ghosts elsewhere, and overwrites its ghosts with what it receives, so that
//!   every listed pair with an owned particle is evaluated on exact copies.
//! - **The rebuild decision** is the whole bed's: a build happens when any process's particle has
//!   used up its share of the skin, at the steps the serial list would rebuild.
//! - **Migration**, at each build: a particle whose centre has left the block goes to the process
//!   whose block it is in, with its contact histories; then ghosts are chosen afresh, and the list
//!   is built on the whole bed's grid ([`BedExtent`]).
//!
//! Every process lists the pairs with at least one particle it owns, so a pair of two blocks is
//! evaluated on both, from the same bits, and its history kept on both. Because the neighbour
//! build orders particles by cell and then by query row, a process puts its particles in the
//! whole bed's relative order and sums each owned particle's contact forces in the whole bed's
//! order: the run gives the serial run's bits whatever the number of processes.
//!
//! The particle components stay whole on every process: [`publish_bed_state`] fills in the
//! particles owned elsewhere whenever the state is published, so outputs, checkpoints and the
//! state hash read the whole bed.
//!
//! The coupling is split too: on coupling steps each process maps the particles it owns onto the
//! gas grid and evaluates their hydrodynamic forces
//! ([`CoupledParticles`](crate::hydrodynamics::CoupledParticles)), and the processes add their
//! cell sums exactly ([`crate::exact_sum`]). Every process then holds the whole bed's void
//! fraction and exchange, the same bits as one process, and solves the same gas (replicated).

use crate::components::{AngularMomentum, ContactForce, HydroForce, Pose, Velocity};
use crate::contact::ContactResults;
use crate::contact_law::ContactHistory;
use crate::decomposition::Decomposition;
use crate::domain::Domain;
use crate::neighbours::{BedExtent, HistoryExport, NeighbourList, NeighbourState, ParticlePair, WallHistory, WallPair};
use crate::particle_arrays::{ParticleArrays, ParticleGeometry, ParticleLoad, ParticleMotion, ParticleRotation, publish_state};
use crate::process_group::ProcessGroup;
use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Values of a ghost record: the row, then geometry and motion.
const GHOST_VALUES: usize = 1 + 8 + 7;

/// Values of a migrating particle's record: the row, geometry, motion, rotation and load.
const PARTICLE_VALUES: usize = GHOST_VALUES + 7 + 12;

/// Values of a pair history record: the two rows and the history.
const PAIR_VALUES: usize = 2 + 6;

/// Values of a wall history record: the row, the wall and the two ends' histories.
const WALL_VALUES: usize = 2 + 12;

/// Values of a published particle: the row, pose, velocity, angular momentum, contact force and
/// torque.
const PUBLISHED_VALUES: usize = 1 + 7 + 6 + 3 + 6;

/// Values of a published hydrodynamic force: the row, drag, pressure force, lift and torque.
const HYDRO_VALUES: usize = 1 + 12;

/// The query rows whose hydrodynamic forces this process evaluated at the last coupling step
/// (those it owned then), written by the drag, which starts the `Hydrodynamics` phase. Their
/// [`HydroForce`] components are this process's to publish until the next coupling step, even
/// where the particle has since migrated: it is the new owner's array that holds the force, not
/// its component.
#[derive(Resource, Debug, Default)]
pub struct EvaluatedRows(pub Vec<u32>);

/// The processes, with the wall time this process has spent in their operations: sending,
/// receiving and waiting for the others (the communication share of the step).
struct TimedGroup {
    inner: Arc<dyn ProcessGroup>,
    nanoseconds: AtomicU64,
}

impl TimedGroup {
    fn timed<R>(&self, f: impl FnOnce(&dyn ProcessGroup) -> R) -> R {
        let start = Instant::now();
        let r = f(self.inner.as_ref());
        self.nanoseconds.fetch_add(start.elapsed().as_nanos() as u64, Ordering::Relaxed);
        r
    }
}

impl ProcessGroup for TimedGroup {
    fn rank(&self) -> usize {
        self.inner.rank()
    }

    fn size(&self) -> usize {
        self.inner.size()
    }

    fn exchange(&self, peers: &[usize], outgoing: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.timed(|g| g.exchange(peers, outgoing))
    }

    fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>> {
        self.timed(|g| g.all_gather(local))
    }

    fn any(&self, flag: bool) -> bool {
        self.timed(|g| g.any(flag))
    }

    fn max(&self, value: f64) -> f64 {
        self.timed(|g| g.max(value))
    }

    fn sum(&self, value: u64) -> u64 {
        self.timed(|g| g.sum(value))
    }

    fn sum_each(&self, local: &[i64]) -> Vec<i64> {
        self.timed(|g| g.sum_each(local))
    }
}

/// This process's share of a decomposed bed and what it exchanges with its neighbours.
#[derive(Resource)]
pub struct DecomposedBed {
    group: TimedGroup,
    split: Decomposition,
    /// Ghost reach: the largest centre distance any build lists a pair at (m).
    reach: f64,
    /// Particles in the whole bed.
    particles: usize,
    /// The processes whose blocks touch this one's.
    peers: Vec<usize>,
    /// For each peer, the array indices of the owned particles it holds as ghosts, in the order
    /// they are sent.
    send: Vec<Vec<u32>>,
    /// For each peer, the array indices of the ghosts it owns, in the order it sends them.
    receive: Vec<Vec<u32>>,
    /// The query row of each array index at the last build, which the list's pairs refer to.
    rows_at_build: Vec<u32>,
}

impl DecomposedBed {
    /// This process's share of a bed split as `split` over `group`, with ghosts within `reach`
    /// ([`crate::decomposition::largest_reach`]). The first step takes its particles from the
    /// whole bed the components hold.
    pub fn new(group: Arc<dyn ProcessGroup>, split: Decomposition, reach: f64) -> Self {
        assert_eq!(group.size(), split.ranks(), "one block per process");
        let peers = split.neighbours(group.rank());
        Self {
            group: TimedGroup {
                inner: group,
                nanoseconds: AtomicU64::new(0),
            },
            split,
            reach,
            particles: 0,
            send: vec![Vec::new(); peers.len()],
            receive: vec![Vec::new(); peers.len()],
            peers,
            rows_at_build: Vec::new(),
        }
    }

    /// The processes.
    pub fn group(&self) -> &dyn ProcessGroup {
        &self.group
    }

    /// Wall time this process has spent communicating (sending, receiving, waiting for the
    /// others) since the last [`Self::restart_communication_clock`] (s).
    pub fn communication_seconds(&self) -> f64 {
        self.group.nanoseconds.load(Ordering::Relaxed) as f64 * 1e-9
    }

    /// Start timing the communication afresh.
    pub fn restart_communication_clock(&self) {
        self.group.nanoseconds.store(0, Ordering::Relaxed);
    }

    /// How the bed is split.
    pub fn split(&self) -> &Decomposition {
        &self.split
    }

    /// Keep, of the whole bed the arrays hold (every process holds the same), the particles of
    /// this block and the ghosts, and build the list. Every process knows every particle here, so
    /// each works out what it sends and receives without a message.
    fn decompose(&mut self, arrays: &mut ParticleArrays, list: &mut NeighbourList, domain: &Domain) {
        assert!(arrays.uniform.is_some(), "a decomposed bed holds one kind of particle");
        let me = self.group.rank();
        // A list this process built refers to its own particles; a list of the whole bed (none
        // yet, or restored histories) to the arrays as gathered.
        let history = if self.rows_at_build.is_empty() {
            list.export_history(&arrays.order)
        } else {
            list.export_history(&self.rows_at_build)
        };
        self.particles = arrays.len();
        let owner: Vec<usize> = arrays.geometry.iter().map(|g| self.split.owner(g.position)).collect();
        let near = |rank: usize, k: usize| self.split.is_within_reach(rank, arrays.geometry[k].position, self.reach);
        let (sent, received) = self.ghost_rows(&|k| arrays.geometry[k].position, &owner, &arrays.order);
        let keep: Vec<usize> = (0..arrays.len()).filter(|&k| owner[k] == me || near(me, k)).collect();
        let owned: Vec<bool> = keep.iter().map(|&k| owner[k] == me).collect();
        let held = Held {
            geometry: keep.iter().map(|&k| arrays.geometry[k]).collect(),
            motion: keep.iter().map(|&k| arrays.motion[k]).collect(),
            rotation: keep.iter().map(|&k| arrays.rotation[k]).collect(),
            load: keep.iter().map(|&k| arrays.load[k]).collect(),
            rows: keep.iter().map(|&k| arrays.order[k]).collect(),
            owned,
        };
        self.build(arrays, list, domain, held, history, &sent, &received);
    }

    /// Keep, of the whole bed the arrays hold in the order of a restored list (a checkpoint's),
    /// the particles this process held when that list was built, and the list's pairs among them:
    /// the process then holds what it would have held had the run not stopped. Ownership and
    /// ghosts follow the centres at that build, as they did when it was made.
    fn restrict(&mut self, arrays: &mut ParticleArrays, list: &mut NeighbourList) {
        let me = self.group.rank();
        let n = arrays.len();
        self.particles = n;
        let references = list.reference_positions();
        let owner: Vec<usize> = references.iter().map(|&p| self.split.owner(p)).collect();
        let near = |rank: usize, k: usize| self.split.is_within_reach(rank, references[k], self.reach);
        let keep: Vec<usize> = (0..n).filter(|&k| owner[k] == me || near(me, k)).collect();
        let mut local = vec![u32::MAX; n];
        for (i, &k) in keep.iter().enumerate() {
            local[k] = i as u32;
        }
        let owned: Vec<bool> = keep.iter().map(|&k| owner[k] == me).collect();
        let is_owned = |k: u32| owned[local[k as usize] as usize];
        let held = |k: u32| local[k as usize] != u32::MAX;
        let state = NeighbourState {
            order: keep.iter().map(|&k| arrays.order[k]).collect(),
            pairs: list
                .pairs
                .iter()
                .zip(&list.pair_history)
                .filter(|(p, _)| held(p.first) && held(p.second) && (is_owned(p.first) || is_owned(p.second)))
                .map(|(p, h)| {
                    let pair = ParticlePair {
                        first: local[p.first as usize],
                        second: local[p.second as usize],
                    };
                    (pair, *h)
                })
                .collect(),
            wall_pairs: list
                .wall_pairs
                .iter()
                .zip(&list.wall_history)
                .filter(|(p, _)| held(p.particle) && is_owned(p.particle))
                .map(|(p, h)| {
                    let pair = WallPair {
                        particle: local[p.particle as usize],
                        wall: p.wall,
                    };
                    (pair, *h)
                })
                .collect(),
            reference_position: keep.iter().map(|&k| references[k]).collect(),
            reference_axis: keep.iter().map(|&k| list.reference_axes()[k]).collect(),
            builds: list.builds,
        };
        let shares = keep.iter().map(|&k| list.shares()[k]).collect();
        let (sent, received) = self.ghost_rows(&|k| references[k], &owner, &arrays.order);
        arrays.geometry = keep.iter().map(|&k| arrays.geometry[k]).collect();
        arrays.motion = keep.iter().map(|&k| arrays.motion[k]).collect();
        arrays.rotation = keep.iter().map(|&k| arrays.rotation[k]).collect();
        arrays.load = keep.iter().map(|&k| arrays.load[k]).collect();
        arrays.owned = owned;
        list.install(arrays, keep.len(), state, shares);
        self.note_places(arrays, &sent, &received);
    }

    /// Note, after a build, the query rows of the array indices (which the list's pairs refer
    /// to) and where the ghosts sent and received (`sent`, `received`: rows, per peer, in
    /// message order) sit.
    fn note_places(&mut self, arrays: &ParticleArrays, sent: &[Vec<u32>], received: &[Vec<u32>]) {
        self.rows_at_build.clone_from(&arrays.order);
        let index = |rows: &[u32]| rows.iter().map(|&row| arrays.rank[row as usize]).collect();
        self.send = sent.iter().map(|rows| index(rows)).collect();
        self.receive = received.iter().map(|rows| index(rows)).collect();
    }

    /// The rows this process sends to each peer as ghosts and those it receives from each, in row
    /// order, of a whole bed whose particle `k` has its centre at `centre(k)`, the owner
    /// `owner[k]` and the row `rows[k]`: every process works out both from the whole bed alone.
    fn ghost_rows(&self, centre: &dyn Fn(usize) -> DVec3, owner: &[usize], rows: &[u32]) -> (Vec<Vec<u32>>, Vec<Vec<u32>>) {
        let me = self.group.rank();
        let mut by_row: Vec<usize> = (0..rows.len()).collect();
        by_row.sort_unstable_by_key(|&k| rows[k]);
        let pick = |take: &dyn Fn(usize) -> bool| by_row.iter().copied().filter(|&k| take(k)).map(|k| rows[k]).collect();
        let near = |rank: usize, k: usize| self.split.is_within_reach(rank, centre(k), self.reach);
        let sent = self.peers.iter().map(|&q| pick(&|k| owner[k] == me && near(q, k))).collect();
        let received = self.peers.iter().map(|&q| pick(&|k| owner[k] == q && near(me, k))).collect();
        (sent, received)
    }

    /// Overwrite the ghosts with their owners' geometry and motion.
    fn refresh_ghosts(&self, arrays: &mut ParticleArrays) {
        let outgoing: Vec<Vec<f64>> = self
            .send
            .iter()
            .map(|indices| {
                let mut out = Vec::with_capacity(indices.len() * (GHOST_VALUES - 1));
                for &k in indices {
                    put_motion(&mut out, &arrays.geometry[k as usize], &arrays.motion[k as usize]);
                }
                out
            })
            .collect();
        let incoming = self.group.exchange(&self.peers, &outgoing);
        for (values, indices) in incoming.iter().zip(&self.receive) {
            assert_eq!(
                values.len(),
                indices.len() * (GHOST_VALUES - 1),
                "a peer sent other ghosts than it listed"
            );
            for (record, &k) in values.chunks_exact(GHOST_VALUES - 1).zip(indices) {
                let (geometry, motion) = take_motion(record);
                arrays.geometry[k as usize] = geometry;
                arrays.motion[k as usize] = motion;
            }
        }
    }

    /// Send the particles that left this block to their new owners, with their histories; take
    /// in those that entered it; choose the ghosts afresh and build the list.
    fn migrate_and_rebuild(&mut self, arrays: &mut ParticleArrays, list: &mut NeighbourList, domain: &Domain) {
        let me = self.group.rank();
        let (mut pairs, mut walls) = list.export_history(&arrays.order);
        let peer_of: HashMap<usize, usize> = self.peers.iter().enumerate().map(|(i, &q)| (q, i)).collect();
        // Where each departing particle goes, by row.
        let mut leaving: HashMap<u32, usize> = HashMap::new();
        let mut outgoing = vec![Outgoing::default(); self.peers.len()];
        let mut held = Held::default();
        for k in 0..arrays.len() {
            if !arrays.owns(k) {
                continue;
            }
            let owner = self.split.owner(arrays.geometry[k].position);
            if owner == me {
                held.push(arrays, k, true);
                continue;
            }
            // Between builds a particle moves by less than its share of the skin, so its new block
            // touches its old one. One that did not (a centre gone NaN) stays, for the guards to
            // report.
            let Some(&peer) = peer_of.get(&owner) else {
                held.push(arrays, k, true);
                continue;
            };
            leaving.insert(arrays.order[k], peer);
            outgoing[peer].particles += 1;
            put_particle(&mut outgoing[peer].values, arrays, k);
        }
        for &(a, b, h) in &pairs {
            let mut to: Vec<usize> = [a, b].iter().filter_map(|r| leaving.get(r).copied()).collect();
            to.dedup();
            for peer in to {
                outgoing[peer].pairs += 1;
                put_pair(&mut outgoing[peer].pair_values, a, b, &h);
            }
        }
        for &(row, wall, h) in &walls {
            if let Some(&peer) = leaving.get(&row) {
                outgoing[peer].walls += 1;
                put_wall(&mut outgoing[peer].wall_values, row, wall, &h);
            }
        }
        let messages: Vec<Vec<f64>> = outgoing.iter().map(Outgoing::message).collect();
        for message in self.group.exchange(&self.peers, &messages) {
            let (header, rest) = message.split_at(3);
            let [particles, pair_count, wall_count] = [0, 1, 2].map(|i| header[i] as usize);
            let (particle_values, rest) = rest.split_at(particles * PARTICLE_VALUES);
            let (pair_values, wall_values) = rest.split_at(pair_count * PAIR_VALUES);
            assert_eq!(wall_values.len(), wall_count * WALL_VALUES, "a malformed migration message");
            for record in particle_values.chunks_exact(PARTICLE_VALUES) {
                held.push_record(record);
            }
            pairs.extend(pair_values.chunks_exact(PAIR_VALUES).map(take_pair));
            walls.extend(wall_values.chunks_exact(WALL_VALUES).map(take_wall));
        }
        let history = merged((pairs, walls));

        // Ghosts afresh: the owned particles within reach of each peer's block, by row.
        let mut owned_by_row: Vec<usize> = (0..held.rows.len()).collect();
        owned_by_row.sort_unstable_by_key(|&i| held.rows[i]);
        let ghost_messages: Vec<Vec<f64>> = self
            .peers
            .iter()
            .map(|&q| {
                let mut out = Vec::new();
                for &i in &owned_by_row {
                    if self.split.is_within_reach(q, held.geometry[i].position, self.reach) {
                        out.push(held.rows[i] as f64);
                        put_motion(&mut out, &held.geometry[i], &held.motion[i]);
                    }
                }
                out
            })
            .collect();
        let sent: Vec<Vec<u32>> = ghost_messages
            .iter()
            .map(|m| m.chunks_exact(GHOST_VALUES).map(|r| r[0] as u32).collect())
            .collect();
        let incoming = self.group.exchange(&self.peers, &ghost_messages);
        let mut received = Vec::with_capacity(incoming.len());
        for message in &incoming {
            let mut rows = Vec::with_capacity(message.len() / GHOST_VALUES);
            for record in message.chunks_exact(GHOST_VALUES) {
                let (geometry, motion) = take_motion(&record[1..]);
                rows.push(record[0] as u32);
                held.geometry.push(geometry);
                held.motion.push(motion);
                held.rotation.push(ParticleRotation::default());
                held.load.push(ParticleLoad::default());
                held.rows.push(record[0] as u32);
                held.owned.push(false);
            }
            received.push(rows);
        }
        self.build(arrays, list, domain, held, history, &sent, &received);
    }

    /// Put `held` into the arrays in row order with the histories among them, build the list on
    /// the whole bed's grid, and note where the ghosts sent and received (`sent`, `received`:
    /// rows, per peer, in message order) now sit.
    #[allow(clippy::too_many_arguments)]
    fn build(
        &mut self,
        arrays: &mut ParticleArrays,
        list: &mut NeighbourList,
        domain: &Domain,
        held: Held,
        history: HistoryExport,
        sent: &[Vec<u32>],
        received: &[Vec<u32>],
    ) {
        let mut place: Vec<usize> = (0..held.rows.len()).collect();
        place.sort_unstable_by_key(|&i| held.rows[i]);
        arrays.geometry = place.iter().map(|&i| held.geometry[i]).collect();
        arrays.motion = place.iter().map(|&i| held.motion[i]).collect();
        arrays.rotation = place.iter().map(|&i| held.rotation[i]).collect();
        arrays.load = place.iter().map(|&i| held.load[i]).collect();
        arrays.owned = place.iter().map(|&i| held.owned[i]).collect();
        arrays.order = place.iter().map(|&i| held.rows[i]).collect();
        arrays.index_ranks();
        // The histories among the particles held, by array index (in row order, so sorted).
        let local = |row: u32| {
            arrays
                .rank
                .get(row as usize)
                .copied()
                .filter(|&k| k != crate::particle_arrays::ABSENT)
        };
        let (pairs, walls) = history;
        let pairs: Vec<(u32, u32, ContactHistory)> = pairs.into_iter().filter_map(|(a, b, h)| Some((local(a)?, local(b)?, h))).collect();
        let walls: Vec<(u32, u8, WallHistory)> = walls.into_iter().filter_map(|(row, w, h)| Some((local(row)?, w, h))).collect();
        let builds = list.builds;
        list.restore_history(arrays.len(), (pairs, walls));
        let local_extent = list.extent(arrays);
        let extent = BedExtent {
            particles: self.particles,
            largest_share: self.group.max(local_extent.largest_share),
            longest: self.group.max(local_extent.longest),
        };
        list.rebuild_in(arrays, domain, extent);
        list.builds = builds + 1;
        self.note_places(arrays, sent, received);
    }
}

/// The particles a process keeps through a build, gathered before they go into the arrays.
#[derive(Default)]
struct Held {
    geometry: Vec<ParticleGeometry>,
    motion: Vec<ParticleMotion>,
    rotation: Vec<ParticleRotation>,
    load: Vec<ParticleLoad>,
    rows: Vec<u32>,
    owned: Vec<bool>,
}

impl Held {
    fn push(&mut self, arrays: &ParticleArrays, k: usize, owned: bool) {
        self.geometry.push(arrays.geometry[k]);
        self.motion.push(arrays.motion[k]);
        self.rotation.push(arrays.rotation[k]);
        self.load.push(arrays.load[k]);
        self.rows.push(arrays.order[k]);
        self.owned.push(owned);
    }

    /// Take in a migrating particle's record ([`put_particle`]).
    fn push_record(&mut self, r: &[f64]) {
        let (geometry, motion) = take_motion(&r[1..GHOST_VALUES]);
        let v = |at: usize| DVec3::new(r[at], r[at + 1], r[at + 2]);
        let at = GHOST_VALUES;
        self.geometry.push(geometry);
        self.motion.push(motion);
        self.rotation.push(ParticleRotation {
            orientation: DQuat::from_xyzw(r[at], r[at + 1], r[at + 2], r[at + 3]),
            angular_momentum: v(at + 4),
        });
        self.load.push(ParticleLoad {
            contact_force: v(at + 7),
            contact_torque: v(at + 10),
            hydro_force: v(at + 13),
            hydro_torque: v(at + 16),
        });
        self.rows.push(r[0] as u32);
        self.owned.push(true);
    }
}

/// A migration message to one peer, by section.
#[derive(Clone, Default)]
struct Outgoing {
    particles: usize,
    values: Vec<f64>,
    pairs: usize,
    pair_values: Vec<f64>,
    walls: usize,
    wall_values: Vec<f64>,
}

impl Outgoing {
    /// `[particles, pairs, walls]`, then the records of each.
    fn message(&self) -> Vec<f64> {
        let mut m = vec![self.particles as f64, self.pairs as f64, self.walls as f64];
        m.extend_from_slice(&self.values);
        m.extend_from_slice(&self.pair_values);
        m.extend_from_slice(&self.wall_values);
        m
    }
}

fn put_vector(out: &mut Vec<f64>, v: DVec3) {
    out.extend_from_slice(&v.to_array());
}

/// Geometry and motion, the 15 values a contact needs of a particle.
fn put_motion(out: &mut Vec<f64>, g: &ParticleGeometry, m: &ParticleMotion) {
    put_vector(out, g.position);
    put_vector(out, g.axis);
    out.extend_from_slice(&[g.radius, g.half_shaft]);
    put_vector(out, m.velocity);
    put_vector(out, m.angular_velocity);
    out.push(m.mass);
}

fn take_motion(r: &[f64]) -> (ParticleGeometry, ParticleMotion) {
    let v = |at: usize| DVec3::new(r[at], r[at + 1], r[at + 2]);
    (
        ParticleGeometry {
            position: v(0),
            axis: v(3),
            radius: r[6],
            half_shaft: r[7],
        },
        ParticleMotion {
            velocity: v(8),
            angular_velocity: v(11),
            mass: r[14],
        },
    )
}

/// The whole state of array index `k`, for its new owner.
fn put_particle(out: &mut Vec<f64>, arrays: &ParticleArrays, k: usize) {
    out.push(arrays.order[k] as f64);
    put_motion(out, &arrays.geometry[k], &arrays.motion[k]);
    let (r, l) = (&arrays.rotation[k], &arrays.load[k]);
    out.extend_from_slice(&r.orientation.to_array());
    put_vector(out, r.angular_momentum);
    for v in [l.contact_force, l.contact_torque, l.hydro_force, l.hydro_torque] {
        put_vector(out, v);
    }
}

fn put_history(out: &mut Vec<f64>, h: &ContactHistory) {
    put_vector(out, h.tangential);
    put_vector(out, h.rolling);
}

fn take_history(r: &[f64]) -> ContactHistory {
    ContactHistory {
        tangential: DVec3::new(r[0], r[1], r[2]),
        rolling: DVec3::new(r[3], r[4], r[5]),
    }
}

fn put_pair(out: &mut Vec<f64>, a: u32, b: u32, h: &ContactHistory) {
    out.extend_from_slice(&[a as f64, b as f64]);
    put_history(out, h);
}

fn take_pair(r: &[f64]) -> (u32, u32, ContactHistory) {
    (r[0] as u32, r[1] as u32, take_history(&r[2..]))
}

fn put_wall(out: &mut Vec<f64>, row: u32, wall: u8, h: &WallHistory) {
    out.extend_from_slice(&[row as f64, wall as f64]);
    put_history(out, &h[0]);
    put_history(out, &h[1]);
}

fn take_wall(r: &[f64]) -> (u32, u8, WallHistory) {
    (r[0] as u32, r[1] as u8, [take_history(&r[2..8]), take_history(&r[8..14])])
}

/// The `Neighbours` phase of a decomposed bed, in place of
/// [`update_neighbours`](crate::neighbours::update_neighbours): the first step keeps this
/// block's particles and ghosts of the whole bed; every other refreshes the ghosts and, when the
/// whole bed's list must be rebuilt, migrates and rebuilds.
pub fn update_decomposed_neighbours(
    mut arrays: ResMut<ParticleArrays>,
    domain: Res<Domain>,
    mut list: ResMut<NeighbourList>,
    mut bed: ResMut<DecomposedBed>,
) {
    let (arrays, list, bed) = (arrays.as_mut(), list.as_mut(), bed.as_mut());
    if arrays.owned.is_empty() {
        // A list of the whole bed restored from a checkpoint is kept, each process taking its
        // share; otherwise the bed is split and built afresh.
        if list.builds > 0 && bed.rows_at_build.is_empty() {
            bed.restrict(arrays, list);
        } else {
            bed.decompose(arrays, list, &domain);
            return;
        }
    } else {
        bed.refresh_ghosts(arrays);
    }
    if bed.group.any(list.needs_rebuild(&arrays.geometry)) {
        bed.migrate_and_rebuild(arrays, list, &domain);
    }
}

/// [`publish_state`]: the components then hold the whole bed's current state, in a decomposed bed
/// too, where each process writes its own particles and the others' are filled in from their owners.
pub fn publish_bed_state(world: &mut World) {
    if publish_state(world) && world.contains_resource::<DecomposedBed>() {
        complete_components(world);
    }
}

/// Fill the particle components of the particles other processes own with their state, from
/// every process's published particles, and the hydrodynamic forces of those other processes
/// evaluated ([`EvaluatedRows`]): after it, the components hold the whole bed on every process.
fn complete_components(world: &mut World) {
    let local = published(world, PUBLISHED_VALUES, |out, arrays, k| {
        let (r, l) = (&arrays.rotation[k], &arrays.load[k]);
        put_vector(out, r.angular_momentum);
        put_vector(out, l.contact_force);
        put_vector(out, l.contact_torque);
    });
    let gathered = world.resource::<DecomposedBed>().group.all_gather(&local);
    let rows = world.resource::<DecomposedBed>().particles;
    let by_row = records_by_row(&gathered, PUBLISHED_VALUES, rows);
    let mut query = world.query::<(&mut Pose, &mut Velocity, &mut AngularMomentum, &mut ContactForce)>();
    for (row, (mut pose, mut velocity, mut momentum, mut contact)) in query.iter_mut(world).enumerate() {
        let Some(r) = by_row.get(row).copied().flatten() else {
            continue;
        };
        (*pose.bypass_change_detection(), *velocity.bypass_change_detection()) = take_pose_and_velocity(r);
        let v = |at: usize| DVec3::new(r[at], r[at + 1], r[at + 2]);
        momentum.bypass_change_detection().0 = v(13);
        *contact.bypass_change_detection() = ContactForce {
            force: v(16),
            torque: v(19),
        };
    }
    complete_hydrodynamic_forces(world, rows);
}

/// Fill the hydrodynamic forces of the particles other processes evaluated at the last coupling
/// step with theirs; none before the first coupling step, when every process holds the same
/// (zero, or a checkpoint's).
fn complete_hydrodynamic_forces(world: &mut World, rows: usize) {
    let Some(evaluated) = world.get_resource::<EvaluatedRows>() else {
        return;
    };
    let evaluated = evaluated.0.clone();
    let mut query = world.query::<&HydroForce>();
    let forces: Vec<HydroForce> = query.iter(world).copied().collect();
    let mut local = Vec::with_capacity(evaluated.len() * HYDRO_VALUES);
    for &row in &evaluated {
        let h = &forces[row as usize];
        local.push(f64::from(row));
        for v in [h.drag, h.pressure, h.lift, h.torque] {
            put_vector(&mut local, v);
        }
    }
    let gathered = world.resource::<DecomposedBed>().group.all_gather(&local);
    let by_row = records_by_row(&gathered, HYDRO_VALUES, rows);
    let mut query = world.query::<&mut HydroForce>();
    for (row, mut hydro) in query.iter_mut(world).enumerate() {
        if let Some(r) = by_row.get(row).copied().flatten() {
            let v = |at: usize| DVec3::new(r[at], r[at + 1], r[at + 2]);
            *hydro.bypass_change_detection() = HydroForce {
                drag: v(0),
                pressure: v(3),
                lift: v(6),
                torque: v(9),
            };
        }
    }
}

/// The records, `values` long, of the particles this process owns: the row, pose and velocity,
/// then what `more` adds.
fn published(world: &World, values: usize, more: impl Fn(&mut Vec<f64>, &ParticleArrays, usize)) -> Vec<f64> {
    let arrays = world.resource::<ParticleArrays>();
    let mut out = Vec::with_capacity(arrays.len() * values);
    for k in (0..arrays.len()).filter(|&k| arrays.owns(k)) {
        out.push(arrays.order[k] as f64);
        put_vector(&mut out, arrays.geometry[k].position);
        out.extend_from_slice(&arrays.rotation[k].orientation.to_array());
        put_vector(&mut out, arrays.motion[k].velocity);
        put_vector(&mut out, arrays.motion[k].angular_velocity);
        more(&mut out, arrays, k);
    }
    out
}

/// The pose and velocity at the head of a record of [`published`] (after its row).
fn take_pose_and_velocity(r: &[f64]) -> (Pose, Velocity) {
    let v = |at: usize| DVec3::new(r[at], r[at + 1], r[at + 2]);
    (
        Pose {
            position: v(0),
            orientation: DQuat::from_xyzw(r[3], r[4], r[5], r[6]),
        },
        Velocity {
            linear: v(7),
            angular: v(10),
        },
    )
}

/// Each row's record (its values after the row) among the `values`-long records of `gathered`.
fn records_by_row(gathered: &[Vec<f64>], values: usize, rows: usize) -> Vec<Option<&[f64]>> {
    let mut by_row: Vec<Option<&[f64]>> = vec![None; rows];
    for record in gathered.iter().flat_map(|m| m.chunks_exact(values)) {
        by_row[record[0] as usize] = Some(&record[1..]);
    }
    by_row
}

/// The list the whole bed would hold on one process, with its shares: the list the processes'
/// lists are parts of, made again from the centres, axes and shares of the last build (every
/// process's pairs are those of its particles in it, in its order), and holding the whole bed's
/// histories (also returned by row). A decomposed bed's checkpoint holds it, so that a run continued from it, on any
/// number of processes, holds the lists the uninterrupted run held: bit for bit the same run.
pub fn whole_bed_list(world: &World) -> (NeighbourState, Vec<f64>, HistoryExport) {
    let history = whole_bed_history(world);
    let (arrays, list, bed, domain) = (
        world.resource::<ParticleArrays>(),
        world.resource::<NeighbourList>(),
        world.resource::<DecomposedBed>(),
        world.resource::<Domain>(),
    );
    let n = bed.particles.max(arrays.len());
    let mut local = Vec::new();
    if !arrays.owned.is_empty() {
        for k in (0..arrays.len()).filter(|&k| arrays.owns(k)) {
            local.push(arrays.order[k] as f64);
            put_vector(&mut local, list.reference_positions()[k]);
            put_vector(&mut local, list.reference_axes()[k]);
            local.push(list.shares()[k]);
        }
    }
    let gathered = bed.group.all_gather(&local);
    let by_row = records_by_row(&gathered, 8, n);
    let (Some(uniform), true) = (arrays.uniform, by_row.iter().all(Option::is_some)) else {
        // Before the first step: nothing is built yet.
        return (NeighbourList::unbuilt_state(n, history.clone()), Vec::new(), history);
    };
    let v = |r: &[f64], at: usize| DVec3::new(r[at], r[at + 1], r[at + 2]);
    let records: Vec<&[f64]> = by_row.into_iter().flatten().collect();
    let mut whole = ParticleArrays {
        geometry: records
            .iter()
            .map(|r| ParticleGeometry {
                position: v(r, 0),
                axis: v(r, 3),
                radius: uniform.radius,
                half_shaft: uniform.half_shaft,
            })
            .collect(),
        motion: vec![ParticleMotion::default(); n],
        rotation: vec![ParticleRotation::default(); n],
        load: vec![ParticleLoad::default(); n],
        uniform: Some(uniform),
        live: true,
        ..ParticleArrays::default()
    };
    whole.reset_order(n);
    let shares: Vec<f64> = records.iter().map(|r| r[6]).collect();
    let mut rebuilt = NeighbourList::new(list.skin, list.horizon / crate::neighbours::SHARE_HORIZON_STEPS);
    rebuilt.restore_history(n, history);
    let extent = BedExtent {
        particles: n,
        largest_share: shares.iter().copied().fold(0.5 * list.skin, f64::max),
        longest: 2.0 * (uniform.half_shaft + uniform.radius),
    };
    rebuilt.rebuild_with_shares(&mut whole, domain, extent, &shares);
    rebuilt.builds = list.builds;
    let history = rebuilt.export_history(&whole.order);
    (rebuilt.state(&whole.order), rebuilt.shares().to_vec(), history)
}

/// The whole bed's contact histories by query row, sorted, from every process's list: a pair of
/// two blocks, held on both, once.
pub fn whole_bed_history(world: &World) -> HistoryExport {
    let (arrays, list, bed) = (
        world.resource::<ParticleArrays>(),
        world.resource::<NeighbourList>(),
        world.resource::<DecomposedBed>(),
    );
    // Before the first step the list is the whole bed's, in the arrays' order (or empty).
    let rows = if bed.rows_at_build.is_empty() {
        &arrays.order
    } else {
        &bed.rows_at_build
    };
    let (pairs, walls) = list.export_history(rows);
    let mut local = vec![pairs.len() as f64];
    for (a, b, h) in &pairs {
        put_pair(&mut local, *a, *b, h);
    }
    for (row, wall, h) in &walls {
        put_wall(&mut local, *row, *wall, h);
    }
    let (mut pairs, mut walls) = (Vec::new(), Vec::new());
    for message in bed.group.all_gather(&local) {
        let (count, rest) = message.split_at(1);
        let (pair_values, wall_values) = rest.split_at(count[0] as usize * PAIR_VALUES);
        pairs.extend(pair_values.chunks_exact(PAIR_VALUES).map(take_pair));
        walls.extend(wall_values.chunks_exact(WALL_VALUES).map(take_wall));
    }
    merged((pairs, walls))
}

/// Histories gathered from several processes, sorted, each pair and wall pair once: a pair of two
/// blocks comes from both, with the same history.
fn merged((mut pairs, mut walls): HistoryExport) -> HistoryExport {
    pairs.sort_unstable_by_key(|&(a, b, _)| (a, b));
    pairs.dedup_by_key(|&mut (a, b, _)| (a, b));
    walls.sort_unstable_by_key(|&(row, wall, _)| (row, wall));
    walls.dedup_by_key(|&mut (row, wall, _)| (row, wall));
    (pairs, walls)
}

/// The whole bed's listed particle pairs, each counted by the process owning its first particle
/// (a pair of two blocks is listed on both).
pub fn whole_bed_listed_pairs(world: &World) -> u64 {
    let (arrays, list, bed) = (
        world.resource::<ParticleArrays>(),
        world.resource::<NeighbourList>(),
        world.resource::<DecomposedBed>(),
    );
    bed.group
        .sum(list.pairs.iter().filter(|p| arrays.owns(p.first as usize)).count() as u64)
}

/// The whole bed's touching particle pairs and wall contacts, and its largest overlap (m): each
/// pair counted by the process owning its first particle (a pair of two blocks is evaluated on
/// both).
pub fn whole_bed_contacts(world: &World) -> (u64, u64, f64) {
    let (arrays, list, results, bed) = (
        world.resource::<ParticleArrays>(),
        world.resource::<NeighbourList>(),
        world.resource::<ContactResults>(),
        world.resource::<DecomposedBed>(),
    );
    let pairs = list
        .pairs
        .iter()
        .zip(&results.touching)
        .filter(|(p, t)| **t && arrays.owns(p.first as usize))
        .count() as u64;
    let (_, walls) = results.contact_count();
    (bed.group.sum(pairs), bed.group.sum(walls), bed.group.max(results.max_overlap()))
}
