//! Reading strides off the foot trajectory: positions are compared at
//! mid-stance, where the foot is (nearly) still, never at the detected
//! events.
//!
//! [`StrideReadout`] takes the samples one at a time, in the order the
//! smoother hands them out, and keeps only the strides in progress (the
//! velocities of each between its two mid-stances), so reading strides
//! needs no whole-recording trajectory. [`stride_motion`] reads one stride
//! off a collected [`FootTrajectory`].

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::events::signal::{forward_speeds, ForwardSpeeds};
use crate::math::Vec3;
use crate::math32::{add, dot, norm, scale, sub, V3};
use crate::stance::{pivot_velocity_xy, Stance};
#[cfg(feature = "alloc")]
use crate::strides::eskf::{FootTrajectory, TrajectorySample};
use crate::strides::integration::StrideMotion;
use crate::strides::StrideSegment;

/// The two stances around the swing of the stride `[start, end)`: of the
/// gaps between consecutive stances (the swings) that overlap the stride,
/// the one whose closing stance starts nearest the stride's end (its
/// landing). A landing detected early or late, even past the mid-stance,
/// still gives the right pair; so does a stride over two swings (a step in
/// place dropped by the event detector, `events::cycle::direction`), where
/// the swing that lands at its end is the step, however long the other.
pub fn swing_stances(stances: &[Stance], start: usize, end: usize) -> Option<(&Stance, &Stance)> {
    nearest_swing(stances, start, end, |_| true).map(|(j, _)| (&stances[j], &stances[j + 1]))
}

/// [`swing_stances`] as the index `j` of the swing `stances[j]..stances[j
/// + 1]`, among those `allowed`, with its closing stance's distance from
/// `end` in samples.
fn nearest_swing(
    stances: &[Stance],
    start: usize,
    end: usize,
    allowed: impl Fn(usize) -> bool,
) -> Option<(usize, usize)> {
    // Only the swings `j` with `stances[j + 1].start > start` and
    // `stances[j].end < end` can overlap the stride: the few around it,
    // found by binary search (the stances are sorted and disjoint), so a
    // day-long recording is not read once per stride.
    let first = stances
        .partition_point(|s| s.start <= start)
        .saturating_sub(1);
    let last = stances
        .partition_point(|s| s.end < end)
        .min(stances.len().saturating_sub(1));
    let gaps = (first..last)
        .filter(|&j| allowed(j))
        .map(|j| (j, stances[j].end as u64, stances[j + 1].start as u64));
    nearest_gap(gaps, start as u64, end as u64).map(|(j, d)| (j, d as usize))
}

/// Of the gaps between consecutive stances `(id, opening stance's end,
/// closing stance's start)`, the one that overlaps the stride `[start,
/// end)` and whose closing stance starts nearest `end` (its landing; the
/// first on a tie), with that distance in samples. (The stream takes the
/// swing that overlaps the stride most: it has no second pass that moves
/// a stride sharing its swing on, `assign_swings`, and with the nearest
/// rule alone PyShoe's worst |Δ| grew from 0.05 to 1.1 m.)
fn nearest_gap<T>(
    gaps: impl Iterator<Item = (T, u64, u64)>,
    start: u64,
    end: u64,
) -> Option<(T, u64)> {
    gaps.filter(|&(_, opens, closes)| closes.min(end) > opens.max(start))
        .map(|(id, _, closes)| (id, closes.abs_diff(end)))
        .min_by_key(|&(_, d)| d)
}

/// Whether a gap of `gap` samples between consecutive stances can be the
/// swing of a stride of `stride` samples: under 1.5 strides. A swing lasts
/// less than its stride; a gap that long has lost a stance in it (one too
/// short or too rotating to be found, as a heel-striking sprint's) and
/// would read two strides or more as one. The bound lies halfway between
/// the longest real swing (under one stride) and the shortest gap with a
/// stance lost in it (over two strides less their stances).
pub(crate) fn whole_swing(gap: u64, stride: u64) -> bool {
    2 * gap < 3 * stride
}

#[cfg(feature = "alloc")]
/// The swing of each stride ([`swing_stances`], as an index into
/// `stances`' consecutive pairs), moved on for a stride that shares its
/// swing with another although it lands after that swing's closing stance
/// is over (so the landing is not that swing's): it reads the best later
/// swing it overlaps before the next stride's, if there is one. An early toe-off and an early landing (a gait's first
/// short step) otherwise read the same two mid-stances as the stride
/// before, count that stride twice in the distance and leave the short
/// step unread. Strides whose landings do lie in or at the end of a
/// shared swing (extra landings inside a swing, as the seed method detects
/// at speed) keep sharing it. Strides in time order.
///
/// A gap between consecutive stances of 1.5 strides or more is no
/// stride's swing ([`whole_swing`]), and such a stride is read at its
/// landings. The stride is the longer
/// of the stride's own and the recording's typical stride, as extra
/// landings inside swings (the seed events at speed) make strides short:
/// the median time from one mid-stance to the next among those under four
/// median strides (a period that long spans a rest or lost stances), or
/// the median stride where there are none (no stance found in the run).
fn assign_swings(stances: &[Stance], segments: &[StrideSegment]) -> Vec<Option<usize>> {
    let median = |mut v: Vec<usize>| {
        v.sort_unstable();
        v.get(v.len() / 2).copied()
    };
    let stride = median(
        segments
            .iter()
            .map(|s| s.end.saturating_sub(s.start))
            .collect(),
    )
    .unwrap_or(0);
    let periods = stances
        .windows(2)
        .map(|w| w[1].instant.saturating_sub(w[0].instant))
        .filter(|&p| p < 4 * stride)
        .collect();
    let typical = median(periods).unwrap_or(stride);
    let whole = |j: usize, s: &StrideSegment| {
        let gap = stances[j + 1].start.saturating_sub(stances[j].end);
        whole_swing(gap as u64, s.end.saturating_sub(s.start).max(typical) as u64)
    };
    let mut best: Vec<Option<usize>> = segments
        .iter()
        .map(|s| nearest_swing(stances, s.start, s.end, |j| whole(j, s)).map(|(j, _)| j))
        .collect();
    for i in 0..segments.len() {
        let Some(j) = best[i] else { continue };
        // Picks follow the strides' time order, so a shared swing is a
        // neighbour's, and no stride picked a swing between this one's and
        // the next stride's.
        let next = best.get(i + 1).copied().flatten();
        let shared = (i > 0 && best[i - 1] == Some(j)) || next == Some(j);
        // Stances are `[start, end)`: a landing at `end` or later lands
        // after the closing stance is over.
        if !shared || segments[i].end < stances[j + 1].end {
            continue;
        }
        // A later swing before the next stride's. (Sharing the next
        // stride's swing instead, the one such a landing falls in, was
        // measured: the seed events' extra landings then cost the kalman
        // method 0.4 cm of jogging RMSE and 0.7 cm at 5 m/s.)
        let free = |c: usize| c > j && next.is_none_or(|n| c < n) && whole(c, &segments[i]);
        if let Some((c, _)) = nearest_swing(stances, segments[i].start, segments[i].end, free) {
            best[i] = Some(c);
        }
    }
    best
}

/// The samples one stride is read from.
#[derive(Debug, Clone, Copy)]
struct Span {
    /// The mid-stance instants around its swing (`a ≤ b`).
    a: usize,
    b: usize,
    /// Where the vertical accelerations are read.
    start: usize,
    toe_off: Option<usize>,
    /// First and last sample it needs.
    first: usize,
    last: usize,
}

#[cfg(feature = "alloc")]
/// A stride whose samples are still arriving.
#[derive(Debug, Clone)]
struct Pending {
    index: usize,
    span: Span,
    position_a: Vec3,
    position_b: Vec3,
    max_height_m: f64,
    /// Velocities over `[a, b]`.
    velocities: Vec<Vec3>,
    vertical_acc_at_start_m_s2: f64,
    vertical_acc_at_toe_off_m_s2: Option<f64>,
}

#[cfg(feature = "alloc")]
impl Pending {
    fn push(&mut self, k: usize, sample: &TrajectorySample) {
        let span = self.span;
        if k == span.start {
            self.vertical_acc_at_start_m_s2 = sample.linear_acc_m_s2.z();
        }
        if span.toe_off == Some(k) {
            self.vertical_acc_at_toe_off_m_s2 = Some(sample.linear_acc_m_s2.z());
        }
        if (span.a..=span.b).contains(&k) {
            if k == span.a {
                self.position_a = sample.position_m;
            }
            if k == span.b {
                self.position_b = sample.position_m;
            }
            self.velocities.push(sample.velocity_m_s);
            let height = sample.position_m.z() - self.position_a.z();
            self.max_height_m = self.max_height_m.max(height);
        }
    }

    /// Stride length is the horizontal displacement `‖(p_b − p_a)_xy‖`,
    /// vertical oscillation the highest point above `p_a`, the speed the
    /// mean forward velocity over `[a, b]`.
    fn finish(self) -> (StrideMotion, f64) {
        let d = self.position_b - self.position_a;
        let horizontal = Vec3::new(d.x(), d.y(), 0.0);
        let length = horizontal.norm();
        let forward = horizontal.normalized().unwrap_or(Vec3::Y);
        let mut m = StrideMotion {
            forward_displacement_m: length,
            horizontal_displacement_m: length,
            max_height_m: self.max_height_m,
            max_forward_velocity_m_s: f64::NEG_INFINITY,
            min_forward_velocity_m_s: f64::INFINITY,
            vertical_acc_at_start_m_s2: self.vertical_acc_at_start_m_s2,
            vertical_acc_at_toe_off_m_s2: self.vertical_acc_at_toe_off_m_s2,
            forward_speed_m_s: 0.0,
            vertical_displacement_m: d.z(),
        };
        let (max, min, integral) = forward_speeds(self.velocities.iter().map(|v| v.dot(forward)));
        m.max_forward_velocity_m_s = max;
        m.min_forward_velocity_m_s = min;
        // V_Tr (eq. 45) is the velocity at the stride's end, zero by
        // construction at a stance; the mean forward velocity between the
        // mid-stances (trapezoidal) is reported instead.
        let b_minus_a = self.span.b - self.span.a;
        m.forward_speed_m_s = if b_minus_a > 0 {
            integral / b_minus_a as f64
        } else {
            0.0
        };
        (m, length)
    }
}

#[cfg(feature = "alloc")]
/// Reads every stride off a trajectory handed over sample by sample
/// (module doc). Each stride lies between the mid-stance instants `a`, `b`
/// of the stances around its swing ([`swing_stances`]; the segment's own
/// ends if no stance brackets it).
#[derive(Debug, Clone, Default)]
pub struct StrideReadout {
    spans: Vec<Span>,
    /// Stride indices by their first sample.
    order: Vec<usize>,
    next: usize,
    active: Vec<Pending>,
    motions: Vec<(StrideMotion, f64)>,
    /// Heading of each stride's horizontal displacement, rad from +X
    /// counter-clockwise; `None` under [`MIN_HEADING_LENGTH_M`] or unread.
    headings_rad: Vec<Option<f64>>,
}

/// Strides shorter than this have no heading (turning on the spot), m.
pub const MIN_HEADING_LENGTH_M: f64 = 0.1;

#[cfg(feature = "alloc")]
impl StrideReadout {
    #[cfg(feature = "alloc")]
    /// The strides `segments` of a recording of `n` samples with `stances`.
    pub fn new(segments: &[StrideSegment], stances: &[Stance], n: usize) -> Self {
        let motions = alloc::vec![(StrideMotion::default(), 0.0); segments.len()];
        let headings_rad = alloc::vec![None; segments.len()];
        let Some(last) = n.checked_sub(1) else {
            // No samples: every stride stays empty.
            return StrideReadout {
                motions,
                headings_rad,
                ..StrideReadout::default()
            };
        };
        let swings = assign_swings(stances, segments);
        let spans: Vec<Span> = segments
            .iter()
            .zip(&swings)
            .map(|(segment, swing)| {
                let (a, b) = swing
                    .map(|j| (stances[j].instant, stances[j + 1].instant))
                    .unwrap_or((segment.start.min(last), segment.end.min(last)));
                let b = b.max(a);
                let start = segment.start.min(last);
                let toe_off = segment.toe_off.map(|t| t.min(last));
                let ends = [Some(a), Some(start), toe_off];
                Span {
                    a,
                    b,
                    start,
                    toe_off,
                    first: ends.iter().flatten().copied().min().unwrap_or(a),
                    last: b.max(start).max(toe_off.unwrap_or(0)),
                }
            })
            .collect();
        let mut order: Vec<usize> = (0..spans.len()).collect();
        order.sort_by_key(|&i| spans[i].first);
        StrideReadout {
            spans,
            order,
            next: 0,
            active: Vec::new(),
            motions,
            headings_rad,
        }
    }

    #[cfg(feature = "alloc")]
    /// The next sample `k` (every sample, in time order).
    pub fn push(&mut self, k: usize, sample: &TrajectorySample) {
        while let Some(&i) = self.order.get(self.next) {
            let span = self.spans[i];
            if span.first > k {
                break;
            }
            self.next += 1;
            self.active.push(Pending {
                index: i,
                span,
                position_a: sample.position_m,
                position_b: sample.position_m,
                max_height_m: 0.0,
                velocities: Vec::with_capacity(span.b - span.a + 1),
                vertical_acc_at_start_m_s2: 0.0,
                vertical_acc_at_toe_off_m_s2: None,
            });
        }
        let mut j = 0;
        while j < self.active.len() {
            self.active[j].push(k, sample);
            if self.active[j].span.last <= k {
                let done = self.active.swap_remove(j);
                let index = done.index;
                let d = done.position_b - done.position_a;
                self.headings_rad[index] = (libm::hypot(d.x(), d.y()) >= MIN_HEADING_LENGTH_M)
                    .then(|| libm::atan2(d.y(), d.x()));
                self.motions[index] = done.finish();
            } else {
                j += 1;
            }
        }
    }

    #[cfg(feature = "alloc")]
    /// The motion and stride length of every segment, in order (a stride
    /// whose samples did not all arrive stays at its default).
    pub fn finish(self) -> Vec<(StrideMotion, f64)> {
        self.motions
    }

    #[cfg(feature = "alloc")]
    /// The heading of each stride's displacement (see the field), in
    /// segment order; call before [`finish`](Self::finish).
    pub fn headings_rad(&self) -> Vec<Option<f64>> {
        self.headings_rad.clone()
    }

    #[cfg(feature = "alloc")]
    /// The mid-stance instants `(a, b)` each stride is read between, in
    /// segment order (the segment's own ends when no stance brackets it).
    pub fn mid_stances(&self) -> Vec<(usize, usize)> {
        self.spans.iter().map(|s| (s.a, s.b)).collect()
    }

    /// The samples `[first, last]` stride `i` is read from.
    fn samples_of(&self, i: usize) -> Option<(usize, usize)> {
        self.spans.get(i).map(|s| (s.first, s.last))
    }
}

#[cfg(feature = "alloc")]
/// One stride read off a collected trajectory ([`StrideReadout`]). Returns
/// the motion and the stride length.
pub fn stride_motion(traj: &FootTrajectory, segment: &StrideSegment) -> (StrideMotion, f64) {
    let n = traj.position_m.len();
    let mut readout = StrideReadout::new(core::slice::from_ref(segment), &traj.stances, n);
    if let Some((first, last)) = readout.samples_of(0) {
        for k in first..=last {
            if let Some(sample) = traj.sample(k) {
                readout.push(k, &sample);
            }
        }
    }
    readout.finish().pop().unwrap_or_default()
}

/// One sample of a strapdown swing as [`read_swing`] reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingSample {
    /// Strapdown velocity in G, m/s.
    pub v_m_s: [f32; 3],
    /// Velocity-error variance accumulated since the last zero-velocity
    /// instant, m²/s² (where the de-drift puts the error).
    pub var_m2_s2: f32,
    /// The angular rate's horizontal part in G, rad/s (the pivot roll,
    /// [`pivot_velocity_xy`]).
    pub rate_g_rad_s: [f32; 2],
}

/// Where [`read_swing`] reads a swing's samples: one by index (`None`
/// where it no longer holds it), or a run of them in order. A closure
/// `Fn(u64) -> Option<SwingSample>` is one (its runs read index by
/// index); the streaming driver's history reads its runs slot after slot
/// (`stream::slot::Swings`), without an index's range check and ring
/// arithmetic per sample.
pub trait SwingStore {
    fn sample(&self, k: u64) -> Option<SwingSample>;
    /// `f` on the samples `first..=last` in order while it gives `Some`:
    /// `None` if it gave `None`, or where the store does not hold them all
    /// (a store may then call `f` on none of them).
    #[inline(always)]
    fn run(&self, first: u64, last: u64, mut f: impl FnMut(u64, SwingSample) -> Option<()>) -> Option<()> {
        for k in first..=last {
            f(k, self.sample(k)?)?;
        }
        Some(())
    }
}

impl<F: Fn(u64) -> Option<SwingSample>> SwingStore for F {
    #[inline(always)]
    fn sample(&self, k: u64) -> Option<SwingSample> {
        self(k)
    }
}

/// What a swing's tilt error is known to be, for where [`read_swing`]
/// puts the horizontal velocity error it finds: the attitude error δθ
/// leaks gravity, `δv' = −[g ẑ]× δθ` (`strides::eskf`), a ramp across the
/// swing; δθ starts with standard deviation σ₀ at the first pin and walks
/// with the gyroscope's error density σ_ω (the batch's `KalmanSettings`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltPrior {
    /// `g² σ₀²`, m²/s⁴.
    pub g2_var0: f32,
    /// `g² σ_ω²`, m²/s⁵.
    pub g2_rate: f32,
    /// `g² σ_b²`, m²/s⁶: a gyroscope bias error σ_b (rad/s) turns the
    /// tilt at a steady rate.
    pub g2_bias: f32,
}

impl TiltPrior {
    /// No tilt error: the error is the accelerometer's random walk alone.
    pub const NONE: TiltPrior = TiltPrior {
        g2_var0: 0.0,
        g2_rate: 0.0,
        g2_bias: 0.0,
    };

    /// The tilt `σ0_rad` at the swing's start walking at `rate_rad_s`
    /// rad/√s and turning at a bias error `bias_rad_s`.
    pub fn new(sigma0_rad: f32, rate_rad_s: f32, bias_rad_s: f32) -> Self {
        let g2 = (crate::sensor::STANDARD_GRAVITY_M_S2 * crate::sensor::STANDARD_GRAVITY_M_S2) as f32;
        TiltPrior {
            g2_var0: g2 * sigma0_rad * sigma0_rad,
            g2_rate: g2 * rate_rad_s * rate_rad_s,
            g2_bias: g2 * bias_rad_s * bias_rad_s,
        }
    }

    /// [`ramp_cov`](Self::ramp_cov)`(t, T)` as `t (c₁ + t (c₂ + t c₃))`:
    /// the coefficients for a swing of `T` s (one product per term where a
    /// swing is read).
    pub fn ramp_polynomial(&self, big_t: f32) -> [f32; 3] {
        [
            self.g2_var0 * big_t,
            self.g2_rate * big_t / 2.0 + self.g2_bias * big_t * big_t / 4.0,
            -self.g2_rate / 6.0,
        ]
    }

    /// The covariance, per horizontal axis, of the tilt's velocity error
    /// `t ≤ T` s and `T` s after the swing's start, m²/s²:
    /// `g² (σ₀² t T + σ_ω² (t² T / 2 − t³ / 6) + σ_b² t² T² / 4)` (the
    /// integrals of a constant, a random-walk and a steadily turning δθ).
    pub fn ramp_cov(&self, t: f32, big_t: f32) -> f32 {
        self.g2_var0 * t * big_t
            + self.g2_rate * t * t * (big_t / 2.0 - t / 6.0)
            + self.g2_bias * t * t * big_t * big_t / 4.0
    }
}

/// The samples a swing read between the instants `a ≤ b` pins its
/// strapdown velocity at, within `[a, b]`: the last of the stance before
/// the swing and the first of the stance after it ([`read_swing`]);
/// outside them the foot stands and only rolls.
pub(crate) fn clamped_pins(a: u64, b: u64, pins: (u64, u64)) -> (u64, u64) {
    let pa = pins.0.clamp(a, b);
    (pa, pins.1.clamp(pa, b))
}

fn sample_var(store: &impl SwingStore, k: u64) -> f32 {
    store.sample(k).map_or(0.0, |x| x.var_m2_s2)
}

/// The variance of the velocity error found at the closing pin b′ (pins
/// clamped): the accelerometer's random walk accumulated from a′ (every
/// axis), and the gravity a tilt error leaks over the swing ([`TiltPrior`],
/// horizontally), m²/s².
pub(crate) fn pinned_var(
    store: &impl SwingStore,
    (pa, pb): (u64, u64),
    dt: f32,
    tilt: &TiltPrior,
) -> (f32, f32) {
    let big_t = pb.saturating_sub(pa) as u32 as f32 * dt;
    (sample_var(store, pb) - sample_var(store, pa), tilt.ramp_cov(big_t, big_t))
}

/// The horizontal error variance `D` that [`read_swing`] between the
/// instants `a ≤ b` shares the residual at the pins by, m²/s²: the random
/// walk's and the tilt's (`pinned_var`, the pins clamped as the readout
/// clamps them).
pub fn horizontal_var(
    store: impl SwingStore,
    a: u64,
    b: u64,
    pins: (u64, u64),
    dt: f32,
    tilt: &TiltPrior,
) -> f32 {
    let (walk, tilt_var) = pinned_var(&store, clamped_pins(a, b, pins), dt, tilt);
    walk + tilt_var
}

/// `f(k, sample, in_swing)` on the samples `first..=b` in order, in the
/// parts the pins `(a′, b′)` cut them into: the stance before the swing
/// (`k ≤ a′`), the swing (`a′ < k < b′`, `in_swing`) and the stance after
/// it (`k ≥ b′`), each part one run of the store, so that the case is
/// decided once a part, not once a sample. `None` as [`SwingStore::run`].
#[inline(always)]
fn by_part(
    store: &impl SwingStore,
    first: u64,
    (pa, pb): (u64, u64),
    b: u64,
    mut f: impl FnMut(u64, SwingSample, bool),
) -> Option<()> {
    store.run(first, pa, |k, x| {
        f(k, x, false);
        Some(())
    })?;
    if pa + 1 < pb {
        store.run(pa + 1, pb - 1, |k, x| {
            f(k, x, true);
            Some(())
        })?;
    }
    store.run(pb.max(pa + 1).max(first), b, |k, x| {
        f(k, x, false);
        Some(())
    })
}

/// One stride of a strapdown integration read between the mid-stance
/// instants `a ≤ b` of a bounded store (the streaming driver's history,
/// [`SwingStore`]): its velocities
/// de-drifted between the pins, `v_c(k) = v(k) − v(a′) − s(k)·(v(b′) −
/// v(a′))` with `s` the share of the error variance accumulated by k
/// (Foxlin 2005), positions their trapezoid, and the stride read as
/// [`StrideReadout`] reads one: length `‖(p_b − p_a)_xy‖`, height the
/// highest point above `p_a`, speeds along the stride's horizontal
/// direction; and its heading (rad from +X counter-clockwise; NaN under
/// [`MIN_HEADING_LENGTH_M`]). `None` unless the store holds every sample
/// of `[a, b]` (a history no longer holds `a` once the swing is old; it
/// holds up to its newest sample, which `b`, a stance's instant or the
/// stride's end read there, never passes).
///
/// `pins` are where the strapdown velocity is pinned: the instants
/// themselves, or for a stance that is a run of still samples its sample
/// next to the swing (the last before it, the first after it). A still
/// foot has zero velocity at every still sample — the batch's stance
/// update pins each of them with σ_v = 1 cm/s — so the velocity over the
/// still samples between an instant and its pin is the pivot roll alone,
/// and the strapdown's drift is removed across the swing only. A stance
/// found by the least-rotating rule (running: the foot rolls, σ_v = lever
/// × ω in the batch, a soft pin) is pinned at its instant. Measured on the
/// shared data against pinning at both instants (`stream_agreement`):
/// |Δ length| to the batch median 1.7 → 1.1 cm, p95 10.2 → 7.6 cm on the
/// PyShoe gait trials (2017-11-22, walking: p95 7.1 → 3.2 cm), 1.3 → 0.7 cm
/// p95 on the simulator, gaitmap 1.6 → 2.0 cm p95; against VICON the
/// stream's RMSE 7.3 → 7.0 cm, no recording day worse by more than 0.1 cm
/// of bias (docs/streaming.md).
///
/// `pivot_height_m` h: the velocity at the pins and over the stances is
/// the sensor's roll about its ground pivot rather than zero, as the
/// batch's stance update expects ([`KalmanSettings::pivot_height_m`]):
/// `ω_G × (0, 0, h)` from the rate in G ([`pivot_velocity_xy`], the
/// batch's own rule), a horizontal vector added to the displacement.
/// Across the swing it is shared between the pins' values as the drift
/// is (`e_a + share(k) (e_b − e_a)`), which is what pinning the velocity
/// to it instead of zero gives under the de-drift. Measured against the
/// sagittal rate of the sensor frame, `−h ω_x` along the stride (before,
/// `tests/stream_agreement.rs`): the batch's smoothed velocity at the pins
/// follows its G-frame pivot (correlation 0.77–0.86 per PyShoe day), not
/// `−h ω_x` (0.26 on 2017-11-22); PyShoe |Δ length| to the batch median
/// 0.96 → 0.68 cm, p95 5.19 → 4.58 cm (docs/streaming.md).
///
/// [`KalmanSettings::pivot_height_m`]: crate::strides::eskf::KalmanSettings::pivot_height_m
// Out of line: written when the stream read a swing two ways (640 B of
// flash for the inlined copies then); it has one caller now and the
// attribute stays only until a flash measurement says whether inlining
// that one call costs or saves.
#[inline(never)]
pub fn read_swing(
    store: impl SwingStore,
    a: u64,
    b: u64,
    pins: (u64, u64),
    dt: f32,
    pivot_height_m: f32,
    tilt: TiltPrior,
) -> Option<(StrideMotion, f64, f32)> {
    if b < a {
        return None;
    }
    let (pa, pb) = clamped_pins(a, b, pins);
    let v = |k: u64| store.sample(k).map(|x| x.v_m_s);
    let va = v(pa)?;
    let vb = v(pb)?;
    let first = store.sample(a)?;
    let var_a = sample_var(&store, pa);
    let span = (pb - pa) as u32 as f32;
    let drift = sub(vb, va);
    // Where the velocity error was made: its covariance with the error
    // found at the pin b′ over that error's variance (the RTS smoother's
    // answer for an error known at both pins, zero at a′; `pinned_var`).
    // Linear in time if there is none.
    let (total, tilt_total) = pinned_var(&store, (pa, pb), dt, &tilt);
    let big_t = span * dt;
    let [c1, c2, c3] = tilt.ramp_polynomial(big_t);
    // Reciprocals once: the shares are read twice per sample.
    let inv_span = 1.0 / span;
    let inv_v = if total > 0.0 { 1.0 / total } else { 0.0 };
    let inv_h = if total + tilt_total > 0.0 {
        1.0 / (total + tilt_total)
    } else {
        0.0
    };
    let share = |k: u64, var_k: f32| -> (f32, f32) {
        let q = var_k - var_a;
        let n = (k - pa) as u32 as f32;
        let linear = n * inv_span;
        let v = if inv_v > 0.0 {
            (q * inv_v).clamp(0.0, 1.0)
        } else {
            linear
        };
        let t = n * dt;
        let h = if inv_h > 0.0 {
            ((q + t * (c1 + t * (c2 + t * c3))) * inv_h).clamp(0.0, 1.0)
        } else {
            linear
        };
        (h, v)
    };
    // The pivot velocity (horizontal, in G): in the stances the sensor's
    // roll about its ground pivot at each sample, across the swing the two
    // pins' values shared as the drift is.
    let roll = |x: &SwingSample| pivot_velocity_xy(x.rate_g_rad_s, pivot_height_m);
    let e_a = store.sample(pa).map_or([0.0; 2], |x| roll(&x));
    let e_b = store.sample(pb).map_or([0.0; 2], |x| roll(&x));
    let e_ab = [e_b[0] - e_a[0], e_b[1] - e_a[1]];
    // Sample k's de-drifted strapdown velocity and forward pivot speed
    // (one share each): in the stances (k ≤ a′ or k ≥ b′, `in_swing`
    // false, [`by_part`]) no strapdown velocity.
    let at = |k: u64, x: &SwingSample, in_swing: bool| -> (V3, [f32; 2]) {
        if !in_swing {
            return ([0.0; 3], roll(x));
        }
        let (h, v) = share(k, x.var_m2_s2);
        let removed = [drift[0] * h, drift[1] * h, drift[2] * v];
        (sub(sub(x.v_m_s, va), removed), [e_a[0] + h * e_ab[0], e_a[1] + h * e_ab[1]])
    };
    // Pass 1: positions (trapezoid) and the trapezoid of the pivot speed.
    let mut p = [0.0f32; 3];
    let mut max_z = 0.0f32;
    // a ≤ a′: a stance sample.
    let (mut prev, mut prev_pivot) = at(a, &first, false);
    let mut pivot_sum = [0.0f32; 2];
    by_part(&store, a + 1, (pa, pb), b, |k, x, in_swing| {
        let (c, e) = at(k, &x, in_swing);
        p = add(p, scale(add(c, prev), 0.5 * dt));
        pivot_sum = [pivot_sum[0] + 0.5 * (e[0] + prev_pivot[0]), pivot_sum[1] + 0.5 * (e[1] + prev_pivot[1])];
        // `f32::max` without its `fmaxf` call (no VMAXNM on a Cortex-M4F):
        // the same value, as `max_z` is never NaN.
        if max_z < p[2] {
            max_z = p[2];
        }
        prev = c;
        prev_pivot = e;
    })?;
    // The displacement with the pivot's: the batch's velocity is the
    // pivot's at its stance samples, a vector in G.
    let horizontal = [p[0] + dt * pivot_sum[0], p[1] + dt * pivot_sum[1], 0.0];
    let length = norm(horizontal);
    let forward = if length > 0.0 {
        scale(horizontal, 1.0 / length)
    } else {
        [0.0, 1.0, 0.0]
    };
    // Pass 2: forward speeds (every sample of [a, b] is held: pass 1 read
    // them).
    let mut speeds = ForwardSpeeds::new();
    by_part(&store, a, (pa, pb), b, |k, x, in_swing| {
        let (c, e) = at(k, &x, in_swing);
        speeds.push(dot(c, forward) + e[0] * forward[0] + e[1] * forward[1]);
    })?;
    let (vmax, vmin, integral) = speeds.finish();
    let whole = (b - a) as f32;
    let motion = StrideMotion {
        forward_displacement_m: f64::from(length),
        horizontal_displacement_m: f64::from(length),
        max_height_m: f64::from(max_z),
        forward_speed_m_s: if b > a {
            f64::from(integral / whole)
        } else {
            0.0
        },
        max_forward_velocity_m_s: f64::from(vmax),
        min_forward_velocity_m_s: f64::from(vmin),
        vertical_acc_at_start_m_s2: 0.0,
        vertical_acc_at_toe_off_m_s2: None,
        vertical_displacement_m: f64::from(p[2]),
    };
    // The heading of the displacement, the pivot's with it.
    let heading_rad = if f64::from(length) >= MIN_HEADING_LENGTH_M {
        libm::atan2f(horizontal[1], horizontal[0])
    } else {
        f32::NAN
    };
    Some((motion, f64::from(length), heading_rad))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stance(start: usize, end: usize) -> Stance {
        Stance {
            start,
            end,
            instant: (start + end) / 2,
        }
    }

    #[test]
    fn the_swing_inside_the_stride_picks_its_stances() {
        let stances = [stance(0, 50), stance(150, 200), stance(300, 350)];
        // Landings on time, late (past mid-stance), and early.
        for (start, end) in [(150, 300), (190, 340), (140, 290)] {
            let (a, b) = swing_stances(&stances, start, end).unwrap();
            assert_eq!((a.start, b.start), (150, 300), "{start}..{end}");
        }
        assert!(swing_stances(&stances[..1], 0, 100).is_none());
        // A stride over two swings, the first longer (a shuffle whose
        // landing was dropped): the swing landing at its end.
        let stances = [stance(0, 50), stance(400, 450), stance(600, 700)];
        let (a, b) = swing_stances(&stances, 20, 580).unwrap();
        assert_eq!((a.start, b.start), (400, 600));
    }

    #[test]
    fn the_narrowed_swing_search_finds_what_a_scan_of_every_swing_finds() {
        // Seeded xorshift: random sorted disjoint stances, random strides.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = |m: u64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % m) as usize
        };
        for _ in 0..200 {
            let mut stances = Vec::new();
            let mut t = next(20);
            for _ in 0..next(8) {
                let start = t + 1 + next(60);
                let end = start + 1 + next(60);
                stances.push(stance(start, end));
                t = end;
            }
            for _ in 0..20 {
                let start = next(t as u64 + 50);
                let end = start + 1 + next(200);
                let scan = stances
                    .windows(2)
                    .enumerate()
                    .filter(|&(_, w)| w[1].start.min(end) > w[0].end.max(start))
                    .map(|(j, w)| (j, w[1].start.abs_diff(end)))
                    .min_by_key(|&(_, d)| d);
                assert_eq!(
                    nearest_swing(&stances, start, end, |_| true),
                    scan,
                    "{stances:?} {start}..{end}"
                );
            }
        }
    }

    #[test]
    fn a_gap_that_lost_its_stances_is_no_strides_swing() {
        // Strides of 250 samples (stances every 250 where they are found);
        // the stances of the strides 500..750 and 750..1000 were not found,
        // so the gap 360..990 spans three strides.
        let stances = [
            stance(0, 110),
            stance(240, 260),
            stance(340, 360),
            stance(990, 1010),
            stance(1240, 1260),
        ];
        let seg = |start, end| StrideSegment {
            start,
            end,
            toe_off: None,
            left_contact: None,
        };
        let segments = [seg(230, 480), seg(480, 730), seg(730, 980), seg(980, 1230)];
        let spans = StrideReadout::new(&segments, &stances, 1300).mid_stances();
        // The strides around the lost stances are read at their landings;
        // the others between their mid-stances.
        assert_eq!(spans, [(250, 350), (480, 730), (730, 980), (1000, 1250)]);
        // A long swing (370 samples: 1.48 strides) is still one.
        let stances = [stance(240, 260), stance(340, 360), stance(730, 760)];
        let spans = StrideReadout::new(&segments[..2], &stances, 1300).mid_stances();
        assert_eq!(spans[1], (350, 745));
    }

    #[test]
    fn a_stride_landing_past_its_shared_swing_reads_the_next_unread_one() {
        let stances = [stance(0, 50), stance(150, 200), stance(300, 350)];
        let seg = |start, end| StrideSegment {
            start,
            end,
            toe_off: None,
            left_contact: None,
        };
        // The second stride's toe-off and landing both came early: alone,
        // it would pick the first swing too (its landing 70 samples from
        // that swing's closing stance, 80 from the next one's).
        let segments = [seg(100, 140), seg(140, 220)];
        assert_eq!(
            swing_stances(&stances, 140, 220).map(|(a, _)| a.start),
            Some(0)
        );
        let spans = StrideReadout::new(&segments, &stances, 400).mid_stances();
        assert_eq!(spans, [(25, 175), (175, 325)]);
        // An extra landing inside a swing: both strides land in or at the
        // end of it, so they keep sharing it.
        let stances = [
            stance(0, 50),
            stance(150, 200),
            stance(300, 350),
            stance(450, 500),
        ];
        let segments = [seg(40, 140), seg(140, 240), seg(240, 290), seg(290, 440)];
        let spans = StrideReadout::new(&segments, &stances, 600).mid_stances();
        assert_eq!(spans, [(25, 175), (175, 325), (175, 325), (325, 475)]);
        // A stride landing after the shared swing's closing stance, with
        // the next swing read by the next stride: nowhere to go, it shares.
        let segments = [seg(100, 140), seg(140, 220), seg(220, 300)];
        let spans = StrideReadout::new(&segments, &stances, 600).mid_stances();
        assert_eq!(spans, [(25, 175), (25, 175), (175, 325)]);
        // The closing stance is [150, 200): a landing at 199 is inside it
        // and keeps the shared swing; one at 201 is in the next swing.
        for (end, second) in [(199, (25, 175)), (201, (175, 325))] {
            let segments = [seg(100, 140), seg(140, end)];
            let spans = StrideReadout::new(&segments, &stances, 600).mid_stances();
            assert_eq!(spans, [(25, 175), second], "landing at {end}");
        }
    }

    /// A foot moving along +Y at 2 m/s (1 cm per sample), rising as
    /// `z = k mod 100` mm, with linear acceleration `z = k` m/s².
    fn moving_foot(n: usize, stances: Vec<Stance>) -> FootTrajectory {
        let k = |i: usize| i as f64;
        FootTrajectory {
            orientation: alloc::vec![crate::math::Quat::IDENTITY; n],
            linear_acc_m_s2: (0..n).map(|i| Vec3::new(0.0, 0.0, k(i))).collect(),
            velocity_m_s: alloc::vec![Vec3::new(0.0, 2.0, 0.0); n],
            position_m: (0..n)
                .map(|i| Vec3::new(0.0, 0.01 * k(i), 0.001 * (i % 100) as f64))
                .collect(),
            stances,
            zero_velocity: alloc::vec![false; n],
        }
    }

    #[test]
    fn a_stride_reads_its_hand_computed_motion() {
        let traj = moving_foot(400, alloc::vec![stance(0, 50), stance(150, 200)]);
        let seg = StrideSegment {
            start: 140,
            end: 290,
            toe_off: Some(250),
            left_contact: None,
        };
        // Mid-stances 25 and 175: 150 samples of 1 cm; z rises from 25 mm
        // to 99 mm at sample 99.
        let (m, length) = stride_motion(&traj, &seg);
        assert!((length - 1.5).abs() < 1e-12, "{length}");
        assert!((m.max_height_m - 0.074).abs() < 1e-12, "{}", m.max_height_m);
        assert!((m.forward_speed_m_s - 2.0).abs() < 1e-12);
        assert_eq!(m.max_forward_velocity_m_s, m.min_forward_velocity_m_s);
        assert_eq!(m.vertical_acc_at_start_m_s2, 140.0);
        assert_eq!(m.vertical_acc_at_toe_off_m_s2, Some(250.0));
    }

    #[test]
    fn all_strides_in_one_pass_read_as_each_on_its_own() {
        // Overlapping segments, a landing past the mid-stance, one without
        // stances around it (read between its own ends) and one past the
        // end (clamped).
        let n = 1000;
        let stances = alloc::vec![
            stance(0, 50),
            stance(150, 200),
            stance(300, 350),
            stance(450, 500)
        ];
        let traj = moving_foot(n, stances.clone());
        let seg = |start, end, toe_off| StrideSegment {
            start,
            end,
            toe_off,
            left_contact: None,
        };
        let segments = [
            seg(40, 190, Some(100)),
            seg(190, 340, None),
            seg(100, 460, Some(420)),
            seg(600, 800, Some(700)),
            seg(900, 1200, Some(1100)),
        ];
        let mut readout = StrideReadout::new(&segments, &stances, n);
        for k in 0..n {
            readout.push(k, &traj.sample(k).unwrap());
        }
        let all = readout.finish();
        assert_eq!(all.len(), segments.len());
        for (got, s) in all.iter().zip(&segments) {
            assert_eq!(*got, stride_motion(&traj, s), "{s:?}");
        }
        // The stance-less stride spans its own ends: 200 samples of 1 cm.
        assert!((all[3].1 - 2.0).abs() < 1e-12, "{}", all[3].1);
    }
}
