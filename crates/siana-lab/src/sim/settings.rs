//! What to simulate: the runner, the gait, the mounting and the sensor.

use serde::{Deserialize, Serialize};
use siana_core::math::{Quat, Vec3};

use super::error::{range, SimError};
use super::sensor_errors::SensorErrors;

/// Walking (double support, stance ≈ 60 %) or running (flight, stance < 50 %).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GaitMode {
    Walk,
    Run,
}

/// How the right foot meets the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LandingStyle {
    /// Heel first, foot pitched ≈ 20–25° toes-up, then a foot slap to flat.
    Heel,
    /// Nearly flat foot (≈ 5° toes-up), flat within a few tens of ms.
    MidFoot,
    /// The ball of the foot first, pitched nose-down (−7° running, −10°
    /// walking) and still plantar-flexing; the foot pivots on the
    /// metatarsal heads while the heel drops to flat (no heel roll).
    ForeFoot,
}

/// A change of heading spread evenly over the swings of `strides`
/// consecutive strides starting at stride `first_stride` (positive = left,
/// counter-clockwise seen from above).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Turn {
    pub first_stride: usize,
    pub strides: usize,
    pub angle_deg: f64,
}

/// The rotation from the local (sensor) frame L to the foot frame F:
/// `x_F = q ⊗ x_L ⊗ q*` with `q = Rz(yaw) ⊗ Rx(pitch) ⊗ Ry(roll)`.
/// A negative pitch tilts the sensor's forward axis down, as the instep
/// slopes down toward the toes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mounting {
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

impl Default for Mounting {
    fn default() -> Self {
        Mounting {
            roll_deg: 2.0,
            pitch_deg: -10.0,
            yaw_deg: 3.0,
        }
    }
}

impl Mounting {
    /// No tilt: the local frame is the foot frame.
    pub const ALIGNED: Mounting = Mounting {
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 0.0,
    };

    /// The quaternion taking local to foot coordinates.
    pub fn quaternion(&self) -> Quat {
        let r = |axis: Vec3, deg: f64| Quat::from_axis_angle(axis, deg.to_radians());
        r(Vec3::Z, self.yaw_deg)
            .mul(r(Vec3::new(1.0, 0.0, 0.0), self.pitch_deg))
            .mul(r(Vec3::Y, self.roll_deg))
    }
}

/// Points of the rigid rear/mid-foot in the foot frame F (origin at the
/// heel's ground contact, X right, Y forward, Z up, sole loaded and flat).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FootGeometry {
    /// The IMU on the instep (dorsum), m.
    pub sensor_m: Vec3,
    /// The metatarsal heads (push-off pivot; the toes bend there), m.
    pub forefoot_m: Vec3,
}

impl Default for FootGeometry {
    fn default() -> Self {
        // An adult shoe (≈ 27 cm): MTP at ≈ 70 % of its length, the laced
        // instep at ≈ 40 %, 6.5 cm above the loaded sole.
        FootGeometry {
            sensor_m: Vec3::new(0.0, 0.10, 0.065),
            forefoot_m: Vec3::new(0.0, 0.18, 0.0),
        }
    }
}

/// Everything the simulation depends on. `Default` is a 3 m/s run of 60
/// strides with a typical consumer MEMS IMU sampled like the device.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationSettings {
    /// Mean speed of progression, m/s (≈ 1 walking to ≈ 5 running).
    pub speed_m_s: f64,
    /// Complete right strides `[IC(i), IC(i+1))` between the rests.
    pub strides: usize,
    /// Seed of every random choice (stride variability, impacts, noise).
    pub seed: u64,
    /// IMU sample rate, Hz (the device: 400).
    pub sample_rate_hz: f64,
    /// Rate of the truth trajectory; must divide `sample_rate_hz`.
    pub trajectory_rate_hz: f64,
    /// The runner's mass, kg (forces and energy in the truth).
    pub mass_kg: f64,
    /// Standing still before the first movement, s (the calibration's rest).
    pub initial_rest_s: f64,
    /// Standing still after the last movement, s.
    pub final_rest_s: f64,
    /// `None`: walking below 2 m/s, running from 2 m/s.
    pub gait: Option<GaitMode>,
    /// `None`: heel landing below 3.5 m/s, mid-foot from 3.5 m/s (a
    /// forefoot landing only when asked for).
    pub landing: Option<LandingStyle>,
    /// Changes of heading (none: a straight line along +Y).
    pub turns: Vec<Turn>,
    /// Coefficient of variation of stride time, length, foot height and
    /// impact strength from stride to stride (0 = perfectly periodic).
    pub variability: f64,
    /// Strides at the start and at the end with reduced speed (accelerating
    /// from and slowing to standing); at most half the strides are used.
    pub ramp_strides: usize,
    /// The right step's share of the stride, D_o → I_o over D_o → D_o
    /// (0.5 symmetric; 0.45 is a symmetry index of −20 %, a limp).
    #[serde(default = "half")]
    pub step_fraction: f64,
    /// Scale of the landing vibrations (right and left), 1 = typical, 0 = none.
    pub impact_scale: f64,
    /// Scale of the landing vibrations' frequencies (1: the right landing's
    /// components near 50, 85 and 120 Hz; 0.6–1.25 spans a shoe that rings
    /// at 30–150 Hz).
    #[serde(default = "one")]
    pub vibration_frequency_scale: f64,
    /// A loose strap: the sensor rocks on the shoe after each right
    /// landing (`None`: laced tight, the default).
    #[serde(default)]
    pub strap: Option<StrapWobble>,
    /// Grade of the ground, rise over run (0.05: 5 % uphill, −0.05
    /// downhill): each contact is `grade × the distance travelled` higher
    /// than the previous one. The foot stays level in stance (a terraced
    /// slope: at 5 % the ground's tilt, 2.9°, is within the landing's own
    /// pitch), so only the heights of the contacts change.
    #[serde(default)]
    pub grade: f64,
    /// The IMU's anti-alias low-pass, −3 dB point as a fraction of
    /// `sample_rate_hz` (0.405: Bosch BMI160's "normal" filter mode,
    /// datasheet BST-BMI160-DS000 §2.4.1, 20.25 Hz at 50 Hz ODR); 0 = an
    /// ideal sampler that aliases everything above the Nyquist rate. The
    /// signals are computed at an internal rate of at least
    /// [`ANTI_ALIAS_INTERNAL_RATE_HZ`], low-passed and decimated.
    #[serde(default = "bmi160_bandwidth")]
    pub anti_alias_fraction: f64,
    pub mounting: Mounting,
    pub foot: FootGeometry,
    pub errors: SensorErrors,
}

impl SimulationSettings {
    /// A recording that never stands still: no rest at either end and no
    /// ramp of slower strides from and to standing (`siana simulate
    /// --no-rest`).
    pub fn no_rest(&mut self) {
        self.initial_rest_s = 0.0;
        self.final_rest_s = 0.0;
        self.ramp_strides = 0;
    }
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            speed_m_s: 3.0,
            strides: 60,
            seed: 1,
            sample_rate_hz: 400.0,
            trajectory_rate_hz: 100.0,
            mass_kg: 70.0,
            initial_rest_s: 10.0,
            final_rest_s: 3.0,
            gait: None,
            landing: None,
            turns: Vec::new(),
            variability: 0.02,
            ramp_strides: 2,
            step_fraction: 0.5,
            impact_scale: 1.0,
            vibration_frequency_scale: 1.0,
            strap: None,
            grade: 0.0,
            anti_alias_fraction: BMI160_BANDWIDTH_FRACTION,
            mounting: Mounting::default(),
            foot: FootGeometry::default(),
            errors: SensorErrors::default(),
        }
    }
}

/// The −3 dB point of Bosch BMI160's normal filter mode, as a fraction of
/// the output data rate (see [`SimulationSettings::anti_alias_fraction`]).
pub const BMI160_BANDWIDTH_FRACTION: f64 = 0.405;

/// The lowest internal rate the anti-alias filter runs at, Hz: the landing
/// vibrations reach ≈ 190 Hz (120 Hz × `vibration_frequency_scale` 1.25 ×
/// the 1.1 jitter) and their products with the gait's rotation a little
/// more, all far below this grid's 800 Hz Nyquist rate.
pub const ANTI_ALIAS_INTERNAL_RATE_HZ: f64 = 1600.0;

fn bmi160_bandwidth() -> f64 {
    BMI160_BANDWIDTH_FRACTION
}

fn half() -> f64 {
    0.5
}

fn one() -> f64 {
    1.0
}

/// The wobble of a sensor on a loose strap: after each right landing it
/// oscillates on the shoe at `frequency_hz`, decaying in ≈ 0.1 s (τ = 30
/// ms), by up to `amplitude_m` in translation and `amplitude_m / 0.1 m` in
/// rotation (it rocks on a ≈ 10 cm strap).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StrapWobble {
    /// Peak displacement, m (a loose strap: 1–3 mm).
    pub amplitude_m: f64,
    /// Frequency of the oscillation, Hz (20–40 Hz for a strap).
    pub frequency_hz: f64,
}

/// Speed from which the default gait is running, m/s (walk–run transition,
/// ≈ 2.0 m/s: Hreljac 1993).
pub const RUN_FROM_SPEED_M_S: f64 = 2.0;
/// Speed from which the default landing is mid-foot, m/s.
pub const MID_FOOT_FROM_SPEED_M_S: f64 = 3.5;

impl SimulationSettings {
    /// How many internal samples the anti-alias filter runs per output
    /// sample (1: no filter).
    pub fn anti_alias_oversampling(&self) -> usize {
        if self.anti_alias_fraction == 0.0 {
            1
        } else {
            (ANTI_ALIAS_INTERNAL_RATE_HZ / self.sample_rate_hz)
                .ceil()
                .max(2.0) as usize
        }
    }

    /// The gait mode, resolved from the speed when not given.
    pub fn gait_mode(&self) -> GaitMode {
        self.gait
            .unwrap_or(if self.speed_m_s >= RUN_FROM_SPEED_M_S {
                GaitMode::Run
            } else {
                GaitMode::Walk
            })
    }

    /// The landing style, resolved from the speed when not given.
    pub fn landing_style(&self) -> LandingStyle {
        self.landing
            .unwrap_or(if self.speed_m_s >= MID_FOOT_FROM_SPEED_M_S {
                LandingStyle::MidFoot
            } else {
                LandingStyle::Heel
            })
    }

    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), SimError> {
        range("speed_m_s", self.speed_m_s, 0.5, 6.5)?;
        if self.strides == 0 || self.strides > 20_000 {
            return Err(SimError::setting(
                "strides",
                format!("must be 1..=20000, got {}", self.strides),
            ));
        }
        range("sample_rate_hz", self.sample_rate_hz, 50.0, 20_000.0)?;
        // Symmetry index within ±40 %: beyond, a running left foot would
        // land before the right one leaves the ground.
        range("step_fraction", self.step_fraction, 0.4, 0.6)?;
        range(
            "trajectory_rate_hz",
            self.trajectory_rate_hz,
            1.0,
            self.sample_rate_hz,
        )?;
        let ratio = self.sample_rate_hz / self.trajectory_rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio {
            return Err(SimError::setting(
                "trajectory_rate_hz",
                format!(
                    "must divide sample_rate_hz ({} / {} is not an integer)",
                    self.sample_rate_hz, self.trajectory_rate_hz
                ),
            ));
        }
        range("mass_kg", self.mass_kg, 1.0, 500.0)?;
        range("initial_rest_s", self.initial_rest_s, 0.0, 3600.0)?;
        range("final_rest_s", self.final_rest_s, 0.0, 3600.0)?;
        range("variability", self.variability, 0.0, 0.1)?;
        range("impact_scale", self.impact_scale, 0.0, 5.0)?;
        range(
            "vibration_frequency_scale",
            self.vibration_frequency_scale,
            0.2,
            5.0,
        )?;
        if let Some(strap) = &self.strap {
            range("strap.amplitude_m", strap.amplitude_m, 0.0, 0.01)?;
            // Below the burst's own decay the "oscillation" would not be one.
            range("strap.frequency_hz", strap.frequency_hz, 5.0, 200.0)?;
        }
        // Below 0.05 the filter's time constant nears a stride: no IMU filter
        // is that slow; at 0.5 and above it passes what the samples alias.
        if self.anti_alias_fraction != 0.0 {
            range("anti_alias_fraction", self.anti_alias_fraction, 0.05, 0.49)?;
        }
        // Minetti et al. 2002's running measurements span ±45 %.
        range("grade", self.grade, -0.45, 0.45)?;
        for turn in &self.turns {
            range("turns", turn.angle_deg, -3600.0, 3600.0)?;
            if turn.strides == 0 || turn.first_stride + turn.strides > self.strides {
                return Err(SimError::setting(
                    "turns",
                    format!(
                        "turn {turn:?} must cover strides inside 0..{}",
                        self.strides
                    ),
                ));
            }
            if (turn.angle_deg / turn.strides as f64).abs() > 60.0 {
                return Err(SimError::setting(
                    "turns",
                    format!("turn {turn:?} exceeds 60° per stride"),
                ));
            }
        }
        for (name, v) in [
            ("mounting", self.mounting.roll_deg),
            ("mounting", self.mounting.pitch_deg),
            ("mounting", self.mounting.yaw_deg),
        ] {
            range(name, v, -45.0, 45.0)?;
        }
        let (s, f) = (self.foot.sensor_m, self.foot.forefoot_m);
        if !(s.0.iter().chain(f.0.iter()).all(|x| x.is_finite())
            && f.y() > 0.05
            && f.y() < 0.4
            && s.z() > 0.0
            && s.z() < 0.3)
        {
            return Err(SimError::setting(
                "foot",
                "forefoot must be 5–40 cm ahead of the heel, sensor 0–30 cm above the sole",
            ));
        }
        self.errors.validate()
    }
}
