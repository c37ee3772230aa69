//! Gait timing and foot-motion parameters as functions of speed, and the
//! plan of every stride (with seeded stride-to-stride variability).
//!
//! Timing laws (fits to the usual ranges; Novacheck 1998, Gait & Posture 7:
//! stance ≈ 62 % walking, ≈ 40 % jogging, ≈ 30 % fast running; cadence
//! ≈ 105–120 steps/min walking, 160–185 running):
//! - walking: cadence = 85 + 20·v steps/min, stance fraction = 0.63 − 0.02·(v − 1);
//! - running: cadence = 148 + 7·v steps/min, stance fraction = 0.50 − 0.04·v;
//! - stride time = 120 / cadence, stride length = v · stride time.
//!
//! Foot pitch key values were read off a real instep IMU (PyShoe VICON
//! trials, the walk 2017-11-22-11-30-14 and the jog 2017-11-27-11-19-16):
//! heel strike at +22–25°, toe-off at −50–55° with a −6…−9 rad/s peak
//! plantar-flexion rate, −62° shortly after toe-off, +6…+8 rad/s peak
//! dorsiflexion rate in mid swing. Rates are stored per stride time so
//! that they scale with cadence.

use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::settings::{GaitMode, LandingStyle, SimulationSettings};

/// Stride-level timing and shape of the right foot at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Template {
    pub speed_m_s: f64,
    pub stride_time_s: f64,
    pub stance_fraction: f64,
    /// Heel rise, fraction of the stride after IC.
    pub heel_rise: f64,
    /// Pitch (rad, + = toes up) and pitch rate × stride time (rad) at IC.
    pub pitch_ic: f64,
    pub rate_ic: f64,
    /// The pitch peaks (ω_x falls through zero) this long before IC, s:
    /// 0 walking (the heel lands at peak dorsiflexion), ≈ 17 ms running
    /// (leg retraction: the foot already plantar-flexes in the air).
    pub zero_fall_lead_s: f64,
    /// The foot slap's peak plantar-flexion rate: when (s after IC) and
    /// how fast (rate × stride time, rad). The slap ends at foot flat, whose
    /// time follows from the pitch left to cover (see [`LandingKnots`]).
    pub slap_after_s: f64,
    pub slap_rate: f64,
    /// Peak plantar-flexion rate at toe-off × stride time (rad); the pitch
    /// at toe-off follows from it and the heel rise's duration.
    pub rate_to: f64,
    /// Time of the minimum pitch after toe-off, fraction of the stride.
    pub min_after_to: f64,
    pub pitch_at_peak_rate: f64,
    pub peak_rate: f64,
    /// Time of the peak dorsiflexion rate, fraction of the swing.
    pub peak_rate_at: f64,
    /// Highest sensor point of the swing above its loaded flat height, m.
    pub swing_height_m: f64,
    /// Heel velocity at first contact (down, forward), m/s, and the
    /// duration of the sole's compression that stops it, s.
    pub touch_down_m_s: f64,
    pub touch_forward_m_s: f64,
    pub compression_s: f64,
    /// The right landing's vibration starts this long after IC, s: a
    /// walking heel strike is slow and soft, its force and shock build up
    /// over the heel pad's compression (gaitmap mocap: the burst's onset
    /// 21 ± 12 ms after IC); a running landing shocks at once.
    pub right_impact_delay_s: f64,
    /// Peak accelerations (m/s²) and rates (rad/s) of the landing vibrations.
    pub right_impact_m_s2: f64,
    pub right_impact_rad_s: f64,
    pub left_impact_m_s2: f64,
    pub left_impact_rad_s: f64,
    /// Swing-phase excursions, rad: roll about the foot's long axis and yaw
    /// of the leg about the vertical.
    pub swing_roll: f64,
    pub swing_yaw: f64,
    /// Angle of the foot's long axis outward from the swing plane, rad: the
    /// stance foot points this far off the progression, and in mid swing
    /// the pitch rate shows partly on the sensor's Y axis (real jogging
    /// data: mid-swing ω_y ≈ 0.6 ω_x).
    pub toe_out: f64,
    /// The ball of the foot lands first (forefoot strike): the contact and
    /// the compression are at the metatarsal heads, the foot pivots there
    /// until it is flat. Otherwise the heel lands first.
    pub ball_first: bool,
    /// The swing's peak dorsiflexion rate and the pitch there follow from
    /// the pitch left to cover between the swing's minimum and the landing
    /// (trapezoid rule, as the stance key frames), instead of
    /// `pitch_at_peak_rate` and `peak_rate`: for the landings whose key
    /// values were not read off a real trial (mid- and forefoot), so that
    /// the late swing neither overshoots nor stalls.
    pub rise_from_landing: bool,
}

const G: f64 = siana_core::sensor::STANDARD_GRAVITY_M_S2;

impl Template {
    pub fn new(mode: GaitMode, landing: LandingStyle, v: f64) -> Template {
        let deg = core::f64::consts::PI / 180.0;
        let mut t = match mode {
            GaitMode::Walk => Template {
                speed_m_s: v,
                stride_time_s: 120.0 / (85.0 + 20.0 * v),
                stance_fraction: 0.63 - 0.02 * (v - 1.0),
                heel_rise: 0.33,
                pitch_ic: 25.0 * deg,
                rate_ic: 0.0,
                zero_fall_lead_s: 0.0,
                slap_after_s: 0.06,
                slap_rate: -6.0,
                rate_to: -6.5,
                min_after_to: 0.045,
                pitch_at_peak_rate: -26.0 * deg,
                peak_rate: 7.0,
                peak_rate_at: 0.5,
                swing_height_m: 0.085 + 0.01 * (v - 1.0),
                touch_down_m_s: 0.25 + 0.15 * v,
                touch_forward_m_s: 0.1 + 0.1 * v,
                compression_s: 0.04,
                right_impact_delay_s: 0.02,
                right_impact_m_s2: G * (1.5 + 1.5 * v),
                right_impact_rad_s: 1.5 + 1.5 * v,
                left_impact_m_s2: G * (0.5 + 0.4 * v),
                left_impact_rad_s: 0.5 + 0.5 * v,
                swing_roll: -3.0 * deg,
                swing_yaw: -4.0 * deg,
                toe_out: 12.0 * deg,
                ball_first: false,
                rise_from_landing: false,
            },
            GaitMode::Run => Template {
                speed_m_s: v,
                stride_time_s: 120.0 / (148.0 + 7.0 * v),
                stance_fraction: 0.50 - 0.04 * v,
                heel_rise: 0.55 * (0.50 - 0.04 * v),
                pitch_ic: 18.0 * deg,
                rate_ic: -1.5,
                zero_fall_lead_s: 0.017,
                slap_after_s: 0.025,
                slap_rate: -4.8,
                rate_to: -5.6,
                min_after_to: 0.13,
                pitch_at_peak_rate: -9.0 * deg,
                peak_rate: 5.3,
                peak_rate_at: 0.69,
                swing_height_m: 0.10 + 0.04 * (v - 2.0),
                touch_down_m_s: 0.25 + 0.15 * v,
                touch_forward_m_s: 0.1 + 0.1 * v,
                compression_s: 0.03,
                right_impact_delay_s: 0.0,
                right_impact_m_s2: G * (1.5 + 1.5 * v),
                right_impact_rad_s: 1.5 + 1.5 * v,
                left_impact_m_s2: G * (0.5 + 0.4 * v),
                left_impact_rad_s: 0.5 + 0.5 * v,
                swing_roll: -4.0 * deg,
                swing_yaw: -5.0 * deg,
                toe_out: 25.0 * deg,
                ball_first: false,
                rise_from_landing: false,
            },
        };
        match landing {
            LandingStyle::Heel => {}
            LandingStyle::MidFoot => {
                // The sole lands nearly flat, still plantar-flexing, and the
                // ground stops the rotation: the peak rate is at contact and
                // the foot is flat once the 5° are covered.
                t.pitch_ic = 5.0 * deg;
                t.rate_ic = -2.0;
                t.zero_fall_lead_s = 0.03;
                t.slap_after_s = 0.0;
                t.rise_from_landing = true;
                t.heel_rise = t.heel_rise.min(t.stance_fraction * 0.5).max(0.08);
            }
            LandingStyle::ForeFoot => {
                // The ball of the foot lands first, the foot pitched
                // nose-down (forefoot strikers land plantar-flexed,
                // Lieberman et al. 2010, Nature 463; a foot angle below
                // −1.6° is a forefoot strike, Altman & Davis 2012, Gait &
                // Posture 35: −7° is a typical value, not a fit to a
                // recording) and still plantar-flexing (leg retraction,
                // as the heel landing's run); the ground stops the nose
                // and the foot turns the other way about the metatarsal
                // heads while the heel drops: the heel-drop's peak
                // dorsiflexion rate ≈ 20 ms after contact, the heel down
                // ≈ 50 ms after it running. Walking on the forefoot
                // (toe-walking) lands steeper and slower: −10°, the heel
                // down ≈ 0.14 s after contact.
                match mode {
                    GaitMode::Run => {
                        t.pitch_ic = -7.0 * deg;
                        t.rate_ic = -1.5;
                        t.zero_fall_lead_s = 0.03;
                        t.slap_after_s = 0.02;
                        t.slap_rate = 4.0;
                    }
                    GaitMode::Walk => {
                        t.pitch_ic = -10.0 * deg;
                        t.rate_ic = -1.0;
                        t.zero_fall_lead_s = 0.04;
                        t.slap_after_s = 0.04;
                        t.slap_rate = 3.0;
                    }
                }
                // No heel strike: the shock of a forefoot landing is
                // smaller (Lieberman et al. 2010: no distinct impact
                // transient, a several-fold lower loading rate); half the
                // heel's vibration is a conservative middle.
                t.right_impact_m_s2 *= 0.5;
                t.right_impact_rad_s *= 0.5;
                t.ball_first = true;
                t.rise_from_landing = true;
            }
        }
        // The heel rise must start after foot flat and well before toe-off.
        let foot_flat = t.landing_knots(0.0, t.stride_time_s).foot_flat_s / t.stride_time_s;
        t.heel_rise = t
            .heel_rise
            .clamp(foot_flat + 0.02, t.stance_fraction - 0.08);
        t
    }

    /// The pitch key frames of a landing at `t_ic_s` in a stride of
    /// `stride_s`. Pitches follow from the rates by the trapezoid rule,
    /// backwards from foot flat (pitch 0), so the spline between them
    /// neither overshoots nor stalls: slap `θ_s = θ_ic + ½(r_ic + r_s)Δt`,
    /// foot flat `−2 θ_s / r_s` after the slap, peak `θ_ic − ½ r_ic lead`.
    /// A heel landing's slap plantar-flexes (θ > 0, r_s < 0); a forefoot
    /// landing's heel drop dorsiflexes (θ < 0, r_s > 0).
    pub fn landing_knots(&self, t_ic_s: f64, stride_s: f64) -> LandingKnots {
        let (r_ic, r_s) = (self.rate_ic / stride_s, self.slap_rate / stride_s);
        let zero_fall = (self.zero_fall_lead_s > 0.0).then_some((
            t_ic_s - self.zero_fall_lead_s,
            self.pitch_ic - 0.5 * r_ic * self.zero_fall_lead_s,
        ));
        if self.slap_after_s <= 0.0 {
            // No slap: the ground stops the rotation; IC is the peak rate.
            return LandingKnots {
                zero_fall,
                ic: (t_ic_s, self.pitch_ic, r_ic),
                slap: None,
                foot_flat_s: 2.0 * self.pitch_ic / -r_ic,
            };
        }
        let t_s = t_ic_s + self.slap_after_s;
        let pitch_slap = self.pitch_ic + 0.5 * (r_ic + r_s) * self.slap_after_s;
        LandingKnots {
            zero_fall,
            ic: (t_ic_s, self.pitch_ic, r_ic),
            slap: Some((t_s, pitch_slap, r_s)),
            foot_flat_s: t_s + 2.0 * pitch_slap / -r_s - t_ic_s,
        }
    }

    /// Pitch at toe-off after a heel rise of `heel_rise_s` (the rate ramps
    /// from 0 at heel rise to `rate_to` at toe-off: mean ½ rate_to) and the
    /// minimum pitch `min_after_to` later (the rate decays to 0 the same way).
    pub fn push_off_pitches(&self, heel_rise_s: f64, stride_s: f64) -> (f64, f64) {
        let r = self.rate_to / stride_s;
        let pitch_to = 0.5 * r * heel_rise_s;
        (pitch_to, pitch_to + 0.5 * r * self.min_after_to * stride_s)
    }
}

/// Pitch key frames of one landing: `(time s, pitch rad[, rate rad/s])`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LandingKnots {
    /// The pitch's peak (zero rate) before IC, when it is not IC itself.
    pub zero_fall: Option<(f64, f64)>,
    pub ic: (f64, f64, f64),
    /// The slap's peak plantar-flexion rate (none: IC is the peak rate).
    pub slap: Option<(f64, f64, f64)>,
    /// Foot flat after IC, s.
    pub foot_flat_s: f64,
}

impl LandingKnots {
    /// The landing's first key frame `(time s, pitch rad, rate rad/s)`:
    /// the pitch's peak, or IC when that is the peak.
    pub fn first(&self) -> (f64, f64, f64) {
        match self.zero_fall {
            Some((t, theta)) => (t, theta, 0.0),
            None => self.ic,
        }
    }
}

/// One planned stride `[IC(i), IC(i+1))` of the right foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StridePlan {
    pub template: Template,
    pub t_ic_s: f64,
    pub stride_time_s: f64,
    pub stance_s: f64,
    pub length_m: f64,
    /// Left initial contact after IC(i), s.
    pub step_time_s: f64,
    pub swing_height_m: f64,
    /// Heading change during this stride's swing, rad.
    pub turn_rad: f64,
    /// Multipliers of this stride's right and left impact strength.
    pub right_gain: f64,
    pub left_gain: f64,
}

/// The whole walk or run: the initial swing from standing, the strides and
/// the final landing.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Plan {
    /// Heel rise of the first step from standing, s.
    pub start_heel_rise_s: f64,
    /// Toe-off of the first step, s.
    pub start_toe_off_s: f64,
    pub strides: Vec<StridePlan>,
    /// IC(N): the landing that closes the last stride, s.
    pub final_ic_s: f64,
}

/// Speed factor of stride `i` of `n` with `ramp` strides at each end.
fn ramp_factor(i: usize, n: usize, ramp: usize) -> f64 {
    let ramp = ramp.min(n / 2);
    let from_end = i.min(n - 1 - i);
    if from_end < ramp {
        0.65 + 0.35 * (from_end + 1) as f64 / (ramp + 1) as f64
    } else {
        1.0
    }
}

/// A zero-mean normal draw with standard deviation `sd`.
fn normal(rng: &mut Xoshiro256PlusPlus, sd: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    sd * z
}

pub(crate) fn plan(s: &SimulationSettings, rng: &mut Xoshiro256PlusPlus) -> Plan {
    let (mode, landing) = (s.gait_mode(), s.landing_style());
    let n = s.strides;
    let cv = s.variability;
    let mut strides: Vec<StridePlan> = Vec::with_capacity(n);
    let first = Template::new(
        mode,
        landing,
        s.speed_m_s * ramp_factor(0, n, s.ramp_strides),
    );
    let start_heel_rise_s = s.initial_rest_s;
    let start_toe_off_s =
        start_heel_rise_s + (first.stance_fraction - first.heel_rise) * first.stride_time_s;
    let mut t_ic = start_toe_off_s + (1.0 - first.stance_fraction) * first.stride_time_s;
    for i in 0..n {
        let v = s.speed_m_s * ramp_factor(i, n, s.ramp_strides) * (1.0 + normal(rng, cv * 0.5));
        let template = Template::new(mode, landing, v);
        let stride_time_s = template.stride_time_s * (1.0 + normal(rng, cv));
        let stance_s = template.stance_fraction * stride_time_s * (1.0 + normal(rng, cv * 0.5));
        let turn_deg: f64 = s
            .turns
            .iter()
            .filter(|t| (t.first_stride..t.first_stride + t.strides).contains(&i))
            .map(|t| t.angle_deg / t.strides as f64)
            .sum();
        strides.push(StridePlan {
            template,
            t_ic_s: t_ic,
            stride_time_s,
            stance_s,
            length_m: v * stride_time_s,
            step_time_s: stride_time_s * (s.step_fraction + normal(rng, cv * 0.5)),
            swing_height_m: template.swing_height_m * (1.0 + normal(rng, 2.0 * cv)),
            turn_rad: turn_deg.to_radians(),
            right_gain: (1.0 + normal(rng, 5.0 * cv)).max(0.3),
            left_gain: (1.0 + normal(rng, 5.0 * cv)).max(0.3),
        });
        t_ic += stride_time_s;
    }
    Plan {
        start_heel_rise_s,
        start_toe_off_s,
        strides,
        final_ic_s: t_ic,
    }
}
