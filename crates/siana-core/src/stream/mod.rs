//! The bounded-memory streaming driver (DESIGN.md's `stream.rs`): samples
//! pushed one at a time in the device's units, strides emitted as they
//! complete, every buffer sized at construction, no allocation after it,
//! `f32` arithmetic per sample.
//!
//! ```
//! use siana_core::stream::{StreamAnalyzer, StreamSettings};
//! use siana_core::sensor::SensorFrameSettings;
//!
//! // The device: mG, mdeg/s, 400 Hz. Two seconds standing still.
//! let mut s: StreamAnalyzer = StreamAnalyzer::new(&StreamSettings::new(SensorFrameSettings::SIANA)).unwrap();
//! for _ in 0..800 {
//!     // Left-handed IMU frame: the device reads −1 g on its Z at rest (eq. 8).
//!     assert!(s.push([0.0, 0.0, -1000.0], [0.0; 3]).is_none());
//! }
//! let summary = s.finish(|_, _| {});
//! assert_eq!(summary.stride_count, 0);
//! assert!(s.is_calibrated());
//! ```
//!
//! The stages and how each differs from the batch pipeline's default
//! method (`gyro-zupt`) are in `docs/streaming.md`: calibration from the
//! first rest's running sums ([`online_rest`](crate::calibration::online_rest)), the gyro-cycle events on a bounded
//! history with causal filters ([`cycles`]), and strapdown with linear
//! de-drift between mid-stances ([`motion`]).
//!
//! On the MCU the firmware builds siana-core at opt-level "s" and only
//! its own crate at 3 (`firmware/Cargo.toml`): code here that runs per
//! sample is generic or `#[inline]`, so it is compiled at 3 in the
//! firmware; a new non-generic per-sample helper needs `#[inline]` too
//! (`scripts/mcu.sh` shows the instructions a sample either way).
//!
//! Samples are aligned at a fixed delay `D` (the filters' group delay and
//! half the stance window): the history [`Slot`] of sample `j` is written
//! when sample `j + D` arrives.

pub mod cycles;
pub mod motion;
pub mod settings;
pub mod slot;

use core::mem::MaybeUninit;

use crate::calibration::Calibration;
use crate::dsp::butterworth::FilterKind;
use crate::error::CoreError;
use crate::math::Vec3;
use crate::metrics::running;
use crate::metrics::summary::{SummaryFold, Welford};
use crate::metrics::{stride_metrics, MetricSettings, StrideMetrics, Summary};
use crate::strides::attitude::tilt_from_rest;
use crate::stance::{RunningStance, StanceSample};
use crate::strides::declip::{PlateauBounds, RunningPlateaus};
use crate::strides::inertial::CalibratedMaps;
use crate::strides::integration::StrideMotion;
use crate::strides::readout::{read_swing, whole_swing};
use crate::strides::StrideSegment;

use cycles::{CycleDetector, StrideEvents, ToeOffFilters};
use crate::dsp::causal::{Butter4, Butter4x3};
use crate::dsp::ring::Ring;
use crate::math32::{
    quantize_int, Q, V3,
};
use motion::{Strapdown, SwingMotion};
use crate::calibration::online_rest::{RestCalibrator, StreamRest};
#[cfg(feature = "stream-gait")]
use crate::calibration::stream_gait;

pub use crate::calibration::device_model::DeviceModel;
pub use crate::sensor::I16Lsb;
pub use settings::StreamSettings;
pub use slot::{
    Slot, AZ_LSB_M_S2, BURST_LSB_M_S2, FINE_LSB_RAD_S, GYRO_LSB_RAD_S, RATE_MASK, STANCE_ACC,
    STILL_ACC, V_LSB_M_S,
};

/// History length in samples: 2.7 s at 400 Hz (module doc of [`motion`]: a
/// stride is read when the next swing's peak arrives, up to ≈ 1.5 strides
/// after its first mid-stance: strides up to ≈ 1.8 s at 400 Hz).
pub const DEFAULT_HISTORY: usize = 1080;
/// Delay line of incoming samples: covers the alignment delay up to
/// ≈ 1 kHz sample rates.
const DELAY: usize = 48;
/// The frequency at which the low-pass delay is compensated, Hz: the
/// fundamental of ω_x in gait is 0.7–1.5 Hz, its content below 10 Hz, and
/// the 20 Hz Butterworth's group delay is flat to 2 % up to 5 Hz.
const LOW_PASS_DELAY_AT_HZ: f64 = 2.0;
/// … and the high-pass's, Hz: impact bursts carry 30–100 Hz.
const HIGH_PASS_DELAY_AT_HZ: f64 = 50.0;


/// One completed stride. The summary of the strides so far is
/// [`StreamAnalyzer::summary`] (after the `push` that returned it) or the
/// second argument of [`StreamAnalyzer::finish`]'s callback: not a copy
/// in each stride (616 bytes on the Cortex-M4F that went through its stack
/// with every returned stride).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamStride {
    /// The 14 metrics as the batch gives them (times in s from the first
    /// pushed sample).
    pub metrics: StrideMetrics,
    /// Its events, sample indices from the first pushed sample.
    pub events: StrideSegment,
    /// The pushed sample at which it was emitted.
    pub emitted_at: u64,
    /// False when no mid-stance pair bracketed it (the motion then spans
    /// the stride's own ends, as in the batch) or the history no longer
    /// held it (length, height and speeds are then 0).
    pub trajectory: bool,
    /// The mid-stance instants the motion was read between, samples from
    /// the first pushed sample.
    pub mid_stances: Option<(usize, usize)>,
}

/// The swing's motion as the stream reads it: the readout's `f32`s (its
/// [`StrideMotion`] holds them widened to `f64`, exactly), the landing's
/// and toe-off's vertical acceleration from the events.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ReadyMotion {
    length_m: f32,
    max_height_m: f32,
    forward_speed_m_s: f32,
    max_forward_velocity_m_s: f32,
    min_forward_velocity_m_s: f32,
    vertical_acc_at_start_m_s2: f32,
    vertical_acc_at_toe_off_m_s2: Option<f32>,
}

impl ReadyMotion {
    /// Narrowed exactly: every field of the stream's motion is an `f32`
    /// widened (`read_swing`), its length the forward and horizontal
    /// displacement; the vertical displacement is not kept (the stream
    /// reads no grade: [`StreamAnalyzer::emit`]).
    fn new(m: &StrideMotion, length_m: f64, az_start: f32, az_toe_off: Option<f32>) -> Self {
        let narrow = |x: f64| {
            let y = x as f32;
            // NaN is no number equal to itself: it narrows to NaN.
            debug_assert!(x.is_nan() || f64::from(y) == x, "{x} is no widened f32");
            y
        };
        let same = |x: f64| (x.is_nan() && length_m.is_nan()) || x == length_m;
        debug_assert!(same(m.forward_displacement_m) && same(m.horizontal_displacement_m));
        ReadyMotion {
            length_m: narrow(length_m),
            max_height_m: narrow(m.max_height_m),
            forward_speed_m_s: narrow(m.forward_speed_m_s),
            max_forward_velocity_m_s: narrow(m.max_forward_velocity_m_s),
            min_forward_velocity_m_s: narrow(m.min_forward_velocity_m_s),
            vertical_acc_at_start_m_s2: az_start,
            vertical_acc_at_toe_off_m_s2: az_toe_off,
        }
    }

    /// The [`StrideMotion`] the metrics are computed from (no grade: NaN).
    fn motion(&self) -> StrideMotion {
        let length = f64::from(self.length_m);
        StrideMotion {
            forward_displacement_m: length,
            horizontal_displacement_m: length,
            max_height_m: f64::from(self.max_height_m),
            forward_speed_m_s: f64::from(self.forward_speed_m_s),
            max_forward_velocity_m_s: f64::from(self.max_forward_velocity_m_s),
            min_forward_velocity_m_s: f64::from(self.min_forward_velocity_m_s),
            vertical_acc_at_start_m_s2: f64::from(self.vertical_acc_at_start_m_s2),
            vertical_acc_at_toe_off_m_s2: self.vertical_acc_at_toe_off_m_s2.map(f64::from),
            vertical_displacement_m: f64::NAN,
        }
    }
}

/// A stride waiting to be returned: what its metrics are computed from
/// (built by [`Ready::metrics`] when it is returned, and for the summary's
/// sums; 136 bytes on the Cortex-M4F, 592 with the full metrics).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ready {
    index: usize,
    events: StrideSegment,
    emitted_at: u64,
    trajectory: bool,
    /// Its metrics are in the summary's sums.
    summed: bool,
    mid_stances: Option<(usize, usize)>,
    motion: ReadyMotion,
    /// The stance rotation (read from the history at emission).
    rotation: Option<running::StanceRotation>,
    turning_angle_deg: Option<f64>,
}

impl Ready {
    /// The stride's metrics (f64, once per stride: out of line;
    /// `scripts/mcu.sh`'s f64 walk stops at its callers `pop_ready` and
    /// `emit`).
    #[inline(never)]
    fn metrics(&self, fs: f64, settings: &MetricSettings) -> StrideMetrics {
        let motion = self.motion.motion();
        let length = f64::from(self.motion.length_m);
        let mut m = stride_metrics(self.index, &self.events, &motion, length, fs, settings);
        if let Some(r) = &self.rotation {
            m.set_stance_rotation(r);
        }
        m.turning_angle_deg = self.turning_angle_deg;
        m
    }
}

/// The per-sample machinery, present once calibrated.
#[derive(Debug, Clone)]
struct Processing {
    maps: CalibratedMaps,
    /// Pushed-sample index of processed sample 0.
    origin: u64,
    /// Strapdown-frame samples (acc, gyr), processed indices.
    input: Ring<(V3, V3), DELAY>,
    lp_out: Ring<f32, DELAY>,
    hp_out: Ring<f32, DELAY>,
    /// The toe-off filter's output at the newest sample.
    fine_out: f32,
    /// The clipped-reading rule on each raw gyroscope axis.
    plateaus: RunningPlateaus,
    strapdown: Strapdown,
    /// The stance statistics of the window around the aligned sample.
    stance: RunningStance,
}

/// The streaming analyser with a history of `N` samples.
#[derive(Debug, Clone)]
pub struct StreamAnalyzer<const N: usize = DEFAULT_HISTORY> {
    settings: StreamSettings,
    fs: f64,
    /// Per input axis: `(column, factor)` for acc and gyro (units and axes).
    acc_axes: [(u8, f32); 3],
    gyr_axes: [(u8, f32); 3],
    delay: u64,
    half: u64,
    lp_delay: u64,
    hp_delay: u64,
    /// The event filters, designed at construction and restarted when the
    /// calibration starts: ω_x for the cycles, the accelerometer axes for
    /// the impacts, ω_x at `toe_off_low_pass_hz` for the toe-off (its
    /// forward pass; [`cycles`] runs the backward pass on the history).
    lp: Butter4,
    hp: Butter4x3,
    fine: Butter4,
    calibrator: RestCalibrator,
    rest: Option<StreamRest>,
    processing: Option<Processing>,
    history: Ring<Slot, N>,
    cycles: CycleDetector,
    /// Strides whose events are known, waiting for their swing.
    strides: [Option<StrideEvents>; 4],
    swings: [Option<SwingMotion>; 4],
    ready: [Option<Ready>; 4],
    /// The sums of the strides returned or dropped so far, and of those
    /// still waiting in `ready` at the last return (`pop_ready` adds each
    /// stride at the first return after its emission; `summed` marks
    /// them).
    summary: SummaryFold<Welford>,
    /// The last emitted stride's end (`u64::MAX`: none yet) and heading
    /// (NaN: none), for the next one's turning angle.
    last_end: u64,
    last_heading: f32,
    emitted: u64,
    pushed: u64,
    /// Half a second in samples (the latency bound's slack).
    half_second: u64,
    /// The earliest of the waiting strides' deadlines (`u64::MAX`: none).
    earliest_deadline: u64,
    /// The clipped-reading rule's bounds (`None`: no restoration).
    plateau_bounds: Option<PlateauBounds>,
    /// A mid-swing peak whose stance is not closed yet, and the aligned
    /// sample it is due at (`u64::MAX`: none; [`Strapdown::close_due`]:
    /// the still exclusion's look forward).
    deferred_peak: u64,
    deferred_due: u64,
}

impl<const N: usize> StreamAnalyzer<N> {
    /// Validates the settings and sizes every buffer.
    pub fn new(settings: &StreamSettings) -> Result<Self, CoreError> {
        let build = Self::builder(settings)?;
        Ok(build())
    }

    /// [`new`](Self::new), built in place in `slot` (a static on a
    /// microcontroller): the analyser is ≈ 33 KiB, and returned by value
    /// it passed through the stack (34 KB of stack at construction on the
    /// Cortex-M4F, issue 20). Validation and the filter design come first;
    /// what is left cannot fail and is written straight into the slot.
    pub fn new_in<'a>(
        slot: &'a mut MaybeUninit<Self>,
        settings: &StreamSettings,
    ) -> Result<&'a mut Self, CoreError> {
        let build = Self::builder(settings)?;
        Ok(slot.write(build()))
    }

    /// Everything that can fail; then the construction, which cannot.
    #[inline(always)]
    fn builder(settings: &StreamSettings) -> Result<impl FnOnce() -> Self + '_, CoreError> {
        let frame = &settings.frame;
        frame.validate()?;
        settings.events.validate()?;
        settings.stance.validate()?;
        settings.clip_plateaus.validate()?;
        let h = settings.pivot_height_m;
        if !(h.is_finite() && (0.0..=0.5).contains(&h)) {
            return Err(CoreError::setting(
                "stream.pivot_height_m",
                "must be in [0, 0.5] m",
            ));
        }
        settings.metrics.validate()?;
        let lsb = settings.i16_lsb;
        if !(lsb.acc.is_finite() && lsb.acc > 0.0 && lsb.gyr.is_finite() && lsb.gyr > 0.0) {
            return Err(CoreError::setting(
                "stream.i16_lsb",
                "each count's size must be a positive number of input units",
            ));
        }
        let fs = frame.sample_rate_hz;
        let axes = |k: f64| -> [(u8, f32); 3] {
            core::array::from_fn(|i| {
                let a = frame.axes.0[i];
                (a.column, if a.negate { -k } else { k } as f32)
            })
        };
        let lp = Butter4::new(settings.events.gyro_low_pass_hz, FilterKind::LowPass, fs)?;
        let hp = Butter4::new(settings.events.burst_high_pass_hz, FilterKind::HighPass, fs)?;
        let fine = Butter4::new(settings.events.toe_off_low_pass_hz, FilterKind::LowPass, fs)?;
        let lp_delay =
            libm::round(lp.group_delay_samples(LOW_PASS_DELAY_AT_HZ, fs).max(0.0)) as u64;
        let hp_delay = libm::round(
            hp.group_delay_samples(HIGH_PASS_DELAY_AT_HZ.min(0.4 * fs), fs)
                .max(0.0),
        ) as u64;
        let half = ((settings.stance.window_s * fs * 0.5) as u64).max(1);
        let delay = lp_delay.max(hp_delay).max(half);
        if delay + half + 2 > DELAY as u64 {
            return Err(CoreError::setting(
                "rate",
                "the sample rate is too high for the streaming delay line (at most ≈ 1 kHz)",
            ));
        }
        #[allow(unused_mut)]
        let mut calibrator = RestCalibrator::new(&settings.rest, fs)?;
        #[cfg(feature = "stream-gait")]
        calibrator.set_gait_samples(N, fs);
        Ok(move || StreamAnalyzer {
            settings: *settings,
            fs,
            acc_axes: axes(frame.acc_unit.to_m_s2()),
            gyr_axes: axes(frame.gyro_unit.to_rad_s()),
            delay,
            half,
            lp_delay,
            hp_delay,
            lp,
            hp: Butter4x3::new(hp),
            fine,
            calibrator,
            rest: None,
            processing: None,
            history: Ring::new(Slot::default()),
            cycles: CycleDetector::new(&settings.events, fs),
            strides: [None; 4],
            swings: [None; 4],
            ready: [None; 4],
            summary: SummaryFold::default(),
            last_end: u64::MAX,
            last_heading: f32::NAN,
            emitted: 0,
            pushed: 0,
            half_second: (0.5 * fs) as u64,
            earliest_deadline: u64::MAX,
            plateau_bounds: settings
                .restore_clipping
                .then(|| PlateauBounds::new(&settings.clip_plateaus)),
            deferred_peak: 0,
            deferred_due: u64::MAX,
        })
    }

    /// Whether the calibration is known (from the settings or the rest).
    pub fn is_calibrated(&self) -> bool {
        self.processing.is_some()
    }

    /// The rest the stream calibrated from, once found.
    pub fn rest(&self) -> Option<&StreamRest> {
        self.rest.as_ref()
    }

    /// Samples of alignment delay.
    pub fn delay_samples(&self) -> u64 {
        self.delay
    }

    /// One sample of sensor counts, each worth [`StreamSettings::i16_lsb`]
    /// input units (device integers convert exactly to `f32`).
    pub fn push_i16(&mut self, acc: [i16; 3], gyr: [i16; 3]) -> Option<StreamStride> {
        let lsb = self.settings.i16_lsb;
        // Written out, not `array::map` (the three elements, in order):
        // at opt-level "s" the map stays a loop with its drop guard.
        let s = |v: [i16; 3], k: f32| [f32::from(v[0]) * k, f32::from(v[1]) * k, f32::from(v[2]) * k];
        self.push(s(acc, lsb.acc), s(gyr, lsb.gyr))
    }

    /// One sample in the frame's input units and axes. Returns a stride
    /// when one completed (if two complete at once, the second comes with
    /// the next sample).
    pub fn push(&mut self, acc: [f32; 3], gyr: [f32; 3]) -> Option<StreamStride> {
        // Written out, not `array::from_fn` (as in `push_i16`). The column
        // by comparisons, not an index: a validated frame's are 0, 1, 2
        // (`AxisMap::validate`), and indexed, the vector went through the
        // stack with a bounds check per axis.
        let map = |axes: &[(u8, f32); 3], v: [f32; 3]| -> V3 {
            let c = |i: usize| {
                let (column, factor) = axes[i];
                let x = match column {
                    0 => v[0],
                    1 => v[1],
                    _ => v[2],
                };
                x * factor
            };
            [c(0), c(1), c(2)]
        };
        let (acc, gyr) = (map(&self.acc_axes, acc), map(&self.gyr_axes, gyr));
        // A multi-pose calibration's device model first (settings.rs).
        let (acc, gyr) = match &self.settings.device {
            Some(d) => d.apply(acc, gyr),
            None => (acc, gyr),
        };
        self.pushed += 1;
        if self.processing.is_none() {
            if let Some(c) = self.settings.calibration {
                self.start_saved(c, acc);
            } else {
                if let Some(rest) = self.calibrator.push(acc, gyr) {
                    self.rest = Some(rest);
                    self.start(
                        rest.calibration,
                        rest.mean_acc_m_s2,
                        self.pushed,
                        rest.end - rest.start,
                    );
                } else {
                    self.keep_for_gait(acc, gyr);
                }
                return self.pop();
            }
        } else if self.settings.calibration.is_none() {
            // A full rest replaces a provisional calibration.
            if let Some(rest) = self.calibrator.push(acc, gyr) {
                self.replace_rest(rest);
            }
        }
        self.process(acc, gyr);
        self.pop()
    }

    /// The first sample with a saved calibration (once, f64): its tilt.
    #[inline(never)]
    fn start_saved(&mut self, c: Calibration, acc: V3) {
        let tilt = Vec3::new(f64::from(acc[0]), f64::from(acc[1]), f64::from(acc[2]));
        self.start(c, c.k_a.mul_vec(tilt), self.pushed - 1, 1);
    }

    /// Uncalibrated, no rest found: with the `stream-gait` feature the raw
    /// sample is kept in the history's memory, and when the buffer is full
    /// the stream is calibrated from its gait and replays it
    /// (`calibration::stream_gait`); without it, nothing.
    #[inline(always)]
    fn keep_for_gait(&mut self, acc: V3, gyr: V3) {
        #[cfg(feature = "stream-gait")]
        if self.settings.gait_calibration {
            if self.calibrator.holds_rest() {
                // A rest is coming: no raw samples kept (without this, the
                // simulated run's 10 s rest tried the gait every 2.7 s: +57
                // instructions a sample).
                self.history.restart_at(0);
            } else {
                self.history.push(stream_gait::pack(acc, gyr));
                if self.history.next_index() >= self.calibrator.gait_samples() {
                    self.start_from_gait();
                }
            }
        }
        #[cfg(not(feature = "stream-gait"))]
        let _ = (acc, gyr);
    }

    /// No rest in the raw samples the history holds: the calibration from
    /// their gait and their replay from the first (this one among them);
    /// else the buffer starts again (once per buffer).
    #[cfg(feature = "stream-gait")]
    #[inline(never)]
    fn start_from_gait(&mut self) {
        let n = (self.history.next_index() as usize).min(N);
        let h = &self.history;
        let found = stream_gait::calibrate(n, |k| stream_gait::unpack(h.at_slot(k)), self.fs, &self.settings.stance);
        let Some(g) = found else {
            self.history.restart_at(0);
            return;
        };
        self.calibrator.gait_given();
        let at = |k: usize| self.pushed - n as u64 + k as u64;
        self.rest = Some(StreamRest {
            start: at(g.stance.0),
            end: at(g.stance.1),
            calibration: g.calibration,
            mean_acc_m_s2: g.mean_acc_m_s2,
            provisional: false,
            gait: true,
        });
        self.start(g.calibration, g.start_acc_m_s2, at(0), 1);
        if let Some(r) = self.processing.as_mut() {
            // The stance rule's vertical: the strides' mean gravity.
            let still = (g.stance.1 - g.stance.0) as f64;
            r.stance.set_vertical(g.mean_acc_m_s2.0.map(|c| (c * still) as f32));
        }
        // The history's writes trail these reads by the alignment delay.
        for k in 0..n {
            let (acc, gyr) = stream_gait::unpack(self.history.at_slot(k));
            self.process(acc, gyr);
        }
    }

    /// A full rest replaces a provisional calibration (once, f64).
    #[inline(never)]
    fn replace_rest(&mut self, rest: StreamRest) {
        self.rest = Some(rest);
        if let Some(r) = self.processing.as_mut() {
            r.maps = CalibratedMaps::new(&rest.calibration);
            // The strapdown frame turned with K_A's rotation part.
            let q0 = Q::from_f64(tilt_from_rest(rest.mean_acc_m_s2));
            let n = (rest.end - rest.start) as f64;
            r.stance.set_vertical(rest.mean_acc_m_s2.0.map(|c| (c * n) as f32));
            let from = rest.start.saturating_sub(r.origin);
            r.strapdown.restart(q0, &mut self.history, from, rest.end - rest.start);
        }
    }

    // Once at calibration (f64): out of line, as `emit`.
    #[inline(never)]
    /// `mean_acc` is the specific force at the start, the mean over
    /// `still_samples` still samples (the rest's; one for a saved
    /// calibration's first sample).
    fn start(&mut self, c: Calibration, mean_acc: Vec3, origin: u64, still_samples: u64) {
        let maps = CalibratedMaps::new(&c);
        let settings = &self.settings;
        let fs = self.fs;
        self.hp.reset();
        self.lp.reset();
        self.fine.reset();
        let q0 = Q::from_f64(tilt_from_rest(mean_acc));
        // Raw samples kept while uncalibrated are no history.
        self.history.restart_at(0);
        self.processing = Some(Processing {
            maps,
            origin,
            input: Ring::new(([0.0; 3], [0.0; 3])),
            lp_out: Ring::new(0.0),
            hp_out: Ring::new(0.0),
            fine_out: 0.0,
            plateaus: RunningPlateaus::new(
                &self.plateau_bounds.unwrap_or(PlateauBounds::new(&settings.clip_plateaus)),
            ),
            strapdown: Strapdown::new(settings, fs, q0, still_samples),
            stance: RunningStance::new(
                &settings.stance,
                core::array::from_fn(|i| (mean_acc.0[i] * still_samples as f64) as f32),
            ),
        });
    }

    /// One calibrated-stage sample: filters now, the aligned sample `D`
    /// back into the history and the detectors. Inlined into `push` (and
    /// the gait's replay, a second copy with `stream-gait`), as it was
    /// with one caller: out of line it cost ≈ 30 instructions a sample.
    #[inline(always)]
    fn process(&mut self, acc: V3, gyr: V3) {
        let Some(r) = self.processing.as_mut() else {
            return;
        };
        let a_cal = r.maps.acc_cal.apply(acc);
        let w_cal = r.maps.gyr_cal.apply(gyr);
        r.lp_out.push(self.lp.push(w_cal[0]));
        r.fine_out = self.fine.push(w_cal[0]);
        let h = self.hp.push(a_cal);
        let burst = libm::fabsf(h[0]) + libm::fabsf(h[1]) + libm::fabsf(h[2]);
        r.hp_out.push(burst);
        r.input
            .push((r.maps.acc_in.apply(acc), r.maps.gyr_in.apply(gyr)));
        let newest = r.input.next_index() - 1;
        if let Some(bounds) = &self.plateau_bounds {
            let strapdown = &mut r.strapdown;
            r.plateaus.push(newest, gyr, bounds, |axis, p| {
                strapdown.note_clipped(axis, p)
            });
        }
        if let Some(j) = newest.checked_sub(self.delay) {
            self.aligned(j, newest);
        }
    }

    /// Processes aligned sample `j` with inputs up to `newest`.
    fn aligned(&mut self, j: u64, newest: u64) {
        let Some(r) = self.processing.as_mut() else {
            return;
        };
        // Read at fixed delays back from the newest sample (the clamp at
        // the newest: the end of input's drain).
        let back = (newest - j) as usize;
        let at = |ring: &Ring<f32, DELAY>, delay: u64| {
            ring.back(back.saturating_sub(delay as usize)).copied().unwrap_or(0.0)
        };
        let wx = at(&r.lp_out, self.lp_delay);
        let burst = at(&r.hp_out, self.hp_delay);
        let wx_fine = r.fine_out;
        // Window statistics as `crate::stance` (centred, 2·half + 1),
        // as running sums over the delay line.
        let lo = j.saturating_sub(self.half).max(r.input.oldest());
        let hi = (j + self.half).min(newest);
        // A match, not `unwrap_or`: at opt-level "s" the default was
        // built (a 24-byte memclr call) on every sample.
        let (acc_j, gyr_j) = match r.input.back(back) {
            Some(&x) => x,
            None => ([0.0; 3], [0.0; 3]),
        };
        let StanceSample {
            gyro_rms,
            still_acc,
            quasi,
            still,
            stance_acc,
        } = r.stance.sample(&r.input, lo, hi, acc_j);
        let step = r.strapdown.step(j, acc_j, gyr_j, quasi, still);
        let q = |x: f32, lsb: f32| quantize_int(x / lsb, -32767, 32767) as i16;
        let u = |x: f32, lsb: f32| quantize_int(x / lsb, 0, 65535) as u16;
        let flags = if still_acc { STILL_ACC } else { 0 } | if stance_acc { STANCE_ACC } else { 0 };
        self.history.push(Slot {
            wx,
            wx_fine: q(wx_fine, FINE_LSB_RAD_S),
            var_m2_s2: step.var_m2_s2,
            burst_cm_s2: u(burst, BURST_LSB_M_S2),
            gyro_rms: Slot::pack(gyro_rms, flags),
            wy: q(gyr_j[1], FINE_LSB_RAD_S),
            v_mm_s: [q(step.v[0], V_LSB_M_S), q(step.v[1], V_LSB_M_S), q(step.v[2], V_LSB_M_S)],
            az_cm_s2: q(step.lin[2], AZ_LSB_M_S2),
            w_g: [q(step.rate_g_rad_s[0], FINE_LSB_RAD_S), q(step.rate_g_rad_s[1], FINE_LSB_RAD_S)],
        });
        let filters = ToeOffFilters {
            coarse: &self.lp,
            coarse_delay: self.lp_delay,
            fine: &self.fine,
            fine_delay: self.delay,
        };
        let out = self.cycles.push(j, &self.history, filters);
        if let Some(stride) = out.stride {
            self.queue_stride(stride);
        }
        let standstill = match self.processing.as_mut() {
            Some(r) => r.strapdown.standstill(j, still),
            None => false,
        };
        // Latency bound (issue 7): a stride is out within one stride +
        // 0.5 s of its end; if its next stance has not closed by then (a
        // stop without stillness, a turn), close it now.
        let overdue = self.earliest_deadline <= j;
        // One comparison a sample when nothing closes (`deferred_due` is
        // `u64::MAX` with no stance waiting).
        if out.peak.is_some() || standstill || overdue || self.deferred_due <= j {
            self.close_stances(out.peak, j, standstill || overdue);
        }
        // The early return checked here too: the call is per sample.
        if !self.nothing_to_match() {
            self.match_strides(false, j);
        }
    }

    /// A peak confirmed (`peak`), a stance due, or a standstill or the
    /// latency bound (`park`) at aligned sample `j`: a peak's stance closes
    /// when due ([`Strapdown::close_due`]: the still exclusion's look
    /// forward), or before anything else closes one (the next peak, a
    /// standstill, the latency bound). Out of line: once per stance.
    #[inline(never)]
    fn close_stances(&mut self, peak: Option<u64>, j: u64, park: bool) {
        if self.deferred_due != u64::MAX {
            self.deferred_due = u64::MAX;
            self.close(self.deferred_peak, j, false);
        }
        if let Some(peak) = peak {
            let due = match self.processing.as_ref() {
                Some(r) => r.strapdown.close_due(&self.history, peak),
                None => 0,
            };
            if due <= j {
                self.close(peak, j, false);
            } else {
                (self.deferred_peak, self.deferred_due) = (peak, due);
            }
        } else if park {
            self.close(j + 1, j, true);
        }
    }

    /// Closes the stance before `end` (the newest aligned sample `j`) and
    /// queues the swings it ends (out of line: three callers).
    #[inline(never)]
    fn close(&mut self, end: u64, j: u64, parked: bool) {
        if let Some(r) = self.processing.as_mut() {
            let swings = r.strapdown.close_stance(&mut self.history, end, j, parked);
            for swing in swings.into_iter().flatten() {
                self.queue_swing(swing);
            }
        }
    }

    /// The aligned sample by which stride `st` must be emitted: one stride
    /// + 0.5 s after its end, less the alignment delay and a sample.
    fn deadline(&self, st: &StrideEvents) -> u64 {
        (st.end + (st.end - st.start) + self.half_second).saturating_sub(self.delay + 2)
    }

    fn queue_stride(&mut self, s: StrideEvents) {
        if let Some(slot) = self.strides.iter_mut().find(|x| x.is_none()) {
            *slot = Some(s);
        } else {
            // More than four strides waiting cannot happen (each waits at
            // most for the next swing); keep the newest.
            self.strides.rotate_left(1);
            self.strides[3] = Some(s);
        }
        self.refresh_deadline();
    }

    /// The earliest deadline of the waiting strides, kept so that the
    /// per-sample latency check is one comparison (`u64::MAX`: none).
    /// Once per queued or emitted stride: out of line (inlined into its
    /// three callers it cost the firmware 2.7 KB of flash).
    #[inline(never)]
    fn refresh_deadline(&mut self) {
        // The deadline's common part once: `end + (end − start)` per stride.
        let mut soonest = u64::MAX;
        for st in self.strides.iter().flatten() {
            soonest = soonest.min(2 * st.end - st.start);
        }
        self.earliest_deadline = match soonest {
            u64::MAX => u64::MAX,
            e => (e + self.half_second).saturating_sub(self.delay + 2),
        };
    }

    fn queue_swing(&mut self, s: SwingMotion) {
        if let Some(slot) = self.swings.iter_mut().find(|x| x.is_none()) {
            *slot = Some(s);
        } else {
            self.swings.rotate_left(1);
            self.swings[3] = Some(s);
        }
    }

    /// No stride waits and at most one swing is kept ([`match_strides`]'s
    /// early return). Written out, not as iterators over the four slots:
    /// at opt-level "s" they stay loops (≈ 35 instructions a sample on the
    /// Cortex-M4F's size build).
    ///
    /// [`match_strides`]: Self::match_strides
    #[inline(always)]
    fn nothing_to_match(&self) -> bool {
        let [a, b, c, d] = &self.strides;
        let [w, x, y, z] = &self.swings;
        let kept = u8::from(w.is_some()) + u8::from(x.is_some()) + u8::from(y.is_some()) + u8::from(z.is_some());
        a.is_none() && b.is_none() && c.is_none() && d.is_none() && kept <= 1
    }

    /// Pairs each waiting stride with the swing overlapping it most, once
    /// no later swing can overlap it (or at the end, `force`).
    fn match_strides(&mut self, force: bool, j: u64) {
        // Nothing waits and at most one swing is kept: nothing below would
        // change (it runs every sample; the iterators cost ≈ 300 Thumb-2
        // instructions, issue 20).
        if self.nothing_to_match() {
            return;
        }
        let latest_gap_end = self.swings.iter().flatten().map(|s| s.gap.1).max();
        let mut emitted = false;
        for i in 0..self.strides.len() {
            let Some(st) = self.strides[i] else { continue };
            let due = force || self.deadline(&st) <= j;
            if !due && latest_gap_end.is_none_or(|e| e < st.end) {
                continue;
            }
            // The batch's gap bound: a gap of 1.5 strides or more is no
            // swing; the stride is the longer of its own and the typical
            // one, here the median mid-stance-to-mid-stance period of the
            // swings kept (those around it), as the batch's over the
            // recording.
            let stride = (st.end - st.start).max(self.typical_period());
            let overlap = |s: &SwingMotion| s.gap.1.min(st.end).saturating_sub(s.gap.0.max(st.start));
            let best = self
                .swings
                .iter()
                .flatten()
                .filter(|s| overlap(s) > 0 && whole_swing(s.gap.1.saturating_sub(s.gap.0), stride))
                .max_by_key(|s| overlap(s))
                .copied();
            self.strides[i] = None;
            self.emit(st, best);
            emitted = true;
        }
        if emitted {
            self.refresh_deadline();
        }
        // Swings entirely before every waiting stride are done with.
        let first_start = self.strides.iter().flatten().map(|s| s.start).min();
        let keep_from = first_start.unwrap_or(u64::MAX);
        let newest = self.swings.iter().flatten().map(|s| s.gap.1).max();
        for s in &mut self.swings {
            if s.is_some_and(|w| w.gap.1 < keep_from && Some(w.gap.1) != newest) {
                *s = None;
            }
        }
        // Starts are distinct (one stride per landing): unstable is stable
        // here, and needs no allocator. Usually already in order: then
        // the (per-sample) check is all it costs.
        let key = |s: &Option<StrideEvents>| s.map_or(u64::MAX, |s| s.start);
        if !self.strides.is_sorted_by_key(key) {
            self.strides.sort_unstable_by_key(key);
        }
    }

    /// The median mid-stance-to-mid-stance period of the swings kept,
    /// samples (0 with none): once per emitted stride, not per sample.
    fn typical_period(&self) -> u64 {
        let mut periods = [u64::MAX; 4];
        for (p, s) in periods.iter_mut().zip(self.swings.iter().flatten()) {
            *p = s.instants.1 - s.instants.0;
        }
        periods.sort_unstable();
        let kept = periods.iter().filter(|&&p| p < u64::MAX).count();
        if kept > 0 {
            periods[kept / 2]
        } else {
            0
        }
    }

    // Once per stride (its f64 metrics): out of line, so that the
    // firmware's disassembly check (scripts/mcu_f64.py) can tell it apart.
    #[inline(never)]
    fn emit(&mut self, st: StrideEvents, swing: Option<SwingMotion>) {
        let Some(r) = self.processing.as_ref() else {
            return;
        };
        let origin = r.origin;
        let dt = (1.0 / self.fs) as f32;
        let (motion, length, heading_rad, trajectory) = match swing {
            Some(s) => (s.motion, s.length_m, s.heading_rad, true),
            // The stride's own ends are no stance instants: no pivot.
            None => match read_swing(Slot::swings(&self.history), st.start, st.end, (st.start, st.end), dt, 0.0, r.strapdown.tilt_prior((st.start, st.end))) {
                Some((m, l, h)) => (m, l, h, false),
                None => (StrideMotion::default(), 0.0, f32::NAN, false),
            },
        };
        // The stream's vertical displacement between mid-stances reads
        // −2.4 % of the stride length on the level simulator (docs/
        // streaming.md): no grade, so the running power is read on the flat
        // (`ReadyMotion::motion`: NaN).
        let motion = ReadyMotion::new(&motion, length, st.az_start_m_s2, st.az_toe_off_m_s2);
        let abs = |k: u64| (k + origin) as usize;
        let segment = StrideSegment {
            start: abs(st.start),
            end: abs(st.end),
            toe_off: st.toe_off.map(abs),
            left_contact: st.left_contact.map(abs),
        };
        // The stance rotation of the history's samples [contact, toe_off]:
        // the roll rate is the strapdown frame's ω_y, as the batch's; the
        // pitch rate is the events' 20 Hz ω_x and foot flat the least
        // windowed rate (the history keeps no raw ω_x or |ω|;
        // docs/streaming.md measures the difference). None once the
        // stance has left the history.
        let h = &self.history;
        let held = |t: u64| t > st.start && st.start >= h.oldest() && t < h.next_index();
        let rotation = st.toe_off.filter(|&t| held(t)).and_then(|t| {
            let stance = (st.start..=t).filter_map(|k| h.get(k));
            let rates = stance.map(|x| (x.wx, x.wy, x.gyro_rate()));
            running::stance_rotation_quantized(rates, FINE_LSB_RAD_S, self.fs)
        });
        // A turn between consecutive strides (sharing a landing), as the batch.
        let heading = |h: f32| (!h.is_nan()).then(|| f64::from(h));
        let turning_angle_deg = if self.last_end == st.start {
            running::turning_angle_deg(heading(self.last_heading), heading(heading_rad))
        } else {
            None
        };
        self.last_end = st.end;
        self.last_heading = heading_rad;
        let out = Ready {
            index: self.emitted as usize,
            events: segment,
            emitted_at: self.pushed.saturating_sub(1),
            trajectory,
            summed: false,
            mid_stances: swing.map(|s| (abs(s.instants.0), abs(s.instants.1))),
            motion,
            rotation,
            turning_angle_deg,
        };
        self.emitted += 1;
        match self.ready.iter_mut().find(|x| x.is_none()) {
            Some(slot) => *slot = Some(out),
            // Four strides ready at one sample cannot happen (at most one
            // per closed stance and one per read cycle); keep the newest
            // (the one dropped in the summary all the same, as it was
            // emitted).
            None => {
                if let Some(r) = self.ready[0].filter(|r| !r.summed) {
                    self.summary.add(&r.metrics(self.fs, &self.settings.metrics));
                }
                self.ready.rotate_left(1);
                self.ready[3] = Some(out);
            }
        }
    }


    /// Per sample: the check inline, the copy out of line (out of line
    /// whole, it cost the size build ≈ 20 instructions a sample).
    #[inline(always)]
    fn pop(&mut self) -> Option<StreamStride> {
        // By reference: the check, no copy of the stride.
        self.ready[0].as_ref()?;
        self.pop_ready()
    }

    /// The stride first ready, its metrics built. The summary's sums
    /// take each stride at the first return after its emission, every
    /// ready one in emission order: after a return they hold every stride
    /// emitted so far, as when each was added at its emission (the same
    /// sums, in the same order).
    #[inline(never)]
    fn pop_ready(&mut self) -> Option<StreamStride> {
        let r = self.ready[0].take()?;
        self.ready.rotate_left(1);
        let (fs, settings) = (self.fs, &self.settings.metrics);
        let metrics = r.metrics(fs, settings);
        if !r.summed {
            self.summary.add(&metrics);
        }
        for w in self.ready.iter_mut().flatten().filter(|w| !w.summed) {
            w.summed = true;
            self.summary.add(&w.metrics(fs, settings));
        }
        Some(StreamStride {
            metrics,
            events: r.events,
            emitted_at: r.emitted_at,
            trajectory: r.trajectory,
            mid_stances: r.mid_stances,
        })
    }

    /// The summary of all strides so far, as of the last pushed sample
    /// (after a `push` that returned a stride: the summary that stride
    /// completes, `siana analyze --stream`'s per-stride `summary`). Once
    /// per returned stride, f64 means: out of line, as `emit` (and
    /// `scripts/mcu.sh`'s f64 walk stops here).
    #[inline(never)]
    pub fn summary(&self) -> Summary {
        self.summary.summary(
            self.cycles.right_landings as usize,
            self.cycles.left_landings as usize,
            self.pushed as f64 / self.fs,
        )
    }

    /// Ends the input: drains the delay line, reads the last cycles and
    /// strides (handed to `on_stride` with the summary as of each) and
    /// returns the summary.
    pub fn finish(&mut self, mut on_stride: impl FnMut(StreamStride, &Summary)) -> Summary {
        let mut drain = |a: &mut Self| {
            while let Some(s) = a.pop() {
                on_stride(s, &a.summary());
            }
        };
        drain(self);
        if self.processing.is_none() && self.settings.calibration.is_none() {
            // All rest (or the rest ran to the end): calibrated, no strides.
            if let Some(rest) = self.calibrator.flush() {
                self.rest = Some(rest);
                self.start(
                    rest.calibration,
                    rest.mean_acc_m_s2,
                    self.pushed,
                    rest.end - rest.start,
                );
            }
        }
        // Shorter than the gait buffer and no rest: its gait all the same.
        #[cfg(feature = "stream-gait")]
        if self.processing.is_none() && self.settings.gait_calibration && self.history.next_index() > 0 {
            self.start_from_gait();
        }
        if let Some(r) = self.processing.as_ref() {
            let newest = r.input.next_index().checked_sub(1);
            let first = self.history.next_index();
            if let Some(newest) = newest {
                for j in first..=newest {
                    self.aligned(j, newest);
                    drain(self);
                }
            }
            let filters = ToeOffFilters {
                coarse: &self.lp,
                coarse_delay: self.lp_delay,
                fine: &self.fine,
                fine_delay: self.delay,
            };
            for st in self
                .cycles
                .flush(&self.history, filters)
                .into_iter()
                .flatten()
            {
                self.queue_stride(st);
            }
            let end = self.history.next_index();
            if self.deferred_due != u64::MAX {
                self.deferred_due = u64::MAX;
                self.close(self.deferred_peak, end.saturating_sub(1), false);
            }
            if let Some(r) = self.processing.as_mut() {
                let swings = r.strapdown.close_last(&mut self.history, end);
                for swing in swings.into_iter().flatten() {
                    self.queue_swing(swing);
                }
            }
            self.match_strides(true, u64::MAX);
            drain(self);
        }
        self.summary()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::SensorFrameSettings;
    use alloc::boxed::Box;
    use alloc::vec::Vec;

    /// Five strides emitted with no return between them: the four-ready
    /// overflow (which a gait cannot reach: at most one stride per closed
    /// stance and one per read cycle) drops the oldest from the queue, not
    /// from the summary, whose sums then hold all five in emission order:
    /// each of the four returned strides' summary is the fold of the five.
    #[test]
    fn five_strides_without_a_return_fold_all_five_in_order() {
        let mut settings = StreamSettings::new(SensorFrameSettings::SIANA);
        settings.calibration = Some(Calibration::default());
        let mut a: Box<StreamAnalyzer> = Box::new(StreamAnalyzer::new(&settings).unwrap());
        // Standing still (mG, mdeg/s): calibrated, no stride.
        for _ in 0..400 {
            assert!(a.push([0.0, 0.0, -1000.0], [0.0; 3]).is_none());
        }
        assert!(a.is_calibrated());
        // Strides of different lengths in time, within the history.
        let stride = |i: u64| StrideEvents {
            start: 40 * i,
            end: 40 * i + 30 + 3 * i,
            toe_off: None,
            left_contact: None,
            az_start_m_s2: i as f32,
            az_toe_off_m_s2: None,
        };
        let fs = a.fs;
        let mut emitted = Vec::new();
        for i in 0..5 {
            a.emit(stride(i), None);
            // The newest is the last ready one: its metrics as emitted.
            let newest = a.ready.iter().flatten().last().unwrap();
            assert_eq!(newest.index, i as usize);
            emitted.push(newest.metrics(fs, &a.settings.metrics));
        }
        let ready: Vec<usize> = a.ready.iter().flatten().map(|r| r.index).collect();
        assert_eq!(ready, [1, 2, 3, 4], "the oldest is dropped");
        let (mut returned, mut summaries) = (Vec::new(), Vec::new());
        while let Some(s) = a.pop() {
            returned.push(s.metrics.index);
            summaries.push(a.summary());
        }
        assert_eq!(returned, [1, 2, 3, 4]);
        let mut fold = SummaryFold::<Welford>::default();
        for m in &emitted {
            fold.add(m);
        }
        for (k, got) in summaries.iter().enumerate() {
            let want = fold.summary(
                got.stride_count,
                got.step_count - got.stride_count,
                got.duration_s,
            );
            assert_eq!(*got, want, "return {k}: not the five strides' fold in emission order");
        }
    }
}
