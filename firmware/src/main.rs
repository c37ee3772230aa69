//! The streaming driver on an emulated Cortex-M4F (QEMU `mps2-an386`).
//!
//! Embeds one recording as a real sensor delivers it (i16 counts with a
//! stated LSB size, written by `scripts/mcu_recording.py`), pushes it
//! sample by sample into [`StreamAnalyzer::push_i16`] exactly as a device
//! would, and prints each stride as the JSON line `siana analyze --stream`
//! prints, then the summary line, over semihosting. Around each `push` it
//! reads the board's CMSDK timer 0 (25 MHz of virtual time: with QEMU's
//! `-icount shift=0`, one tick per 40 instructions), and it paints the
//! stack to find its high-water mark. The last line (`mcu-raw: …`) holds
//! the raw counts; `scripts/mcu.sh` turns them into the report.
//!
//! Recording layout (little-endian): `b"SIANAREC"`, u32 version (1), u32
//! frame (0: the SIANA device frame, mG / mdeg/s / 400 Hz; 1: PyShoe,
//! m/s² / rad/s / 200 Hz), f32 accelerometer and f32 gyroscope input
//! units per count, u32 sample count, then per sample acc x, y, z and
//! gyr x, y, z as i16.

#![no_std]
#![no_main]

use core::fmt::Write as _;
use core::mem::MaybeUninit;
use core::panic::PanicInfo;
use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio};

#[cfg(feature = "profile")]
mod profile;
// The public face only (no `internals`): what a firmware author needs.
use siana_core::{I16Lsb, SensorFrameSettings, StreamAnalyzer, StreamSettings, StreamStride};
// The JSON lines and the failure exit, built for size (firmware/output/,
// firmware/Cargo.toml).
use siana_firmware_output::{fail, Out};

const RECORDING_LEN: usize = include_bytes!(env!("SIANA_RECORDING")).len();

/// The recording, in its own section (`.recording`, memory.x) so that the
/// firmware's flash is counted without it.
#[link_section = ".recording"]
#[used]
static RECORDING: [u8; RECORDING_LEN] = *include_bytes!(env!("SIANA_RECORDING"));

const HEADER_BYTES: usize = 28;
const SAMPLE_BYTES: usize = 12;

/// The analyser lives in static RAM (`size_of` ≈ 32 KiB), not on the stack.
/// In `.uninit` (built by [`StreamAnalyzer::new_in`]; not `.data`, whose
/// image would take the analyser's size of flash).
#[link_section = ".uninit.ANALYZER"]
static mut ANALYZER: MaybeUninit<StreamAnalyzer> = MaybeUninit::uninit();
/// Pushes by their cost in timer ticks (40 instructions each; the last bin
/// holds the longer ones), for the typical sample's cost apart from the
/// few that read a cycle or a stride.
const BINS: usize = 256;
static mut HISTOGRAM: [u16; BINS] = [0; BINS];

/// CMSDK APB timer 0 of the MPS2 board: CTRL, VALUE (counts down), RELOAD.
const TIMER0: usize = 0x4000_0000;
const PAINT: u32 = 0x5EED_C0DE;

extern "C" {
    /// Top of the stack (cortex-m-rt).
    static _stack_start: u32;
    /// First byte after the static RAM (.data, .bss, .uninit; cortex-m-rt).
    static __sheap: u32;
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

#[inline(always)]
fn ticks() -> u32 {
    // SAFETY: the MPS2 board's timer register, always mapped.
    unsafe { read_volatile((TIMER0 + 4) as *const u32) }
}

fn start_timer() {
    // SAFETY: the MPS2 board's timer registers, always mapped.
    unsafe {
        write_volatile(TIMER0 as *mut u32, 0);
        write_volatile((TIMER0 + 8) as *mut u32, u32::MAX);
        write_volatile((TIMER0 + 4) as *mut u32, u32::MAX);
        write_volatile(TIMER0 as *mut u32, 1);
    }
}

/// Fills the free RAM between the statics and the current stack pointer
/// (less a margin for this frame) with [`PAINT`].
#[inline(never)]
fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize - 64;
    // SAFETY: between the end of the statics and below the live stack:
    // memory nothing uses yet.
    unsafe {
        let mut p = addr_of!(__sheap) as usize;
        while p < sp {
            write_volatile(p as *mut u32, PAINT);
            p += 4;
        }
    }
}

/// Bytes of stack used since [`paint_stack`]: from the top of the stack to
/// the lowest word no longer painted.
#[inline(never)]
fn stack_high_water() -> usize {
    // SAFETY: reads of the painted region.
    unsafe {
        let top = addr_of!(_stack_start) as usize;
        let mut p = addr_of!(__sheap) as usize;
        while p < top && read_volatile(p as *const u32) == PAINT {
            p += 4;
        }
        top - p
    }
}

/// Builds the analyser in place in its static slot (its own frame, so that
/// the construction's stack is measured apart from the run's).
#[inline(never)]
fn init(frame: SensorFrameSettings, lsb: I16Lsb) -> &'static mut StreamAnalyzer {
    let mut settings = StreamSettings::new(frame);
    settings.i16_lsb = lsb;
    // SAFETY: taken once, before any use; the only reference.
    let slot = unsafe { &mut *addr_of_mut!(ANALYZER) };
    match StreamAnalyzer::new_in(slot, &settings) {
        Ok(a) => a,
        Err(_) => fail("the stream settings were refused"),
    }
}

/// One sample into the analyser: kept out of line so that its code is one
/// symbol in the disassembly (scripts/mcu_f64.py walks from it).
#[inline(never)]
fn push_sample(a: &mut StreamAnalyzer, acc: [i16; 3], gyr: [i16; 3]) -> Option<StreamStride> {
    a.push_i16(acc, gyr)
}

/// A returned stride's line with the summary it completes (out of line:
/// the summary and the JSON writer's frames sit beside the push's, not
/// under them).
#[inline(never)]
fn print(a: &StreamAnalyzer, s: &StreamStride, out: &mut Out) {
    out.stride(s, &a.summary());
}

/// One sample: the timer's empty reading and the ticks around the push
/// (out of line, so that the stride it may return lives in this frame,
/// not in `main`'s beside everything else), then the stride printed.
#[inline(never)]
fn step(a: &mut StreamAnalyzer, acc: [i16; 3], gyr: [i16; 3], out: &mut Out) -> (u32, u32) {
    let t0 = ticks();
    let t1 = ticks();
    #[cfg(feature = "profile")]
    profile::ACTIVE.store(true, core::sync::atomic::Ordering::Relaxed);
    let got = push_sample(a, acc, gyr);
    #[cfg(feature = "profile")]
    profile::ACTIVE.store(false, core::sync::atomic::Ordering::Relaxed);
    let t2 = ticks();
    if let Some(s) = &got {
        print(a, s, out);
    }
    (t0.wrapping_sub(t1), t1.wrapping_sub(t2))
}

/// Ends the input, prints the last strides and the summary line; the
/// ticks `finish` took.
#[inline(never)]
fn finish(a: &mut StreamAnalyzer, out: &mut Out, n: usize) -> u32 {
    let t0 = ticks();
    let summary = a.finish(|s, summary| out.stride(&s, summary));
    let finish_ticks = t0.wrapping_sub(ticks());
    out.summary(a, &summary, n as u64);
    finish_ticks
}

#[entry]
fn main() -> ! {
    let rec: &[u8] = core::hint::black_box(&RECORDING[..]);
    if rec.len() < HEADER_BYTES || &rec[..8] != b"SIANAREC" || u32_at(rec, 8) != 1 {
        fail("the embedded recording has no SIANAREC v1 header");
    }
    let frame = match u32_at(rec, 12) {
        0 => SensorFrameSettings::SIANA,
        1 => SensorFrameSettings::PYSHOE,
        _ => fail("unknown frame in the recording header"),
    };
    let lsb = I16Lsb {
        acc: f32::from_bits(u32_at(rec, 16)),
        gyr: f32::from_bits(u32_at(rec, 20)),
    };
    let n = u32_at(rec, 24) as usize;
    if rec.len() != HEADER_BYTES + n * SAMPLE_BYTES {
        fail("the recording's length does not match its sample count");
    }

    paint_stack();
    let analyzer = init(frame, lsb);
    let stack_init = stack_high_water();
    paint_stack();

    start_timer();
    #[cfg(feature = "profile")]
    profile::start();
    let mut out = Out {
        fs: frame.sample_rate_hz,
        strides: 0,
    };
    // The timer's cost: the same two reads with nothing between them.
    let mut empty_ticks: u64 = 0;
    let mut push_ticks: u64 = 0;
    let mut max_ticks: u32 = 0;
    for k in 0..n {
        let at = HEADER_BYTES + k * SAMPLE_BYTES;
        let c = |i: usize| i16::from_le_bytes([rec[at + 2 * i], rec[at + 2 * i + 1]]);
        let (empty, dt) = step(analyzer, [c(0), c(1), c(2)], [c(3), c(4), c(5)], &mut out);
        empty_ticks += u64::from(empty);
        push_ticks += u64::from(dt);
        max_ticks = max_ticks.max(dt);
        // SAFETY: the only reference, single-threaded.
        let h = unsafe { &mut *addr_of_mut!(HISTOGRAM) };
        let bin = &mut h[(dt as usize).min(BINS - 1)];
        *bin = bin.saturating_add(1);
    }
    let finish_ticks = finish(analyzer, &mut out, n);
    let stack_run = stack_high_water();
    // The median push and the 99th percentile, in ticks.
    // SAFETY: the only reference, single-threaded.
    let h = unsafe { &*addr_of!(HISTOGRAM) };
    let quantile = |q: usize| {
        let mut seen = 0usize;
        h.iter()
            .position(|&c| {
                seen += usize::from(c);
                seen * 100 >= q * n
            })
            .unwrap_or(BINS - 1)
    };
    if let Ok(mut o) = hio::hstdout() {
        let _ = writeln!(
            o,
            "mcu-raw: samples {n} strides {} push_ticks {push_ticks} empty_ticks {empty_ticks} \
             median_push_ticks {} p99_push_ticks {} max_push_ticks {max_ticks} \
             finish_ticks {finish_ticks} stack_init_bytes {stack_init} stack_bytes {stack_run} \
             analyzer_bytes {}",
            out.strides,
            quantile(50),
            quantile(99),
            core::mem::size_of::<StreamAnalyzer>()
        );
    }
    #[cfg(feature = "profile")]
    if let Ok(mut o) = hio::hstdout() {
        profile::dump(&mut o);
    }
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[exception]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    fail("hard fault (stack overflow or a bad access)")
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    // As `{info}` prints it, but the file name by `write_str` (see `fail`).
    if let Ok(mut e) = hio::hstderr() {
        let _ = write!(e, "firmware: panic: {}", info.message());
        if let Some(at) = info.location() {
            let _ = e.write_str(" at ");
            let _ = e.write_str(at.file());
            let _ = writeln!(e, ":{}:{}", at.line(), at.column());
        }
    }
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}
