//! The spring–mass model's peak force against treadmill force plates
//! (`../shared/data/grf-treadmill`, its README): per contact, the contact
//! time, the following flight time and the measured peak vertical force;
//! the model's error per condition, level and sloped apart. There is no
//! foot IMU in this set: it validates the force model from true timing,
//! not our events.
//!
//! Contacts: runs of the force above [`CONTACT_THRESHOLD_BW`]. A run whose
//! peak stays under 1 BW cannot be a running contact (the vertical force
//! averages 1 BW over a step with flight, so a contact's peak exceeds it:
//! at least π/2 BW in the sine model) — it is noise in the flight, read as
//! flight. Contacts cut by the recording's start or end are left out.

use std::path::Path;

use siana_core::metrics::dynamics::spring_mass;

/// Contact threshold, BW (the README's 0.05 BW, 38 N for this runner: far
/// above the flight's noise floor, far below a contact's forces).
pub const CONTACT_THRESHOLD_BW: f64 = 0.05;
/// A run above the threshold is a contact only if its peak reaches this
/// many BW (module doc).
pub const CONTACT_MIN_PEAK_BW: f64 = 1.0;
/// The force file's sample rate, Hz (README).
pub const GRF_RATE_HZ: f64 = 500.0;

/// One condition of `conditions.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct GrfCondition {
    pub speed_m_s: f64,
    pub slope_deg: f64,
    /// Share of rear-foot strikes, %.
    pub rearfoot_pct: f64,
    pub mass_kg: f64,
}

/// One complete contact followed by a flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrfContact {
    pub contact_s: f64,
    pub flight_s: f64,
    pub measured_peak_bw: f64,
    pub model_peak_bw: f64,
}

impl GrfContact {
    /// `model / measured − 1`.
    pub fn error(&self) -> f64 {
        self.model_peak_bw / self.measured_peak_bw - 1.0
    }
}

/// A condition's contacts and the model's median error.
#[derive(Debug, Clone, PartialEq)]
pub struct GrfResult {
    pub condition: GrfCondition,
    pub contacts: Vec<GrfContact>,
    /// Runs above the threshold under [`CONTACT_MIN_PEAK_BW`] (noise).
    pub noise_runs: usize,
}

impl GrfResult {
    /// Median of [`GrfContact::error`] over the contacts.
    pub fn median_error(&self) -> f64 {
        median(self.contacts.iter().map(GrfContact::error).collect())
    }
    pub fn median_contact_s(&self) -> f64 {
        median(self.contacts.iter().map(|c| c.contact_s).collect())
    }
    pub fn median_flight_s(&self) -> f64 {
        median(self.contacts.iter().map(|c| c.flight_s).collect())
    }
    pub fn median_measured_bw(&self) -> f64 {
        median(self.contacts.iter().map(|c| c.measured_peak_bw).collect())
    }
}

fn median(v: Vec<f64>) -> f64 {
    super::stats::median(&v).unwrap_or(f64::NAN)
}

/// The complete contacts of one force row (BW at `fs` Hz) and the count
/// of noise runs (module doc).
pub fn contacts(force_bw: &[f64], fs: f64) -> (Vec<GrfContact>, usize) {
    let n = force_bw.len();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < n {
        if force_bw[i] > CONTACT_THRESHOLD_BW {
            let start = i;
            while i < n && force_bw[i] > CONTACT_THRESHOLD_BW {
                i += 1;
            }
            let peak = force_bw[start..i].iter().copied().fold(f64::MIN, f64::max);
            runs.push((start, i, peak));
        } else {
            i += 1;
        }
    }
    let noise = runs
        .iter()
        .filter(|r| r.2 < CONTACT_MIN_PEAK_BW && r.0 > 0 && r.1 < n)
        .count();
    let real: Vec<_> = runs
        .into_iter()
        .filter(|r| r.2 >= CONTACT_MIN_PEAK_BW)
        .collect();
    let out = real
        .windows(2)
        .filter(|w| w[0].0 > 0)
        .filter_map(|w| {
            let (a, b, peak) = w[0];
            let contact_s = (b - a) as f64 / fs;
            let flight_s = (w[1].0 - b) as f64 / fs;
            let model = spring_mass(contact_s, flight_s)?;
            Some(GrfContact {
                contact_s,
                flight_s,
                measured_peak_bw: peak,
                model_peak_bw: model.peak_force_bw,
            })
        })
        .collect();
    (out, noise)
}

/// Reads `dir/conditions.csv` and `dir/grf_vertical_bw.csv` and checks
/// each condition.
pub fn check_dir(dir: &Path) -> Result<Vec<GrfResult>, String> {
    let read = |name: &str| {
        std::fs::read_to_string(dir.join(name))
            .map_err(|e| format!("{}: {e}", dir.join(name).display()))
    };
    let conditions = read("conditions.csv")?;
    let forces = read("grf_vertical_bw.csv")?;
    let mut lines = conditions.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("conditions.csv is empty")?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("conditions.csv has no `{name}` column"))
    };
    let (speed, slope, rfs, mass) = (col("Speed")?, col("Slope")?, col("RFS")?, col("Mass")?);
    let mut out = Vec::new();
    for (k, (c, f)) in lines.zip(forces.lines()).enumerate() {
        let cells: Vec<&str> = c.split(',').collect();
        let num = |i: usize| -> Result<f64, String> {
            cells
                .get(i)
                .and_then(|v| v.trim().parse().ok())
                .ok_or(format!(
                    "conditions.csv row {}: column {i} is not a number",
                    k + 2
                ))
        };
        let condition = GrfCondition {
            speed_m_s: num(speed)?,
            slope_deg: num(slope)?,
            rearfoot_pct: num(rfs)?,
            mass_kg: num(mass)?,
        };
        let force: Vec<f64> = f
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("grf_vertical_bw.csv row {}: {e}", k + 1))?;
        let (contacts, noise_runs) = contacts(&force, GRF_RATE_HZ);
        out.push(GrfResult {
            condition,
            contacts,
            noise_runs,
        });
    }
    Ok(out)
}

/// The accuracy report's section on `dir` (the grf-treadmill folder).
pub fn grf_section(dir: &Path) -> Result<String, String> {
    let results = check_dir(dir)?;
    let mut o = String::new();
    o.push_str("## Peak vertical force: spring–mass model vs treadmill force plates\n\n");
    o.push_str(&format!(
        "`grf-treadmill` (one runner, 76.8 kg, 500 Hz vertical force; no foot IMU: this checks the \
         model of Morin et al. 2005, `F_max = m g (π/2)(t_f/t_c + 1)`, from the force plate's own \
         timing, not our events). Contacts: force above {CONTACT_THRESHOLD_BW} BW; runs whose peak \
         stays under {CONTACT_MIN_PEAK_BW} BW are flight noise (a running contact's peak exceeds \
         1 BW), contacts cut by the file's ends are left out. Error = model / measured peak − 1, \
         median per condition.\n\n"
    ));
    o.push_str("| slope | speed, m/s | rear-foot strikes | contacts | noise runs | t_c, s | t_f, s | measured, BW | median error |\n");
    o.push_str("|---|---|---|---|---|---|---|---|---|\n");
    let mut sorted: Vec<&GrfResult> = results.iter().collect();
    sorted.sort_by(|a, b| {
        (a.condition.slope_deg, a.condition.speed_m_s)
            .partial_cmp(&(b.condition.slope_deg, b.condition.speed_m_s))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for r in &sorted {
        o.push_str(&format!(
            "| {:+.0}° | {:.2} | {:.0} % | {} | {} | {:.3} | {:.3} | {:.2} | {:+.1} % |\n",
            r.condition.slope_deg,
            r.condition.speed_m_s,
            r.condition.rearfoot_pct,
            r.contacts.len(),
            r.noise_runs,
            r.median_contact_s(),
            r.median_flight_s(),
            r.median_measured_bw(),
            100.0 * r.median_error()
        ));
    }
    o.push('\n');
    let group = |name: &str, keep: &dyn Fn(f64) -> bool| {
        let m: Vec<f64> = results
            .iter()
            .filter(|r| keep(r.condition.slope_deg))
            .map(GrfResult::median_error)
            .collect();
        let lo = m.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!(
            "- {name}: {} conditions, per-condition median errors {:+.1} … {:+.1} %, their median {:+.1} %\n",
            m.len(),
            100.0 * lo,
            100.0 * hi,
            100.0 * median(m.clone())
        )
    };
    o.push_str(&group("level (0°)", &|s| s == 0.0));
    o.push_str(&group("uphill (+5°, +10°)", &|s| s > 0.0));
    o.push_str(&group("downhill (−5°, −10°)", &|s| s < 0.0));
    o.push_str(&group("all", &|_| true));
    o.push_str(
        "\nA timing-only model cannot see a peak's shape: on the steep downhill (−10°), where \
         the peaks are higher and sharper, it reads lowest, as timing-only models are known \
         to degrade on inclines.\n\n",
    );
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contacts_by_hand() {
        // 100 Hz: a cut contact at the start, a 0.2 s contact (peak 2.5),
        // 0.1 s of flight with a noise blip, a 0.2 s contact, the end cut.
        let mut f = vec![0.0; 100];
        f[0..5].fill(1.5);
        f[10..30].fill(2.0);
        f[15] = 2.5;
        f[35] = 0.2;
        f[40..60].fill(2.2);
        f[90..100].fill(1.2);
        let (c, noise) = contacts(&f, 100.0);
        assert_eq!(noise, 1);
        assert_eq!(c.len(), 2);
        assert!((c[0].contact_s - 0.2).abs() < 1e-12 && (c[0].flight_s - 0.1).abs() < 1e-12);
        assert_eq!(c[0].measured_peak_bw, 2.5);
        let model = core::f64::consts::FRAC_PI_2 * 1.5;
        assert!((c[0].model_peak_bw - model).abs() < 1e-12);
        assert!((c[1].flight_s - 0.3).abs() < 1e-12);
    }
}
