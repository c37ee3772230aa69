//! The running dynamics (docs/metrics.md) on the simulator: our events'
//! contact and flight times against the simulator's true ones in the same
//! models, and what a 70 kg run at 3.5 m/s reads.

use siana_core::metrics::FlightSource;
use siana_lab::eval::dynamics::simulator_check;
use siana_lab::sim::SimulationSettings;

fn run(speed_m_s: f64) -> SimulationSettings {
    SimulationSettings {
        speed_m_s,
        strides: 30,
        mass_kg: 70.0,
        ..SimulationSettings::default()
    }
}

fn sloped(grade: f64) -> SimulationSettings {
    SimulationSettings { grade, ..run(3.5) }
}

#[test]
fn our_events_give_the_models_of_the_true_times_within_5_pct() {
    for settings in [run(2.5), run(3.5), run(4.5), sloped(0.05), sloped(-0.05)] {
        let speed = settings.speed_m_s;
        let c = simulator_check(&settings, FlightSource::default()).unwrap();
        assert!(
            c.matched >= 25,
            "{speed} m/s: {} strides matched",
            c.matched
        );
        for (name, v) in [
            ("peak force", c.peak_force_bw),
            ("oscillation", c.oscillation_m),
            ("vertical stiffness", c.vertical_stiffness),
            ("running power", c.power_w_kg),
        ] {
            eprintln!(
                "{speed} m/s, grade {}: {name}: ours {:.4}, truth {:.4} ({:+.2} %, median |e| {:.2} %)",
                settings.grade,
                v.ours_mean,
                v.truth_mean,
                100.0 * v.mean_rel_error(),
                100.0 * v.median_abs_rel_error
            );
            assert!(v.mean_rel_error().abs() < 0.05, "{speed} m/s {name}: {v:?}");
        }
    }
}

#[test]
fn a_70_kg_run_at_3_5_m_s_reads_as_runners_tools_do() {
    let c = simulator_check(&run(3.5), FlightSource::default()).unwrap();
    let bw = c.summary_bw.unwrap();
    let osc = c.summary_oscillation_m.unwrap();
    let power = c.summary_power_w.unwrap();
    eprintln!(
        "3.5 m/s, 70 kg: {bw:.2} BW, {:.1} cm, {power:.0} W",
        100.0 * osc
    );
    // Runners' tools for such a run (issue 19): 2.0–2.8 BW peak vertical
    // force, 5–10 cm oscillation, 200–300 W.
    assert!((2.0..=2.8).contains(&bw), "{bw}");
    assert!((0.05..=0.10).contains(&osc), "{osc}");
    assert!((200.0..=300.0).contains(&power), "{power}");
}

#[test]
fn the_grade_scales_running_power_as_minetti() {
    // ±5 %: C_r(±0.05)/C_r(0) = 1.25 and 0.76 (Minetti et al. 2002).
    let flat = simulator_check(&run(3.5), FlightSource::default()).unwrap();
    for grade in [0.05, -0.05] {
        let c = simulator_check(&sloped(grade), FlightSource::default()).unwrap();
        let want = siana_core::metrics::dynamics::grade_factor(grade);
        let got = c.power_w_kg.ours_mean / flat.power_w_kg.ours_mean;
        eprintln!("grade {grade}: power ratio {got:.3}, Minetti {want:.3}");
        // The speeds of the two runs differ by their own stride variability
        // (≈ 1 %), the grade read from the foot's trajectory by its drift.
        assert!((got / want - 1.0).abs() < 0.05, "{grade}: {got} vs {want}");
    }
}
