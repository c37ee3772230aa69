//! The standard deviation of each stride length (JSON
//! `stride_length_sd_m`): the sensor's white noise and its calibration
//! errors carried through each stride's swing ([`sensor_sd`]), pinned at
//! the stance after it by the gain of the fixed-point smoother found here
//! from the Kalman trajectory's error model ([`eskf`](crate::strides::eskf)).
//! The smoother's own covariance of the increment (below) is kept as
//! [`LengthSd::filter_m`] when asked for
//! ([`StrideLengthSd::with_filter_sd`]), not in the SD: its process noise is a robustness
//! tuning, 25× a sensor's white noise (until session 16 it was the SD's
//! noise part, and the SD over-covered the simulator's errors: 86.3 %
//! within ±1 SD on sensors drawn from the class).
//!
//! A stride length is `L = ‖(p_b − p_a)_xy‖` between two mid-stances `a`
//! and `b` ([`readout`](crate::strides::readout)). Position is never
//! observed (the stance updates see velocity only), so `Var(δp_a)` and
//! `Var(δp_b)` grow without bound while the increment `δp_b − δp_a` stays
//! small: what matters is the increment's covariance, cross-covariances
//! included. It is found by state augmentation (the fixed-point smoother,
//! e.g. Simon 2006, "Optimal State Estimation", §9.2): a relative position
//! error `w = δp − δp_a`, reset to exactly zero at `a` (so its variance and
//! its cross-covariance with (δv, δθ) are zero there), follows the position
//! row of the error model up to `b`,
//!
//! ```text
//! w_{k+1} = w_k + Δt δv_k          (a ≤ k < b; w constant after b)
//! ```
//!
//! and is conditioned on every stance update by the gain of the velocity
//! measurement (`H = [0 I 0]`, the same `S = P⁻_vv + σ² I` the filter
//! used), from `a` to the end of the stance around `b`. `Var(w)` is then
//! `Var(δp_b − δp_a)` given every update up to the end of that stance;
//! later samples tell nothing more about the length (the stance pins the
//! velocity and the tilt; later swings refine the heading, which turns the
//! displacement but leaves its length unchanged to first order). The
//! length's variance is `uᵀ Var(w_xy) u`, `u` the stride's horizontal
//! direction.
//!
//! Each tracker carries `Var(w)` (3×3) and `Cov(w, (δv, δθ))` (3×6); the
//! filter's own (δv, δθ) covariance of each sample comes with it from the
//! trajectory ([`SampleError`]), and its prior is recomputed from the
//! previous one as the smoother's gain does. Cost: in stance, one 6×6
//! prediction and a 3×3 Cholesky solve per sample, plus a few hundred
//! multiply-adds per sample and live tracker (one or two: a stride's
//! tracker ends at the stance after it), ≈ 300 bytes each; on an
//! 800-stride simulated run (3.5 m/s, 400 Hz) the strides stage took
//! 0.22–0.31 s with it (predicting at every sample, before the prior was
//! limited to stance) and 0.27–0.31 s without (3 runs each on the shared
//! machine: within its noise).
//!
//! The SD itself reads `Cov(w, δv)` at the swing's pin (below) and nothing
//! of `Var(w)`: unless [`LengthSd::filter_m`] is asked for, a tracker
//! carries the cross-covariance alone, and only up to the pin (issue 21:
//! on the simulated 10-minute run, `StrideLengthSd::push` took 1,091
//! instructions a sample with `Var(w)` carried to the end of the stance
//! around b, 979 without, callgrind; the noise and sensor parts have the
//! same bits either way, a test holds it).
//!
//! The sensor's white noise (the class's densities,
//! [`SensorErrorClass::white_noise_variance`]) and its scale, cross-axis
//! and bias errors that the rest calibration leaves (consider parameters,
//! [`sensor_sd`]) make the SD: each tracker
//! also carries its swing's sensitivity to them
//! ([`SwingSensitivity`]), from the last stance
//! update before the swing to the first after it, where the tracker's own
//! fixed-point gain `Cov⁻(w, δv) (P⁻_vv)⁻¹` moves the increment by the
//! velocity error the stance pins, and the white noise's variance comes in
//! closed form from the swing's duration and that gain. The stance pivot's
//! height and a heel's roll stay out; the accuracy report measures
//! how well the SD covers the real errors (`crates/xtask`, "Uncertainty of
//! the stride length"). Cost of the sensor part: in a swing, ≈ 20
//! multiply-adds per sample and ≈ 500 per 20 ms step (the steps' ends are
//! decimation points shared by every swing in progress; a swing's first
//! step and its pin take their own), none in stance, 2,320 B per live
//! tracker; measured in [`sensor_sd`] ("Cost").

use alloc::vec::Vec;

use crate::math::Vec3;
use crate::stance::Stance;
use crate::strides::eskf::{Record, StepModel, TrajectorySample, M};
use crate::strides::linalg::{zeros, Mat};
use crate::strides::sensor_sd::{self, Pose, SensorErrorClass, SwingSensitivity, P};

/// Position noise per step of the filter's error model, m² (`eskf`, "a tiny
/// position noise keeps P_{k+1|k} invertible").
const POSITION_NOISE_M2: f64 = 1e-12;

/// One increment `p_b − p_a` being tracked.
#[derive(Debug, Clone)]
struct Tracker {
    span: usize,
    a: usize,
    b: usize,
    /// Last sample the white-noise part takes an update from.
    until: usize,
    /// `Var(w)`, m².
    var: Mat<3, 3>,
    /// `Cov(w, (δv, δθ))` at the last sample.
    cross: Mat<3, M>,
    position_a: Vec3,
    position_b: Vec3,
    /// The sensor errors' part (`sensor_sd`).
    sensor: SensorPart,
    /// The swing's first sample (the stance update before it).
    swing_start: usize,
}

/// Where a tracker's sensor part stands.
#[derive(Debug, Clone)]
enum SensorPart {
    /// Before the swing: the stance around `a` pins the velocity.
    Stance,
    /// In the swing (boxed: 1.4 kB).
    Swing(alloc::boxed::Box<SwingSensitivity>),
    /// Pinned by the stance after it.
    Pinned(alloc::boxed::Box<PinnedSwing>),
}

/// A swing pinned by the stance after it.
#[derive(Debug, Clone)]
struct PinnedSwing {
    /// `∂w_xy/∂β`, m per unit.
    d: [[f64; P]; 2],
    /// The swing's duration, from the stance update before it to the pin, s.
    t_s: f64,
    /// The fixed-point gain `Cov⁻(w, δv) (P⁻_vv)⁻¹` at the pin (3×3).
    gain: [[f64; 3]; 3],
}

/// A decimation point: its sample, pose and, once a swing has needed it,
/// rotation matrix.
type Anchor = (usize, Pose, Option<[[f64; 3]; 3]>);

/// What a sample gives the swings in progress: the previous sample's pose
/// (a swing starting), the last decimation point's (sample, pose, rotation
/// matrix once computed), this sample's pose, whether it is a decimation
/// point, and the step from the decimation point to it, made once for
/// every swing that takes it.
struct SensorSample<'a> {
    last: &'a Pose,
    anchor: Option<&'a Anchor>,
    now: &'a Pose,
    decimation_point: bool,
    shared: &'a mut Option<sensor_sd::Step>,
}

/// A stride length's standard deviation in its two parts, and the filter's
/// own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthSd {
    /// From the sensor's white noise, m (JSON `stride_length_noise_sd_m`):
    /// the class's noise densities through the swing's sensitivities
    /// ([`SensorErrorClass::white_noise_variance`]).
    pub noise_m: f64,
    /// The filter's own white-noise model, m: the covariance of the
    /// increment with the filter's process noise, which is a robustness
    /// tuning (`KalmanSettings::acc_noise_m_s2`, 25× a sensor's white
    /// noise), not a model of the error; not in [`total_m`](Self::total_m).
    /// `None` unless asked for ([`StrideLengthSd::with_filter_sd`]): no
    /// output reads it, and it is most of the trackers' work (issue 21).
    pub filter_m: Option<f64>,
    /// From the sensor errors the calibration leaves, m
    /// ([`sensor_sd`]).
    pub sensor_m: f64,
}

impl LengthSd {
    /// `√(noise² + sensor²)`, m (JSON `stride_length_sd_m`): the two are
    /// independent.
    pub fn total_m(&self) -> f64 {
        libm::hypot(self.noise_m, self.sensor_m)
    }
}

/// The stride-length SD of every stride, fed sample by sample in time
/// order beside [`readout::StrideReadout`](crate::strides::readout::StrideReadout).
#[derive(Debug, Clone)]
pub struct StrideLengthSd {
    /// Distinct `(a, b, until)` increments, in order of `a`.
    spans: Vec<(usize, usize, usize)>,
    /// The span of each stride.
    of_stride: Vec<usize>,
    next: usize,
    active: Vec<Tracker>,
    /// The δv rows of the filter's (δv, δθ) covariance at the previous
    /// sample (all a tracker reads of it), once there was one: written in
    /// place (issue 21: the whole 6×6 as an `Option`, copied in and copied
    /// out every sample, cost two 288-byte `memcpy` calls, ≈ 115
    /// instructions a sample).
    previous: Mat<3, M>,
    has_previous: bool,
    /// The previous sample's pose (a swing starting takes it).
    pose: Option<Pose>,
    /// The last decimation point: its sample, pose and, once a swing has
    /// needed it, rotation matrix (the swings' shared steps start there).
    anchor: Option<Anchor>,
    /// The swings' step, s ([`sensor_sd::SENSOR_STEP_S`]), and in samples
    /// once the first sample has given the rate.
    step_s: f64,
    every: Option<usize>,
    /// The previous sample and its place in its step (`k % every`).
    phase: Option<(usize, usize)>,
    /// The sensor class.
    class: SensorErrorClass,
    /// Whether it has sensor errors or white noise (not
    /// [`SensorErrorClass::NONE`]): the swings' sensitivities are computed.
    /// Found once (issue 21: the class's ten-field comparison at every
    /// sample cost ≈ 75 instructions a sample).
    sensor: bool,
    /// Whether each tracker carries `Var(w)` for [`LengthSd::filter_m`]
    /// ([`with_filter_sd`](Self::with_filter_sd)).
    filter: bool,
    /// Per span.
    sd_m: Vec<Option<LengthSd>>,
}

impl StrideLengthSd {
    /// For strides read between the mid-stances `mid_stances[i] = (a, b)`
    /// ([`StrideReadout::mid_stances`](crate::strides::readout::StrideReadout::mid_stances))
    /// of a recording of `n` samples with `stances`, from a sensor of
    /// `class`.
    pub fn new(
        mid_stances: &[(usize, usize)],
        stances: &[Stance],
        n: usize,
        class: &SensorErrorClass,
    ) -> Self {
        let last = n.saturating_sub(1);
        // The end of the stance around b (b itself when none is).
        let until = |b: usize| {
            let j = stances.partition_point(|s| s.end <= b);
            match stances.get(j) {
                Some(s) if s.start <= b => s.end.saturating_sub(1).max(b).min(last),
                _ => b.min(last),
            }
        };
        let mut spans: Vec<(usize, usize, usize)> = mid_stances
            .iter()
            .map(|&(a, b)| (a, b, until(b)))
            .collect();
        spans.sort_unstable();
        spans.dedup();
        let of_stride = mid_stances
            .iter()
            .map(|&(a, b)| spans.partition_point(|&(sa, sb, _)| (sa, sb) < (a, b)))
            .collect();
        let sd_m = alloc::vec![None; spans.len()];
        StrideLengthSd {
            spans,
            of_stride,
            next: 0,
            active: Vec::new(),
            previous: zeros(),
            has_previous: false,
            pose: None,
            anchor: None,
            step_s: sensor_sd::SENSOR_STEP_S,
            every: None,
            phase: None,
            class: *class,
            sensor: !class.is_none(),
            filter: false,
            sd_m,
        }
    }

    /// The swings' sensitivities stepped every `step_s` seconds (a whole
    /// number of samples, at least one; every sample with 0) instead of
    /// [`sensor_sd::SENSOR_STEP_S`]: to measure what the decimation costs.
    pub fn with_sensor_step_s(mut self, step_s: f64) -> Self {
        self.step_s = step_s;
        self.every = None;
        self.phase = None;
        self
    }

    /// The filter's own covariance of each increment too
    /// ([`LengthSd::filter_m`]). Without it a tracker carries only
    /// `Cov(w, (δv, δθ))`, and only up to its swing's pin, which is all the
    /// SD reads ([module docs](self)): the noise and sensor parts are the
    /// same bits either way (`Var(w)` feeds nothing else), at a fraction
    /// of the work (issue 21: no `Var(w)` at any sample, and nothing from
    /// the pin to the end of the stance around b, where two trackers with
    /// their stance updates were live).
    pub fn with_filter_sd(mut self) -> Self {
        self.filter = true;
        self
    }

    /// Sample `k` of the trajectory (every sample, in time order) with its
    /// error model.
    pub fn push(&mut self, k: usize, sample: &TrajectorySample, error: &SampleError<'_>) {
        // The gain of k's stance update, if it had one (from the filter's
        // prior at k, recomputed from the posterior at k − 1).
        let gain = error.sigma_m_s.and_then(|s| error.update_gain(s));
        let pose = Pose {
            orientation: sample.orientation,
            force_m_s2: sample.linear_acc_m_s2 + Vec3::Z * crate::sensor::STANDARD_GRAVITY_M_S2,
        };
        let live = self.has_previous && k > 0 && !self.active.is_empty();
        let dt = error.dt_s();
        // Decimation points every `every` samples, shared by the swings
        // (the rate is the recording's: found once, a rounding and a
        // division cost 70 instructions).
        let every = *self.every.get_or_insert_with(|| {
            if dt > 0.0 && self.step_s > dt {
                (libm::round(self.step_s / dt) as usize).max(1)
            } else {
                1
            }
        });
        // `k % every`, counted on from the previous sample's (a division
        // a sample, ≈ 20 instructions, where the samples come in order).
        let phase = match self.phase {
            Some((j, p)) if j.checked_add(1) == Some(k) && p + 1 < every => p + 1,
            Some((j, _)) if j.checked_add(1) == Some(k) => 0,
            _ => k % every,
        };
        self.phase = Some((k, phase));
        let decimation_point = phase == 0;
        let mut shared = None;
        if let (true, Some(last)) = (live, &self.pose) {
            let previous = &self.previous;
            let sensor = self.sensor;
            for t in &mut self.active {
                let sample = SensorSample {
                    last,
                    anchor: self.anchor.as_ref(),
                    now: &pose,
                    decimation_point,
                    shared: &mut shared,
                };
                t.advance(k, dt, self.filter, previous, error, gain.as_ref(), sensor.then_some(sample));
            }
        }
        if decimation_point {
            self.anchor = Some((k, pose, shared.map(|s: sensor_sd::Step| s.end_rotation())));
        }
        self.pose = Some(pose);
        while let Some(&(a, b, until)) = self.spans.get(self.next) {
            if a > k {
                break;
            }
            self.active.push(Tracker {
                span: self.next,
                a,
                b,
                until,
                var: zeros(),
                cross: zeros(),
                position_a: sample.position_m,
                position_b: sample.position_m,
                sensor: SensorPart::Stance,
                swing_start: a,
            });
            self.next += 1;
        }
        let mut j = 0;
        while j < self.active.len() {
            let t = &mut self.active[j];
            if k == t.b {
                t.position_b = sample.position_m;
            }
            if k >= t.until.max(t.b) {
                let done = self.active.swap_remove(j);
                self.sd_m[done.span] = done.length_sd_m(&self.class, self.filter);
            } else {
                j += 1;
            }
        }
        for (p, c) in self.previous.iter_mut().zip(&error.record.covariance) {
            *p = *c;
        }
        self.has_previous = true;
    }

    /// The SD of each stride's length, m, in stride order (`None` where the
    /// samples did not all arrive or the covariance was not finite).
    pub fn finish(self) -> Vec<Option<LengthSd>> {
        self.of_stride
            .iter()
            .map(|&s| self.sd_m.get(s).copied().flatten())
            .collect()
    }
}

impl Tracker {
    /// From the posterior at `k − 1` to the posterior at `k`: the position
    /// row while `k ≤ b`, through the step's transition, and the update's
    /// gain `gain = S⁻¹ P⁻_{v·}` (3×6, with `S⁻¹` for the variance);
    /// `Var(w)` only with `filter`, and without it nothing once the sensor
    /// part is pinned (or at all without a sensor part: nothing reads it).
    // Index loops: the matrix products as the equations write them.
    #[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
    fn advance(
        &mut self,
        k: usize,
        dt: f64,
        filter: bool,
        previous: &Mat<3, M>,
        error: &SampleError<'_>,
        gain: Option<&UpdateGain>,
        sensor: Option<SensorSample<'_>>,
    ) {
        if k <= self.a {
            return;
        }
        if !filter && (sensor.is_none() || matches!(self.sensor, SensorPart::Pinned(_))) {
            return;
        }
        if filter && k <= self.b {
            // w_k = w_{k−1} + Δt δv_{k−1}. Var(w) and P_vv are exactly
            // symmetric (Var(w) starts at zero and is mirrored after every
            // update; the filter mirrors P), so the upper triangle is
            // computed and mirrored: the lower one's sums are the same
            // bits (`c_ij + c_ji` commutes exactly).
            let c = &self.cross;
            for i in 0..3 {
                for j in i..3 {
                    let v = self.var[i][j] + (dt * (c[i][j] + c[j][i]) + dt * dt * previous[i][j]);
                    self.var[i][j] = v;
                    self.var[j][i] = v;
                }
                self.var[i][i] += POSITION_NOISE_M2;
            }
        }
        // Cov(w, x_k) = (Cov(w, x_{k−1}) + Δt P_{v·}) Fᵀ while k ≤ b, then
        // Cov(w, x_{k−1}) Fᵀ.
        error.cross_through_step(&mut self.cross, (k <= self.b).then_some(previous));
        if let Some(sample) = sensor {
            self.advance_sensor(k, dt, previous, gain.is_some(), sample);
        }
        if let Some(g) = gain {
            // Cov⁺(w, x) = Cov⁻(w, x) − Cov⁻(w, v) S⁻¹ P⁻_{v·};
            // Var⁺(w) = Var⁻(w) − Cov⁻(w, v) S⁻¹ Cov⁻(w, v)ᵀ.
            let cv: Mat<3, 3> = core::array::from_fn(|i| core::array::from_fn(|j| self.cross[i][j]));
            for i in 0..3 {
                for j in 0..M {
                    self.cross[i][j] -= (0..3).map(|l| cv[i][l] * g.gain[l][j]).sum::<f64>();
                }
            }
            if !filter {
                return;
            }
            // (S⁻¹ Cov⁻(w, v)ᵀ)ᵀ: row j, entry l is Σ_m S⁻¹[l][m] cv[j][m]
            // (the sums the loop below took for every i, once each).
            let sinv_cv: Mat<3, 3> = core::array::from_fn(|j| {
                core::array::from_fn(|l| (0..3).map(|m| g.s_inv[l][m] * cv[j][m]).sum::<f64>())
            });
            for i in 0..3 {
                for j in 0..3 {
                    let sinv_cvt: f64 = (0..3).map(|l| cv[i][l] * sinv_cv[j][l]).sum();
                    self.var[i][j] -= sinv_cvt;
                }
            }
            // Keep Var(w) symmetric under rounding.
            for i in 0..3 {
                for j in 0..i {
                    let m = 0.5 * (self.var[i][j] + self.var[j][i]);
                    self.var[i][j] = m;
                    self.var[j][i] = m;
                }
            }
        }
    }

    /// The sensor part at `k` (before k's update: the cross covariance is
    /// the prior's): nothing in the stance before the swing; in the swing
    /// a step at every decimation point (from the last one: the step's
    /// geometry is shared by the trackers of one sample) and at the first
    /// update after it (or at b), the pin ([`sensor_sd`] module docs),
    /// which takes the step from the swing's last point to k.
    fn advance_sensor(
        &mut self,
        k: usize,
        dt: f64,
        previous: &Mat<3, M>,
        updated: bool,
        sample: SensorSample<'_>,
    ) {
        if k > self.b {
            return;
        }
        let swing = match &mut self.sensor {
            SensorPart::Pinned(_) => return,
            SensorPart::Stance if updated && k < self.b => return,
            SensorPart::Stance => {
                self.swing_start = k - 1;
                self.sensor = SensorPart::Swing(alloc::boxed::Box::new(SwingSensitivity::start(
                    k - 1,
                    sample.last,
                )));
                match &mut self.sensor {
                    SensorPart::Swing(s) => s,
                    _ => return,
                }
            }
            SensorPart::Swing(s) => s,
        };
        let pin = updated || k == self.b;
        if !pin && !sample.decimation_point {
            swing.accumulate(sample.now);
            return;
        }
        let (from, from_pose, from_r) = {
            let (i, p, r) = swing.from();
            (i, *p, *r)
        };
        match sample.anchor {
            Some((a, pose, r)) if *a == from => {
                let step = sample.shared.get_or_insert_with(|| {
                    let r = r.unwrap_or_else(|| pose.orientation.to_matrix().0);
                    sensor_sd::step(pose, &r, sample.now)
                });
                swing.advance(step, dt, k, sample.now);
            }
            _ => {
                let step = sensor_sd::step(&from_pose, &from_r, sample.now);
                swing.advance(&step, dt, k, sample.now);
            }
        }
        if pin {
            // The fixed-point gain for a pinned velocity: Cov⁻(w, δv)
            // (P⁻_vv)⁻¹, P⁻_vv the swing's end (the posterior at k − 1;
            // one step short of the prior).
            let p: Mat<3, 3> = core::array::from_fn(|i| core::array::from_fn(|j| previous[i][j]));
            let cv_t: Mat<3, 3> = core::array::from_fn(|i| core::array::from_fn(|j| self.cross[j][i]));
            let gain: Mat<3, 3> = match crate::strides::linalg::cholesky(&p) {
                Some(l) => {
                    let x = crate::strides::linalg::cholesky_solve(&l, &cv_t);
                    core::array::from_fn(|i| core::array::from_fn(|j| x[j][i]))
                }
                None => zeros(),
            };
            let t_s = (k - self.swing_start) as f64 * dt;
            self.sensor = SensorPart::Pinned(alloc::boxed::Box::new(PinnedSwing {
                d: swing.pinned(&gain),
                t_s,
                gain,
            }));
        }
    }

    /// The horizontal direction of `p_b − p_a` (`None`: too short to
    /// have one).
    fn direction(&self) -> Option<(f64, f64)> {
        let d = self.position_b - self.position_a;
        let len = libm::hypot(d.x(), d.y());
        (len > 1e-9).then(|| (d.x() / len, d.y() / len))
    }

    /// `√(uᵀ Var(w_xy) u)`, u the horizontal direction of `p_b − p_a` (any
    /// direction's largest variance when the stride is too short to have
    /// one).
    fn noise_sd_m(&self) -> Option<f64> {
        let v = &self.var;
        let var = match self.direction() {
            Some((ux, uy)) => ux * ux * v[0][0] + 2.0 * ux * uy * v[0][1] + uy * uy * v[1][1],
            None => {
                let mean = 0.5 * (v[0][0] + v[1][1]);
                let half = libm::hypot(0.5 * (v[0][0] - v[1][1]), v[0][1]);
                mean + half
            }
        };
        (var.is_finite() && var >= 0.0).then(|| libm::sqrt(var))
    }

    /// Both parts; the sensor part `dᵀ Cov(β) d`, `d_p = uᵀ ∂w_xy/∂β_p`
    /// (without a direction, the larger of x's and y's), and the white
    /// noise's through the same swing ([`SensorErrorClass::white_noise_variance`]).
    fn length_sd_m(&self, class: &SensorErrorClass, filter: bool) -> Option<LengthSd> {
        let filter = match filter {
            true => Some(self.noise_sd_m()?),
            false => None,
        };
        let (sensor, white) = match &self.sensor {
            SensorPart::Pinned(s) => {
                let white = |ux: f64, uy: f64| {
                    let g: [f64; 3] =
                        core::array::from_fn(|l| ux * s.gain[0][l] + uy * s.gain[1][l]);
                    class.white_noise_variance(s.t_s, [ux, uy, 0.0], g)
                };
                match self.direction() {
                    Some((ux, uy)) => {
                        let d: [f64; P] =
                            core::array::from_fn(|p| ux * s.d[0][p] + uy * s.d[1][p]);
                        (class.variance(&d), white(ux, uy))
                    }
                    None => (
                        class.variance(&s.d[0]).max(class.variance(&s.d[1])),
                        white(1.0, 0.0).max(white(0.0, 1.0)),
                    ),
                }
            }
            // No swing between the mid-stances: nothing moved.
            _ => (0.0, 0.0),
        };
        (sensor.is_finite() && white.is_finite()).then(|| LengthSd {
            noise_m: libm::sqrt(white),
            filter_m: filter,
            sensor_m: libm::sqrt(sensor),
        })
    }
}

/// What the Kalman trajectory knows of one sample's errors, handed out
/// beside its [`TrajectorySample`]
/// (`eskf::estimate_each_restoring_with_error`).
#[derive(Debug, Clone, Copy)]
pub struct SampleError<'a> {
    pub(crate) record: &'a Record,
    pub(crate) model: StepModel,
    /// σ of the sample's stance update, m/s (`None`: no update).
    pub(crate) sigma_m_s: Option<f64>,
}

impl SampleError<'_> {
    fn dt_s(&self) -> f64 {
        self.model.dt_s()
    }

    /// `C ← (C + Δt S) Fᵀ` for a 3×6 cross-covariance C and the step into
    /// this sample, with the source `S` (the posterior's δv rows at k − 1)
    /// while the stride's position row grows, `C ← C Fᵀ` without: F over
    /// (δv, δθ) is `[[I, A], [0, I]]` with `A = −[f]× Δt` (f the step's
    /// global specific force), so `C Fᵀ = [C_v + C_θ Aᵀ, C_θ]`, computed in
    /// place row by row. `(C_θ Aᵀ)_ij = −Δt Σ_l C_θ[i][l] [f]×[j][l]` less
    /// its zero term `[f]×[j][j] = 0`, which added ±0 and changes no bit but
    /// an exact zero's sign (as `eskf::Transition::row_times`; issue 21:
    /// the dense sum's 9 of 27 multiply-adds a tracker a sample); the
    /// source is added first, entry by entry, as it was in its own pass.
    #[inline(always)]
    fn cross_through_step(&self, c: &mut Mat<3, M>, source: Option<&Mat<3, M>>) {
        let f = self.record.force_m_s2;
        let dt = self.dt_s();
        let (fx, fy, fz) = (f.x(), f.y(), f.z());
        if let Some(source) = source {
            for (c, p) in c.iter_mut().zip(source) {
                for (c, p) in c.iter_mut().zip(p) {
                    *c += dt * p;
                }
            }
        }
        for c in c.iter_mut() {
            let (t0, t1, t2) = (c[3], c[4], c[5]);
            c[0] -= dt * (t1 * -fz + t2 * fy);
            c[1] -= dt * (t0 * fz + t2 * -fx);
            c[2] -= dt * (t0 * -fy + t1 * fx);
        }
    }

    /// This sample's stance update as the tracker needs it (`None`: no
    /// update was applied). The filter keeps `Kᵀ = S⁻¹ P⁻_{v·}` of it
    /// (`eskf::StanceGain`); its velocity block is `S⁻¹ P⁻_vv =
    /// S⁻¹ (S − σ² I) = I − σ² S⁻¹`, so `S⁻¹ = (I − Kᵀ_v) / σ²`.
    fn update_gain(&self, sigma_m_s: f64) -> Option<UpdateGain> {
        let gain = self.record.stance_gain.gain_t;
        let applied = gain.iter().flatten().any(|&g| g != 0.0);
        let r = sigma_m_s * sigma_m_s;
        (applied && r > 0.0).then(|| {
            let mut s_inv: Mat<3, 3> =
                core::array::from_fn(|i| core::array::from_fn(|j| -gain[i][j] / r));
            for (i, row) in s_inv.iter_mut().enumerate() {
                row[i] += 1.0 / r;
            }
            UpdateGain { s_inv, gain }
        })
    }
}

/// A stance update's effect on the cross-covariances: `S⁻¹` and
/// `S⁻¹ P⁻_{v·}` (S = P⁻_vv + σ² I).
#[derive(Debug, Clone, Copy)]
struct UpdateGain {
    s_inv: Mat<3, 3>,
    gain: Mat<3, M>,
}

#[cfg(test)]
// The oracle is written index by index, as the textbook writes it.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use crate::sensor::STANDARD_GRAVITY_M_S2;
    use crate::strides::eskf::{KalmanSettings, Step, ZuptKalman, N, V};
    use crate::strides::linalg::{cholesky, cholesky_solve, mul, mul_transposed, transpose};
    use rand_core::{RngCore, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    const FS: f64 = 200.0;
    /// δp, δv, δθ, then the copies c = δp_a and d = δp_b.
    const A: usize = N + 6;

    /// A foot-like sequence: 0.25 s stances (σ_v = 1 cm/s) every second,
    /// random swings (±2 g, ±4 rad/s) in between; seeded.
    fn inputs(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<Option<f64>>) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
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

    /// The textbook fixed-point smoother (the obviously correct
    /// reference): the filter's nine error states augmented by copies
    /// `c = δp_a` (made at a) and `d = δp_b` (made at b), all fifteen
    /// propagated by the dense F and conditioned on every update up to
    /// `until`; `Var(d − c)`.
    fn reference(
        records: &[(Step, Option<f64>, Mat<N, N>)],
        model: &StepModel,
        (a, b, until): (usize, usize, usize),
    ) -> Mat<3, 3> {
        let mut p = zeros::<A, A>();
        let copy = |p: &mut Mat<A, A>, to: usize| {
            for i in 0..A {
                for j in 0..3 {
                    p[i][to + j] = p[i][j];
                }
            }
            for i in 0..3 {
                p[to + i] = p[i];
            }
        };
        for (i, row) in records[a].2.iter().enumerate() {
            p[i][..N].copy_from_slice(row);
        }
        copy(&mut p, N);
        for (k, (step, sigma, _)) in records.iter().enumerate().take(until + 1).skip(a + 1) {
            let f9 = model.transition(step);
            let mut f = crate::strides::linalg::identity::<A>();
            for i in 0..N {
                f[i][..N].copy_from_slice(&f9[i]);
            }
            p = mul_transposed(&mul(&f, &p), &f);
            let q = model.noise(step);
            for i in 0..N {
                p[i][i] += q[i];
            }
            if let Some(s) = sigma {
                let mut sm: Mat<3, 3> =
                    core::array::from_fn(|i| core::array::from_fn(|j| p[V + i][V + j]));
                for (i, row) in sm.iter_mut().enumerate() {
                    row[i] += s * s;
                }
                let l = cholesky(&sm).unwrap();
                let pv: Mat<3, A> = core::array::from_fn(|i| p[V + i]);
                let sinv_pv = cholesky_solve(&l, &pv);
                let correction = mul(&transpose(&pv), &sinv_pv);
                for i in 0..A {
                    for j in 0..A {
                        p[i][j] -= correction[i][j];
                    }
                }
            }
            if k == b {
                copy(&mut p, N + 3);
            }
        }
        core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                p[N + 3 + i][N + 3 + j] + p[N + i][N + j] - p[N + 3 + i][N + j] - p[N + i][N + 3 + j]
            })
        })
    }

    #[test]
    fn the_tracked_increment_is_the_textbook_fixed_point_smoother() {
        let n = 1300;
        let (acc, gyr, sigma) = inputs(n);
        let ks = KalmanSettings::default();
        let mut f = ZuptKalman::new(&ks, FS, Quat::IDENTITY, acc[0], gyr[0]).unwrap();
        let model = f.model();
        let mut records = Vec::new();
        let mut full = Vec::new();
        for k in 0..n {
            let step = if k > 0 {
                f.propagate(acc[k], gyr[k])
            } else {
                Step::default()
            };
            let update = sigma[k].map_or([0.0; N], |s| f.zero_velocity(s));
            records.push(f.record(step.force_m_s2(), update, sigma[k].is_some()));
            full.push((step, sigma[k], *f.covariance()));
        }
        // Stances [200 j, 200 j + 50): mid-stances at 25, 225, …; strides
        // between consecutive ones, two sharing one, and one read at
        // instants outside any stance (the stride without stances).
        let stances: Vec<Stance> = (0..7)
            .map(|j| Stance {
                start: 200 * j,
                end: 200 * j + 50,
                instant: 200 * j + 25,
            })
            .collect();
        let mids = [(25, 225), (225, 425), (225, 425), (425, 625), (700, 900)];
        let mut sd = StrideLengthSd::new(&mids, &stances, n, &SensorErrorClass::NONE).with_filter_sd();
        // The foot moves along u = (0.6, 0.8) (the SD is read along it).
        let u = Vec3::new(0.6, 0.8, 0.0);
        for (k, r) in records.iter().enumerate() {
            let sample = TrajectorySample {
                orientation: r.orientation,
                linear_acc_m_s2: Vec3::ZERO,
                velocity_m_s: r.velocity_m_s,
                position_m: u * (0.01 * k as f64),
                zero_velocity: r.zero_velocity,
            };
            let error = SampleError {
                record: r,
                model,
                sigma_m_s: sigma[k],
            };
            sd.push(k, &sample, &error);
        }
        let got = sd.finish();
        let untils = [249, 449, 449, 649, 900];
        for ((&(a, b), until), got) in mids.iter().zip(untils).zip(&got) {
            let v = reference(&full, &model, (a, b, until));
            let want = libm::sqrt(
                u.x() * u.x() * v[0][0] + 2.0 * u.x() * u.y() * v[0][1] + u.y() * u.y() * v[1][1],
            );
            let got = got.expect("an SD");
            assert_eq!((got.sensor_m, got.noise_m), (0.0, 0.0));
            let got = got.filter_m.expect("asked for");
            // Same mathematics in another order (3 tracked states, the
            // 6-state block, the information form of the update): rounding
            // of ≈ 1e-4 m quantities.
            assert!(
                (got - want).abs() <= 1e-9 * want.max(1e-6) + 1e-12,
                "{a}..{b}: {got:e} vs {want:e}"
            );
            // A real uncertainty: millimetres to centimetres over a 1 s
            // swing at these noise densities, not the unbounded
            // Var(δp_b) (the filter's own, grown since sample 0).
            assert!(want > 1e-4 && want < 0.2, "{a}..{b}: {want}");
            let absolute = libm::sqrt(full[b].2[0][0]);
            assert!(want < absolute, "{want} vs {absolute}");
        }
    }

    /// The premise of the trackers' triangular prediction of `Var(w)`:
    /// the filter's P_vv and every tracker's `Var(w)` are exactly
    /// symmetric at every sample (bit for bit), so the mirrored upper
    /// triangle has the bits the full 3×3 loop had. And the SD without
    /// the filter's own part (the pipeline's: trackers stop at their pin)
    /// has the same bits in its noise and sensor parts as with it.
    #[test]
    fn the_increments_variance_and_the_filters_vv_block_stay_bitwise_symmetric() {
        let n = 1300;
        let (acc, gyr, sigma) = inputs(n);
        let ks = KalmanSettings::default();
        let mut f = ZuptKalman::new(&ks, FS, Quat::IDENTITY, acc[0], gyr[0]).unwrap();
        let model = f.model();
        let stances: Vec<Stance> = (0..7)
            .map(|j| Stance { start: 200 * j, end: 200 * j + 50, instant: 200 * j + 25 })
            .collect();
        let mids = [(25, 225), (225, 425), (425, 625), (625, 825)];
        let class = SensorErrorClass::default();
        let mut sd = StrideLengthSd::new(&mids, &stances, n, &class).with_filter_sd();
        let mut lean = StrideLengthSd::new(&mids, &stances, n, &class);
        let bits = |m: &Mat<3, 3>| -> bool {
            (0..3).all(|i| (0..3).all(|j| m[i][j].to_bits() == m[j][i].to_bits()))
        };
        let mut checked = 0;
        for k in 0..n {
            let step = if k > 0 { f.propagate(acc[k], gyr[k]) } else { Step::default() };
            let update = sigma[k].map_or([0.0; N], |s| f.zero_velocity(s));
            let r = f.record(step.force_m_s2(), update, sigma[k].is_some());
            let vv: Mat<3, 3> = core::array::from_fn(|i| core::array::from_fn(|j| r.covariance[i][j]));
            assert!(bits(&vv), "P_vv at {k}: {vv:?}");
            let sample = TrajectorySample {
                orientation: r.orientation,
                linear_acc_m_s2: r.orientation.rotate(acc[k]) - Vec3::Z * STANDARD_GRAVITY_M_S2,
                velocity_m_s: r.velocity_m_s,
                position_m: Vec3::new(0.01 * k as f64, 0.0, 0.0),
                zero_velocity: r.zero_velocity,
            };
            let error = SampleError { record: &r, model, sigma_m_s: sigma[k] };
            sd.push(k, &sample, &error);
            lean.push(k, &sample, &error);
            for t in &sd.active {
                assert!(bits(&t.var), "Var(w) at {k}: {:?}", t.var);
                checked += usize::from(t.var[0][1] != 0.0);
            }
        }
        // Off-diagonal terms that are not zero were compared.
        assert!(checked > 500, "{checked}");
        let (full, lean) = (sd.finish(), lean.finish());
        assert_eq!(full.len(), 4);
        for (f, l) in full.iter().zip(&lean) {
            let (f, l) = (f.expect("an SD"), l.expect("an SD"));
            assert!(f.filter_m.is_some_and(|x| x > 0.0) && l.filter_m.is_none(), "{f:?} {l:?}");
            assert!(f.noise_m > 0.0 && f.sensor_m > 0.0, "{f:?}");
            assert_eq!(f.noise_m.to_bits(), l.noise_m.to_bits(), "{f:?} {l:?}");
            assert_eq!(f.sensor_m.to_bits(), l.sensor_m.to_bits(), "{f:?} {l:?}");
        }
    }
}

#[cfg(test)]
mod sensor_tests {
    use super::*;
    use crate::math::Quat;
    use crate::sensor::STANDARD_GRAVITY_M_S2;
    use crate::strides::eskf::KalmanSettings;

    /// A foot-like swing every second: pitch out and back (±1 rad about y),
    /// a forward push and brake, 0.3 s stances (σ_v = 1 cm/s).
    fn inputs(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<Option<f64>>) {
        let g = STANDARD_GRAVITY_M_S2;
        let (mut acc, mut gyr, mut sigma) = (Vec::new(), Vec::new(), Vec::new());
        let mut q = Quat::IDENTITY;
        let mut last = Vec3::ZERO;
        for k in 0..n {
            let t = (k % 200) as f64 / 200.0;
            let stance = t < 0.3;
            let s = (t - 0.3) / 0.7;
            let w = if stance { 0.0 } else { 6.0 * libm::sin(2.0 * core::f64::consts::PI * s) };
            let a_fwd = if stance { 0.0 } else { 8.0 * libm::sin(2.0 * core::f64::consts::PI * s) };
            let omega = Vec3::new(0.3 * w, w, 0.1 * w);
            // The filter's own mechanisation (the trapezoid rate), so the
            // unperturbed run sees consistent signals: its stance updates
            // find (nearly) nothing to correct.
            let mean = (last + omega) * (0.5 / 200.0);
            if let Some(axis) = mean.normalized() {
                q = q.mul(Quat::from_axis_angle(axis, mean.norm())).normalized();
            }
            last = omega;
            let f_g = Vec3::new(a_fwd, 0.2 * a_fwd, g + 0.5 * a_fwd);
            acc.push(q.conjugate().rotate(f_g));
            gyr.push(omega);
            sigma.push(stance.then_some(0.01));
        }
        (acc, gyr, sigma)
    }

    /// The smoothed stride lengths `‖(p_b − p_a)_xy‖` of the Kalman
    /// trajectory (`estimate_each_restoring_with_error`, the batch's) and
    /// the SD for `class`, for the strides between consecutive stances.
    fn smoothed(
        acc: &[Vec3],
        gyr: &[Vec3],
        sigma: &[Option<f64>],
        stances: &[Stance],
        class: &SensorErrorClass,
    ) -> Vec<(f64, LengthSd)> {
        use crate::stance::{StanceDetection, VelocitySigmas};
        use crate::strides::clipping::GyroClipping;
        use crate::strides::eskf::driver::estimate_each_restoring_with_error;
        let n = acc.len();
        let mut series = crate::sensor::ImuSeries {
            sample_rate_hz: 200.0,
            acc_m_s2: acc.to_vec(),
            gyr_rad_s: gyr.to_vec(),
        };
        let detection = StanceDetection {
            velocity_sigma_m_s: sigma.iter().copied().collect::<VelocitySigmas>(),
            stances: stances.to_vec(),
        };
        let mids: Vec<(usize, usize)> = stances.windows(2).map(|w| (w[0].instant, w[1].instant)).collect();
        let mut sd = StrideLengthSd::new(&mids, stances, n, class);
        let mut positions = alloc::vec![Vec3::ZERO; n];
        estimate_each_restoring_with_error(
            &mut series,
            &detection,
            &GyroClipping::default(),
            Quat::IDENTITY,
            &KalmanSettings::default(),
            |k, sample, error| {
                positions[k] = sample.position_m;
                sd.push(k, sample, error);
            },
        )
        .unwrap();
        mids.iter()
            .zip(sd.finish())
            .map(|(&(a, b), sd)| {
                let d = positions[b] - positions[a];
                (libm::hypot(d.x(), d.y()), sd.unwrap())
            })
            .collect()
    }

    /// The accelerometer's part of the sensor SD against the smoothed
    /// length's change (measured within 5.1 %: 2.5 % high on the first
    /// stride, 5 % low on the last).
    ///
    /// The gyroscope's part is not checked here: on this idealised swing
    /// (a pitch out and back that never changes sign, so the velocity error
    /// it leaks is one-signed and large) the smoothed length moves by
    /// 0.028, 0.016, 0.011, 0.008, 0.007, 0.007 m per unit of a common gyro
    /// scale over the six strides, the per-swing model says 0.004, 0.043,
    /// 0.057, 0.063, 0.065, 0.066: the forward filter's stance update tilts
    /// its attitude by what it finds, and that tilt, which the model leaves
    /// out (each swing starts level), carries into the next swing. A foot's
    /// pitch changes sign over the swing, and through the whole pipeline on
    /// the simulator the model holds (`siana-lab/tests/sim_length_sd.rs`:
    /// within 9 %).
    #[test]
    fn the_sensor_sd_is_the_smoothed_lengths_change_under_an_accelerometer_scale() {
        let n = 1400;
        let (acc, gyr, sigma) = inputs(n);
        let stances: Vec<Stance> = (0..7)
            .map(|j| Stance { start: 200 * j, end: 200 * j + 60, instant: 200 * j + 30 })
            .collect();
        let eps = 1e-4;
        let class = SensorErrorClass { acc_scale_common_xy: eps, ..SensorErrorClass::NONE };
        let moved_acc: Vec<Vec3> =
            acc.iter().map(|a| Vec3::new(a.x() * (1.0 + eps), a.y() * (1.0 + eps), a.z())).collect();
        let base = smoothed(&acc, &gyr, &sigma, &stances, &class);
        let moved = smoothed(&moved_acc, &gyr, &sigma, &stances, &SensorErrorClass::NONE);
        let gaps: Vec<(f64, f64)> = base
            .iter()
            .zip(&moved)
            .map(|((l0, sd), (l1, _))| ((l1 - l0).abs() / eps, sd.sensor_m / eps))
            .collect();
        // 8 %: the model pins the velocity perfectly at the stance's first
        // update, where the filter's σ_v = 1 cm/s leaves σ²/(P_vv + σ²) ≈
        // 6 % of the swing's velocity error to the stance's later updates;
        // a wrong frame, sign or step is ≥ 50 %.
        assert!(
            gaps.iter().all(|(m, p)| (p - m).abs() <= 0.08 * m.max(1e-3)),
            "|ΔL|/ε measured vs predicted, m: {gaps:?}"
        );
    }
}
