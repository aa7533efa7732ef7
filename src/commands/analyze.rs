//! `spheroflow analyze RUN_DIR [--from T0] [--to T1]`: the analyses of a run redone from its
//! sample file `RUN_DIR/samples.bin`, over a window of the sampled time, into `RUN_DIR/analysis/`.
//! The samples are streamed one at a time, never all in memory.
//!
//! The analyses are those of SPEC §7 ([`crate::analysis::run_analysis::RunAnalysis`]) on the
//! run's gas grid (read from `RUN_DIR/scenario.ron`; `--cell-size` for a run without gas): the
//! same code a run with sampling runs as it goes, so both give the same files.

use crate::analysis::AnalysisError;
use crate::analysis::block_means::{self, BlockSummaries};
use crate::analysis::grid::AnalysisGrid;
use crate::analysis::run_analysis::{AnalysisOptions, RunAnalysis};
use crate::input::error::ScenarioError;
use crate::input::parse::read_scenario;
use crate::output::sample_file::{IncompleteTail, SAMPLES_FILE, SampleFileError, SampleReader};
use crate::run::run_folder::{ANALYSIS_DIR, SCENARIO_FILE, run_name};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The analysis window (s); an open end is the first or last sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Window {
    /// Start (`--from`).
    pub from: Option<f64>,
    /// End (`--to`).
    pub to: Option<f64>,
}

/// Why a run cannot be analysed.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// The run folder does not exist.
    #[error("{} is not a folder: give the output folder of a run", dir.display())]
    NoRunFolder {
        /// The folder given.
        dir: PathBuf,
    },
    /// The run folder has no sample file.
    #[error("no {SAMPLES_FILE} in {}: set output.sampling in the scenario", dir.display())]
    NoSamples {
        /// The run folder.
        dir: PathBuf,
    },
    /// The sample file is unreadable, corrupt or changed while it was read.
    #[error(transparent)]
    File(#[from] SampleFileError),
    /// The sample file holds no whole sample.
    #[error("{} holds no samples: the run stopped before its first sample at t = {start} s", file.display())]
    Empty {
        /// The sample file.
        file: PathBuf,
        /// Time of the first sample the run would have taken (s).
        start: f64,
    },
    /// A window end is not a finite number.
    #[error("--{flag} {value}: must be a finite time in seconds")]
    NotFinite {
        /// `from` or `to`.
        flag: &'static str,
        /// The value given.
        value: f64,
    },
    /// The window ends before it starts.
    #[error("--from {from} s is after --to {to} s")]
    Reversed {
        /// The start (s).
        from: f64,
        /// The end (s).
        to: f64,
    },
    /// A window end lies outside the sampled time.
    #[error("--{flag} {value} s lies outside the sampled time: {} holds samples from t = {first} s to t = {last} s", file.display())]
    OutsideSamples {
        /// `from` or `to`.
        flag: &'static str,
        /// The value given (s).
        value: f64,
        /// The sample file.
        file: PathBuf,
        /// Time of the first sample (s).
        first: f64,
        /// Time of the last sample (s).
        last: f64,
    },
    /// No sample lies in the window.
    #[error("no sample lies between --from {from} s and --to {to} s: {} samples every {interval} s", file.display())]
    EmptyWindow {
        /// The start (s).
        from: f64,
        /// The end (s).
        to: f64,
        /// The sample file.
        file: PathBuf,
        /// Its sampling interval (s).
        interval: f64,
    },
    /// `--block` is not a positive length of time.
    #[error("--block {value}: must be a time > 0 in seconds")]
    Block {
        /// The value given.
        value: f64,
    },
    /// The window holds fewer than two blocks.
    #[error("--block {block} s: the window spans {span} s, fewer than two blocks")]
    TooFewBlocks {
        /// The block length (s).
        block: f64,
        /// The window's span (s).
        span: f64,
    },
    /// The run's scenario (for its grid) is missing or unreadable.
    #[error("cannot read the run's scenario")]
    Scenario(#[from] ScenarioError),
    /// The analyses could not be set up or written.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

/// What `analyze` did.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisReport {
    /// Samples analysed.
    pub samples: usize,
    /// Time of the first and the last sample analysed (s).
    pub span: (f64, f64),
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The incomplete last record of the sample file, left out (a warning).
    pub incomplete_tail: Option<IncompleteTail>,
}

/// The records of `reader` in `window`: every end must lie within the sampled time (to half a DEM
/// step, the rounding of the sample times) and the window must hold a sample.
pub fn select(reader: &SampleReader, window: Window) -> Result<Range<usize>, AnalyzeError> {
    for (flag, value) in [("from", window.from), ("to", window.to)] {
        if let Some(value) = value.filter(|v| !v.is_finite()) {
            return Err(AnalyzeError::NotFinite { flag, value });
        }
    }
    if let (Some(from), Some(to)) = (window.from, window.to)
        && from > to
    {
        return Err(AnalyzeError::Reversed { from, to });
    }
    let times = reader.times();
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Err(AnalyzeError::Empty {
            file: reader.path().to_path_buf(),
            start: reader.header().start,
        });
    };
    let slack = 0.5 * reader.header().time_step;
    for (flag, value) in [("from", window.from), ("to", window.to)] {
        if let Some(value) = value.filter(|&v| v < first - slack || v > last + slack) {
            return Err(AnalyzeError::OutsideSamples {
                flag,
                value,
                file: reader.path().to_path_buf(),
                first,
                last,
            });
        }
    }
    let from = window.from.unwrap_or(first);
    let to = window.to.unwrap_or(last);
    let range = times.partition_point(|&t| t < from - slack)..times.partition_point(|&t| t <= to + slack);
    if range.is_empty() {
        return Err(AnalyzeError::EmptyWindow {
            from,
            to,
            file: reader.path().to_path_buf(),
            interval: reader.header().interval,
        });
    }
    Ok(range)
}

/// `spheroflow analyze`: open `run_dir/samples.bin`, check `window` against its samples and
/// stream the samples in it through the analyses into `run_dir/analysis/`.
pub fn analyze(run_dir: &Path, window: Window, cell_size: Option<f64>, block: Option<f64>) -> Result<AnalysisReport, AnalyzeError> {
    if let Some(value) = block.filter(|b| !(*b > 0.0 && b.is_finite())) {
        return Err(AnalyzeError::Block { value });
    }
    if !run_dir.is_dir() {
        return Err(AnalyzeError::NoRunFolder {
            dir: run_dir.to_path_buf(),
        });
    }
    let path = run_dir.join(SAMPLES_FILE);
    if !path.exists() {
        return Err(AnalyzeError::NoSamples {
            dir: run_dir.to_path_buf(),
        });
    }
    let reader = SampleReader::open(&path)?;
    let range = select(&reader, window)?;
    let span = (reader.times()[range.start], reader.times()[range.end - 1]);
    let (analysis, failure) = analysis_of(run_dir, cell_size, &reader, range.clone())?;
    let mut files = analysis.write(&run_dir.join(ANALYSIS_DIR), &run_name(run_dir))?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    if let Some(block) = block {
        let blocks = blocks_of(run_dir, cell_size, &reader, range.clone(), block)?;
        files.extend(blocks.write(&run_dir.join(ANALYSIS_DIR), &run_name(run_dir))?);
    }
    Ok(AnalysisReport {
        samples: range.len(),
        span,
        files,
        incomplete_tail: reader.incomplete_tail().cloned(),
    })
}

/// The sample file of the run in `run_dir`, open, and its records from `from` on (all of them
/// without).
fn samples_from(run_dir: &Path, from: Option<f64>) -> Result<(SampleReader, Range<usize>), AnalyzeError> {
    let reader = SampleReader::open(&run_dir.join(SAMPLES_FILE))?;
    let window = Window { from, to: None };
    let range = select(&reader, window)?;
    Ok((reader, range))
}

/// The analyses of the samples of the run in `run_dir` from `from` on, on its scenario's grid.
pub fn window_analysis(run_dir: &Path, from: f64) -> Result<RunAnalysis, AnalyzeError> {
    let (reader, range) = samples_from(run_dir, Some(from))?;
    match analysis_of(run_dir, None, &reader, range)? {
        (_, Some(e)) => Err(e.into()),
        (analysis, None) => Ok(analysis),
    }
}

/// The summaries of each whole block of `block` seconds of the samples of the run in `run_dir`
/// from `from` on, or from its first sample (see `blocks_of`).
pub fn block_summaries(run_dir: &Path, from: Option<f64>, block: f64) -> Result<BlockSummaries, AnalyzeError> {
    let (reader, range) = samples_from(run_dir, from)?;
    blocks_of(run_dir, None, &reader, range, block)
}

/// The analyses of each whole block of `block` seconds of the samples `range`, cut by
/// [`block_means::block_ranges`] ([`BlockSummaries`]); at least two blocks are needed.
fn blocks_of(
    run_dir: &Path,
    cell_size: Option<f64>,
    reader: &SampleReader,
    range: Range<usize>,
    block: f64,
) -> Result<BlockSummaries, AnalyzeError> {
    let times = &reader.times()[range.clone()];
    let (first, last) = (times[0], times[times.len() - 1]);
    let interval = reader.header().interval;
    let ranges = block_means::block_ranges(times, interval, 0.5 * reader.header().time_step, block);
    if ranges.len() < 2 {
        return Err(AnalyzeError::TooFewBlocks {
            block,
            span: last - first + interval,
        });
    }
    let mut blocks = Vec::with_capacity(ranges.len());
    for (k, samples) in ranges.into_iter().enumerate() {
        let (t0, t1) = (first + k as f64 * block, first + (k + 1) as f64 * block);
        let samples = range.start + samples.start..range.start + samples.end;
        let (analysis, failure) = analysis_of(run_dir, cell_size, reader, samples)?;
        if let Some(e) = failure {
            return Err(e.into());
        }
        blocks.push((t0, t1, analysis.summary()));
    }
    Ok(BlockSummaries { blocks })
}

/// The analyses of the samples `range` of `reader`, streamed, on the grid of the `scenario.ron`
/// of the run in `run_dir` (or of cells of `cell_size`), not written. A record that fails while
/// streaming ends the stream: the analyses of the samples before it come back with its error.
fn analysis_of(
    run_dir: &Path,
    cell_size: Option<f64>,
    reader: &SampleReader,
    range: Range<usize>,
) -> Result<(RunAnalysis, Option<SampleFileError>), AnalyzeError> {
    let scenario = read_scenario(&run_dir.join(SCENARIO_FILE))?;
    let mut analysis = RunAnalysis::new(AnalysisGrid::of_scenario(&scenario, cell_size)?, &AnalysisOptions::default());
    for sample in reader.samples(range)? {
        match sample {
            Ok(sample) => analysis.add(&sample),
            Err(e) => return Ok((analysis, Some(e))),
        }
    }
    Ok((analysis, None))
}

/// The analyses of every sample of the run in `run_dir`; `None` when it has no `samples.bin`.
pub fn whole_run_analysis(run_dir: &Path) -> Result<Option<RunAnalysis>, AnalyzeError> {
    let path = run_dir.join(SAMPLES_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let reader = SampleReader::open(&path)?;
    match analysis_of(run_dir, None, &reader, 0..reader.times().len())? {
        (_, Some(e)) => Err(e.into()),
        (analysis, None) => Ok(Some(analysis)),
    }
}
