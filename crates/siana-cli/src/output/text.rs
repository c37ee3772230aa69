//! The readable summary printed on stdout.

use std::fmt::Write;

use super::{dynamics_summary, notes, thesis_summary, Exporter, Report};

pub struct Text;

fn opt(v: Option<f64>, digits: usize, unit: &str) -> String {
    match v {
        Some(x) => format!("{x:.digits$} {unit}"),
        None => "—".to_string(),
    }
}

impl Exporter for Text {
    fn render(&self, r: &Report<'_>) -> anyhow::Result<Vec<u8>> {
        let a = r.analysis;
        let s = &a.summary;
        let mut o = String::new();
        writeln!(
            o,
            "{}: {} samples at {} Hz ({:.1} s), preset {}, method {}",
            r.input_path, r.samples, a.sample_rate_hz, s.duration_s, r.preset, r.method
        )?;
        let c = &a.calibration;
        writeln!(
            o,
            "calibration: rest {:.2}–{:.2} s; loss (eq. 12, 18; raw → calibrated): accelerometer {:.3e} → {:.3e}, gyroscope {:.3e} → {:.3e}",
            c.rest_s.0,
            c.rest_s.1,
            c.report.accelerometer_loss_before,
            c.report.accelerometer_loss_after,
            c.report.gyroscope_loss_before,
            c.report.gyroscope_loss_after
        )?;
        let (landings, toe_offs, other) = crate::input::foot::event_names(r.foot);
        writeln!(
            o,
            "events: {} {landings}, {} {toe_offs}, {} {other}",
            a.events.right_initial_contact.len(),
            a.events.right_toe_off.len(),
            a.events.left_initial_contact.len()
        )?;
        writeln!(o)?;
        let counts = [
            ("step count", s.step_count.to_string()),
            ("stride count", s.stride_count.to_string()),
        ];
        let rows = thesis_summary(s)
            .into_iter()
            .map(|(name, v, digits, unit)| (name, opt(v, digits, unit)))
            .chain(counts);
        writeln!(o, "{:<38} value", "metric (mean/stride; eq.: thesis SPEC)")?;
        for (name, value) in rows {
            writeln!(o, "{name:<38} {value}")?;
        }
        writeln!(
            o,
            "{:<38} {}",
            "mean speed (L/T)",
            opt(s.mean_stride_speed_m_s, 3, "m/s")
        )?;
        writeln!(o, "{:<38} {}", "complete strides", a.strides.len())?;
        let pct = |v: Option<f64>| opt(v, 1, "%");
        let running: [(&str, String); 10] = [
            ("cadence", opt(s.mean_cadence_steps_min, 1, "steps/min")),
            (
                "ground contact time",
                opt(s.mean_ground_contact_time_s, 3, "s"),
            ),
            ("flight time", opt(s.mean_flight_time_s, 3, "s")),
            ("duty factor", opt(s.mean_duty_factor, 3, "")),
            (
                "foot strike angle",
                format!(
                    "{} (rear/mid/fore {}/{}/{})",
                    opt(s.mean_foot_strike_angle_deg, 1, "°"),
                    s.rearfoot_strikes,
                    s.midfoot_strikes,
                    s.forefoot_strikes
                ),
            ),
            (
                "pronation excursion",
                opt(s.mean_pronation_excursion_deg, 1, "°"),
            ),
            (
                "peak pronation vel.",
                opt(s.mean_peak_pronation_velocity_deg_s, 0, "°/s"),
            ),
            (
                "max foot clearance",
                opt(s.mean_max_foot_clearance_m, 3, "m"),
            ),
            ("step asymmetry", pct(s.mean_step_time_asymmetry_pct)),
            (
                "stride time/length CV",
                format!(
                    "{} / {}",
                    pct(s.stride_time_cv_pct),
                    pct(s.stride_length_cv_pct)
                ),
            ),
        ];
        for (name, value) in running {
            writeln!(o, "{name:<38} {}", value.trim_end())?;
        }
        writeln!(
            o,
            "running dynamics (spring–mass model, Morin et al. 2005; power ≈ 1 W/kg per m/s × Minetti's grade factor)"
        )?;
        let d = dynamics_summary(s);
        let pair = |a: usize, b: usize| match (d[a].1, d[b].1) {
            (None, None) => "—".to_string(),
            (_, None) => opt(d[a].1, d[a].2, d[a].3),
            _ => format!(
                "{} ({})",
                opt(d[a].1, d[a].2, d[a].3),
                opt(d[b].1, d[b].2, d[b].3)
            ),
        };
        let line = |i: usize| opt(d[i].1, d[i].2, d[i].3);
        let dynamics: [(&str, String); 7] = [
            ("peak vertical force", pair(0, 1)),
            ("COM vert. oscillation", line(2)),
            ("vertical ratio", line(3)),
            ("stiffness vert./leg", format!("{} / {}", line(4), line(5))),
            ("running power", format!("{} ({})", line(6), line(7))),
            ("grade", line(8)),
            ("impact/braking peak", format!("{} / {}", line(9), line(10))),
        ];
        for (name, value) in dynamics {
            writeln!(o, "{name:<38} {value}")?;
        }
        for n in notes(r) {
            writeln!(o, "note: {n}")?;
        }
        Ok(o.into_bytes())
    }
}
