//! A sampling profiler for the emulated core (feature `profile`, never in
//! the measured builds): SysTick interrupts every 24 of its counts of
//! virtual time (with `-icount shift=0` ≈ 930 instructions: 55,002 samples
//! over the 60 s run's 51 M pushed instructions), and while a push runs the
//! interrupted PC goes into a histogram of 4-byte bins, printed at the end
//! as `prof: ADDR COUNT` lines (mapped to functions and lines on the host
//! with the ELF's symbols and lines by `scripts/mcu_pc_profile.py`). Only
//! the profile build runs the interrupt (its instructions then count in
//! the pushes' timer readings too).

use core::ptr::{addr_of_mut, read_volatile, write_volatile};
use core::sync::atomic::{AtomicBool, Ordering};

/// .text of the firmware: 0..BINS*4.
const BINS: usize = 40 * 1024;
static mut HIST: [u16; BINS] = [0; BINS];
pub static ACTIVE: AtomicBool = AtomicBool::new(false);

core::arch::global_asm!(
    ".global SysTick",
    ".type SysTick,%function",
    ".thumb_func",
    "SysTick:",
    "mrs r0, msp",
    "b {tick}",
    tick = sym tick,
);

extern "C" fn tick(frame: *const u32) {
    if !ACTIVE.load(Ordering::Relaxed) {
        return;
    }
    // SAFETY: the exception frame the core stacked (PC at word 6).
    let pc = unsafe { read_volatile(frame.add(6)) } as usize;
    let bin = pc / 4;
    if bin < BINS {
        // SAFETY: only this handler writes it; read after the run.
        unsafe {
            let h = &mut *addr_of_mut!(HIST);
            h[bin] = h[bin].saturating_add(1);
        }
    }
}

pub fn start() {
    // SAFETY: the core's SysTick registers (SYST_RVR, SYST_CVR, SYST_CSR).
    unsafe {
        write_volatile(0xE000_E014 as *mut u32, 23);
        write_volatile(0xE000_E018 as *mut u32, 0);
        // Processor clock, interrupt, enable.
        write_volatile(0xE000_E010 as *mut u32, 0b111);
    }
}

pub fn dump(o: &mut impl core::fmt::Write) {
    // SAFETY: the run is over; the handler no longer writes (ACTIVE false).
    let h = unsafe { &*core::ptr::addr_of!(HIST) };
    for (i, &c) in h.iter().enumerate() {
        if c > 0 {
            let _ = writeln!(o, "prof: {:x} {}", i * 4, c);
        }
    }
}
