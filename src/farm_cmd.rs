//! `sunshaft farm`: a shot as a job for Slurm, PBS or Open Job Description, and what of a
//! shot is on disk. The job's text comes from the library (`sunshaft::farm`); submitting
//! (`sbatch`, `qsub`) and reporting happen here.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;
use sunshaft::farm::{self, Duration, Job, Memory, Resources, Step, openjd, pbs, slurm};
use sunshaft::scene::file;
use sunshaft::shot::frames::Frames;
use sunshaft::shot::state::State;
use sunshaft::shot::{Shot, ShotOptions, Version};

/// Hand a shot to a render farm, or see what of it is done.
#[derive(clap::Args, Debug)]
pub struct FarmArgs {
    #[command(subcommand)]
    queue: Queue,
}

#[derive(clap::Subcommand, Debug)]
enum Queue {
    /// Write a Slurm batch script (job arrays: a task per frame or per band, then a merge
    /// task per frame); with --submit, submit it with sbatch.
    Slurm(QueueArgs),
    /// Write a PBS Professional batch script (array jobs, `qsub -J`); with --submit, submit
    /// it with qsub.
    Pbs(QueueArgs),
    /// Write an Open Job Description job template (jobtemplate-2023-09): a render step and,
    /// with --tiles, a merge step; run it with `openjd run` or submit it to any OpenJD farm.
    Openjd(OpenJdArgs),
    /// Which frames (and bands) of a shot are complete, missing or partial, read from the
    /// files on disk by the test the renderer's resume uses.
    Status(StatusArgs),
}

/// Which shot: its scene file, frames and overrides.
#[derive(clap::Args, Debug)]
struct Selection {
    /// The shot's scene file (with a [shot] table).
    scene: PathBuf,
    /// The frames (replaces shot.frames), e.g. `1-240`, `1-240x2`, `1,5,10-20`.
    #[arg(long, value_name = "RANGE")]
    frames: Option<String>,
    /// Override a scene key, e.g. `--set camera.width=1920` (repeatable); a job's tasks all
    /// get it, and `farm status` needs the job's own (e.g. `--set shot.version=3`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// What every job needs: the shot and how to split it.
#[derive(clap::Args, Debug)]
struct ShotArgs {
    #[command(flatten)]
    shot: Selection,
    /// Render each frame in N horizontal bands (N tasks a frame, `render --tile I/N`), then
    /// merge each frame in a task of its own.
    #[arg(long, default_value_t = 1, value_name = "N")]
    tiles: usize,
    /// The sunshaft executable as the farm's machines reach it [default: this one].
    #[arg(long, value_name = "PATH")]
    sunshaft: Option<PathBuf>,
    /// The folder of the tasks' logs (one per frame and band) [default: `logs` beside the job
    /// file].
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct QueueArgs {
    #[command(flatten)]
    shot: ShotArgs,
    /// The job script to write.
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// Submit the job after writing it (prints the job ids).
    #[arg(long)]
    submit: bool,
    /// CPU cores per task (the renderer's threads) [default: the queue's].
    #[arg(long, value_name = "C")]
    cpus: Option<u32>,
    /// Memory per task, e.g. 8G, 500M [default: the queue's].
    #[arg(long, value_name = "SIZE")]
    mem: Option<String>,
    /// Wall-clock limit per task, e.g. 02:00:00 or 1-12:00:00 [default: the queue's].
    #[arg(long, value_name = "TIME")]
    time: Option<String>,
    /// The Slurm partition (PBS queue) [default: the queue's].
    #[arg(long, value_name = "NAME")]
    partition: Option<String>,
    /// The most tasks of one array running at once.
    #[arg(long, value_name = "K")]
    max_running: Option<usize>,
    /// Split the tasks into arrays of at most this many [Slurm: the cluster's MaxArraySize
    /// when --submit, else 1001; PBS: 10000].
    #[arg(long, value_name = "N")]
    max_array_size: Option<usize>,
}

#[derive(clap::Args, Debug)]
struct OpenJdArgs {
    #[command(flatten)]
    shot: ShotArgs,
    /// The job template to write (YAML).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// Frames per render task (whole frames only; a band task renders one band of one frame).
    #[arg(long, default_value_t = 1, value_name = "K")]
    chunk: usize,
}

#[derive(clap::Args, Debug)]
struct StatusArgs {
    #[command(flatten)]
    shot: Selection,
    /// The frames were rendered in N bands: report the bands of unfinished frames.
    #[arg(long, default_value_t = 1, value_name = "N")]
    tiles: usize,
}

pub fn run(args: FarmArgs) -> Result<()> {
    match args.queue {
        Queue::Slurm(a) => queue(a, Kind::Slurm),
        Queue::Pbs(a) => queue(a, Kind::Pbs),
        Queue::Openjd(a) => openjd_job(a),
        Queue::Status(a) => status(a),
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Slurm,
    Pbs,
}

/// The shot of `args` (a scene without `[shot]` is refused) and its job.
fn plan(args: &ShotArgs, job_file: &Path, resources: Resources) -> Result<(Shot, Job)> {
    if args.tiles == 0 {
        bail!("--tiles 0: a frame is at least one band (1 = whole frames)");
    }
    let Selection { scene, frames, set } = &args.shot;
    let frames = parse_frames(frames.as_deref())?;
    let desc = file::load_scene(scene, set)?;
    if desc.shot.is_none() {
        bail!(
            "{}: no [shot] table: a farm job renders a shot's frames and names them by its output pattern \
             (add [shot] with frames and output; `sunshaft scene --example` shows one)",
            scene.display()
        );
    }
    let shot = Shot::new(desc, ShotOptions { frames, ..Default::default() })?;
    check_bands(&shot, args.tiles)?;
    if args.tiles > 1 && shot.deep_output(shot.frames.as_slice()[0]).is_some() {
        bail!("--tiles: deep images are not rendered in bands yet; give the deep shot whole frames (--tiles 1)");
    }
    let absolute = |p: &Path, what: &str| -> Result<PathBuf> {
        std::path::absolute(p).with_context(|| format!("{what} {}", p.display()))
    };
    let scene = std::fs::canonicalize(scene).with_context(|| format!("reading {}", scene.display()))?;
    let sunshaft = match &args.sunshaft {
        Some(p) => p.clone(),
        None => std::env::current_exe().context("finding this sunshaft executable")?,
    };
    let job_folder = job_file.parent().filter(|f| !f.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let logs = absolute(&args.logs.clone().unwrap_or_else(|| job_folder.join("logs")), "the log folder")?;
    let workdir = absolute(Path::new("."), "the working folder")?;
    // Every task writes the same version, the one resolved now ("next" would be a new
    // version per task).
    let sets = pin_version(set, shot.version);
    let name: String = format!("{}_v{:03}", shot.asset, shot.version)
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || "_.-".contains(c) { c } else { '_' })
        .collect();
    let job =
        Job { name, scene, sunshaft, sets, frames: shot.frames.clone(), tiles: args.tiles, resources, logs, workdir };
    job.validate()?;
    Ok((shot, job))
}

/// `sets` with `shot.version=VERSION` instead of any version they give.
fn pin_version(sets: &[String], version: u32) -> Vec<String> {
    let mut sets: Vec<String> = sets.iter().filter(|s| !is_version(s)).cloned().collect();
    sets.push(format!("shot.version={version}"));
    sets
}

fn is_version(set: &str) -> bool {
    set.trim_start().starts_with("shot.version")
}

/// `tiles` bands fit the shot's frames (whole tiles of rows each).
fn check_bands(shot: &Shot, tiles: usize) -> Result<()> {
    let (height, tile) = (shot.desc.camera.height, sunshaft::render::TILE);
    if tiles > height.div_ceil(tile) {
        bail!("--tiles {tiles}: a {height}-row frame has only {} bands of {tile} rows", height.div_ceil(tile));
    }
    Ok(())
}

fn parse_frames(text: Option<&str>) -> Result<Option<Frames>> {
    text.map(|t| Frames::parse(t).map_err(|e| anyhow::anyhow!("--frames {t}: {e}"))).transpose()
}

fn resources(a: &QueueArgs) -> Result<Resources> {
    let mem = a.mem.as_deref().map(|m| Memory::parse(m).map_err(|e| anyhow::anyhow!("--mem {e}"))).transpose()?;
    let time = a.time.as_deref().map(|t| Duration::parse(t).map_err(|e| anyhow::anyhow!("--time {e}"))).transpose()?;
    Ok(Resources { cpus: a.cpus, mem, time, partition: a.partition.clone(), max_running: a.max_running })
}

fn queue(a: QueueArgs, kind: Kind) -> Result<()> {
    let (_, job) = plan(&a.shot, &a.output, resources(&a)?)?;
    if a.max_array_size == Some(0) {
        bail!("--max-array-size 0: an array holds at least one task");
    }
    let max_array = match (a.max_array_size, kind) {
        (Some(n), _) => n,
        (None, Kind::Slurm) if a.submit => slurm_max_array_size()?,
        (None, Kind::Slurm) => slurm::DEFAULT_MAX_ARRAY_SIZE,
        (None, Kind::Pbs) => pbs::DEFAULT_MAX_ARRAY_SIZE,
    };
    let script_path = std::path::absolute(&a.output).with_context(|| format!("the job file {}", a.output.display()))?;
    let script_name = script_path.to_string_lossy().into_owned();
    let text = match kind {
        Kind::Slurm => slurm::script(&job, max_array, &script_name)?,
        Kind::Pbs => pbs::script(&job, max_array, &script_name)?,
    };
    write_text(&a.output, &text, true)?;
    std::fs::create_dir_all(&job.logs).with_context(|| format!("creating the log folder {}", job.logs.display()))?;
    let arrays = job.arrays(max_array);
    eprintln!(
        "sunshaft: wrote {} ({} bytes): {} render task{}{} in {} array{}",
        a.output.display(),
        text.len(),
        job.render_tasks(),
        if job.render_tasks() == 1 { "" } else { "s" },
        if job.merge_tasks() > 0 { format!(", {} merge tasks", job.merge_tasks()) } else { String::new() },
        arrays.len(),
        if arrays.len() == 1 { "" } else { "s" }
    );
    if a.submit {
        submit(&job, &arrays, &script_name, kind)?;
    }
    Ok(())
}

/// Asks Slurm for its `MaxArraySize`.
fn slurm_max_array_size() -> Result<usize> {
    let out = run_tool("scontrol", &["show", "config"])?;
    slurm::parse_max_array_size(&out)
        .ok_or_else(|| anyhow::anyhow!("`scontrol show config` printed no MaxArraySize (give --max-array-size N)"))
}

/// Runs `program args`, returning its standard output; an error names the command and says
/// what it printed.
fn run_tool(program: &str, args: &[&str]) -> Result<String> {
    let shown = format!("{program} {}", args.join(" "));
    let out = Command::new(program)
        .args(args)
        .output()
        .with_context(|| format!("could not run `{shown}` (is {program} installed and on PATH here?)"))?;
    if !out.status.success() {
        bail!("`{shown}` failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Submits the arrays in order (the merge arrays after every render array); if one
/// submission fails, the ones already made are cancelled, so nothing is half-submitted.
fn submit(job: &Job, arrays: &[farm::Array], script: &str, kind: Kind) -> Result<()> {
    let mut submitted: Vec<String> = Vec::new();
    let mut renders: Vec<String> = Vec::new();
    for array in arrays {
        let deps = if array.step == Step::Merge { renders.clone() } else { Vec::new() };
        let (program, args) = match kind {
            Kind::Slurm => ("sbatch", slurm::sbatch_args(job, array, script, &deps)),
            Kind::Pbs => ("qsub", pbs::qsub_args(job, array, script, &deps)),
        };
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let result = run_tool(program, &args).and_then(|out| match kind {
            Kind::Slurm => {
                slurm::parse_job_id(&out).ok_or_else(|| anyhow::anyhow!("`sbatch` printed no job id: {}", out.trim()))
            }
            Kind::Pbs => {
                let id = out.trim().to_string();
                if id.is_empty() { Err(anyhow::anyhow!("`qsub` printed no job id")) } else { Ok(id) }
            }
        });
        let id = match result {
            Ok(id) => id,
            Err(e) => {
                let cancelled = cancel(&submitted, kind);
                return Err(e.context(cancelled));
            }
        };
        println!(
            "{} {}: {} array of {} task{} (tasks {}–{}){}",
            if kind == Kind::Slurm { "slurm job" } else { "pbs job" },
            id,
            array.step.name(),
            array.count,
            if array.count == 1 { "" } else { "s" },
            array.offset,
            array.offset + array.count - 1,
            if deps.is_empty() { String::new() } else { format!(", after {}", deps.join(", ")) }
        );
        if array.step == Step::Render {
            renders.push(id.clone());
        }
        submitted.push(id);
    }
    Ok(())
}

/// Cancels the jobs `ids` (after a failed submission); says what was done.
fn cancel(ids: &[String], kind: Kind) -> String {
    if ids.is_empty() {
        return "nothing was submitted".to_string();
    }
    let program = if kind == Kind::Slurm { "scancel" } else { "qdel" };
    let args: Vec<&str> = ids.iter().map(String::as_str).collect();
    match run_tool(program, &args) {
        Ok(_) => format!("cancelled the jobs already submitted ({})", ids.join(", ")),
        Err(e) => format!("could not cancel the jobs already submitted ({}): {e:#}", ids.join(", ")),
    }
}

fn openjd_job(a: OpenJdArgs) -> Result<()> {
    if a.chunk == 0 {
        bail!("--chunk 0: a task renders at least one frame");
    }
    if a.chunk > 1 && a.shot.tiles > 1 {
        bail!("--chunk with --tiles: a band task renders one band of one frame; give one of them");
    }
    let (_, job) = plan(&a.shot, &a.output, Resources::default())?;
    let output = std::path::absolute(&a.output).with_context(|| format!("the job file {}", a.output.display()))?;
    let folder = output.parent().unwrap_or(Path::new("/"));
    let text = openjd::template(&job, a.chunk, folder)?;
    write_text(&a.output, &text, false)?;
    let shot = if job.scene.starts_with(folder) {
        String::new()
    } else {
        format!(" -p Shot={}", farm::quote(&job.scene.to_string_lossy()))
    };
    eprintln!(
        "sunshaft: wrote {} ({} bytes): check it with `openjd check {0}`, run it here with `openjd run {0}{shot}`",
        a.output.display(),
        text.len()
    );
    Ok(())
}

/// Writes `text` to `path` atomically (executable for a batch script).
fn write_text(path: &Path, text: &str, executable: bool) -> Result<()> {
    sunshaft::output::atomic::write_atomic(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes()).map_err(|e| sunshaft::Error::io(path, e))
    })?;
    #[cfg(unix)]
    if executable {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("making {} executable", path.display()))?;
    }
    Ok(())
}

fn status(a: StatusArgs) -> Result<()> {
    if a.tiles == 0 {
        bail!("--tiles 0: a frame is at least one band (1 = whole frames)");
    }
    let Selection { scene, frames, set } = &a.shot;
    let frames = parse_frames(frames.as_deref())?;
    let mut desc = file::load_scene(scene, set)?;
    let Some(shot_desc) = &mut desc.shot else {
        bail!("{}: no [shot] table: a still has no frames to report", scene.display());
    };
    let next = shot_desc.version == Version::Next;
    let mut shot = Shot::new(desc.clone(), ShotOptions { frames: frames.clone(), ..Default::default() })?;
    if next && shot.version > 1 {
        // "next" is the version a new run would start; the one on disk is the one before.
        if let Some(s) = &mut desc.shot {
            s.version = Version::Number(shot.version - 1);
        }
        shot = Shot::new(desc, ShotOptions { frames, ..Default::default() })?;
    }
    check_bands(&shot, a.tiles)?;
    let (mut complete, mut missing, mut partial) = (Vec::new(), Vec::new(), Vec::new());
    let mut details = Vec::new();
    for &frame in shot.frames.as_slice() {
        let state = shot.state(&shot.files(frame, None, false));
        if state == State::Complete {
            complete.push(frame);
            continue;
        }
        let bands: Vec<State> = if a.tiles > 1 {
            (1..=a.tiles).map(|i| shot.state(&shot.files(frame, Some((i, a.tiles)), false))).collect()
        } else {
            Vec::new()
        };
        let bands_on_disk = bands.iter().any(|b| *b != State::Missing);
        match state {
            State::Missing if !bands_on_disk => missing.push(frame),
            _ => {
                partial.push(frame);
                let mut why = match state {
                    State::Partial(w) => w,
                    _ => vec![format!("{} is missing", shot.output(frame).display())],
                };
                for (i, b) in bands.iter().enumerate() {
                    let word = match b {
                        State::Complete => "complete".to_string(),
                        State::Missing => "missing".to_string(),
                        State::Partial(w) => format!("partial ({})", w.join("; ")),
                    };
                    why.push(format!("band {}/{}: {word}", i + 1, a.tiles));
                }
                details.push(format!("  frame {frame}: {}", why.join("; ")));
            }
        }
    }
    let list = |v: &[i64]| Frames::from_list(v.to_vec()).map(|f| f.to_string()).unwrap_or_else(|| "-".into());
    println!(
        "shot {} v{:03}, frames {} ({}): {} complete, {} missing, {} partial",
        shot.asset,
        shot.version,
        shot.frames,
        shot.frames.len(),
        complete.len(),
        missing.len(),
        partial.len()
    );
    println!("complete: {}", list(&complete));
    println!("missing: {}", list(&missing));
    println!("partial: {}", list(&partial));
    for d in details {
        println!("{d}");
    }
    let left: Vec<i64> = missing.iter().chain(&partial).copied().collect();
    if !left.is_empty() {
        // The version the frames were looked for in, where it was resolved or given.
        let sets = if next || set.iter().any(|s| is_version(s)) { pin_version(set, shot.version) } else { set.clone() };
        let sets: String = sets.iter().map(|s| format!(" --set {}", farm::quote(s))).collect();
        println!("to render what is left: sunshaft render {} --frames={}{sets}", scene.display(), list(&left));
    }
    Ok(())
}
