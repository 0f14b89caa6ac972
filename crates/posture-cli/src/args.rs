//! Command-line arguments (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use posture_sim::{BaseOfSupport, ControllerKind, EstimatorKind, NoiseInput, PlantKind};

/// Simulate how a human stands still: a double inverted pendulum (ankle and hip torques) with
/// sensory and motor delays, a Kalman predictor and an LQR or quartic-COP MPC (NQR) controller.
#[derive(Debug, Parser)]
#[command(name = "posture-cli", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The command of `posture-cli SUBCOMMAND ARGS...` (for the commands' unit tests; panics if
/// the line does not parse).
#[cfg(test)]
pub(crate) fn parse_command(subcommand: &str, args: &[&str]) -> Command {
    Cli::try_parse_from(
        ["posture-cli", subcommand]
            .into_iter()
            .chain(args.iter().copied()),
    )
    .expect("parses")
    .command
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the body, its linearization about upright (SI and dimensionless), the open-loop
    /// poles and mode shapes, and (with --dt) the zero-order-hold discretization.
    #[command(
        after_help = "Examples:\n  posture-cli linearize\n  posture-cli linearize --body winter --dt 0.01\n  posture-cli linearize --body-file me.toml --json > lin.json"
    )]
    Linearize(LinearizeArgs),
    /// Simulate the closed loop (plant, noise, delays, Kalman predictor, controller) and print
    /// the sway metrics, the stabilogram diffusion fit and solver statistics.
    #[command(after_help = SIMULATE_EXAMPLES)]
    Simulate(Box<SimulateArgs>),
    /// Draw the figures of a run written by `simulate --out FILE.mcap` as SVG files in DIR:
    /// COP (cop.svg), joint angles (angles.svg), torques (torques.svg) and the stabilogram
    /// diffusion function with its two-region fit (sdf.svg).
    #[command(
        after_help = "Examples:\n  posture-cli simulate --duration 120 --out run.mcap\n  posture-cli plot run.mcap -o figs"
    )]
    Plot(PlotArgs),
    /// Posturography of force-plate recordings (BDS text, CSV/TSV, C3D force platforms): 95%
    /// ellipse area, resultant speed and mean frequency, AP RMS/range/speed/frequency and the
    /// AP SDF fit; --plot draws the stabilogram and the SDF.
    #[command(after_help = crate::commands::analyze::EXAMPLES)]
    Analyze(crate::commands::analyze::AnalyzeArgs),
    /// List the built-in scenarios (`simulate --scenario NAME`).
    Scenarios,
    /// Poles of the LQR or LQG design of a scenario (--controller lqr|lqg; default the
    /// scenario's): open loop by block (pendulum, activation, delay), regulator, estimator
    /// and closed loop in 1/s; with --json the design matrices; with --plot the second
    /// paper's Figs. 3, 5 and 6 as SVG.
    #[command(
        after_help = "Examples:\n  posture-cli poles --scenario mihelj2003\n  posture-cli poles --scenario mihelj2003 --json > poles.json\n  posture-cli poles --scenario mihelj2003 --plot figs\n  posture-cli poles --controller lqr --body winter"
    )]
    Poles(Box<crate::commands::poles::PolesArgs>),
    /// Sweep a perturbation's magnitude for several controllers and print the strategy table
    /// (peak ankle and hip angles, COP excursion, hip/ankle ratio, falls). Takes the scenario
    /// flags of `simulate`; `--duration` is the perturbation's, `--run-duration` the run's.
    #[command(after_help = crate::commands::perturb::EXAMPLES)]
    Perturb(Box<crate::commands::perturb::PerturbArgs>),
    /// Fit a scenario's q, delay and noise (or other --params) to force-plate recordings: the
    /// AP stabilogram diffusion function, RMS and mean speed of the 10 Hz low-pass filtered
    /// COP, over seeds with common random numbers; writes the fitted scenario as TOML. Takes
    /// the scenario flags of `simulate` for the base scenario.
    #[command(after_help = crate::commands::fit::EXAMPLES)]
    Fit(Box<crate::commands::fit::FitArgs>),
    /// Reproduce every claim of both papers (Li, Levine & Loeb 2012; Mihelj, Munih & Ponikvar
    /// 2003) and the default scenario against the recordings: our number with its 95%
    /// interval over seeds and a verdict (reproduced, partly, not_reproduced, not_testable)
    /// under each condition; writes an HTML and Markdown report, results.json and the
    /// figures to -o DIR.
    #[command(after_help = crate::commands::reproduce::EXAMPLES)]
    Reproduce(Box<crate::commands::reproduce::ReproduceArgs>),
}

/// Arguments of `plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotArgs {
    /// MCAP file written by `posture-cli simulate --out`.
    #[arg(value_name = "FILE.mcap")]
    pub input: PathBuf,
    /// Directory for the SVG files (created if missing; files in it are replaced).
    #[arg(short = 'o', long, value_name = "DIR")]
    pub output: PathBuf,
}

const SIMULATE_EXAMPLES: &str = "Examples:
  posture-cli simulate                                  # the fitted young adult (LQR, 0.1 s delays, motor noise)
  posture-cli simulate --delay 0.2 --noise 0.1          # the paper's large-noise case: falls, and says why
  posture-cli simulate --plant linear --base-of-support ignore   # the paper's linear model, COP unchecked
  posture-cli simulate --controller lqr --delay 0.2 --json
  posture-cli simulate --plant nonlinear --initial-state 0.05,0,0,0 --csv run.csv
  posture-cli simulate --duration 120 --out run.mcap --plot figs   # open run.mcap in Foxglove
  posture-cli simulate --seeds 10 --noise 0.005 --delay 0.125 --dt 0.025 --q 15
  posture-cli simulate --scenario my.toml --seed 3

Units: times in s, angles in rad (degrees in the tables), noise and weights dimensionless
(the first paper's units: time / sqrt(L/g), torque / (M g L), COP / L).";

/// Which body to use.
#[derive(Debug, Clone, Args)]
pub struct BodyArgs {
    /// Body preset: li2012 (default; the first paper's Tables I-II), winter (Winter 2009
    /// anthropometry), mihelj2003 (the second paper's subject).
    #[arg(long, value_name = "PRESET", conflicts_with = "body_file")]
    pub body: Option<String>,
    /// Body from a TOML file: optional `preset = "..."` plus fields that override it.
    #[arg(long, value_name = "FILE.toml")]
    pub body_file: Option<PathBuf>,
    /// Subject height, m: the body is Winter's anthropometry (segment lengths, masses, centres
    /// of mass and inertias as fractions) scaled to --height and --mass.
    #[arg(long, value_name = "M", requires = "mass", conflicts_with_all = ["body", "body_file"], allow_negative_numbers = true)]
    pub height: Option<f64>,
    /// Subject mass, kg (with --height).
    #[arg(
        long,
        value_name = "KG",
        requires = "height",
        allow_negative_numbers = true
    )]
    pub mass: Option<f64>,
}

impl BodyArgs {
    /// Whether any flag chooses a body.
    pub fn given(&self) -> bool {
        self.body.is_some() || self.body_file.is_some() || self.height.is_some()
    }
}

/// Arguments of `linearize`.
#[derive(Debug, Clone, Args)]
pub struct LinearizeArgs {
    /// The body.
    #[command(flatten)]
    pub body: BodyArgs,
    /// Sampling interval in seconds: also print the exact zero-order-hold Abar, Bbar.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `simulate`. Every flag overrides the same field of `--scenario FILE` (or of
/// the built-in defaults).
#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// A built-in scenario (young-adult, the default; li2012, the first paper's conditions;
    /// `posture-cli scenarios` lists them) or a scenario file (TOML; the keys of `--json`'s
    /// `scenario` object). Flags override it.
    #[arg(long, value_name = "NAME|FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// The body.
    #[command(flatten)]
    pub body: BodyArgs,
    /// Sensory and motor delay, s (each; the loop delay is twice this). The paper's eq. (21).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub delay: Option<f64>,
    /// Sensory delay, s (overrides --delay for the sensory part). Default 0.1.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub sensory_delay: Option<f64>,
    /// Motor delay, s (overrides --delay for the motor part). Default 0.1.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub motor_delay: Option<f64>,
    /// Process-noise level sigma (dimensionless: the paper's ||epsilon|| at dt = 0.1 s for state
    /// noise, M g L for torque noise). Default: the scenario's (young-adult 0.0025, li2012 0.01).
    #[arg(long, value_name = "SIGMA", allow_negative_numbers = true)]
    pub noise: Option<f64>,
    /// Where the process noise enters: state (white, on the four states; li2012's) or torque
    /// (a band-limited joint torque whose stationary standard deviation is --noise, in M g L;
    /// the young-adult default's).
    #[arg(long, value_name = "WHERE")]
    pub noise_input: Option<NoiseInputArg>,
    /// Time constant of the first-order low-pass of the torque noise, s. Default: the
    /// scenario's (young-adult 30, otherwise 0.1).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub noise_tau: Option<f64>,
    /// Standard deviation of white noise on each delayed measurement (dimensionless). Default 0.
    #[arg(long, value_name = "SIGMA", allow_negative_numbers = true)]
    pub sensor_noise: Option<f64>,
    /// Controller: nqr (quartic COP MPC; li2012's), lqr (the young-adult default's) or lqg (the
    /// second paper's).
    #[arg(long, value_name = "KIND")]
    pub controller: Option<ControllerArg>,
    /// COP weight q (dimensionless). Default: the scenario's (young-adult 4, li2012 10).
    #[arg(long, value_name = "Q", allow_negative_numbers = true)]
    pub q: Option<f64>,
    /// Ankle-torque weight r1. Default 1.
    #[arg(long, value_name = "R1", allow_negative_numbers = true)]
    pub r1: Option<f64>,
    /// Hip-torque weight r2. Default 1.
    #[arg(long, value_name = "R2", allow_negative_numbers = true)]
    pub r2: Option<f64>,
    /// Even power p of the NQR's COP cost q COP^p. Default 4.
    #[arg(long, value_name = "P", allow_negative_numbers = true)]
    pub cop_power: Option<u32>,
    /// NQR look-ahead, s. Default 4.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub horizon: Option<f64>,
    /// Sampling interval, s. Default 0.01; must divide the delays.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Simulated duration, s. Default 60.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Plant: nonlinear (default; RK4, can fall) or linear (the paper's).
    #[arg(long, value_name = "KIND")]
    pub plant: Option<PlantArg>,
    /// The COP leaving the foot: check (default; a fall on both plants) or ignore (the linear
    /// plant goes on, as the paper did).
    #[arg(long, value_name = "WHAT")]
    pub base_of_support: Option<BaseOfSupportArg>,
    /// Estimator: kalman (default) or exact (delayed measurement taken as exact).
    #[arg(long, value_name = "KIND")]
    pub estimator: Option<EstimatorArg>,
    /// Seed of the noise generator. Default 0.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Initial state theta1,theta2,theta1_dot,theta2_dot (rad, rad/s). Default 0,0,0,0.
    /// Exactly four numbers; given once (a repeated flag is an error).
    #[arg(
        long,
        value_name = "TH1,TH2,TH1DOT,TH2DOT",
        allow_hyphen_values = true,
        value_parser = parse_initial_state
    )]
    pub initial_state: Option<[f64; 4]>,
    /// Run an ensemble of N seeds (seed, seed+1, ...) in parallel and report mean and spread.
    #[arg(long, value_name = "N")]
    pub seeds: Option<usize>,
    /// Worker threads for --seeds (0 = one per core).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub threads: usize,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the trajectory as CSV to FILE (written to a temporary name, renamed when complete).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the run as MCAP to FILE (JSON messages with JSON Schemas, a stick figure for
    /// Foxglove's 3D panel, the scenario and summary as metadata). Streamed; written to a
    /// temporary name and renamed when complete. Ctrl-C ends the run early and keeps the file,
    /// marked truncated. The name must end in `.mcap` or have no extension (`run.csv` is
    /// refused: use --csv for CSV).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Draw the run's figures as SVG files in DIR (cop.svg, angles.svg, torques.svg, sdf.svg),
    /// as `posture-cli plot` does.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Muscle activation for the LQR: `on` puts a first-order activation (time constant
    /// `--activation-tau`) between the delayed command and the joint torque, with the motor
    /// noise on the command; the LQR and its Kalman predictor model it. The LQG always has
    /// it; the NQR has none: `--controller nqr` turns it off, and `--activation on` with it is
    /// an error. Default: the scenario's (on in the default scenario, off in li2012).
    #[arg(long, value_name = "on|off")]
    pub activation: Option<Switch>,
    /// Muscle activation time constant, s (LQG, and LQR with `--activation on`; the plant
    /// applies it, the design models it). Default 0.1.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub activation_tau: Option<f64>,
    /// LQG: order of the Pade approximation of the delay in the design model (1-10; the plant
    /// applies the true delay). Default 4.
    #[arg(long, value_name = "N")]
    pub pade_order: Option<usize>,
    /// A deterministic perturbation `CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]`
    /// (channel ankle|hip (N m) or platform (support acceleration, m/s^2); kind
    /// pulse|step|ramp|sine, FREQ_HZ for a sine), e.g. ankle:pulse:30:1.0:0.2. Repeatable;
    /// replaces the scenario file's `[[perturbation]]` tables. The summary then has `response`.
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    pub perturb: Vec<String>,
}

/// `--initial-state`: the library's parser (`posture_sim::limits::parse_state`).
fn parse_initial_state(text: &str) -> Result<[f64; 4], String> {
    posture_sim::limits::parse_state("--initial-state", text).map_err(|e| match e {
        posture_sim::SimError::InvalidParameter(posture_sim::InvalidParameter {
            valid, ..
        }) => valid,
        e => e.to_string(),
    })
}

/// `--controller`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Receding-horizon MPC with the quartic COP cost (the first paper's NQR).
    Nqr,
    /// Infinite-horizon LQR with the quadratic COP cost.
    Lqr,
    /// The second paper's continuous-time LQG (activation + Pade delay model, Kalman-Bucy
    /// observer on angles, rates and ankle torque).
    Lqg,
}

/// `--noise-input`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NoiseInputArg {
    /// White noise on the four dimensionless states (the paper's).
    State,
    /// Joint-torque noise.
    Torque,
}

/// `--plant`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantArg {
    /// The linear discrete model (the paper's).
    Linear,
    /// The full nonlinear dynamics (RK4); it can fall.
    Nonlinear,
}

/// An on/off switch (`--activation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

impl From<Switch> for bool {
    fn from(v: Switch) -> Self {
        v == Switch::On
    }
}

/// `--estimator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    /// Steady-state Kalman filter, then the exact predictor.
    Kalman,
    /// The delayed measurement taken as exact, then the exact predictor.
    Exact,
}

impl From<ControllerArg> for ControllerKind {
    fn from(v: ControllerArg) -> Self {
        match v {
            ControllerArg::Nqr => Self::Nqr,
            ControllerArg::Lqr => Self::Lqr,
            ControllerArg::Lqg => Self::Lqg,
        }
    }
}

impl From<NoiseInputArg> for NoiseInput {
    fn from(v: NoiseInputArg) -> Self {
        match v {
            NoiseInputArg::State => Self::State,
            NoiseInputArg::Torque => Self::Torque,
        }
    }
}

impl From<PlantArg> for PlantKind {
    fn from(v: PlantArg) -> Self {
        match v {
            PlantArg::Linear => Self::Linear,
            PlantArg::Nonlinear => Self::Nonlinear,
        }
    }
}

impl From<EstimatorArg> for EstimatorKind {
    fn from(v: EstimatorArg) -> Self {
        match v {
            EstimatorArg::Kalman => Self::Kalman,
            EstimatorArg::Exact => Self::Exact,
        }
    }
}

/// `--base-of-support`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BaseOfSupportArg {
    /// The COP leaving the foot is a fall on both plants.
    Check,
    /// The linear plant continues past the foot's edge (the paper's simulations).
    Ignore,
}

impl From<BaseOfSupportArg> for BaseOfSupport {
    fn from(v: BaseOfSupportArg) -> Self {
        match v {
            BaseOfSupportArg::Check => Self::Check,
            BaseOfSupportArg::Ignore => Self::Ignore,
        }
    }
}
