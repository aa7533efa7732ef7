//! The report of a validation case: `RESULTS/NAME.md` with the runs, each check's numbers and
//! verdict and its reference's source, and the figures as `RESULTS/NAME/*.png`.

use super::case::ValidationCase;
use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use crate::output::atomic::write_atomic;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Write the report of `case` into `results`; the files written, the markdown first.
pub fn write_report(case: &ValidationCase, runs: &[FinishedRun], outcomes: &[CheckOutcome], results: &Path) -> Result<Vec<PathBuf>> {
    let figures_dir = results.join(&case.name);
    std::fs::create_dir_all(&figures_dir).with_context(|| format!("cannot create {}", figures_dir.display()))?;
    let mut written = Vec::new();
    let mut figure_links = Vec::new();
    for outcome in outcomes {
        for (stem, figure) in &outcome.figures {
            let file = figures_dir.join(format!("{stem}.png"));
            figure.write_png(&file)?;
            figure_links.push(format!("{}/{stem}.png", case.name));
            written.push(file);
        }
    }
    let passed = outcomes.iter().filter(|o| o.pass).count();
    let mut md = String::new();
    let _ = writeln!(md, "# Validation: {}\n", case.spec.title);
    let _ = writeln!(md, "{}\n", case.spec.about.trim());
    let _ = writeln!(
        md,
        "**{passed} of {} checks pass.** Case `{}` (`{}`); made with `spheroflow validate {}`.\n",
        outcomes.len(),
        case.name,
        case.folder.join(super::case::CASE_FILE).display(),
        case.folder.display()
    );
    let _ = writeln!(md, "## Runs\n");
    let _ = writeln!(
        md,
        "| run | steps | simulated (s) | wall of its last part (s) | particle-steps/s | final state hash |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---|");
    for run in runs {
        let m = &run.marker;
        let _ = writeln!(
            md,
            "| {} | {} | {:.4} | {:.1} | {:.3e} | `{:016x}` |",
            run.name, m.steps, m.simulated_seconds, m.wall_seconds, m.throughput, m.state_hash
        );
    }
    let _ = writeln!(md, "\n## Checks\n");
    let _ = writeln!(md, "| check | run | measured | reference | tolerance | result |");
    let _ = writeln!(md, "|---|---|---:|---:|---:|---|");
    for o in outcomes {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            o.quantity,
            o.run,
            o.measured,
            o.reference,
            o.tolerance,
            if o.pass { "pass" } else { "**fail**" }
        );
    }
    let _ = writeln!(md, "\n## Details and sources\n");
    for o in outcomes {
        let _ = writeln!(md, "- **{}** (run {}): {}.", o.quantity, o.run, o.notes.join("; "));
        let _ = writeln!(md, "  Reference: {}", o.source.trim());
    }
    if !figure_links.is_empty() {
        let _ = writeln!(md, "\n## Figures\n");
        for link in &figure_links {
            let _ = writeln!(md, "![{link}]({link})\n");
        }
    }
    let file = results.join(format!("{}.md", case.name));
    write_atomic(&file, md.as_bytes()).with_context(|| format!("cannot write {}", file.display()))?;
    written.insert(0, file);
    Ok(written)
}
