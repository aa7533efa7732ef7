//! The processes a run is spread over (issue 14): one, or an MPI job's when spheroflow is built
//! with `--features mpi` and started by `mpirun -np N` ([`spheroflow_systems::decomposed_bed`]).

use spheroflow_systems::process_group::ProcessGroup;
use std::fmt;
use std::sync::Arc;

/// The processes of a run: `None`, the usual one process; or a group of several, each running
/// its block of the bed.
#[derive(Clone, Default)]
pub struct Processes(pub Option<Arc<dyn ProcessGroup>>);

impl Processes {
    /// This process's number (0 for a run on one process).
    pub fn rank(&self) -> usize {
        self.0.as_ref().map_or(0, |g| g.rank())
    }

    /// Whether this process writes the run's outputs: the first only.
    pub fn writes_outputs(&self) -> bool {
        self.rank() == 0
    }
}

impl fmt::Debug for Processes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            None => write!(f, "one process"),
            Some(g) => write!(f, "process {} of {}", g.rank(), g.size()),
        }
    }
}

#[cfg(feature = "mpi")]
pub use mpi_group::{MpiGroup, start_mpi};

#[cfg(feature = "mpi")]
mod mpi_group {
    use super::*;
    use mpi::Count;
    use mpi::collective::SystemOperation;
    use mpi::datatype::PartitionMut;
    use mpi::environment::Universe;
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::*;

    /// The processes of the MPI job this process belongs to.
    pub struct MpiGroup {
        world: SimpleCommunicator,
    }

    // SAFETY: MPI is started with `MPI_THREAD_SERIALIZED` ([`start_mpi`]), which lets any thread
    // call it as long as no two do at once. The group is only used by the step's systems, which
    // the single-threaded executor runs one at a time, and by the run loop between steps.
    unsafe impl Send for MpiGroup {}
    // SAFETY: as for `Send`: calls never overlap.
    unsafe impl Sync for MpiGroup {}

    /// Start MPI for a run, if this process is one of several of an MPI job: the universe (which
    /// ends MPI when dropped, so the caller keeps it to the end) and the group; `None` when the
    /// job has one process, which runs as any other run does.
    pub fn start_mpi() -> anyhow::Result<Option<(Universe, Arc<dyn ProcessGroup>)>> {
        let (universe, threading) =
            mpi::initialize_with_threading(mpi::Threading::Serialized).ok_or_else(|| anyhow::anyhow!("MPI could not be started"))?;
        if threading < mpi::Threading::Serialized {
            anyhow::bail!("this MPI library offers {threading:?} threading; spheroflow needs Serialized");
        }
        let world = universe.world();
        if world.size() == 1 {
            return Ok(None);
        }
        Ok(Some((universe, Arc::new(MpiGroup { world }))))
    }

    impl ProcessGroup for MpiGroup {
        fn rank(&self) -> usize {
            self.world.rank() as usize
        }

        fn size(&self) -> usize {
            self.world.size() as usize
        }

        fn exchange(&self, peers: &[usize], outgoing: &[Vec<f64>]) -> Vec<Vec<f64>> {
            mpi::request::scope(|scope| {
                let sends: Vec<_> = peers
                    .iter()
                    .zip(outgoing)
                    .map(|(&q, message)| self.world.process_at_rank(q as i32).immediate_send(scope, &message[..]))
                    .collect();
                let received = peers
                    .iter()
                    .map(|&q| self.world.process_at_rank(q as i32).receive_vec::<f64>().0)
                    .collect();
                for send in sends {
                    send.wait();
                }
                received
            })
        }

        fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>> {
            let mut counts = vec![0 as Count; self.size()];
            self.world.all_gather_into(&(local.len() as Count), &mut counts[..]);
            let displacements: Vec<Count> = counts
                .iter()
                .scan(0, |at, &c| {
                    let d = *at;
                    *at += c;
                    Some(d)
                })
                .collect();
            let mut all = vec![0.0; counts.iter().map(|&c| c as usize).sum()];
            {
                let mut partition = PartitionMut::new(&mut all[..], &counts[..], &displacements[..]);
                self.world.all_gather_varcount_into(local, &mut partition);
            }
            counts
                .iter()
                .zip(&displacements)
                .map(|(&c, &d)| all[d as usize..(d + c) as usize].to_vec())
                .collect()
        }

        fn any(&self, flag: bool) -> bool {
            let mut out = 0i32;
            self.world.all_reduce_into(&(flag as i32), &mut out, SystemOperation::max());
            out != 0
        }

        fn max(&self, value: f64) -> f64 {
            let mut out = 0.0f64;
            self.world.all_reduce_into(&value, &mut out, SystemOperation::max());
            out
        }

        fn sum(&self, value: u64) -> u64 {
            let mut out = 0u64;
            self.world.all_reduce_into(&value, &mut out, SystemOperation::sum());
            out
        }

        fn sum_each(&self, local: &[i64]) -> Vec<i64> {
            let mut out = vec![0i64; local.len()];
            self.world.all_reduce_into(local, &mut out[..], SystemOperation::sum());
            out
        }
    }
}
