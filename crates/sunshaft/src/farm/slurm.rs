//! Slurm: one batch script for both steps, submitted as job arrays —
//! `sbatch --array=0-(n-1) job.sh render OFFSET`, and when the frames are rendered in bands,
//! `sbatch --array=… --dependency=afterok:RENDER… --kill-on-invalid-dep=yes job.sh merge OFFSET`.
//! A task's number in its step is OFFSET + `$SLURM_ARRAY_TASK_ID` (a step longer than the
//! cluster's `MaxArraySize` is several arrays).

use super::{Array, Job};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Slurm's default `MaxArraySize`: array indices run below it.
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// The batch script of `job` (its submissions, for the header's comment, split at
/// `max_array` tasks).
pub fn script(job: &Job, max_array: usize, script_name: &str) -> Result<String> {
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&job.header("Slurm"));
    s.push_str(
        &job.submissions("slurm", "sbatch", "cancels", max_array, |a, deps| sbatch_args(job, a, script_name, deps)),
    );
    let directive = |s: &mut String, key: &str, value: &str| writeln!(s, "#SBATCH --{key}={value}").unwrap();
    directive(&mut s, "job-name", &job.name);
    directive(&mut s, "chdir", &directive_path(&job.workdir, "the working folder")?);
    // The queue's own log of each task (what the script says before sunshaft starts); the
    // renderer's log is per frame, below.
    directive(
        &mut s,
        "output",
        &format!("{}/{}.slurm-%A_%a.out", directive_path(&job.logs, "the log folder")?, job.name),
    );
    directive(&mut s, "open-mode", "append");
    // A task whose node fails or that is preempted goes back in the queue; it resumes.
    s.push_str("#SBATCH --requeue\n");
    let r = &job.resources;
    if let Some(c) = r.cpus {
        directive(&mut s, "cpus-per-task", &c.to_string());
    }
    if let Some(m) = r.mem {
        directive(&mut s, "mem", &format!("{}M", m.0));
    }
    if let Some(t) = r.time {
        directive(&mut s, "time", &t.hms());
    }
    if let Some(p) = &r.partition {
        directive(&mut s, "partition", p);
    }
    s.push_str("set -euo pipefail\n\n");
    s.push_str("# The step (render or merge) and the array's first task, as submitted above.\n");
    s.push_str("step=${1:?usage: sbatch --array=… job.sh render|merge OFFSET}\n");
    s.push_str("offset=${2:-0}\n");
    s.push_str("task=$(( offset + ${SLURM_ARRAY_TASK_ID:-0} ))\n");
    // Without --cpus-per-task Slurm gives a task one CPU: one thread, not every core of the node.
    s.push_str(&job.bash_task("${SLURM_CPUS_PER_TASK:-1}"));
    Ok(s)
}

/// The arguments of `sbatch` for one array (`deps`: the job ids of the render arrays a
/// merge array waits for).
pub fn sbatch_args(job: &Job, array: &Array, script: &str, deps: &[String]) -> Vec<String> {
    let limit = job.resources.max_running.map(|k| format!("%{k}")).unwrap_or_default();
    let mut args = vec!["--parsable".to_string(), format!("--array=0-{}{limit}", array.count - 1)];
    if !deps.is_empty() {
        args.push(format!("--dependency=afterok:{}", deps.join(":")));
        args.push("--kill-on-invalid-dep=yes".to_string());
    }
    args.extend([script.to_string(), array.step.name().to_string(), array.offset.to_string()]);
    args
}

/// The job id that `sbatch --parsable` printed (`ID` or `ID;CLUSTER`).
pub fn parse_job_id(stdout: &str) -> Option<String> {
    let id = stdout.trim().split(';').next()?.trim();
    (!id.is_empty() && id.chars().all(|c| c.is_ascii_digit())).then(|| id.to_string())
}

/// `MaxArraySize` from `scontrol show config` (`MaxArraySize = 2000`).
pub fn parse_max_array_size(config: &str) -> Option<usize> {
    config.lines().find_map(|l| {
        let (key, value) = l.split_once('=')?;
        (key.trim() == "MaxArraySize").then(|| value.trim().parse().ok())?
    })
}

/// A path for an `#SBATCH` line (which takes no quotes): no blanks or quotes in it.
fn directive_path(path: &Path, what: &str) -> Result<String> {
    let text = path.to_string_lossy().into_owned();
    if text.chars().any(|c| c.is_whitespace() || "'\"\\".contains(c)) {
        return Err(Error::Invalid(format!(
            "{what} {text}: an #SBATCH line cannot hold a path with blanks or quotes; use another folder"
        )));
    }
    Ok(text)
}
