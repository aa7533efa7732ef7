//! `spheroflow bench`: DEM throughput (particle-steps per second) of a scenario's initial state,
//! with the share of each phase of the step, the peak memory per particle, and what a run's
//! upkeep costs beside the steps: writing a checkpoint and checking the stability guards.

use crate::input::validate::RunPlan;
use crate::run::cadence::GUARD_INTERVAL_WITHOUT_GAS;
use crate::run::processes::Processes;
use crate::run::simulation::Simulation;
use anyhow::Result;
use spheroflow_systems::contact::ContactResults;
use spheroflow_systems::decomposed_bed::{DecomposedBed, whole_bed_contacts, whole_bed_listed_pairs};
use spheroflow_systems::neighbours::NeighbourList;
use spheroflow_systems::schedule::{Phase, PhaseTimings};
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// Result of a benchmark.
#[derive(Clone, Debug)]
pub struct BenchReport {
    /// Particles in the bed.
    pub particles: usize,
    /// Threads used (per process).
    pub threads: usize,
    /// Processes the bed is split over (1 unless an MPI job's).
    pub processes: usize,
    /// The gas grid's cells along x, y and z, or `None` without gas.
    pub gas_cells: Option<[usize; 3]>,
    /// Share of the wall time the first process spent communicating (exchanging ghosts and
    /// migrants, gathering the published state, agreeing on rebuilds), waiting for the others
    /// included; `None` on one process.
    pub communication_share: Option<f64>,
    /// Particle-steps per second of each repeat, sorted.
    pub throughputs: Vec<f64>,
    /// Share of wall time per phase over all repeats, in [`Phase::ORDER`] order.
    pub phase_share: [f64; Phase::ORDER.len()],
    /// Share of wall time per phase spent in sections that run on one thread.
    pub serial_share: [f64; Phase::ORDER.len()],
    /// Share of wall time between the last phase of a step and the first of the next.
    pub between_steps_share: f64,
    /// Neighbour-list builds during the timed steps.
    pub builds: u64,
    /// Listed particle pairs per particle at the end.
    pub pairs_per_particle: f64,
    /// Touching particle–particle contacts per particle at the end.
    pub contacts_per_particle: f64,
    /// Bed height: the 99th percentile of particle-centre heights above the floor (m).
    pub bed_height: f64,
    /// Kinetic energy per particle before and after the timed steps (J): the bed's state.
    pub kinetic_per_particle: (f64, f64),
    /// Peak resident memory of the process (bytes), where the system tells it: start-up (the
    /// checkpoint read and decoded) and the upkeep's checkpoint included.
    pub peak_memory: Option<u64>,
    /// Peak resident memory while the timed steps ran (bytes): the state of the run and the
    /// steps' working memory, where the system lets the peak be reset before them.
    pub stepping_memory: Option<u64>,
    /// What a run's upkeep costs.
    pub upkeep: Upkeep,
}

/// The cost of a run's upkeep on the benchmarked state, each a median of several tries.
#[derive(Clone, Copy, Debug)]
pub struct Upkeep {
    /// Size of a checkpoint (bytes).
    pub checkpoint_bytes: u64,
    /// Wall time to capture, encode, write, flush and read back a checkpoint (s).
    pub checkpoint_seconds: f64,
    /// Wall time of one check of the stability guards (s).
    pub guard_seconds: f64,
    /// Wall time of one DEM step, from the median throughput (s).
    pub step_seconds: f64,
    /// DEM steps between two checks of the guards in a run (the coupling interval, or
    /// [`GUARD_INTERVAL_WITHOUT_GAS`] without gas).
    pub guard_interval: u64,
}

impl BenchReport {
    /// Median particle-steps per second.
    pub fn median(&self) -> f64 {
        self.throughputs[self.throughputs.len() / 2]
    }

    /// Share of the wall time spent on the gas side: the phases that run on coupling steps only
    /// (void-fraction mapping, fluid solve, hydrodynamic forces).
    pub fn gas_share(&self) -> f64 {
        Phase::ORDER
            .iter()
            .zip(self.phase_share)
            .filter(|(phase, _)| {
                matches!(
                    phase,
                    Phase::Publish | Phase::VoidFraction | Phase::FluidSolve | Phase::Hydrodynamics | Phase::Collect
                )
            })
            .map(|(_, share)| share)
            .sum()
    }

    /// The report as text.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "particles            {}", self.particles);
        let _ = writeln!(s, "threads              {}", self.threads);
        if let Some([nx, ny, nz]) = self.gas_cells {
            let _ = writeln!(s, "gas cells            {nx} × {ny} × {nz} ({})", nx * ny * nz);
        }
        if let Some(share) = self.communication_share {
            let _ = writeln!(
                s,
                "processes            {} (MPI), communicating {:.1} % of the step (waiting for the others included)",
                self.processes,
                100.0 * share
            );
        }
        let _ = writeln!(
            s,
            "particle-steps/s     median {:.3e} (min {:.3e}, max {:.3e}, {} repeats)",
            self.median(),
            self.throughputs[0],
            self.throughputs[self.throughputs.len() - 1],
            self.throughputs.len()
        );
        let _ = writeln!(s, "neighbour builds     {}", self.builds);
        let _ = writeln!(
            s,
            "per particle         {:.2} listed pairs, {:.2} touching",
            self.pairs_per_particle, self.contacts_per_particle
        );
        for ((phase, share), serial) in Phase::ORDER.iter().zip(self.phase_share).zip(self.serial_share) {
            if share > 0.0005 {
                let _ = writeln!(
                    s,
                    "  {:<22} {:5.1} %   on one thread {:5.2} %",
                    format!("{phase:?}"),
                    100.0 * share,
                    100.0 * serial
                );
            }
        }
        let _ = writeln!(
            s,
            "on one thread        {:.2} % of the step (sections timed as serial), {:.2} % between steps",
            100.0 * self.serial_share.iter().sum::<f64>(),
            100.0 * self.between_steps_share
        );
        let gas = self.gas_share();
        if gas > 0.0 {
            let _ = writeln!(
                s,
                "gas share            {:.1} % of the step (publish, void fraction, fluid solve, hydrodynamics, collect): a coupling \
                 step costs {:.2} times the DEM work of the steps between couplings",
                100.0 * gas,
                gas / (1.0 - gas)
            );
        }
        let _ = writeln!(
            s,
            "bed height           {:.4} m (99th percentile of centre heights)",
            self.bed_height
        );
        let _ = writeln!(
            s,
            "kinetic energy       {:.3e} J per particle before, {:.3e} J after",
            self.kinetic_per_particle.0, self.kinetic_per_particle.1
        );
        let u = &self.upkeep;
        let _ = writeln!(
            s,
            "checkpoint           {:.1} MiB, written and verified in {:.3} s (the time of {:.0} steps)",
            u.checkpoint_bytes as f64 / 1048576.0,
            u.checkpoint_seconds,
            u.checkpoint_seconds / u.step_seconds
        );
        let _ = writeln!(
            s,
            "stability guards     {:.1} µs per check, once every {} steps: {:.2} % of the stepping time",
            1e6 * u.guard_seconds,
            u.guard_interval,
            100.0 * u.guard_seconds / (u.guard_interval as f64 * u.step_seconds)
        );
        if let Some(m) = self.stepping_memory {
            let _ = writeln!(
                s,
                "memory stepping      {:.1} MiB ({:.0} bytes per particle), the peak while the timed steps ran",
                m as f64 / 1048576.0,
                m as f64 / self.particles as f64
            );
        }
        if let Some(m) = self.peak_memory {
            let _ = writeln!(
                s,
                "peak memory          {:.1} MiB ({:.0} bytes per particle), start-up and the checkpoint above included",
                m as f64 / 1048576.0,
                m as f64 / self.particles as f64
            );
        }
        s
    }
}

/// Reset the peak resident set size of this process to its present size (`5` written to
/// `/proc/self/clear_refs`, Linux 4.0 and later); false where the system does not allow it.
fn reset_peak_memory() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Peak resident set size of this process (`VmHWM` of `/proc/self/status`), in bytes.
pub fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Widen the box `copies` times along x and fill it with side-by-side copies of the initial
/// checkpoint's bed (contact histories included, except with the inner x faces that are no longer
/// walls): a bed `copies` times larger in the same state, to measure how the cost scales. The gas
/// grid widens with the box, `copies` times its cells along x at the same spacing (its k–ε inflow
/// length scale stays the one bed's).
pub fn tile_along_x(plan: &mut RunPlan, copies: usize) -> Result<()> {
    let Some(checkpoint) = plan.checkpoint.as_mut() else {
        anyhow::bail!("--tile-x needs a scenario that starts from a checkpoint");
    };
    let width = plan.domain.size().x;
    let n = checkpoint.particles.len() as u32;
    let (particles, pairs, walls) = (
        checkpoint.particles.clone(),
        checkpoint.pair_history.clone(),
        checkpoint.wall_history.clone(),
    );
    checkpoint.wall_history.retain(|&(_, w, _)| w != 1 || copies == 1);
    for k in 1..copies {
        let offset = k as u32 * n;
        checkpoint.particles.extend(particles.iter().map(|p| {
            let mut p = *p;
            p.position.x += k as f64 * width;
            p
        }));
        checkpoint
            .pair_history
            .extend(pairs.iter().map(|&(i, j, h)| (i + offset, j + offset, h)));
        let last = k + 1 == copies;
        checkpoint.wall_history.extend(
            walls
                .iter()
                .filter(|&&(_, w, _)| w != 0 && (w != 1 || last))
                .map(|&(i, w, h)| (i + offset, w, h)),
        );
    }
    plan.domain.max.x = plan.domain.min.x + copies as f64 * width;
    plan.scenario.domain.size.x *= copies as f64;
    if let Some(gas) = plan.gas.as_mut() {
        gas.grid.dims[0] *= copies;
    }
    Ok(())
}

/// Run `repeats` batches of `steps` steps after `warmup` steps and measure each batch, on the
/// processes `processes` (each process of an MPI job runs this, and the first reports).
pub fn bench(plan: RunPlan, threads: usize, warmup: u64, steps: u64, repeats: usize, processes: &Processes) -> Result<BenchReport> {
    let mut sim = Simulation::new(plan, threads)?;
    if let Some(group) = &processes.0 {
        sim.decompose(Arc::clone(group))?;
    }
    let particles = sim.particle_count();
    sim.steps(warmup);
    sim.enable_timings();
    let kinetic_before = sim.energy().kinetic() / particles as f64;
    let mut heights: Vec<f64> = sim.snapshot().iter().map(|p| p.pose.position.z - sim.plan.domain.min.z).collect();
    heights.sort_by(f64::total_cmp);
    let bed_height = heights.get(heights.len() * 99 / 100).copied().unwrap_or(0.0);
    let builds_before = neighbour_list(&sim).builds;
    let mut throughputs = Vec::with_capacity(repeats);
    let mut seconds = [0.0; Phase::ORDER.len()];
    let mut serial = [0.0; Phase::ORDER.len()];
    let mut between_steps = 0.0;
    let peak_reset = reset_peak_memory();
    let mut communication = 0.0;
    let mut stepping = 0.0;
    for _ in 0..repeats.max(1) {
        if let Some(bed) = sim.resource::<DecomposedBed>() {
            bed.restart_communication_clock();
        }
        sim.restart_timings();
        let start = Instant::now();
        sim.steps(steps);
        let elapsed = start.elapsed().as_secs_f64();
        throughputs.push((steps as f64 * particles as f64) / elapsed);
        stepping += elapsed;
        communication += sim.resource::<DecomposedBed>().map_or(0.0, DecomposedBed::communication_seconds);
        let timings = sim.resource::<PhaseTimings>().expect("a timed step keeps phase timings");
        for (total, s) in seconds.iter_mut().zip(timings.seconds) {
            *total += s;
        }
        for (total, s) in serial.iter_mut().zip(timings.serial_seconds) {
            *total += s;
        }
        between_steps += timings.between_steps;
    }
    let stepping_memory = if peak_reset { peak_memory() } else { None };
    throughputs.sort_by(f64::total_cmp);
    let total: f64 = seconds.iter().sum::<f64>() + between_steps;
    let step_seconds = particles as f64 / throughputs[throughputs.len() / 2];
    let upkeep = upkeep(&mut sim, step_seconds)?;
    let decomposed = sim.resource::<DecomposedBed>().is_some();
    let (listed, touching) = if decomposed {
        let world = sim.world();
        (whole_bed_listed_pairs(world), whole_bed_contacts(world).0)
    } else {
        let touching = sim
            .resource::<ContactResults>()
            .expect("a step keeps its contacts")
            .contact_count()
            .0;
        (neighbour_list(&sim).pairs.len() as u64, touching)
    };
    Ok(BenchReport {
        particles,
        threads,
        processes: sim.resource::<DecomposedBed>().map_or(1, |bed| bed.group().size()),
        gas_cells: sim.plan.gas.as_ref().map(|gas| gas.grid.dims),
        communication_share: decomposed.then_some(communication / stepping),
        throughputs,
        phase_share: seconds.map(|s| s / total),
        serial_share: serial.map(|s| s / total),
        between_steps_share: between_steps / total,
        builds: neighbour_list(&sim).builds - builds_before,
        pairs_per_particle: listed as f64 / particles as f64,
        contacts_per_particle: touching as f64 / particles as f64,
        bed_height,
        kinetic_per_particle: (kinetic_before, sim.energy().kinetic() / particles as f64),
        peak_memory: peak_memory(),
        stepping_memory,
        upkeep,
    })
}

/// The simulation's neighbour list (a resource of every step; reading it publishes nothing).
fn neighbour_list(sim: &Simulation) -> &NeighbourList {
    sim.resource::<NeighbourList>().expect("a step keeps a neighbour list")
}

/// Median of `tries` timings of `f`.
fn median_seconds(tries: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    let mut times = Vec::with_capacity(tries);
    for _ in 0..tries {
        let start = Instant::now();
        f()?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times[tries / 2])
}

/// Time a checkpoint of `sim` (into a temporary folder) and a check of the default guards.
fn upkeep(sim: &mut Simulation, step_seconds: f64) -> Result<Upkeep> {
    let dir = std::env::temp_dir().join(format!("spheroflow-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("bench.ckpt");
    let checkpoint_seconds = median_seconds(3, || Ok(sim.checkpoint().write(&path)?))?;
    let checkpoint_bytes = std::fs::metadata(&path)?.len();
    std::fs::remove_dir_all(&dir)?;
    let guards = sim.plan.scenario.guards;
    let guard_seconds = median_seconds(21, || Ok(sim.in_pool(|sim| sim.check_stability(&guards))?))?;
    Ok(Upkeep {
        checkpoint_bytes,
        checkpoint_seconds,
        guard_seconds,
        step_seconds,
        guard_interval: sim.plan.gas.as_ref().map_or(GUARD_INTERVAL_WITHOUT_GAS, |g| g.coupling.interval),
    })
}
