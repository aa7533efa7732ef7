//! Every analysis of SPEC §7 for one run, fed the samples one at a time, and its files: one CSV
//! per analysis and one PNG per figure (see README, "Analyses").

use super::angular_momentum_map::{self, AngularMomentumMap};
use super::grid::AnalysisGrid;
use super::mid_bed_speed::MidBedSpeed;
use super::occupancy::{self, Occupancy};
use super::orientation::{self, OrientationDistribution};
use super::orientation_map::{self, OrientationMap};
use super::time_series::{self, Bubbling, TimeSeries};
use super::velocity_profile::{self, PAPER_HEIGHTS, VelocityProfiles};
use super::{AnalysisError, csv_number, short, write_text};
use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the analyses measure where, and over which samples.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// Heights of the `v_z` profiles (m); each gives the profile of the layer of cells holding it.
    pub profile_heights: Vec<f64>,
    /// The y row of the profiles and orientation map; `None`: the middle row `(n_y − 1) / 2`.
    pub row: Option<usize>,
    /// Samples before this time (s) are not analysed (the paper's steady state begins at 5 s).
    pub from_time: f64,
}

impl Default for AnalysisOptions {
    /// The paper's heights ([`PAPER_HEIGHTS`]), the middle row, every sample.
    fn default() -> Self {
        Self {
            profile_heights: PAPER_HEIGHTS.to_vec(),
            row: None,
            from_time: f64::NEG_INFINITY,
        }
    }
}

/// The analyses of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunAnalysis {
    grid: AnalysisGrid,
    from_time: f64,
    /// Samples analysed, and left out for being before `from_time`.
    analysed: u64,
    skipped: u64,
    /// The time range of the analysed samples.
    first: f64,
    last: f64,
    occupancy: Occupancy,
    profiles: VelocityProfiles,
    orientation: OrientationDistribution,
    orientation_map: OrientationMap,
    angular_momentum: AngularMomentumMap,
    time_series: TimeSeries,
    mid_bed: MidBedSpeed,
}

/// The numbers of a run that the study compares.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Samples analysed.
    pub samples: u64,
    /// Mean bed height (m), [`TimeSeries::mean_bed_height`].
    pub mean_bed_height: f64,
    /// Mean pressure drop (Pa), NaN without gas.
    pub mean_pressure_drop: f64,
    /// Mean `|v_z|` in the middle third of the bed (m/s), [`MidBedSpeed`].
    pub mid_bed_speed: f64,
    /// Fraction of particle-samples with `|u_z| > 0.9`.
    pub fraction_along: f64,
    /// Fraction of particle-samples with `|u_z| < 0.1`.
    pub fraction_across: f64,
    /// Mean `|I ω|` over all particle-visits (kg m²/s).
    pub mean_angular_momentum: f64,
    /// The bubbling period, or why there is none.
    pub bubbling: Result<Bubbling, String>,
    /// The bed cycle ([`TimeSeries::bed_cycle`]), or why there is none.
    pub bed_cycle: Result<Bubbling, String>,
}

/// Header of the summary CSV, with units.
pub(super) const SUMMARY_HEADER: &str = "case,samples,mean_bed_height_m,mean_pressure_drop_pa,mid_bed_mean_abs_vz_m_per_s,\
fraction_abs_uz_above_0.9,fraction_abs_uz_below_0.1,mean_abs_angular_momentum_kg_m2_per_s,bubbling_period_s,\
bubbling_frequency_resolution_hz,bed_cycle_period_s,bed_cycle_frequency_resolution_hz";

impl RunSummary {
    /// One row of the summary CSV under [`SUMMARY_HEADER`], for the case `name`; the bubbling
    /// and bed-cycle columns are empty where there is no period.
    pub(super) fn csv_row(&self, name: &str) -> String {
        let columns = |cycle: &Result<Bubbling, String>| match cycle {
            Ok(b) => (csv_number(b.period), csv_number(b.resolution)),
            Err(_) => (String::new(), String::new()),
        };
        let (period, resolution) = columns(&self.bubbling);
        let (bed_period, bed_resolution) = columns(&self.bed_cycle);
        // A name with a comma, quote or line break is quoted, its quotes doubled (RFC 4180).
        let name = if name.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", name.replace('"', "\"\""))
        } else {
            name.to_string()
        };
        format!(
            "{name},{},{},{},{},{},{},{},{period},{resolution},{bed_period},{bed_resolution}\n",
            self.samples,
            csv_number(self.mean_bed_height),
            csv_number(self.mean_pressure_drop),
            csv_number(self.mid_bed_speed),
            csv_number(self.fraction_along),
            csv_number(self.fraction_across),
            csv_number(self.mean_angular_momentum)
        )
    }

    /// One row of the summary's Markdown table, for the case `name`.
    pub(super) fn markdown_row(&self, name: &str) -> String {
        let cell = |cycle: &Result<Bubbling, String>| match cycle {
            Ok(b) => format!("{:.3} ± {:.3}", b.period, b.period * b.period * b.resolution / 2.0),
            Err(reason) => format!("none: {reason}"),
        };
        let (bubbling, bed_cycle) = (cell(&self.bubbling), cell(&self.bed_cycle));
        format!(
            "| {name} | {} | {:.4} | {:.1} | {:.4} | {:.3} | {:.3} | {:.4e} | {bubbling} | {bed_cycle} |\n",
            self.samples,
            self.mean_bed_height,
            self.mean_pressure_drop,
            self.mid_bed_speed,
            self.fraction_along,
            self.fraction_across,
            self.mean_angular_momentum
        )
    }
}

/// Header of the summary's Markdown table.
pub(super) const MARKDOWN_HEADER: &str = "| case | samples | mean bed height (m) | mean Δp (Pa) | mid-bed ⟨\\|v_z\\|⟩ (m/s) | \
\\|u_z\\| > 0.9 | \\|u_z\\| < 0.1 | ⟨\\|I ω\\|⟩ (kg m²/s) | bubbling period (s) | bed cycle (s) |\n|---|---|---|---|---|---|---|---|---|---|\n";

impl RunAnalysis {
    /// Whether `self` and `other` have the same grid and the same number of accumulators, so
    /// that sums restored from a checkpoint can go on where a fresh analysis would.
    pub fn same_layout(&self, other: &Self) -> bool {
        self.grid == other.grid
            && self.from_time.to_bits() == other.from_time.to_bits()
            && self.occupancy.same_layout(&other.occupancy)
            && self.profiles.same_layout(&other.profiles)
            && self.orientation.same_layout(&other.orientation)
            && self.orientation_map.same_layout(&other.orientation_map)
            && self.angular_momentum.same_layout(&other.angular_momentum)
    }

    /// No samples yet, on `grid`, with `options`.
    pub fn new(grid: AnalysisGrid, options: &AnalysisOptions) -> Self {
        Self {
            grid,
            from_time: options.from_time,
            analysed: 0,
            skipped: 0,
            first: f64::INFINITY,
            last: f64::NEG_INFINITY,
            occupancy: Occupancy::new(grid),
            profiles: VelocityProfiles::new(grid, &options.profile_heights, options.row),
            orientation: OrientationDistribution::new(),
            orientation_map: OrientationMap::new(grid, options.row),
            angular_momentum: AngularMomentumMap::new(grid),
            time_series: TimeSeries::new(),
            mid_bed: MidBedSpeed::new(),
        }
    }

    /// Feed one sample to every analysis (a sample before `from_time`, or at a time that is not
    /// finite, is counted as skipped and otherwise ignored).
    pub fn add(&mut self, sample: &Sample) {
        if !(sample.time >= self.from_time && sample.time.is_finite()) {
            self.skipped += 1;
            return;
        }
        self.analysed += 1;
        self.first = self.first.min(sample.time);
        self.last = self.last.max(sample.time);
        self.occupancy.add(sample);
        self.profiles.add(sample);
        self.orientation.add(sample);
        self.orientation_map.add(sample);
        self.angular_momentum.add(sample);
        if let Some(h) = self.time_series.add(sample) {
            self.mid_bed.add(sample, h);
        }
    }

    /// The analysis grid.
    pub fn grid(&self) -> AnalysisGrid {
        self.grid
    }

    /// Occupancy per layer.
    pub fn occupancy(&self) -> &Occupancy {
        &self.occupancy
    }

    /// The `v_z` profiles.
    pub fn profiles(&self) -> &VelocityProfiles {
        &self.profiles
    }

    /// `f_p(u_z)`.
    pub fn orientation(&self) -> &OrientationDistribution {
        &self.orientation
    }

    /// The orientation tensors and classes.
    pub fn orientation_map(&self) -> &OrientationMap {
        &self.orientation_map
    }

    /// The angular-momentum map.
    pub fn angular_momentum_map(&self) -> &AngularMomentumMap {
        &self.angular_momentum
    }

    /// Bed height and pressure drop against time.
    pub fn time_series(&self) -> &TimeSeries {
        &self.time_series
    }

    /// What the analyses left out and why: profile heights outside the box, a row outside the
    /// grid, samples before the window, no samples at all.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = self.profiles.notes().to_vec();
        if self.skipped > 0 {
            notes.push(format!(
                "{} samples before t = {} s were not analysed",
                self.skipped, self.from_time
            ));
        }
        if self.analysed == 0 {
            notes.push("no samples were analysed: every result is empty".into());
        }
        notes
    }

    /// The numbers the study compares (the bubbling period's transform is computed on each call).
    pub fn summary(&self) -> RunSummary {
        RunSummary {
            samples: self.analysed,
            mean_bed_height: self.time_series.mean_bed_height(),
            mean_pressure_drop: self.time_series.mean_pressure_drop(),
            mid_bed_speed: self.mid_bed.mean(),
            fraction_along: self.orientation.fraction_along(),
            fraction_across: self.orientation.fraction_across(),
            mean_angular_momentum: self.angular_momentum.overall_mean(),
            bubbling: self.time_series.bubbling(),
            bed_cycle: self.time_series.bed_cycle(),
        }
    }

    /// The window and grid, for the figures' subtitles.
    pub(super) fn window_text(&self) -> String {
        let d = self.grid.cell_size;
        let cells = format!("cells of {} m", short(d));
        if self.analysed == 0 {
            return format!("{cells}; no samples");
        }
        format!(
            "{cells}; {} samples, t = {} to {} s",
            self.analysed,
            short(self.first),
            short(self.last)
        )
    }

    /// Write the CSV files and figures of the run, named `name` in headings and legends, into
    /// `dir` (made if missing), each file atomically; returns the files written, in the order of
    /// README's "Analyses".
    pub fn write(&self, dir: &Path, name: &str) -> Result<Vec<PathBuf>, AnalysisError> {
        std::fs::create_dir_all(dir).map_err(|source| AnalysisError::Io {
            file: dir.to_owned(),
            source,
        })?;
        let window = format!("{name}; {}", self.window_text());
        let mut files = Vec::new();
        let mut text = |stem: &str, body: &str| -> Result<(), AnalysisError> {
            let file = dir.join(stem);
            write_text(&file, body)?;
            files.push(file);
            Ok(())
        };
        text("occupancy.csv", &self.occupancy.csv())?;
        text("velocity_profiles.csv", &self.profiles.csv())?;
        text("orientation_distribution.csv", &self.orientation.csv())?;
        text("orientation_map.csv", &self.orientation_map.csv())?;
        text("angular_momentum_map.csv", &self.angular_momentum.csv())?;
        text("time_series.csv", &self.time_series.csv())?;
        let summary = self.summary();
        text("summary.csv", &format!("{SUMMARY_HEADER}\n{}", summary.csv_row(name)))?;
        let mut markdown = format!(
            "# Analyses of {name}\n\n{}\n\n{MARKDOWN_HEADER}{}",
            self.window_text(),
            summary.markdown_row(name)
        );
        let notes = self.notes();
        if !notes.is_empty() {
            markdown += "\nNotes:\n";
            for n in &notes {
                markdown += &format!("- {n}\n");
            }
        }
        text("summary.md", &markdown)?;
        let line_figures = [
            ("occupancy", occupancy::figure(&[(name, &self.occupancy)], &window)),
            ("velocity_profiles", velocity_profile::run_figure(&self.profiles, &window)),
            (
                "orientation_distribution",
                orientation::figure(&[(name, &self.orientation)], &window),
            ),
        ]
        .into_iter()
        .chain(time_series::figures(&[(name, &self.time_series)], &window));
        for (stem, figure) in line_figures {
            let file = dir.join(format!("{stem}.png"));
            figure.write_png(&file)?;
            files.push(file);
        }
        let maps = [
            (
                "orientation_map",
                orientation_map::figure(&[(name, &self.orientation_map)], &window),
            ),
            (
                "angular_momentum_map",
                angular_momentum_map::figure(&[(name, &self.angular_momentum)], &window),
            ),
        ];
        for (stem, figure) in maps {
            let file = dir.join(format!("{stem}.png"));
            figure.write_png(&file)?;
            files.push(file);
        }
        Ok(files)
    }
}
