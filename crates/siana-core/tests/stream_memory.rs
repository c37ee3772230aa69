//! The streaming driver's memory contract (issue 7): its whole state fits
//! 32 KiB at 400 Hz (grown by 776 bytes with issue 19's running dynamics,
//! docs/streaming.md), and nothing is allocated after construction, on a
//! gait-like input that runs every stage (rest, calibration, cycles,
//! stances, strides).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use siana_core::metrics::summary::{SummaryFold, Welford};
use siana_core::sensor::SensorFrameSettings;
use siana_core::stream::{StreamAnalyzer, StreamSettings, DEFAULT_HISTORY};

/// Counts this thread's allocations (tests run on their own threads).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// The device (mG, mdeg/s, 400 Hz, left-handed: −Z up): `rest_s` still,
/// then 1 s cycles of 0.4 s flat stance and a 0.6 s swing whose sagittal
/// rate is one period of `6 sin` rad/s (dorsiflexion peak, then the
/// plantar-flexion lobe ending at the landing), with a forward swing
/// acceleration so the strides have length.
fn gait_sample(k: usize, rest_s: f64) -> ([f32; 3], [f32; 3]) {
    let t = k as f64 / 400.0 - rest_s;
    let (mut wx, mut ay) = (0.0, 0.0);
    if t > 0.0 {
        let phase = t % 1.0;
        if phase >= 0.4 {
            let s = (phase - 0.4) / 0.6;
            wx = 6.0 * (2.0 * std::f64::consts::PI * s).sin();
            ay = 20.0 * (2.0 * std::f64::consts::PI * s).sin();
        }
    }
    let mg = |a: f64| (a / 9.80665 * 1000.0).round() as f32;
    let mdps = |w: f64| (w.to_degrees() * 1000.0).round() as f32;
    ([0.0, mg(ay), -1000.0], [mdps(wx), 0.0, 0.0])
}

#[test]
fn the_state_fits_the_mcu_budget_at_400_hz() {
    let size = std::mem::size_of::<StreamAnalyzer<DEFAULT_HISTORY>>();
    eprintln!(
        "StreamAnalyzer state: {size} bytes (history {DEFAULT_HISTORY} samples = 2.7 s at 400 Hz)"
    );
    // The binding budget is the MCU's (issue 20, scripts/mcu.sh): static
    // RAM + stack <= 48 KiB with a stack <= 8 KiB, so the state may take
    // 40 KiB; 36,944 bytes at this writing (docs/streaming.md, "state").
    assert!(size <= 40 * 1024, "{size} bytes");
    // Every buffer is inline: the analyser owns no heap memory (checked
    // by the allocation test below), so size_of is the whole state.
}

#[test]
fn no_allocation_after_construction() {
    let settings = StreamSettings::new(SensorFrameSettings::SIANA);
    let mut s: Box<StreamAnalyzer> = Box::new(StreamAnalyzer::new(&settings).unwrap());
    let before = allocations();
    let mut strides = 0;
    for k in 0..400 * 40 {
        let (a, w) = gait_sample(k, 5.0);
        if s.push(a, w).is_some() {
            strides += 1;
        }
    }
    let summary = s.finish(|_, _| strides += 1);
    let after = allocations();
    assert!(s.is_calibrated());
    // The input ran every stage: strides came out.
    assert!(strides >= 20, "{strides} strides");
    assert_eq!(summary.stride_count, strides + 1);
    assert_eq!(after - before, 0, "allocations after construction");
}

/// The queue keeps what a stride's metrics are computed from and the
/// summary's sums take each stride when the first stride after its
/// emission is returned: each returned stride's summary (`summary()` after
/// its push, the callback's in `finish`) must still be the fold of the
/// strides emitted by then, in order: the first n of the returned strides,
/// n at least its own place (those emitted with it and not yet returned
/// included), and `finish`'s the fold of all.
#[test]
fn each_strides_summary_folds_the_strides_emitted_by_then() {
    let settings = StreamSettings::new(SensorFrameSettings::SIANA);
    let mut s: Box<StreamAnalyzer> = Box::new(StreamAnalyzer::new(&settings).unwrap());
    let (mut strides, mut summaries) = (Vec::new(), Vec::new());
    for k in 0..400 * 40 {
        let (a, w) = gait_sample(k, 5.0);
        if let Some(st) = s.push(a, w) {
            strides.push(st.metrics);
            summaries.push(s.summary());
        }
    }
    let last = s.finish(|st, summary| {
        strides.push(st.metrics);
        summaries.push(*summary);
    });
    assert!(strides.len() >= 20, "{} strides", strides.len());
    let fold = |n: usize, like: &siana_core::metrics::Summary| {
        let mut f = SummaryFold::<Welford>::default();
        for m in &strides[..n] {
            f.add(m);
        }
        f.summary(
            like.stride_count,
            like.step_count - like.stride_count,
            like.duration_s,
        )
    };
    for (k, got) in summaries.iter().enumerate() {
        assert!(
            (k + 1..=strides.len()).any(|n| fold(n, got) == *got),
            "stride {k}: its summary is no fold of the strides so far: {got:?}"
        );
    }
    assert_eq!(fold(strides.len(), &last), last);
}

#[test]
fn rest_only_short_and_empty_inputs_make_no_strides_and_no_panic() {
    let settings = StreamSettings::new(SensorFrameSettings::SIANA);
    // Empty.
    let mut s: Box<StreamAnalyzer> = Box::new(StreamAnalyzer::new(&settings).unwrap());
    let summary = s.finish(|_, _| panic!("no stride expected"));
    assert_eq!((summary.stride_count, summary.step_count), (0, 0));
    // One sample; a constant non-gravity signal (never calibrates: 0.52 g,
    // below the 0.6 g an accelerometer with ±10 % scale and ±150 mG per
    // axis can read at rest); rest.
    for (n, acc) in [
        (1, [0i16, 0, -1000]),
        (4000, [300, 300, 300]),
        (8000, [0, 0, -1000]),
    ] {
        let mut s: Box<StreamAnalyzer> = Box::new(StreamAnalyzer::new(&settings).unwrap());
        for _ in 0..n {
            assert!(s.push_i16(acc, [0, 0, 0]).is_none());
        }
        let summary = s.finish(|_, _| panic!("no stride expected"));
        assert_eq!(summary.stride_count, 0);
        assert_eq!(s.is_calibrated(), n == 8000, "{n} samples of {acc:?}");
    }
}
