use super::*;
use std::path::Path;

fn job(frames: &str, tiles: usize) -> Job {
    Job {
        name: "shafts_v001".into(),
        scene: PathBuf::from("/shows/reef/shot 010.toml"),
        sunshaft: PathBuf::from("/opt/sunshaft/bin/sunshaft"),
        sets: vec!["shot.version=1".into()],
        frames: Frames::parse(frames).unwrap(),
        tiles,
        resources: Resources::default(),
        logs: PathBuf::from("/shows/reef/logs"),
        workdir: PathBuf::from("/shows/reef"),
    }
}

#[test]
fn memory_and_time_read_as_the_queues_write_them() {
    assert_eq!(Memory::parse("8G"), Ok(Memory(8192)));
    assert_eq!(Memory::parse("500M"), Ok(Memory(500)));
    assert_eq!(Memory::parse("2048"), Ok(Memory(2048)));
    assert_eq!(Memory::parse("1T"), Ok(Memory(1 << 20)));
    assert_eq!(Memory::parse("1536K"), Ok(Memory(2)), "rounded up");
    for bad in ["", "G", "8 GB", "-1G", "0", "8.5G"] {
        assert!(Memory::parse(bad).is_err(), "{bad}");
    }
    assert_eq!(Duration::parse("02:00:00").map(Duration::hms), Ok("2:00:00".into()));
    assert_eq!(Duration::parse("1-12:00:00").map(Duration::hms), Ok("36:00:00".into()));
    assert_eq!(Duration::parse("1-6"), Ok(Duration(30 * 3600)));
    assert_eq!(Duration::parse("90").map(Duration::hms), Ok("1:30:00".into()), "minutes, as Slurm reads it");
    assert_eq!(Duration::parse("0:00:30"), Ok(Duration(30)));
    for bad in ["", "0", "1:60:00", "1:00:60", "a", "1-", "00:00:00", "400-00:00:00", "1:2:3:4"] {
        assert!(Duration::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn tasks_and_arrays_cover_every_frame_and_band_once() {
    let j = job("1-10", 3);
    assert_eq!((j.render_tasks(), j.merge_tasks()), (30, 10));
    let arrays = j.arrays(7);
    // Render: 30 tasks in arrays of at most 7, then merge: 10 in 7 + 3.
    let render: Vec<(usize, usize)> =
        arrays.iter().filter(|a| a.step == Step::Render).map(|a| (a.offset, a.count)).collect();
    assert_eq!(render, [(0, 7), (7, 7), (14, 7), (21, 7), (28, 2)]);
    let merge: Vec<(usize, usize)> =
        arrays.iter().filter(|a| a.step == Step::Merge).map(|a| (a.offset, a.count)).collect();
    assert_eq!(merge, [(0, 7), (7, 3)]);
    assert!(arrays.iter().position(|a| a.step == Step::Merge) > arrays.iter().rposition(|a| a.step == Step::Render));
    // Whole frames: no merge step.
    let whole = job("1-10", 1);
    assert_eq!(whole.arrays(1001), [Array { step: Step::Render, offset: 0, count: 10 }]);
}

#[test]
fn frame_of_a_task_in_bash_matches_the_list() {
    // Runs the script's own lines in bash for every task and compares with the frame list.
    let Ok(_) = std::process::Command::new("bash").arg("-c").arg("true").status() else {
        eprintln!("SKIPPED: no bash here");
        return;
    };
    for frames in ["1-5", "-3-3", "10-40x10", "1,2,5,11-12"] {
        let j = job(frames, 2);
        let code = format!(
            "tiles=2; for task in $(seq 0 {}); do index=$(( task / tiles )); {}; echo $frame; done",
            j.render_tasks() - 1,
            j.bash_frame_of_index()
        );
        let out = std::process::Command::new("bash").arg("-c").arg(&code).output().unwrap();
        let got: Vec<i64> = String::from_utf8_lossy(&out.stdout).lines().map(|l| l.parse().unwrap()).collect();
        let want: Vec<i64> = j.frames.as_slice().iter().flat_map(|&f| [f, f]).collect();
        assert_eq!(got, want, "{frames}: {code}");
    }
    assert_eq!(job("10-40x10", 1).arithmetic(), Some((10, 10)));
    assert_eq!(job("7", 1).arithmetic(), Some((7, 1)));
    assert_eq!(job("1,2,5", 1).arithmetic(), None);
}

#[test]
fn bad_options_are_refused_by_name() {
    let err = |j: Job| j.validate().unwrap_err().to_string();
    assert!(err(job("1-3", 0)).contains("--tiles 0"));
    let mut j = job("1-3", 1);
    j.resources.cpus = Some(0);
    assert!(err(j).contains("--cpus 0"));
    let mut j = job("1-3", 1);
    j.resources.max_running = Some(0);
    assert!(err(j).contains("--max-running 0"));
    let mut j = job("1-3", 1);
    j.resources.partition = Some("gpu; rm -rf /".into());
    assert!(err(j).contains("--partition"));
    // A log folder with a blank cannot go on an #SBATCH line.
    let mut j = job("1-3", 1);
    j.logs = PathBuf::from("/shows/my logs");
    assert!(slurm::script(&j, 1001, "/x/job.sh").unwrap_err().to_string().contains("blanks"));
}

#[test]
fn slurm_submissions_wait_for_every_render_array() {
    let mut j = job("1-3", 2);
    j.resources = Resources {
        cpus: Some(4),
        mem: Some(Memory(8192)),
        time: Some(Duration(7200)),
        partition: Some("render".into()),
        max_running: Some(5),
    };
    let s = slurm::script(&j, 4, "/x/job.sh").unwrap();
    for line in [
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --mem=8192M",
        "#SBATCH --time=2:00:00",
        "#SBATCH --partition=render",
        "#SBATCH --requeue",
        "#   render0=$(sbatch --parsable --array=0-3%5 /x/job.sh render 0)",
        "#   render1=$(sbatch --parsable --array=0-1%5 /x/job.sh render 4)",
        "#   merge2=$(sbatch --parsable --array=0-2%5 --dependency=afterok:$render0:$render1 \
         --kill-on-invalid-dep=yes /x/job.sh merge 0)",
        "scene='/shows/reef/shot 010.toml'",
    ] {
        assert!(s.lines().any(|l| l == line), "no line `{line}` in\n{s}");
    }
    // Every #SBATCH line comes before the first command (sbatch stops reading them there).
    let first_command = s.lines().position(|l| !l.is_empty() && !l.starts_with('#')).unwrap();
    assert!(s.lines().skip(first_command).all(|l| !l.starts_with("#SBATCH")));
    let deps = vec!["11".to_string(), "12".to_string()];
    let args = slurm::sbatch_args(&j, &Array { step: Step::Merge, offset: 0, count: 3 }, "job.sh", &deps);
    assert_eq!(
        args,
        [
            "--parsable",
            "--array=0-2%5",
            "--dependency=afterok:11:12",
            "--kill-on-invalid-dep=yes",
            "job.sh",
            "merge",
            "0"
        ]
    );
    assert_eq!(slurm::parse_job_id("4242\n").as_deref(), Some("4242"));
    assert_eq!(slurm::parse_job_id("4242;cluster\n").as_deref(), Some("4242"));
    assert_eq!(slurm::parse_job_id("sbatch: error"), None);
    let config = "Configuration data as of …\nMaxArraySize            = 2000\nMaxJobCount = 10000\n";
    assert_eq!(slurm::parse_max_array_size(config), Some(2000));
    assert_eq!(slurm::parse_max_array_size("MaxJobCount = 1"), None);
}

#[test]
fn pbs_arrays_and_dependencies() {
    let j = job("1-3", 2);
    let render = pbs::qsub_args(&j, &Array { step: Step::Render, offset: 0, count: 6 }, "job.pbs", &[]);
    assert_eq!(render, ["-J", "0-5", "-v", "SUNSHAFT_STEP=render,SUNSHAFT_OFFSET=0", "job.pbs"]);
    let deps = ["7[].pbs".to_string()];
    let merge = pbs::qsub_args(&j, &Array { step: Step::Merge, offset: 0, count: 3 }, "job.pbs", &deps);
    assert_eq!(
        merge,
        ["-J", "0-2", "-W", "depend=afterok:7[].pbs", "-v", "SUNSHAFT_STEP=merge,SUNSHAFT_OFFSET=0", "job.pbs"]
    );
    // One task is a plain job (an array of one is refused by some PBS versions).
    let one = pbs::qsub_args(&job("4", 1), &Array { step: Step::Render, offset: 0, count: 1 }, "job.pbs", &[]);
    assert_eq!(one, ["-v", "SUNSHAFT_STEP=render,SUNSHAFT_OFFSET=0", "job.pbs"]);
}

#[test]
fn openjd_templates_name_their_frames_as_range_expressions() {
    assert_eq!(openjd::range_expression(&job("1-24", 1)), "1-24");
    assert_eq!(openjd::range_expression(&job("1-24x2", 1)), "1-23:2");
    assert_eq!(openjd::range_expression(&job("1-3,7,9-10", 1)), "1-3,7,9-10");
    assert_eq!(openjd::range_expression(&job("-3--1", 1)), "-3--1");
    // Every range expression reads back as the same frames.
    for f in ["1-24x2", "1-3,7,9-10", "5", "-3--1"] {
        let j = job(f, 1);
        assert_eq!(Frames::parse(&openjd::range_expression(&j)).unwrap(), j.frames, "{f}");
    }
    let t = openjd::template(&job("1-3", 2), 1, Path::new("/shows/reef")).unwrap();
    assert!(t.contains("  default: \"shot 010.toml\"\n"), "the shot relative to the template:\n{t}");
    assert!(t.contains("- name: Merge\n") && t.contains("  - dependsOn: Render\n"));
    assert!(t.contains("        - \"--tile={{Task.Param.Tile}}/2\"\n"));
    let elsewhere = openjd::template(&job("1-3", 1), 4, Path::new("/tmp")).unwrap();
    let shot_parameter = &elsewhere[elsewhere.find("- name: Shot").unwrap()..elsewhere.find("- name: Frames").unwrap()];
    assert!(!shot_parameter.contains("default"), "no default outside the template's folder:\n{elsewhere}");
    assert!(elsewhere.contains("extensions:\n- TASK_CHUNKING\n") && elsewhere.contains("type: CHUNK[INT]"));
    assert!(!elsewhere.contains("Merge"));
    assert!(openjd::template(&job("1-3", 2), 2, Path::new("/tmp")).is_err(), "chunks of bands");
}

#[test]
fn quoting_keeps_one_argument() {
    assert_eq!(quote("plain/path-1.toml"), "plain/path-1.toml");
    assert_eq!(quote("it's $(x)"), "'it'\\''s $(x)'");
    assert_eq!(quote(""), "''");
    let out = std::process::Command::new("bash").arg("-c").arg(format!("printf %s {}", quote("a 'b' $c \\d"))).output();
    if let Ok(out) = out {
        assert_eq!(String::from_utf8_lossy(&out.stdout), "a 'b' $c \\d");
    }
}
