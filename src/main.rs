//! The `spheroflow` command line.

use anyhow::Context;
use clap::{Parser, Subcommand};
use spheroflow::commands::closures::write_closures;
use spheroflow::commands::options::{plan, threads, watch_signals};
use spheroflow::commands::run::run;
use spheroflow::commands::validate::validate_cases;
use spheroflow::run::run_loop::RunStopped;
use spheroflow::run::simulation::Simulation;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// CFD-DEM simulator for spherocylinders in gas-fluidised beds.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a scenario: print it resolved, the step's systems in order, and derived numbers.
    Check {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Set a scenario key by its dotted path to RON text, e.g. `--set gas.forces.lift='Some((closure: Zastawny(())))'`
        /// (repeatable; applied in order, then the scenario is checked as usual).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Also say how the bed would be split over this many processes (`mpirun -np N`): the
        /// blocks, and the particles each would own and hold as ghosts at the start.
        #[arg(long, value_name = "N")]
        ranks: Option<usize>,
    },
    /// Run a scenario.
    Run {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Set a scenario key by its dotted path to RON text, e.g. `--set gas.forces.lift='Some((closure: Zastawny(())))'`
        /// (repeatable; applied in order, then the scenario is checked as usual).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the run in this output folder from its latest checkpoint (or from this
        /// checkpoint file of it), bit for bit as if it had not stopped; the scenario must be the
        /// one it ran (end_time may change).
        #[arg(long, value_name = "PATH", conflicts_with = "out")]
        resume: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Redo the analyses of a run from its samples (RUN_DIR/samples.bin, written when the scenario
    /// sets output.sampling) over a window of the sampled time, into RUN_DIR/analysis/.
    Analyze {
        /// Output folder of the run.
        run_dir: PathBuf,
        /// Start of the window (s; default: the first sample).
        #[arg(long, allow_negative_numbers = true)]
        from: Option<f64>,
        /// End of the window (s; default: the last sample).
        #[arg(long, allow_negative_numbers = true)]
        to: Option<f64>,
        /// Cell size of the analysis grid (m; default: the run's gas cells, needed without gas).
        #[arg(long, allow_negative_numbers = true)]
        cell_size: Option<f64>,
        /// Also analyse consecutive blocks of this many seconds of the window, into
        /// analysis/blocks.csv and blocks.md: each summary number's mean ± standard error.
        #[arg(long, allow_negative_numbers = true)]
        block: Option<f64>,
    },
    /// Run a study: make its shared bed once, then run its cases from it (skipping the runs that
    /// finished before) and write summary.csv and summary.md.
    Study {
        /// Study file (RON).
        study: PathBuf,
        /// Cases run at the same time.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Output folder (default: out/<study name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads of each run (default: all cores split among the jobs).
        #[arg(long)]
        threads: Option<usize>,
        /// Make only the shared runs (the bed, and the warm start if any): a cluster's first job.
        #[arg(long, conflicts_with_all = ["case", "collect", "emit"])]
        shared: bool,
        /// Make only this case, once the shared runs have finished: a task of a cluster's array.
        #[arg(long, value_name = "NAME", conflicts_with_all = ["collect", "emit"])]
        case: Option<String>,
        /// Run nothing: write summary.* and the analyses from the finished folders, refusing
        /// (with their names) when runs are missing or unfinished.
        #[arg(long, conflicts_with = "emit")]
        collect: bool,
        /// Run nothing: write the study as batch jobs for a scheduler into DIR (`--emit slurm
        /// DIR`: bed.sbatch, cases.sbatch, collect.sbatch and submit.sh).
        #[arg(long, num_args = 2, value_names = ["SCHEDULER", "DIR"])]
        emit: Option<Vec<String>>,
        /// Cores of each emitted job; each run uses as many threads.
        #[arg(long, default_value_t = 2, requires = "emit")]
        cpus_per_case: usize,
        /// Time limit of each emitted job (Slurm's form: minutes, HH:MM:SS or D-HH:MM:SS).
        #[arg(long, default_value = "24:00:00", requires = "emit")]
        time_limit: String,
        /// Partition of the emitted jobs (default: the cluster's).
        #[arg(long, requires = "emit")]
        partition: Option<String>,
    },
    /// Run validation cases (validation/NAME, or validation/ for all of them): make their runs,
    /// continuing interrupted ones and skipping finished ones, check them against their
    /// references and write results/NAME.md with the figures; fails when a check fails.
    Validate {
        /// Case folders, or folders of cases.
        #[arg(required = true)]
        cases: Vec<PathBuf>,
        /// Folder of the runs, each case's in RUNS/NAME/ (long cases: keep it outside the work
        /// tree, and give the same folder again to continue them).
        #[arg(long, default_value = "out/validation")]
        runs: PathBuf,
        /// Folder of the reports (default: `results` beside each case folder).
        #[arg(long)]
        results: Option<PathBuf>,
        /// Worker threads of each run (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Draw the bed of a run as a PNG: rods as capsules in depth order, coloured by orientation
    /// or vertical velocity, one panel per moment (several --time values make a strip).
    Render {
        /// Output folder of the run.
        run_dir: PathBuf,
        /// Moments to draw (s), comma-separated: the nearest samples (or VTK frames without
        /// samples). Default: the last one.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, conflicts_with = "frame")]
        time: Vec<f64>,
        /// VTK frames to draw, by index in particles.pvd from 0, comma-separated.
        #[arg(long, value_delimiter = ',')]
        frame: Vec<usize>,
        /// What colours a rod.
        #[arg(long, value_enum, default_value = "orientation")]
        colour: spheroflow::output::render::Colouring,
        /// The view: along y (xz), along x (yz), or isometric.
        #[arg(long, value_enum, default_value = "xz")]
        view: spheroflow::output::render::capsules::View,
        /// Highest z shown (m; default: a little above the highest rod).
        #[arg(long, allow_negative_numbers = true)]
        top: Option<f64>,
        /// The PNG file (default: RUN_DIR/render_<view>_<colour>_t<time>.png).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measure DEM throughput (particle-steps per second) from a scenario's initial state.
    Bench {
        /// Scenario file (RON); usually one that starts from a settled bed's checkpoint.
        scenario: PathBuf,
        /// Set a scenario key by its dotted path to RON text, e.g. `--set gas.forces.lift='Some((closure: Zastawny(())))'`
        /// (repeatable; applied in order, then the scenario is checked as usual).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Steps per timed batch.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Timed batches (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Untimed steps before the first batch.
        #[arg(long, default_value_t = 20)]
        warmup: u64,
        /// Tile the initial bed this many times along x (a wider box) to measure scaling.
        #[arg(long, default_value_t = 1)]
        tile_x: usize,
    },
    /// Tabulate the hydrodynamic closures of SPEC §5 (sphericities, drag, Di Felice exponent, lift
    /// and torque coefficients) as CSV over a grid of Re, incidence and voidage, optionally with
    /// fits of your own coefficients and as PNG figures against the incidence.
    Closures {
        /// Particle length L = l + 2R (m).
        #[arg(long, default_value_t = 0.012)]
        length: f64,
        /// Particle width 2R (m).
        #[arg(long, default_value_t = 0.003)]
        diameter: f64,
        /// Particle Reynolds numbers ρ_f d_v |v'| / μ_f, comma-separated.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [0.1, 1.0, 10.0, 100.0, 1000.0])]
        re: Vec<f64>,
        /// Incidence angles between axis and slip (degrees, 0 to 90), comma-separated.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0])]
        alpha_deg: Vec<f64>,
        /// Voidages ε_f in (0, 1], comma-separated.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [1.0])]
        voidage: Vec<f64>,
        /// Reynolds convention of the closures: Particle (ρ_f d_v |v'| / μ_f) or Superficial (× ε_f).
        #[arg(long, default_value_t = spheroflow_systems::drag_closure::ReynoldsConvention::Particle)]
        reynolds: spheroflow_systems::drag_closure::ReynoldsConvention,
        /// Lengthwise sphericity: Exact (mean longitudinal projection) or Crosswise (Φ∥ = Φ⊥).
        #[arg(long, default_value_t = spheroflow_systems::drag_closure::LengthwiseSphericity::Exact)]
        lengthwise: spheroflow_systems::drag_closure::LengthwiseSphericity,
        /// Write the CSV to this file (atomically) instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// A lift fit of your own, RON as the closure of the scenario key gas.forces.lift: Zastawny((b: [b1, …, b10]))
        /// or Sanjeevi((b: [b1, …, b9])); tabulated as cl_custom.
        #[arg(long, value_name = "FILE")]
        lift_fit: Option<PathBuf>,
        /// A torque fit of your own, RON as the closure of gas.forces.pitching_torque: Zastawny((c: [c1, …, c10])) or
        /// Sanjeevi((c: [c1, …, c8])); tabulated as ct_custom.
        #[arg(long, value_name = "FILE")]
        torque_fit: Option<PathBuf>,
        /// Also draw each coefficient against α (0 to 90°), one curve per --re, as PNG files in this
        /// folder: cd.png, cl_zastawny.png, ct_zastawny.png, cl_sanjeevi.png, ct_sanjeevi.png and the
        /// custom fits' cl_custom.png, ct_custom.png.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
    },
}

/// The processes of this MPI job, and the universe that ends MPI when dropped (kept by the caller
/// to the end of its command): one process, as any run, unless started by `mpirun -np N`, N > 1.
#[cfg(feature = "mpi")]
fn mpi_processes() -> anyhow::Result<(Option<mpi::environment::Universe>, spheroflow::run::processes::Processes)> {
    Ok(match spheroflow::run::processes::start_mpi()? {
        Some((universe, group)) => (Some(universe), spheroflow::run::processes::Processes(Some(group))),
        None => (None, Default::default()),
    })
}

impl Command {
    /// The command's name, as typed.
    fn name(&self) -> &'static str {
        match self {
            Self::Check { .. } => "check",
            Self::Run { .. } => "run",
            Self::Analyze { .. } => "analyze",
            Self::Study { .. } => "study",
            Self::Validate { .. } => "validate",
            Self::Render { .. } => "render",
            Self::Bench { .. } => "bench",
            Self::Closures { .. } => "closures",
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Started as several processes by a launcher, only a bed split over them goes on; the first
    // process says why the others stop.
    if let Some((rank, size)) = spheroflow::run::launcher::launched_processes()
        && let Err(e) = spheroflow::run::launcher::refuse_copies(cli.command.name(), size, cfg!(feature = "mpi"))
    {
        if rank == 0 {
            eprintln!("error: {e}");
        }
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Check { scenario, set, ranks } => plan(&scenario, &set).and_then(|plan| {
            let split = match ranks {
                Some(ranks) => {
                    // The particles at the start, where they can be made here (not from a
                    // checkpoint an earlier run has still to write).
                    let positions = Simulation::new(plan.clone(), 1)
                        .ok()
                        .map(|mut sim| sim.snapshot().iter().map(|p| p.pose.position).collect::<Vec<_>>());
                    let report = spheroflow::commands::check::decomposition_report(&plan, ranks, positions.as_deref())
                        .with_context(|| format!("{}: --ranks {ranks}", scenario.display()))?;
                    Some(report)
                }
                None => None,
            };
            let sim = Simulation::with_particles(plan, &[], 1)?;
            print!("{}", spheroflow::commands::check::report(&sim));
            print!("{}", split.unwrap_or_default());
            Ok(())
        }),
        Command::Run {
            scenario,
            set,
            out,
            resume,
            threads: t,
        } => plan(&scenario, &set).and_then(|plan| {
            // Under `mpirun -np N` (N > 1) of an MPI build, this process runs its block of the bed;
            // the universe ends MPI when the run is over.
            #[cfg(feature = "mpi")]
            let (_universe, processes) = mpi_processes()?;
            #[cfg(not(feature = "mpi"))]
            let processes = Default::default();
            run(plan, &scenario, out, resume.as_deref(), t, processes)
        }),
        Command::Analyze {
            run_dir,
            from,
            to,
            cell_size,
            block,
        } => spheroflow::commands::analyze::analyze(&run_dir, spheroflow::commands::analyze::Window { from, to }, cell_size, block)
            .map_err(anyhow::Error::from)
            .map(|report| {
                if let Some(tail) = &report.incomplete_tail {
                    eprintln!("warning: {tail}");
                }
                println!(
                    "analysed {} samples from t = {} s to t = {} s; wrote {}",
                    report.samples,
                    report.span.0,
                    report.span.1,
                    report.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
                );
            }),
        Command::Study {
            study,
            jobs,
            out,
            threads,
            shared,
            case,
            collect,
            emit,
            cpus_per_case,
            time_limit,
            partition,
        } => {
            use spheroflow::commands::study::{Study, StudyOptions, StudyPart, default_output, run_study};
            let out = out.unwrap_or_else(|| default_output(&study));
            if let Some(emit) = emit {
                let [scheduler, dir] = [&emit[0], &emit[1]];
                if scheduler != "slurm" {
                    Err(anyhow::anyhow!(
                        "--emit {scheduler}: the scheduler spheroflow writes jobs for is `slurm`"
                    ))
                } else {
                    std::env::current_exe()
                        .context("cannot find the spheroflow binary the jobs are to run")
                        .and_then(|program| {
                            let options = spheroflow::commands::slurm::SlurmOptions {
                                cpus_per_case,
                                time_limit,
                                partition,
                                program,
                            };
                            let loaded = Study::load(&study, &out)?;
                            spheroflow::commands::slurm::emit_slurm(&loaded, Path::new(dir), &options)
                        })
                        .map(|files| {
                            println!(
                                "wrote {}; submit with {}",
                                files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "),
                                Path::new(dir).join("submit.sh").display()
                            );
                        })
                }
            } else if collect {
                Study::load(&study, &out)
                    .map_err(anyhow::Error::from)
                    .and_then(|s| spheroflow::commands::study_collect::collect_study(&s))
                    .map(|report| print!("collected from {}:\n{}", out.display(), report.render()))
            } else {
                let part = match (shared, case) {
                    (true, _) => StudyPart::Shared,
                    (false, Some(name)) => StudyPart::Case(name),
                    (false, None) => StudyPart::All,
                };
                let options = watch_signals().map(|stop| StudyOptions {
                    jobs,
                    threads,
                    progress: std::io::stderr().is_terminal(),
                    stop: Some(stop),
                    part,
                });
                options
                    .and_then(|options| Ok((Study::load(&study, &out)?, options)))
                    .and_then(|(s, options)| run_study(&s, &options))
                    .and_then(|report| {
                        print!("{}", report.render());
                        let failed = report.failed();
                        if failed.is_empty() {
                            Ok(())
                        } else {
                            Err(anyhow::anyhow!(
                                "{} of {} cases failed: {}",
                                failed.len(),
                                report.cases.len(),
                                failed.join(", ")
                            ))
                        }
                    })
            }
        }
        Command::Render {
            run_dir,
            time,
            frame,
            colour,
            view,
            top,
            out,
        } => {
            let moments = if !frame.is_empty() {
                spheroflow::output::render::frames::Moments::Frames(frame)
            } else if !time.is_empty() {
                spheroflow::output::render::frames::Moments::Times(time)
            } else {
                spheroflow::output::render::frames::Moments::Last
            };
            let options = spheroflow::output::render::RenderOptions {
                moments,
                colouring: colour,
                view,
                top,
                out,
            };
            spheroflow::output::render::render(&run_dir, &options).map(|file| println!("wrote {}", file.display()))
        }
        Command::Validate {
            cases,
            runs,
            results,
            threads: t,
        } => validate_cases(&cases, runs, results.as_deref(), t),
        Command::Bench {
            scenario,
            set,
            threads: t,
            steps,
            repeats,
            warmup,
            tile_x,
        } => plan(&scenario, &set).and_then(|mut plan| {
            if tile_x > 1 {
                spheroflow::commands::bench::tile_along_x(&mut plan, tile_x)?;
            }
            // Under `mpirun -np N` of an MPI build, every process benchmarks its block and the
            // first reports.
            #[cfg(feature = "mpi")]
            let (_universe, processes) = mpi_processes()?;
            #[cfg(not(feature = "mpi"))]
            let processes = spheroflow::run::processes::Processes::default();
            let report = spheroflow::commands::bench::bench(plan, threads(t)?, warmup, steps, repeats, &processes)?;
            if processes.writes_outputs() {
                print!("{}", report.render());
            }
            Ok(())
        }),
        Command::Closures {
            length,
            diameter,
            re,
            alpha_deg,
            voidage,
            reynolds,
            lengthwise,
            out,
            lift_fit,
            torque_fit,
            plot,
        } => write_closures(
            spheroflow::output::closure_table::ClosureGrid {
                length,
                diameter,
                reynolds: re,
                alpha_deg,
                voidage,
                options: spheroflow_systems::drag_closure::DragOptions { reynolds, lengthwise },
                lift_fit: None,
                torque_fit: None,
            },
            (lift_fit.as_deref(), torque_fit.as_deref()),
            out.as_deref(),
            plot.as_deref(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let stop = e.downcast_ref::<RunStopped>();
            if !matches!(stop, Some(RunStopped::WithTheFirstProcess { .. })) {
                eprintln!("error: {e:#}");
            }
            stop.map_or(ExitCode::FAILURE, |stop| ExitCode::from(stop.exit_code()))
        }
    }
}
