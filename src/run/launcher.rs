//! Whether this process is one of several that a launcher started (`mpirun -np N`, `srun -n N`),
//! read from the launcher's environment before MPI is started: a command that does not split one
//! bed over processes refuses to run as N copies of itself writing into the same folders.

/// The variables of this process's number and of the number of processes that Open MPI's
/// `mpirun` and the PMI launchers (MPICH's Hydra, Slurm's `srun`) set.
const LAUNCHER_VARIABLES: [(&str, &str); 2] = [("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"), ("PMI_RANK", "PMI_SIZE")];

/// This process's number and the number of processes, when a launcher started more than one.
pub fn launched_processes() -> Option<(usize, usize)> {
    let read = |name: &str| std::env::var(name).ok()?.trim().parse::<usize>().ok();
    let (rank, size) = LAUNCHER_VARIABLES
        .iter()
        .find_map(|&(rank, size)| Some((read(rank)?, read(size)?)))?;
    (size > 1).then_some((rank, size))
}

/// A command started as several processes that would only be copies of each other.
#[derive(Debug, thiserror::Error)]
pub enum CopiesRefused {
    /// `run` or `bench` of a build without MPI.
    #[error(
        "`spheroflow {command}` was started as {size} processes (by mpirun or srun), but this build has no MPI: they would be {size} copies of one run writing into one folder. Build with `cargo build --release --features mpi` to split the bed over processes, or start it once"
    )]
    NoMpi {
        /// The command.
        command: &'static str,
        /// Processes started.
        size: usize,
    },
    /// A command that does not split a bed over processes.
    #[error(
        "`spheroflow {command}` was started as {size} processes (by mpirun or srun): only `run` and `bench` split one bed over processes, and {size} copies of `{command}` would do the same work into the same folders. Start it once (a study runs its cases side by side with --jobs, or on a cluster with --emit slurm)"
    )]
    NotSplit {
        /// The command.
        command: &'static str,
        /// Processes started.
        size: usize,
    },
}

/// Refuse `command`, started as `size` processes, unless it splits one bed over them: only `run`
/// and `bench` do, and only in a build with MPI (`mpi` says whether this one is).
pub fn refuse_copies(command: &'static str, size: usize, mpi: bool) -> Result<(), CopiesRefused> {
    match (command, mpi) {
        ("run" | "bench", true) => Ok(()),
        ("run" | "bench", false) => Err(CopiesRefused::NoMpi { command, size }),
        _ => Err(CopiesRefused::NotSplit { command, size }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Only `run` and `bench` of an MPI build go on as several processes.
    #[test]
    fn only_a_split_bed_runs_as_several_processes() {
        assert!(refuse_copies("run", 4, true).is_ok());
        assert!(refuse_copies("bench", 2, true).is_ok());
        assert!(matches!(refuse_copies("run", 4, false), Err(CopiesRefused::NoMpi { size: 4, .. })));
        for command in ["study", "validate", "check", "analyze", "render", "closures"] {
            assert!(
                matches!(refuse_copies(command, 2, true), Err(CopiesRefused::NotSplit { .. })),
                "{command}"
            );
        }
    }
}
