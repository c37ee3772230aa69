//! A sensor turned in its mount, against the simulator: the same run with
//! the sensor turned a quarter, half and three quarters of a turn about the
//! vertical (its signals rotated the other way) gives the same events and
//! strides as the sensor on the foot's axis, at walking and running speeds;
//! a sensor 15° off is left as it is. The direction found is the foot's
//! travel, which includes its toe-out (the simulator's 12° walking, 25°
//! running: measured 9° and 22°).

use siana_core::pipeline::{analyze, Analysis, Method, PipelineSettings, YawSource};
use siana_core::sensor::ImuSeries;
use siana_core::sensor_yaw::turn_about_z;
use siana_lab::sim::{simulate, SimulationSettings};

fn run(series: &ImuSeries) -> Analysis {
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    analyze(series, &settings, None, None, &mut ()).expect("analyses")
}

/// The signals of a sensor mounted so that the foot's forward axis lies
/// `deg` from the sensor's +Y (counter-clockwise seen from above): the
/// sensor's +Y points `-deg` from the foot's.
fn mounted(series: &ImuSeries, deg: f64) -> ImuSeries {
    let mut s = series.clone();
    turn_about_z(&mut s, -deg);
    s
}

#[test]
fn a_turned_sensor_is_turned_back_at_every_speed() {
    for (speed, seed) in [(1.2, 1), (3.0, 2), (5.0, 3)] {
        let series = simulate(&SimulationSettings {
            speed_m_s: speed,
            strides: 20,
            seed,
            ..SimulationSettings::default()
        })
        .expect("simulates")
        .series;
        let straight = run(&series);
        assert_eq!(straight.sensor_yaw.applied_deg, 0.0, "{speed} m/s");
        assert_eq!(straight.sensor_yaw.source, YawSource::Estimated);
        let heading = straight
            .sensor_yaw
            .travel
            .expect("steps")
            .heading_rad
            .to_degrees();
        eprintln!("{speed} m/s: heading {heading:.1}");
        // The toe-out: the travel lies outward (counter-clockwise for the
        // right foot) of the foot's axis, by less than the gait's 12–25°.
        assert!(
            (0.0..25.0).contains(&heading),
            "{speed} m/s: heading {heading}"
        );
        for deg in [90.0, 180.0, -90.0] {
            let a = run(&mounted(&series, deg));
            assert_eq!(a.sensor_yaw.applied_deg, deg, "{speed} m/s, {deg}°");
            assert_eq!(a.sensor_yaw.rejected_deg, None);
            // Quarter turns are exact axis swaps: the same events, sample
            // for sample, and the same strides to rounding.
            assert_eq!(a.events, straight.events, "{speed} m/s, {deg}°");
            assert_eq!(a.strides.len(), straight.strides.len());
            for (s, t) in a.strides.iter().zip(&straight.strides) {
                assert!(
                    (s.stride_length_m - t.stride_length_m).abs() < 1e-9,
                    "{speed} m/s, {deg}°: {} vs {}",
                    s.stride_length_m,
                    t.stride_length_m
                );
            }
        }
        // 15° off: not turned, and the heading moves by the 15°.
        let a = run(&mounted(&series, 15.0));
        assert_eq!(a.sensor_yaw.applied_deg, 0.0, "{speed} m/s");
        let h = a.sensor_yaw.travel.expect("steps").heading_rad.to_degrees();
        assert!(
            (h - heading - 15.0).abs() < 3.0,
            "{speed} m/s: {h} vs {heading} + 15"
        );
    }
}
