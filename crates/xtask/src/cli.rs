//! `cargo xtask`'s command line: every flag of the development tasks.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser, Debug)]
#[command(
    name = "cargo xtask",
    bin_name = "cargo xtask",
    about = "SIANA Motion development tasks (not part of the `siana` binary)",
    after_help = "Examples:\n  \
cargo xtask accuracy                  regenerate docs/accuracy.md and docs/img/accuracy/\n  \
cargo xtask accuracy --check          fail if the committed report is stale (CI)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Regenerate docs/accuracy.md: every method on the shared data and the simulator suite.
    #[command(
        after_help = "Runs every --method of `siana analyze` on every trial of the shared data that has a \
reference (gaitmap-walk, pyshoe-vicon walking and jogging) and on a fixed simulator suite (each speed × \
seeds, 40 strides, device format), through the same JSON that `siana analyze --json` writes and \
`siana evaluate` reads, and writes tables shaped like the thesis's Tables 4, 5 and 7 with its numbers \
beside them, plus Bland–Altman plots. Deterministic: the same code gives the same files.\n\nExamples:\n  \
cargo xtask accuracy                  regenerate docs/accuracy.md and docs/img/accuracy/\n  \
cargo xtask accuracy --check          fail if the committed report is stale (CI)\n  \
cargo xtask accuracy --speeds 3 --seeds 1 --out /tmp/quick.md --plots /tmp/plots"
    )]
    Accuracy(AccuracyArgs),
    /// Diagnostic: one CSV row per PyShoe reference stride with the default method's matched stride
    /// (mid-stance), for a day's or a trial's bias stride by stride (`crates/xtask/src/stride_dump.rs`).
    Strides(StridesArgs),
}

#[derive(Args, Debug)]
pub struct StridesArgs {
    /// Shared recordings (default: ../shared/data or $SIANA_DATA_DIR).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The CSV to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Override the stance pivot height (KalmanSettings::pivot_height_m), m.
    #[arg(long, value_name = "M")]
    pub pivot_height_m: Option<f64>,
    /// Also fit the lever arm and write the track-moved-to-the-accelerometer length change (slower).
    #[arg(long)]
    pub lever: bool,
}

/// The rest factor of the simulator sweep, when fixed (`--sweep-rest`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SweepRest {
    /// 10 s standing at the start.
    Start,
    /// No rest at either end.
    None,
}

#[derive(Args, Debug)]
pub struct AccuracyArgs {
    /// Shared recordings (default: ../shared/data or $SIANA_DATA_DIR).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The report to write.
    #[arg(long, value_name = "FILE", default_value = "docs/accuracy.md")]
    pub out: PathBuf,
    /// Where the Bland–Altman plots go.
    #[arg(long, value_name = "DIR", default_value = "docs/img/accuracy")]
    pub plots: Option<PathBuf>,
    /// Scratch directory for the simulated recordings.
    #[arg(long, value_name = "DIR", default_value = "target/accuracy")]
    pub work_dir: PathBuf,
    /// Simulator speeds, m/s.
    #[arg(
        long,
        value_name = "M_S",
        value_delimiter = ',',
        default_value = "1,2,3,4,5"
    )]
    pub speeds: Vec<f64>,
    /// Simulator seeds per speed.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub seeds: u64,
    /// Recordings in the simulator sweep (factors the rules were not tuned
    /// on: speed, rate, gyro range, mount, sensor height, shoe vibration,
    /// strap, landing, rest); 0 leaves the sweep out.
    #[arg(long, value_name = "N", default_value_t = 240)]
    pub sweep: usize,
    /// Fix the sweep's rest factor instead of drawing it: `start` (10 s
    /// standing at the start) or `none` (no rest at either end); the other
    /// factors are drawn as without it.
    #[arg(long, value_enum, value_name = "REST")]
    pub sweep_rest: Option<SweepRest>,
    /// Also write each sweep recording's result as CSV (seed, the factors'
    /// levels, strides, stride-length RMSE and bias %, gross landings, the
    /// `siana simulate` command): to compare two versions of the method
    /// recording by recording.
    #[arg(long, value_name = "FILE")]
    pub sweep_csv: Option<std::path::PathBuf>,
    /// Write nothing: fail if the report or plots on disk differ from a fresh
    /// rendering (other than the commit they name). CI runs this.
    #[arg(long)]
    pub check: bool,
}

impl AccuracyArgs {
    /// The command that regenerates the report, as the report states it.
    pub fn command_line(&self) -> String {
        let mut c = String::from("cargo xtask accuracy");
        if self.out != std::path::Path::new("docs/accuracy.md") {
            c.push_str(&format!(" --out {}", self.out.display()));
        }
        if self.sweep != 240 {
            c.push_str(&format!(" --sweep {}", self.sweep));
        }
        if let Some(rest) = self.sweep_rest {
            c.push_str(match rest {
                SweepRest::Start => " --sweep-rest start",
                SweepRest::None => " --sweep-rest none",
            });
        }
        if self.speeds != [1.0, 2.0, 3.0, 4.0, 5.0] {
            let s: Vec<String> = self.speeds.iter().map(|v| v.to_string()).collect();
            c.push_str(&format!(" --speeds {}", s.join(",")));
        }
        if self.seeds != 3 {
            c.push_str(&format!(" --seeds {}", self.seeds));
        }
        c
    }
}
