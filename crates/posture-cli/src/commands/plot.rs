//! `posture-cli plot FILE.mcap -o DIR`: the figures of a run written by `simulate --out`,
//! read and drawn by `posture-io`.

/// `posture-cli plot`.
pub fn run(args: &crate::args::PlotArgs) -> anyhow::Result<()> {
    posture_io::check_output_dir("--output", &args.output)?;
    let outputs: Vec<(&str, std::path::PathBuf)> = posture_io::figures::FIGURES
        .iter()
        .map(|f| ("--output", args.output.join(f)))
        .collect();
    crate::output_paths::distinct(&[("FILE.mcap", args.input.clone())], &outputs)?;
    let run = posture_io::read_run(&args.input).map_err(|e| e.named("FILE.mcap"))?;
    for p in posture_io::write_figures("--output", &args.output, &run)? {
        crate::outln!("wrote {}", p.display());
    }
    Ok(())
}
