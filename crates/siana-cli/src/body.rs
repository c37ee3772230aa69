//! The runner's body measures that the running dynamics read: the leg
//! length given, or taken from the standing height (CLI `--leg-length`,
//! `--height`; Python `leg_length_m`, `height_m`).

use siana_core::metrics::dynamics::LEG_LENGTH_PER_HEIGHT;
use siana_core::metrics::LEG_LENGTH_RANGE_M;

use crate::error::UsageError;

/// The leg length, m: `leg` as given, else `height` × 0.53 (Morin et al.
/// 2005), checked against [`LEG_LENGTH_RANGE_M`]; `leg_name` and
/// `height_name` are what the caller calls them in its messages.
pub fn leg_length_m(
    leg: Option<f64>,
    height: Option<f64>,
    leg_name: &str,
    height_name: &str,
) -> Result<Option<f64>, UsageError> {
    let (lo, hi) = LEG_LENGTH_RANGE_M;
    let ok = |l: f64| l.is_finite() && (lo..=hi).contains(&l);
    match (leg, height) {
        // The CLI refuses the pair too (clap's conflicts_with).
        (Some(_), Some(_)) => Err(UsageError(format!(
            "{leg_name} and {height_name} are alternatives: give the leg length, or the height for 0.53 × it"
        ))),
        (Some(l), _) if ok(l) => Ok(Some(l)),
        (Some(l), _) => Err(UsageError(format!(
            "{leg_name} {l}: a leg length in metres is needed ({lo}–{hi} m, great trochanter to the ground)"
        ))),
        (None, Some(h)) if ok(h * LEG_LENGTH_PER_HEIGHT) => Ok(Some(h * LEG_LENGTH_PER_HEIGHT)),
        (None, Some(h)) => Err(UsageError(format!(
            "{height_name} {h}: a standing height in metres is needed ({:.2}–{:.2} m; the leg is taken as 0.53 × the height)",
            lo / LEG_LENGTH_PER_HEIGHT,
            hi / LEG_LENGTH_PER_HEIGHT
        ))),
        (None, None) => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_leg_is_given_or_0_53_of_the_height() {
        let f = |l, h| leg_length_m(l, h, "--leg-length", "--height");
        assert_eq!(f(Some(0.9), None).unwrap(), Some(0.9));
        assert!(f(Some(0.9), Some(2.0))
            .unwrap_err()
            .0
            .contains("alternatives"));
        let l = f(None, Some(1.8)).unwrap().unwrap();
        assert!((l - 0.954).abs() < 1e-12);
        assert_eq!(f(None, None).unwrap(), None);
        // Centimetres by mistake, and nonsense.
        assert!(f(Some(90.0), None)
            .unwrap_err()
            .0
            .contains("--leg-length 90"));
        assert!(f(None, Some(175.0)).unwrap_err().0.contains("--height 175"));
        assert!(f(Some(f64::NAN), None).is_err());
    }
}
