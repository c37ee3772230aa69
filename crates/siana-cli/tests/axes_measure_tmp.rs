use siana_cli::input;
use siana_core::axes;
use siana_core::sensor::SensorFrameSettings;

#[test]
fn measure() {
    let Some(dir) = siana_lab::data::data_dir_or_skip("m") else { return };
    let mut trials: Vec<(std::path::PathBuf, SensorFrameSettings)> = siana_lab::data::pyshoe_trials(&dir)
        .into_iter()
        .map(|p| (p, SensorFrameSettings::PYSHOE))
        .collect();
    for f in ["left_foot.csv", "right_foot.csv"] {
        trials.push((dir.join("gaitmap-walk").join(f), SensorFrameSettings::GAITMAP));
    }
    for (p, f) in trials {
        let s = input::load(&p, &f).unwrap();
        let t = axes::gravity_turn(&s).unwrap();
        let up = axes::up_direction(&s).unwrap();
        let sw = axes::swing_axis(&s, up);
        let f = |k: f64, m: bool| axes::swing_rest(&s, k, m).map_or(f64::NAN, |r| r.residual);
        let sr = axes::swing_rest(&s, 1.0, false);
        println!("{} rest r1 {:.3} mir {:.3} half {:.3} dbl {:.3} n {} T {:.3}", p.file_name().unwrap().to_string_lossy(), f(1.0, false), f(1.0, true), f(0.5, false), f(2.0, false), sr.map_or(0, |r| r.swings), sr.map_or(0.0, |r| r.median_swing_s));
        println!(
            "{} factor {:.3} expl {:.2} n {} up {:?} tilt {:.1} swing {:?} peak {:.1} ref {}",
            p.file_name().unwrap().to_string_lossy(),
            t.map_or(f64::NAN, |t| t.factor),
            t.map_or(f64::NAN, |t| t.explained),
            t.map_or(0, |t| t.samples),
            up.0.map(|x| (x * 100.0).round() / 100.0),
            axes::vertical_tilt_deg(up),
            sw.map(|v| v.0.map(|x| (x * 100.0).round() / 100.0)),
            axes::peak_rate_rad_s(&s),
            siana_lab::data::pyshoe_reference(&p).is_some()
        );
    }
}
