//! The spring–mass peak force (Morin et al. 2005) against the treadmill
//! force plates of `grf-treadmill` (its README: within about −9 … +8 %,
//! per-condition medians). Skipped, visibly, without the shared data.

use siana_lab::data::data_dir_or_skip;
use siana_lab::eval::grf::{check_dir, grf_section};

#[test]
fn morins_peak_force_is_within_the_readmes_range_per_condition() {
    let Some(dir) = data_dir_or_skip("grf-treadmill check") else {
        return;
    };
    let dir = dir.join("grf-treadmill");
    if !dir.is_dir() {
        eprintln!("SKIPPED grf-treadmill check: {} is absent", dir.display());
        return;
    }
    let results = check_dir(&dir).unwrap();
    // 31 conditions, 16–18 contacts each (README), less the cut ends.
    assert_eq!(results.len(), 31);
    for r in &results {
        let e = r.median_error();
        eprintln!(
            "{:+.0}° {:.2} m/s: {} contacts, {} noise runs, median error {:+.1} %",
            r.condition.slope_deg,
            r.condition.speed_m_s,
            r.contacts.len(),
            r.noise_runs,
            100.0 * e
        );
        assert!(r.contacts.len() >= 10, "{:?}", r.condition);
        // The README's range: −9 … +8 %.
        assert!((-0.09..=0.08).contains(&e), "{:?}: {e}", r.condition);
    }
    let section = grf_section(&dir).unwrap();
    assert!(section.contains("level (0°)") && section.contains("downhill"));
}
