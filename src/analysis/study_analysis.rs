//! The analyses of a study's cases side by side: overlays of the profiles and distributions,
//! panels of the maps, and a summary table with the paper's qualitative findings (SPEC §7, last
//! point) checked one by one from the numbers. Cases are named as in
//! `scenarios/paper/study_tiny.ron`: `Drag`, `L_Zast`, `L_Sanj`, `T_Zast`, `T_Sanj`, `All_Zast`,
//! `All_Sanj`; a finding whose cases are missing is reported as not tested.
//!
//! With the cases' block summaries ([`StudyAnalysis::with_blocks`]) each finding is judged
//! against the scatter between blocks: a claim `a > b` holds when the block means differ by more
//! than twice their combined standard error `√(e_a² + e_b²)`, does not hold when they differ the
//! other way by as much, and is within the scatter otherwise; an orientation claim compares the
//! shares of rods with `|u_z| > 0.9` and `|u_z| < 0.1` (bands of equal width in `|u_z|`).

use super::block_means::{BlockSummaries, mean_and_error};
use super::orientation::{BINS, OrientationDistribution};
use super::run_analysis::{MARKDOWN_HEADER, RunAnalysis, RunSummary, SUMMARY_HEADER};
use super::{AnalysisError, angular_momentum_map, occupancy, orientation, orientation_map, time_series, velocity_profile, write_text};
use std::path::{Path, PathBuf};

/// The outcome of checking one finding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The numbers agree with the paper.
    Holds,
    /// The numbers disagree with the paper.
    DoesNotHold,
    /// The difference lies within twice its combined standard error between blocks.
    WithinScatter,
    /// The finding could not be checked, and why (missing cases, no data).
    NotTested(String),
}

/// One of the paper's findings, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// What the paper says, e.g. "Zastawny lift raises v_z in the middle of the bed".
    pub claim: String,
    /// The numbers compared, e.g. "mid-bed ⟨|v_z|⟩ L_Zast 0.21 > Drag 0.15 m/s".
    pub comparison: String,
    /// The outcome.
    pub verdict: Verdict,
}

impl Finding {
    /// One line: `claim: comparison: holds` (or `does not hold`, or `not tested: why`).
    pub fn line(&self) -> String {
        let verdict = match &self.verdict {
            Verdict::Holds => "holds".to_string(),
            Verdict::DoesNotHold => "does not hold".to_string(),
            Verdict::WithinScatter => "within scatter".to_string(),
            Verdict::NotTested(why) => format!("not tested: {why}"),
        };
        if self.comparison.is_empty() {
            format!("{}: {verdict}", self.claim)
        } else {
            format!("{}: {}: {verdict}", self.claim, self.comparison)
        }
    }
}

/// The cases of a study with their analyses.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyAnalysis {
    cases: Vec<(String, RunAnalysis)>,
    /// Each case's summary, made once (the bubbling period's transform is not free).
    summaries: Vec<RunSummary>,
    /// Each case's block summaries, when the findings are judged against their scatter.
    blocks: Option<Vec<BlockSummaries>>,
}

/// Which part of `f_p` holds its peak.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Peak {
    /// `|u_z| ≥ 0.9`: along the flow.
    Along,
    /// `|u_z| ≤ 0.1`: across the flow.
    Across,
}

impl StudyAnalysis {
    /// The study of `cases` (`(name, analysis)`, in the order of the legends); refused when
    /// there are none, when two share a name, or when their grids differ (the maps share axes).
    pub fn new(cases: Vec<(String, RunAnalysis)>) -> Result<Self, AnalysisError> {
        let Some((first, analysis)) = cases.first() else {
            return Err(AnalysisError::Grid("a study needs at least one case".into()));
        };
        let grid = analysis.grid();
        for (k, (name, a)) in cases.iter().enumerate() {
            if a.grid() != grid {
                return Err(AnalysisError::Grid(format!(
                    "case {name} has cells of {} m, {:?}, but {first} has {} m, {:?}: the cases must share the grid",
                    a.grid().cell_size,
                    a.grid().dims,
                    grid.cell_size,
                    grid.dims
                )));
            }
            if cases[..k].iter().any(|(other, _)| other == name) {
                return Err(AnalysisError::Grid(format!("two cases are named {name}")));
            }
        }
        let summaries = cases.iter().map(|(_, a)| a.summary()).collect();
        Ok(Self {
            cases,
            summaries,
            blocks: None,
        })
    }

    /// The study with each case's block summaries (in the order of the cases, each of at least
    /// two blocks), to judge the findings against the scatter between blocks.
    pub fn with_blocks(mut self, blocks: Vec<BlockSummaries>) -> Result<Self, AnalysisError> {
        if blocks.len() != self.cases.len() {
            return Err(AnalysisError::Grid(format!(
                "{} block summaries for {} cases",
                blocks.len(),
                self.cases.len()
            )));
        }
        if let Some(((name, _), b)) = self.cases.iter().zip(&blocks).find(|(_, b)| b.blocks.len() < 2) {
            return Err(AnalysisError::Grid(format!(
                "case {name} has {} block(s): the scatter needs at least two",
                b.blocks.len()
            )));
        }
        self.blocks = Some(blocks);
        Ok(self)
    }

    /// The mean over the blocks of `value` of case `name`, its standard error and the number of
    /// blocks, when the study has blocks.
    fn block_mean(&self, name: &str, value: &impl Fn(&RunSummary) -> f64) -> Option<(f64, f64, usize)> {
        let k = self.cases.iter().position(|(n, _)| n == name)?;
        let blocks = &self.blocks.as_ref()?[k].blocks;
        let values: Vec<f64> = blocks.iter().map(|b| value(&b.2)).collect();
        let (mean, error) = mean_and_error(&values);
        Some((mean, error, values.len()))
    }

    /// The analysis of the case `name`.
    fn case(&self, name: &str) -> Option<&RunAnalysis> {
        self.cases.iter().find(|(n, _)| n == name).map(|(_, a)| a)
    }

    /// The summary of the case `name`.
    fn summary(&self, name: &str) -> Option<&RunSummary> {
        self.cases.iter().position(|(n, _)| n == name).map(|k| &self.summaries[k])
    }

    /// `value` of the cases `names`, or the finding "not tested" naming the missing cases, or the
    /// cases without data.
    fn values<const N: usize>(&self, names: [&str; N], value: impl Fn(&RunSummary) -> f64) -> Result<[f64; N], String> {
        let missing: Vec<&str> = names.iter().copied().filter(|n| self.case(n).is_none()).collect();
        if !missing.is_empty() {
            let cases = if missing.len() == 1 { "case" } else { "cases" };
            return Err(format!("needs {cases} {}", missing.join(", ")));
        }
        let values = names.map(|n| self.summary(n).map_or(f64::NAN, &value));
        let empty: Vec<&str> = names.iter().zip(&values).filter(|(_, v)| !v.is_finite()).map(|(n, _)| *n).collect();
        if !empty.is_empty() {
            return Err(format!("no data in {}", empty.join(", ")));
        }
        Ok(values)
    }

    /// The finding `claim` that `a > b` for the quantity `what` (unit `unit`) of the summaries,
    /// or of the block means against their scatter when the study has blocks.
    fn greater(&self, claim: &str, what: &str, unit: &str, [a, b]: [&str; 2], value: impl Fn(&RunSummary) -> f64) -> Finding {
        if let Err(why) = self.values([a, b], &value) {
            return not_tested(claim, why);
        }
        if let (Some((ma, ea, n)), Some((mb, eb, _))) = (self.block_mean(a, &value), self.block_mean(b, &value)) {
            let (difference, error) = (ma - mb, ea.hypot(eb));
            return Finding {
                claim: claim.into(),
                comparison: format!(
                    "{what} {a} {} ± {} > {b} {} ± {} {unit}; difference {} ± {} ({n} blocks)",
                    number(ma),
                    number(ea),
                    number(mb),
                    number(eb),
                    number(difference),
                    number(error)
                ),
                verdict: against_scatter(difference, error),
            };
        }
        match self.values([a, b], value) {
            Err(why) => not_tested(claim, why),
            Ok([va, vb]) => Finding {
                claim: claim.into(),
                comparison: format!("{what} {a} {} > {b} {} {unit}", number(va), number(vb)),
                verdict: verdict(va > vb),
            },
        }
    }

    /// The finding `claim` that the torque case `torque` changes the mid-bed `⟨|v_z|⟩` of `Drag`
    /// by less than the lift case `lift` does.
    fn torque_leaves_speed(&self, claim: &str, torque: &str, lift: &str) -> Finding {
        let speed = |s: &RunSummary| s.mid_bed_speed;
        if let (Ok(_), Some((md, ed, n)), Some((mt, et, _)), Some((ml, el, _))) = (
            self.values(["Drag", torque, lift], speed),
            self.block_mean("Drag", &speed),
            self.block_mean(torque, &speed),
            self.block_mean(lift, &speed),
        ) {
            let margin = (ml - md).abs() - (mt - md).abs();
            return Finding {
                claim: claim.into(),
                comparison: format!(
                    "mid-bed ⟨|v_z|⟩ change from Drag: |{torque} − Drag| = {} < |{lift} − Drag| = {} m/s; margin {} ± {} ({n} blocks)",
                    number((mt - md).abs()),
                    number((ml - md).abs()),
                    number(margin),
                    number((ed * ed + et * et + el * el).sqrt())
                ),
                verdict: against_scatter(margin, (ed * ed + et * et + el * el).sqrt()),
            };
        }
        match self.values(["Drag", torque, lift], speed) {
            Err(why) => not_tested(claim, why),
            Ok([drag, t, l]) => Finding {
                claim: claim.into(),
                comparison: format!(
                    "mid-bed ⟨|v_z|⟩ change from Drag {}: |{torque} − Drag| = {} < |{lift} − Drag| = {} m/s",
                    number(drag),
                    number((t - drag).abs()),
                    number((l - drag).abs())
                ),
                verdict: verdict((t - drag).abs() < (l - drag).abs()),
            },
        }
    }

    /// The finding `claim` that the peak of `f_p` of `case` lies in `peak`.
    fn orientation_peak(&self, claim: &str, case: &str, peak: Peak) -> Finding {
        let Some(a) = self.case(case) else {
            return not_tested(claim, format!("needs case {case}"));
        };
        let d = a.orientation();
        if d.particles() == 0 {
            return not_tested(claim, format!("no data in {case}"));
        }
        let f = d.density();
        let best = (0..BINS).fold(0, |best, b| if f[b] > f[best] { b } else { best });
        let lo = OrientationDistribution::bin_start(best);
        let (hi, centre_bin) = (OrientationDistribution::bin_start(best + 1), BINS / 2);
        let held = match peak {
            Peak::Along => !(2..BINS - 2).contains(&best),
            Peak::Across => (centre_bin - 2..centre_bin + 2).contains(&best),
        };
        let (along, across) = (|s: &RunSummary| s.fraction_along, |s: &RunSummary| s.fraction_across);
        if let (Some((ma, ea, n)), Some((mc, ec, _))) = (self.block_mean(case, &along), self.block_mean(case, &across)) {
            let wanted = match peak {
                Peak::Along => ma - mc,
                Peak::Across => mc - ma,
            };
            return Finding {
                claim: claim.into(),
                comparison: format!(
                    "{case}: share with |u_z| > 0.9 {} ± {}, with |u_z| < 0.1 {} ± {} ({n} blocks); largest f_p {} in {} ≤ u_z < {}",
                    number(ma),
                    number(ea),
                    number(mc),
                    number(ec),
                    number(f[best]),
                    number(lo),
                    number(hi)
                ),
                verdict: against_scatter(wanted, ea.hypot(ec)),
            };
        }
        Finding {
            claim: claim.into(),
            comparison: format!(
                "{case}: largest f_p {} in {} ≤ u_z < {} (and its mirror); f_p at u_z = ±1: {}, at u_z = 0: {}",
                number(f[best]),
                number(lo),
                number(hi),
                number(f[BINS - 1]),
                number(f[centre_bin])
            ),
            verdict: verdict(held),
        }
    }

    /// The part `f` of every case's analysis, with the case's name.
    fn each<'a, T>(&'a self, f: fn(&'a RunAnalysis) -> &'a T) -> Vec<(&'a str, &'a T)> {
        self.cases.iter().map(|(n, a)| (n.as_str(), f(a))).collect()
    }

    /// The paper's 16 findings (SPEC §7) and 4 on the orientation shares, checked from the
    /// summaries, or from the block means against their scatter when the study has blocks.
    pub fn findings(&self) -> Vec<Finding> {
        let speed = |s: &RunSummary| s.mid_bed_speed;
        let spin = |s: &RunSummary| s.mean_angular_momentum;
        let (v, l) = ("mid-bed ⟨|v_z|⟩", "⟨|I ω|⟩");
        let (along, across) = (|s: &RunSummary| s.fraction_along, |s: &RunSummary| s.fraction_across);
        let (along_text, across_text) = ("share with |u_z| > 0.9", "share with |u_z| < 0.1");
        vec![
            self.greater(
                "Zastawny lift raises v_z in the middle of the bed",
                v,
                "m/s",
                ["L_Zast", "Drag"],
                speed,
            ),
            self.greater(
                "Sanjeevi lift raises v_z in the middle of the bed",
                v,
                "m/s",
                ["L_Sanj", "Drag"],
                speed,
            ),
            self.greater(
                "Zastawny lift raises it more than Sanjeevi lift",
                v,
                "m/s",
                ["L_Zast", "L_Sanj"],
                speed,
            ),
            self.torque_leaves_speed(
                "Zastawny torque leaves v_z alone (changes it less than Zastawny lift)",
                "T_Zast",
                "L_Zast",
            ),
            self.torque_leaves_speed(
                "Sanjeevi torque leaves v_z alone (changes it less than Sanjeevi lift)",
                "T_Sanj",
                "L_Sanj",
            ),
            self.orientation_peak(
                "With drag only the rods lie along the flow (f_p peaks at u_z = ±1)",
                "Drag",
                Peak::Along,
            ),
            self.orientation_peak(
                "Zastawny torque turns the rods across the flow (f_p peaks at u_z = 0)",
                "T_Zast",
                Peak::Across,
            ),
            self.orientation_peak(
                "Sanjeevi torque turns the rods across the flow (f_p peaks at u_z = 0)",
                "T_Sanj",
                Peak::Across,
            ),
            self.orientation_peak(
                "With Zastawny lift and torque the rods lie across the flow",
                "All_Zast",
                Peak::Across,
            ),
            self.orientation_peak(
                "With Sanjeevi lift and torque the rods lie across the flow",
                "All_Sanj",
                Peak::Across,
            ),
            // The shift the paper describes ("from along the flow to across it"), as the change
            // of each share from Drag, which shows where f_p's largest bin stays at ±1.
            self.greater(
                "Zastawny torque lowers the share along the flow",
                along_text,
                "",
                ["Drag", "T_Zast"],
                along,
            ),
            self.greater(
                "Zastawny torque raises the share across the flow",
                across_text,
                "",
                ["T_Zast", "Drag"],
                across,
            ),
            self.greater(
                "Sanjeevi torque lowers the share along the flow",
                along_text,
                "",
                ["Drag", "T_Sanj"],
                along,
            ),
            self.greater(
                "Sanjeevi torque raises the share across the flow",
                across_text,
                "",
                ["T_Sanj", "Drag"],
                across,
            ),
            self.greater("Zastawny lift raises the angular momentum", l, "kg m²/s", ["L_Zast", "Drag"], spin),
            self.greater("Sanjeevi lift raises the angular momentum", l, "kg m²/s", ["L_Sanj", "Drag"], spin),
            self.greater("Zastawny torque damps the angular momentum", l, "kg m²/s", ["Drag", "T_Zast"], spin),
            self.greater("Sanjeevi torque damps the angular momentum", l, "kg m²/s", ["Drag", "T_Sanj"], spin),
            self.greater("Zastawny torque damps it with lift too", l, "kg m²/s", ["L_Zast", "All_Zast"], spin),
            self.greater("Sanjeevi torque damps it with lift too", l, "kg m²/s", ["L_Sanj", "All_Sanj"], spin),
        ]
    }

    /// The summary as Markdown: the table, the findings, the definitions and each case's notes.
    pub fn markdown(&self) -> String {
        let mut out = String::from("# Study summary\n\n");
        out += MARKDOWN_HEADER;
        for ((name, _), summary) in self.cases.iter().zip(&self.summaries) {
            out += &summary.markdown_row(name);
        }
        out += "\nMid-bed ⟨|v_z|⟩: mean |v_z| of the particles between 1/3 and 2/3 of each sample's bed height \
(99th percentile of the centres' heights). ⟨|I ω|⟩: mean over all particle-visits. Bubbling period: dominant \
frequency of the pressure drop's discrete Fourier transform, ± half its resolution. Bed cycle: the same of the bed \
height, the cycle of the paper's Fig. 4.\n\n## Findings of the paper\n\n";
        if let Some(first) = self.blocks.as_ref().and_then(|b| b.first()).and_then(|b| b.blocks.first()) {
            out += &format!(
                "Judged against the scatter between blocks of {} s (each case's `analysis/blocks.md`): a claim a > b holds when the block means differ by more than twice their combined standard error, does not hold when they differ the other way by as much, and is within the scatter otherwise; an orientation claim compares the shares of rods with |u_z| > 0.9 and |u_z| < 0.1.\n\n",
                // The blocks' length to a nanosecond, as written in the study.
                ((first.1 - first.0) * 1e9).round() / 1e9
            );
        }
        for f in self.findings() {
            out += &format!("- {}\n", f.line());
        }
        let notes: Vec<String> = self
            .cases
            .iter()
            .flat_map(|(name, a)| a.notes().into_iter().map(move |n| format!("- {name}: {n}\n")))
            .collect();
        if !notes.is_empty() {
            out += "\n## Notes\n\n";
            out += &notes.concat();
        }
        out
    }

    /// Write the overlays, map panels and summary (`summary.csv`, `summary.md`) into `dir` (made
    /// if missing), each file atomically; returns the files written. Each case's own files are
    /// [`RunAnalysis::write`]'s.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, AnalysisError> {
        std::fs::create_dir_all(dir).map_err(|source| AnalysisError::Io {
            file: dir.to_owned(),
            source,
        })?;
        let window = self.cases[0].1.window_text();
        let mut files = Vec::new();
        let csv: String = self.cases.iter().zip(&self.summaries).map(|((n, _), s)| s.csv_row(n)).collect();
        for (stem, body) in [("summary.csv", format!("{SUMMARY_HEADER}\n{csv}")), ("summary.md", self.markdown())] {
            let file = dir.join(stem);
            write_text(&file, &body)?;
            files.push(file);
        }
        let mut lines = vec![
            (
                "occupancy".to_string(),
                occupancy::figure(&self.each(RunAnalysis::occupancy), &window),
            ),
            (
                "orientation_distribution".to_string(),
                orientation::figure(&self.each(RunAnalysis::orientation), &window),
            ),
        ];
        for (z, figure) in velocity_profile::study_figures(&self.each(RunAnalysis::profiles), &window) {
            lines.push((format!("velocity_profile_z_{z:.4}m"), figure));
        }
        for (stem, figure) in time_series::figures(&self.each(RunAnalysis::time_series), &window) {
            lines.push((stem.to_string(), figure));
        }
        for (stem, figure) in lines {
            let file = dir.join(format!("{stem}.png"));
            figure.write_png(&file)?;
            files.push(file);
        }
        let maps = [
            (
                "orientation_maps",
                orientation_map::figure(&self.each(RunAnalysis::orientation_map), &window),
            ),
            (
                "angular_momentum_maps",
                angular_momentum_map::figure(&self.each(RunAnalysis::angular_momentum_map), &window),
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

/// A finding that could not be checked.
fn not_tested(claim: &str, why: String) -> Finding {
    Finding {
        claim: claim.into(),
        comparison: String::new(),
        verdict: Verdict::NotTested(why),
    }
}

/// The verdict on a claimed positive `difference` with standard error `error`: it holds beyond
/// twice the error, does not hold beyond twice the error the other way, and lies within the
/// scatter otherwise.
fn against_scatter(difference: f64, error: f64) -> Verdict {
    if difference > 2.0 * error {
        Verdict::Holds
    } else if difference < -2.0 * error {
        Verdict::DoesNotHold
    } else {
        Verdict::WithinScatter
    }
}

/// [`Verdict::Holds`] when `held`.
fn verdict(held: bool) -> Verdict {
    if held { Verdict::Holds } else { Verdict::DoesNotHold }
}

/// A number for a finding: four significant digits.
fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    if digits > 8 { format!("{x:.3e}") } else { format!("{x:.digits$}") }
}
