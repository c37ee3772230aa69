//! The command line: every flag, with help that teaches.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::input::FrameArgs;

#[derive(Parser, Debug)]
#[command(
    name = "siana",
    version,
    about = "Gait metrics from one IMU on the instep of the right shoe",
    long_about = "Gait metrics from one 6-DoF IMU (accelerometer + gyroscope) laced on the instep \
of the right shoe, following the SIANA Motion thesis (2022): in-place calibration from a standing \
rest, gait events (right landing, right toe-off, left landing), the foot's orientation and motion \
(by default an error-state Kalman filter with stance updates and an RTS smoother; the thesis's \
Madgwick filter with --method seed), and the 14 metrics per stride and in total.\n\n\
Input is a CSV file with the columns acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z (time_s optional, \
other columns ignored). Start the recording with a few seconds standing still.",
    after_help = "Examples:\n  \
siana analyze run.csv                              device format (mG, mdeg/s, 400 Hz)\n  \
siana analyze walk.csv --preset pyshoe --json out.json --csv strides.csv\n  \
siana calibrate rest.csv --out calib.json && siana analyze run.csv --calibration calib.json --mass 70\n  \
siana analyze run.csv --mass 70 --report run.html  one HTML page with the plots\n  \
siana analyze season/ --out-dir out/               a batch: out/NAME.json, out/summary.csv\n  \
siana completions bash                             a completion script (where it goes: siana completions --help)\n\n\
Input formats: docs/input.md; output keys: docs/output.md; metrics: docs/metrics.md.\n\
Exit codes: 0 success, 2 bad usage or bad input, 1 internal error."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

// Parsed once per run: the size difference of the variants does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Compute events and the 14 gait metrics of a recording (or a batch).
    #[command(after_help = ANALYZE_EXAMPLES)]
    Analyze(AnalyzeArgs),
    /// Calibrate the sensor from a standing rest and save the calibration.
    #[command(after_help = "Examples:\n  \
siana calibrate rest.csv --out calib.json\n  \
siana calibrate walk.csv --preset pyshoe --rest 0:4 --out calib.json\n  \
siana analyze run.csv --calibration calib.json --mass 70")]
    Calibrate(CalibrateArgs),
    /// Compare an analysis (`analyze --json`) with a reference: events,
    /// metrics, detection rates, Bland–Altman.
    #[command(
        after_help = "Matching: each reference event takes at most one detected event of its kind within \
±--tolerance-s (optimal one-to-one: most pairs, then least total |Δt|); a detected stride matches the \
reference stride whose swing it contains, and no other. pyshoe references bound events (between the \
still periods) and are used for detection counts only. Statistics: n, RMSE and bias of detected − \
reference, ICC(2,1) and ICC(3,1) (Shrout & Fleiss 1979), Bland–Altman mean ± 1.96 SD; sensitivity \
TP/(TP+FN), precision TP/(TP+FP), and specificity = share of the gaps between reference events with \
no false detection.\n\nExamples:\n  \
siana analyze run.csv --json run.json && siana evaluate run.json --reference run.truth.json\n  \
siana evaluate walk.json --reference TRIAL.reference.csv --plots plots/\n  \
siana evaluate right.json --reference right_foot.reference.csv --left-reference left_foot.reference.csv"
    )]
    Evaluate(EvaluateArgs),
    /// Simulate a recording with exact truth (PREFIX.csv + PREFIX.truth.json).
    #[command(
        after_help = "The model (docs/simulator.md): a rigid foot with heel, mid-foot or forefoot landing, foot-flat, \
push-off about the forefoot and swing; specific force and angular rate derived from the motion; landing \
vibrations; sensor scale/cross-axis/bias/noise/quantisation/saturation; a mounting tilt; rests at both \
ends. Deterministic per --seed.\n\nExamples:\n  \
siana simulate --out sim/run --speed 3.5 --strides 40\n  \
siana simulate --out sim/walk --speed 1.2 --preset pyshoe --turn 10:4:180\n  \
siana analyze sim/run.csv --json sim/run.json && siana evaluate sim/run.json --reference sim/run.truth.json"
    )]
    Simulate(SimulateArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    #[command(after_help = COMPLETIONS_EXAMPLES)]
    Completions(CompletionsArgs),
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Output prefix: writes PREFIX.csv and PREFIX.truth.json.
    #[arg(long, value_name = "PREFIX")]
    pub out: PathBuf,
    /// Running/walking speed, m/s (about 1 walking to 5 running).
    #[arg(long, value_name = "M_S", default_value_t = 3.0)]
    pub speed: f64,
    /// Number of strides.
    #[arg(long, value_name = "N", default_value_t = 20)]
    pub strides: usize,
    /// Seed of every random choice (same seed, same files).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Format of the recording (units, axes, rate).
    #[arg(long, value_enum, default_value = "siana")]
    pub preset: crate::input::Preset,
    /// Sample rate in Hz (default: the preset's).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Runner's mass for the truth's forces, energy and power, kg.
    #[arg(long, value_name = "KG", default_value_t = 70.0)]
    pub mass: f64,
    /// Pitch of the sensor on the instep, degrees (negative: forward axis
    /// tilted down) [default: the simulator's −10°].
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub mount_pitch: Option<f64>,
    /// A perfect sensor: no scale, cross-axis, bias, noise, quantisation or
    /// saturation (isolates the algorithm's own error).
    #[arg(long)]
    pub ideal: bool,
    /// No landing vibrations.
    #[arg(long)]
    pub no_impacts: bool,
    /// Never still: no standing at either end and no slower strides
    /// starting or stopping (the analysis then calibrates from the gait).
    #[arg(long)]
    pub no_rest: bool,
    /// Gyroscope full scale, degrees/s (≥ 10): readings clip at ±DPS, as a
    /// sensor with a smaller range than the default 2000 °/s would (a
    /// running foot's swing reaches 570–1150 °/s, 10–20 rad/s).
    #[arg(long, value_name = "DPS")]
    pub gyro_range: Option<f64>,
    /// The right step's share of the stride (0.4–0.6; 0.5 symmetric, 0.45
    /// a limp with step-time symmetry index −20 %).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.5)]
    pub step_fraction: f64,
    /// Grade of the ground, % (rise over run; 5 = uphill, −5 = downhill;
    /// within ±45 %): each landing is higher (lower) than the last by the
    /// grade times the distance run; the foot stays level in stance.
    #[arg(
        long,
        value_name = "PCT",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub grade: f64,
    /// A turn: FIRST_STRIDE:STRIDES:DEGREES (positive to the left); repeatable.
    #[arg(long, value_name = "FIRST:N:DEG", allow_hyphen_values = true)]
    pub turn: Vec<String>,
    /// How the foot lands: heel (rear-foot), mid-foot or fore-foot strike
    /// [default: heel below 3.5 m/s, mid-foot from 3.5 m/s].
    #[arg(long, value_enum, value_name = "STYLE")]
    pub landing: Option<LandingArg>,
    /// Height of the sensor above the loaded sole, m: the lever of the
    /// stance's roll over heel and forefoot [default: 0.065].
    #[arg(long, value_name = "M")]
    pub sensor_height: Option<f64>,
    /// Scale of the landing vibrations' frequencies (1: components near 50,
    /// 85 and 120 Hz; 0.6 and 1.25 span a shoe ringing at 30–150 Hz).
    #[arg(long, value_name = "FACTOR", default_value_t = 1.0)]
    pub vibration_scale: f64,
    /// The IMU's anti-alias low-pass, −3 dB point as a fraction of --rate
    /// (0.405: Bosch BMI160's normal filter mode); 0 for an ideal sampler
    /// that aliases the landing vibrations above the Nyquist rate.
    #[arg(long, value_name = "FRACTION", default_value_t = siana_lab::sim::BMI160_BANDWIDTH_FRACTION)]
    pub anti_alias: f64,
    /// A loose strap: after each landing the sensor wobbles by up to MM
    /// millimetres at HZ (e.g. 2:30), decaying in ≈ 0.1 s.
    #[arg(long, value_name = "MM:HZ")]
    pub strap: Option<String>,
    /// Instead of a gait, a multi-pose calibration recording (for `siana
    /// calibrate --poses`): N static poses of random attitude drawn from
    /// --seed, each held 3 s and turned to the next in 1.5 s, measured with
    /// the same sensor errors as the gait of the same flags; writes
    /// PREFIX.csv and PREFIX.poses.json (the poses and the errors).
    #[arg(long, value_name = "N")]
    pub poses: Option<usize>,
}

/// Reference file formats for `evaluate` (defined with the reader in the
/// library, so the Python package shares them).
pub use siana_cli::reference::ReferenceFormat as ReferenceFormatArg;

#[derive(Args, Debug)]
pub struct EvaluateArgs {
    /// Analysis written by `siana analyze --json`.
    pub analysis: PathBuf,
    /// Reference file (truth JSON, pyshoe or gaitmap reference CSV).
    #[arg(long, value_name = "FILE")]
    pub reference: PathBuf,
    /// Format of the reference (default: told from the file).
    #[arg(long, value_enum)]
    pub reference_format: Option<ReferenceFormatArg>,
    /// gaitmap only: the other foot's reference, for left-landing times.
    #[arg(long, value_name = "FILE")]
    pub left_reference: Option<PathBuf>,
    /// Half-width of the window in which a detected event may match a reference event, s.
    #[arg(long, value_name = "S", default_value_t = 0.25)]
    pub tolerance_s: f64,
    /// Write the evaluation as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write Bland–Altman plots (SVG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
}

/// Accelerometer solver for K_A (SPEC eq. 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AccSolverArg {
    /// Closed form: shortest-arc rotation × least-squares scale, the similarity closest to identity (fast).
    ClosedForm,
    /// QHAdam iterations from identity, as the thesis does (slow).
    Qhadam,
}

/// The simulated landing (`siana simulate --landing`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LandingArg {
    /// Heel first, then a foot slap to flat.
    Heel,
    /// Nearly flat, flat within a few tens of ms.
    MidFoot,
    /// The ball of the foot first, nose-down; the heel drops after (no heel roll).
    #[value(alias = "forefoot")]
    ForeFoot,
}

/// Algorithm variants (`--method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The 2022 thesis, reproduced faithfully.
    Seed,
    /// Thesis calibration and events; zero-velocity-aided strapdown over the
    /// whole recording (ZUPT + linear de-drift, dynamic-β Madgwick).
    Zupt,
    /// Events read inside each gait cycle of the sagittal angular rate, and
    /// the Kalman trajectory (error-state Kalman filter with a velocity
    /// update in every stance that expects the foot's roll about its ground
    /// pivot, RTS smoother): the most accurate method.
    GyroZupt,
    /// Thesis calibration and events with the Kalman trajectory.
    Kalman,
}

/// Stride boundaries (`--stride-boundary`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StrideBoundaryArg {
    /// Landing to landing, `[D_o(i), D_o(i+1))`.
    InitialContact,
    /// Mid-stance to mid-stance (zero-velocity instants).
    MidStance,
}

/// Flags of the calibration stage shared by `analyze` and `calibrate`.
#[derive(Args, Debug, Clone)]
pub struct CalibrationArgs {
    /// Rest period to calibrate from, in seconds (default: detected within
    /// the first 10 s).
    #[arg(long, value_name = "START_S:END_S", allow_hyphen_values = true)]
    pub rest: Option<String>,
    /// Solver for the accelerometer matrix K_A (eq. 12): the closed form
    /// (≈ 0.4 ms for a 10 s rest at 400 Hz, docs/performance.md) or the thesis's QHAdam.
    #[arg(
        long = "calibration-solver",
        visible_alias = "acc-solver",
        value_enum,
        value_name = "SOLVER",
        default_value = "closed-form"
    )]
    pub acc_solver: AccSolverArg,
    /// Seed of the random windows of the gyroscope calibration (same seed, same output).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
}

#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Recording (CSV, or a NumPy .npy array of the same columns); several
    /// files or directories (their *.csv and *.npy recordings) make a batch
    /// run, which needs --out-dir;
    /// `-` reads standard input (with --stream).
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Analyse in bounded memory as the samples arrive (the on-device
    /// driver): one JSON line per stride the moment it completes, then a
    /// summary line (docs/streaming.md).
    #[arg(long)]
    pub stream: bool,
    #[command(flatten)]
    pub frame: FrameArgs,
    #[command(flatten)]
    pub calibration: CalibrationArgs,
    /// Algorithm variant: `gyro-zupt` (default) is the most accurate;
    /// `seed` reproduces the 2022 thesis faithfully.
    #[arg(long, value_enum, default_value = "gyro-zupt")]
    pub method: MethodArg,
    /// Where strides start and end: `initial-contact` (landing to landing,
    /// as the thesis) or `mid-stance` (between the zero-velocity instants
    /// of consecutive stances, as mocap references; needs a method with
    /// stance detection: gyro-zupt or kalman).
    #[arg(long, value_enum, default_value = "initial-contact")]
    pub stride_boundary: StrideBoundaryArg,
    /// How the sensor sits on the foot about the vertical. `auto` (the
    /// default; gyro-zupt) finds the direction the foot travels in from its
    /// steps and, when that is 45° or more off the sensor's forward axis (a
    /// device turned in its mount), turns the axes by the nearest quarter
    /// turn (`summary.notes` says so). Or give the angle in degrees from the
    /// sensor's forward axis (+Y, after --axes) to the foot's,
    /// counter-clockwise seen from above: 180 for a sensor mounted
    /// backward, 0 to keep the axes as they are (a recording walked
    /// backward throughout).
    #[arg(long, value_name = "auto|DEG", allow_hyphen_values = true)]
    pub sensor_yaw: Option<String>,
    /// The gyroscope's full scale, degrees/s (e.g. 500 for a ±500 °/s
    /// part): readings at it are clipped, and the trajectory restores the
    /// rotation they miss from the stances around them. Without it, a
    /// clipped axis is found in the data (runs of readings at its extreme).
    #[arg(long, value_name = "DPS")]
    pub gyro_range: Option<f64>,
    /// Reuse a calibration saved by `siana calibrate` instead of calibrating
    /// (the calibration flags then do not apply). A multi-pose file
    /// (`siana calibrate --poses`) is applied to the samples first and the
    /// recording's own rest still calibrates the rest: `--rest` then picks
    /// that rest.
    #[arg(long = "calibration", value_name = "FILE", conflicts_with_all = ["acc_solver", "seed"])]
    pub calibration_file: Option<PathBuf>,
    /// Madgwick gain β of the seed method's per-stride filter, rad/s; higher
    /// trusts the accelerometer more [default: √(3/4)·0.05 ≈ 0.0433, for a
    /// 0.05 rad/s gyro error]. The ZUPT methods use their own dynamic β.
    #[arg(long, value_name = "BETA")]
    pub beta: Option<f64>,
    /// Runner's mass in kg; needed for the forces in newtons, the
    /// stiffnesses, the running power in watts, and the thesis's foot
    /// force, energy and power. The body-weight force, the centre of mass's
    /// oscillation and the power per kg need no mass.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Runner's leg length in metres (great trochanter, the bony point at
    /// the side of the hip, to the ground, standing): with --mass, gives
    /// `leg_stiffness_kn_m`, the spring–mass leg stiffness (Morin et al.
    /// 2005). Without it or --height the leg stiffness is null.
    #[arg(
        long,
        value_name = "M",
        allow_hyphen_values = true,
        conflicts_with = "height"
    )]
    pub leg_length: Option<f64>,
    /// Runner's standing height in metres, when the leg length is not
    /// measured: the leg is taken as 0.53 × the height (Morin et al. 2005,
    /// after Winter's body-segment proportions).
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub height: Option<f64>,
    /// Energy calibration constant K_E (SPEC eq. 49) of the thesis's foot energy.
    #[arg(
        long,
        value_name = "K",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    pub energy_constant: f64,
    /// Write the full analysis as JSON (keys in docs/output.md).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write one row per stride as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the foot trajectory as CSV, one row per sample: position,
    /// velocity and attitude in the global frame (z up, the sensor's axes
    /// levelled at the rest, origin where the recording starts) and
    /// whether the stance update applied
    /// (docs/output.md). Methods gyro-zupt, kalman and zupt; the seed
    /// integrates each stride apart and has none.
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// Print `timing STAGE SECONDS` lines to stderr.
    #[arg(long)]
    pub timings: bool,
    /// Print nothing on stdout and no progress bar (files are still written).
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub report_batch: ReportBatchArgs,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Recording that starts with a standing rest (CSV).
    pub input: PathBuf,
    #[command(flatten)]
    pub frame: FrameArgs,
    #[command(flatten)]
    pub calibration: CalibrationArgs,
    /// Where to save the calibration (JSON), for `analyze --calibration`.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print `timing STAGE SECONDS` lines to stderr.
    #[arg(long)]
    pub timings: bool,
    /// The recording holds the shoe still in at least 9 distinct
    /// orientations (12 or more recommended), or in the 6 axis-aligned
    /// poses of the six-position test: fit the accelerometer's offset,
    /// scale and misalignment and the gyro offset (docs/input.md,
    /// "Multi-pose calibration"). `analyze --calibration` then applies
    /// them before each recording's own rest levels it.
    #[arg(long, conflicts_with_all = ["rest", "acc_solver", "seed"])]
    pub poses: bool,
}

pub const ANALYZE_EXAMPLES: &str = "Examples:\n  \
siana analyze run.csv                                  device format (mG, mdeg/s, 400 Hz)\n  \
siana analyze walk.csv --preset pyshoe --json out.json --csv strides.csv\n  \
siana analyze run.csv --mass 70 --report run.html      one HTML page with plots\n  \
siana analyze run.csv --report run.html --reference run.truth.json\n  \
siana analyze recordings/ --preset pyshoe --out-dir out/   batch: out/NAME.json, out/summary.csv\n\n\
A directory stands for its *.csv and *.npy recordings, sorted by name; files named *.reference.csv, \
*.vicon.csv, *.strides.csv and summary.csv are references or outputs, not recordings, and are \
skipped. Formats, units and axes: docs/input.md; output keys: docs/output.md.";

/// The report and batch flags of `analyze`.
#[derive(Args, Debug, Clone, Default)]
#[command(next_help_heading = "Report and batch")]
pub struct ReportBatchArgs {
    /// Write one self-contained HTML page: summary, the six signals with the
    /// events, the foot path (not for --method seed), stride trends,
    /// distributions, calibration (and agreement with --reference).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// A reference for the report's Bland–Altman plots and agreement tables:
    /// truth JSON, pyshoe or gaitmap reference CSV (as `siana evaluate`).
    #[arg(long, value_name = "FILE", requires = "report")]
    pub reference: Option<PathBuf>,
    /// Format of --reference (default: told from the file).
    #[arg(long, value_enum, requires = "reference")]
    pub reference_format: Option<ReferenceFormatArg>,
    /// gaitmap only: the other foot's reference, for left-landing times.
    #[arg(long, value_name = "FILE", requires = "reference")]
    pub left_reference: Option<PathBuf>,
    /// Batch: write OUT/NAME.json and OUT/NAME.strides.csv for every
    /// recording and OUT/summary.csv with one row per recording.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Batch: worker threads [default: one per core]; the output is the same
    /// for any number.
    #[arg(long, value_name = "N", requires = "out_dir")]
    pub jobs: Option<usize>,
}

/// `siana completions SHELL`.
pub const COMPLETIONS_EXAMPLES: &str = "Examples:\n  \
mkdir -p ~/.local/share/bash-completion/completions\n  \
siana completions bash > ~/.local/share/bash-completion/completions/siana\n  \
mkdir -p ~/.zfunc\n  \
siana completions zsh > ~/.zfunc/_siana      (with fpath+=~/.zfunc in ~/.zshrc)\n  \
mkdir -p ~/.config/fish/completions\n  \
siana completions fish > ~/.config/fish/completions/siana.fish";

#[derive(clap::Args, Debug)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}
