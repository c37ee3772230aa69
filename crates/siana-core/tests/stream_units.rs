//! Unit tests of the streaming driver's pieces through the `internals`
//! API: construction in place, the history slot's packing, and the swing
//! read-out between two mid-stances.

use core::mem::MaybeUninit;

use siana_core::dsp::ring::Ring;
use siana_core::sensor::SensorFrameSettings;
use siana_core::stream::{
    Slot, StreamAnalyzer, StreamSettings, FINE_LSB_RAD_S, RATE_MASK, STANCE_ACC, STILL_ACC,
    V_LSB_M_S,
};
use siana_core::strides::readout::{read_swing, TiltPrior};
#[test]
fn new_in_builds_the_analyser_new_returns() {
    let settings = StreamSettings::new(SensorFrameSettings::SIANA);
    let mut by_value: StreamAnalyzer<256> = StreamAnalyzer::new(&settings).unwrap();
    let mut slot = MaybeUninit::uninit();
    let in_place: &mut StreamAnalyzer<256> = StreamAnalyzer::new_in(&mut slot, &settings).unwrap();
    // A rest, then a foot swinging: both calibrate and run alike.
    for k in 0..2400u32 {
        let t = k as f32 / 400.0;
        let (acc, gyr) = if k < 800 {
            ([0.0, 0.0, -1000.0], [0.0; 3])
        } else {
            let w = libm::sinf(2.0 * core::f32::consts::PI * 1.4 * t);
            (
                [300.0 * w, 0.0, -1000.0 + 500.0 * w],
                [200_000.0 * w, 0.0, 0.0],
            )
        };
        assert_eq!(
            by_value.push(acc, gyr),
            in_place.push(acc, gyr),
            "sample {k}"
        );
    }
    assert!(in_place.is_calibrated() && in_place.rest().is_some());
    assert_eq!(by_value.rest(), in_place.rest());
    assert_eq!(by_value.finish(|_, _| {}), in_place.finish(|_, _| {}));
    // Refused settings are refused in place too.
    let mut bad = settings;
    bad.pivot_height_m = 2.0;
    assert!(StreamAnalyzer::<256>::new_in(&mut MaybeUninit::uninit(), &bad).is_err());
}

#[test]
fn a_history_slot_is_28_bytes_and_packs_its_rate_with_the_flags() {
    // The state budget (40 KiB, docs/streaming.md) counts 28 bytes a slot
    // (24 before the pivot's rate in G, session 21).
    assert_eq!(core::mem::size_of::<Slot>(), 28);
    for flags in [0, STILL_ACC, STANCE_ACC, STILL_ACC | STANCE_ACC] {
        let slot = Slot {
            gyro_rms: Slot::pack(1.2345, flags),
            ..Slot::default()
        };
        assert_eq!(slot.flags(), flags);
        assert_eq!(slot.gyro_rate(), 1235);
        assert!((slot.gyro_rad_s() - 1.235).abs() < 1e-6);
        // Faster than 14 bits hold reads as the most, flags intact;
        // negative and NaN as zero.
        let fast = Slot {
            gyro_rms: Slot::pack(40.0, flags),
            ..Slot::default()
        };
        assert_eq!((fast.gyro_rate(), fast.flags()), (RATE_MASK, flags));
        assert_eq!(Slot::pack(-1.0, flags) & RATE_MASK, 0);
        assert_eq!(Slot::pack(f32::NAN, flags) & RATE_MASK, 0);
    }
}

/// A foot rolling over its pivot at both instants with no strapdown
/// velocity at all: the stride is the pivot's own motion, by hand
/// `h · mean(−ω_x(a), −ω_x(b)) · T` (ω_x the rate in G about +X: the
/// pivot `ω_G × (0, 0, h)` along +Y; the linear share, no variance).
#[test]
fn the_pivot_roll_is_pinned_at_the_instants() {
    let mut ring: Ring<Slot, 64> = Ring::new(Slot::default());
    for k in 0..64 {
        let wx = match k {
            10 => -2.0,
            50 => -1.0,
            _ => 0.0,
        };
        ring.push(Slot {
            w_g: [(wx / FINE_LSB_RAD_S).round() as i16, 0],
            ..Slot::default()
        });
    }
    let dt = 0.0025;
    let (m, length, _) = read_swing(
        |k| ring.get(k).map(Slot::swing_sample),
        10,
        50,
        (10, 50),
        dt,
        0.065,
        TiltPrior::NONE,
    )
    .unwrap();
    // 0.065 m × 1.5 rad/s × 40 samples × 2.5 ms = 9.75 mm (f32: ~1e-7 relative).
    assert!((length - 0.00975).abs() < 1e-6, "{length}");
    assert!((m.forward_speed_m_s - 0.0975).abs() < 1e-5, "{m:?}");
    assert!((m.max_forward_velocity_m_s - 0.13).abs() < 1e-5, "{m:?}");
    assert!((m.min_forward_velocity_m_s - 0.065).abs() < 1e-5, "{m:?}");
    // No pivot: nothing moved.
    let (_, still, heading) = read_swing(
        |k| ring.get(k).map(Slot::swing_sample),
        10,
        50,
        (10, 50),
        dt,
        0.0,
        TiltPrior::NONE,
    )
    .unwrap();
    assert_eq!(still, 0.0);
    // Nothing moved: no heading.
    assert!(heading.is_nan());
}

/// A foot moving at 1 m/s along (−1, 1)/√2 for a second reads that
/// heading, 135° counter-clockwise from +X.
#[test]
fn a_swing_reads_the_heading_of_its_displacement() {
    let mut ring: Ring<Slot, 512> = Ring::new(Slot::default());
    let c = (1.0 / core::f32::consts::SQRT_2 / V_LSB_M_S) as i16;
    for k in 0..500 {
        let moving = (50..450).contains(&k);
        ring.push(Slot {
            v_mm_s: if moving { [-c, c, 0] } else { [0; 3] },
            ..Slot::default()
        });
    }
    let (_, length, heading) = read_swing(
        |k| ring.get(k).map(Slot::swing_sample),
        10,
        490,
        (10, 490),
        0.0025,
        0.0,
        TiltPrior::NONE,
    )
    .unwrap();
    assert!((length - 1.0).abs() < 0.01, "{length}");
    assert!(
        (heading - 0.75 * core::f32::consts::PI).abs() < 1e-3,
        "{heading}"
    );
}

/// A pivot roll backward (the rate in G about +Y −3 rad/s at both
/// instants: `ω_G × (0, 0, h)` along −X) that outweighs a small forward
/// drift along +X: the stride goes backward, and its heading turns by π.
/// 1 s at 400 Hz, still at both instants; 0.05 m along +X in between;
/// pivot −0.065 m × 3 rad/s × 1 s = −0.195 m; length |0.05 − 0.195|.
#[test]
fn a_pivot_that_outweighs_the_drift_turns_the_heading_round() {
    let mut ring: Ring<Slot, 512> = Ring::new(Slot::default());
    let vx = (0.05 / V_LSB_M_S) as i16;
    for k in 0..500u64 {
        let moving = (11..410).contains(&k);
        ring.push(Slot {
            w_g: if k == 10 || k == 410 {
                [0, (-3.0f32 / FINE_LSB_RAD_S).round() as i16]
            } else {
                [0; 2]
            },
            v_mm_s: if moving { [vx, 0, 0] } else { [0; 3] },
            ..Slot::default()
        });
    }
    let (_, length, heading) = read_swing(
        |k| ring.get(k).map(Slot::swing_sample),
        10,
        410,
        (10, 410),
        0.0025,
        0.065,
        TiltPrior::NONE,
    )
    .unwrap();
    assert!((length - 0.145).abs() < 0.002, "{length}");
    assert!(
        (heading.abs() - core::f32::consts::PI).abs() < 1e-3,
        "{heading}"
    );
}

/// A tilt error leaks gravity into the strapdown velocity as a ramp
/// (`g δθ t`), while the accelerometer's error variance jumps only at the
/// landing's impact: shared by the variance alone, the ramp stays in the
/// swing; with the tilt's prior (`TiltPrior`) it is removed where it was
/// made. 1 m/s along +X for 1 s at 400 Hz between still pins 1.2 s apart,
/// a 0.1 m/s² leak (δθ ≈ 10 mrad) from the first pin on, a 0.01 m²/s²
/// variance step at sample 440: left in, the leak's ∫ 0.1 t dt over the
/// swing is ≈ 6 cm; the prior's share leaves ≈ 3 % of it (the variance
/// step's weight, 0.01 against g² σ₀² T² ≈ 0.35 m²/s²).
#[test]
fn a_tilt_leak_is_removed_as_a_ramp() {
    let dt = 0.0025f32;
    let mut ring: Ring<Slot, 512> = Ring::new(Slot::default());
    for k in 0..500u64 {
        let truth = if (50..450).contains(&k) { 1.0 } else { 0.0 };
        let leak = if k > 10 {
            0.1 * (k - 10) as f32 * dt
        } else {
            0.0
        };
        ring.push(Slot {
            v_mm_s: [((truth + leak) / V_LSB_M_S) as i16, 0, 0],
            var_m2_s2: if k >= 440 { 0.01 } else { 0.0 },
            ..Slot::default()
        });
    }
    let read = |tilt: TiltPrior| {
        read_swing(
            |k| ring.get(k).map(Slot::swing_sample),
            10,
            490,
            (10, 490),
            dt,
            0.0,
            tilt,
        )
        .unwrap()
        .1
    };
    let plain = read(TiltPrior::NONE);
    let with_tilt = read(TiltPrior::new(0.05, 0.0, 0.0));
    assert!(plain - 1.0 > 0.03, "{plain}");
    assert!((with_tilt - 1.0).abs() < 0.005, "{with_tilt}");
    // The polynomial the readout evaluates is the covariance.
    let tilt = TiltPrior::new(0.01, 0.002, 0.001);
    let [c1, c2, c3] = tilt.ramp_polynomial(0.8);
    for t in [0.0f32, 0.1, 0.4, 0.8] {
        let poly = t * (c1 + t * (c2 + t * c3));
        assert!((poly - tilt.ramp_cov(t, 0.8)).abs() < 1e-7, "{t}");
    }
}
