//! PBS Professional (and OpenPBS): one batch script for both steps, submitted as array jobs
//! — `qsub -J 0-(n-1) -v SUNSHAFT_STEP=render,SUNSHAFT_OFFSET=… job.pbs`, and when the frames
//! are rendered in bands the merge array with `-W depend=afterok:RENDER…`. A task's number in
//! its step is SUNSHAFT_OFFSET + `$PBS_ARRAY_INDEX` (Torque's `$PBS_ARRAYID` is read too, for
//! a Torque script submitted with `-t`). A single task is submitted without `-J`.
//!
//! No PBS server runs here: the script is checked as text (tests/farm_cli.rs).

use super::{Array, Job, quote};
use crate::Result;
use std::fmt::Write as _;

/// PBS Professional's default `max_array_size`.
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 10000;

/// The batch script of `job`.
pub fn script(job: &Job, max_array: usize, script_name: &str) -> Result<String> {
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&job.header("PBS"));
    s.push_str(&job.submissions("pbs", "qsub", "deletes", max_array, |a, deps| qsub_args(job, a, script_name, deps)));
    writeln!(s, "#PBS -N {}", job.name).unwrap();
    let r = &job.resources;
    let mut select = format!("select=1:ncpus={}", r.cpus.unwrap_or(1));
    if let Some(m) = r.mem {
        write!(select, ":mem={}mb", m.0).unwrap();
    }
    writeln!(s, "#PBS -l {select}").unwrap();
    if let Some(t) = r.time {
        writeln!(s, "#PBS -l walltime={}", t.hms()).unwrap();
    }
    if let Some(q) = &r.partition {
        writeln!(s, "#PBS -q {q}").unwrap();
    }
    // Output and errors in one file; a task may run again (it resumes).
    s.push_str("#PBS -j oe\n#PBS -r y\n");
    s.push_str("set -euo pipefail\n");
    writeln!(s, "cd {}", quote(&job.workdir.to_string_lossy())).unwrap();
    s.push('\n');
    s.push_str("# The step (render or merge) and the array's first task, as submitted above.\n");
    s.push_str("step=${SUNSHAFT_STEP:?submit with -v SUNSHAFT_STEP=render|merge,SUNSHAFT_OFFSET=N}\n");
    s.push_str("offset=${SUNSHAFT_OFFSET:-0}\n");
    s.push_str("task=$(( offset + ${PBS_ARRAY_INDEX:-${PBS_ARRAYID:-0}} ))\n");
    s.push_str(&job.bash_task(&format!("${{NCPUS:-{}}}", r.cpus.unwrap_or(1))));
    Ok(s)
}

/// The arguments of `qsub` for one array (`deps`: the ids of the render arrays a merge
/// array waits for, as qsub printed them, e.g. `123[].server`).
pub fn qsub_args(job: &Job, array: &Array, script: &str, deps: &[String]) -> Vec<String> {
    let mut args = Vec::new();
    // The job's attributes, in one -W.
    let mut attributes = Vec::new();
    if array.count > 1 {
        args.push("-J".to_string());
        args.push(format!("0-{}", array.count - 1));
        if let Some(k) = job.resources.max_running {
            attributes.push(format!("max_run_subjobs={k}"));
        }
    }
    if !deps.is_empty() {
        attributes.push(format!("depend=afterok:{}", deps.join(":")));
    }
    if !attributes.is_empty() {
        args.push("-W".to_string());
        args.push(attributes.join(","));
    }
    args.push("-v".to_string());
    args.push(format!("SUNSHAFT_STEP={},SUNSHAFT_OFFSET={}", array.step.name(), array.offset));
    args.push(script.to_string());
    args
}
