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
    // Read and reduced in one pass: memory of the order of the figures, not of the run.
    let data = posture_io::read_run_plot(&args.input).map_err(|e| e.named("FILE.mcap"))?;
    let figures = posture_io::figures::render_data(&data)?;
    for p in posture_io::figures::Staged::write(&args.output, &figures)?.commit()? {
        crate::outln!("wrote {}", p.display());
    }
    Ok(())
}
