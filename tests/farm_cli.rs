//! End-to-end tests of `sunshaft farm`: the Slurm and PBS scripts run task by task as their
//! queue would run them (the array index in the environment, the submissions their comment
//! lists) and give the frames a local render gives; the PBS script against a hand-written
//! one; the OpenJD template through the real `openjd` CLI (PyPI `openjd-cli`, installed by
//! `.ci/run`; SKIPPED loudly where missing, a failure under CI); `farm status`; bad input.
//! A real Slurm cluster runs the Slurm job in tests/farm_slurm.rs.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

/// The shot rendered here, into `ref/`: the frames every farm must give, bit for bit.
fn reference(dir: &Path) -> Vec<Exr> {
    sunshaft_in(dir, &["render", "scene.toml", "-o", "ref/f.{frame:04}.exr", "-q"]).success();
    (1..=3).map(|f| read_exr(&dir.join(format!("ref/f.{f:04}.exr")))).collect()
}

/// The submissions a script's comment lists: (step, offset, count) per array, in order.
fn submissions(script: &str) -> Vec<(String, usize, usize)> {
    script
        .lines()
        .filter(|l| l.starts_with("#   ") && l.contains("=$("))
        .map(|l| {
            let words: Vec<&str> = l.trim_end_matches(')').split_whitespace().collect();
            let n = words.len();
            let count = if let Some(r) = words.iter().find_map(|w| w.strip_prefix("--array=0-")) {
                r.split('%').next().unwrap().parse::<usize>().unwrap() + 1
            } else if let Some(j) = words.iter().position(|w| *w == "-J") {
                words[j + 1].strip_prefix("0-").unwrap().parse::<usize>().unwrap() + 1
            } else {
                1 // PBS: one task is a plain job
            };
            if l.contains("sbatch") {
                (words[n - 2].to_string(), words[n - 1].parse().unwrap(), count)
            } else {
                let v = words.iter().find(|w| w.starts_with("SUNSHAFT_STEP=")).unwrap();
                let (step, offset) = v.strip_prefix("SUNSHAFT_STEP=").unwrap().split_once(",SUNSHAFT_OFFSET=").unwrap();
                (step.to_string(), offset.parse().unwrap(), count)
            }
        })
        .collect()
}

/// Runs every task of every array of `script` as the queue would, in order.
fn run_as_queue(dir: &Path, script: &Path, pbs: bool) {
    let text = std::fs::read_to_string(script).unwrap();
    let arrays = submissions(&text);
    assert!(!arrays.is_empty(), "no submissions in\n{text}");
    for (step, offset, count) in arrays {
        for i in 0..count {
            let mut cmd = Command::new("bash");
            cmd.arg(script).current_dir(dir);
            if pbs {
                cmd.env("SUNSHAFT_STEP", &step).env("SUNSHAFT_OFFSET", offset.to_string());
                cmd.env("PBS_ARRAY_INDEX", i.to_string()).env("NCPUS", "1");
            } else {
                cmd.args([&step, &offset.to_string()]).env("SLURM_ARRAY_TASK_ID", i.to_string());
            }
            let out = cmd.output().unwrap();
            assert!(
                out.status.success(),
                "{step} task {i} (offset {offset}) failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}

#[test]
fn slurm_and_pbs_scripts_render_the_shot_as_their_queues_run_them() {
    let dir = tempdir();
    write_scene(dir.path(), BANDED_SHOT, None);
    let want = reference(dir.path());
    for (queue, file) in [("slurm", "job.sh"), ("pbs", "job.pbs")] {
        std::fs::remove_dir_all(dir.path().join("renders")).ok();
        // Arrays of at most 4 tasks: 9 band tasks in 3 arrays, 3 merges in 1.
        let run = sunshaft_in(
            dir.path(),
            &["farm", queue, "scene.toml", "-o", file, "--tiles", "3", "--max-array-size", "4", "--cpus", "1"],
        )
        .success();
        assert!(run.stderr.contains("9 render tasks, 3 merge tasks in 4 arrays"), "{}", run.describe());
        let text = std::fs::read_to_string(dir.path().join(file)).unwrap();
        assert_eq!(
            submissions(&text),
            [("render".into(), 0, 4), ("render".into(), 4, 4), ("render".into(), 8, 1), ("merge".into(), 0, 3)],
            "{text}"
        );
        run_as_queue(dir.path(), &dir.path().join(file), queue == "pbs");
        assert_banded_frames(dir.path(), &want, queue);
        // Logs by frame and band.
        let logs = names_in(&dir.path().join("logs"));
        for name in ["shafts_v001.0002.tile3of3.log", "shafts_v001.0003.merge.log"] {
            assert!(logs.iter().any(|l| l == name), "{queue}: no log {name} in {logs:?}");
        }
        // Bands of an earlier split into 2 beside those of 3: the merges take the job's own.
        if queue == "slurm" {
            std::fs::remove_dir_all(dir.path().join("renders")).ok();
            sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "2", "--tile", "1/2", "-q"]).success();
            run_as_queue(dir.path(), &dir.path().join(file), false);
            assert_banded_frames(dir.path(), &want, queue);
        }
        // Whole frames, a task each; a task run again (re-queued) skips its complete frame.
        std::fs::remove_dir_all(dir.path().join("renders")).ok();
        sunshaft_in(dir.path(), &["farm", queue, "scene.toml", "-o", file]).success();
        run_as_queue(dir.path(), &dir.path().join(file), queue == "pbs");
        assert_banded_frames(dir.path(), &want, queue);
        run_as_queue(dir.path(), &dir.path().join(file), queue == "pbs");
        let log = std::fs::read_to_string(dir.path().join("logs/shafts_v001.0002.log")).unwrap();
        assert!(log.contains("frame 2: skipped"), "{log}");
    }
}

/// The PBS script of a small shot, line for line as written by hand in tests/farm/.
#[test]
fn the_pbs_script_is_the_expected_one() {
    let dir = tempdir();
    write_scene(dir.path(), BANDED_SHOT, None);
    let run = sunshaft_in(
        dir.path(),
        &[
            "farm",
            "pbs",
            "scene.toml",
            "-o",
            "job.pbs",
            "--tiles",
            "2",
            "--frames",
            "1-9x2",
            "--cpus",
            "4",
            "--mem",
            "8G",
            "--time",
            "02:00:00",
            "--partition",
            "render",
            "--max-running",
            "3",
            "--sunshaft",
            "/opt/bin/sunshaft",
        ],
    )
    .success();
    let got = std::fs::read_to_string(dir.path().join("job.pbs")).unwrap();
    let root = std::fs::canonicalize(dir.path()).unwrap();
    let expected = include_str!("farm/expected.pbs").replace("@DIR@", &root.to_string_lossy());
    for (i, (g, e)) in got.lines().zip(expected.lines()).enumerate() {
        assert_eq!(g, e, "line {} of job.pbs\n{}", i + 1, run.describe());
    }
    assert_eq!(got.lines().count(), expected.lines().count(), "{got}");
}

#[test]
fn openjd_checks_and_runs_the_template() {
    if !have("openjd", &["--version"], "the openjd CLI (PyPI openjd-cli)") {
        return;
    }
    let dir = tempdir();
    write_scene(dir.path(), BANDED_SHOT, None);
    let want = reference(dir.path());
    for tiles in ["2", "1"] {
        std::fs::remove_dir_all(dir.path().join("renders")).ok();
        sunshaft_in(dir.path(), &["farm", "openjd", "scene.toml", "-o", "job.yaml", "--tiles", tiles]).success();
        let check = Command::new("openjd").args(["check", "job.yaml"]).current_dir(dir.path()).output().unwrap();
        assert!(check.status.success(), "openjd check: {}", String::from_utf8_lossy(&check.stderr));
        let run = Command::new("openjd").args(["run", "job.yaml"]).current_dir(dir.path()).output().unwrap();
        let log = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
        assert!(run.status.success(), "openjd run (tiles {tiles}):\n{log}");
        assert_banded_frames(dir.path(), &want, &format!("openjd, tiles {tiles}"));
    }
    // Chunks of two frames (TASK_CHUNKING): frames 1-2 and 3 in two tasks.
    std::fs::remove_dir_all(dir.path().join("renders")).ok();
    sunshaft_in(dir.path(), &["farm", "openjd", "scene.toml", "-o", "job.yaml", "--chunk", "2"]).success();
    let run = Command::new("openjd").args(["run", "job.yaml"]).current_dir(dir.path()).output().unwrap();
    let log = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(run.status.success(), "openjd run (chunks):\n{log}");
    assert!(log.contains("2 frames (1-2)") && log.contains("1 frame (3)"), "{log}");
    assert_banded_frames(dir.path(), &want, "openjd, chunks");
    // A failing task fails the run.
    std::fs::remove_dir_all(dir.path().join("renders")).ok();
    let run = Command::new("openjd")
        .args(["run", "job.yaml", "-p", "Sunshaft=/nonexistent/sunshaft"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(!run.status.success(), "openjd run with a missing renderer succeeded");
}

#[test]
fn farm_status_reports_missing_and_truncated_frames() {
    let dir = tempdir();
    write_scene(dir.path(), &BANDED_SHOT.replace("1-3", "1-5"), None);
    sunshaft_in(dir.path(), &["render", "scene.toml", "-q"]).success();
    let all = sunshaft_in(dir.path(), &["farm", "status", "scene.toml"]).success();
    assert!(all.stdout.contains("5 complete, 0 missing, 0 partial"), "{}", all.describe());
    // Frame 2 missing, frame 4's EXR cut short (as a kill during a copy would leave it).
    std::fs::remove_file(banded_frame(dir.path(), 2)).unwrap();
    std::fs::remove_file(banded_frame(dir.path(), 2).with_extension("png")).unwrap();
    let exr = std::fs::read(banded_frame(dir.path(), 4)).unwrap();
    std::fs::write(banded_frame(dir.path(), 4), &exr[..exr.len() / 2]).unwrap();
    let run = sunshaft_in(dir.path(), &["farm", "status", "scene.toml"]).success();
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert!(lines[0].ends_with("3 complete, 1 missing, 1 partial"), "{}", run.describe());
    assert!(lines.contains(&"complete: 1,3,5") && lines.contains(&"missing: 2") && lines.contains(&"partial: 4"));
    assert!(run.stdout.contains("frame 4: ") && run.stdout.contains("shafts_v001.0004.exr does not read back"));
    assert!(run.stdout.contains("--frames=2,4"), "{}", run.describe());
    // The renderer's resume agrees: it renders exactly those.
    let again = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    let rendered: Vec<&str> = again.stdout.lines().filter(|l| l.contains(": rendered in")).collect();
    assert_eq!(rendered.len(), 2, "{}", again.describe());
    assert!(rendered[0].starts_with("sunshaft: frame 2:") && rendered[1].starts_with("sunshaft: frame 4:"));
    // Bands: a frame with some bands on disk is partial, and says which.
    sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "6", "--tile", "1/2", "-q"]).success();
    let bands = sunshaft_in(dir.path(), &["farm", "status", "scene.toml", "--frames", "5-7", "--tiles", "2"]).success();
    assert!(bands.stdout.contains("1 complete, 1 missing, 1 partial"), "{}", bands.describe());
    assert!(bands.stdout.contains("band 1/2: complete; band 2/2: missing"), "{}", bands.describe());
}

#[test]
fn bad_farm_input_is_refused() {
    let dir = tempdir();
    write_scene(dir.path(), &BANDED_SHOT[BANDED_SHOT.find("[camera]").unwrap()..], None);
    sunshaft_in(dir.path(), &["farm", "slurm", "scene.toml", "-o", "job.sh"])
        .failure(&["scene.toml", "no [shot] table"]);
    sunshaft_in(dir.path(), &["farm", "status", "scene.toml"]).failure(&["no [shot] table"]);
    write_scene(dir.path(), BANDED_SHOT, None);
    for (extra, error) in [
        (&["--tiles", "0"][..], "--tiles 0"),
        (&["--tiles", "4"], "only 3 bands"),
        (&["--mem", "8GB"], "--mem `8GB`"),
        (&["--time", "2h"], "--time `2h`"),
        (&["--time", "99999999999999999:00:00"], "a time limit from one second to a year"),
        (&["--sunshaft", "/opt/sun\nshaft"], "control character"),
        (&["--frames", "3-1"], "--frames 3-1"),
        (&["--max-array-size", "0"], "--max-array-size 0"),
        (&["--set", "camera.widht=3"], "camera.widht"),
    ] {
        sunshaft_in(dir.path(), &args(&[&["farm", "slurm", "scene.toml", "-o", "job.sh"], extra])).failure(&[error]);
    }
    assert_files(dir.path(), &["scene.toml"]);
    // sbatch not on PATH: a clear error naming it, and nothing submitted.
    let empty = tempdir();
    let mut cmd = sunshaft(dir.path());
    cmd.env("PATH", empty.path());
    run(cmd, &["farm", "slurm", "scene.toml", "-o", "job.sh", "--submit", "--max-array-size", "10"])
        .failure(&["could not run `sbatch", "nothing was submitted"]);
    let mut cmd = sunshaft(dir.path());
    cmd.env("PATH", empty.path());
    run(cmd, &["farm", "slurm", "scene.toml", "-o", "job.sh", "--submit"]).failure(&["`scontrol show config`"]);
    // An sbatch that takes the render array and refuses the merge array: the render array is
    // cancelled again (a stand-in for sbatch, to reach that branch; the real Slurm is in
    // tests/farm_slurm.rs).
    let bin = tempdir();
    let calls = bin.path().join("calls");
    let fake = |name: &str, body: &str| {
        let path = bin.path().join(name);
        std::fs::write(&path, format!("#!/bin/sh\necho {name} \"$@\" >> {}\n{body}\n", calls.display())).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    };
    fake(
        "sbatch",
        "case \"$*\" in *merge*) echo 'sbatch: error: Batch job submission failed' >&2; exit 1;; esac; echo 77",
    );
    fake("scancel", "exit 0");
    let mut cmd = sunshaft(dir.path());
    cmd.env("PATH", format!("{}:/usr/bin:/bin", bin.path().display()));
    run(cmd, &["farm", "slurm", "scene.toml", "-o", "job.sh", "--submit", "--tiles", "2", "--max-array-size", "100"])
        .failure(&["Batch job submission failed", "cancelled the jobs already submitted (77)"]);
    let calls = std::fs::read_to_string(&calls).unwrap();
    assert!(calls.lines().last() == Some("scancel 77"), "{calls}");
}
