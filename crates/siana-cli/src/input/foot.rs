//! `--foot left`: a left-foot recording is mirrored through the sagittal
//! plane to a right foot's ([`ImuSeries::mirror_sagittal`]), analysed as
//! one, and its results mirrored back where they have a handedness: turns
//! (left is positive, as seen from above), the sensor's yaw and travel
//! heading, the calibration (in the sensor's own axes), the trajectory.
//! Pronation and the strike angle are anatomical (eversion is pronation on
//! either foot; the pitch lies in the sagittal plane): a mirror keeps them.
//!
//! [`ImuSeries::mirror_sagittal`]: siana_core::sensor::ImuSeries::mirror_sagittal

use siana_core::calibration::multipose::{AccelerometerModel, SensorModel};
use siana_core::calibration::rest::RestPeriod;
use siana_core::calibration::Calibration;
use siana_core::error::CoreError;
use siana_core::math::{Mat3, Quat, Vec3};
use siana_core::pipeline::{Analysis, CalibrationResult, Observer, PipelineSettings};
use siana_core::sensor::ImuSeries;
use siana_core::strides::eskf::TrajectorySample;

use super::time::Gap;
use crate::gaps::analyze_around_gaps;

use super::Foot;

/// The accelerometer's mirror (a vector): `x → −x`.
const M_ACC: Mat3 = Mat3([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
/// The gyroscope's mirror (a pseudovector): `y, z → −y, −z`.
const M_GYR: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);

/// A calibration moved between the sensor's axes and their mirror image
/// (its own inverse): `K_A → M K_A M`, `b → P b`, `K_ω → P K_ω P`, the
/// accelerometer offset `o → M o`.
pub fn mirror_calibration(c: &Calibration) -> Calibration {
    Calibration {
        k_a: M_ACC.mul_mat(&c.k_a).mul_mat(&M_ACC),
        gyro_bias_rad_s: M_GYR.mul_vec(c.gyro_bias_rad_s),
        k_omega: M_GYR.mul_mat(&c.k_omega).mul_mat(&M_GYR),
        // An offset is a vector, mirrored as the accelerometer's readings.
        acc_offset_m_s2: c.acc_offset_m_s2.map(|o| M_ACC.mul_vec(o)),
    }
}

/// A multi-pose sensor model moved between the sensor's axes and their
/// mirror image (its own inverse): `T K → M T K M` (the scales stay, the
/// x–y and x–z misalignments change sign), `o → M o`, `b → P b`, the
/// gyro's per-axis scale unchanged.
pub fn mirror_model(m: &SensorModel) -> SensorModel {
    let a = &m.accelerometer;
    let [xy, xz, yz] = a.misalignment_rad.0;
    SensorModel {
        accelerometer: AccelerometerModel {
            scale: a.scale,
            misalignment_rad: Vec3::new(-xy, -xz, yz),
            offset_m_s2: M_ACC.mul_vec(a.offset_m_s2),
        },
        gyro_bias_rad_s: M_GYR.mul_vec(m.gyro_bias_rad_s),
        // A per-axis scale is its own mirror (P diag(s) P = diag(s)).
        gyro_scale: m.gyro_scale,
    }
}

/// A gyro matrix K_ω moved between the sensor's axes and their mirror
/// image: `P K_ω P`.
pub fn mirror_gyro_matrix(k: &Mat3) -> Mat3 {
    M_GYR.mul_mat(k).mul_mat(&M_GYR)
}

/// The model as it applies to a series read for `foot` (a left foot's is
/// mirrored on reading; `auto`'s is not).
pub fn model_for(m: &SensorModel, foot: Foot) -> SensorModel {
    match foot {
        Foot::Left => mirror_model(m),
        _ => *m,
    }
}

/// An analysis of the mirrored recording as the left foot's: turns and
/// headings negated, the calibration in the sensor's own axes. (The events
/// are renamed by the exporters, which know the foot.)
pub fn to_foot(analysis: &mut Analysis, foot: Foot) {
    if foot != Foot::Left {
        return;
    }
    for s in &mut analysis.strides {
        s.turning_angle_deg = s.turning_angle_deg.map(|t| -t);
    }
    let sum = &mut analysis.summary;
    sum.total_turning_angle_deg = sum.total_turning_angle_deg.map(|t| -t);
    let y = &mut analysis.sensor_yaw;
    y.applied_deg = -y.applied_deg + 0.0;
    y.rejected_deg = y.rejected_deg.map(|d| -d);
    if let Some(t) = &mut y.travel {
        t.heading_rad = -t.heading_rad;
    }
    analysis.calibration.calibration = mirror_calibration(&analysis.calibration.calibration);
}

/// A trajectory sample of the mirrored recording in the left foot's own
/// world: `x → −x` for positions, velocities and accelerations, and the
/// attitude `R → M R M` (quaternion `(w, x, y, z) → (w, x, −y, −z)`).
pub fn mirror_sample(s: &TrajectorySample) -> TrajectorySample {
    let m = |v: Vec3| Vec3::new(-v.x(), v.y(), v.z());
    let q = s.orientation;
    let v = q.vector();
    TrajectorySample {
        orientation: Quat::new(q.w(), v.x(), -v.y(), -v.z()),
        linear_acc_m_s2: m(s.linear_acc_m_s2),
        velocity_m_s: m(s.velocity_m_s),
        position_m: m(s.position_m),
        zero_velocity: s.zero_velocity,
    }
}

/// The event names of `foot`'s recording: (its landings, its toe-offs,
/// the other foot's landings felt through the body).
pub fn event_names(foot: Foot) -> (&'static str, &'static str, &'static str) {
    match foot {
        Foot::Left => ("left landings", "left toe-offs", "right landings"),
        _ => ("right landings", "right toe-offs", "left landings"),
    }
}

/// An observer that hands `inner` the trajectory in the foot's own world
/// ([`mirror_sample`] for a left foot), everything else as it comes.
pub struct FootObserver<'a> {
    pub inner: &'a mut dyn siana_core::pipeline::Observer,
    pub foot: Foot,
}

impl siana_core::pipeline::Observer for FootObserver<'_> {
    fn stage_started(&mut self, stage: siana_core::pipeline::Stage) {
        self.inner.stage_started(stage);
    }
    fn stage_finished(&mut self, stage: siana_core::pipeline::Stage) {
        self.inner.stage_finished(stage);
    }
    fn progress(&mut self, stage: siana_core::pipeline::Stage, done: usize, total: usize) {
        self.inner.progress(stage, done, total);
    }
    fn wants_trajectory(&self) -> bool {
        self.inner.wants_trajectory()
    }
    fn trajectory(&mut self, k: usize, sample: &TrajectorySample) {
        match self.foot {
            Foot::Left => self.inner.trajectory(k, &mirror_sample(sample)),
            _ => self.inner.trajectory(k, sample),
        }
    }
    fn part(&mut self, number: usize) {
        self.inner.part(number);
    }
}

/// The analysis of a recording read by [`super::check_recording`] (a left
/// foot's series already mirrored, `--foot auto`'s not), for its foot, with
/// the results in the foot's own terms ([`to_foot`]). `series` is handed
/// over (the pipeline calibrates it in place, [`analyze_owned`]); with
/// `keep` a copy comes back, in the sensor's own axes (for the report's
/// signals). `saved` is a calibration in the sensor's axes.
/// `--foot auto` (best effort) analyses the recording both ways and keeps
/// the reading whose stances pronate more ([`auto_foot`]); with an observer
/// that wants the trajectory the kept reading runs a third time for it.
/// Each run is handed its own copy only where the series is read again
/// after it. Returns the analysis, the pipeline's warnings, the foot and
/// the kept series.
///
/// [`analyze_owned`]: siana_core::pipeline::analyze_owned
#[allow(clippy::too_many_arguments)]
pub fn analyze_foot(
    series: ImuSeries,
    keep: bool,
    gaps: &[Gap],
    settings: &PipelineSettings,
    saved: Option<&CalibrationResult>,
    rest: Option<RestPeriod>,
    foot: Foot,
    observer: &mut dyn Observer,
) -> Result<FootAnalysis, CoreError> {
    let mirrored_saved = saved.map(|c| CalibrationResult {
        calibration: mirror_calibration(&c.calibration),
        ..*c
    });
    let saved_for = |f: Foot| match f {
        Foot::Left => mirrored_saved.as_ref(),
        _ => saved,
    };
    // `series` to run when `again` (it is read after the run), else itself.
    let copy_if = |s: &mut Option<ImuSeries>, again: bool| match again {
        true => s.clone(),
        false => s.take(),
    };
    let mut series = Some(series);
    let (mut analysis, mut warnings, chosen) = match foot {
        Foot::Right | Foot::Left => {
            let run = copy_if(&mut series, keep).unwrap_or_default();
            let (a, w) = analyze_around_gaps(
                run,
                gaps,
                settings,
                saved_for(foot),
                rest,
                &mut FootObserver {
                    inner: observer,
                    foot,
                },
            )?;
            if foot == Foot::Left {
                if let Some(s) = &mut series {
                    s.mirror_sagittal();
                }
            }
            (a, w, foot)
        }
        Foot::Auto => {
            let wants = observer.wants_trajectory();
            let run = copy_if(&mut series, true).unwrap_or_default();
            let right = analyze_around_gaps(run, gaps, settings, saved, rest, &mut ())?;
            if let Some(s) = &mut series {
                s.mirror_sagittal();
            }
            let run = copy_if(&mut series, keep || wants).unwrap_or_default();
            let left =
                analyze_around_gaps(run, gaps, settings, saved_for(Foot::Left), rest, &mut ())?;
            let (chosen, note) = auto_foot(&right.0, &left.0);
            // Back in the sensor's own axes (a mirror is its own inverse).
            if let Some(s) = &mut series {
                s.mirror_sagittal();
            }
            let (a, mut w) = match (chosen, wants) {
                (_, true) => {
                    let mut run = copy_if(&mut series, keep).unwrap_or_default();
                    if chosen == Foot::Left {
                        run.mirror_sagittal();
                    }
                    analyze_around_gaps(
                        run,
                        gaps,
                        settings,
                        saved_for(chosen),
                        rest,
                        &mut FootObserver {
                            inner: observer,
                            foot: chosen,
                        },
                    )?
                }
                (Foot::Left, false) => left,
                _ => right,
            };
            w.push(note);
            (a, w, chosen)
        }
    };
    to_foot(&mut analysis, chosen);
    warnings.shrink_to_fit();
    Ok(FootAnalysis {
        analysis,
        warnings,
        foot: chosen,
        series: series.filter(|_| keep),
    })
}

/// What [`analyze_foot`] gives.
pub struct FootAnalysis {
    pub analysis: Analysis,
    /// The pipeline's warnings (skipped segments, `--foot auto`'s choice).
    pub warnings: Vec<String>,
    /// The foot the recording was analysed as.
    pub foot: Foot,
    /// With `keep`: the series in the sensor's own axes.
    pub series: Option<ImuSeries>,
}

/// `--foot auto`'s rule, a best effort: the foot whose reading pronates
/// more (mean pronation excursion over the strides). After landing the
/// foot everts (pronates) on either side; read as the other foot, that
/// eversion is an inversion and the excursion small. On the shared gait
/// recordings with a reference (31 PyShoe right feet, gaitmap's two feet)
/// the right reading pronates more on all 33, by 0.5° at the least
/// (PyShoe 2017-11-22-11-49-03: 7.2° against 6.7°) and by 5° or more on
/// 30 of them. A foot that supinates would be read as the other.
pub fn auto_foot(right: &Analysis, left: &Analysis) -> (Foot, String) {
    let p = |a: &Analysis| a.summary.mean_pronation_excursion_deg;
    let (chosen, why) = match (p(right), p(left)) {
        (Some(r), Some(l)) => (
            if l > r { Foot::Left } else { Foot::Right },
            format!("the stances pronate {r:.1}° read as a right foot and {l:.1}° as a left"),
        ),
        _ => (
            Foot::Right,
            "no stance to read the pronation of".to_string(),
        ),
    };
    (
        chosen,
        format!(
            "--foot auto: {why}: analysed as the {} foot (a best effort: the reading that pronates more, right on all 33 shared gait recordings; give --foot to be sure)",
            chosen.name()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_mirror_applied_to_the_mirrored_series_is_the_mirrored_calibrated_series() {
        let m = SensorModel {
            accelerometer: AccelerometerModel {
                scale: Vec3::new(0.93, 1.01, 0.98),
                misalignment_rad: Vec3::new(0.01, -0.02, 0.03),
                offset_m_s2: Vec3::new(0.5, -0.7, 0.9),
            },
            gyro_bias_rad_s: Vec3::new(0.05, -0.04, 0.03),
            gyro_scale: Vec3::new(1.01, 0.99, 1.02),
        };
        let series = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: vec![Vec3::new(1.0, 2.0, 9.0), Vec3::new(-3.0, 0.5, 8.0)],
            gyr_rad_s: vec![Vec3::new(0.3, -0.2, 0.1), Vec3::new(-1.0, 2.0, 0.5)],
        };
        let mut a = m.apply(&series);
        a.mirror_sagittal();
        let mut mirrored = series.clone();
        mirrored.mirror_sagittal();
        let b = mirror_model(&m).apply(&mirrored);
        for k in 0..2 {
            assert!((a.acc_m_s2[k] - b.acc_m_s2[k]).norm() < 1e-12);
            assert!((a.gyr_rad_s[k] - b.gyr_rad_s[k]).norm() < 1e-12);
        }
        assert_eq!(mirror_model(&mirror_model(&m)), m);
    }

    #[test]
    fn calibration_mirror_is_its_own_inverse_and_matches_the_series_mirror() {
        let c = Calibration {
            k_a: Mat3([[1.01, 0.02, -0.03], [0.04, 0.99, 0.05], [-0.06, 0.07, 1.02]]),
            gyro_bias_rad_s: Vec3::new(0.01, -0.02, 0.03),
            k_omega: Mat3([[1.0, 0.01, 0.02], [0.03, 1.0, 0.04], [0.05, 0.06, 1.0]]),
            acc_offset_m_s2: Some(Vec3::new(0.2, -0.1, 0.05)),
        };
        let back = mirror_calibration(&mirror_calibration(&c));
        assert_eq!(back, c);
        // K_A (a − o) applied then mirrored = the mirrored calibration
        // applied to the mirrored reading.
        let a = Vec3::new(0.3, -1.2, 9.7);
        let m = mirror_calibration(&c);
        let lhs = M_ACC.mul_vec(c.k_a.mul_vec(a - c.acc_offset()));
        let rhs = m.k_a.mul_vec(M_ACC.mul_vec(a) - m.acc_offset());
        assert!((lhs - rhs).norm() < 1e-12);
    }
}
