//! `posture-cli analyze`: posturography of force-plate recordings (no numerics here: the
//! readers are posture-io's, the metrics posture-metrics').

use crate::cell::Fixed;
use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use posture_io::forceplate::{
    analyze_recording, detect_format, read_bds, read_c3d, read_table, CopColumns, CopRecording,
    Delimiter, FileFormat, LengthUnit, RateSource, TableOptions, TrialAnalysis,
};

use crate::InputError;
use posture_io::AtomicFile;

/// Examples of `analyze --help`.
pub const EXAMPLES: &str = "Examples:
  posture-cli analyze data/bds/BDS00001.txt --json
  posture-cli analyze data/bds/BDS0000[1-3].txt --plot figs     # figs/BDS00001_stabilogram.svg, figs/BDS00001_sdf.svg, ...
  posture-cli analyze trial.csv --cop-ap copx --cop-ml copy --units cm --rate 100
  posture-cli analyze trial.c3d                                  # force platform 1 (type 2 or 4), AP = plate x
  posture-cli analyze walkway.c3d --plate 2 --csv summary.csv";

/// Arguments of `analyze`.
#[derive(Debug, Clone, Args)]
pub struct AnalyzeArgs {
    /// Force-plate recordings.
    #[arg(value_name = "FILE", required = true)]
    pub files: Vec<PathBuf>,
    /// File format (default: c3d for `.c3d` files or a C3D header, bds for a file whose first
    /// line is the BDS header, else csv for `.csv` files and tsv otherwise).
    #[arg(long, value_enum)]
    pub format: Option<FileFormat>,
    /// AP COP column (csv/tsv).
    #[arg(long, value_name = "COL", requires = "cop_ml", conflicts_with_all = ["forces", "moments"])]
    pub cop_ap: Option<String>,
    /// ML COP column (csv/tsv).
    #[arg(long, value_name = "COL", requires = "cop_ap")]
    pub cop_ml: Option<String>,
    /// Force columns FX,FY,FZ (N) in the plate frame with x AP (csv/tsv): three names, comma
    /// separated.
    #[arg(long, value_name = "FX,FY,FZ", value_parser = three_names("--forces"), requires = "moments")]
    pub forces: Option<[String; 3]>,
    /// Moment columns MX,MY,MZ (N m) about the plate origin (csv/tsv): three names, comma
    /// separated.
    #[arg(long, value_name = "MX,MY,MZ", value_parser = three_names("--moments"), requires = "forces")]
    pub moments: Option<[String; 3]>,
    /// Position DX,DY,DZ (m) of the COP reference point on the plate surface relative to the
    /// moment origin (with --forces): three numbers, comma separated.
    #[arg(
        long,
        value_name = "DX,DY,DZ",
        allow_hyphen_values = true,
        value_parser = parse_offset,
        requires = "forces"
    )]
    pub origin_offset: Option<[f64; 3]>,
    /// Unit of the COP columns (csv/tsv) [default: mm].
    #[arg(long, value_enum)]
    pub units: Option<LengthUnit>,
    /// Time column (s); default: the first column whose name starts with "time".
    #[arg(long, value_name = "COL")]
    pub time: Option<String>,
    /// Sampling rate, Hz (instead of a time column).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write one CSV row per trial to this file.
    #[arg(long, value_name = "OUT")]
    pub csv: Option<PathBuf>,
    /// Force platform of C3D files, 1-based (default 1; the file's FORCE_PLATFORM:USED is the
    /// largest).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub plate: Option<u16>,
    /// Draw per trial DIR/STEM_stabilogram.svg (AP and ML COP against time, the ML-AP plane
    /// with the 95% prediction ellipse) and DIR/STEM_sdf.svg (the AP SDF with its fit).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// `--forces`/`--moments`: three comma-separated column names, as documented.
fn three_names(flag: &'static str) -> impl Fn(&str) -> Result<[String; 3], String> + Clone {
    move |text: &str| {
        let v: Vec<String> = text.split(',').map(|c| c.trim().to_string()).collect();
        match <[String; 3]>::try_from(v) {
            Ok(names) if names.iter().all(|n| !n.is_empty()) => Ok(names),
            _ => Err(format!(
                "{flag} takes three column names separated by commas, e.g. Fx,Fy,Fz"
            )),
        }
    }
}

/// `--origin-offset`: three comma-separated numbers, m.
fn parse_offset(text: &str) -> Result<[f64; 3], String> {
    let v: Result<Vec<f64>, _> = text.split(',').map(|c| c.trim().parse::<f64>()).collect();
    match v.ok().map(<[f64; 3]>::try_from) {
        Some(Ok(d)) if d.iter().all(|x| x.is_finite()) => Ok(d),
        _ => Err(
            "--origin-offset takes three finite numbers (m) separated by commas, e.g. 0,0,-0.04"
                .into(),
        ),
    }
}

/// The reading options given, as `(flag, value, table option)` (a table option is one of
/// csv/tsv; the other is C3D's `--plate`).
fn given_options(a: &AnalyzeArgs) -> Vec<(&'static str, String, bool)> {
    let mut v = Vec::new();
    let mut push = |flag, value: Option<String>, table| {
        if let Some(value) = value {
            v.push((flag, value, table));
        }
    };
    push("--cop-ap", a.cop_ap.clone(), true);
    push("--cop-ml", a.cop_ml.clone(), true);
    push("--forces", a.forces.as_ref().map(|f| f.join(",")), true);
    push("--moments", a.moments.as_ref().map(|m| m.join(",")), true);
    push(
        "--origin-offset",
        a.origin_offset
            .map(|d| d.map(|x| posture_core::Num(x).to_string()).join(",")),
        true,
    );
    push(
        "--units",
        a.units.map(|u| format!("{u:?}").to_lowercase()),
        true,
    );
    push("--time", a.time.clone(), true);
    push("--rate", a.rate.map(|r| r.to_string()), true);
    push("--plate", a.plate.map(|p| p.to_string()), false);
    v
}

fn table_options(a: &AnalyzeArgs, delimiter: Delimiter) -> anyhow::Result<TableOptions> {
    let columns = match (&a.cop_ap, &a.cop_ml, &a.forces, &a.moments) {
        (Some(ap), Some(ml), _, _) => CopColumns::Cop {
            ap: ap.clone(),
            ml: ml.clone(),
            units: a.units.unwrap_or(LengthUnit::Mm),
        },
        (_, _, Some(f), Some(m)) => CopColumns::ForcesMoments {
            forces: f.clone(),
            moments: m.clone(),
            origin_offset_m: a.origin_offset.unwrap_or([0.0; 3]),
        },
        _ => return Err(InputError(
            "csv/tsv input needs --cop-ap COL --cop-ml COL or --forces FX,FY,FZ --moments MX,MY,MZ"
                .into(),
        )
        .into()),
    };
    let rate = match a.rate {
        Some(r) => RateSource::Fixed(r),
        None => RateSource::TimeColumn(a.time.clone()),
    };
    Ok(TableOptions {
        delimiter,
        columns,
        rate,
    })
}

/// The rate column: two decimals in the everyday range, else e-notation (a `--rate 1e308`
/// is not printed as 309 digits).
fn rate_cell(rate_hz: f64) -> String {
    if (1e-2..1e7).contains(&rate_hz) {
        format!("{rate_hz:.2}")
    } else {
        posture_core::Num(rate_hz).to_string()
    }
}

/// Run `analyze`.
pub fn run(a: &AnalyzeArgs) -> anyhow::Result<()> {
    let mut outputs: Vec<(&str, PathBuf)> = Vec::new();
    if let Some(out) = &a.csv {
        posture_io::check_output_file("--csv", out)?;
        outputs.push(("--csv", out.clone()));
    }
    if let Some(dir) = &a.plot {
        posture_io::check_output_dir("--plot", dir)?;
        outputs.push(("--plot", dir.clone()));
        for f in &a.files {
            for name in posture_io::figures::recording::figure_names(f) {
                outputs.push(("--plot", dir.join(name)));
            }
        }
    }
    if !outputs.is_empty() {
        let inputs: Vec<(&str, PathBuf)> = a.files.iter().map(|f| ("FILE", f.clone())).collect();
        crate::output_paths::distinct(&inputs, &outputs)?;
    }
    let formats: Vec<FileFormat> = a
        .files
        .iter()
        .map(|f| a.format.unwrap_or_else(|| detect_format(f)))
        .collect();
    // Every reading option must apply to every file's format (never silently ignored).
    let given = given_options(a);
    for (f, &fmt) in a.files.iter().zip(&formats) {
        posture_io::forceplate::check_file(f)?;
        for (flag, value, table) in &given {
            posture_io::forceplate::check_option_applies(f, fmt, flag, value, *table)?;
        }
    }
    let mut recordings: Vec<(CopRecording, TrialAnalysis)> = Vec::with_capacity(a.files.len());
    for (f, fmt) in a.files.iter().zip(&formats) {
        let rec = match fmt {
            FileFormat::Bds => read_bds(f)?,
            FileFormat::Csv => read_table(f, &table_options(a, Delimiter::Comma)?)?,
            FileFormat::Tsv => read_table(f, &table_options(a, Delimiter::Tab)?)?,
            FileFormat::C3d => read_c3d(f, usize::from(a.plate.unwrap_or(1)))?,
        };
        let t = analyze_recording(&rec)?;
        recordings.push((rec, t));
    }
    // Every figure rendered and written under a temporary name before any output is renamed
    // into place.
    let staged = match &a.plot {
        Some(dir) => Some(posture_io::figures::recording::stage_recording_figures(
            "--plot",
            dir,
            &recordings,
        )?),
        None => None,
    };
    let trials: Vec<TrialAnalysis> = recordings.into_iter().map(|(_, t)| t).collect();
    if let Some(out) = &a.csv {
        let mut file = AtomicFile::create(out)?;
        let w = file.writer();
        writeln!(w, "file,n,rate_hz,area_cm2,mean_speed_cm_s,mean_freq_hz,ap_rms_mm,ap_range_mm,ap_mean_speed_mm_s,ap_mean_freq_hz,critical_time_s,critical_msd_mm2,d_short_mm2_s,d_long_mm2_s")?;
        for t in &trials {
            let s = t.sdf_ap;
            let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
            writeln!(
                w,
                "\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},{}",
                t.file.replace('"', "\"\""),
                t.n,
                t.rate_hz,
                t.cop.area_cm2,
                t.cop.mean_speed_cm_s,
                t.cop.mean_freq_hz,
                t.ap.rms_mm,
                t.ap.range_mm,
                t.ap.mean_speed_mm_s,
                t.ap.mean_freq_hz,
                opt(s.map(|s| s.critical_time_s)),
                opt(s.map(|s| s.critical_msd_mm2)),
                opt(s.map(|s| s.d_short_mm2_s)),
                opt(s.map(|s| s.d_long_mm2_s)),
            )?;
        }
        file.commit()
            .with_context(|| format!("cannot write {}", out.display()))?;
    }
    if let Some(staged) = staged {
        staged.commit()?;
    }
    if a.json {
        crate::outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "trials": trials }))?
        );
    } else {
        crate::outln!(
            "{:<28} {:>6} {:>7} {:>9} {:>9} {:>8} | {:>7} {:>8} {:>9} {:>8} | {:>6} {:>9} {:>8} {:>8}",
            "file", "n", "rate", "area", "speed", "mfreq", "AP rms", "range", "speed", "mfreq",
            "tc", "msd_c", "Ds", "Dl"
        );
        crate::outln!(
            "{:<28} {:>6} {:>7} {:>9} {:>9} {:>8} | {:>7} {:>8} {:>9} {:>8} | {:>6} {:>9} {:>8} {:>8}",
            "", "", "Hz", "cm2", "cm/s", "Hz", "mm", "mm", "mm/s", "Hz", "s", "mm2", "mm2/s", "mm2/s"
        );
        for t in &trials {
            let name = std::path::Path::new(&t.file)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| t.file.clone());
            let sdf = match t.sdf_ap {
                Some(s) => format!(
                    "{:>6} {:>9} {:>8} {:>8}",
                    Fixed(s.critical_time_s, 2),
                    Fixed(s.critical_msd_mm2, 3),
                    Fixed(s.d_short_mm2_s, 3),
                    Fixed(s.d_long_mm2_s, 3)
                ),
                None => format!("{:>6} {:>9} {:>8} {:>8}", "-", "-", "-", "-"),
            };
            crate::outln!(
                "{:<28} {:>6} {:>7} {:>9} {:>9} {:>8} | {:>7} {:>8} {:>9} {:>8} | {sdf}",
                name,
                t.n,
                rate_cell(t.rate_hz),
                Fixed(t.cop.area_cm2, 4),
                Fixed(t.cop.mean_speed_cm_s, 4),
                Fixed(t.cop.mean_freq_hz, 4),
                Fixed(t.ap.rms_mm, 3),
                Fixed(t.ap.range_mm, 3),
                Fixed(t.ap.mean_speed_mm_s, 3),
                Fixed(t.ap.mean_freq_hz, 4)
            );
        }
    }
    Ok(())
}
