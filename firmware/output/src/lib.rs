//! The firmware's output, once per stride and at the end: the JSON lines
//! `siana analyze --stream` prints, and the failure exit. Its own package
//! so that firmware/Cargo.toml builds it for size while the timed push
//! (firmware/src/main.rs) stays at opt-level 3: opt-level is set per
//! package, and the generic serialisers reached from here are compiled
//! here, at this package's level.

#![no_std]

use core::fmt::Write as _;
use core::ptr::addr_of_mut;

use cortex_m_semihosting::{debug, hio};
use serde::Serialize;
// The public face only (no `internals`): what a firmware author needs.
use siana_core::{StreamAnalyzer, StreamStride, StrideMetrics, Summary};

mod json;

/// One JSON line.
static mut LINE: [u8; 4096] = [0; 4096];

#[derive(Serialize)]
struct StrideEvents {
    right_initial_contact_s: f64,
    next_right_initial_contact_s: f64,
    right_toe_off_s: Option<f64>,
    left_initial_contact_s: Option<f64>,
}

/// The stride record of `siana analyze --stream`
/// (crates/siana-cli/src/commands/stream.rs; scripts/mcu.sh compares
/// every key and value with the host's).
#[derive(Serialize)]
struct StrideLine<'a> {
    record: &'static str,
    stride: &'a StrideMetrics,
    events: StrideEvents,
    mid_stances_s: Option<[f64; 2]>,
    emitted_at_s: f64,
    summary: &'a Summary,
}

#[derive(Serialize)]
struct Rest {
    rest_s: [f64; 2],
    provisional: bool,
    /// `rest` or `gait` (the host's key).
    source: &'static str,
}

#[derive(Serialize)]
struct SummaryLine<'a> {
    record: &'static str,
    format: &'static str,
    samples: u64,
    sample_rate_hz: f64,
    /// The foot that carries the sensor (the device's: the right).
    foot: &'static str,
    calibration: Option<Rest>,
    summary: &'a Summary,
    /// The multi-pose calibration file applied (the host's key): the
    /// device applies none.
    pose_calibration: Option<&'static str>,
    /// The host's `notes`: the calibration from the gait's, or none.
    notes: &'a [&'static str],
}

/// Text goes out by `write_str`, never as a `{}` argument: `Display` of a
/// `str` is `Formatter::pad` (width, precision, fill), 1.6 KB of flash
/// nothing here needs (issue 18).
pub fn fail(msg: &str) -> ! {
    if let Ok(mut e) = hio::hstderr() {
        let _ = e.write_str("firmware: ");
        let _ = e.write_str(msg);
        let _ = e.write_str("\n");
    }
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// The JSON lines out over semihosting.
pub struct Out {
    pub fs: f64,
    pub strides: u64,
}

impl Out {
    fn line<T: Serialize>(&mut self, value: &T) {
        // SAFETY: the only reference to the line buffer, single-threaded.
        let buf = unsafe { &mut *addr_of_mut!(LINE) };
        let n = match json::to_slice(value, &mut buf[..]) {
            Ok(n) => n,
            Err(_) => fail("a JSON line does not fit the 4 KiB buffer"),
        };
        let Ok(mut o) = hio::hstdout() else {
            fail("no semihosting stdout")
        };
        if o.write_all(&buf[..n]).is_err() || o.write_all(b"\n").is_err() {
            fail("semihosting write failed");
        }
    }

    /// A stride's line, with the summary as of it
    /// ([`StreamAnalyzer::summary`] after the push that returned it).
    pub fn stride(&mut self, s: &StreamStride, summary: &Summary) {
        let fs = self.fs;
        let t = |k: usize| k as f64 / fs;
        self.strides += 1;
        self.line(&StrideLine {
            record: "stride",
            stride: &s.metrics,
            events: StrideEvents {
                right_initial_contact_s: t(s.events.start),
                next_right_initial_contact_s: t(s.events.end),
                right_toe_off_s: s.events.toe_off.map(t),
                left_initial_contact_s: s.events.left_contact.map(t),
            },
            mid_stances_s: s.mid_stances.map(|(a, b)| [t(a), t(b)]),
            emitted_at_s: s.emitted_at as f64 / fs,
            summary,
        });
    }

    /// The summary line after [`StreamAnalyzer::finish`] (`samples`
    /// pushed).
    pub fn summary(&mut self, a: &StreamAnalyzer, summary: &Summary, samples: u64) {
        let fs = self.fs;
        // The calibration from the gait's note (`gait` feature; without it the
        // stream is never calibrated from the gait, and the text stays out of
        // flash).
        #[cfg(feature = "gait")]
        let note = a.rest().and_then(|r| r.note());
        #[cfg(not(feature = "gait"))]
        let note: Option<&'static str> = None;
        self.line(&SummaryLine {
            record: "summary",
            format: "siana-stream/1",
            samples,
            sample_rate_hz: fs,
            foot: "right",
            calibration: a.rest().map(|r| Rest {
                rest_s: [r.start as f64 / fs, r.end as f64 / fs],
                provisional: r.provisional,
                source: if r.gait { "gait" } else { "rest" },
            }),
            summary,
            pose_calibration: None,
            notes: match &note {
                Some(n) => core::slice::from_ref(n),
                None => &[],
            },
        });
    }
}
