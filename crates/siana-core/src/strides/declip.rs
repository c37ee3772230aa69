//! Restoring the gyroscope's clipped peaks before strapdown integration,
//! by their shape. Off by default: the shape does not
//! transfer to harder clipping (up to +33 % distance with the PyShoe
//! gyroscope clipped at ±5.2 rad/s), and the trajectory restores clipped
//! readings by physics instead ([`crate::strides::clipping`], which uses
//! this module's plateau detection to find them in the data).
//!
//! A running foot pitches at up to 10–20 rad/s in swing, past the ±500 °/s
//! (8.7 rad/s) full scale of many MEMS gyroscopes. A clipped peak loses
//! rotation (3 rad/s for 20 ms is 3.4° of pitch), which tilts the gravity
//! the trajectory removes for the rest of the swing. The PyShoe recordings
//! show it: the pitch rate sits flat at ≈ 9 rad/s for 3–9 samples twice a
//! stride, and jogging strides with ≥ 6 such samples have a median stride
//! length error of 3.4 cm against 1.9 cm for the others. On the simulator
//! (the same 5 m/s run through a ±450 °/s and a ±2000 °/s gyroscope,
//! `siana-lab/tests/sim_declip.rs`) clipping lengthens the mean stride by
//! 0.9 cm; restored, it is within 0.1 cm of the unclipped sensor's.
//!
//! A sample is clipped when it belongs to a plateau at the signal's extreme:
//! a run of ≥ 2 samples within [`DeclipSettings::band`] of the largest
//! value of that sign in the recording, entered and left by steps at least
//! [`DeclipSettings::edge_ratio`] times steeper than it varies inside (a
//! clipped axis is flat up to the cross-axis terms of the sensor's own
//! calibration; a real peak rounds off as steeply as it rises). Its samples
//! are replaced by the larger of themselves and a least-squares parabola
//! through the [`DeclipSettings::context`] samples either side, when that
//! parabola is concave and rises above the run by more than half the band: the
//! peak's rounded top, as a smooth swing rate has. (An unclipped peak's
//! top lies on that parabola, and enters its band only a few times steeper
//! than it varies inside, ≈ 4× for a parabola, so the rise is the test that
//! tells them apart. No crate restores clipped samples this way; it is a
//! dozen lines.)

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::error::CoreError;
use crate::math::Vec3;
#[cfg(feature = "alloc")]
use crate::sensor::ImuSeries;

/// Settings of the clipped-peak restoration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeclipSettings {
    /// Restore clipped gyroscope peaks at all.
    pub enabled: bool,
    /// Extremes below this are not looked at, rad/s (230 °/s): a foot's
    /// swing peaks pass it even when walking slowly, and a gyroscope with a
    /// smaller full scale (±125 °/s parts exist) is not one for a foot.
    pub min_full_scale_rad_s: f64,
    /// A plateau lies within this fraction of the extreme (dimensionless).
    pub band: f64,
    /// Entry and exit steps over the plateau's mean step, at least. A
    /// parabolic top gives ≈ 4 and a lopsided real peak (slow rise, sharp
    /// fall) a little less, a clipped axis 30–100 on PyShoe and ∞ for an
    /// exact clamp: 10 leaves a factor 2.5 over the parabola.
    pub edge_ratio: f64,
    /// Samples either side the parabola is fitted to.
    pub context: usize,
}

impl Default for DeclipSettings {
    fn default() -> Self {
        DeclipSettings {
            enabled: true,
            min_full_scale_rad_s: 4.0,
            band: 0.05,
            edge_ratio: 10.0,
            context: 3,
        }
    }
}

impl DeclipSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        CoreError::require_positive(&[
            ("declip.min_full_scale_rad_s", self.min_full_scale_rad_s),
            ("declip.edge_ratio", self.edge_ratio),
        ])?;
        if !(self.band.is_finite() && self.band > 0.0 && self.band < 0.5) {
            return Err(CoreError::setting("declip.band", "must be in (0, 0.5)"));
        }
        if self.context < 2 {
            return Err(CoreError::setting("declip.context", "must be at least 2"));
        }
        Ok(())
    }
}

/// Least-squares parabola `y = a + b t + c t²` through `(t, y)` points
/// (normal equations, 3×3 by Cramer's rule); `None` if degenerate.
fn parabola(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let mut s = [0.0f64; 5];
    let mut r = [0.0f64; 3];
    for &(t, y) in points {
        let mut p = 1.0;
        for (k, sk) in s.iter_mut().enumerate() {
            *sk += p;
            if k < 3 {
                r[k] += p * y;
            }
            p *= t;
        }
    }
    let m = [[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]];
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    if d.is_nan() || d.abs() <= 1e-12 {
        return None;
    }
    let solve = |col: usize| {
        let mut mc = m;
        for (row, &rv) in mc.iter_mut().zip(&r) {
            row[col] = rv;
        }
        det(&mc) / d
    };
    Some((solve(0), solve(1), solve(2)))
}

/// A signal [`declip`] can read and write in place: a slice of numbers,
/// or one axis of a slice of vectors.
pub(crate) trait Signal: Samples {
    fn set(&mut self, k: usize, v: f64);
}

/// A signal [`plateaus`] can read: its length and samples.
pub(crate) trait Samples {
    fn len(&self) -> usize;
    fn at(&self, k: usize) -> f64;
}

impl Samples for [f64] {
    fn len(&self) -> usize {
        <[f64]>::len(self)
    }
    fn at(&self, k: usize) -> f64 {
        self[k]
    }
}

impl Signal for [f64] {
    fn set(&mut self, k: usize, v: f64) {
        self[k] = v;
    }
}

/// One axis of a series of vectors.
pub(crate) struct Axis<'a>(pub(crate) &'a mut [Vec3], pub(crate) usize);

impl Samples for Axis<'_> {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn at(&self, k: usize) -> f64 {
        self.0[k].0[self.1]
    }
}

/// One axis of a series of vectors, read only.
pub(crate) struct AxisView<'a>(pub(crate) &'a [Vec3], pub(crate) usize);

impl Samples for AxisView<'_> {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn at(&self, k: usize) -> f64 {
        self.0[k].0[self.1]
    }
}

impl Signal for Axis<'_> {
    fn set(&mut self, k: usize, v: f64) {
        self.0[k].0[self.1] = v;
    }
}

#[cfg(feature = "alloc")]
/// Restores the clipped peaks of one signal in place (see the module);
/// returns how many samples it raised.
pub fn declip(x: &mut [f64], settings: &DeclipSettings) -> usize {
    declip_signal(x, settings)
}

#[cfg(feature = "alloc")]
/// [`declip`] on each axis of a series of angular rates (in the sensor's
/// own axes, up to sign and a near-identity calibration: a clipped sensor
/// axis is one of them); returns how many samples it raised.
pub fn declip_axes(gyr_rad_s: &mut [Vec3], settings: &DeclipSettings) -> usize {
    if !settings.enabled {
        return 0;
    }
    (0..3)
        .map(|axis| declip_signal(&mut Axis(gyr_rad_s, axis), settings))
        .sum()
}

#[cfg(feature = "alloc")]
/// What [`declip_axes`] would write into a copy of `raw` less `bias`
/// (axis `i` of sample `k` read as `raw[k][i] − bias[i]`), without the
/// copy: per axis, the restored samples and their values, by the same rule
/// on the same values (a test). The gait fit reads the gyro less its bias
/// this way (issue 21: no whole-recording copy).
///
/// Two passes over the three axes together, where a copy of each axis and
/// its own two passes read them nine times (issue 21): each axis's
/// extremes from `raw`'s (`v − b` rounds monotonically in `v`, so the
/// largest shifted value is the largest value shifted, and the least
/// likewise; a zero extreme's sign, which `max` may pick either way, is
/// never looked at: it is under any full scale), then the samples the
/// plateau scan would not pass over at once ([`scan_levels`]). The scan,
/// its plateaus and their restoration are then [`declip_signal`]'s own, on
/// those samples, reading each axis through the restorations so far
/// ([`Overlay`]).
pub(crate) fn declip_overlay(
    raw: &[Vec3],
    bias: Vec3,
    settings: &DeclipSettings,
) -> [alloc::collections::BTreeMap<usize, f64>; 3] {
    let mut out: [alloc::collections::BTreeMap<usize, f64>; 3] = Default::default();
    if !settings.enabled {
        return out;
    }
    // Each axis's largest and smallest value (`larger`, `smaller`).
    let (hi, lo) = raw.iter().fold(
        ([f64::NEG_INFINITY; 3], [f64::INFINITY; 3]),
        |(hi, lo), v| {
            (
                core::array::from_fn(|i| larger(hi[i], v.0[i])),
                core::array::from_fn(|i| smaller(lo[i], v.0[i])),
            )
        },
    );
    // `signal_extremes` of each shifted axis: its largest value and its
    // negative's.
    let extremes: [[f64; 2]; 3] =
        core::array::from_fn(|i| [hi[i] - bias.0[i], -(lo[i] - bias.0[i])]);
    let levels = extremes.map(|e| scan_levels(e, settings));
    if levels.iter().all(|l| l.is_none()) {
        return out;
    }
    let fast = levels.map(|l| l.map_or([f64::INFINITY; 2], |l| l.levels));
    let mut candidates: [Vec<usize>; 3] = Default::default();
    for (k, v) in raw.iter().enumerate() {
        for i in 0..3 {
            let x = v.0[i] - bias.0[i];
            if !(x < fast[i][0] && -x < fast[i][1]) {
                candidates[i].push(k);
            }
        }
    }
    for (i, restored) in out.iter_mut().enumerate() {
        let mut x = Overlay {
            raw,
            axis: i,
            bias: bias.0[i],
            restored,
        };
        let plateaus = plateaus_at(&x, settings, extremes[i], candidates[i].iter().copied());
        restore_plateaus(&mut x, settings, extremes[i], plateaus);
    }
    out
}

#[cfg(feature = "alloc")]
/// Axis `axis` of `raw` less `bias` with the samples [`declip_signal`]
/// writes kept apart ([`declip_overlay`]): read as written there, else as
/// the shifted sample.
struct Overlay<'a> {
    raw: &'a [Vec3],
    axis: usize,
    bias: f64,
    restored: &'a mut alloc::collections::BTreeMap<usize, f64>,
}

#[cfg(feature = "alloc")]
impl Samples for Overlay<'_> {
    fn len(&self) -> usize {
        self.raw.len()
    }
    fn at(&self, k: usize) -> f64 {
        match self.restored.get(&k) {
            Some(&v) => v,
            None => self.raw[k].0[self.axis] - self.bias,
        }
    }
}

#[cfg(feature = "alloc")]
impl Signal for Overlay<'_> {
    fn set(&mut self, k: usize, v: f64) {
        self.restored.insert(k, v);
    }
}

#[cfg(feature = "alloc")]
/// The clipped plateaus of one signal (module doc): `(start, end, sign)`
/// with the plateau `[start, end)` at the extreme of that sign (+1 or −1),
/// each at least 2 samples and entered and left by steep steps.
pub(crate) fn plateaus<S: Samples + ?Sized>(
    x: &S,
    settings: &DeclipSettings,
) -> Vec<(usize, usize, f64)> {
    plateaus_within(x, settings, signal_extremes(x))
}

#[cfg(feature = "alloc")]
/// The levels the plateau scan of one signal uses, per sign (positive,
/// negative): [`scan_levels`].
#[derive(Debug, Clone, Copy)]
struct ScanLevels {
    /// Whether the scan looks at that sign (its extreme reaches the least
    /// full scale).
    active: [bool; 2],
    /// The band below each sign's extreme: a run at or above it may be a
    /// plateau.
    levels: [f64; 2],
    /// The levels of the scan's first test, which passes over a sample
    /// under both: an active sign's level, an inactive sign's +∞.
    fast: [f64; 2],
}

#[cfg(feature = "alloc")]
/// The [`ScanLevels`] of a signal with `extremes` ([`signal_extremes`]);
/// `None` when neither sign is looked at.
fn scan_levels(extremes: [f64; 2], settings: &DeclipSettings) -> Option<ScanLevels> {
    let active = extremes.map(|e| !(e.is_nan() || e < settings.min_full_scale_rad_s));
    let levels = extremes.map(|e| e * (1.0 - settings.band));
    let fast = [0, 1].map(|s| if active[s] { levels[s] } else { f64::INFINITY });
    (active[0] || active[1]).then_some(ScanLevels {
        active,
        levels,
        fast,
    })
}

#[cfg(feature = "alloc")]
/// [`plateaus`] with the signal's extremes of each sign given
/// ([`signal_extremes`]), scanning every sample ([`plateaus_at`]).
fn plateaus_within<S: Samples + ?Sized>(
    x: &S,
    settings: &DeclipSettings,
    extremes: [f64; 2],
) -> Vec<(usize, usize, f64)> {
    plateaus_at(x, settings, extremes, 0..x.len())
}

#[cfg(feature = "alloc")]
/// [`plateaus`] with the signal's extremes given, scanning the samples
/// `at` (increasing, and among them every sample the scan's first test
/// does not pass over: [`scan_levels`]): both signs' scans in one pass
/// over the samples, each sign's with its own cursor, so each visits the
/// samples, finds its runs and keeps its plateaus exactly as a scan of its
/// own would; the positive sign's plateaus first, as before (issue 21: one
/// fold and one scan a signal instead of two of each, the same plateaus).
fn plateaus_at<S: Samples + ?Sized>(
    x: &S,
    settings: &DeclipSettings,
    extremes: [f64; 2],
    at: impl IntoIterator<Item = usize>,
) -> Vec<(usize, usize, f64)> {
    const SIGNS: [f64; 2] = [1.0, -1.0];
    let n = x.len();
    let c = settings.context;
    let Some(ScanLevels {
        active,
        levels,
        fast,
    }) = scan_levels(extremes, settings)
    else {
        return Vec::new();
    };
    let mut out: [Vec<(usize, usize, f64)>; 2] = [Vec::new(), Vec::new()];
    // `resume[s]`: where sign s's scan looks next (past its last run).
    let mut resume = [0usize; 2];
    // A sample under both active levels starts no run of either sign (an
    // inactive sign's level is +∞ here; NaN and the rest take the full
    // test below): the one comparison most samples need.
    for i in at {
        let v0 = x.at(i);
        if v0 < fast[0] && -v0 < fast[1] {
            continue;
        }
        for s in 0..2 {
            if !active[s] || resume[s] > i {
                continue;
            }
            let (sign, level) = (SIGNS[s], levels[s]);
            // NaN is never at the level, so it is skipped like any sample
            // below it (and the scan always advances).
            let v = sign * v0;
            if v.is_nan() || v < level {
                continue;
            }
            let mut j = i;
            while j < n && sign * x.at(j) >= level {
                j += 1;
            }
            resume[s] = j;
            if let Some(p) = plateau_of_run(x, settings, sign, extremes[s], i, j, c, n) {
                out[s].push(p);
            }
        }
    }
    let [mut positive, negative] = out;
    positive.extend(negative);
    positive
}

#[cfg(feature = "alloc")]
/// The plateau of the run `[start, i)` at or above the level of `sign`
/// (`extreme`: that sign's extreme), if it is one ([`plateaus`]).
#[allow(clippy::too_many_arguments)]
fn plateau_of_run<S: Samples + ?Sized>(
    x: &S,
    settings: &DeclipSettings,
    sign: f64,
    extreme: f64,
    start: usize,
    i: usize,
    c: usize,
    n: usize,
) -> Option<(usize, usize, f64)> {
    // The plateau is the run's top: the samples within half the
    // band of its highest (the rest are the peak's flanks).
    let top_of_run = (start..i).fold(f64::NEG_INFINITY, |m, k| m.max(sign * x.at(k)));
    let flat = |v: f64| sign * v >= top_of_run - 0.5 * settings.band * extreme;
    let first = (start..i).find(|&k| flat(x.at(k)))?;
    let last = (start..i).rev().find(|&k| flat(x.at(k))).unwrap_or(first);
    let (start, end) = (first, last + 1); // the plateau is [start, end)
    if end - start < 2 || start < c || end + c > n {
        return None;
    }
    let (lo, hi) = (start..end).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), k| {
        (l.min(sign * x.at(k)), h.max(sign * x.at(k)))
    });
    let inner_step = (hi - lo) / (end - start - 1) as f64;
    let entry = sign * (x.at(start) - x.at(start - 1));
    let exit = sign * (x.at(end - 1) - x.at(end));
    if entry.min(exit) < settings.edge_ratio * inner_step.max(f64::EPSILON) {
        return None;
    }
    Some((start, end, sign))
}

/// The flanks of a clipped run, for the bound on what its readings miss
/// (the batch's `strides::clipping`, "The tangents through the free
/// readings", and the stream's `strides::clip_restore`: one rule). A swing's
/// rate peak is concave at its top, so the true rate under the run stays
/// below the lines of the flanks' slopes through the last free reading
/// before the run and the first after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flanks<T> {
    /// |slope| of the last two free readings before the run (per sample).
    pub s_in: T,
    /// How far the free reading before the run sits below the full scale.
    pub gap_in: T,
    /// |slope| of the first two free readings after the run.
    pub s_out: T,
    /// How far the free reading after the run sits below the full scale.
    pub gap_out: T,
}

/// The numbers [`Flanks`] is read in: the batch's `f64`, the stream's
/// `f32` (no `f64` on its per-sample path, `scripts/mcu.sh`).
pub trait Real:
    Copy + PartialOrd + core::ops::Add<Output = Self> + core::ops::Sub<Output = Self> + core::ops::Mul<Output = Self>
{
    const ZERO: Self;
    fn of_count(n: usize) -> Self;
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    fn of_count(n: usize) -> f64 {
        n as f64
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    fn of_count(n: usize) -> f32 {
        n as f32
    }
}

impl<T: Real> Flanks<T> {
    /// Whether the run's readings allow a concave top: each tangent through
    /// its free reading must reach the full scale by the run's first (last)
    /// reading, which is at least the full scale (`s_in ≥ gap_in`, `s_out ≥
    /// gap_out`). A run that fails it was entered (or left) faster than its
    /// flank's last step (a landing impact's spike, or a peak with a
    /// shoulder) and keeps the lines through the full scale.
    pub fn concave(&self) -> bool {
        self.s_in >= self.gap_in && self.s_out >= self.gap_out
    }

    /// The lines through the full scale instead of the free readings (the
    /// gaps zeroed: `ClipSettings::tangent`'s `FullScale`).
    pub fn through_full_scale(self) -> Self {
        Flanks { gap_in: T::ZERO, gap_out: T::ZERO, ..self }
    }

    /// The most the `j`-th reading of a run of `len` can miss: the lower of
    /// the two tangents there, above the full scale, at most `ceiling`.
    /// (Comparisons, as `max(0)` and `min` give for the numbers they meet:
    /// a NaN line reads 0; no call on a Cortex-M4F.)
    pub fn bound(&self, j: usize, len: usize, ceiling: T) -> T {
        let above = |x: T| if x > T::ZERO { x } else { T::ZERO };
        let lower = |a: T, b: T| if b < a { b } else { a };
        let from_entry = above(self.s_in * T::of_count(j + 1) - self.gap_in);
        let from_exit = above(self.s_out * T::of_count(len - j) - self.gap_out);
        lower(lower(from_entry, from_exit), ceiling)
    }

    /// The sum of [`bound`](Self::bound) over a run of `len` readings, the
    /// tight tangents where the run allows a concave top (`concave`), else
    /// the lines through the full scale: the most rotation the run can have
    /// lost, in rate × samples.
    pub fn run_bound(self, len: usize, ceiling: T) -> T {
        let f = if self.concave() { self } else { self.through_full_scale() };
        (0..len).fold(T::ZERO, |sum, j| sum + f.bound(j, len, ceiling))
    }
}

/// The plateau rule of `plateaus` one sample at a time, for one axis (the
/// streaming driver's, in `f32`): a run of ≥ 2 samples within the band of
/// the axis's extreme of that sign *so far*, entered and left by steps
/// `edge_ratio` times steeper than it varies inside. Against the batch's
/// rule it lacks the whole recording's extreme (a run before the extreme
/// is reached is judged against a lower one) and the trim of the run to
/// its top. A plateau is reported one reading after its first free one,
/// with its flanks' bound ([`Flanks`]: the slope after it needs that
/// reading).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunningPlateau {
    /// |largest| reading so far of each sign (+, −).
    extreme: [f32; 2],
    prev: f32,
    /// The reading before `prev` (the slope into a run).
    prev2: f32,
    run: Option<PlateauRun>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct PlateauRun {
    negative: bool,
    /// The run has ended and passed the rule: waiting for the two readings
    /// after its top (the slope out of it).
    closed: bool,
    start: u64,
    len: u32,
    lo: f32,
    hi: f32,
    entry: f32,
    /// The run's top, as the batch trims a run (`plateau_of_run`): the
    /// readings from the first to the last within half the band of its
    /// highest. Its length, its first reading, the |slope| of the two
    /// readings before it and the one before it (× the run's sign).
    top_len: u32,
    top_first: f32,
    s_in: f32,
    before: f32,
    /// Readings since the top's last, the first of them (× sign) and the
    /// |slope| from it to the next.
    since_top: u32,
    after: f32,
    s_out: f32,
}

/// A plateau [`RunningPlateau::push`] found: its first reading, length,
/// highest |reading| (the full scale), and the most its readings can have
/// missed, Σ of [`Flanks::bound`] (rad/s × samples, at most the level for
/// each reading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plateau {
    pub start: u64,
    pub len: u32,
    pub level: f32,
    pub bound: f32,
    /// At the negative extreme.
    pub negative: bool,
}

impl PlateauRun {
    /// A run's reading `m` (|x|, of the run's sign; `hi` already raised to
    /// it), `prev` and `prev2` the two readings before it, `flat` the share
    /// of `hi` the top's readings reach.
    fn top(&mut self, m: f32, prev: f32, prev2: f32, flat: f32) {
        let sign = if self.negative { -1.0 } else { 1.0 };
        if m >= flat * self.hi {
            if self.top_first < flat * self.hi {
                // A higher top: the readings before are its flank.
                self.top_len = 1;
                self.top_first = m;
                self.s_in = libm::fabsf(prev - prev2);
                self.before = sign * prev;
            } else {
                self.top_len += self.since_top + 1;
            }
            self.since_top = 0;
        } else {
            self.past_top(m);
        }
    }

    /// A reading `v` (× the run's sign) after the top's last.
    fn past_top(&mut self, v: f32) {
        if self.since_top == 0 {
            self.after = v;
        } else if self.since_top == 1 {
            self.s_out = libm::fabsf(self.after - v);
        }
        self.since_top += 1;
    }

    /// The plateau: the run, its excess bounded by its top's flanks
    /// ([`Flanks`], the full scale as the level `hi`; without the two
    /// readings after the top, the full scale's bound on that side).
    fn plateau(&self) -> Plateau {
        let fs = self.hi;
        let gap = |x: f32| if fs - x > 0.0 { fs - x } else { 0.0 };
        let flanks = Flanks {
            s_in: self.s_in,
            gap_in: gap(self.before),
            s_out: if self.since_top >= 2 { self.s_out } else { fs },
            gap_out: if self.since_top >= 1 { gap(self.after) } else { 0.0 },
        };
        Plateau {
            start: self.start,
            len: self.len,
            level: fs,
            bound: flanks.run_bound(self.top_len as usize, fs),
            negative: self.negative,
        }
    }
}

/// [`DeclipSettings`]' bounds in `f32`, for [`RunningPlateau::push`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateauBounds {
    pub min_full_scale: f32,
    pub keep: f32,
    pub edge_ratio: f32,
}

impl PlateauBounds {
    pub fn new(s: &DeclipSettings) -> Self {
        PlateauBounds {
            min_full_scale: s.min_full_scale_rad_s as f32,
            keep: (1.0 - s.band) as f32,
            edge_ratio: s.edge_ratio as f32,
        }
    }
}

impl RunningPlateau {
    /// Reading `x` at sample `k`; a [`Plateau`] when one ended two samples
    /// before (its first free reading the one before this).
    /// `#[inline]` as `RestCalibrator::push`: the firmware's push runs it
    /// at opt-level 3, not siana-core's "s" there (5.6 instructions a
    /// sample, scripts/mcu.sh's run).
    #[inline]
    pub fn push(&mut self, k: u64, x: f32, b: &PlateauBounds) -> Option<Plateau> {
        let negative = x < 0.0;
        let m = libm::fabsf(x);
        let e = &mut self.extreme[usize::from(negative)];
        if m > *e {
            *e = m;
        }
        let at = m >= b.keep * *e && *e >= b.min_full_scale;
        self.at_the_extreme(k, x, negative, m, at, b)
    }

    /// The least |reading| that can be in the band of either sign (or
    /// raise an extreme that matters): under it, and with no run open, a
    /// reading only becomes the one before the next. An extreme below
    /// `min_full_scale` is never looked at, and the first reading past it
    /// becomes the extreme whatever came before, so its exact value does
    /// not matter. (One gate for both signs: a gate per sign measured 4
    /// instructions a sample more on the Cortex-M4F.)
    fn gate(&self, b: &PlateauBounds) -> f32 {
        let t = |e: f32| if e >= b.min_full_scale { b.keep * e } else { b.min_full_scale };
        let (p, n) = (t(self.extreme[0]), t(self.extreme[1]));
        if p < n {
            p
        } else {
            n
        }
    }

    /// The reading `x` becomes the one before the next.
    #[inline(always)]
    fn pass(&mut self, x: f32) {
        self.prev2 = self.prev;
        self.prev = x;
    }

    /// A reading in the band, or one of the two after a run (rare).
    fn at_the_extreme(
        &mut self,
        k: u64,
        x: f32,
        negative: bool,
        m: f32,
        at: bool,
        b: &PlateauBounds,
    ) -> Option<Plateau> {
        let mut out = None;
        // Half the band: the batch's top of a run (`plateau_of_run`).
        let flat = 0.5 * (1.0 + b.keep);
        if let Some(r) = &mut self.run {
            let sign = if r.negative { -1.0 } else { 1.0 };
            if r.closed {
                // The second reading after the top: the plateau is complete.
                r.past_top(sign * x);
                out = Some(r.plateau());
                self.run = None;
            } else if at && r.negative == negative {
                r.len += 1;
                // Comparisons, not `f32::min`/`max` (calls on a Cortex-M4F).
                if m < r.lo {
                    r.lo = m;
                }
                if m > r.hi {
                    r.hi = m;
                }
                r.top(m, self.prev, self.prev2, flat);
                self.pass(x);
                return None;
            } else {
                // Ended at the sample before: the exit step down to this one.
                let exit = sign * self.prev - sign * x;
                let inner = if r.len > 1 { (r.hi - r.lo) / (r.len - 1) as f32 } else { 0.0 };
                let step = if inner > f32::EPSILON { inner } else { f32::EPSILON } * b.edge_ratio;
                if r.len >= 2 && r.entry >= step && exit >= step {
                    r.past_top(sign * x);
                    if r.since_top < 2 && !at {
                        // Reported with the next reading's slope.
                        r.closed = true;
                        self.pass(x);
                        return None;
                    }
                    // Complete, or a run of the other sign starts at once
                    // (no slope after this one: the full scale's bound).
                    out = Some(r.plateau());
                }
                self.run = None;
            }
        }
        if at {
            let sign = if negative { -1.0 } else { 1.0 };
            self.run = Some(PlateauRun {
                negative,
                closed: false,
                start: k,
                len: 1,
                lo: m,
                hi: m,
                entry: m - sign * self.prev,
                top_len: 1,
                top_first: m,
                s_in: libm::fabsf(self.prev - self.prev2),
                before: sign * self.prev,
                since_top: 0,
                after: 0.0,
                s_out: 0.0,
            });
        }
        self.pass(x);
        out
    }
}

/// [`RunningPlateau`] on the three gyroscope axes, with a gate that keeps
/// the usual reading (under every axis's band, no run open) to one
/// comparison per axis (the per-sample path of the
/// streaming driver: 3 axes × ≈ 25 Thumb-2 instructions without it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunningPlateaus {
    axes: [RunningPlateau; 3],
    /// Each axis's gate ([`RunningPlateau::gate`]).
    gate: [f32; 3],
}

impl RunningPlateaus {
    pub fn new(b: &PlateauBounds) -> Self {
        RunningPlateaus {
            axes: [RunningPlateau::default(); 3],
            gate: [b.min_full_scale; 3],
        }
    }

    /// The readings `x` at sample `k`; `found(axis, plateau)` for each
    /// plateau reported ([`RunningPlateau::push`]).
    #[inline(always)]
    pub fn push(&mut self, k: u64, x: [f32; 3], b: &PlateauBounds, found: impl FnMut(usize, Plateau)) {
        // Comparisons, not `f32::max` (a call on a Cortex-M4F: no VMAXNM).
        let g = &self.gate;
        let below = libm::fabsf(x[0]) < g[0] && libm::fabsf(x[1]) < g[1] && libm::fabsf(x[2]) < g[2];
        // The three axes written out, not iterated: at opt-level "s" the
        // iterators stay loops on every sample.
        let [a0, a1, a2] = &mut self.axes;
        if below && a0.run.is_none() && a1.run.is_none() && a2.run.is_none() {
            a0.pass(x[0]);
            a1.pass(x[1]);
            a2.pass(x[2]);
            return;
        }
        self.slow(k, x, b, found);
    }

    #[cold]
    #[inline(never)]
    fn slow(&mut self, k: u64, x: [f32; 3], b: &PlateauBounds, mut found: impl FnMut(usize, Plateau)) {
        for (axis, ((a, &v), g)) in self.axes.iter_mut().zip(&x).zip(&mut self.gate).enumerate() {
            if let Some(p) = a.push(k, v, b) {
                found(axis, p);
            }
            *g = a.gate(b);
        }
    }
}

#[cfg(feature = "alloc")]
fn declip_signal<S: Signal + ?Sized>(x: &mut S, settings: &DeclipSettings) -> usize {
    // The extremes of the signal as read (a restoration only raises a
    // plateau of its own sign, above the others of that sign).
    let extremes = signal_extremes(x);
    let plateaus = plateaus_within(x, settings, extremes);
    restore_plateaus(x, settings, extremes, plateaus)
}

#[cfg(feature = "alloc")]
/// Restores the `plateaus` of a signal with `extremes` (the module's rule,
/// one after another); returns how many samples it raised.
fn restore_plateaus<S: Signal + ?Sized>(
    x: &mut S,
    settings: &DeclipSettings,
    extremes: [f64; 2],
    plateaus: Vec<(usize, usize, f64)>,
) -> usize {
    let c = settings.context;
    let mut restored = 0;
    for (start, end, sign) in plateaus {
        let hi = (start..end).fold(f64::NEG_INFINITY, |m, k| m.max(sign * x.at(k)));
        let points: Vec<(f64, f64)> = (start - c..start)
            .chain(end..end + c)
            .map(|k| (k as f64 - start as f64, sign * x.at(k)))
            .collect();
        let Some((a, b, q)) = parabola(&points) else {
            continue;
        };
        if q >= 0.0 {
            continue;
        }
        // A real peak's top is the parabola's own: only a run the fit
        // rises clearly above (by more than half the band) was cut off.
        let fit = |t: f64| a + b * t + q * t * t;
        let top = (0..end - start)
            .map(|k| fit(k as f64))
            .fold(f64::NEG_INFINITY, f64::max);
        let extreme_of_sign = extremes[usize::from(sign < 0.0)];
        if top - hi < 0.5 * settings.band * extreme_of_sign {
            continue;
        }
        for k in start..end {
            let y = fit((k - start) as f64);
            if y > sign * x.at(k) {
                x.set(k, sign * y);
                restored += 1;
            }
        }
    }
    restored
}

#[cfg(feature = "alloc")]
/// The largest value of the signal and of its negative, in one pass: each
/// the fold of `larger(m, sign · x)` from −∞ of its own (`x` and `−x` are
/// ±1 · x exactly but for a NaN's sign, and `larger` passes over NaN
/// either way: the same values).
fn signal_extremes<S: Samples + ?Sized>(x: &S) -> [f64; 2] {
    (0..x.len()).fold([f64::NEG_INFINITY; 2], |[p, m], k| {
        let v = x.at(k);
        [larger(p, v), larger(m, -v)]
    })
}

#[cfg(feature = "alloc")]
/// `m.max(x)` for an `m` that is not NaN (a running maximum from −∞): `m`
/// when `x` is NaN, as `max` gives, in one compare-and-select (`maxsd` on
/// x86-64), where `max` adds the NaN test and a blend, 6 instructions
/// (issue 21: the extremes of the declip scans, 6 values a sample each).
/// Of two zeros it keeps `m`: an extreme of zero is below any full scale
/// and scans nothing, whatever its sign.
#[inline(always)]
fn larger(m: f64, x: f64) -> f64 {
    if x > m {
        x
    } else {
        m
    }
}

#[cfg(feature = "alloc")]
/// `m.min(x)` for an `m` that is not NaN ([`larger`]'s mirror).
#[inline(always)]
fn smaller(m: f64, x: f64) -> f64 {
    if x < m {
        x
    } else {
        m
    }
}

#[cfg(feature = "alloc")]
/// `series` with every gyroscope axis [`declip`]ped and how many samples
/// were raised, or `None` if nothing was clipped (or the setting is off).
pub fn declip_gyro(series: &ImuSeries, settings: &DeclipSettings) -> Option<(ImuSeries, usize)> {
    let mut gyr_rad_s = series.gyr_rad_s.clone();
    let restored = declip_axes(&mut gyr_rad_s, settings);
    (restored > 0).then(|| {
        let declipped = ImuSeries {
            sample_rate_hz: series.sample_rate_hz,
            acc_m_s2: series.acc_m_s2.clone(),
            gyr_rad_s,
        };
        (declipped, restored)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `plateaus` as it was before its two signs shared one scan and one
    /// fold (two folds, two scans): the reference the fused one must match.
    fn plateaus_two_scans(x: &[f64], settings: &DeclipSettings) -> Vec<(usize, usize, f64)> {
        let n = x.len();
        let c = settings.context;
        let mut out = Vec::new();
        for sign in [1.0, -1.0] {
            let extreme = (0..n).fold(f64::NEG_INFINITY, |m, k| m.max(sign * x[k]));
            if extreme.is_nan() || extreme < settings.min_full_scale_rad_s {
                continue;
            }
            let level = extreme * (1.0 - settings.band);
            let mut i = 0;
            while i < n {
                let v = sign * x[i];
                if v.is_nan() || v < level {
                    i += 1;
                    continue;
                }
                let start = i;
                while i < n && sign * x[i] >= level {
                    i += 1;
                }
                if let Some(p) = plateau_of_run(x, settings, sign, extreme, start, i, c, n) {
                    out.push(p);
                }
            }
        }
        out
    }

    /// One scan for both signs finds the plateaus (and their order) of a
    /// scan per sign, and one fold the extremes of a fold per sign, bit for
    /// bit: clipped pulses of either sign and both at once, NaNs, a level
    /// at or below zero (settings never validated), and seeded noise.
    #[test]
    fn the_one_scan_plateaus_are_the_two_scans_ones() {
        let mut next = crate::xorshift64(0x5eed_dec1_1b00_0017);
        let mut uniform = move || (next() >> 11) as f64 / (1u64 << 53) as f64;
        let mut signals: Vec<Vec<f64>> = Vec::new();
        for (peak, width, clamp) in [(12.0, 40, 9.0), (6.0, 10, 5.0), (20.0, 80, 30.0), (12.0, 40, 11.5)] {
            let x = pulses(peak, width, 2000);
            signals.push(x.iter().map(|v| v.clamp(-clamp, clamp)).collect());
            signals.push(x.iter().map(|v| (-v).clamp(-clamp, clamp)).collect());
            // Both signs clipped: alternate pulses up and down.
            signals.push(
                x.iter()
                    .enumerate()
                    .map(|(k, v)| if (k / 200) % 2 == 0 { *v } else { -*v }.clamp(-clamp, clamp))
                    .collect(),
            );
        }
        for _ in 0..6 {
            signals.push((0..3000).map(|_| 24.0 * uniform() - 12.0).map(|v: f64| v.clamp(-10.0, 10.0)).collect());
        }
        let mut with_nan = signals[0].clone();
        for k in (0..with_nan.len()).step_by(37) {
            with_nan[k] = f64::NAN;
        }
        signals.push(with_nan);
        signals.push(alloc::vec![f64::NAN; 50]);
        signals.push(Vec::new());
        let loose = DeclipSettings {
            min_full_scale_rad_s: -1.0,
            band: 1.5,
            ..DeclipSettings::default()
        };
        for settings in [DeclipSettings::default(), loose] {
            for x in &signals {
                let want = plateaus_two_scans(x, &settings);
                assert_eq!(plateaus(&x[..], &settings), want);
                let extremes = signal_extremes(&x[..]);
                for (e, sign) in extremes.iter().zip([1.0, -1.0]) {
                    let one = x.iter().fold(f64::NEG_INFINITY, |m, v| m.max(sign * v));
                    assert_eq!(e.to_bits(), one.to_bits());
                }
            }
        }
        // The clipped signals do have plateaus (the test reads some).
        assert!(!plateaus(&signals[0][..], &DeclipSettings::default()).is_empty());
        assert!(!plateaus(&signals[2][..], &DeclipSettings::default()).is_empty());
    }

    /// A swing-like pitch-rate pulse: a raised cosine of `peak` rad/s,
    /// `width` samples wide, on a 1 rad/s wobble.
    fn pulses(peak: f64, width: usize, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let phase = (k % 200) as f64;
                let w = width as f64;
                let pulse = if phase < w {
                    peak * 0.5 * (1.0 - libm::cos(2.0 * core::f64::consts::PI * phase / w))
                } else {
                    0.0
                };
                pulse + libm::sin(k as f64 * 0.05)
            })
            .collect()
    }

    /// The overlay holds exactly what `declip_axes` writes into a copy:
    /// three axes clipped at different levels and signs (one unclipped),
    /// every sample compared bit for bit.
    #[test]
    fn the_overlay_is_what_declip_axes_writes() {
        let s = DeclipSettings::default();
        let n = 2000;
        let (a, b) = (pulses(12.0, 40, n), pulses(8.0, 30, n));
        let gyr: Vec<Vec3> = (0..n)
            .map(|k| Vec3::new(a[k].clamp(-9.0, 9.0), -b[k].clamp(-6.5, 6.5), 0.3 * a[k]))
            .collect();
        // Without a bias, and with one (the gait fit's gyro less its
        // offset: the extremes shifted, not found on a shifted copy).
        for bias in [Vec3::ZERO, Vec3::new(0.013, -0.21, 0.05)] {
            let mut copy: Vec<Vec3> = gyr.iter().map(|&w| w - bias).collect();
            let changed = declip_axes(&mut copy, &s);
            assert!(changed > 0);
            let overlay = declip_overlay(&gyr, bias, &s);
            assert_eq!(overlay.iter().map(|o| o.len()).sum::<usize>(), changed);
            assert!(overlay[2].is_empty());
            for k in 0..n {
                for (i, restored) in overlay.iter().enumerate() {
                    let v = restored.get(&k).copied().unwrap_or(gyr[k].0[i] - bias.0[i]);
                    assert_eq!(v.to_bits(), copy[k].0[i].to_bits(), "{k} {i}");
                }
            }
        }
        let off = DeclipSettings {
            enabled: false,
            ..s
        };
        assert!(declip_overlay(&gyr, Vec3::ZERO, &off).iter().all(|o| o.is_empty()));
    }

    #[test]
    fn the_running_rule_finds_the_batchs_plateaus_and_none_on_free_peaks() {
        let s = DeclipSettings::default();
        let b = PlateauBounds::new(&s);
        let run = |x: &[f64]| {
            let mut p = RunningPlateaus::new(&b);
            let mut out = Vec::new();
            for (k, &v) in x.iter().enumerate() {
                // The signal on the first axis, quiet ones on the others.
                p.push(k as u64, [v as f32, 0.1, -0.1], &b, |_, p| {
                    out.push((p.start as usize, p.len as usize, p.level))
                });
            }
            out
        };
        for sign in [1.0, -1.0] {
            let x: Vec<f64> = pulses(12.0, 40, 2000).iter().map(|v| (sign * v).clamp(-9.0, 9.0)).collect();
            let batch = plateaus(&x[..], &s);
            let found = run(&x);
            // All but the first: while the axis first reaches its full
            // scale the extreme so far rises along the flank, and the run
            // does not enter by a step (the rule's one difference).
            assert_eq!(found.len() + 1, batch.len(), "{sign}: {found:?} {batch:?}");
            for ((start, len, level), (b0, b1, _)) in found.iter().zip(&batch[1..]) {
                // The same flat top, read from the band's edge (the batch
                // trims the run to its top: the flanks' sample or two).
                assert!(*start <= *b0 && start + len >= *b1 && start + len <= b1 + 2, "{start} {len} {b0} {b1}");
                assert!((level - 9.0).abs() < 1e-6);
            }
        }
        // Free peaks (rounded tops): none, as the batch.
        for (peak, width) in [(12.0, 40), (6.0, 10), (20.0, 80)] {
            let x = pulses(peak, width, 2000);
            assert!(plateaus(&x[..], &s).is_empty());
            assert!(run(&x).is_empty(), "{peak} {width}");
        }
    }

    #[test]
    fn the_running_rule_bounds_each_plateau_by_its_flanks_tangents() {
        // Raised-cosine peaks of 12 rad/s (concave tops) clamped at 9: each
        // plateau's bound is the batch's `Flanks` rule on the batch's run
        // (the top), at least what the clamp took off and under half the
        // full scale again for each of the stream's readings (what it took
        // before).
        let s = DeclipSettings::default();
        let b = PlateauBounds::new(&s);
        let truth = pulses(12.0, 40, 2000);
        let x: Vec<f64> = truth.iter().map(|v| v.clamp(-9.0, 9.0)).collect();
        let mut p = RunningPlateaus::new(&b);
        let mut found = Vec::new();
        for (k, &v) in x.iter().enumerate() {
            p.push(k as u64, [v as f32, 0.1, -0.1], &b, |_, p| found.push(p));
        }
        assert!(found.len() >= 8, "{found:?}");
        let batch = plateaus(&x[..], &s);
        let mut concave = 0;
        for q in &found {
            // The batch's run (its top) inside the stream's.
            let (a, e, _) = *batch
                .iter()
                .find(|p| p.0 >= q.start as usize && p.1 <= (q.start + u64::from(q.len)) as usize)
                .unwrap_or_else(|| panic!("{q:?} {batch:?}"));
            let n = e - a;
            let at = |k: usize| x[k] as f32;
            let gap = |k: usize| (q.level - at(k)).max(0.0);
            let flanks = Flanks {
                s_in: (at(a - 1) - at(a - 2)).abs(),
                gap_in: gap(a - 1),
                s_out: (at(e) - at(e + 1)).abs(),
                gap_out: gap(e),
            };
            assert_eq!(q.bound, flanks.run_bound(n, q.level), "{q:?}");
            concave += usize::from(flanks.concave());
            let lost: f64 = (a..e).map(|k| (truth[k] - 9.0).max(0.0)).sum();
            assert!(f64::from(q.bound) >= lost, "{q:?} {lost}");
            assert!(q.bound < 0.5 * q.len as f32 * q.level, "{q:?}");
        }
        // Both kinds of run are met (the sine moves where the top's flanks
        // cross the band).
        assert!(concave > 0 && concave < found.len(), "{concave} of {}", found.len());
    }

    #[test]
    fn a_clipped_peak_is_restored_close_to_the_true_one() {
        let truth = pulses(12.0, 40, 2000);
        let clamped: Vec<f64> = truth.iter().map(|v| v.clamp(-9.0, 9.0)).collect();
        let mut x = clamped.clone();
        let clipped_error: f64 = x.iter().zip(&truth).map(|(a, b)| (a - b).abs()).sum();
        let n = declip(&mut x, &DeclipSettings::default());
        assert!(n > 0);
        let error: f64 = x.iter().zip(&truth).map(|(a, b)| (a - b).abs()).sum();
        // At least two thirds of the rotation the clipping removed comes
        // back (the parabola runs a little under a raised cosine's top).
        assert!(error < clipped_error / 3.0, "{clipped_error} → {error}");
        // Never below the clipped reading, never wild.
        assert!(x.iter().zip(&clamped).all(|(v, c)| v.abs() >= c.abs()));
        assert!(x.iter().all(|v| v.abs() < 13.5));
    }

    #[test]
    fn unclipped_signals_are_left_alone() {
        for (peak, width) in [(12.0, 40), (6.0, 10), (20.0, 80)] {
            let truth = pulses(peak, width, 2000);
            let mut x = truth.clone();
            assert_eq!(
                declip(&mut x, &DeclipSettings::default()),
                0,
                "{peak} {width}"
            );
            assert_eq!(x, truth);
        }
        // A quiet signal (a standing foot) never trips it even if flat.
        let mut flat = alloc::vec![0.5; 100];
        assert_eq!(declip(&mut flat, &DeclipSettings::default()), 0);
    }

    #[test]
    fn negative_peaks_are_restored_too() {
        let truth: Vec<f64> = pulses(12.0, 40, 2000).iter().map(|v| -v).collect();
        let mut x: Vec<f64> = truth.iter().map(|v| v.clamp(-9.0, 9.0)).collect();
        assert!(declip(&mut x, &DeclipSettings::default()) > 0);
        assert!(x.iter().cloned().fold(f64::INFINITY, f64::min) < -10.0);
    }

    #[test]
    fn a_nan_sample_is_skipped_not_looped_on() {
        let mut x: Vec<f64> = pulses(12.0, 40, 400)
            .iter()
            .map(|v| v.clamp(-9.0, 9.0))
            .collect();
        x[10] = f64::NAN;
        x[100] = f64::NAN; // inside a plateau's neighbourhood too
        let n = declip(&mut x, &DeclipSettings::default());
        assert!(n > 0 && x[10].is_nan() && x[100].is_nan());
        assert_eq!(declip(&mut [f64::NAN; 20], &DeclipSettings::default()), 0);
    }
}
