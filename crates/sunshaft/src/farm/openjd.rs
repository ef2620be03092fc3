//! Open Job Description (the open job format of AWS Deadline Cloud and others): a job
//! template, schema `jobtemplate-2023-09`, with the shot file, the frames and the renderer as
//! job parameters; a `Render` step (a task per frame, per chunk of frames with the
//! `TASK_CHUNKING` extension, or per frame × band) and, when the frames are rendered in
//! bands, a `Merge` step that depends on it (a task per frame). Each task runs `sunshaft`
//! directly (no shell), so a path is one argument whatever it holds.
//!
//! The YAML is written by hand: the template is a fixed shape with a few values, every
//! string written as a double-quoted scalar (JSON's escapes, which YAML reads the same), and
//! the well-known YAML crate is no longer maintained.
//!
//! Frame ranges are OpenJD range expressions (`1-24`, `1-24:2`, `1,5,10-20`); sunshaft reads
//! them as well as its own `1-24x2`. A task's frame reaches sunshaft as `--frames=F` (one
//! argument, so a negative frame is not read as an option); a chunk as `--frames=A-B`.
//! OpenJD runs a task in a session folder of its own, so a shot's outputs are named by its
//! `shot.output`, relative to the scene file, never by the current folder.

use super::Job;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The job template of `job`, in chunks of `chunk` frames (1: a task per frame), to be
/// written into the folder `template_dir` (absolute: OpenJD takes a default path relative to
/// the template's folder).
pub fn template(job: &Job, chunk: usize, template_dir: &Path) -> Result<String> {
    if chunk == 0 || (chunk > 1 && job.tiles > 1) {
        return Err(Error::Invalid(
            "openjd: chunks of frames are for whole frames (--tiles 1), of one frame or more".into(),
        ));
    }
    let q = |t: &str| quoted(t);
    let scene = job.scene.to_string_lossy();
    let sunshaft = job.sunshaft.to_string_lossy();
    let frames = range_expression(job);
    let mut s = String::new();
    writeln!(s, "# sunshaft: Open Job Description job for shot {} (scene {}).", job.name, scene).unwrap();
    writeln!(s, "# Check: openjd check THIS.yaml; run here: openjd run THIS.yaml (every step, in order).").unwrap();
    writeln!(s, "# A task is `sunshaft render` of its frame; the renderer skips a frame whose files read back")
        .unwrap();
    writeln!(s, "# whole, so a task that runs again only renders what is missing.").unwrap();
    writeln!(s, "specificationVersion: jobtemplate-2023-09").unwrap();
    if chunk > 1 {
        writeln!(s, "extensions:\n- TASK_CHUNKING").unwrap();
    }
    // (The frames stay out of the name: OpenJD limits a job's name to 128 characters.)
    writeln!(s, "name: {}", q(&job.name)).unwrap();
    let what = if job.tiles > 1 {
        format!("each frame in {} bands, then a merge of each frame", job.tiles)
    } else if chunk > 1 {
        format!("in tasks of {chunk} frames")
    } else {
        "a task per frame".to_string()
    };
    writeln!(s, "description: {}", q(&format!("sunshaft renders the shot {} ({what}).", job.name))).unwrap();
    writeln!(s, "parameterDefinitions:").unwrap();
    writeln!(s, "- name: Shot\n  type: PATH\n  objectType: FILE\n  dataFlow: IN").unwrap();
    // OpenJD takes a default path only inside the template's folder; elsewhere the shot is a
    // parameter to give (`openjd run job.yaml -p Shot=/path/shot.toml`).
    if let Ok(inside) = job.scene.strip_prefix(template_dir) {
        writeln!(s, "  default: {}", q(&inside.to_string_lossy())).unwrap();
    }
    writeln!(s, "  description: \"The shot's scene file; its outputs are named by shot.output, relative to it.\"")
        .unwrap();
    writeln!(s, "- name: Frames\n  type: STRING\n  minLength: 1").unwrap();
    writeln!(s, "  default: {}", q(&frames)).unwrap();
    writeln!(s, "  description: \"The frames, as a range expression: 7, 1-24, 1-24:2 (every second), 1,5,10-20.\"")
        .unwrap();
    writeln!(s, "- name: Sunshaft\n  type: STRING\n  minLength: 1").unwrap();
    writeln!(s, "  default: {}", q(&sunshaft)).unwrap();
    writeln!(s, "  description: \"The sunshaft executable as the farm's workers reach it (absolute, or on PATH).\"")
        .unwrap();
    if chunk > 1 {
        writeln!(s, "- name: ChunkSize\n  type: INT\n  minValue: 1\n  default: {chunk}").unwrap();
        writeln!(s, "  description: \"Frames per render task.\"").unwrap();
    }
    writeln!(s, "steps:").unwrap();
    writeln!(s, "- name: Render").unwrap();
    let render_what = if job.tiles > 1 {
        format!("A task per frame and band: writes NAME.tileIof{}.exr beside the frame's file.", job.tiles)
    } else {
        "A task per frame (or chunk of frames): writes each frame's files.".to_string()
    };
    writeln!(s, "  description: {}", q(&render_what)).unwrap();
    writeln!(s, "  parameterSpace:\n    taskParameterDefinitions:\n    - name: Frame").unwrap();
    if chunk > 1 {
        writeln!(s, "      type: CHUNK[INT]\n      range: \"{{{{Param.Frames}}}}\"").unwrap();
        writeln!(
            s,
            "      chunks:\n        defaultTaskCount: \"{{{{Param.ChunkSize}}}}\"\n        rangeConstraint: CONTIGUOUS"
        )
        .unwrap();
    } else {
        writeln!(s, "      type: INT\n      range: \"{{{{Param.Frames}}}}\"").unwrap();
    }
    if job.tiles > 1 {
        writeln!(s, "    - name: Tile\n      type: INT\n      range: \"1-{}\"", job.tiles).unwrap();
        writeln!(s, "    combination: \"Frame * Tile\"").unwrap();
    }
    let mut args = vec!["render".to_string(), "{{Param.Shot}}".to_string()];
    args.extend(set_args(job));
    args.push("--frames={{Task.Param.Frame}}".to_string());
    if job.tiles > 1 {
        args.push(format!("--tile={{{{Task.Param.Tile}}}}/{}", job.tiles));
    }
    action(&mut s, &args);
    if job.tiles > 1 {
        writeln!(s, "- name: Merge").unwrap();
        writeln!(s, "  description: \"A task per frame: joins its bands into the frame's file.\"").unwrap();
        writeln!(s, "  dependencies:\n  - dependsOn: Render").unwrap();
        writeln!(s, "  parameterSpace:\n    taskParameterDefinitions:\n    - name: Frame").unwrap();
        writeln!(s, "      type: INT\n      range: \"{{{{Param.Frames}}}}\"").unwrap();
        let mut args = vec!["merge".to_string(), "--shot".to_string(), "{{Param.Shot}}".to_string()];
        args.extend(set_args(job));
        args.push("--frames={{Task.Param.Frame}}".to_string());
        args.push(format!("--tiles={}", job.tiles));
        action(&mut s, &args);
    }
    Ok(s)
}

fn set_args(job: &Job) -> Vec<String> {
    job.sets.iter().flat_map(|kv| ["--set".to_string(), kv.clone()]).collect()
}

/// A step's script: the renderer with `args`.
fn action(s: &mut String, args: &[String]) {
    writeln!(s, "  script:\n    actions:\n      onRun:\n        command: \"{{{{Param.Sunshaft}}}}\"\n        args:")
        .unwrap();
    for a in args {
        writeln!(s, "        - {}", quoted(a)).unwrap();
    }
}

/// The job's frames as an OpenJD range expression: `A-B`, `A-B:S` or a list of runs.
pub fn range_expression(job: &Job) -> String {
    let f = job.frames.as_slice();
    match job.arithmetic() {
        Some((first, step)) if step > 1 && f.len() > 2 => format!("{first}-{}:{step}", f[f.len() - 1]),
        _ => job.frames.to_string(),
    }
}

/// `text` as a YAML double-quoted scalar (JSON's escapes).
fn quoted(text: &str) -> String {
    let mut s = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\t' => s.push_str("\\t"),
            c if (c as u32) < 0x20 || c as u32 == 0x7f => write!(s, "\\u{:04x}", c as u32).unwrap(),
            c => s.push(c),
        }
    }
    s.push('"');
    s
}
