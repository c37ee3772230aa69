//! Agreement statistics between a method and a reference: RMSE, mean bias,
//! intraclass correlation (Shrout & Fleiss 1979) and Bland–Altman limits
//! (Altman & Bland 1983; Bland & Altman 1986). SPEC §8.
//!
//! Hand-written (a few lines each) rather than pulling in a statistics
//! crate: the formulas are short, and naming the ICC form exactly matters
//! more than generality.

use serde::{Deserialize, Serialize};

/// One matched pair: the method's value and the reference's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairedValue {
    pub detected: f64,
    pub reference: f64,
}

impl PairedValue {
    /// `detected − reference`.
    pub fn difference(&self) -> f64 {
        self.detected - self.reference
    }

    /// `(detected + reference) / 2`, the Bland–Altman x coordinate.
    pub fn mean(&self) -> f64 {
        0.5 * (self.detected + self.reference)
    }
}

/// The median (the mean of the two middle values for an even count);
/// `None` when empty.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

/// Root-mean-square of `detected − reference`; `None` when empty.
pub fn rmse(pairs: &[PairedValue]) -> Option<f64> {
    if pairs.is_empty() {
        return None;
    }
    let ss: f64 = pairs.iter().map(|p| p.difference().powi(2)).sum();
    Some((ss / pairs.len() as f64).sqrt())
}

/// Mean of `detected − reference`; `None` when empty.
pub fn mean_bias(pairs: &[PairedValue]) -> Option<f64> {
    if pairs.is_empty() {
        return None;
    }
    Some(pairs.iter().map(PairedValue::difference).sum::<f64>() / pairs.len() as f64)
}

/// Two-way ANOVA mean squares of an n-targets × k-judges table
/// (Shrout & Fleiss 1979, Table 1): between targets (BMS), between judges
/// (JMS) and residual (EMS).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSquares {
    pub n_targets: usize,
    pub k_judges: usize,
    pub bms: f64,
    pub jms: f64,
    pub ems: f64,
}

impl MeanSquares {
    /// From rows of ratings (one row per target, one column per judge).
    /// `None` unless there are ≥ 2 targets, ≥ 2 judges, equal-length rows
    /// and finite values.
    pub fn from_rows(rows: &[Vec<f64>]) -> Option<Self> {
        let n = rows.len();
        let k = rows.first()?.len();
        if n < 2 || k < 2 || rows.iter().any(|r| r.len() != k) {
            return None;
        }
        if rows.iter().flatten().any(|x| !x.is_finite()) {
            return None;
        }
        let (nf, kf) = (n as f64, k as f64);
        let grand = rows.iter().flatten().sum::<f64>() / (nf * kf);
        let row_means: Vec<f64> = rows.iter().map(|r| r.iter().sum::<f64>() / kf).collect();
        let col_means: Vec<f64> = (0..k)
            .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / nf)
            .collect();
        let ss_rows = kf * row_means.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
        let ss_cols = nf * col_means.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
        let ss_total: f64 = rows.iter().flatten().map(|x| (x - grand).powi(2)).sum();
        let ss_error = (ss_total - ss_rows - ss_cols).max(0.0);
        Some(MeanSquares {
            n_targets: n,
            k_judges: k,
            bms: ss_rows / (nf - 1.0),
            jms: ss_cols / (kf - 1.0),
            ems: ss_error / ((nf - 1.0) * (kf - 1.0)),
        })
    }

    /// ICC(2,1): two-way random effects, absolute agreement, single
    /// measures (Shrout & Fleiss 1979, eq. 2):
    /// `(BMS − EMS) / (BMS + (k−1) EMS + k (JMS − EMS) / n)`.
    /// `None` when the denominator is zero (no variance at all).
    pub fn icc_2_1(&self) -> Option<f64> {
        let (n, k) = (self.n_targets as f64, self.k_judges as f64);
        let den = self.bms + (k - 1.0) * self.ems + k * (self.jms - self.ems) / n;
        ratio(self.bms - self.ems, den)
    }

    /// ICC(3,1): two-way mixed effects, consistency, single measures
    /// (Shrout & Fleiss 1979, eq. 4): `(BMS − EMS) / (BMS + (k−1) EMS)`.
    pub fn icc_3_1(&self) -> Option<f64> {
        let k = self.k_judges as f64;
        ratio(self.bms - self.ems, self.bms + (k - 1.0) * self.ems)
    }
}

fn ratio(num: f64, den: f64) -> Option<f64> {
    let r = num / den;
    (den != 0.0 && r.is_finite()).then_some(r)
}

fn pair_rows(pairs: &[PairedValue]) -> Vec<Vec<f64>> {
    pairs
        .iter()
        .map(|p| vec![p.detected, p.reference])
        .collect()
}

/// Bland–Altman agreement: mean difference `d̄`, its sample SD `s`
/// (n − 1), and the limits `d̄ ± z·s`.
///
/// Altman & Bland (1983) and the SPEC give 95 % limits with z = 1.96;
/// Bland & Altman (1986) rounded to z = 2 in their worked example.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BlandAltman {
    pub n: usize,
    pub mean_difference: f64,
    pub sd_difference: f64,
    pub loa_multiplier: f64,
    pub lower_limit: f64,
    pub upper_limit: f64,
}

impl BlandAltman {
    /// `None` with fewer than 2 pairs (no SD).
    pub fn from_pairs(pairs: &[PairedValue], loa_multiplier: f64) -> Option<Self> {
        let n = pairs.len();
        if n < 2 {
            return None;
        }
        let mean = mean_bias(pairs)?;
        let var = pairs
            .iter()
            .map(|p| (p.difference() - mean).powi(2))
            .sum::<f64>()
            / (n as f64 - 1.0);
        let sd = var.sqrt();
        Some(BlandAltman {
            n,
            mean_difference: mean,
            sd_difference: sd,
            loa_multiplier,
            lower_limit: mean - loa_multiplier * sd,
            upper_limit: mean + loa_multiplier * sd,
        })
    }
}

/// Everything said about one quantity's matched pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    pub n: usize,
    pub rmse: f64,
    /// Mean of detected − reference.
    pub mean_bias: f64,
    /// ICC(2,1) of Shrout & Fleiss 1979 (absolute agreement).
    pub icc_2_1: Option<f64>,
    /// ICC(3,1) of Shrout & Fleiss 1979 (consistency).
    pub icc_3_1: Option<f64>,
    pub bland_altman: Option<BlandAltman>,
}

impl Agreement {
    /// `None` when there are no pairs.
    pub fn from_pairs(pairs: &[PairedValue], loa_multiplier: f64) -> Option<Self> {
        let ms = MeanSquares::from_rows(&pair_rows(pairs));
        Some(Agreement {
            n: pairs.len(),
            rmse: rmse(pairs)?,
            mean_bias: mean_bias(pairs)?,
            icc_2_1: ms.and_then(|m| m.icc_2_1()),
            icc_3_1: ms.and_then(|m| m.icc_3_1()),
            bland_altman: BlandAltman::from_pairs(pairs, loa_multiplier),
        })
    }
}
