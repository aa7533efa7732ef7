//! What a run writes as it goes — the log, the VTK frames and their collections, the samples and
//! the analyses made from them — started afresh or continued from a checkpoint's
//! [`RunProgress`], so that a continued run writes what the uninterrupted run would have.

use crate::analysis::grid::AnalysisGrid;
use crate::analysis::run_analysis::{AnalysisOptions, RunAnalysis};
use crate::input::validate::{RunPlan, SamplingPlan};
use crate::output::atomic::remove_if_present;
use crate::output::run_log::{GasLine, LogColumns, LogLine, RunLog};
use crate::output::sample::Sample;
use crate::output::sample_file::{SAMPLES_FILE, SampleHeader, SampleWriter};
use crate::output::vtk::{Collection, gas_vti, particles_vtp};
use crate::run::checkpoint::RunProgress;
use crate::run::run_folder::{ANALYSIS_DIR, LOG_FILE, run_name};
use crate::run::simulation::Simulation;
use anyhow::{Context, Result, bail};
use spheroflow_systems::boundary_half_cells::pressure_drop;
use spheroflow_systems::contact::ContactResults;
use spheroflow_systems::decomposed_bed::{DecomposedBed, whole_bed_contacts};
use spheroflow_systems::fitted_range::particle_reynolds;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::gas_settings::GasSettings;
use spheroflow_systems::neighbours::NeighbourList;
use std::path::{Path, PathBuf};

/// The open outputs of a run.
pub struct RunOutputs {
    out: PathBuf,
    log: RunLog,
    frames: Collection,
    gas_frames: Collection,
    samples: Option<SampleWriter>,
    analysis: Option<RunAnalysis>,
}

impl RunOutputs {
    /// New outputs in `out` for the run of `plan` with `particles` particles. A `samples.bin`
    /// already there is removed, so the folder never pairs this run's scenario with another
    /// run's samples; with `output.sampling` a new one is started (header only). With sampling
    /// and gas the analyses are made as the samples are taken, on the gas grid (without gas,
    /// `analyze --cell-size` makes them afterwards from the samples).
    pub fn create(out: &Path, plan: &RunPlan, particles: usize) -> Result<Self> {
        let samples_path = out.join(SAMPLES_FILE);
        remove_if_present(&samples_path).with_context(|| format!("cannot remove the old {}", samples_path.display()))?;
        let analysis = new_analysis(plan)?;
        let samples = plan
            .sampling
            .map(|s| SampleWriter::create(&samples_path, sample_header(plan, s, particles)))
            .transpose()?;
        Ok(Self {
            out: out.to_path_buf(),
            log: RunLog::create(&out.join(LOG_FILE), log_columns(plan)).with_context(|| format!("cannot create {LOG_FILE}"))?,
            frames: Collection::new(out.join("particles.pvd")),
            gas_frames: Collection::new(out.join("gas.pvd")),
            samples,
            analysis,
        })
    }

    /// The outputs in `out` of the run of `plan` continued from `progress`: the log and the
    /// samples are cut back to what they held then and continue from there, the collections
    /// list the frames written by then, the analyses continue from their running sums.
    pub fn resume(out: &Path, plan: &RunPlan, particles: usize, progress: RunProgress) -> Result<Self> {
        let expected = new_analysis(plan)?;
        let fits = match (&progress.analysis, &expected) {
            (Some(saved), Some(fresh)) => saved.same_layout(fresh),
            (None, None) => true,
            _ => false,
        };
        if !fits {
            bail!("the checkpoint's analyses do not belong to this scenario's sampling and gas grid");
        }
        let samples = plan
            .sampling
            .map(|s| {
                let header = sample_header(plan, s, particles);
                SampleWriter::resume(&out.join(SAMPLES_FILE), header, progress.samples as usize)
            })
            .transpose()?;
        let log_path = out.join(LOG_FILE);
        Ok(Self {
            out: out.to_path_buf(),
            log: RunLog::resume(&log_path, progress.log_bytes).with_context(|| format!("cannot continue {}", log_path.display()))?,
            frames: Collection::resume(out.join("particles.pvd"), progress.particle_frames),
            gas_frames: Collection::resume(out.join("gas.pvd"), progress.gas_frames),
            samples,
            analysis: progress.analysis,
        })
    }

    /// How far the outputs have got, for a checkpoint.
    pub fn progress(&self) -> RunProgress {
        RunProgress {
            log_bytes: self.log.length(),
            particle_frames: self.frames.frames().to_vec(),
            gas_frames: self.gas_frames.frames().to_vec(),
            samples: self.samples.as_ref().map_or(0, |w| w.records() as u64),
            analysis: self.analysis.clone(),
            came_to_rest: false,
        }
    }

    /// Flush the appended files (log, samples) to disk, so that a checkpoint written next never
    /// counts more than the disk holds.
    pub fn sync(&mut self) -> Result<()> {
        self.log.sync().with_context(|| format!("cannot write {LOG_FILE}"))?;
        if let Some(writer) = &mut self.samples {
            writer.sync()?;
        }
        Ok(())
    }

    /// Append a log line of the state of `sim`, and return it.
    pub fn log(&mut self, sim: &mut Simulation) -> Result<LogLine> {
        let line = log_line(sim);
        self.log.write(&line).with_context(|| format!("cannot write {LOG_FILE}"))?;
        Ok(line)
    }

    /// Sample the bed and feed the analyses, when the run samples it; the run loop's
    /// [`Cadence`](crate::run::cadence::Cadence) says at which steps.
    pub fn sample(&mut self, sim: &mut Simulation) -> Result<()> {
        if let Some(writer) = &mut self.samples {
            let sample = Sample::take(sim);
            writer.append(&sample)?;
            if let Some(analysis) = &mut self.analysis {
                analysis.add(&sample);
            }
        }
        Ok(())
    }

    /// Write a VTK frame of the particles (and of the gas, when there is one).
    pub fn frame(&mut self, sim: &mut Simulation) -> Result<()> {
        let name = format!("particles_{:08}.vtp", sim.step_count());
        let encoding = sim.plan.scenario.output.vtk_format;
        self.frames
            .add(sim.time(), &name, &particles_vtp(&sim.snapshot(), encoding))
            .with_context(|| format!("cannot write {name}"))?;
        let (step, time) = (sim.step_count(), sim.time());
        if let Some(gas) = sim.world().get_resource::<GasFields>() {
            let name = format!("gas_{step:08}.vti");
            self.gas_frames
                .add(time, &name, &gas_vti(gas, encoding))
                .with_context(|| format!("cannot write {name}"))?;
        }
        Ok(())
    }

    /// Close the samples and write the analyses made as the run sampled.
    pub fn finish(self) -> Result<()> {
        self.log.sync().with_context(|| format!("cannot write {LOG_FILE}"))?;
        if let Some(writer) = self.samples {
            writer.finish()?;
        }
        if let Some(analysis) = &self.analysis {
            analysis.write(&self.out.join(ANALYSIS_DIR), &run_name(&self.out))?;
        }
        Ok(())
    }
}

/// The analyses a run of `plan` makes as it samples: with sampling and gas, on the gas grid.
fn new_analysis(plan: &RunPlan) -> Result<Option<RunAnalysis>> {
    Ok(match (&plan.sampling, &plan.gas) {
        (Some(_), Some(_)) => Some(RunAnalysis::new(
            AnalysisGrid::of_scenario(&plan.scenario, None)?,
            &AnalysisOptions::default(),
        )),
        _ => None,
    })
}

/// The header of the sample file of the run of `plan` sampled at `sampling`.
fn sample_header(plan: &RunPlan, sampling: SamplingPlan, particles: usize) -> SampleHeader {
    let dt = plan.scenario.time_step;
    SampleHeader {
        particle_count: particles,
        time_step: dt,
        interval: sampling.every as f64 * dt,
        start: sampling.first_step as f64 * dt,
    }
}

/// The optional columns of the log of a run of `plan`.
fn log_columns(plan: &RunPlan) -> LogColumns {
    let gas = plan.gas.as_ref();
    LogColumns {
        gas: gas.is_some(),
        lift: gas.is_some_and(|g| g.forces.lift.is_some()),
        torque: gas.is_some_and(|g| g.forces.pitching_torque.is_some()),
    }
}

fn log_line(sim: &mut Simulation) -> LogLine {
    let energy = sim.energy();
    let fits = sim.plan.gas.as_ref().map(|g| {
        let forces = &g.forces;
        (
            forces.lift.map(|m| m.closure.fitted_range()),
            forces.pitching_torque.map(|m| m.closure.fitted_range()),
        )
    });
    let (lift_outside_fit, torque_outside_fit) = match fits {
        Some((lift, torque)) if lift.is_some() || torque.is_some() => {
            let reynolds = particle_reynolds(sim.world_mut());
            (
                lift.map(|range| range.share_outside(&reynolds)),
                torque.map(|range| range.share_outside(&reynolds)),
            )
        }
        _ => (None, None),
    };
    let (step, time, width) = (sim.step_count(), sim.time(), sim.plan.shape.width());
    let world = sim.world();
    let (contacts_particle, contacts_wall, max_overlap) = if world.contains_resource::<DecomposedBed>() {
        whole_bed_contacts(world)
    } else {
        let results = world.resource::<ContactResults>();
        let (particle, wall) = results.contact_count();
        (particle, wall, results.max_overlap())
    };
    LogLine {
        step,
        time,
        energy,
        contacts_particle,
        contacts_wall,
        max_overlap_over_width: max_overlap / width,
        neighbour_builds: world.resource::<NeighbourList>().builds,
        gas: world
            .get_resource::<GasFields>()
            .map(|gas| gas_balance(gas, world.resource::<GasSettings>())),
        lift_outside_fit,
        torque_outside_fit,
    }
}

/// Pressure drop from the inflow face to the outlet (see [`pressure_drop`]) and the gas mass flux
/// in and out.
fn gas_balance(gas: &GasFields, settings: &GasSettings) -> GasLine {
    let density = settings.density;
    GasLine {
        pressure_drop: pressure_drop(gas, settings),
        mass_in: gas.mass_flux_through_layer(0, density),
        mass_out: gas.mass_flux_through_layer(gas.grid.dims[2], density),
        pressure_iterations: gas.last_solve.map_or(0, |r| r.iterations),
    }
}
