//! A one-node Slurm cluster of a test's own (`.ci/slurm-cluster.sh`), for the tests that
//! submit to a real Slurm (tests/farm_slurm.rs, tests/blender_addon.rs).

use super::{run, sunshaft};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

pub const CLUSTER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/.ci/slurm-cluster.sh");

/// A one-node cluster, stopped (its jobs cancelled, its daemons killed by PID) when dropped.
pub struct Cluster {
    pub dir: tempfile::TempDir,
}

impl Cluster {
    pub fn up() -> Option<Cluster> {
        let root = Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout.starts_with(b"0\n"));
        let installed = Path::new("/usr/sbin/slurmctld").exists() && Path::new("/usr/bin/sbatch").exists();
        if !(root && installed) {
            let what = if root {
                "Slurm (Debian slurmctld slurmd slurm-client munge)"
            } else {
                "root (to run Slurm's daemons)"
            };
            assert!(
                std::env::var_os("CI").is_none(),
                "{what} is missing, and CI must have it (.ci/run installs Slurm)"
            );
            eprintln!("SKIPPED: {what} is not here; the real-Slurm test did not run");
            return None;
        }
        // A short path: Unix socket names (munge's, slurmstepd's) are limited in length.
        let dir = tempfile::Builder::new().prefix("slurm").tempdir_in("/tmp").unwrap();
        let out = Command::new("bash").args([CLUSTER, "up"]).arg(dir.path()).output().unwrap();
        assert!(out.status.success(), "the test cluster did not come up:\n{}", String::from_utf8_lossy(&out.stderr));
        Some(Cluster { dir })
    }

    /// A Slurm client command for this cluster.
    pub fn command(&self, program: &str) -> Command {
        let mut cmd = Command::new(program);
        cmd.env("SLURM_CONF", self.dir.path().join("slurm.conf"));
        cmd
    }

    pub fn output(&self, program: &str, args: &[&str]) -> String {
        let out = self.command(program).args(args).output().unwrap();
        assert!(out.status.success(), "{program} {args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// The state of a job or task (`squeue -t all`: finished jobs stay listed a while).
    pub fn state(&self, job: &str) -> String {
        self.output("squeue", &["-h", "-t", "all", "-j", job, "-o", "%T"]).lines().next().unwrap_or("").to_string()
    }

    /// Waits until none of `jobs` is pending, running or completing.
    pub fn wait_done(&self, jobs: &[String]) {
        let start = Instant::now();
        while !self.output("squeue", &["-h", "-j", &jobs.join(","), "-o", "%i"]).trim().is_empty() {
            assert!(start.elapsed() < Duration::from_secs(120), "jobs {jobs:?} still queued after 2 minutes");
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    pub fn wait_state(&self, job: &str, state: &str) {
        let start = Instant::now();
        while self.state(job) != state {
            assert!(start.elapsed() < Duration::from_secs(60), "{job} never {state} (now {})", self.state(job));
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// `sunshaft farm slurm ARGS --submit` in `dir`: the job ids it printed.
    pub fn submit(&self, dir: &Path, args: &[&str]) -> Vec<String> {
        let mut cmd = sunshaft(dir);
        cmd.env("SLURM_CONF", self.dir.path().join("slurm.conf"));
        let farm = [&["farm", "slurm", "scene.toml", "-o", "job.sh", "--submit", "--cpus", "1"][..], args].concat();
        let run = run(cmd, &farm).success();
        let ids: Vec<String> = run
            .stdout
            .lines()
            .filter_map(|l| l.strip_prefix("slurm job ")?.split(':').next())
            .map(String::from)
            .collect();
        assert!(!ids.is_empty(), "{}", run.describe());
        ids
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let out = Command::new("bash").args([CLUSTER, "down"]).arg(self.dir.path()).output();
        if let Ok(out) = out
            && !out.status.success()
        {
            eprintln!("stopping the test cluster: {}", String::from_utf8_lossy(&out.stderr));
        }
    }
}
