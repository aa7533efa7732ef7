//! `spheroflow study FILE --emit slurm DIR`: the study as batch jobs for the Slurm scheduler.
//!
//! DIR receives four files, plain enough to edit by hand:
//! - `bed.sbatch`, one job that makes the shared runs (`study --shared`: the bed, and the warm
//!   start when the study has one);
//! - `cases.sbatch`, one job array with a task per case (`study --case NAME`), each run exactly
//!   as the local study runs it: the same folder, marker and resume rules;
//! - `collect.sbatch`, one job that writes the summary and the analyses (`study --collect`), and
//!   refuses, naming them, when cases are missing or unfinished;
//! - `submit.sh`, which submits the three with their dependencies: the array after the bed job
//!   succeeded, the collection after the array ended however it ended.
//!
//! A task that reaches its time limit is sent SIGTERM two minutes before it (`--signal`): the run
//! writes a checkpoint and stops, and resubmitting the array (or that task, `--array=K`) goes on
//! from there. Finished cases are skipped.

use crate::commands::study::Study;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The jobs' resources.
#[derive(Clone, Debug)]
pub struct SlurmOptions {
    /// Cores of each job (`--cpus-per-task`); each run uses as many threads.
    pub cpus_per_case: usize,
    /// Time limit of each job, in Slurm's form (`minutes`, `HH:MM:SS` or `D-HH:MM:SS`).
    pub time_limit: String,
    /// Partition to submit to (the cluster's default when `None`).
    pub partition: Option<String>,
    /// The spheroflow binary the jobs run.
    pub program: PathBuf,
}

/// Seconds before its time limit that a job is told to stop (SIGTERM), to write its checkpoint.
const STOP_WARNING_SECONDS: u32 = 120;

/// Whether `limit` is a time limit as Slurm reads it: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M` or
/// `D-H:M:S`, every part digits.
fn is_time_limit(limit: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match limit.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, limit),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    days.is_none_or(digits) && parts.iter().all(|p| digits(p)) && (1..=3).contains(&parts.len())
}

/// `text` quoted for bash: in single quotes, each single quote written `'\''`.
fn quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// `path` quoted for bash, refused when it is not UTF-8 (a batch script is text).
fn quoted_path(path: &Path) -> Result<String> {
    let text = path
        .to_str()
        .with_context(|| format!("{} is not UTF-8 text: a batch script cannot name it", path.display()))?;
    Ok(quoted(text))
}

/// The `#SBATCH` lines every job shares, with its name and output file.
fn header(options: &SlurmOptions, name: &str, output: &Path) -> Result<String> {
    let mut text = format!(
        "#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={}\n#SBATCH --time={}\n#SBATCH --signal=B:TERM@{STOP_WARNING_SECONDS}\n#SBATCH --output={}\n",
        options.cpus_per_case,
        options.time_limit,
        output.to_str().context("the log folder is not UTF-8 text")?
    );
    if let Some(partition) = &options.partition {
        text.push_str(&format!("#SBATCH --partition={partition}\n"));
    }
    Ok(text)
}

/// Write the batch scripts of `study` into `dir` (made if needed); the files written.
pub fn emit_slurm(study: &Study, dir: &Path, options: &SlurmOptions) -> Result<Vec<PathBuf>> {
    if options.cpus_per_case == 0 {
        bail!("--cpus-per-case = 0: each job needs at least one core");
    }
    if !is_time_limit(&options.time_limit) {
        bail!(
            "--time-limit `{}` is not a Slurm time limit: write minutes (`90`), `HH:MM:SS` (`24:00:00`) or `D-HH:MM:SS` (`2-00:00:00`)",
            options.time_limit
        );
    }
    if let Some(partition) = options
        .partition
        .as_deref()
        .filter(|p| p.is_empty() || !p.bytes().all(|b| b.is_ascii_alphanumeric() || b"_-.,".contains(&b)))
    {
        bail!("--partition `{partition}` is not a partition name: letters, digits, `_`, `-` and `.`, several separated by `,`");
    }
    let absolute = |p: &Path| std::path::absolute(p).with_context(|| format!("cannot resolve {}", p.display()));
    let (dir, program, file, out) = (
        absolute(dir)?,
        absolute(&options.program)?,
        absolute(&study.file)?,
        absolute(&study.out)?,
    );
    let logs = dir.join("logs");
    // `#SBATCH --output=` takes the path as one word, with `%` starting a pattern (`%j`).
    if logs.to_str().is_none_or(|p| p.contains(|c: char| c.is_whitespace() || c == '%')) {
        bail!(
            "the job folder {} has a space, `%` or non-UTF-8 text in its path, which an `#SBATCH --output` line cannot name: choose another",
            dir.display()
        );
    }
    std::fs::create_dir_all(&logs).with_context(|| format!("cannot create {}", logs.display()))?;
    let stem = study.file.file_stem().and_then(|s| s.to_str()).unwrap_or("study");
    let name: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let study_command = format!(
        "{} study {} --out {}",
        quoted_path(&program)?,
        quoted_path(&file)?,
        quoted_path(&out)?
    );
    let threads = options.cpus_per_case;
    let banner = |what: &str| {
        format!(
            "#!/bin/bash\n# {what} of the study {} (written by `spheroflow study --emit slurm`).\n",
            file.display()
        )
    };

    let bed = format!(
        "{}{}\n# The bed, and the shared warm-start run when the study has one; finished runs are skipped.\nexec {study_command} --shared --threads {threads}\n",
        banner("The shared runs"),
        header(options, &format!("{name}-bed"), &logs.join("bed-%j.out"))?
    );
    let case_names: Vec<String> = study.cases.iter().map(|c| quoted(&c.name)).collect();
    let cases = format!(
        "{}{}#SBATCH --array=0-{}\n\n# One case per task, in the order of the study file. A case that finished is skipped; one\n# that was stopped goes on from its checkpoint.\ncases=({})\nexec {study_command} --case \"${{cases[$SLURM_ARRAY_TASK_ID]}}\" --threads {threads}\n",
        banner("The cases"),
        header(options, &format!("{name}-cases"), &logs.join("case-%a-%A.out"))?,
        study.cases.len() - 1,
        case_names.join(" ")
    );
    let collect = format!(
        "{}{}\n# The summary and the analyses of the finished cases; refused, naming them, when some are\n# missing or unfinished.\nexec {study_command} --collect\n",
        banner("The collection"),
        header(
            &SlurmOptions {
                cpus_per_case: 1,
                ..options.clone()
            },
            &format!("{name}-collect"),
            &logs.join("collect-%j.out")
        )?
    );
    let submit = format!(
        "{}set -euo pipefail\ncd \"$(dirname \"$0\")\"\n# --parsable prints JOBID or JOBID;CLUSTER: the dependencies take the JOBID.\nbed=$(sbatch --parsable bed.sbatch)\ncases=$(sbatch --parsable --dependency=afterok:\"${{bed%%;*}}\" cases.sbatch)\ncollect=$(sbatch --parsable --dependency=afterany:\"${{cases%%;*}}\" collect.sbatch)\necho \"bed job ${{bed%%;*}}, case array ${{cases%%;*}}, collection ${{collect%%;*}}\"\n",
        banner("Submit the jobs")
    );
    let mut written = Vec::new();
    for (file_name, text) in [
        ("bed.sbatch", bed),
        ("cases.sbatch", cases),
        ("collect.sbatch", collect),
        ("submit.sh", submit),
    ] {
        let path = dir.join(file_name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
                .with_context(|| format!("cannot make {} executable", path.display()))?;
        }
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Slurm's forms of a time limit (sbatch(1), `--time`) are taken, and others refused.
    #[test]
    fn time_limits_in_slurms_forms() {
        for ok in ["90", "30:00", "24:00:00", "2-00", "2-12:00", "2-12:00:00"] {
            assert!(is_time_limit(ok), "{ok}");
        }
        for bad in ["", "1h", "24:00:00:00", "-1", "2-", ":30", "1.5"] {
            assert!(!is_time_limit(bad), "{bad}");
        }
    }

    /// A quoted text reads back as itself in bash, single quotes included.
    #[test]
    fn quoting_survives_bash() {
        let text = "case 'A' $HOME \"x\"";
        let out = std::process::Command::new("bash")
            .arg("-c")
            .arg(format!("printf %s {}", quoted(text)))
            .output()
            .expect("bash runs");
        assert_eq!(String::from_utf8_lossy(&out.stdout), text);
    }
}
