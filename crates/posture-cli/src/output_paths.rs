//! Checks of the output paths of a command, before it runs: every output usable (its
//! directory exists and accepts files; an MCAP file is a regular file), and none of them an
//! input or another output (canonical paths compared, symbolic links followed).

use std::path::{Path, PathBuf};

use posture_sim::NAMED_SCENARIOS;

use crate::args::SimulateArgs;

/// The input files of `simulate`: the scenario file (not a built-in name) and the body file.
fn simulate_inputs(a: &SimulateArgs) -> Vec<(&'static str, PathBuf)> {
    let mut v = Vec::new();
    if let Some(p) = &a.scenario {
        let named = !p.exists() && NAMED_SCENARIOS.iter().any(|(n, _)| p.as_os_str() == *n);
        if !named {
            v.push(("--scenario", p.clone()));
        }
    }
    if let Some(p) = &a.body.body_file {
        v.push(("--body-file", p.clone()));
    }
    v
}

/// Every output of `simulate` usable and distinct from the inputs and from each other.
pub fn check_simulate_outputs(a: &SimulateArgs) -> anyhow::Result<()> {
    if let Some(p) = &a.csv {
        posture_io::check_output_file("--csv", p)?;
    }
    if let Some(p) = &a.out {
        posture_io::check_seekable_output_file("--out", p)?;
    }
    if let Some(d) = &a.plot {
        posture_io::check_output_dir("--plot", d)?;
    }
    let mut outputs: Vec<(&str, PathBuf)> = Vec::new();
    if let Some(p) = &a.csv {
        outputs.push(("--csv", p.clone()));
    }
    if let Some(p) = &a.out {
        outputs.push(("--out", p.clone()));
    }
    if let Some(d) = &a.plot {
        outputs.push(("--plot", d.clone()));
        for f in posture_io::figures::FIGURES {
            outputs.push(("--plot", d.join(f)));
        }
    }
    distinct(&simulate_inputs(a), &outputs)?;
    if let Some(p) = &a.out {
        check_mcap_name(p)?;
    }
    Ok(())
}

/// `--out` must pass [`posture_io::check_mcap_output`] (the one rule of the CLI's `--out` and
/// Python's `write_mcap`: a regular file named `*.mcap` or without an extension); a refused
/// name gets the CLI's hint that CSV is `--csv`.
fn check_mcap_name(p: &Path) -> anyhow::Result<()> {
    posture_io::check_mcap_output("--out", p)
        .map_err(|e| crate::InputError(format!("{e}; use --csv FILE for CSV")).into())
}

/// `outputs` distinct from `inputs` and from each other ([`posture_io::check_distinct`]).
pub fn distinct(inputs: &[(&str, PathBuf)], outputs: &[(&str, PathBuf)]) -> anyhow::Result<()> {
    let ins: Vec<(&str, &Path)> = inputs.iter().map(|(n, p)| (*n, p.as_path())).collect();
    let outs: Vec<(&str, &Path)> = outputs.iter().map(|(n, p)| (*n, p.as_path())).collect();
    posture_io::check_distinct(&ins, &outs)?;
    Ok(())
}
