//! Render farms: a shot handed to an existing queue — Slurm ([`slurm`]), PBS/Torque
//! ([`pbs`]) or any farm that runs Open Job Description ([`openjd`]). sunshaft schedules
//! nothing itself: it writes the job the queue runs, one task per frame (or per band of a
//! frame, with a merge task per frame after them), each task the ordinary command
//! `sunshaft render SHOT --frames F [--tile I/N]`. The renderer's resume (a frame whose files
//! read back whole is skipped, [`crate::shot::state`]) is what makes a re-queued or
//! preempted task safe: it renders only what is not yet complete.
//!
//! A [`Job`] is the plan: which frames, how many bands, what each task asks of the queue.
//! The generators here only write text; submitting (running `sbatch`, `qsub`) is the command
//! line's.

pub mod openjd;
pub mod pbs;
pub mod slurm;

use crate::shot::frames::Frames;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::PathBuf;

/// What every task asks of the queue. `None`: the queue's default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Resources {
    /// CPU cores per task (also the renderer's threads).
    pub cpus: Option<u32>,
    /// Memory per task.
    pub mem: Option<Memory>,
    /// Wall-clock limit per task.
    pub time: Option<Duration>,
    /// The Slurm partition or PBS queue.
    pub partition: Option<String>,
    /// The most tasks of one array that run at once.
    pub max_running: Option<usize>,
}

/// Memory in megabytes, as `--mem 8G`, `500M` or `8192` (megabytes) is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Memory(pub u64);

/// A wall-clock duration in seconds, as `02:00:00`, `1-12:00:00` (days-hours:min:sec) or
/// `90` (minutes, as Slurm reads a bare number) is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Duration(pub u64);

impl Memory {
    /// Parses `8G`, `500M`, `1T`, `2048` (megabytes; Slurm's unit).
    pub fn parse(text: &str) -> std::result::Result<Memory, String> {
        let t = text.trim();
        let (digits, scale) = match t.char_indices().last() {
            Some((i, 'K' | 'k')) => (&t[..i], 0.0009765625),
            Some((i, 'M' | 'm')) => (&t[..i], 1.0),
            Some((i, 'G' | 'g')) => (&t[..i], 1024.0),
            Some((i, 'T' | 't')) => (&t[..i], 1024.0 * 1024.0),
            _ => (t, 1.0),
        };
        let n: u64 = digits.parse().map_err(|_| format!("`{text}` is not a memory size (e.g. 8G, 500M, 2048)"))?;
        let mb = (n as f64 * scale).ceil();
        if n == 0 || mb > 1e12 {
            return Err(format!("`{text}`: a memory size from 1M up"));
        }
        Ok(Memory(mb as u64))
    }
}

impl Duration {
    /// Parses `H:MM:SS`, `D-H:MM:SS`, `D-H` or `M` (minutes).
    pub fn parse(text: &str) -> std::result::Result<Duration, String> {
        let bad = || format!("`{text}` is not a time limit (e.g. 02:00:00, 1-12:00:00 or 90 for minutes)");
        let t = text.trim();
        let (days, rest) = match t.split_once('-') {
            Some((d, r)) => (d.parse::<u64>().map_err(|_| bad())?, r),
            None => (0, t),
        };
        let parts: Vec<u64> =
            rest.split(':').map(|p| p.parse::<u64>().map_err(|_| bad())).collect::<std::result::Result<_, _>>()?;
        // In u128: no digits the parser takes can overflow it (u64 parts), and a huge value
        // is then refused by the bound below.
        let (days, parts): (u128, Vec<u128>) = (days.into(), parts.into_iter().map(u128::from).collect());
        let seconds = match (t.contains('-'), parts.as_slice()) {
            (false, [m]) => m * 60,
            (true, [h]) => h * 3600,
            (_, [h, m, s]) if *m < 60 && *s < 60 => h * 3600 + m * 60 + s,
            (true, [h, m]) if *m < 60 => h * 3600 + m * 60,
            _ => return Err(bad()),
        };
        let seconds = seconds + days * 86400;
        if seconds == 0 || seconds > 366 * 86400 {
            return Err(format!("`{text}`: a time limit from one second to a year"));
        }
        Ok(Duration(seconds as u64))
    }

    /// `H:MM:SS` (hours may exceed 24; both Slurm and PBS read it).
    pub fn hms(self) -> String {
        format!("{}:{:02}:{:02}", self.0 / 3600, self.0 / 60 % 60, self.0 % 60)
    }
}

/// A shot's job on a farm.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The job's name on the queue (`{asset}_v{version:03}`).
    pub name: String,
    /// The shot's scene file, absolute (the tasks run on other machines, elsewhere).
    pub scene: PathBuf,
    /// The sunshaft executable as the farm's machines reach it.
    pub sunshaft: PathBuf,
    /// `--set KEY=VALUE` given to every task (the resolved version among them, so that every
    /// task writes the same version).
    pub sets: Vec<String>,
    /// The frames to render, in the order tasks take them.
    pub frames: Frames,
    /// Bands per frame: 1 renders whole frames, N > 1 renders `--tile I/N` and merges.
    pub tiles: usize,
    /// What every task asks of the queue.
    pub resources: Resources,
    /// The folder of the tasks' logs, absolute.
    pub logs: PathBuf,
    /// The folder the tasks run in, absolute.
    pub workdir: PathBuf,
}

/// The two kinds of task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Task t renders frame t / tiles, band t % tiles + 1 (of the frame list's order).
    Render,
    /// Task t merges the bands of frame t.
    Merge,
}

impl Step {
    /// The step as the job scripts name it: `render` or `merge`.
    pub fn name(self) -> &'static str {
        match self {
            Step::Render => "render",
            Step::Merge => "merge",
        }
    }
}

/// One array submitted to the queue: tasks `offset .. offset + count` of a step, numbered
/// 0 .. count − 1 in the array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Array {
    /// Which kind of task the array runs.
    pub step: Step,
    /// Task i of the array is the step's task `offset + i`.
    pub offset: usize,
    /// How many tasks the array has (at least 1).
    pub count: usize,
}

impl Job {
    /// Checks what the options can get wrong: bands, resources, names that go into a script.
    pub fn validate(&self) -> Result<()> {
        if self.tiles == 0 {
            return Err(Error::Invalid("--tiles 0: a frame is at least one band (1 = whole frames)".into()));
        }
        if self.resources.cpus == Some(0) {
            return Err(Error::Invalid("--cpus 0: a task needs at least one core".into()));
        }
        if self.resources.max_running == Some(0) {
            return Err(Error::Invalid("--max-running 0: no task could run".into()));
        }
        for (what, path) in [
            ("the scene", &self.scene),
            ("the log folder", &self.logs),
            ("the working folder", &self.workdir),
            ("--sunshaft", &self.sunshaft),
        ] {
            if path.to_string_lossy().chars().any(char::is_control) {
                return Err(Error::Invalid(format!(
                    "{what} {:?}: a path with a control character (a newline?) cannot go into a job script",
                    path.display().to_string()
                )));
            }
        }
        if let Some(p) = &self.resources.partition
            && (p.is_empty() || !p.chars().all(|c| c.is_ascii_alphanumeric() || "_.-@".contains(c)))
        {
            return Err(Error::Invalid(format!("--partition `{p}`: letters, digits and _ . - @ only")));
        }
        Ok(())
    }

    /// Render tasks: a frame each, or a band each.
    pub fn render_tasks(&self) -> usize {
        self.frames.len() * self.tiles
    }

    /// Merge tasks: a frame each when the frames are rendered in bands, else none.
    pub fn merge_tasks(&self) -> usize {
        if self.tiles > 1 { self.frames.len() } else { 0 }
    }

    /// The arrays to submit, render arrays first: each step split into arrays of at most
    /// `max_array` tasks (a queue numbers an array's tasks below its maximum array size).
    pub fn arrays(&self, max_array: usize) -> Vec<Array> {
        let max = max_array.max(1);
        let mut arrays = Vec::new();
        for (step, total) in [(Step::Render, self.render_tasks()), (Step::Merge, self.merge_tasks())] {
            let mut offset = 0;
            while offset < total {
                let count = max.min(total - offset);
                arrays.push(Array { step, offset, count });
                offset += count;
            }
        }
        arrays
    }

    /// The frames as one arithmetic run, `(first, step)`, if they are one (a bash line then
    /// computes a task's frame; otherwise the script lists them).
    pub fn arithmetic(&self) -> Option<(i64, i64)> {
        let f = self.frames.as_slice();
        let step = if f.len() > 1 { f[1] - f[0] } else { 1 };
        f.windows(2).all(|w| w[1] - w[0] == step).then_some((f[0], step))
    }

    /// Bash that sets `frame` from the frame's position `index` in the list.
    fn bash_frame_of_index(&self) -> String {
        match self.arithmetic() {
            Some((first, 1)) => format!("frame=$(( {first} + index ))"),
            Some((first, step)) => format!("frame=$(( {first} + {step} * index ))"),
            None => {
                let mut s = String::from("frames=(");
                for (i, f) in self.frames.as_slice().iter().enumerate() {
                    if i > 0 {
                        s.push(if i % 16 == 0 { '\n' } else { ' ' });
                    }
                    write!(s, "{f}").unwrap();
                }
                s.push_str(")\nframe=${frames[index]}");
                s
            }
        }
    }

    /// The part of the batch script that every queue shares: from the task's number in the
    /// whole step (`task`, set before) to the `sunshaft` command, its log named by frame.
    /// `threads` is the shell expression of the renderer's threads.
    fn bash_task(&self, threads: &str) -> String {
        let mut s = String::new();
        let sets: Vec<String> = self.sets.iter().map(|k| format!("--set {}", quote(k))).collect();
        writeln!(s, "sunshaft={}", quote(&self.sunshaft.to_string_lossy())).unwrap();
        writeln!(s, "scene={}", quote(&self.scene.to_string_lossy())).unwrap();
        writeln!(s, "logs={}", quote(&self.logs.to_string_lossy())).unwrap();
        writeln!(s, "sets=({})", sets.join(" ")).unwrap();
        writeln!(s, "tiles={}", self.tiles).unwrap();
        writeln!(s, "threads={threads}").unwrap();
        writeln!(s).unwrap();
        writeln!(s, "case \"$step\" in").unwrap();
        writeln!(s, "  render) index=$(( task / tiles )); tile=$(( task % tiles + 1 )) ;;").unwrap();
        writeln!(s, "  merge) index=$task; tile=0 ;;").unwrap();
        writeln!(s, "  *) echo \"$0: the step is render or merge, not '$step'\" >&2; exit 2 ;;").unwrap();
        writeln!(s, "esac").unwrap();
        writeln!(s, "{}", self.bash_frame_of_index()).unwrap();
        writeln!(s, "mkdir -p \"$logs\"").unwrap();
        writeln!(s, "name={}.$(printf %04d \"$frame\")", quote(&self.name)).unwrap();
        writeln!(s).unwrap();
        writeln!(s, "# Each task is the ordinary command, so a re-run skips what is complete.").unwrap();
        writeln!(s, "if [ \"$step\" = merge ]; then").unwrap();
        writeln!(
            s,
            "  exec \"$sunshaft\" merge --shot \"$scene\" \"${{sets[@]}}\" --frames=\"$frame\" --tiles \"$tiles\" \
             >>\"$logs/$name.merge.log\" 2>&1"
        )
        .unwrap();
        writeln!(s, "elif [ \"$tiles\" -gt 1 ]; then").unwrap();
        writeln!(
            s,
            "  exec \"$sunshaft\" render \"$scene\" \"${{sets[@]}}\" --frames=\"$frame\" --tile \"$tile/$tiles\" \
             --threads \"$threads\" >>\"$logs/$name.tile${{tile}}of$tiles.log\" 2>&1"
        )
        .unwrap();
        writeln!(s, "else").unwrap();
        writeln!(
            s,
            "  exec \"$sunshaft\" render \"$scene\" \"${{sets[@]}}\" --frames=\"$frame\" --threads \"$threads\" \
             >>\"$logs/$name.log\" 2>&1"
        )
        .unwrap();
        writeln!(s, "fi").unwrap();
        s
    }

    /// A comment block that says what the job is.
    fn header(&self, queue: &str) -> String {
        let mut s = String::new();
        let (r, m) = (self.render_tasks(), self.merge_tasks());
        writeln!(s, "# sunshaft: {queue} job for shot {} (scene {}).", self.name, self.scene.display()).unwrap();
        let frames = self.frames.len();
        if self.tiles > 1 {
            writeln!(
                s,
                "# Frames {} ({frames}) in {} bands each: {r} render tasks (one band each), then {m} merge tasks \
                 (one frame each) once every render task has succeeded.",
                self.frames, self.tiles
            )
            .unwrap();
        } else {
            writeln!(s, "# Frames {} ({frames}): {r} render tasks, one frame each.", self.frames).unwrap();
        }
        writeln!(s, "# A task is `sunshaft render` of its frame (and band); the renderer skips a frame whose").unwrap();
        writeln!(s, "# files read back whole, so a re-queued or preempted task only renders what is missing.").unwrap();
        writeln!(s, "# Logs: {}/<shot>.<frame>[.tileIofN|.merge].log", self.logs.display()).unwrap();
        s
    }

    /// The comment that lists a script's submissions, in order, as shell lines that keep each
    /// array's job id in a variable (`render0=$(sbatch …)`) for the merges' dependencies.
    /// `args(array, deps)`: the submit command's arguments, `deps` the render arrays' ids.
    fn submissions(
        &self,
        queue: &str,
        tool: &str,
        undo: &str,
        max_array: usize,
        args: impl Fn(&Array, &[String]) -> Vec<String>,
    ) -> String {
        let mut s = format!(
            "#\n# Submit (`sunshaft farm {queue} --submit` runs these, and {undo} what it submitted if one fails):\n"
        );
        let mut renders = Vec::new();
        for (i, a) in self.arrays(max_array).iter().enumerate() {
            let var = format!("{}{}", a.step.name(), i);
            let deps: &[String] = if a.step == Step::Merge { &renders } else { &[] };
            let shown: Vec<String> = args(a, deps).iter().map(|a| shown(a)).collect();
            writeln!(s, "#   {var}=$({tool} {})", shown.join(" ")).unwrap();
            if a.step == Step::Render {
                renders.push(format!("${var}"));
            }
        }
        s.push_str("#\n");
        s
    }
}

/// `text` quoted for bash (single quotes; a quote inside as '\'').
pub fn quote(text: &str) -> String {
    if !text.is_empty() && text.chars().all(|c| c.is_ascii_alphanumeric() || "/._-=+:,@%".contains(c)) {
        return text.to_string();
    }
    format!("'{}'", text.replace('\'', "'\\''"))
}

/// An argument of a submission as the script's comment shows it: quoted, except that a
/// dependency on the shell variables the comment sets keeps them expandable.
fn shown(arg: &str) -> String {
    if arg.starts_with("--dependency=") || arg.contains("depend=") { arg.to_string() } else { quote(arg) }
}

#[cfg(test)]
mod tests;
