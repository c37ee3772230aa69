//! The right foot's motion: a rigid rear/mid-foot carrying the sensor,
//! C³ in position and orientation, evaluated as jets (value, first and
//! second time derivative).
//!
//! Per stride: first contact of the heel (or mid-foot) with the sole still
//! moving; the heel's deceleration into the compressing sole; rotation
//! about the heel to foot-flat (heel rocker); stillness; heel rise about
//! the metatarsal heads (forefoot rocker) to toe-off; swing. Pitch follows
//! one C² quintic-Hermite spline through key frames (foot flat and heel
//! rise have zero rate and acceleration, so the pivot can switch there).
//! The swing position is a quintic Hermite between the exact toe-off and
//! landing states plus C² bumps for ground clearance and lateral sway;
//! roll, yaw sway and turns are C² bumps and smoothsteps that vanish with
//! their first two derivatives at toe-off and landing.

use core::ops::Mul;

use siana_core::math::{Quat, Vec3};

use super::gait::{LandingKnots, Plan, Template};
use super::impacts::{Burst, Side};
use super::jet::{smoothstep, Bump, Hermite7, JQuat, JVec3, Jet};
use super::settings::{FootGeometry, SimulationSettings};
use rand_xoshiro::Xoshiro256PlusPlus;

const X_AXIS: Vec3 = Vec3::new(1.0, 0.0, 0.0);
/// Heel acceleration at first contact (down, forward), m/s²: still falling
/// and decelerating forward.
const TOUCH_ACCEL_DOWN_M_S2: f64 = 5.0;
const TOUCH_ACCEL_BACK_M_S2: f64 = 10.0;

/// A pitch key frame: time, angle, rate; `flat` frames also have zero
/// acceleration and jerk, the others take them from their neighbours
/// (central differences of rate, then of acceleration, as a Catmull–Rom
/// spline does for slopes).
#[derive(Debug, Clone, Copy)]
struct Knot {
    t: f64,
    theta: f64,
    rate: f64,
    flat: bool,
    /// The rate's extreme: zero acceleration and jerk (a forefoot contact,
    /// where the ground reverses the rotation: the reversal starts at
    /// contact, not in the air before it, as neighbours' central
    /// differences would have it).
    extreme: bool,
}

impl Knot {
    fn flat(t: f64) -> Knot {
        Knot {
            t,
            theta: 0.0,
            rate: 0.0,
            flat: true,
            extreme: false,
        }
    }
    fn new(t: f64, theta: f64, rate: f64) -> Knot {
        Knot {
            t,
            theta,
            rate,
            flat: false,
            extreme: false,
        }
    }
    fn extreme(t: f64, theta: f64, rate: f64) -> Knot {
        Knot {
            extreme: true,
            ..Knot::new(t, theta, rate)
        }
    }
}

/// Foot pitch about its medio-lateral axis (+ = toes up), C³ in time.
#[derive(Debug, Clone)]
struct PitchSpline {
    segments: Vec<Hermite7>,
}

impl PitchSpline {
    fn new(knots: &[Knot]) -> PitchSpline {
        let n = knots.len();
        let central = |values: &[f64], i: usize| {
            if knots[i].flat || knots[i].extreme {
                return 0.0;
            }
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if knots[b].t > knots[a].t {
                (values[b] - values[a]) / (knots[b].t - knots[a].t)
            } else {
                0.0
            }
        };
        let rates: Vec<f64> = knots.iter().map(|k| k.rate).collect();
        let accels: Vec<f64> = (0..n).map(|i| central(&rates, i)).collect();
        let jerks: Vec<f64> = (0..n).map(|i| central(&accels, i)).collect();
        let jet = |i: usize| Jet {
            v: knots[i].theta,
            d1: rates[i],
            d2: accels[i],
            d3: jerks[i],
        };
        let segments = (0..n.saturating_sub(1))
            .map(|i| Hermite7::between(knots[i].t, jet(i), knots[i + 1].t, jet(i + 1)))
            .collect();
        PitchSpline { segments }
    }

    /// Constant (flat foot, zero rate) before the first and after the last knot.
    fn eval(&self, t: Jet) -> Jet {
        let i = self.segments.partition_point(|s| s.t0_s <= t.v);
        match i {
            0 => Jet::constant(self.segments.first().map_or(0.0, |s| s.ends[0])),
            _ if i == self.segments.len()
                && t.v >= self.segments[i - 1].t0_s + self.segments[i - 1].h_s =>
            {
                Jet::constant(self.segments[i - 1].ends[4])
            }
            _ => self.segments[i - 1].eval(t),
        }
    }
}

/// One ground contact of the right foot.
#[derive(Debug, Clone)]
struct Contact {
    /// First contact (−∞ for the initial standing).
    t_ic: f64,
    /// End of the sole's compression: the heel is still from here.
    t_loaded: f64,
    /// Heel rise start: the pivot moves to the forefoot (+∞ for the last contact).
    t_heel_rise: f64,
    /// A forefoot landing: the compression is the metatarsal heads', and
    /// the foot pivots there until foot flat `t_flat` (the heel drop).
    ball_first: bool,
    t_flat: f64,
    /// Toe-off (+∞ for the last contact).
    t_to: f64,
    /// Loaded heel position (z = 0), heading of progression (rad, 0 = +Y,
    /// + = left) and of the foot (progression − toe-out).
    heel: Vec3,
    heading: f64,
    foot_heading: f64,
    /// Heel position during the compression `[t_ic, t_loaded]`.
    compression: Option<[Hermite7; 3]>,
}

/// The flight of the foot between two contacts.
#[derive(Debug, Clone)]
struct Swing {
    t0: f64,
    t1: f64,
    base: [Hermite7; 3],
    heading0: f64,
    heading1: f64,
    lift_m: f64,
    /// Horizontal distance travelled, m.
    length_m: f64,
    lateral_m: f64,
    roll: f64,
    yaw: f64,
    toe_out: f64,
}

const LIFT_EARLY: Bump = Bump { a: 4, b: 7 };
const LIFT_LATE: Bump = Bump { a: 10, b: 4 };
const LIFT_LATE_WEIGHT: f64 = 0.2;
const SWAY: Bump = Bump { a: 4, b: 4 };
const ROLL: Bump = Bump { a: 6, b: 4 };
const YAW: Bump = Bump { a: 4, b: 6 };
/// Flattens the forward-speed profile of the swing: ahead of the
/// minimum-jerk path early, behind it late, so the foot speeds up right
/// after toe-off, cruises, and brakes hard before landing. Peak/mean speed
/// drops from 1.875 to ≈ 1.42 (PyShoe jog: 5 m/s peak for 3.6 m/s mean).
const FLATTEN_EARLY: Bump = Bump { a: 4, b: 8 };
const FLATTEN_LATE: Bump = Bump { a: 8, b: 4 };
const FLATTEN_FRACTION: f64 = 0.07;

/// Rigid-foot kinematics plus landing vibrations; the sensor's exact pose.
#[derive(Debug, Clone)]
pub(crate) struct Motion {
    pitch: PitchSpline,
    contacts: Vec<Contact>,
    swings: Vec<Swing>,
    bursts: Vec<Burst>,
    mounting: JQuat,
    foot: FootGeometry,
}

/// Event times of both feet, s.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Events {
    pub right_ic: Vec<f64>,
    pub right_to: Vec<f64>,
    pub left_ic: Vec<f64>,
    pub left_to: Vec<f64>,
    /// When the last movement has died out, s.
    pub motion_end_s: f64,
}

fn yaw_quat(heading: Jet) -> JQuat {
    JQuat::axis_angle(Vec3::Z, heading)
}

fn heading_dir(heading: f64) -> Vec3 {
    Vec3::new(-heading.sin(), heading.cos(), 0.0)
}

impl Motion {
    /// The sensor's position and orientation (local → global) at `t`.
    pub fn pose(&self, t: Jet) -> (JVec3, JQuat) {
        let (p, q_foot) = self.rigid_pose(t);
        let (mut offset, mut vib) = (JVec3::default(), JQuat::constant(Quat::IDENTITY));
        let first = self.bursts.partition_point(|b| b.t0_s() + 1.0 < t.v);
        for b in self.bursts[first..].iter().take_while(|b| b.t0_s() < t.v) {
            b.apply(t, &mut offset, &mut vib);
        }
        (p + offset, q_foot.mul(self.mounting).mul(vib))
    }

    /// The rigid foot: the sensor point's position and the foot's orientation.
    fn rigid_pose(&self, t: Jet) -> (JVec3, JQuat) {
        let k = self.contacts.partition_point(|c| c.t_ic <= t.v).max(1) - 1;
        let c = &self.contacts[k];
        if t.v < c.t_to || k == self.swings.len() {
            self.contact_pose(c, t)
        } else {
            self.swing_pose(&self.swings[k], t)
        }
    }

    fn contact_pose(&self, c: &Contact, t: Jet) -> (JVec3, JQuat) {
        let q = yaw_quat(Jet::constant(c.foot_heading))
            .mul(JQuat::axis_angle(X_AXIS, self.pitch.eval(t)));
        let from_mtp = self.foot.sensor_m - self.foot.forefoot_m;
        let (pivot, lever) = match &c.compression {
            Some(h) if t.v < c.t_loaded => (
                JVec3(h.map(|h| h.eval(t))),
                if c.ball_first {
                    from_mtp
                } else {
                    self.foot.sensor_m
                },
            ),
            _ if c.ball_first && t.v < c.t_flat => (JVec3::constant(self.mtp(c)), from_mtp),
            _ if t.v < c.t_heel_rise => (JVec3::constant(c.heel), self.foot.sensor_m),
            _ => (JVec3::constant(self.mtp(c)), from_mtp),
        };
        (pivot + q.rotate(JVec3::constant(lever)), q)
    }

    /// The loaded metatarsal heads of a contact (z of the heel).
    fn mtp(&self, c: &Contact) -> Vec3 {
        c.heel + Quat::from_axis_angle(Vec3::Z, c.foot_heading).rotate(self.foot.forefoot_m)
    }

    fn swing_pose(&self, sw: &Swing, t: Jet) -> (JVec3, JQuat) {
        let s = (t - sw.t0) * (1.0 / (sw.t1 - sw.t0));
        let heading = smoothstep(s) * (sw.heading1 - sw.heading0) + sw.heading0;
        // Heading and leg rotation about the vertical, pitch about the swing
        // plane's axis, then the foot's own toe-out and roll.
        // On the ground the foot points `toe_out` off the progression and
        // pivots about its own axes; in mid swing it pitches about the
        // swing plane's axis (the knee's), so the sensor sees the pitch
        // rate partly on its Y axis. `plateau` moves the toe-out from
        // before the pitch to after it and back.
        let plateau = smoothstep(s * 4.0) * smoothstep((Jet::constant(1.0) - s) * 4.0);
        let q = yaw_quat(heading + YAW.eval(s) * sw.yaw)
            .mul(yaw_quat((Jet::constant(1.0) - plateau) * -sw.toe_out))
            .mul(JQuat::axis_angle(X_AXIS, self.pitch.eval(t)))
            .mul(yaw_quat(plateau * -sw.toe_out))
            .mul(JQuat::axis_angle(Vec3::Y, ROLL.eval(s) * sw.roll));
        let lift = (LIFT_EARLY.eval(s) + LIFT_LATE.eval(s) * LIFT_LATE_WEIGHT) * sw.lift_m;
        let sway = SWAY.eval(s) * sw.lateral_m;
        let base = sw.base.map(|h| h.eval(t));
        let ahead =
            (FLATTEN_EARLY.eval(s) - FLATTEN_LATE.eval(s)) * (FLATTEN_FRACTION * sw.length_m);
        // The interpolated path is the sensor's own (near the ankle, the
        // smoothest point of the swinging foot).
        let p = JVec3([
            base[0] + heading.cos() * sway - heading.sin() * ahead,
            base[1] + heading.sin() * sway + heading.cos() * ahead,
            base[2] + lift,
        ]);
        (p, q)
    }

    /// Builds the motion of a plan; draws the impact details from `rng`.
    pub fn build(
        s: &SimulationSettings,
        plan: &Plan,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Motion, Events) {
        let strides = &plan.strides;
        let last = strides[strides.len() - 1];
        // Every landing's key frames: of strides 0..N, then the closing one.
        let landings: Vec<LandingKnots> = strides
            .iter()
            .map(|st| st.template.landing_knots(st.t_ic_s, st.stride_time_s))
            .chain(core::iter::once(
                last.template
                    .landing_knots(plan.final_ic_s, last.stride_time_s),
            ))
            .collect();
        // Pitch key frames.
        let mut knots = vec![Knot::flat(plan.start_heel_rise_s)];
        // Toe-off (after a heel rise starting at `t_hr`), the minimum pitch
        // and the swing's peak dorsiflexion rate, before landing `next`.
        let swing_knots = |knots: &mut Vec<Knot>,
                           tp: &Template,
                           t_hr: f64,
                           t_to: f64,
                           swing_s: f64,
                           stride_s: f64,
                           next: &LandingKnots| {
            let (pitch_to, pitch_min) = tp.push_off_pitches(t_to - t_hr, stride_s);
            knots.push(Knot::new(t_to, pitch_to, tp.rate_to / stride_s));
            let t_min = t_to + tp.min_after_to * stride_s;
            knots.push(Knot::new(t_min, pitch_min, 0.0));
            let t_peak = t_to + tp.peak_rate_at * swing_s;
            let (pitch_peak, rate_peak) = if tp.rise_from_landing {
                // Trapezoid rule over [min, peak] and [peak, landing's
                // first key frame]: the rate that covers the pitch between.
                let (t_l, pitch_l, rate_l) = next.first();
                let (d1, d2) = (t_peak - t_min, t_l - t_peak);
                let rate = (2.0 * (pitch_l - pitch_min) - rate_l * d2) / (d1 + d2);
                (pitch_min + 0.5 * rate * d1, rate)
            } else {
                (tp.pitch_at_peak_rate, tp.peak_rate / stride_s)
            };
            knots.push(Knot::new(t_peak, pitch_peak, rate_peak));
        };
        let first = &strides[0];
        swing_knots(
            &mut knots,
            &first.template,
            plan.start_heel_rise_s,
            plan.start_toe_off_s,
            first.t_ic_s - plan.start_toe_off_s,
            first.stride_time_s,
            &landings[0],
        );
        let mut contacts = vec![Contact {
            t_ic: f64::NEG_INFINITY,
            t_loaded: f64::NEG_INFINITY,
            t_heel_rise: plan.start_heel_rise_s,
            ball_first: false,
            t_flat: f64::NEG_INFINITY,
            t_to: plan.start_toe_off_s,
            heel: Vec3::ZERO,
            heading: 0.0,
            foot_heading: -first.template.toe_out,
            compression: None,
        }];
        let mut events = Events::default();
        events.right_to.push(plan.start_toe_off_s);
        let mut heel = Vec3::ZERO;
        let mut heading = 0.0;
        for (i, st) in strides.iter().enumerate() {
            let tp = &st.template;
            let t = st.t_ic_s;
            // The previous swing covers half a stride when starting from standing.
            let (length, turn) = if i == 0 {
                (0.5 * st.length_m, 0.0)
            } else {
                (strides[i - 1].length_m, strides[i - 1].turn_rad)
            };
            heel += heading_dir(heading + 0.5 * turn) * length + Vec3::Z * (s.grade * length);
            heading += turn;
            let landing = &landings[i];
            let t_ff = t + landing.foot_flat_s;
            push_landing(&mut knots, landing);
            knots.push(Knot::flat(t_ff));
            let t_to = t + st.stance_s;
            let t_hr = (t + tp.heel_rise * st.stride_time_s)
                .min(t_to - 0.08 * st.stride_time_s)
                .max(t_ff + 0.01);
            knots.push(Knot::flat(t_hr));
            swing_knots(
                &mut knots,
                tp,
                t_hr,
                t_to,
                st.stride_time_s - st.stance_s,
                st.stride_time_s,
                &landings[i + 1],
            );
            contacts.push(landing_contact(
                tp, &s.foot, t, t_ff, t_hr, t_to, heel, heading,
            ));
            events.right_ic.push(t);
            events.right_to.push(t_to);
        }
        // The landing that closes the last stride, then standing.
        let tp = &last.template;
        heel += heading_dir(heading + 0.5 * last.turn_rad) * last.length_m
            + Vec3::Z * (s.grade * last.length_m);
        heading += last.turn_rad;
        let landing = &landings[strides.len()];
        let t_ff = plan.final_ic_s + landing.foot_flat_s;
        push_landing(&mut knots, landing);
        knots.push(Knot::flat(t_ff));
        contacts.push(landing_contact(
            tp,
            &s.foot,
            plan.final_ic_s,
            t_ff,
            f64::INFINITY,
            f64::INFINITY,
            heel,
            heading,
        ));
        events.right_ic.push(plan.final_ic_s);

        // Left foot: lands a step after each right landing; its swing is as long as the right's.
        for st in strides {
            let ic = st.t_ic_s + st.step_time_s;
            events.left_ic.push(ic);
            events.left_to.push(ic - (st.stride_time_s - st.stance_s));
        }
        let closing = plan.final_ic_s + 0.5 * last.stride_time_s;
        events.left_ic.push(closing);
        events
            .left_to
            .push(closing - (last.stride_time_s - last.stance_s));
        events.motion_end_s = t_ff.max(closing) + 0.15;

        let mut motion = Motion {
            pitch: PitchSpline::new(&knots),
            contacts,
            swings: Vec::new(),
            bursts: Vec::new(),
            mounting: JQuat::constant(s.mounting.quaternion()),
            foot: s.foot,
        };
        motion.swings = build_swings(&motion, plan);
        motion.bursts = build_bursts(s, plan, &events, rng);
        (motion, events)
    }
}

/// The landing's pitch key frames before foot flat: the pitch's peak (when
/// it precedes IC), IC, the slap's peak rate. A contact that reverses the
/// rotation (the slap turns the other way than the foot arrives) is the
/// rate's extreme.
fn push_landing(knots: &mut Vec<Knot>, l: &LandingKnots) {
    if let Some((t, theta)) = l.zero_fall {
        knots.push(Knot::new(t, theta, 0.0));
    }
    let reverses = l.slap.is_some_and(|(_, _, rate)| rate * l.ic.2 < 0.0);
    knots.push(match reverses {
        true => Knot::extreme(l.ic.0, l.ic.1, l.ic.2),
        false => Knot::new(l.ic.0, l.ic.1, l.ic.2),
    });
    if let Some((t, theta, rate)) = l.slap {
        knots.push(Knot::new(t, theta, rate));
    }
}

/// A landing contact: the heel (the metatarsal heads, `ball_first`)
/// touches the ground with the sole unloaded and is stopped by its
/// compression within `compression_s`.
#[allow(clippy::too_many_arguments)]
fn landing_contact(
    tp: &Template,
    foot: &FootGeometry,
    t_ic: f64,
    t_ff: f64,
    t_hr: f64,
    t_to: f64,
    heel: Vec3,
    heading: f64,
) -> Contact {
    let dur = tp.compression_s.min(0.7 * (t_ff - t_ic));
    let fwd = heading_dir(heading);
    let v = fwd * tp.touch_forward_m_s + Vec3::Z * -tp.touch_down_m_s;
    let a = fwd * -TOUCH_ACCEL_BACK_M_S2 + Vec3::Z * -TOUCH_ACCEL_DOWN_M_S2;
    let foot_heading = heading - tp.toe_out;
    let loaded = match tp.ball_first {
        true => heel + Quat::from_axis_angle(Vec3::Z, foot_heading).rotate(foot.forefoot_m),
        false => heel,
    };
    // Displacement from touch to loaded: v·Δ/2 stops the contact point
    // without overshoot (velocity keeps its sign); zero jerk at both ends
    // lets the force build up smoothly.
    let d = v * (0.5 * dur) + a * (dur * dur / 12.0);
    let touch = loaded - d;
    let compression = [0, 1, 2].map(|i| Hermite7 {
        t0_s: t_ic,
        h_s: dur,
        ends: [touch.0[i], v.0[i], a.0[i], 0.0, loaded.0[i], 0.0, 0.0, 0.0],
    });
    Contact {
        t_ic,
        t_loaded: t_ic + dur,
        t_heel_rise: t_hr,
        ball_first: tp.ball_first,
        t_flat: t_ff,
        t_to,
        heel,
        heading,
        foot_heading,
        compression: Some(compression),
    }
}

fn build_swings(m: &Motion, plan: &Plan) -> Vec<Swing> {
    (0..m.contacts.len() - 1)
        .map(|k| {
            let (c0, c1) = (&m.contacts[k], &m.contacts[k + 1]);
            // Clearance above the higher of the two stances (on a grade).
            let z_flat = m.foot.sensor_m.z() + c0.heel.z().max(c1.heel.z());
            let (t0, t1) = (c0.t_to, c1.t_ic);
            let (f0, f1) = (
                m.contact_pose(c0, Jet::time(t0)).0,
                m.contact_pose(c1, Jet::time(t1)).0,
            );
            let base = [0, 1, 2].map(|i| Hermite7::between(t0, f0.0[i], t1, f1.0[i]));
            // Swing 0 starts from standing; swing k ≥ 1 belongs to stride k − 1.
            let st = &plan.strides[k.saturating_sub(1)];
            let tp = &st.template;
            let d = f1.value() - f0.value();
            let mut swing = Swing {
                t0,
                t1,
                base,
                heading0: c0.heading,
                heading1: c1.heading,
                lift_m: 0.0,
                length_m: d.x().hypot(d.y()),
                lateral_m: 0.015 * tp.swing_height_m / 0.1,
                roll: tp.swing_roll,
                yaw: tp.swing_yaw,
                toe_out: tp.toe_out,
            };
            // The sensor height is linear in the lift: z(s) = z₀(s) + lift·b(s).
            // Choose the lift that makes the highest point `swing_height_m` above flat.
            let samples: Vec<(f64, f64)> = (1..64)
                .map(|j| {
                    let s = Jet::constant(j as f64 / 64.0);
                    let z0 = m
                        .swing_pose(&swing, Jet::constant(t0 + s.v * (t1 - t0)))
                        .0
                         .0[2]
                        .v;
                    (
                        z0,
                        LIFT_EARLY.eval(s).v + LIFT_LATE_WEIGHT * LIFT_LATE.eval(s).v,
                    )
                })
                .collect();
            let highest = |lift: f64| {
                samples
                    .iter()
                    .map(|(z0, b)| z0 + lift * b)
                    .fold(f64::MIN, f64::max)
                    - z_flat
            };
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if highest(mid) < st.swing_height_m {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            swing.lift_m = lo;
            swing
        })
        .collect()
}

fn build_bursts(
    s: &SimulationSettings,
    plan: &Plan,
    ev: &Events,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<Burst> {
    let mut bursts = Vec::new();
    let n = plan.strides.len();
    // No landing vibrations at a zero scale (the strap's wobble is apart).
    let (right, left) = match s.impact_scale > 0.0 {
        true => (ev.right_ic.as_slice(), ev.left_ic.as_slice()),
        false => (&[][..], &[][..]),
    };
    for (i, &t) in right.iter().enumerate() {
        let st = &plan.strides[i.min(n - 1)];
        let gain = s.impact_scale * st.right_gain;
        let tp = &st.template;
        bursts.push(Burst::new(
            Side::Right,
            t + tp.right_impact_delay_s,
            (tp.right_impact_m_s2 * gain, tp.right_impact_rad_s * gain),
            s.vibration_frequency_scale,
            rng,
        ));
    }
    for (i, &t) in left.iter().enumerate() {
        let st = &plan.strides[i.min(n - 1)];
        let gain = s.impact_scale * st.left_gain;
        let tp = &st.template;
        bursts.push(Burst::new(
            Side::Left,
            t,
            (tp.left_impact_m_s2 * gain, tp.left_impact_rad_s * gain),
            s.vibration_frequency_scale,
            rng,
        ));
    }
    // Drawn after the landings' bursts, so a tight strap's recording is
    // unchanged by the option.
    if let Some(strap) = &s.strap {
        for &t in &ev.right_ic {
            bursts.push(Burst::strap(t, strap.amplitude_m, strap.frequency_hz, rng));
        }
    }
    bursts.sort_by(|a, b| a.t0_s().total_cmp(&b.t0_s()));
    bursts
}
