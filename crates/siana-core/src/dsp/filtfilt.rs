//! Second-order-section filtering with scipy semantics: `sosfilt`,
//! `sosfilt_zi` and `sosfiltfilt` (SPEC §4: "applied forward and backward,
//! zero phase, effective 8th order").
//!
//! `sosfiltfilt` follows scipy's defaults exactly: odd extension of
//! `padlen = 3 · ntaps` samples at both ends (`ntaps = 2·sections + 1`, minus
//! the sections that are really first order), forward pass started from the
//! steady state of the step response (`sosfilt_zi`) scaled by the first
//! padded sample, backward pass likewise scaled by the last forward output,
//! padding removed. SPEC cites Gustafsson (1996) for the initial states;
//! scipy's default (`method='pad'`) is this steady-state start, not
//! Gustafsson's optimisation (`filtfilt(method='gust')`), and scipy is what
//! the seed used, so this is what is implemented.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use super::butterworth::{Section, Sos};
use crate::error::CoreError;

/// Filter state of one section: the two delay registers of the transposed
/// direct form II (scipy's `zi[section]`).
pub type SectionState = [f64; 2];

/// What the cascade filters: one signal's sample (`f64`), or `L` signals'
/// samples at one instant side by side (`[f64; L]`, [`sosfiltfilt_lanes_of`]),
/// each lane through the same operations in the same order as alone, so
/// with the same bits.
pub(crate) trait Lanes: Copy {
    /// `c · self`, per lane.
    fn scale(self, c: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
}

impl Lanes for f64 {
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        c * self
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self - o
    }
}

impl<const L: usize> Lanes for [f64; L] {
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        self.map(|x| c * x)
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        core::array::from_fn(|i| self[i] + o[i])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        core::array::from_fn(|i| self[i] - o[i])
    }
}

/// `scipy.signal.sosfilt(sos, x, zi=zi)`: filters `x` through the cascade,
/// transposed direct form II per section. `zi = None` starts at rest.
/// Returns the output and the final state (scipy's `zf`).
///
/// Errors if `zi` has a different number of sections than `sos`.
pub fn sosfilt(
    sos: &Sos,
    x: &[f64],
    zi: Option<&[SectionState]>,
) -> Result<(Vec<f64>, Vec<SectionState>), CoreError> {
    let mut state: Vec<SectionState> = match zi {
        Some(zi) if zi.len() != sos.sections.len() => {
            return Err(CoreError::input_with(
                "sosfilt: initial state has {} sections, the filter has {}",
                &[zi.len() as f64, sos.sections.len() as f64],
            ))
        }
        Some(zi) => zi.to_vec(),
        None => alloc::vec![[0.0; 2]; sos.sections.len()],
    };
    let y = x.iter().map(|&xn| step(sos, &mut state, xn)).collect();
    Ok((y, state))
}

/// One sample through all sections (the loop of scipy's `_sosfilt`).
#[inline]
fn step<T: Lanes>(sos: &Sos, state: &mut [[T; 2]], xn: T) -> T {
    let mut x_cur = xn;
    for (s, z) in sos.sections.iter().zip(state.iter_mut()) {
        x_cur = section(s, z, x_cur);
    }
    x_cur
}

/// One section, transposed direct form II: `y = b0 x + z0`, `z0 = b1 x −
/// a1 y + z1`, `z1 = b2 x − a2 y`.
#[inline(always)]
fn section<T: Lanes>(s: &Section, z: &mut [T; 2], x: T) -> T {
    let y = x.scale(s[0]).add(z[0]);
    z[0] = x.scale(s[1]).sub(y.scale(s[4])).add(z[1]);
    z[1] = x.scale(s[2]).sub(y.scale(s[5]));
    y
}

/// `scipy.signal.sosfilt_zi(sos)`: the state of each section in the steady
/// state of a unit step, each section's input scaled by the DC gain of the
/// sections before it. Multiply by `x[0]` to start a filter "already
/// settled" on a signal that begins at `x[0]`.
pub fn sosfilt_zi(sos: &Sos) -> Vec<SectionState> {
    let mut scale = 1.0;
    sos.sections
        .iter()
        .map(|s| {
            let zi = lfilter_zi_biquad(s);
            let out = [scale * zi[0], scale * zi[1]];
            scale *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
            out
        })
        .collect()
}

/// `scipy.signal.lfilter_zi(b, a)` for one section: solves
/// `(I − Aᵀ) zi = b[1:] − a[1:]·b[0]` with A the companion matrix of a,
/// in closed form for the 2×2 case.
fn lfilter_zi_biquad(s: &[f64; 6]) -> SectionState {
    let a0 = s[3];
    let (b0, b1, b2) = (s[0] / a0, s[1] / a0, s[2] / a0);
    let (a1, a2) = (s[4] / a0, s[5] / a0);
    let r0 = b1 - a1 * b0;
    let r1 = b2 - a2 * b0;
    // (1 + a1) z0 − z1 = r0,  a2 z0 + z1 = r1.
    let z0 = (r0 + r1) / (1.0 + a1 + a2);
    [z0, r1 - a2 * z0]
}

/// scipy's default `padlen` for `sosfiltfilt`: `3 · ntaps`, with
/// `ntaps = 2·sections + 1 − min(#sections with b2 = 0, #with a2 = 0)`.
pub fn sosfiltfilt_padlen(sos: &Sos) -> usize {
    let n = sos.sections.len();
    let b2_zero = sos.sections.iter().filter(|s| s[2] == 0.0).count();
    let a2_zero = sos.sections.iter().filter(|s| s[5] == 0.0).count();
    3 * (2 * n + 1 - b2_zero.min(a2_zero))
}

/// `scipy.signal.sosfiltfilt(sos, x)` with its defaults (`padtype='odd'`,
/// `padlen` = [`sosfiltfilt_padlen`]): zero-phase forward-backward filtering.
///
/// Errors when `x.len() <= padlen`, naming padlen (scipy raises the same).
pub fn sosfiltfilt(sos: &Sos, x: &[f64]) -> Result<Vec<f64>, CoreError> {
    sosfiltfilt_of(sos, x.len(), |k| x[k])
}

/// [`sosfiltfilt`] of the `n` samples `x` gives by index (a signal made on
/// the fly from a series: no whole-signal copy of the input beside the
/// output; issue 21).
pub fn sosfiltfilt_of(
    sos: &Sos,
    n: usize,
    x: impl Fn(usize) -> f64,
) -> Result<Vec<f64>, CoreError> {
    sosfiltfilt_extended(sos, OddExtension::new(sos, n, x)?)
}

/// The odd extension of a signal by the `padlen` of a design at each end
/// ([`sosfiltfilt_padlen`]), the input of [`sosfiltfilt_of`]'s passes,
/// made once: a copy of it (a `memcpy`) is the input of another design of
/// the same `padlen` (issue 21: the events' two low-passes of ω_x read
/// the calibrated rate twice, ≈ 40 instructions a sample each).
#[derive(Debug, Clone)]
pub struct OddExtension {
    values: Vec<f64>,
    n: usize,
    edge: usize,
}

impl OddExtension {
    /// The odd extension of the `n` samples `x` gives for `sos`; the error
    /// of [`sosfiltfilt_of`] when the signal is too short for it.
    pub fn new(sos: &Sos, n: usize, x: impl Fn(usize) -> f64) -> Result<Self, CoreError> {
        let edge = sosfiltfilt_padlen(sos);
        if n <= edge {
            return Err(too_short(sos, n, edge));
        }
        Ok(OddExtension {
            values: odd_ext(n, x, edge),
            n,
            edge,
        })
    }

    /// Whether it is the extension `sos` filters (the same `padlen`).
    pub fn fits(&self, sos: &Sos) -> bool {
        sosfiltfilt_padlen(sos) == self.edge
    }

    /// Its values, the signal's length and the extension's, for `sos` to
    /// filter; an error when it does not fit `sos`.
    fn for_design(self, sos: &Sos) -> Result<(Vec<f64>, usize, usize), CoreError> {
        if !self.fits(sos) {
            return Err(CoreError::input_with(
                "sosfiltfilt: an odd extension by {} samples given to a design of padlen {}",
                &[self.edge as f64, sosfiltfilt_padlen(sos) as f64],
            ));
        }
        Ok((self.values, self.n, self.edge))
    }
}

/// [`sosfiltfilt_of`] of the signal whose odd extension `ext` is: the same
/// passes over the same values, so the same bits. Errors when `ext` does
/// not fit `sos` ([`OddExtension::fits`]).
pub fn sosfiltfilt_extended(sos: &Sos, ext: OddExtension) -> Result<Vec<f64>, CoreError> {
    let (mut y, n, edge) = ext.for_design(sos)?;
    let whole = y.len();
    filter_both_ways(sos, &mut y, whole, &mut |_, _, _| {});
    y.copy_within(edge..edge + n, 0);
    y.truncate(n);
    Ok(y)
}

/// The odd extension of the `n` samples `x` gives, filtered both ways, and
/// the extension's length at each end (padlen). One buffer, filtered in
/// place both ways (the forward pass reads each sample before it
/// overwrites it), for the caller to cut to the signal's span: the same
/// values as separate copies, one whole-signal array instead of three.
fn filtered_extension<T: Lanes>(
    sos: &Sos,
    n: usize,
    x: impl Fn(usize) -> T,
) -> Result<(Vec<T>, usize), CoreError> {
    let edge = sosfiltfilt_padlen(sos);
    if n <= edge {
        return Err(too_short(sos, n, edge));
    }
    let mut y = odd_ext(n, x, edge);
    let whole = y.len();
    filter_both_ways(sos, &mut y, whole, &mut |_, _, _| {});
    Ok((y, edge))
}

/// [`sosfiltfilt_of`] of `L` signals at once, `x` giving each sample's `L`
/// values (a series read on the fly makes all of a sensor's axes in one
/// read), combined per sample by `combine` into one output signal in place
/// of the `L` filtered ones (issue 21: the impact signal, the sum of three
/// axes' magnitudes, was three filters, three reads of each sample and two
/// sums over the recording). Each lane has the bits of its own
/// [`sosfiltfilt_of`].
///
/// For the designs in use (one to four sections) no whole-signal array of
/// the lanes is held (`8·L` B a sample: the process's peak with three,
/// massif, 1-hour run): the forward pass keeps its state before every
/// [`LANE_BLOCK`] samples, and the backward pass filters each block
/// forward again from it before it filters it back and combines it
/// (`lanes_in_blocks`): the output alone, 8 B a sample, for a second
/// read and forward pass of each sample. (Keeping two of three lanes'
/// forward outputs and filtering only the third again, 16 B a sample,
/// cost more, not less: 1,162 instructions a sample for the events stage
/// against 1,148, callgrind, the 10-minute run.)
pub fn sosfiltfilt_lanes_of<const L: usize>(
    sos: &Sos,
    n: usize,
    x: impl Fn(usize) -> [f64; L],
    combine: impl Fn([f64; L]) -> f64,
) -> Result<Vec<f64>, CoreError> {
    match sos.sections.len() {
        1 => lanes_in_blocks::<L, 1>(sos, n, x, combine),
        2 => lanes_in_blocks::<L, 2>(sos, n, x, combine),
        3 => lanes_in_blocks::<L, 3>(sos, n, x, combine),
        4 => lanes_in_blocks::<L, 4>(sos, n, x, combine),
        _ => lanes_whole(sos, n, x, combine),
    }
}

/// Samples per block of `lanes_in_blocks`: the forward state kept per
/// block is `2·K·L` values (two sections, three lanes: 96 B, 0.1 B a
/// sample), the block filtered again is held as `LANE_BLOCK · L` values.
pub const LANE_BLOCK: usize = 1024;

/// [`sosfiltfilt_lanes_of`] for a design of `K` sections: the forward pass
/// once over the whole odd extension (made on the fly, [`extended`]) for
/// its state before each block and its last output, then, block by block
/// from the end, the forward pass again from the block's state and the
/// backward pass over it, combined as it goes. The same operations in the
/// same order as [`both_ways`]'s on the whole array: the same bits.
fn lanes_in_blocks<const L: usize, const K: usize>(
    sos: &Sos,
    n: usize,
    x: impl Fn(usize) -> [f64; L],
    combine: impl Fn([f64; L]) -> f64,
) -> Result<Vec<f64>, CoreError> {
    let edge = sosfiltfilt_padlen(sos);
    if n <= edge {
        return Err(too_short(sos, n, edge));
    }
    let whole = n + 2 * edge;
    let zi = sosfilt_zi(sos);
    let sections: [Section; K] = core::array::from_fn(|i| sos.sections[i]);
    let ext = |j: usize| extended(&x, n, edge, j);
    let span = |c: usize| c * LANE_BLOCK..((c + 1) * LANE_BLOCK).min(whole);
    let blocks = whole.div_ceil(LANE_BLOCK);
    let mut starts = Vec::with_capacity(blocks);
    let mut state = scaled_k(&zi, ext(0));
    let mut last = [0.0; L];
    for c in 0..blocks {
        starts.push(state);
        for j in span(c) {
            last = step_k(&sections, &mut state, ext(j));
        }
    }
    let mut out = alloc::vec![0.0; n];
    let mut block: Vec<[f64; L]> = Vec::with_capacity(LANE_BLOCK.min(whole));
    let mut back = scaled_k(&zi, last);
    for (c, start) in starts.into_iter().enumerate().rev() {
        let mut state = start;
        block.clear();
        forward_k(&sections, &mut state, span(c), ext, &mut block);
        for (j, &v) in span(c).zip(&block).rev() {
            let y = step_k(&sections, &mut back, v);
            // The padding's outputs are filtered, not kept.
            if let Some(o) = j.checked_sub(edge).and_then(|k| out.get_mut(k)) {
                *o = combine(y);
            }
        }
    }
    Ok(out)
}

/// [`sosfiltfilt_lanes_of`] for any design: the lanes filtered in one
/// whole-signal array (`L` values a sample) and combined in it.
fn lanes_whole<const L: usize>(
    sos: &Sos,
    n: usize,
    x: impl Fn(usize) -> [f64; L],
    combine: impl Fn([f64; L]) -> f64,
) -> Result<Vec<f64>, CoreError> {
    let (y, edge) = filtered_extension(sos, n, x)?;
    // Combined in the same buffer: output k is written at k, after lanes
    // L·(k + edge) … (which are further on) are read.
    let mut out = y.into_flattened();
    for k in 0..n {
        let at = L * (k + edge);
        out[k] = combine(core::array::from_fn(|l| out[at + l]));
    }
    out.truncate(n);
    out.shrink_to_fit();
    Ok(out)
}

/// Sample `j < n + 2·edge` of the odd extension of the `n > edge` samples
/// `x` gives, by `edge` at each end: [`odd_ext`]'s value, made on the fly
/// (the same operations, so the same bits).
#[inline(always)]
fn extended<T: Lanes>(x: &impl Fn(usize) -> T, n: usize, edge: usize, j: usize) -> T {
    let last = n - 1;
    if j < edge {
        x(0).scale(2.0).sub(x(edge - j))
    } else if j < edge + n {
        x(j - edge)
    } else {
        x(last).scale(2.0).sub(x(last - (j - edge - last)))
    }
}

/// The error for a signal of `n <= edge` samples (scipy raises the same).
fn too_short(sos: &Sos, n: usize, edge: usize) -> CoreError {
    CoreError::input_with(
        "sosfiltfilt: the signal has {} samples; it must be longer than padlen = {} \
         (3 × (2 × {} sections + 1)) for the odd extension at both ends",
        &[n as f64, edge as f64, sos.sections.len() as f64],
    )
}

/// What [`filter_both_ways`] tells of each block: the pass, the block and
/// the state before it.
type Record<'a, T> = dyn FnMut(Pass, usize, &[[T; 2]]) + 'a;

/// Which pass a recorded filter state belongs to ([`filter_both_ways`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Pass {
    Forward,
    Backward,
}

/// The forward then backward pass of [`sosfiltfilt_of`] over `y` (the odd
/// extension) in place, each pass started from `zi` scaled by its first
/// sample, in blocks of `chunk` samples (`chunk ≥ 1`): `record(pass, c,
/// state)` is told the state before block `c` (`[c·chunk, (c+1)·chunk)`,
/// the last one shorter) is filtered, in each pass's order (the
/// backward pass's state before the block's last sample). Blocks change
/// nothing in the arithmetic: the same operations in the same order.
// Not inlined: [`sosfiltfilt_extended`]'s copy, inlined into it, took 95
// instructions a sample where this one, called from
// [`FiltfiltStates::from_extension`], takes 66 for the same passes of the
// same design (callgrind, the 10-minute run).
#[inline(never)]
fn filter_both_ways<T: Lanes>(
    sos: &Sos,
    y: &mut [T],
    chunk: usize,
    record: &mut Record<'_, T>,
) {
    let zi = sosfilt_zi(sos);
    // The designs in use have one to four sections (order ≤ 8): filtered
    // with the sections and their state in fixed-size arrays, so the
    // section loop unrolls and the state stays in registers (the same
    // operations in the same order as `step`: the same bits, at about half
    // the instructions: issue 21).
    match sos.sections.len() {
        1 => both_ways::<_, 1>(sos, &zi, y, chunk, record),
        2 => both_ways::<_, 2>(sos, &zi, y, chunk, record),
        3 => both_ways::<_, 3>(sos, &zi, y, chunk, record),
        4 => both_ways::<_, 4>(sos, &zi, y, chunk, record),
        _ => {
            let start = |v: T| -> Vec<[T; 2]> { zi.iter().map(|z| scaled(z, v)).collect() };
            let (Some(&first), Some(_)) = (y.first(), y.last()) else {
                return;
            };
            let mut state = start(first);
            for (c, block) in y.chunks_mut(chunk).enumerate() {
                record(Pass::Forward, c, &state);
                for v in block.iter_mut() {
                    *v = step(sos, &mut state, *v);
                }
            }
            let mut state = start(y[y.len() - 1]);
            for (c, block) in y.chunks_mut(chunk).enumerate().rev() {
                record(Pass::Backward, c, &state);
                for v in block.iter_mut().rev() {
                    *v = step(sos, &mut state, *v);
                }
            }
        }
    }
}

/// [`step`] for a design of `K` sections, in fixed-size arrays (the same
/// operations in the same order, so the same bits).
#[inline(always)]
fn step_k<T: Lanes, const K: usize>(sections: &[Section; K], state: &mut [[T; 2]; K], xn: T) -> T {
    let mut x_cur = xn;
    for (s, z) in sections.iter().zip(state.iter_mut()) {
        x_cur = section(s, z, x_cur);
    }
    x_cur
}

/// A pass's start: each section's `zi` scaled by the pass's first sample
/// `v` (scipy's `zi · x[0]`).
#[inline(always)]
fn scaled<T: Lanes>(z: &SectionState, v: T) -> [T; 2] {
    [v.scale(z[0]), v.scale(z[1])]
}

/// [`scaled`] for a design of `K` sections, in a fixed-size array.
#[inline(always)]
fn scaled_k<T: Lanes, const K: usize>(zi: &[SectionState], v: T) -> [[T; 2]; K] {
    core::array::from_fn(|i| scaled(&zi[i], v))
}

/// The forward pass from a kept `state` over the samples `x` gives at
/// `range`, appended to `out` ([`step_k`]: the bits of the whole pass).
#[inline(always)]
fn forward_k<T: Lanes, const K: usize>(
    sections: &[Section; K],
    state: &mut [[T; 2]; K],
    range: core::ops::Range<usize>,
    x: impl Fn(usize) -> T,
    out: &mut Vec<T>,
) {
    out.extend(range.map(|j| step_k(sections, state, x(j))));
}

/// The backward pass from `state` over `values` in place, last first.
#[inline(always)]
fn backward_k<T: Lanes, const K: usize>(sections: &[Section; K], state: &mut [[T; 2]; K], values: &mut [T]) {
    for v in values.iter_mut().rev() {
        *v = step_k(sections, state, *v);
    }
}

/// [`filter_both_ways`] for a design of `K` sections (`sos.sections.len()
/// == K`): [`step`] with fixed-size arrays.
fn both_ways<T: Lanes, const K: usize>(
    sos: &Sos,
    zi: &[SectionState],
    y: &mut [T],
    chunk: usize,
    record: &mut Record<'_, T>,
) {
    let sections: [Section; K] = core::array::from_fn(|i| sos.sections[i]);
    let Some(&first) = y.first() else {
        return;
    };
    let mut state = scaled_k(zi, first);
    for (c, block) in y.chunks_mut(chunk).enumerate() {
        record(Pass::Forward, c, &state);
        for v in block.iter_mut() {
            *v = step_k(&sections, &mut state, *v);
        }
    }
    let Some(&last) = y.last() else {
        return;
    };
    let mut state = scaled_k(zi, last);
    for (c, block) in y.chunks_mut(chunk).enumerate().rev() {
        record(Pass::Backward, c, &state);
        backward_k(&sections, &mut state, block);
    }
}

/// Samples per block of a [`FiltfiltStates`]: its two states per block
/// (2 × 2 f64 a section) cost 1 B a sample for a two-section design; a
/// window is regenerated from at most two blocks.
pub const STATE_BLOCK: usize = 64;

/// [`sosfiltfilt_of`] kept as the filter's states every [`STATE_BLOCK`]
/// samples of the odd extension (forward and backward) instead of as
/// values: a block of the output is filtered again from its two states
/// when it is read, the same operations from the same states, so every
/// value is the bit of the whole-signal filter (issue 21: a signal read in
/// a few short windows, like the toe-off's refinement, needs no
/// whole-recording array; the one made to find the states is freed).
pub struct FiltfiltStates<X> {
    sos: Sos,
    x: X,
    n: usize,
    edge: usize,
    /// Per block, `sections` states each: the forward state before it.
    forward: Vec<SectionState>,
    /// Per block: the backward state before its last sample.
    backward: Vec<SectionState>,
    /// The block last filtered and its output values (odd extension's
    /// indices `[block · STATE_BLOCK, …)`).
    cache: core::cell::RefCell<(usize, Vec<f64>)>,
}

impl<X: Fn(usize) -> f64> FiltfiltStates<X> {
    /// The states of [`sosfiltfilt_of`]`(sos, n, x)`; the same errors.
    pub fn new(sos: &Sos, n: usize, x: X) -> Result<Self, CoreError> {
        let ext = OddExtension::new(sos, n, &x)?;
        Self::from_extension(sos, x, ext)
    }

    /// [`FiltfiltStates::new`] of the signal `x` whose odd extension `ext`
    /// is ([`OddExtension::new`] of the same `x`: the extension is filtered,
    /// `x` read again only where a block is regenerated); the same states.
    /// Errors when `ext` does not fit `sos` ([`OddExtension::fits`]).
    pub fn from_extension(sos: &Sos, x: X, ext: OddExtension) -> Result<Self, CoreError> {
        let (mut y, n, edge) = ext.for_design(sos)?;
        let sections = sos.sections.len();
        let blocks = y.len().div_ceil(STATE_BLOCK);
        let mut forward = alloc::vec![[0.0; 2]; blocks * sections];
        let mut backward = alloc::vec![[0.0; 2]; blocks * sections];
        filter_both_ways(sos, &mut y, STATE_BLOCK, &mut |pass, c, state| {
            let to = match pass {
                Pass::Forward => &mut forward,
                Pass::Backward => &mut backward,
            };
            to[c * sections..(c + 1) * sections].copy_from_slice(state);
        });
        drop(y);
        Ok(FiltfiltStates {
            sos: sos.clone(),
            x,
            n,
            edge,
            forward,
            backward,
            cache: core::cell::RefCell::new((usize::MAX, Vec::new())),
        })
    }

    /// Sample `i` of the odd extension (as `odd_ext` makes it).
    fn extended(&self, i: usize) -> f64 {
        extended(&self.x, self.n, self.edge, i)
    }

    /// The signal's length `n`.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the signal is empty (never: `new` needs `n > padlen`).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Output sample `k < n`: the whole-signal filter's value.
    pub fn value(&self, k: usize) -> f64 {
        let i = k + self.edge;
        let c = i / STATE_BLOCK;
        let mut cache = self.cache.borrow_mut();
        if cache.0 != c {
            let sections = self.sos.sections.len();
            let start = c * STATE_BLOCK;
            let end = (start + STATE_BLOCK).min(self.n + 2 * self.edge);
            let states = c * sections..(c + 1) * sections;
            let values = &mut cache.1;
            values.clear();
            // With the fixed-size step of the passes that found the states
            // for the designs in use (one to four sections; issue 21: the
            // general loop and two state copies a block were 47
            // instructions a sample of the toe-off's rate), the same bits.
            match sections {
                1 => self.regenerate::<1>(values, start..end, states),
                2 => self.regenerate::<2>(values, start..end, states),
                3 => self.regenerate::<3>(values, start..end, states),
                4 => self.regenerate::<4>(values, start..end, states),
                _ => {
                    let mut state = self.forward[states.clone()].to_vec();
                    values.extend((start..end).map(|j| step(&self.sos, &mut state, self.extended(j))));
                    let mut state = self.backward[states].to_vec();
                    for v in values.iter_mut().rev() {
                        *v = step(&self.sos, &mut state, *v);
                    }
                }
            }
            cache.0 = c;
        }
        cache.1[i - c * STATE_BLOCK]
    }

    /// The block `range` of the odd extension filtered forward from its
    /// forward state and back from its backward state (`states`, in
    /// `forward` and `backward`) into `values`, for a design of `K`
    /// sections ([`step_k`]).
    fn regenerate<const K: usize>(
        &self,
        values: &mut Vec<f64>,
        range: core::ops::Range<usize>,
        states: core::ops::Range<usize>,
    ) {
        let sections: [Section; K] = core::array::from_fn(|i| self.sos.sections[i]);
        let mut state: [SectionState; K] = core::array::from_fn(|i| self.forward[states.start + i]);
        forward_k(&sections, &mut state, range, |j| self.extended(j), values);
        let mut state: [SectionState; K] = core::array::from_fn(|i| self.backward[states.start + i]);
        backward_k(&sections, &mut state, values);
    }
}

/// scipy's `odd_ext(x, n)` of the `len` samples `x` gives: point
/// reflection about each end sample, `2·x[0] − x[n..=1]` before and
/// `2·x[last] − x[last−1..=last−n]` after. Needs `len > n` (checked by
/// the caller).
fn odd_ext<T: Lanes>(len: usize, x: impl Fn(usize) -> T, n: usize) -> Vec<T> {
    let last = len - 1;
    let (first, end) = (x(0), x(last));
    let mut ext = Vec::with_capacity(len + 2 * n);
    ext.extend((1..=n).rev().map(|i| first.scale(2.0).sub(x(i))));
    ext.extend((0..len).map(&x));
    ext.extend((1..=n).map(|i| end.scale(2.0).sub(x(last - i))));
    ext
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::butterworth::{butter, FilterKind};

    /// The fixed-size passes (`both_ways`, one to four sections) give the
    /// bits of the general loop over `step` they replace, and designs of
    /// more sections still take that loop: every order 1–10, low and high
    /// pass, on a deterministic signal with steps and wiggles.
    #[test]
    fn the_fixed_size_passes_are_the_general_ones_bit_for_bit() {
        let n = 500;
        let x: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / 200.0;
                libm::sin(7.0 * t) + 0.3 * libm::sin(91.0 * t) + if k % 97 < 40 { 1.5 } else { 0.0 }
            })
            .collect();
        for order in 1..=10 {
            for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                let sos = butter(order, 12.0, kind, 200.0).unwrap();
                let edge = sosfiltfilt_padlen(&sos);
                let mut want = odd_ext(n, |k| x[k], edge);
                let zi = sosfilt_zi(&sos);
                let start = |v: f64| -> Vec<SectionState> { zi.iter().map(|z| scaled(z, v)).collect() };
                let mut state = start(want[0]);
                for v in want.iter_mut() {
                    *v = step(&sos, &mut state, *v);
                }
                let mut state = start(want[want.len() - 1]);
                for v in want.iter_mut().rev() {
                    *v = step(&sos, &mut state, *v);
                }
                let got = sosfiltfilt(&sos, &x).unwrap();
                assert_eq!(got, want[edge..edge + n], "order {order} {kind:?}");
            }
        }
    }

    /// The states kept every `STATE_BLOCK` samples regenerate the
    /// whole-signal filter's output bit for bit, read in any order (blocks
    /// of the padding, the last short block, jumps back and forth), for
    /// lengths around a block's multiple and designs of 1 to 5 sections
    /// (1 to 4: the fixed-size regeneration, 5: the general one).
    #[test]
    fn the_kept_states_give_the_whole_filters_bits_anywhere() {
        for n in [16, 63, 64, 65, 200, 3 * STATE_BLOCK + 17] {
            let x = |k: usize| {
                let t = k as f64 / 200.0;
                libm::sin(5.0 * t) + 0.2 * libm::sin(77.0 * t) + if k % 53 < 20 { 1.0 } else { 0.0 }
            };
            for order in [1, 3, 4, 6, 8, 9] {
                for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                    let sos = butter(order, 20.0, kind, 200.0).unwrap();
                    if n <= sosfiltfilt_padlen(&sos) {
                        assert!(FiltfiltStates::new(&sos, n, x).is_err());
                        continue;
                    }
                    let want = sosfiltfilt_of(&sos, n, x).unwrap();
                    let states = FiltfiltStates::new(&sos, n, x).unwrap();
                    assert_eq!(states.len(), n);
                    // Descending, then a stride that jumps between blocks.
                    let order_read = (0..n).rev().chain((0..n).map(|i| (i * 37) % n));
                    for k in order_read {
                        assert_eq!(states.value(k).to_bits(), want[k].to_bits(), "{n} {order} {k}");
                    }
                }
            }
        }
    }

    /// Signals filtered side by side: each lane has the bits of its own
    /// filter, and the combination is taken per sample in lane order, for
    /// every order 1–10 (the blocks of one to four sections and the
    /// general loop), low and high pass, lengths just above the padding,
    /// longer, and over several blocks. Per design (padding p): n = p is
    /// refused with the whole-array filter's error, n = p + 1 is the
    /// shortest accepted, n = `LANE_BLOCK` − 2p and `2·LANE_BLOCK` − 2p make
    /// the odd extension exactly one and two blocks, one more sample a
    /// 1-sample last block, and n = 2·`LANE_BLOCK`.
    #[test]
    fn the_lanes_are_each_signals_own_filter_bit_for_bit() {
        let x = |k: usize, lane: usize| {
            let t = k as f64 / 200.0;
            let l = lane as f64;
            libm::sin((5.0 + l) * t) + 0.2 * libm::sin((77.0 - 9.0 * l) * t)
                + if (k + 13 * lane) % 53 < 20 { 1.0 - l } else { 0.0 }
        };
        for order in 1..=10 {
            for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                let sos = butter(order, 20.0, kind, 200.0).unwrap();
                let p = sosfiltfilt_padlen(&sos);
                let at_blocks = [LANE_BLOCK - 2 * p, 2 * LANE_BLOCK - 2 * p];
                let at_edges = [p, p + 1, at_blocks[0], at_blocks[0] + 1, at_blocks[1], at_blocks[1] + 1];
                for n in [40, 64, 500, 3 * LANE_BLOCK + 17, 2 * LANE_BLOCK].into_iter().chain(at_edges) {
                    let lanes = |k: usize| [x(k, 0), x(k, 1), x(k, 2)];
                    let sum = |h: [f64; 3]| libm::fabs(h[0]) + libm::fabs(h[1]) + libm::fabs(h[2]);
                    if n <= p {
                        let e = sosfiltfilt_lanes_of(&sos, n, lanes, sum).unwrap_err();
                        let whole = sosfiltfilt_of(&sos, n, |k| x(k, 0)).unwrap_err();
                        assert_eq!(e, whole, "{n} {order} {kind:?}");
                        continue;
                    }
                    let got = sosfiltfilt_lanes_of(&sos, n, lanes, sum).unwrap();
                    let own: Vec<Vec<f64>> =
                        (0..3).map(|l| sosfiltfilt_of(&sos, n, |k| x(k, l)).unwrap()).collect();
                    assert_eq!(got.len(), n);
                    for k in 0..n {
                        let want = libm::fabs(own[0][k]) + libm::fabs(own[1][k]) + libm::fabs(own[2][k]);
                        assert_eq!(got[k].to_bits(), want.to_bits(), "{n} {order} {kind:?} {k}");
                    }
                    // Each lane alone, through a combination that picks
                    // it: the lanes are not mixed.
                    for l in 0..3 {
                        let alone = sosfiltfilt_lanes_of(&sos, n, lanes, |h| h[l]).unwrap();
                        assert!(alone.iter().zip(&own[l]).all(|(a, b)| a.to_bits() == b.to_bits()));
                    }
                }
            }
        }
    }

    /// One odd extension, copied, filtered by two designs of the same
    /// padlen (the events' two low-passes of ω_x) gives each design's own
    /// `sosfiltfilt_of` bits and `FiltfiltStates::new` values; the
    /// whole-array path it replaced (`filtered_extension`, cut) gives the
    /// same bits too; a design of another padlen is refused, not misread.
    #[test]
    fn one_extension_filtered_by_two_designs_gives_each_ones_bits() {
        let signal = |k: usize| {
            let t = k as f64 / 400.0;
            libm::sin(9.0 * t) + 0.4 * libm::sin(150.0 * t) + if k % 211 < 90 { 2.0 } else { 0.0 }
        };
        for n in [16, 17, 64, 65, 1000] {
            for order in 1..=8 {
                let fine = butter(order, 40.0, FilterKind::LowPass, 400.0).unwrap();
                let coarse = butter(order, 20.0, FilterKind::LowPass, 400.0).unwrap();
                if n <= sosfiltfilt_padlen(&fine) {
                    assert!(OddExtension::new(&fine, n, signal).is_err());
                    continue;
                }
                let ext = OddExtension::new(&fine, n, signal).unwrap();
                assert!(ext.fits(&coarse), "{order}: the same padlen");
                let copy = ext.clone();
                let states = FiltfiltStates::from_extension(&fine, signal, ext).unwrap();
                let own = FiltfiltStates::new(&fine, n, signal).unwrap();
                let whole = sosfiltfilt_of(&fine, n, signal).unwrap();
                assert_eq!(whole.len(), n);
                for (k, w) in whole.iter().enumerate() {
                    assert_eq!(states.value(k).to_bits(), w.to_bits(), "{n} {order} {k}");
                    assert_eq!(own.value(k).to_bits(), w.to_bits(), "{n} {order} {k}");
                }
                let got = sosfiltfilt_extended(&coarse, copy).unwrap();
                let want = sosfiltfilt_of(&coarse, n, signal).unwrap();
                let (before, edge) = filtered_extension(&coarse, n, signal).unwrap();
                assert_eq!(got.len(), n);
                for k in 0..n {
                    assert_eq!(got[k].to_bits(), want[k].to_bits(), "{n} {order} {k}");
                    assert_eq!(got[k].to_bits(), before[edge + k].to_bits(), "{n} {order} {k}");
                }
            }
        }
        // Order 2 (one section, padlen 9) and order 4 (two, padlen 15).
        let short = butter(2, 20.0, FilterKind::LowPass, 400.0).unwrap();
        let long = butter(4, 20.0, FilterKind::LowPass, 400.0).unwrap();
        let ext = OddExtension::new(&short, 100, signal).unwrap();
        assert!(!ext.fits(&long));
        let e = sosfiltfilt_extended(&long, ext.clone()).unwrap_err();
        assert!(alloc::format!("{e}").contains("padlen 15"), "{e}");
        assert!(FiltfiltStates::from_extension(&long, signal, ext).is_err());
    }

    #[test]
    fn odd_extension_matches_scipy_docstring() {
        // scipy.signal._arraytools.odd_ext docstring: odd_ext([1,2,3,4,5], 2)
        // = [-1, 0, 1, 2, 3, 4, 5, 6, 7].
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(
            odd_ext(x.len(), |k| x[k], 2),
            [-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        );
    }

    #[test]
    fn zi_is_the_step_steady_state() {
        // Filtering a constant from zi·c leaves output = DC gain · c from
        // the first sample (no transient).
        let sos = butter(4, 10.0, FilterKind::LowPass, 400.0).unwrap();
        let zi: Vec<SectionState> = sosfilt_zi(&sos)
            .iter()
            .map(|z| [z[0] * 2.5, z[1] * 2.5])
            .collect();
        let (y, _) = sosfilt(&sos, &[2.5; 50], Some(&zi)).unwrap();
        assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn too_short_is_an_error_naming_padlen() {
        let sos = butter(4, 10.0, FilterKind::LowPass, 400.0).unwrap();
        assert_eq!(sosfiltfilt_padlen(&sos), 15);
        let e = sosfiltfilt(&sos, &[0.0; 15]).unwrap_err();
        assert!(alloc::format!("{e}").contains("padlen = 15"), "{e}");
        assert!(sosfiltfilt(&sos, &[]).is_err());
        assert_eq!(sosfiltfilt(&sos, &[1.0; 16]).unwrap().len(), 16);
    }
}
