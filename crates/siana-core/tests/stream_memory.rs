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
/// its push, the callback's in `finish`) must be the fold of the first n
/// returned strides, n the strides returned or dropped so far plus those
/// still waiting (emitted by then, returned later); n never decreases from
/// one returned stride to the next, and `finish`'s summary is the fold of
/// all. After a push (sample k) the waiting ones are exactly those
/// returned later with `emitted_at <= k` (`push` emits before it returns);
/// in `finish`, which pushes nothing, every stride's `emitted_at` is the
/// last sample, so there n is bounded: at least the strides returned
/// so far and those emitted before the last sample.
#[test]
fn each_strides_summary_folds_the_strides_emitted_by_then() {
    let settings = StreamSettings::new(SensorFrameSettings::SIANA);
    let mut s: Box<StreamAnalyzer> = Box::new(StreamAnalyzer::new(&settings).unwrap());
    let (mut strides, mut emitted_at, mut summaries) = (Vec::new(), Vec::new(), Vec::new());
    // The sample each returned stride came with (None: from `finish`).
    let mut returned_at = Vec::new();
    let samples = 400 * 40;
    for k in 0..samples {
        let (a, w) = gait_sample(k, 5.0);
        if let Some(st) = s.push(a, w) {
            strides.push(st.metrics);
            emitted_at.push(st.emitted_at);
            summaries.push(s.summary());
            returned_at.push(Some(k as u64));
        }
    }
    let last = s.finish(|st, summary| {
        strides.push(st.metrics);
        emitted_at.push(st.emitted_at);
        summaries.push(*summary);
        returned_at.push(None);
    });
    assert!(strides.len() >= 20, "{} strides", strides.len());
    // None dropped: the strides' indices are their places.
    for (k, m) in strides.iter().enumerate() {
        assert_eq!(m.index, k, "a stride dropped before stride {k}");
    }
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
    let last_sample = samples as u64 - 1;
    let mut previous = 0;
    let mut pushed_returns = 0;
    for (k, got) in summaries.iter().enumerate() {
        let n = match returned_at[k] {
            Some(at) => {
                pushed_returns += 1;
                let waiting = emitted_at[k + 1..].iter().filter(|&&e| e <= at).count();
                let n = k + 1 + waiting;
                assert_eq!(
                    fold(n, got),
                    *got,
                    "stride {k} (sample {at}): its summary is no fold of the {n} strides returned or waiting"
                );
                n
            }
            None => {
                let before = emitted_at.iter().filter(|&&e| e < last_sample).count();
                let from = (k + 1).max(before).max(previous);
                let n = (from..=strides.len()).find(|&n| fold(n, got) == *got);
                n.unwrap_or_else(|| {
                    panic!("stride {k} (finish): its summary is no fold of {from} or more strides: {got:?}")
                })
            }
        };
        assert!(
            n >= previous,
            "stride {k}: the summary's strides fell {previous} -> {n}"
        );
        previous = n;
    }
    eprintln!(
        "SUMMARY_FOLD {} strides, {pushed_returns} returned by a push",
        strides.len()
    );
    assert!(pushed_returns > 0, "no stride returned by a push");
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
