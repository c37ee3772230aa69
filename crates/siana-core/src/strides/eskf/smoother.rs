//! The Rauch–Tung–Striebel backward pass of the Kalman trajectory
//! ([`eskf`](crate::strides::eskf)) with a fixed lag and bounded memory.
//!
//! The textbook smoother keeps `P_{k|k}` of every sample (≈ 0.8 KB each:
//! 1.4 GB for an hour at 400 Hz) and solves `C_k = P_{k|k} Fᵀ P_{k+1|k}⁻¹`
//! at each. Four facts make it cheap here:
//!
//! 1. Only δv and δθ need smoothing. Nothing in the filter depends on δp,
//!    so (δv, δθ) with their block of P is a model of its own whose
//!    smoother gives the same corrections; positions are the smoothed
//!    velocity integrated (`hand_out`).
//! 2. No inverse is needed (the modified Bryson–Frazier form of the same
//!    smoother; Bierman 1977, "Factorization methods for discrete
//!    sequential estimation", §X). With `u_k = s_k + δ_k` the correction of
//!    the prior at k, `ν_k = Fᵀ_k P_{k+1|k}⁻¹ u_{k+1}` is the adjoint and
//!    `s_k = P_{k|k} ν_k`. As the update gives `P_{k|k} = (I − K H) P_{k|k−1}`
//!    and `δ_k = K y = P_{k|k−1} Hᵀ S⁻¹ y`,
//!
//!    ```text
//!    ν_{N−1} = 0,   ν_k = F_kᵀ ((I − K_{k+1} H)ᵀ ν_{k+1} + Hᵀ S_{k+1}⁻¹ y_{k+1})
//!    ```
//!
//!    F is the identity but for the δθ → δv block and H selects δv, so a
//!    step back is a dozen multiply-adds away from a stance and 18 more in
//!    one (`back`); the filter keeps `Kᵀ`'s (δv, δθ) columns and `S⁻¹ y`
//!    of each update (`StanceGain`). It is the
//!    textbook smoother up to rounding (a test holds them to 1e-11).
//! 3. The backward pass is affine in ν. Over a block of samples `[b, b')`
//!    it composes into one map `ν_b = a + Φ ν_{b'}`, computed once when the
//!    block is complete. The correction at any block start is then the
//!    maps back from the newest sample, without the samples in between;
//!    their composition is kept in a two-stack queue (`MapWindow`), so a
//!    hand-out reads it with one matrix–vector product instead of one per
//!    block of the lag.
//! 4. What later samples tell about an earlier one fades: the stances pin
//!    velocity and tilt; only the heading, observable through the swing's
//!    horizontal accelerations alone, carries information far. A block is
//!    final once `lookahead_s` of samples follow it: its end's correction
//!    comes from the maps back from the newest sample (`ν = 0` there: the
//!    filter's own estimate), its samples (kept, or recomputed from a
//!    checkpoint of the filter: bit for bit the same), smoothed
//!    backward and handed out in time order.
//!
//! The forward filter runs over the recording once, its state carried as
//! it is. Up to a lag of `KEEP_RECORDS_UP_TO` samples the blocks of the
//! lookahead keep their records (592 bytes per sample: ≈ 5 MB for 20 s at
//! 400 Hz), so nothing is filtered twice; longer lags keep only a
//! checkpoint and a map (≈ 1.4 KB) per block and replay each block from
//! its checkpoint when it is handed out (deterministic, so bit for bit the
//! same; blocks of √(lookahead) samples make that ≈ 0.3 MB for 20 s at
//! 400 Hz, at twice the time). [`SmootherSettings::WHOLE_RECORDING`] waits
//! for the end of the recording, replaying: the classic smoother, to
//! rounding, in ≈ 5 bytes per sample.

#[cfg(feature = "alloc")]
use alloc::collections::VecDeque;
#[cfg(feature = "alloc")]
use alloc::vec;
#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use super::{inject_motion, Record, SmootherSettings, Transition, ZuptKalman, M};
use crate::math::Vec3;
use crate::strides::linalg::{identity, zeros, Mat};

// The smoothed error states are δv and δθ ([`M`], the filter's from
// [`V`](super::V) on). δp enters no measurement and no other row of F, so
// the posterior of (δv, δθ) is that of their own model, with their block
// of P: the 9-state smoother's corrections exactly.

/// `ν_start = offset + gain · ν_next` over one block.
#[derive(Debug, Clone, Copy)]
struct Transfer {
    offset: [f64; M],
    gain: Mat<M, M>,
}

#[cfg(feature = "alloc")]
/// The filter right after a block's first sample, and that sample's record
/// (its covariance and nominal state are the filter's).
#[derive(Debug, Clone)]
struct Checkpoint {
    start: usize,
    filter: ZuptKalman,
    force_m_s2: Vec3,
    /// The position part of the record's update ([`Record::position_update_m`]).
    update: Vec3,
    zero_velocity: bool,
    /// Set once the block is complete.
    transfer: Option<Transfer>,
    /// The block's records, kept from the forward pass when the lag is
    /// short enough ([`KEEP_RECORDS_UP_TO`]); otherwise the block is
    /// replayed from the checkpoint.
    kept: Option<Vec<Record>>,
}

/// Longest lag, in samples, for which the blocks' records are kept rather
/// than recomputed: 592 bytes per sample (a test holds it), 5 MB for the
/// default 20 s at 400 Hz, 19 MB at this bound. Keeping them halves the smoother's time
/// (no second filter pass); the results are the same bits, as the filter
/// is deterministic. The whole-recording smoother (and any longer lag)
/// replays, in ≈ 5 bytes per sample.
pub(crate) const KEEP_RECORDS_UP_TO: usize = 1 << 15;

#[cfg(feature = "alloc")]
impl Checkpoint {
    #[cfg(feature = "alloc")]
    fn new(start: usize, filter: &ZuptKalman, record: &Record) -> Self {
        Checkpoint {
            start,
            filter: filter.clone(),
            force_m_s2: record.force_m_s2,
            update: record.position_update_m,
            zero_velocity: record.zero_velocity,
            transfer: None,
            kept: None,
        }
    }

    fn record(&self) -> Record {
        self.filter
            .record_with(self.force_m_s2, self.update, self.zero_velocity)
    }
}

/// `Σ_c a_c x_c` summed left to right (the bits of the iterator's `sum`,
/// whose −0 start adds nothing), written out so it inlines wherever it is
/// used (issue 21: the backward pass runs it 7 times a stance sample).
#[inline(always)]
fn dot(a: &[f64; M], x: &[f64; M]) -> f64 {
    let (a0, x0) = (a[0], x[0]);
    (1..M).fold(a0 * x0, |s, c| s + a[c] * x[c])
}

/// The stance part of `back_linear` (the tests' reference: one column's
/// step back through sample k + 1), `x ← (I − K H)ᵀ x = x − Hᵀ (Kᵀ x)`, on
/// every column of a 6 × 6 matrix kept by rows (`rows[c][j]`, entry c of
/// column j): the block maps' gain as [`Transfer`] holds it. Each entry
/// is the same sum in the same order as `back_linear` gives its column
/// (the [`dot`]s' left-to-right folds), the six columns side by side,
/// which the compiler does two at a time, where a column's own [`dot`]s
/// are sums across one register (issue 21: a stance sample's step
/// through the map cost ≈ 465 instructions by columns). `Fᵀ` is left to
/// the caller ([`transfer`]: one per run of steps, [`SwingRun`]).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // constant bounds: fully unrolled
fn remove_stance_rows(next: &Record, rows: &mut Mat<M, M>) {
    let kt = &next.stance_gain.gain_t;
    let mut d = [[0.0; M]; 3];
    for (d, k) in d.iter_mut().zip(kt) {
        for j in 0..M {
            d[j] = k[0] * rows[0][j];
        }
        for c in 1..M {
            for j in 0..M {
                d[j] += k[c] * rows[c][j];
            }
        }
    }
    for (row, d) in rows.iter_mut().zip(&d) {
        for (x, d) in row.iter_mut().zip(d) {
            *x -= d;
        }
    }
}

/// The steps back since the last stance sample whose `Fᵀ` the block map's
/// gain has still to take, as one: `Fᵀ = [[I, 0], [Gᵀ, I]]` over (δv, δθ),
/// so a run of them is `[[I, 0], [(Σ G)ᵀ, I]]` exactly, and G is linear in
/// `f Δt` ([`Transition::absorb`]). Carrying the six columns through each
/// swing step cost ≈ 50 instructions a sample (issue 21); the run's sum
/// moves the gain by rounding (`the_block_maps_are_the_step_by_step_ones`).
#[derive(Debug, Default)]
struct SwingRun(Option<Transition>);

impl SwingRun {
    #[inline(always)]
    fn push(&mut self, f: &Transition) {
        match &mut self.0 {
            Some(run) => run.absorb(f),
            None => self.0 = Some(*f),
        }
    }

    /// Applies the run to the gain `rows` and empties it.
    #[inline(always)]
    fn apply_to(&mut self, rows: &mut Mat<M, M>) {
        if let Some(run) = self.0.take() {
            run.transpose_apply_rows(rows);
        }
    }
}

/// One step back: `ν_k` from `ν_{k+1}` and sample k + 1's record `next`
/// (whose step has the transition `f`).
#[inline(always)]
fn back(f: &Transition, next: &Record, nu: &[f64; M]) -> [f64; M] {
    let mut x = *nu;
    if next.zero_velocity {
        let kt = &next.stance_gain.gain_t;
        let w = &next.stance_gain.weighted_innovation;
        let d = [dot(&kt[0], nu), dot(&kt[1], nu), dot(&kt[2], nu)];
        for i in 0..3 {
            x[i] = (x[i] - d[i]) + w[i];
        }
    }
    f.transpose_apply(&mut x);
    x
}

/// `P_{k|k} ν_k`: the smoothed correction at k ((δv, δθ) block of P).
/// The filter keeps P symmetric bit for bit (it writes each entry and its
/// mirror from one value), so row i's [`dot`] is column i's: the product
/// is `Σ_j ν_j P_j` with the rows `P_j` as columns ([`mul_symmetric`]),
/// each entry the same sum in the same order, and the six entries side
/// by side, which the compiler does two at a time (issue 21).
#[inline(always)]
fn correction(record: &Record, nu: &[f64; M]) -> [f64; M] {
    mul_symmetric(&record.covariance, nu)
}

/// `a · x` for a symmetric `a` (`a[i][j]` and `a[j][i]` the same bits):
/// [`mul_rows`]' sums, accumulated over the rows of `a` as its columns,
/// every entry at once.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // constant bounds: fully unrolled
fn mul_symmetric(a: &Mat<M, M>, x: &[f64; M]) -> [f64; M] {
    let mut out = [0.0; M];
    for i in 0..M {
        out[i] = a[0][i] * x[0];
    }
    for j in 1..M {
        for i in 0..M {
            out[i] += a[j][i] * x[j];
        }
    }
    out
}

/// `a · x` by [`dot`] per row.
#[inline(always)]
fn mul_rows(a: &Mat<M, M>, x: &[f64; M]) -> [f64; M] {
    let mut out = [0.0; M];
    for (o, row) in out.iter_mut().zip(a) {
        *o = dot(row, x);
    }
    out
}

#[cfg(feature = "alloc")]
/// The block's affine map (module doc, fact 3). `next` is the record after
/// the block; without it the block ends the recording (`ν = 0` at its last
/// sample, and the map has no gain).
fn transfer(dt_s: f64, records: &[Record], next: Option<&Record>) -> Transfer {
    let mut offset = [0.0; M];
    // Φ by rows, as the map holds it (each column carried back by the
    // linear part alone).
    let mut gain = match next {
        Some(_) => identity::<M>(),
        None => zeros(),
    };
    // A step without a stance update leaves the columns' δv parts as
    // they are, so the steps between two stance samples are one
    // `Fᵀ` ([`SwingRun`]), applied at the stance or the block's start
    // (issue 21: carrying the six columns through each swing step cost
    // ≈ 50 instructions a sample). Before the block's last stance sample
    // (from its end) the columns are unit vectors, whose δθ parts the run
    // makes the sums of G's entries alone, as adding them step by step
    // did.
    let mut run = SwingRun::default();
    for k in (0..records.len()).rev() {
        let Some(r) = records.get(k + 1).or(next) else {
            continue;
        };
        let f = Transition::new(r.force_m_s2, dt_s);
        offset = back(&f, r, &offset);
        if next.is_some() {
            if r.zero_velocity {
                run.apply_to(&mut gain);
                remove_stance_rows(r, &mut gain);
            }
            run.push(&f);
        }
    }
    run.apply_to(&mut gain);
    Transfer { offset, gain }
}

/// The last sample handed out: its filtered and smoothed position and its
/// smoothed velocity correction.
#[derive(Debug, Clone, Copy)]
struct Handed {
    filtered_position_m: Vec3,
    position_m: Vec3,
    velocity_correction_m_s: Vec3,
}

#[cfg(feature = "alloc")]
/// Smooths a block's records backward from `ν_next`, the adjoint at the
/// record after it (`next`), and hands them out in time order.
///
/// Positions are the smoothed velocity integrated in hand-out order. The
/// error model's position row is `δp_{k+1} = δp_k + Δt δv_k` (plus a 1e-12
/// m² regularising noise), so the smoothed positions satisfy
/// `p_{k+1} − p_k = (p̂⁻_{k+1} − p̂_k) + Δt s^v_k`, with
/// `p̂⁻_{k+1} = p̂_{k+1} − δ^p_{k+1}` the filter's prediction: the 9-state
/// smoother's positions up to that noise, from the origin at the first
/// sample. Besides, a fixed lag could not smooth δp itself: far-future
/// heading information turns the past trajectory about the newest sample,
/// moving it in proportion to the distance, which blocks handed out at
/// different times would see differently (jumps of metres after a
/// kilometre); the integral stays continuous.
fn hand_out<E: FnMut(usize, &Record)>(
    dt: f64,
    start: usize,
    records: &mut [Record],
    next: Option<(&Record, [f64; M])>,
    scratch: &mut Vec<Option<[f64; M]>>,
    last: &mut Option<Handed>,
    emit: &mut E,
) {
    scratch.clear();
    scratch.resize(records.len(), None);
    // The samples with a correction: all with a record after the block;
    // all but the last at the recording's end (ν = 0 there).
    let (mut nu, upto) = match next {
        Some((_, nu)) => (nu, records.len()),
        None => ([0.0; M], records.len().saturating_sub(1)),
    };
    for k in (0..upto).rev() {
        let Some(l) = records.get(k + 1).or(next.map(|(r, _)| r)) else {
            break;
        };
        nu = back(&Transition::new(l.force_m_s2, dt), l, &nu);
        scratch[k] = Some(correction(&records[k], &nu));
    }
    for (i, (r, correction)) in records.iter_mut().zip(scratch.iter()).enumerate() {
        let filtered = r.position_m;
        let c = correction.unwrap_or([0.0; M]);
        let position = match last {
            Some(h) => {
                let predicted = filtered - r.position_update_m;
                h.position_m + (predicted - h.filtered_position_m) + h.velocity_correction_m_s * dt
            }
            // The recording's first sample: the origin, as filtered.
            None => filtered,
        };
        // The position is the integral above, not the filter's corrected.
        if correction.is_some() {
            inject_motion(&mut r.velocity_m_s, &mut r.orientation, &c);
        }
        r.position_m = position;
        *last = Some(Handed {
            filtered_position_m: filtered,
            position_m: position,
            velocity_correction_m_s: Vec3::new(c[0], c[1], c[2]),
        });
        emit(start + i, r);
    }
}

/// Block length for a lag of `lag` samples: √lag balances the checkpoints
/// (lag / block of them) against the two blocks of samples.
fn block_len(lag: usize) -> usize {
    if lag == usize::MAX {
        return 256;
    }
    (libm::sqrt(lag as f64) as usize).clamp(16, 256)
}

#[cfg(feature = "alloc")]
/// Filters the samples `0..n` with `filter` (which has seen none of them
/// yet but holds sample 0 as its last) and hands out every sample,
/// smoothed, in time order. `advance(filter, k, out)` runs the filter over
/// sample k and writes its record into `out` (in place: a 592-byte record
/// returned and pushed was two copies a sample, issue 21); it is called
/// again on checkpoints.
pub(crate) fn smooth<A, E>(
    settings: &SmootherSettings,
    sample_rate_hz: f64,
    filter: ZuptKalman,
    n: usize,
    advance: A,
    emit: &mut E,
) where
    A: Fn(&mut ZuptKalman, usize, &mut Record),
    E: FnMut(usize, &Record),
{
    // Float-to-int casts saturate: an infinite lookahead is usize::MAX.
    let lag = (settings.lookahead_s * sample_rate_hz) as usize;
    smooth_lag(lag, lag <= KEEP_RECORDS_UP_TO, filter, n, advance, emit);
}

#[cfg(feature = "alloc")]
/// [`smooth`] with a lag of `lag` samples, keeping the blocks' records if
/// `keep` or replaying them.
fn smooth_lag<A, E>(
    lag: usize,
    keep: bool,
    mut filter: ZuptKalman,
    n: usize,
    advance: A,
    emit: &mut E,
) where
    A: Fn(&mut ZuptKalman, usize, &mut Record),
    E: FnMut(usize, &Record),
{
    let dt = filter.model().dt_s();
    let block = block_len(lag);
    let mut blocks: VecDeque<Checkpoint> = VecDeque::new();
    // The current block's records, `used` of them so far, in a buffer of
    // `block` slots the filter writes into; finished blocks' buffers come
    // back to `spare` once handed out (no per-sample copy or allocation).
    let template = filter.record_with(Vec3::ZERO, Vec3::ZERO, false);
    let mut spare: Vec<Vec<Record>> = Vec::new();
    let mut current: Vec<Record> = Vec::new();
    let mut used = 0;
    let mut replay: Vec<Record> = Vec::with_capacity(block);
    let mut scratch: Vec<Option<[f64; M]>> = Vec::with_capacity(block);
    let mut handed: Option<Handed> = None;
    // The maps of blocks[1..] that are complete (all but the newest), for
    // the adjoint carried back from the newest sample at each hand-out.
    let mut window = MapWindow::default();
    // Recomputes a finished block's records from its checkpoint.
    let replay_block = |out: &mut Vec<Record>, cp: &Checkpoint, end: usize| {
        out.clear();
        out.resize(end - cp.start, template);
        let mut f = cp.filter.clone();
        let mut slots = out.iter_mut();
        if let Some(first) = slots.next() {
            *first = cp.record();
        }
        for (k, slot) in (cp.start + 1..end).zip(slots) {
            advance(&mut f, k, slot);
        }
    };
    for k in 0..n {
        if k % block != 0 {
            if let Some(slot) = current.get_mut(used) {
                advance(&mut filter, k, slot);
                used += 1;
            }
            continue;
        }
        // A new block: its first record goes into a buffer of its own, as
        // the finished block's map reads it after the finished block.
        let fresh = spare.pop().unwrap_or_else(|| vec![template; block]);
        let finished = core::mem::replace(&mut current, fresh);
        let Some(record) = current.first_mut() else {
            break; // a block holds at least 16 slots (`block_len`)
        };
        advance(&mut filter, k, record);
        let record = &*record;
        let carried = blocks.len() >= 2;
        match blocks.back_mut() {
            Some(last) => {
                let map = transfer(dt, &finished[..used], Some(record));
                last.transfer = Some(map);
                // blocks[0]'s map is never carried through: it is the
                // block handed out.
                if carried {
                    window.push_back(map);
                }
                if keep {
                    last.kept = Some(finished);
                } else {
                    spare.push(finished);
                }
            }
            None => {
                if !finished.is_empty() {
                    spare.push(finished);
                }
            }
        }
        blocks.push_back(Checkpoint::new(k, &filter, record));
        used = 1;
        // Hand out the oldest block once `lag` samples follow its end.
        while blocks.len() >= 2 && k - (blocks[1].start - 1) >= lag {
            // ν at the newest sample (k) is 0; carry it back to blocks[1].
            let nu_next = window.carried_from_zero();
            let Some(mut oldest) = blocks.pop_front() else {
                break;
            };
            // The new blocks[0] (if complete) leaves the window.
            window.pop_front();
            let next = blocks[0].record();
            let records = match oldest.kept.as_mut() {
                Some(kept) => kept,
                None => {
                    replay_block(&mut replay, &oldest, blocks[0].start);
                    &mut replay
                }
            };
            hand_out(
                dt,
                oldest.start,
                records,
                Some((&next, nu_next)),
                &mut scratch,
                &mut handed,
                emit,
            );
            if let Some(kept) = oldest.kept.take() {
                spare.push(kept);
            }
        }
    }
    let current = &mut current[..used];
    // The end: exact, ν = 0 at the last sample.
    let Some(last) = blocks.pop_back() else {
        return;
    };
    let mut s_starts: Vec<[f64; M]> = Vec::with_capacity(blocks.len() + 1);
    let mut s = transfer(dt, current, None).offset;
    s_starts.push(s);
    for cp in blocks.iter().skip(1).rev() {
        s = apply(cp.transfer.as_ref(), &s);
        s_starts.push(s);
    }
    // s_starts holds the adjoints at the starts of blocks[1..] and of
    // `last`, newest first.
    let starts: Vec<usize> = blocks
        .iter()
        .map(|cp| cp.start)
        .chain([last.start])
        .collect();
    for i in 0..blocks.len() {
        let next = blocks.get(i + 1).unwrap_or(&last).record();
        let s_next = s_starts[s_starts.len() - 1 - i];
        let cp = &mut blocks[i];
        let records = match cp.kept.as_mut() {
            Some(kept) => kept,
            None => {
                replay_block(&mut replay, cp, starts[i + 1]);
                &mut replay
            }
        };
        hand_out(
            dt,
            cp.start,
            records,
            Some((&next, s_next)),
            &mut scratch,
            &mut handed,
            emit,
        );
    }
    hand_out(
        dt,
        last.start,
        current,
        None,
        &mut scratch,
        &mut handed,
        emit,
    );
}

#[cfg(feature = "alloc")]
/// `a ∘ b`: `x ↦ a(b(x))`, whose offset is `a(b's offset)` and gain
/// `a.gain · b.gain`.
fn compose(a: &Transfer, b: &Transfer) -> Transfer {
    let mut offset = mul_rows(&a.gain, &b.offset);
    for (o, ao) in offset.iter_mut().zip(&a.offset) {
        *o += *ao;
    }
    let mut gain = [[0.0; M]; M];
    for (row, a_row) in gain.iter_mut().zip(&a.gain) {
        for (j, g) in row.iter_mut().enumerate() {
            let (a0, b0) = (a_row[0], b.gain[0][j]);
            *g = (1..M).fold(a0 * b0, |s, c| s + a_row[c] * b.gain[c][j]);
        }
    }
    Transfer { offset, gain }
}

/// The maps `T_1, …, T_L` of the blocks between the one handed out and the
/// newest, as a queue whose composition `T_1 ∘ … ∘ T_L` applied to 0 (the
/// adjoint at the first one's start from `ν = 0` at the newest sample) is
/// read at each hand-out: two stacks (the front's suffix compositions, the
/// back's running composition), so each map is composed twice in its life
/// instead of applied once per hand-out for the whole lag (issue 21: ≈ 90
/// 6×6 matrix–vector products per block at 20 s and 400 Hz, ≈ 110
/// instructions a sample, to ≈ 2 matrix products per block). The same
/// affine maps associated otherwise: the fold's result to rounding (a test
/// holds them to 1e-12 of its size).
#[cfg(feature = "alloc")]
#[derive(Debug, Default)]
struct MapWindow {
    /// `T_i ∘ … ∘ T_c` for the front part `T_a … T_c`, the oldest last.
    front: Vec<Transfer>,
    /// The back part `T_{c+1} … T_L` as they came, and their composition.
    back: Vec<Transfer>,
    back_composed: Option<Transfer>,
}

#[cfg(feature = "alloc")]
impl MapWindow {
    fn push_back(&mut self, t: Transfer) {
        self.back_composed = Some(match &self.back_composed {
            Some(b) => compose(b, &t),
            None => t,
        });
        self.back.push(t);
    }

    /// Drops the oldest map (none if empty).
    fn pop_front(&mut self) {
        if self.front.is_empty() {
            let mut suffix: Option<Transfer> = None;
            for t in self.back.drain(..).rev() {
                let s = match &suffix {
                    Some(s) => compose(&t, s),
                    None => t,
                };
                self.front.push(s);
                suffix = Some(s);
            }
            self.back_composed = None;
        }
        self.front.pop();
    }

    /// `(T_1 ∘ … ∘ T_L)(0)`; 0 for no map.
    fn carried_from_zero(&self) -> [f64; M] {
        match (self.front.last(), &self.back_composed) {
            (None, None) => [0.0; M],
            (Some(s), None) => s.offset,
            (None, Some(b)) => b.offset,
            (Some(s), Some(b)) => apply(Some(s), &b.offset),
        }
    }
}

/// `offset + gain · s`; a block without its map (never the case for a
/// complete block) passes nothing back.
fn apply(t: Option<&Transfer>, s: &[f64; M]) -> [f64; M] {
    match t {
        Some(t) => {
            let mut g = mul_rows(&t.gain, s);
            for (g, o) in g.iter_mut().zip(&t.offset) {
                *g += *o; // o + g: addition commutes exactly
            }
            g
        }
        None => [0.0; M],
    }
}

#[cfg(test)]
mod tests {
    use super::super::{inject, predict, KalmanSettings, Step, StepModel, N};
    use super::*;
    use crate::math::Quat;
    use crate::sensor::STANDARD_GRAVITY_M_S2;
    use crate::strides::linalg::{cholesky, cholesky_solve, mul, mul_vec, transpose};
    use alloc::string::ToString;
    use rand_core::{RngCore, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    const FS: f64 = 200.0;

    /// The linear part of one step back through sample k + 1 (`next`, whose
    /// step has the transition `f`), in place: `x ← Fᵀ (I − K H)ᵀ x` (module
    /// doc, fact 2). `(I − K H)ᵀ x = x − Hᵀ (Kᵀ x)` changes the δv part
    /// alone ([`remove_stance`]); Fᵀ adds `Gᵀ x_v` to the δθ part. The
    /// textbook step the block maps' gain is held to
    /// (`the_block_maps_are_the_step_by_step_ones`).
    fn back_linear(f: &Transition, next: &Record, x: &mut [f64; M]) {
        remove_stance(next, x);
        f.transpose_apply(x);
    }

    /// `x ← (I − K H)ᵀ x` for the update at `next` (none without one): the
    /// column whose bits `remove_stance_rows` gives each of its columns.
    fn remove_stance(next: &Record, x: &mut [f64; M]) {
        if next.zero_velocity {
            let kt = &next.stance_gain.gain_t;
            let d = [dot(&kt[0], x), dot(&kt[1], x), dot(&kt[2], x)];
            for (xi, di) in x.iter_mut().zip(d) {
                *xi -= di;
            }
        }
    }

    /// A foot-like sequence: 0.25 s stances (σ_v = 1 cm/s) every second,
    /// random swings (±2 g, ±4 rad/s) in between; seeded.
    fn inputs(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<Option<f64>>) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
        let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
        let (mut acc, mut gyr, mut sigma) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..n {
            let stance = k % 200 < 50;
            let a = if stance { 0.05 } else { 20.0 };
            let w = if stance { 0.005 } else { 4.0 };
            acc.push(g + Vec3::new(unit() * a, unit() * a, unit() * a));
            gyr.push(Vec3::new(unit() * w, unit() * w, unit() * w));
            sigma.push(stance.then_some(0.01));
        }
        (acc, gyr, sigma)
    }

    /// The drivers' step over [`inputs`]: propagate (not at the first
    /// sample), a zero-velocity update where σ is given, the record.
    fn stepper<'a>(
        acc: &'a [Vec3],
        gyr: &'a [Vec3],
        sigma: &'a [Option<f64>],
    ) -> impl Fn(&mut ZuptKalman, usize, &mut Record) + 'a {
        move |f, k, out| {
            let step = if k > 0 {
                f.propagate(acc[k], gyr[k])
            } else {
                Step::default()
            };
            let update = sigma[k].map_or([0.0; N], |s| f.zero_velocity(s));
            *out = f.record(step.force_m_s2, update, sigma[k].is_some());
        }
    }

    /// Runs `smooth` and collects what it hands out, with the sample indices.
    fn run(n: usize, settings: &SmootherSettings) -> (Vec<usize>, Vec<Record>) {
        let (acc, gyr, sigma) = inputs(n);
        let ks = KalmanSettings::default();
        let (a0, w0) = (acc.first().copied(), gyr.first().copied());
        let filter = ZuptKalman::new(
            &ks,
            FS,
            Quat::IDENTITY,
            a0.unwrap_or(Vec3::Z),
            w0.unwrap_or(Vec3::ZERO),
        )
        .unwrap();
        let advance = stepper(&acc, &gyr, &sigma);
        let (mut ks_out, mut out) = (Vec::new(), Vec::new());
        smooth(settings, FS, filter, n, advance, &mut |k, r: &Record| {
            ks_out.push(k);
            out.push(*r);
        });
        (ks_out, out)
    }

    /// The textbook smoother (the obviously correct reference): all nine
    /// error states, every filtered covariance kept, one backward pass from
    /// `s_{N−1} = 0`, each correction added to its sample.
    /// The filter's forward pass over [`inputs`]`(n)`: its model, and per
    /// sample the record, the step, the stance update and the covariance.
    #[allow(clippy::type_complexity)]
    fn forward(n: usize) -> (StepModel, Vec<Record>, Vec<Step>, Vec<[f64; N]>, Vec<Mat<N, N>>) {
        let (acc, gyr, sigma) = inputs(n);
        let ks = KalmanSettings::default();
        let mut f = ZuptKalman::new(&ks, FS, Quat::IDENTITY, acc[0], gyr[0]).unwrap();
        let model = f.model();
        let (mut records, mut covariances) = (Vec::new(), Vec::new());
        let (mut steps, mut updates) = (Vec::new(), Vec::new());
        for k in 0..n {
            let step = if k > 0 {
                f.propagate(acc[k], gyr[k])
            } else {
                Step::default()
            };
            let update = sigma[k].map_or([0.0; N], |s| f.zero_velocity(s));
            records.push(f.record(step.force_m_s2, update, sigma[k].is_some()));
            covariances.push(*f.covariance());
            steps.push(step);
            updates.push(update);
        }
        (model, records, steps, updates, covariances)
    }

    fn reference(n: usize) -> Vec<Record> {
        let (model, mut records, steps, updates, covariances) = forward(n);
        let mut s = [0.0; N];
        for k in (0..n - 1).rev() {
            let f9 = model.transition(&steps[k + 1]);
            let prior = predict(&f9, &covariances[k], &model.noise(&steps[k + 1]));
            let l = cholesky(&prior).unwrap();
            let c = transpose(&cholesky_solve(&l, &mul(&f9, &covariances[k])));
            let d: [f64; N] = core::array::from_fn(|i| s[i] + updates[k + 1][i]);
            s = mul_vec(&c, &d);
            let r = &mut records[k];
            inject(
                &mut r.position_m,
                &mut r.velocity_m_s,
                &mut r.orientation,
                &s,
            );
        }
        records
    }

    #[test]
    fn the_block_smoother_is_the_textbook_smoother() {
        // 3000 samples: 12 blocks of 256 and a partial one.
        let n = 3000;
        let want = reference(n);
        let (ks, got) = run(n, &SmootherSettings::WHOLE_RECORDING);
        assert_eq!(ks, (0..n).collect::<Vec<_>>());
        let (mut dv, mut dq, mut dp) = (0.0_f64, 0.0_f64, 0.0_f64);
        for (g, w) in got.iter().zip(&want) {
            dv = dv.max((g.velocity_m_s - w.velocity_m_s).norm());
            dq = dq.max(g.orientation.conjugate().mul(w.orientation).angle_rad());
            // Positions relative to the first sample: the reference also
            // moves the origin by its (tiny, correlation-borne) s^p_0.
            let rel = |r: &Record, r0: &Record| r.position_m - r0.position_m;
            dp = dp.max((rel(g, &got[0]) - rel(w, &want[0])).norm());
        }
        // Same mathematics in another form (6 states, the inverse-free
        // adjoint recursion, block maps): the rounding of O(1) quantities
        // over 3000 steps, measured 1.2e-14 m/s, 2.9e-15 rad, 7.1e-15 m. The
        // positions also leave out the smoothed
        // estimate of the 1e-12 m² position noise, which is as small: it is
        // Q_p / P_pp ≲ 1e-6 of a correction under a millimetre.
        assert!(dv < 1e-11, "velocity {dv:e}");
        assert!(dq < 1e-11, "orientation {dq:e}");
        assert!(dp < 1e-10, "position {dp:e}");
    }

    /// [`transfer`] carries the δθ columns back only from the block's last
    /// stance sample on, and a run of swing steps as one ([`SwingRun`]).
    /// Carrying all six columns column by column, each run's `Σ f Δt`
    /// taken at once, gives the same bits, for blocks inside swings, across
    /// stances and at the recording's end; the offset has the textbook
    /// loop's bits (carried step by step). The gain is the textbook loop's
    /// (every step's `Fᵀ` on every column) to the rounding of the runs'
    /// sums: entries of up to ≈ 20 over ≤ 64 steps, each sum rounding by
    /// ≈ 1e-16 of its size, so a bound of 64 · 2⁻⁵² ≈ 1.4e-14 of the
    /// largest entry (measured 6.7e-16).
    #[test]
    fn the_block_maps_are_the_step_by_step_ones() {
        let n = 3000;
        let (model, records, ..) = forward(n);
        let dt = model.dt_s();
        let every_column = |block: &[Record], next: Option<&Record>, by_runs: bool| {
            let mut offset = [0.0; M];
            let mut columns = match next {
                Some(_) => identity::<M>(),
                None => zeros(),
            };
            let mut run: Option<Transition> = None;
            for k in (0..block.len()).rev() {
                let Some(r) = block.get(k + 1).or(next) else {
                    continue;
                };
                let t = Transition::new(r.force_m_s2, dt);
                offset = back(&t, r, &offset);
                if !by_runs {
                    columns.iter_mut().for_each(|c| back_linear(&t, r, c));
                    continue;
                }
                if r.zero_velocity {
                    if let Some(u) = run.take() {
                        columns.iter_mut().for_each(|c| u.transpose_apply(c));
                    }
                    columns.iter_mut().for_each(|c| remove_stance(r, c));
                }
                match &mut run {
                    Some(u) => u.absorb(&t),
                    None => run = Some(t),
                }
            }
            if let Some(u) = run {
                columns.iter_mut().for_each(|c| u.transpose_apply(c));
            }
            let gain: Mat<M, M> = core::array::from_fn(|i| core::array::from_fn(|j| columns[j][i]));
            (offset, gain)
        };
        let bits = |m: &[[f64; M]]| -> Vec<u64> { m.iter().flatten().map(|v| v.to_bits()).collect() };
        let (mut swing_only, mut worst) = (0, 0.0_f64);
        for start in (0..n).step_by(37) {
            let end = (start + 64).min(n);
            let next = records.get(end);
            let got = transfer(dt, &records[start..end], next);
            let (offset, gain) = every_column(&records[start..end], next, true);
            assert_eq!(bits(&[got.offset]), bits(&[offset]), "offset at {start}");
            assert_eq!(bits(&got.gain), bits(&gain), "gain at {start}");
            let (offset, gain) = every_column(&records[start..end], next, false);
            assert_eq!(bits(&[got.offset]), bits(&[offset]), "textbook offset at {start}");
            let scale = gain.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
            for (g, w) in got.gain.iter().flatten().zip(gain.iter().flatten()) {
                worst = worst.max((g - w).abs() / scale.max(f64::MIN_POSITIVE));
            }
            swing_only += usize::from(records[start..=end.min(n - 1)].iter().all(|r| !r.zero_velocity));
        }
        assert!(swing_only > 0, "some blocks lie inside a swing");
        assert!(worst < 1.4e-14, "gain's rounding {worst:e} of its largest entry");
        assert!(worst > 0.0, "the runs' sums round (else this test checks nothing new)");
    }

    #[test]
    fn kept_and_replayed_blocks_hand_out_the_same_bits() {
        // The filter is deterministic, so keeping the forward pass's
        // records and gains must equal replaying them: exact equality.
        let n = 3000;
        let (acc, gyr, sigma) = inputs(n);
        let ks = KalmanSettings::default();
        let advance = stepper(&acc, &gyr, &sigma);
        let out = |keep: bool| {
            let filter = ZuptKalman::new(&ks, FS, Quat::IDENTITY, acc[0], gyr[0]).unwrap();
            let mut v = Vec::new();
            smooth_lag(400, keep, filter, n, &advance, &mut |k, r: &Record| {
                v.push((k, r.position_m, r.velocity_m_s, r.orientation));
            });
            v
        };
        let kept = out(true);
        assert_eq!(kept.len(), n);
        assert_eq!(kept, out(false));
    }

    /// The smoother over a filter without δp (the drivers',
    /// [`ZuptKalman::without_position_errors`]) hands out the full filter's
    /// smoothed velocities and orientations bit for bit, and its positions
    /// to the rounding of the absolute positions the steps are taken from
    /// (3000 samples, blocks kept and replayed: measured 1.1e-14 m with
    /// the blocks kept; bound 1e-12 m, a rounding of ≈ 1e-16 m per step
    /// and sum).
    #[test]
    fn smoothing_without_position_errors_moves_positions_by_rounding() {
        let n = 3000;
        let (acc, gyr, sigma) = inputs(n);
        let ks = KalmanSettings::default();
        let advance = stepper(&acc, &gyr, &sigma);
        let out = |lean: bool, keep: bool| {
            let filter = ZuptKalman::new(&ks, FS, Quat::IDENTITY, acc[0], gyr[0]).unwrap();
            let filter = match lean {
                true => filter.without_position_errors(),
                false => filter,
            };
            let mut v = Vec::new();
            smooth_lag(400, keep, filter, n, &advance, &mut |_, r: &Record| v.push(*r));
            v
        };
        for keep in [true, false] {
            let (full, lean) = (out(false, keep), out(true, keep));
            assert_eq!(full.len(), n);
            let mut worst = 0.0_f64;
            for (f, l) in full.iter().zip(&lean) {
                assert_eq!((f.velocity_m_s, f.orientation), (l.velocity_m_s, l.orientation));
                worst = worst.max((f.position_m - l.position_m).norm());
            }
            let moved = full.iter().zip(&lean).any(|(f, l)| f.position_update_m != l.position_update_m);
            assert!(moved, "the full filter corrects positions, the lean one does not");
            assert!(worst < 1e-12, "position gap {worst:e} m (keep {keep})");
        }
    }

    /// The two-stack window of block maps reads the Horner fold of its
    /// maps (`T_1(T_2(… T_L(0)))`, the smoother's former per-hand-out fold)
    /// to rounding, as blocks come and go: near-identity maps as the
    /// smoother's (gains `I + 0.05·noise`, offsets ±1), a window of up to
    /// 90 (20 s of 89-sample blocks); measured 1.0e-14 of the fold's largest
    /// entry, bound 1e-12 (≈ 90 compositions of a few ulp each).
    #[test]
    fn the_map_window_is_the_fold_of_its_maps() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
        let mut map = || Transfer {
            offset: core::array::from_fn(|_| unit()),
            gain: core::array::from_fn(|i| {
                core::array::from_fn(|j| f64::from(u8::from(i == j)) + 0.05 * unit())
            }),
        };
        let (mut window, mut maps) = (MapWindow::default(), VecDeque::new());
        let mut worst = 0.0_f64;
        for step in 0..2000 {
            // Fill to 90, then one in and one out per step, with bursts.
            let t = map();
            window.push_back(t);
            maps.push_back(t);
            if maps.len() > 90 || (step % 97 == 0 && maps.len() > 3) {
                window.pop_front();
                maps.pop_front();
            }
            let want = maps.iter().rev().fold([0.0; M], |s, t| apply(Some(t), &s));
            let got = window.carried_from_zero();
            let scale = want.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for (g, w) in got.iter().zip(&want) {
                worst = worst.max((g - w).abs() / scale);
            }
        }
        let mut empty = MapWindow::default();
        empty.pop_front();
        assert_eq!(empty.carried_from_zero(), [0.0; M]);
        assert!(worst < 1e-12, "relative gap {worst:e}");
    }

    /// [`mul_rows`] (the corrections and the block maps' products) is
    /// `linalg::mul_vec` bit for bit: the same sums in the same order, on
    /// seeded values over twenty decades, signed zeros among them.
    #[test]
    fn rows_by_dot_are_mul_vec_bit_for_bit() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
        let mut value = || {
            let u = rng.next_u64();
            match u % 7 {
                0 => 0.0,
                1 => -0.0,
                _ => {
                    let m = (u >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    m * libm::pow(10.0, ((u >> 3) % 20) as f64 - 10.0)
                }
            }
        };
        for _ in 0..10_000 {
            let a: Mat<M, M> = core::array::from_fn(|_| core::array::from_fn(|_| value()));
            let x: [f64; M] = core::array::from_fn(|_| value());
            let bits = |v: [f64; M]| v.map(f64::to_bits);
            assert_eq!(bits(mul_rows(&a, &x)), bits(mul_vec(&a, &x)));
        }
    }

    /// The record's size, which the memory figures of the module doc and
    /// of `KEEP_RECORDS_UP_TO` are made of: nominal state 80 bytes, the
    /// (δv, δθ) covariance 288, the step's force and the update's position
    /// part 48, the stance gain 168, the flag 8 (padded).
    #[test]
    fn a_record_is_592_bytes() {
        assert_eq!(core::mem::size_of::<Record>(), 592);
    }

    #[test]
    fn every_sample_is_handed_out_once_in_order() {
        for n in [0, 1, 2, 15, 16, 17, 100, 1000] {
            for lookahead_s in [0.0, 0.004, 0.1, 1.0, f64::INFINITY] {
                let (ks, out) = run(n, &SmootherSettings { lookahead_s });
                assert_eq!(ks, (0..n).collect::<Vec<_>>(), "n {n} lag {lookahead_s}");
                assert!(out.iter().all(|r| r.velocity_m_s.norm().is_finite()));
            }
        }
    }

    #[test]
    fn a_lookahead_past_the_end_is_the_whole_recording() {
        // 30 s of lookahead on a 15 s recording: nothing is handed out
        // before the end, so the result is the whole smoother's up to the
        // rounding of another block length (√6000 = 77 against 256).
        let n = 3000;
        let (_, whole) = run(n, &SmootherSettings::WHOLE_RECORDING);
        let (_, long) = run(n, &SmootherSettings { lookahead_s: 30.0 });
        for (a, b) in whole.iter().zip(&long) {
            assert!((a.position_m - b.position_m).norm() < 1e-9);
            assert!((a.velocity_m_s - b.velocity_m_s).norm() < 1e-10);
        }
    }

    #[test]
    fn a_negative_or_nan_lookahead_is_rejected() {
        for bad in [-1.0, f64::NAN] {
            let err = SmootherSettings { lookahead_s: bad }
                .validate()
                .unwrap_err();
            assert!(err.to_string().contains("kalman.smoother.lookahead_s"));
        }
    }
}
