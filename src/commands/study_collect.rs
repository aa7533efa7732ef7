//! `spheroflow study FILE --collect`: the summary and the analyses of a study whose runs were made
//! by separate invocations (the jobs of a cluster, [`crate::commands::slurm`]), from its finished
//! folders, exactly as the study writes them after running its cases itself.
//!
//! Every run must have finished from the study's scenarios, and every case from the state the study
//! starts its cases from (the bed's, or with a warm start the shared run's). Otherwise nothing is
//! written and the message names each run that is missing, unfinished or made from something else.

use crate::commands::study::{
    BED_FOLDER, Outcome, PreparedCase, Status, Study, StudyError, StudyReport, status, write_study_analysis, write_summary,
};
use crate::run::warm_start::WARM_START_FOLDER;
use anyhow::Result;
use std::path::Path;

/// The run in `folder` (called `name`) as collected, or what keeps it from being collected.
fn collected(name: &str, folder: &Path, status: Status) -> Result<Outcome, String> {
    match status {
        Status::Done(marker) => Ok(Outcome::Skipped(marker)),
        Status::Pending if !folder.exists() => Err(format!("{name} was not run ({} is missing)", folder.display())),
        Status::Pending => Err(format!("{name} has not finished ({} has no done.ron)", folder.display())),
        Status::Extended(_) => Err(format!("{name} finished an earlier end_time: run it on to the study's")),
        Status::Changed => Err(format!("{name} was made from another scenario than the study's now")),
    }
}

/// Write the study's `summary.*` and its analyses from its finished folders; refuses, naming the
/// runs, when some are missing, unfinished, from other scenarios or from another start.
pub fn collect_study(study: &Study) -> Result<StudyReport> {
    let bed_folder = study.out.join(BED_FOLDER);
    let bed = collected(
        BED_FOLDER,
        &bed_folder,
        status(&bed_folder, study.bed_hash, true, &study.bed.scenario),
    );
    let warm_folder = study.out.join(WARM_START_FOLDER);
    let warm_start = study.warm_start.as_ref().map(|shared| {
        collected(
            WARM_START_FOLDER,
            &warm_folder,
            status(&warm_folder, shared.run.hash, true, &shared.run.scenario),
        )
    });
    let start_state = match (&warm_start, &bed) {
        (Some(Ok(Outcome::Skipped(m))), _) | (None, Ok(Outcome::Skipped(m))) => Some(m.state_hash),
        _ => None,
    };
    let cases: Vec<Result<(String, Outcome), String>> = study
        .cases
        .iter()
        .map(|case: &PreparedCase| {
            let folder = study.case_folder(&case.name);
            match collected(&case.name, &folder, status(&folder, case.hash, false, &case.scenario))? {
                Outcome::Skipped(m) if start_state.is_some_and(|start| m.bed_state_hash != Some(start)) => Err(format!(
                    "{} was run from another start than the one in the study's folder now",
                    case.name
                )),
                outcome => Ok((case.name.clone(), outcome)),
            }
        })
        .collect();
    let problems: Vec<String> = bed
        .as_ref()
        .err()
        .into_iter()
        .chain(warm_start.as_ref().and_then(|w| w.as_ref().err()))
        .chain(cases.iter().filter_map(|c| c.as_ref().err()))
        .cloned()
        .collect();
    match (bed, warm_start.transpose(), cases.into_iter().collect::<Result<Vec<_>, _>>()) {
        (Ok(bed), Ok(warm_start), Ok(cases)) => {
            let summary = write_summary(study, &bed, warm_start.as_ref(), &cases)?;
            let analysis = write_study_analysis(study, &cases)?;
            Ok(StudyReport {
                bed,
                warm_start,
                cases,
                summary: Some(summary),
                analysis,
            })
        }
        _ => Err(StudyError::Study {
            file: study.file.clone(),
            message: format!("cannot collect {}: {}", study.out.display(), problems.join("; ")),
        }
        .into()),
    }
}
