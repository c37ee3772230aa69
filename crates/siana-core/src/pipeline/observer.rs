//! What the caller sees of a running analysis: the stages ([`Stage`]) and
//! their timings, progress and trajectory samples ([`Observer`]).

use crate::strides::eskf::TrajectorySample;

/// The pipeline stages, for timings and progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Calibration,
    Events,
    Smoothing,
    Strides,
    Metrics,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Calibration => "calibration",
            Stage::Events => "events",
            Stage::Smoothing => "smoothing",
            Stage::Strides => "strides",
            Stage::Metrics => "metrics",
        }
    }
}

/// Watches the pipeline run (timings, progress). The core has no clock: the
/// caller measures time in these callbacks.
pub trait Observer {
    fn stage_started(&mut self, _stage: Stage) {}
    fn stage_finished(&mut self, _stage: Stage) {}
    /// `done` of `total` units of work of a stage are finished.
    fn progress(&mut self, _stage: Stage, _done: usize, _total: usize) {}
    /// Whether [`Observer::trajectory`] should be called (building the
    /// samples of the `zupt` trajectory costs a pass).
    fn wants_trajectory(&self) -> bool {
        false
    }
    /// The foot trajectory's sample `k`, in time order, for the methods
    /// that estimate one over the whole recording (`gyro-zupt`, `kalman`,
    /// `zupt`; the thesis's method integrates each stride on its own and gives
    /// none).
    fn trajectory(&mut self, _k: usize, _sample: &TrajectorySample) {}
    /// The caller analyses the recording in parts (the CLI: between
    /// `time_s` gaps): what follows belongs to part `number` (1, 2, …,
    /// counting the parts too short to analyse).
    fn part(&mut self, _number: usize) {}
}

impl Observer for () {}
