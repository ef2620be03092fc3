//! `sunshaft`: the command line. Parsing arguments, progress bars and error reporting live
//! here; the library (crates/sunshaft) does the work and returns typed errors.

mod bench_cmd;
mod farm_cmd;
mod interrupt;
mod merge_cmd;
mod ocean_cmd;
mod render_cmd;
mod shot_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Underwater god rays (sun shafts) by beam tracing.
#[derive(Parser, Debug)]
#[command(name = "sunshaft", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene (or the embedded default scene) to OpenEXR and a PNG preview.
    Render(render_cmd::RenderArgs),
    /// Join the bands of frames rendered with `render --tile I/N`.
    Merge(merge_cmd::MergeArgs),
    /// Hand a shot to a render farm (Slurm, PBS, Open Job Description), or see what of it
    /// is done.
    Farm(farm_cmd::FarmArgs),
    /// Write the FFT ocean surface of each frame as an OBJ sequence.
    Ocean(ocean_cmd::OceanArgs),
    /// Scene-file helpers.
    Scene(SceneArgs),
    /// Benchmark the renderer (the production frame, the thesis's method side by side,
    /// scaling); see BENCHMARKS.md.
    Bench(bench_cmd::BenchArgs),
}

#[derive(clap::Args, Debug)]
struct SceneArgs {
    /// Print a complete scene file with every key, its meaning, units and default.
    #[arg(long)]
    example: bool,
    /// Check a scene file (parse and validate it, load its surface) without rendering.
    #[arg(long, value_name = "SCENE")]
    check: Option<std::path::PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render_cmd::run(args),
        Command::Merge(args) => merge_cmd::run(args),
        Command::Farm(args) => farm_cmd::run(args),
        Command::Ocean(args) => ocean_cmd::run(args),
        Command::Scene(args) => scene(args),
        Command::Bench(args) => bench_cmd::run_bench(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sunshaft: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn scene(args: SceneArgs) -> anyhow::Result<()> {
    if args.example {
        print!("{}", sunshaft::scene::file::EXAMPLE_SCENE);
        return Ok(());
    }
    if let Some(path) = args.check {
        // A shot is checked whole (its .chan camera, every file of an OBJ sequence), and its
        // first frame prepared.
        let desc = sunshaft::scene::file::load_scene(&path, &[])?;
        let shot = sunshaft::shot::Shot::new(desc, Default::default())?;
        let first = shot.frames.as_slice()[0];
        let scene = sunshaft::scene::Scene::load(shot.frame(first)?)?;
        for w in &scene.warnings {
            eprintln!("sunshaft: warning: {w}");
        }
        let frames = if shot.still { String::new() } else { format!(", {} frames {}", shot.frames.len(), shot.frames) };
        println!("{}: ok ({} triangles, {} beams{frames})", path.display(), scene.triangles, scene.beams.len());
        return Ok(());
    }
    anyhow::bail!("`sunshaft scene` needs --example or --check SCENE (see `sunshaft scene --help`)")
}
