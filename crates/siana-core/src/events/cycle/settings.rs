//! The cycle-based detector's settings ([`super`]), apart so that its
//! rule modules read them without importing their parent.

use crate::error::CoreError;

/// Which landing rule to apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GaitChoice {
    /// Per cycle, from its duty factor. (Backward steps, whatever the
    /// choice, land at the positive peak after their mid-swing: see
    /// [`super::Cycle::backward`].)
    #[default]
    Auto,
    /// Every landing at the zero fall of ω_x.
    Walking,
    /// Every landing at the impact onset inside the bracket.
    Running,
}

/// Settings of the cycle-based detector.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CycleEventSettings {
    /// Low-pass of ω_x before the search, Hz: gait kinematics lie below
    /// ~15 Hz; 20 Hz keeps them and drops impact ringing.
    pub gyro_low_pass_hz: f64,
    /// A mid-swing peak rises at least this high, rad/s (slow walking
    /// reaches ~3 rad/s, running over 10).
    pub swing_min_peak_rad_s: f64,
    /// … and this far above its surroundings, rad/s.
    pub swing_min_prominence_rad_s: f64,
    /// Shortest stride, s (sprinting cadence ~ 130 strides/min).
    pub min_stride_s: f64,
    /// The landing's zero fall follows mid-swing within this time, s.
    /// Normal walking takes about half a swing (≈ 0.2 s), but slow and
    /// turning steps hold the foot's rotation on a plateau after the peak
    /// (PyShoe slow walking: up to ≈ 0.45 s); the fall taken is the
    /// *first* after the peak, so a longer window only finds landings a
    /// shorter one misses. 0.6 s, the swing of a slow walk.
    pub landing_search_s: f64,
    /// The landing's plantar-flexion lobe (foot slap) is searched this long
    /// after the zero fall, s: the slap lasts ≈ 60–100 ms walking, less
    /// running.
    pub landing_lobe_s: f64,
    /// The toe-off precedes mid-swing within this time, s.
    pub toe_off_search_s: f64,
    /// Low-pass of ω_x where D_f is refined, Hz. The push-off trough is
    /// asymmetric, and a zero-phase low-pass moves an asymmetric minimum
    /// toward its broader side: at `gyro_low_pass_hz` (20 Hz) the
    /// simulator's slow-walk toe-off reads 7 ms early (1 m/s), at 40 Hz
    /// 1 ms, while 40 Hz still drops the sensor noise a raw minimum picks.
    pub toe_off_low_pass_hz: f64,
    /// D_f is the minimum of the `toe_off_low_pass_hz` signal within this
    /// time of the `gyro_low_pass_hz` minimum, s: the 20 Hz filter's
    /// impulse response reaches ≈ 1/(2·20 Hz) = 25 ms either side, so the
    /// shift it causes is smaller than that.
    pub toe_off_refine_s: f64,
    /// High-pass of the accelerometer for the impact bursts (both feet), Hz.
    pub burst_high_pass_hz: f64,
    /// Half-width of the left-landing window around mid-cycle, as a
    /// fraction of the stride.
    pub left_window_half_width: f64,
    /// The left burst's onset: where it first rises above this fraction of its peak.
    pub left_onset_fraction: f64,
    /// The right (running) impact's onset: where the burst first rises
    /// above this fraction of its peak.
    pub right_onset_fraction: f64,
    /// A running impact's burst peaks at least this high, m/s² (Σ|axes|):
    /// a running landing shocks the foot by several g (PyShoe jogging:
    /// median peak ≈ 7 g); below this there is no impact to read and the
    /// landing falls back to the slap's peak rate.
    pub impact_min_m_s2: f64,
    /// Cycles whose stance is shorter than this fraction of the stride are
    /// running (a flight phase exists below 0.5 by definition).
    pub run_max_duty_factor: f64,
    /// Decide the gait per cycle (`Auto`) or force one landing rule.
    pub gait: GaitChoice,
    /// A swing that moves the foot less than this is not a step, and one
    /// that moves it at least this far against its forward axis is a
    /// backward step (`direction`), m; `f64::INFINITY` takes every
    /// mid-swing peak as a forward step. 0.15 m: half the shortest stride a
    /// gait reference keeps (PyShoe's 0.3 m); shuffles and turns on the
    /// spot move less.
    pub step_min_length_m: f64,
}

impl Default for CycleEventSettings {
    fn default() -> Self {
        CycleEventSettings {
            gyro_low_pass_hz: 20.0,
            swing_min_peak_rad_s: 1.0,
            swing_min_prominence_rad_s: 2.0,
            min_stride_s: 0.45,
            landing_search_s: 0.6,
            landing_lobe_s: 0.15,
            toe_off_search_s: 0.4,
            toe_off_low_pass_hz: 40.0,
            toe_off_refine_s: 0.02,
            burst_high_pass_hz: 15.0,
            left_window_half_width: 0.1,
            left_onset_fraction: 0.5,
            right_onset_fraction: 0.3,
            impact_min_m_s2: 5.0,
            run_max_duty_factor: 0.5,
            gait: GaitChoice::Auto,
            step_min_length_m: 0.15,
        }
    }
}

impl CycleEventSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        let positive = [
            ("events.gyro_low_pass_hz", self.gyro_low_pass_hz),
            ("events.swing_min_peak_rad_s", self.swing_min_peak_rad_s),
            (
                "events.swing_min_prominence_rad_s",
                self.swing_min_prominence_rad_s,
            ),
            ("events.min_stride_s", self.min_stride_s),
            ("events.landing_search_s", self.landing_search_s),
            ("events.landing_lobe_s", self.landing_lobe_s),
            ("events.toe_off_search_s", self.toe_off_search_s),
            ("events.toe_off_low_pass_hz", self.toe_off_low_pass_hz),
            ("events.burst_high_pass_hz", self.burst_high_pass_hz),
            ("events.impact_min_m_s2", self.impact_min_m_s2),
        ];
        CoreError::require_positive(&positive)?;
        if !(self.toe_off_refine_s >= 0.0 && self.toe_off_refine_s.is_finite()) {
            return Err(CoreError::setting(
                "events.toe_off_refine_s",
                "must be finite and ≥ 0",
            ));
        }
        if !(self.left_window_half_width > 0.0 && self.left_window_half_width < 0.5) {
            return Err(CoreError::setting(
                "events.left_window_half_width",
                "must be in (0, 0.5)",
            ));
        }
        for (name, v) in [
            ("events.left_onset_fraction", self.left_onset_fraction),
            ("events.right_onset_fraction", self.right_onset_fraction),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(CoreError::setting(name, "must be in (0, 1]"));
            }
        }
        if self.step_min_length_m.is_nan() || self.step_min_length_m < 0.0 {
            return Err(CoreError::setting(
                "events.step_min_length_m",
                "must be ≥ 0 (infinity: every mid-swing peak is a forward step)",
            ));
        }
        if !(self.run_max_duty_factor > 0.0 && self.run_max_duty_factor < 1.0) {
            return Err(CoreError::setting(
                "events.run_max_duty_factor",
                "must be in (0, 1)",
            ));
        }
        Ok(())
    }
}
