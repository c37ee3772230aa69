//! The running dynamics (`siana_core::metrics::dynamics`) on the
//! simulator: the models read with the contact and flight times of our own
//! events against the same models on the simulator's true times, for both
//! sources of the flight time (`FlightSource`). The markdown section of
//! the accuracy report is [`simulator_section`].

use siana_core::metrics::dynamics::{running_power_w_kg, spring_mass};
use siana_core::metrics::{FlightSource, MetricSettings, StrideMetrics};
use siana_core::pipeline::{analyze, Method, PipelineSettings};

use crate::sim::{simulate, SimError, SimulationSettings, Truth};

/// The models on one stride's true times (the simulator's events: `t_c =
/// D_f − D_o`, `t_f = I_o − D_f`, the speed its stride length over its
/// stride time, the grade its own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueDynamics {
    pub start_s: f64,
    pub peak_force_bw: f64,
    pub oscillation_m: f64,
    pub vertical_stiffness_n_m_kg: f64,
    pub power_w_kg: f64,
}

/// [`TrueDynamics`] of each running stride of `truth` at grade `grade`
/// (strides without flight are left out).
pub fn true_dynamics(truth: &Truth, grade: f64) -> Vec<TrueDynamics> {
    truth
        .strides
        .iter()
        .filter_map(|s| {
            let t_c = s.stance_time_s;
            let t_f = s.step_time_s - s.stance_time_s;
            let m = spring_mass(t_c, t_f)?;
            Some(TrueDynamics {
                start_s: s.start_s,
                peak_force_bw: m.peak_force_bw,
                oscillation_m: m.oscillation_m,
                vertical_stiffness_n_m_kg: m.vertical_stiffness_n_m_kg,
                power_w_kg: running_power_w_kg(s.mean_speed_m_s, grade)?,
            })
        })
        .collect()
}

/// One metric: the mean over the matched strides of ours and of the
/// truth's, and the median per-stride |relative error|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compared {
    pub ours_mean: f64,
    pub truth_mean: f64,
    pub median_abs_rel_error: f64,
}

impl Compared {
    /// `ours_mean / truth_mean − 1`.
    pub fn mean_rel_error(&self) -> f64 {
        self.ours_mean / self.truth_mean - 1.0
    }
}

/// The check of one simulated run with one flight source.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatorCheck {
    pub speed_m_s: f64,
    pub grade: f64,
    pub mass_kg: f64,
    pub source: FlightSource,
    pub matched: usize,
    pub peak_force_bw: Compared,
    pub oscillation_m: Compared,
    pub vertical_stiffness: Compared,
    pub power_w_kg: Compared,
    /// Our summary means as a runner reads them: BW, m, W.
    pub summary_bw: Option<f64>,
    pub summary_oscillation_m: Option<f64>,
    pub summary_power_w: Option<f64>,
}

/// One metric of a (detected, true) stride pair: (ours, the truth's).
type PairOf<'a> = dyn Fn(&StrideMetrics, &TrueDynamics) -> Option<(f64, f64)> + 'a;

fn compare(pairs: &[(f64, f64)]) -> Compared {
    let n = pairs.len().max(1) as f64;
    let mut rel: Vec<f64> = pairs.iter().map(|(o, t)| (o / t - 1.0).abs()).collect();
    rel.sort_by(f64::total_cmp);
    Compared {
        ours_mean: pairs.iter().map(|p| p.0).sum::<f64>() / n,
        truth_mean: pairs.iter().map(|p| p.1).sum::<f64>() / n,
        median_abs_rel_error: rel.get(rel.len() / 2).copied().unwrap_or(f64::NAN),
    }
}

/// Simulates `settings`, analyses it with the default method (gyro-zupt)
/// and the mass of the simulation, and compares each detected stride's
/// dynamics with the truth stride starting within 0.1 s of it.
pub fn simulator_check(
    settings: &SimulationSettings,
    source: FlightSource,
) -> Result<SimulatorCheck, SimError> {
    let rec = simulate(settings)?;
    let mut p = PipelineSettings::for_method(Method::CycleKalman);
    p.metrics = MetricSettings {
        mass_kg: Some(settings.mass_kg),
        flight_source: source,
        ..MetricSettings::default()
    };
    let a = analyze(&rec.series, &p, None, None, &mut ()).map_err(|e| {
        SimError::setting(
            "analysis",
            format!("the analysis of the simulation failed: {e}"),
        )
    })?;
    let grade = settings.grade;
    let truth = true_dynamics(&rec.truth, grade);
    let pairs: Vec<(&StrideMetrics, &TrueDynamics)> = a
        .strides
        .iter()
        .filter_map(|s| {
            let t = truth.iter().find(|t| (t.start_s - s.start_s).abs() < 0.1)?;
            s.peak_vertical_force_bw.is_some().then_some((s, t))
        })
        .collect();
    let col = |f: &PairOf<'_>| {
        compare(
            &pairs
                .iter()
                .filter_map(|(s, t)| f(s, t))
                .collect::<Vec<_>>(),
        )
    };
    Ok(SimulatorCheck {
        speed_m_s: settings.speed_m_s,
        grade,
        mass_kg: settings.mass_kg,
        source,
        matched: pairs.len(),
        peak_force_bw: col(&|s, t| Some((s.peak_vertical_force_bw?, t.peak_force_bw))),
        oscillation_m: col(&|s, t| Some((s.com_vertical_oscillation_m?, t.oscillation_m))),
        vertical_stiffness: col(&|s, t| {
            Some((
                s.vertical_stiffness_kn_m? * 1e3 / settings.mass_kg,
                t.vertical_stiffness_n_m_kg,
            ))
        }),
        power_w_kg: col(&|s, t| Some((s.running_power_w_kg?, t.power_w_kg))),
        summary_bw: a.summary.mean_peak_vertical_force_bw,
        summary_oscillation_m: a.summary.mean_com_vertical_oscillation_m,
        summary_power_w: a.summary.mean_running_power_w,
    })
}

/// The runs of the accuracy report's simulator section: 70 kg at 2.5, 3.5
/// and 4.5 m/s on the level, 3.5 m/s at ±5 % grade (the grade path of the
/// running power), and 3.5 m/s with asymmetric steps (the right step 47 %
/// of the stride, a symmetry index of −12 %), where the same-foot flight
/// `T/2 − t_c` is off by the asymmetry.
pub fn report_runs() -> Vec<SimulationSettings> {
    let run = |speed_m_s: f64, grade: f64, step_fraction: f64| SimulationSettings {
        speed_m_s,
        strides: 30,
        mass_kg: 70.0,
        grade,
        step_fraction,
        ..SimulationSettings::default()
    };
    vec![
        run(2.5, 0.0, 0.5),
        run(3.5, 0.0, 0.5),
        run(4.5, 0.0, 0.5),
        run(3.5, 0.05, 0.5),
        run(3.5, -0.05, 0.5),
        run(3.5, 0.0, 0.47),
    ]
}

fn source_name(s: FlightSource) -> &'static str {
    match s {
        FlightSource::SameFoot => "T/2 − t_c",
        FlightSource::LeftLanding => "I_o − D_f (default)",
    }
}

/// The accuracy report's section: for each run of [`report_runs`] and
/// each flight source, our models against the same models on the true
/// times (mean over strides, relative error of the mean, median per-stride
/// |error|).
pub fn simulator_section() -> Result<String, SimError> {
    let mut o = String::new();
    o.push_str("## Running dynamics on the simulator\n\n");
    o.push_str(
        "The spring–mass model (Morin et al. 2005) and running power, read with the contact and flight \
         times of our events (`--method gyro-zupt`), against the same models on the simulator's true \
         times (t_c = D_f − D_o, t_f = I_o − D_f, true speed and grade); 70 kg, 30 strides, seed 1. \
         Cells: our mean / the truth's mean (error of the mean; median per-stride |error|).\n\n",
    );
    o.push_str("| run | t_f from | strides | peak force, BW | COM oscillation, cm | vertical stiffness, kN/m | running power, W/kg |\n");
    o.push_str("|---|---|---|---|---|---|---|\n");
    let cell = |c: &Compared, k: f64, d: usize| {
        format!(
            "{:.d$} / {:.d$} ({:+.1} %; {:.1} %)",
            c.ours_mean * k,
            c.truth_mean * k,
            100.0 * c.mean_rel_error(),
            100.0 * c.median_abs_rel_error
        )
    };
    let mut summaries = Vec::new();
    for run in report_runs() {
        for source in [FlightSource::SameFoot, FlightSource::LeftLanding] {
            let c = simulator_check(&run, source)?;
            o.push_str(&format!(
                "| {:.1} m/s, {:+.0} %, right step {:.0} % | {} | {} | {} | {} | {} | {} |\n",
                c.speed_m_s,
                100.0 * c.grade,
                100.0 * run.step_fraction,
                source_name(source),
                c.matched,
                cell(&c.peak_force_bw, 1.0, 2),
                cell(&c.oscillation_m, 100.0, 1),
                cell(&c.vertical_stiffness, c.mass_kg / 1e3, 1),
                cell(&c.power_w_kg, 1.0, 2),
            ));
            if source == FlightSource::default() && run.step_fraction == 0.5 && run.grade == 0.0 {
                summaries.push(c);
            }
        }
    }
    o.push_str(
        "\nAs a runner reads them (the default t_f = I_o − D_f, summary means, 70 kg, level):\n\n",
    );
    for c in summaries {
        o.push_str(&format!(
            "- {:.1} m/s: {:.2} BW, {:.1} cm, {:.0} W\n",
            c.speed_m_s,
            c.summary_bw.unwrap_or(f64::NAN),
            100.0 * c.summary_oscillation_m.unwrap_or(f64::NAN),
            c.summary_power_w.unwrap_or(f64::NAN)
        ));
    }
    o.push('\n');
    Ok(o)
}
