//! What a decomposed bed asks of the processes it runs on (issue 14): the few collective
//! operations of [`crate::decomposed_bed`], over the message-passing library the binary is built
//! with (MPI, `spheroflow`'s `mpi` feature). The model crate names them only, so that it stays
//! free of system libraries.

/// The processes of one run, as the message-passing library sees them. Every process calls each
/// operation at the same point of the step, in the same order, as MPI's collectives require.
pub trait ProcessGroup: Send + Sync {
    /// This process's number, `0..size`.
    fn rank(&self) -> usize;

    /// Number of processes.
    fn size(&self) -> usize;

    /// Send `outgoing[i]` to process `peers[i]` and receive what each of `peers` sends back, in
    /// `peers` order. Every process names as peers the processes that name it.
    fn exchange(&self, peers: &[usize], outgoing: &[Vec<f64>]) -> Vec<Vec<f64>>;

    /// What every process passed, by process (this one's included).
    fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>>;

    /// Whether any process passed `true`.
    fn any(&self, flag: bool) -> bool;

    /// The largest value any process passed (exact: a maximum does not depend on the order).
    fn max(&self, value: f64) -> f64;

    /// The sum of what every process passed (exact: integers).
    fn sum(&self, value: u64) -> u64;

    /// The element-wise sum of what every process passed (exact: integers), `local` as long on
    /// every process.
    fn sum_each(&self, local: &[i64]) -> Vec<i64>;
}
