//! Errors of the core. Each names the parameter or input it is about.
//!
//! Allocation-free (issue 20): a message is static text with numbers, so
//! the streaming driver and its settings checks need no allocator. A
//! [`Reason`] is up to [`MAX_PARTS`] static parts whose `{}` / `{:.N}` placeholders
//! take, in order, up to [`MAX_ARGS`] numbers; it prints exactly what
//! `format!` printed from the same template (an integer below 2^53 stored
//! as `f64` prints as the integer).

use core::fmt;

use crate::math::STANDARD_GRAVITY_M_S2;

/// Numbers one message can carry.
pub const MAX_ARGS: usize = 12;

/// Why a stage refused its settings or its input.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// A setting is out of its valid range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting { name: &'static str, reason: Reason },
    /// The input cannot be processed (too short, non-finite, no rest, …).
    #[error("invalid input: {0}")]
    InvalidInput(Reason),
    /// No still period to calibrate from (numbers only: what was looked for
    /// and what was seen instead).
    #[error("invalid input: {0}")]
    NoRest(NoRestFound),
}

/// A message: static text parts, printed in order, and the numbers their
/// placeholders print.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reason {
    parts: [&'static str; MAX_PARTS],
    args: [f64; MAX_ARGS],
    n_args: u8,
}

/// Text parts one message can carry (its contexts included).
pub const MAX_PARTS: usize = 8;

impl Reason {
    /// Static text without numbers.
    pub const fn text(text: &'static str) -> Reason {
        let mut parts = [""; MAX_PARTS];
        parts[0] = text;
        Reason {
            parts,
            args: [0.0; MAX_ARGS],
            n_args: 0,
        }
    }

    /// A template whose `{}` / `{:.N}` placeholders print `args` in order.
    pub fn with(template: &'static str, args: &[f64]) -> Reason {
        Reason::text(template).then(&[], args)
    }

    fn used_parts(&self) -> usize {
        self.parts
            .iter()
            .rposition(|p| !p.is_empty())
            .map_or(0, |i| i + 1)
    }

    /// Appends parts and their numbers (parts past [`MAX_PARTS`] and numbers
    /// past [`MAX_ARGS`] are dropped; a placeholder without its number
    /// prints `?`).
    pub fn then(mut self, parts: &[&'static str], args: &[f64]) -> Reason {
        let used = self.used_parts();
        for (slot, p) in self.parts[used.min(MAX_PARTS)..].iter_mut().zip(parts) {
            *slot = p;
        }
        for &a in args {
            if usize::from(self.n_args) < MAX_ARGS {
                self.args[usize::from(self.n_args)] = a;
                self.n_args += 1;
            }
        }
        self
    }

    /// Puts parts and their numbers in front (where it happened).
    pub fn prefix(self, parts: &[&'static str], args: &[f64]) -> Reason {
        let own_parts = &self.parts[..self.used_parts()];
        let own_args = &self.args[..usize::from(self.n_args)];
        Reason {
            parts: [""; MAX_PARTS],
            args: [0.0; MAX_ARGS],
            n_args: 0,
        }
        .then(parts, args)
        .then(own_parts, own_args)
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut next = 0usize;
        let mut arg = || {
            let a = self.args[..usize::from(self.n_args)].get(next).copied();
            next += 1;
            a
        };
        for part in self.parts {
            let mut rest = part;
            while let Some(open) = rest.find('{') {
                f.write_str(&rest[..open])?;
                let tail = &rest[open..];
                let close = tail.find('}');
                let spec = close.map(|c| &tail[1..c]);
                let precision = match spec {
                    Some("") => Some(None),
                    Some(s) => s
                        .strip_prefix(":.")
                        .and_then(|p| p.parse::<usize>().ok())
                        .map(Some),
                    None => None,
                };
                match (precision, close) {
                    (Some(p), Some(c)) => {
                        match (arg(), p) {
                            (Some(v), None) => write!(f, "{v}")?,
                            (Some(v), Some(p)) => write!(f, "{v:.p$}")?,
                            (None, _) => f.write_str("?")?,
                        }
                        rest = &tail[c + 1..];
                    }
                    // Not a placeholder: a literal brace.
                    _ => {
                        f.write_str("{")?;
                        rest = &tail[1..];
                    }
                }
            }
            f.write_str(rest)?;
        }
        Ok(())
    }
}

impl CoreError {
    /// A setting refused with static text.
    pub fn setting(name: &'static str, reason: &'static str) -> Self {
        CoreError::InvalidSetting {
            name,
            reason: Reason::text(reason),
        }
    }
    /// A setting refused with a template and its numbers ([`Reason::with`]).
    pub fn setting_with(name: &'static str, template: &'static str, args: &[f64]) -> Self {
        CoreError::InvalidSetting {
            name,
            reason: Reason::with(template, args),
        }
    }
    /// Input refused with static text.
    pub fn input(reason: &'static str) -> Self {
        CoreError::InvalidInput(Reason::text(reason))
    }
    /// Input refused with a template and its numbers ([`Reason::with`]).
    pub fn input_with(template: &'static str, args: &[f64]) -> Self {
        CoreError::InvalidInput(Reason::with(template, args))
    }

    fn map(self, f: impl FnOnce(Reason) -> Reason) -> Self {
        match self {
            CoreError::InvalidSetting { name, reason } => CoreError::InvalidSetting {
                name,
                reason: f(reason),
            },
            CoreError::InvalidInput(reason) => CoreError::InvalidInput(f(reason)),
            // Its message is its own numbers: no context is added.
            other @ CoreError::NoRest(_) => other,
        }
    }

    /// Appends parts to the message ([`Reason::then`]).
    pub fn then(self, parts: &[&'static str], args: &[f64]) -> Self {
        self.map(|r| r.then(parts, args))
    }

    /// Prefixes the message with where it happened (`"{context}: "`),
    /// keeping its kind and setting name.
    pub fn with_context(self, context: &'static str) -> Self {
        self.map(|r| r.prefix(&[context, ": "], &[]))
    }

    /// Prefixes the message with parts and numbers ([`Reason::prefix`]).
    pub fn prefix(self, parts: &[&'static str], args: &[f64]) -> Self {
        self.map(|r| r.prefix(parts, args))
    }

    /// Settings validation shared by the stages: every `(name, value)` must
    /// be a finite number above zero; the first that is not is named.
    pub fn require_positive(values: &[(&'static str, f64)]) -> Result<(), CoreError> {
        match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            Some(&(name, v)) => Err(CoreError::setting_with(
                name,
                "must be a positive number, got {}",
                &[v],
            )),
            None => Ok(()),
        }
    }
}

/// What the rest search ([`crate::calibration::rest`]) saw where it found
/// no rest (numbers only, for [`CoreError::NoRest`]; `f32`, to keep the error small).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoRestFound {
    /// The rest looked for: at least this long, s …
    pub min_duration_s: f32,
    /// … starting within this time of the beginning, s.
    pub max_start_s: f32,
    /// The longest run of still windows there, `(start_s, length_s)`.
    pub longest_s: Option<(f32, f32)>,
    /// The quietest window: RMS ω and a deviations (rad/s, m/s²) and the
    /// bounds they were held to.
    pub quietest: Option<(f32, f32)>,
    pub bounds: (f32, f32),
    /// A quiet window read this ‖a‖, m/s², not 1 g (unit or saturation).
    pub off_gravity_m_s2: Option<f32>,
    /// A quiet window read this steady ‖ω‖, rad/s (unit or saturation).
    pub steady_rate_rad_s: Option<f32>,
    /// Why no calibration from the gait itself was possible either
    /// ([`crate::calibration::gait`]), when it was tried.
    pub gait: Option<&'static str>,
}

impl core::fmt::Display for NoRestFound {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "no rest found: looked for at least {:.2} s of stillness starting within the first {:.1} s \
             (RMS deviation of ω <= {:.3} rad/s and of a <= {:.3} m/s² in every window: the sensors' \
             noise; their offsets and scale do not matter)",
            self.min_duration_s, self.max_start_s, self.bounds.0, self.bounds.1,
        )?;
        match (self.longest_s, self.quietest) {
            (Some((at, len)), _) => write!(
                f,
                "; the longest still run was {len:.2} s at {at:.2} s"
            )?,
            (None, Some((w, a))) => write!(
                f,
                "; the foot moves throughout: the quietest window varied by {w:.3} rad/s and {a:.3} m/s²"
            )?,
            (None, None) => {}
        }
        if let Some(g) = self.off_gravity_m_s2 {
            write!(
                f,
                "; quiet windows read ‖a‖ = {g:.3} m/s² ({:.2} g), which no accelerometer offset or \
                 scale explains: check the accelerometer unit (or a saturated accelerometer)",
                g / STANDARD_GRAVITY_M_S2 as f32
            )?;
        }
        if let Some(r) = self.steady_rate_rad_s {
            write!(
                f,
                "; quiet windows read a steady ‖ω‖ = {r:.2} rad/s ({:.0} °/s), beyond any gyro \
                 zero-rate offset (±20 °/s per axis): check the gyroscope unit (deg/s read as \
                 rad/s?) or a saturated gyro axis",
                r.to_degrees()
            )?;
        }
        if let Some(why) = self.gait {
            write!(f, "; nor could the gait calibrate the sensor: {why}")?;
        }
        write!(
            f,
            "; give the rest period explicitly with --rest START_S:END_S, or reuse a saved \
             calibration with --calibration FILE (from `siana calibrate`)"
        )
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use alloc::format;
    use alloc::string::ToString;

    #[test]
    fn prints_what_format_printed() {
        let (n, k, x) = (4000usize, 3usize, 0.052_f64);
        let e = CoreError::input_with(
            "the rest has {} samples, needs {} ({:.3} rad/s, {}) {not a placeholder}",
            &[n as f64, k as f64, x, -0.5],
        );
        assert_eq!(
            e.to_string(),
            format!("invalid input: the rest has {n} samples, needs {k} ({x:.3} rad/s, -0.5) {{not a placeholder}}")
        );
        let e = CoreError::setting_with("rate", "got {}", &[f64::NAN])
            .then(&["; and {:.1} s"], &[2.31])
            .prefix(&["A_x", " high-pass at its {}th percentile: "], &[99.0])
            .with_context("D_o (right landing)");
        assert_eq!(
            e.to_string(),
            "invalid setting `rate`: D_o (right landing): A_x high-pass at its 99th percentile: got NaN; and 2.3 s"
        );
        // Missing numbers print `?`, never panic.
        assert_eq!(
            CoreError::input_with("{} and {}", &[1.0]).to_string(),
            "invalid input: 1 and ?"
        );
    }
}
