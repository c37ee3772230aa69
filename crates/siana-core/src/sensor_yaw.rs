//! The sensor's yaw on the foot ([`SensorYaw`]): estimated from the
//! direction the foot travels in during its swings, rounded to a quarter
//! turn, and checked against the impacts (a walk backward or sideways is not
//! a turned sensor).

use alloc::vec::Vec;

use crate::error::CoreError;
use crate::events::cycle::direction::TravelDirection;
use crate::events::GaitEvents;
use crate::math::Vec3;
use crate::metrics::shock::IMPACT_WINDOW_S;
use crate::sensor::{ImuSamples, ImuSeries};

/// The sensor's yaw on the foot: the angle from its forward axis (+Y of
/// frame L) to the foot's, counter-clockwise seen from above. The analysis
/// turns the calibrated signals by it, so that +Y is the foot's forward
/// axis for the events (which read the pitch rate on X) and the rotation
/// metrics (roll about Y).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SensorYaw {
    /// From the steps, where the swings are measured (`--method
    /// gyro-zupt`): a device turned in its mount sits a quarter, half or
    /// three quarters of a turn from the foot's axis, so the direction the
    /// foot travels in ([`TravelDirection`]) is rounded to the nearest
    /// quarter turn, and used when at least [`MOUNT_MIN_STEPS`] steps agree
    /// on it ([`MOUNT_MIN_RESULTANT`]). A sensor within 45° of the foot's
    /// axis is left as it is: the foot's own toe-out (≈ 5–20°) is in that
    /// angle, and the events read the sagittal rate well there.
    #[default]
    Auto,
    /// Turned by this many degrees (0: as it is).
    Given(f64),
}

impl SensorYaw {
    /// `auto`, or an angle in degrees (the CLI's `--sensor-yaw`).
    pub fn parse(text: &str) -> Result<SensorYaw, CoreError> {
        match text.trim() {
            "auto" => Ok(SensorYaw::Auto),
            v => match v.parse::<f64>() {
                Ok(deg) if deg.is_finite() => Ok(SensorYaw::Given(deg)),
                _ => Err(CoreError::setting(
                    "sensor_yaw",
                    "takes `auto` or an angle in degrees (e.g. 180 for a sensor mounted backward)",
                )),
            },
        }
    }
}

/// Fewest steps (swings of at least `step_min_length_m`) [`SensorYaw::Auto`]
/// turns the sensor on.
pub const MOUNT_MIN_STEPS: usize = 6;

/// Mean resultant length of the steps' headings (0–1) [`SensorYaw::Auto`]
/// needs: 0.5 is a circular spread of ≈ 67°, which walking and running
/// with turns stay well inside (0.7–1.0 on the shared gait recordings) and
/// shuffling, crawling and turning on the spot do not.
pub const MOUNT_MIN_RESULTANT: f64 = 0.5;

/// How the analysis turned the sensor ([`SensorYaw`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorYawReport {
    /// The yaw the signals were turned by, degrees in (−180, 180].
    pub applied_deg: f64,
    pub source: YawSource,
    /// The foot's travel direction in the sensor's frame, where the swings
    /// were measured.
    pub travel: Option<TravelDirection>,
    /// The turn the steps proposed (their travel 45° or more off the
    /// sensor's axis) when, read with the sensor as it is, the landings
    /// matched the impacts better ([`landing_impact`]): it was kept as it
    /// is (a walk backward or sideways, not a turned sensor).
    pub rejected_deg: Option<f64>,
}

/// How strongly the impacts follow the `landings` (samples) of `series`:
/// the median over the landings of the largest rate of change of ‖a‖
/// (m/s³, frame-free) in [`IMPACT_WINDOW_S`]. 0 without a landing.
pub fn landing_impact(series: &ImuSeries, landings: &[usize]) -> f64 {
    landing_impact_of(series, landings)
}

/// [`landing_impact`] of samples read on the fly ([`ImuSamples`]).
pub fn landing_impact_of<S: ImuSamples + ?Sized>(series: &S, landings: &[usize]) -> f64 {
    let fs = series.sample_rate_hz();
    let acc = |k: usize| series.acc_at(k);
    let n = series.len();
    let (before, after) = (
        libm::round(IMPACT_WINDOW_S.0 * fs) as usize,
        libm::round(IMPACT_WINDOW_S.1 * fs) as usize,
    );
    let mut peaks: Vec<f64> = landings
        .iter()
        .filter_map(|&k| {
            let (a, b) = (k.saturating_sub(before).max(1), (k + after).min(n));
            (a < b).then(|| {
                (a..b)
                    .map(|i| (acc(i).norm() - acc(i - 1).norm()).abs() * fs)
                    .fold(0.0, f64::max)
            })
        })
        .collect();
    if peaks.is_empty() {
        return 0.0;
    }
    peaks.sort_by(f64::total_cmp);
    peaks[peaks.len() / 2]
}

/// Where [`SensorYawReport::applied_deg`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YawSource {
    /// From the steps ([`SensorYaw::Auto`]).
    Estimated,
    /// [`SensorYaw::Given`].
    Given,
    /// [`SensorYaw::Auto`] with a method that measures no swings: as it is.
    #[default]
    AsIs,
}

impl YawSource {
    pub fn name(self) -> &'static str {
        match self {
            YawSource::Estimated => "estimated",
            YawSource::Given => "given",
            YawSource::AsIs => "as-is",
        }
    }
}

/// `deg` in (−180, 180].
fn wrap_deg(deg: f64) -> f64 {
    let d = libm::fmod(deg, 360.0) + 0.0; // + 0.0: no −0
    if d > 180.0 {
        d - 360.0
    } else if d <= -180.0 {
        d + 360.0
    } else {
        d
    }
}

/// The quarter turn nearest `deg`, degrees in (−180, 180].
pub fn nearest_quarter_turn_deg(deg: f64) -> f64 {
    wrap_deg(libm::round(deg / 90.0) * 90.0)
}

/// The yaw [`SensorYaw::Auto`] applies for the travel direction found.
fn mount_yaw_deg(travel: Option<&TravelDirection>) -> f64 {
    match travel {
        Some(t) if t.swings >= MOUNT_MIN_STEPS && t.resultant >= MOUNT_MIN_RESULTANT => {
            nearest_quarter_turn_deg(t.heading_rad.to_degrees())
        }
        _ => 0.0,
    }
}

/// The turn of [`turn_about_z`] by one angle, for one sample at a time (a
/// series read on the fly): the same values as the series turned in place.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ZTurn(Option<(f64, f64)>);

impl ZTurn {
    /// The turn by `deg` (none for a multiple of 360°).
    pub fn by_deg(deg: f64) -> Self {
        ZTurn(turn_sin_cos(deg))
    }
    pub fn apply(&self, v: Vec3) -> Vec3 {
        match self.0 {
            Some((s, c)) => turn_by(v, s, c),
            None => v,
        }
    }
    /// Component `axis` of [`ZTurn::apply`] of the vector whose components
    /// `v` gives (only those the component needs are asked for).
    pub fn apply_axis(&self, axis: usize, v: impl Fn(usize) -> f64) -> f64 {
        match (self.0, axis) {
            (None, _) | (_, 2) => v(axis),
            (Some((s, c)), 0) => c * v(0) + s * v(1),
            (Some((s, c)), _) => -s * v(0) + c * v(1),
        }
    }
}

/// Both sensors of `series` expressed in a frame turned by `deg` about Z
/// (counter-clockwise seen from above): its +Y is the old frame's direction
/// `deg` from +Y. Quarter turns are exact (axes swapped and negated). The
/// calibrated series keeps the gyroscope in the sensor's own axes (only the
/// accelerometer is levelled by K_A), so there both are turned about the
/// sensor's Z: a device turned in its mount turns about that axis, and for
/// another angle the difference from the levelled vertical is at most the
/// sensor's tilt.
pub fn turn_about_z(series: &mut ImuSeries, deg: f64) {
    let Some((s, c)) = turn_sin_cos(deg) else {
        return;
    };
    // v' = R_z(−d) v.
    let turn = |v: &mut Vec3| *v = turn_by(*v, s, c);
    series.acc_m_s2.iter_mut().for_each(turn);
    series.gyr_rad_s.iter_mut().for_each(turn);
}

/// One vector turned as [`turn_about_z`] turns a series.
pub fn turned_about_z(v: Vec3, deg: f64) -> Vec3 {
    turn_sin_cos(deg).map_or(v, |(s, c)| turn_by(v, s, c))
}

/// `(sin, cos)` of a turn by `deg`, exact for quarter turns; `None` for none.
fn turn_sin_cos(deg: f64) -> Option<(f64, f64)> {
    let d = wrap_deg(deg);
    if d == 0.0 {
        return None;
    }
    Some(match d {
        90.0 => (1.0, 0.0),
        180.0 => (0.0, -1.0),
        -90.0 => (-1.0, 0.0),
        _ => {
            let r = d.to_radians();
            (libm::sin(r), libm::cos(r))
        }
    })
}

/// `R_z(−d) v` for `(sin d, cos d)`.
fn turn_by(v: Vec3, s: f64, c: f64) -> Vec3 {
    let (x, y) = (v.x(), v.y());
    Vec3::new(c * x + s * y, -s * x + c * y, v.z())
}

/// The yaw `setting` proposes ([`SensorYaw::Auto`] from the steps'
/// `travel` where the method measures swings, `estimated`), before the
/// impacts are checked.
fn proposed_yaw(
    setting: SensorYaw,
    travel: Option<TravelDirection>,
    estimated: bool,
) -> Result<SensorYawReport, CoreError> {
    if let SensorYaw::Given(d) = setting {
        if !d.is_finite() {
            return Err(CoreError::setting(
                "sensor_yaw",
                "must be a finite angle in degrees",
            ));
        }
    }
    Ok(SensorYawReport {
        applied_deg: match setting {
            SensorYaw::Auto => mount_yaw_deg(travel.as_ref()),
            SensorYaw::Given(d) => wrap_deg(d),
        },
        source: match setting {
            SensorYaw::Given(_) => YawSource::Given,
            SensorYaw::Auto if estimated => YawSource::Estimated,
            SensorYaw::Auto => YawSource::AsIs,
        },
        travel,
        rejected_deg: None,
    })
}

/// Steps that go backward or sideways along the sensor could also be a
/// walk backward (or sideways) from start to end with the sensor on the
/// foot's axis: read as it is, its landings fall on the impacts; read
/// turned, elsewhere (a backward walk's lift-offs). The reading whose
/// landings the impacts follow is kept (`impact`: [`landing_impact`] on
/// the calibrated series as it is); only an estimated turn is checked.
fn checked(report: &SensorYawReport) -> bool {
    report.source == YawSource::Estimated && report.applied_deg != 0.0
}

/// The reading kept of the two [`checked`] ones.
fn keep_followed(
    report: &mut SensorYawReport,
    on_turned: GaitEvents,
    as_is: GaitEvents,
    impact: impl Fn(&GaitEvents) -> f64,
) -> GaitEvents {
    if impact(&as_is) > impact(&on_turned) {
        report.rejected_deg = Some(report.applied_deg);
        report.applied_deg = 0.0;
        as_is
    } else {
        on_turned
    }
}

/// The gait events of `calibrated`, read in the foot's frame: the yaw
/// `setting` (`proposed_yaw`, `checked`) is applied to `calibrated` in
/// place, and `events_of(series, deg)` reads the events of the calibrated
/// series turned by `deg`.
pub fn events_in_foot_frame(
    calibrated: &mut ImuSeries,
    setting: SensorYaw,
    travel: Option<TravelDirection>,
    estimated: bool,
    events_of: impl Fn(&ImuSeries, f64) -> Result<GaitEvents, CoreError>,
) -> Result<(GaitEvents, SensorYawReport), CoreError> {
    let mut sensor_yaw = proposed_yaw(setting, travel, estimated)?;
    let proposed = sensor_yaw.applied_deg;
    let events = if checked(&sensor_yaw) {
        let mut turned = calibrated.clone();
        turn_about_z(&mut turned, proposed);
        let on_turned = events_of(&turned, proposed)?;
        let as_is = events_of(calibrated, 0.0)?;
        let impact = |e: &GaitEvents| landing_impact(calibrated, &e.right_initial_contact);
        let events = keep_followed(&mut sensor_yaw, on_turned, as_is, impact);
        if sensor_yaw.applied_deg != 0.0 {
            *calibrated = turned;
        }
        events
    } else {
        turn_about_z(calibrated, proposed);
        events_of(calibrated, proposed)?
    };
    Ok((events, sensor_yaw))
}

/// [`events_in_foot_frame`] of a calibrated series read on the fly: no
/// turned copy. `events_of(deg)` reads the events of the calibrated series
/// turned by `deg`, `impact(events)` how strongly the impacts of the series
/// as it is follow their landings ([`landing_impact_of`]); the caller
/// turns what it keeps by the yaw applied.
pub fn events_in_foot_frame_of(
    setting: SensorYaw,
    travel: Option<TravelDirection>,
    estimated: bool,
    events_of: impl Fn(f64) -> Result<GaitEvents, CoreError>,
    impact: impl Fn(&GaitEvents) -> f64,
) -> Result<(GaitEvents, SensorYawReport), CoreError> {
    let mut sensor_yaw = proposed_yaw(setting, travel, estimated)?;
    let proposed = sensor_yaw.applied_deg;
    let events = if checked(&sensor_yaw) {
        let on_turned = events_of(proposed)?;
        let as_is = events_of(0.0)?;
        keep_followed(&mut sensor_yaw, on_turned, as_is, impact)
    } else {
        events_of(proposed)?
    };
    Ok((events, sensor_yaw))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn travel(deg: f64, resultant: f64, swings: usize) -> TravelDirection {
        TravelDirection {
            heading_rad: deg.to_radians(),
            resultant,
            swings,
        }
    }

    #[test]
    fn auto_turns_only_a_clear_quarter_turn_or_more() {
        let yaw = |t: TravelDirection| mount_yaw_deg(Some(&t));
        // The foot's toe-out and a sensor on the foot's axis: as it is.
        assert_eq!(yaw(travel(29.0, 0.97, 30)), 0.0);
        assert_eq!(yaw(travel(-44.0, 0.97, 30)), 0.0);
        // A device turned in its mount.
        assert_eq!(yaw(travel(46.0, 0.97, 30)), 90.0);
        assert_eq!(yaw(travel(-177.0, 0.99, 12)), 180.0);
        assert_eq!(yaw(travel(178.0, 0.99, 12)), 180.0);
        assert_eq!(yaw(travel(-95.0, 0.9, 6)), -90.0);
        // Too few steps, or steps every way (shuffling, turning on the spot).
        assert_eq!(yaw(travel(180.0, 0.99, MOUNT_MIN_STEPS - 1)), 0.0);
        assert_eq!(yaw(travel(180.0, 0.49, 30)), 0.0);
        assert_eq!(mount_yaw_deg(None), 0.0);
    }

    #[test]
    fn a_quarter_turn_maps_the_axes_exactly() {
        let series = |v: Vec3| ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![v],
            gyr_rad_s: alloc::vec![v * 2.0],
        };
        let v = Vec3::new(0.3, -1.7, 9.0);
        for (deg, want) in [
            (90.0, Vec3::new(-1.7, -0.3, 9.0)),
            (180.0, Vec3::new(-0.3, 1.7, 9.0)),
            (-90.0, Vec3::new(1.7, 0.3, 9.0)),
            (270.0, Vec3::new(1.7, 0.3, 9.0)),
            (360.0, v),
        ] {
            let mut s = series(v);
            turn_about_z(&mut s, deg);
            assert_eq!((s.acc_m_s2[0], s.gyr_rad_s[0]), (want, want * 2.0), "{deg}");
        }
        // The foot's forward direction, `deg` from the sensor's +Y, becomes +Y.
        let mut s = series(Vec3::new(-libm::sin(0.5), libm::cos(0.5), 0.0));
        turn_about_z(&mut s, 0.5f64.to_degrees());
        assert!(
            (s.acc_m_s2[0] - Vec3::Y).norm() < 1e-12,
            "{:?}",
            s.acc_m_s2[0]
        );
    }

    #[test]
    fn the_landings_impacts_follow_score_higher() {
        // 1 g with a 3 g, 10 ms burst 20 ms after each of three landings.
        let fs = 200.0;
        let landings = [100usize, 300, 500];
        let acc = (0..700)
            .map(|k| {
                let burst = landings.iter().any(|&l| (l + 4..l + 6).contains(&k));
                Vec3::Z * if burst { 30.0 } else { 9.8 }
            })
            .collect();
        let series = ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: acc,
            gyr_rad_s: alloc::vec![Vec3::ZERO; 700],
        };
        let on = landing_impact(&series, &landings);
        assert!((on - 20.2 * fs).abs() < 1e-9, "{on}");
        // Landings 100 ms before or 215 ms after the bursts: no impact
        // follows them.
        assert_eq!(landing_impact(&series, &[84, 284, 484]), 0.0);
        assert_eq!(landing_impact(&series, &[148, 348, 548]), 0.0);
        assert_eq!(landing_impact(&series, &[]), 0.0);
    }

    #[test]
    fn sensor_yaw_parses_auto_and_degrees_only() {
        assert_eq!(SensorYaw::parse("auto").unwrap(), SensorYaw::Auto);
        assert_eq!(SensorYaw::parse(" -90 ").unwrap(), SensorYaw::Given(-90.0));
        for bad in ["", "backward", "inf", "NaN", "90deg"] {
            assert!(SensorYaw::parse(bad).is_err(), "{bad}");
        }
    }
}
