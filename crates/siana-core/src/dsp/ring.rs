//! A ring buffer sized at compile time, addressed by absolute sample
//! index: the bounded history of a streaming driver.
//!
//! The accessors are `#[inline(always)]`: a few instructions each on the
//! stream's per-sample path, which the firmware's size build (opt-level
//! "s", scripts/mcu.sh) otherwise calls out of line.

/// The last `N` values pushed, addressed by their absolute sample index.
#[derive(Debug, Clone)]
pub struct Ring<T: Copy, const N: usize> {
    buf: [T; N],
    /// Index of the next value to push (= values pushed so far).
    next: u64,
    /// Its slot, `next % N`, kept to avoid a division per access.
    pos: usize,
}

impl<T: Copy, const N: usize> Ring<T, N> {
    pub fn new(fill: T) -> Self {
        Ring {
            buf: [fill; N],
            next: 0,
            pos: 0,
        }
    }
    #[inline(always)]
    pub fn push(&mut self, v: T) {
        if N > 0 {
            self.buf[self.pos] = v;
            self.pos = if self.pos + 1 == N { 0 } else { self.pos + 1 };
        }
        self.next += 1;
    }
    /// Absolute index of the next push.
    #[inline(always)]
    pub fn next_index(&self) -> u64 {
        self.next
    }
    /// Oldest absolute index still held.
    #[inline(always)]
    pub fn oldest(&self) -> u64 {
        self.next.saturating_sub(N as u64)
    }
    #[inline(always)]
    pub fn holds(&self, k: u64) -> bool {
        k < self.next && k >= self.oldest()
    }
    /// The slot of a held index: `back` = 1..=N samples before `next`.
    #[inline(always)]
    fn slot(&self, k: u64) -> usize {
        let back = (self.next - k) as usize;
        if self.pos >= back {
            self.pos - back
        } else {
            self.pos + N - back
        }
    }
    /// The value pushed `n` pushes before the newest (`back(0)`: the
    /// newest), if held: [`get`](Self::get)`(next − 1 − n)` without the
    /// 64-bit index arithmetic (a 32-bit core's per-sample reads at fixed
    /// delays).
    #[inline(always)]
    pub fn back(&self, n: usize) -> Option<&T> {
        let held = if self.next < N as u64 { self.next as usize } else { N };
        if n >= held {
            return None;
        }
        let i = if self.pos > n { self.pos - 1 - n } else { self.pos + N - 1 - n };
        Some(&self.buf[i])
    }
    /// Starts the absolute indices again at 0, the next push at slot
    /// `pos` (modulo `N`), keeping the stored values (they are no longer
    /// held: a stream's raw samples in its history's memory, replayed
    /// from `pos`, `calibration::stream_gait`).
    pub fn restart_at(&mut self, pos: usize) {
        self.next = 0;
        self.pos = if N > 0 { pos % N } else { 0 };
    }
    /// The value in slot `pos` (modulo `N`), held or not.
    pub fn at_slot(&self, pos: usize) -> &T {
        &self.buf[pos % N]
    }
    /// `f` on the indices `first..=last` and their values, in order,
    /// while it gives `Some`: `None` if it gave `None` or the ring does not
    /// hold them all (then `f` is called on none). Slot after slot: no
    /// range check or 64-bit index arithmetic per value.
    #[inline(always)]
    pub fn try_each(&self, first: u64, last: u64, mut f: impl FnMut(u64, &T) -> Option<()>) -> Option<()> {
        if last < first {
            return Some(());
        }
        if !(self.holds(first) && self.holds(last)) {
            return None;
        }
        // Held, so at most N ≤ 2³² − 1 of them.
        let count = (last - first) as u32 + 1;
        for (n, i) in (0..count).zip(self.slots_from(first)) {
            f(first + u64::from(n), &self.buf[i])?;
        }
        Some(())
    }

    /// `f` on each value of `first..=last` the ring holds, in order:
    /// `for k in first..=last { if let Some(x) = get_mut(k) { f(x) } }`
    /// slot after slot (the held indices are one run).
    #[inline(always)]
    pub fn each_held_mut(&mut self, first: u64, last: u64, mut f: impl FnMut(&mut T)) {
        if let Some((lo, hi)) = self.held_part(first, last) {
            let count = (hi - lo) as u32 + 1;
            for (_, i) in (0..count).zip(self.slots_from(lo)) {
                f(&mut self.buf[i]);
            }
        }
    }

    /// The held part of `first..=last`, if any.
    #[inline(always)]
    fn held_part(&self, first: u64, last: u64) -> Option<(u64, u64)> {
        let lo = first.max(self.oldest());
        let hi = last.min(self.next.checked_sub(1)?);
        (lo <= hi).then_some((lo, hi))
    }

    /// The slots of the held index `first` and those after it, in order
    /// (wrapping at `N`).
    #[inline(always)]
    fn slots_from(&self, first: u64) -> impl Iterator<Item = usize> {
        let mut i = self.slot(first);
        core::iter::repeat_with(move || {
            let s = i;
            i = if i + 1 == N { 0 } else { i + 1 };
            s
        })
    }

    #[inline(always)]
    pub fn get(&self, k: u64) -> Option<&T> {
        self.holds(k).then(|| &self.buf[self.slot(k)])
    }
    #[inline(always)]
    pub fn get_mut(&mut self, k: u64) -> Option<&mut T> {
        if self.holds(k) {
            let i = self.slot(k);
            Some(&mut self.buf[i])
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn back_is_get_from_the_newest() {
        let mut r: Ring<u32, 5> = Ring::new(0);
        for v in 0..13u32 {
            r.push(v);
            let next = r.next_index();
            for n in 0..7usize {
                let k = next.checked_sub(1 + n as u64);
                assert_eq!(r.back(n), k.and_then(|k| r.get(k)), "{v} {n}");
            }
        }
    }

    #[test]
    fn try_each_is_get_over_the_run() {
        let mut r: Ring<u32, 5> = Ring::new(0);
        for v in 0..13u32 {
            r.push(v);
            for first in 0..15u64 {
                for last in first.saturating_sub(1)..15 {
                    let mut seen = alloc::vec::Vec::new();
                    let all = r.try_each(first, last, |k, &x| {
                        seen.push((k, x));
                        Some(())
                    });
                    let want: Option<alloc::vec::Vec<(u64, u32)>> =
                        (first..=last).map(|k| r.get(k).map(|&x| (k, x))).collect();
                    match want {
                        Some(w) => assert_eq!((all, seen), (Some(()), w), "{v} {first}..={last}"),
                        None => assert_eq!((all, seen.len()), (None, 0), "{v} {first}..={last}"),
                    }
                }
            }
        }
        let mut empty: Ring<u32, 5> = Ring::new(0);
        empty.each_held_mut(0, 3, |_| panic!("nothing is held"));
        // Mutable: what `get_mut` over the run changes, for every run.
        for first in 0..15u64 {
            for last in 0..15u64 {
                let (mut by_slot, mut by_get) = (r.clone(), r.clone());
                by_slot.each_held_mut(first, last, |x| *x += 100);
                for k in first..=last {
                    if let Some(x) = by_get.get_mut(k) {
                        *x += 100;
                    }
                }
                assert_eq!(by_slot.buf, by_get.buf, "{first}..={last}");
            }
        }
        // Stops where `f` does.
        let mut calls = 0;
        assert_eq!(r.try_each(9, 12, |k, _| { calls += 1; (k < 10).then_some(()) }), None);
        assert_eq!(calls, 2);
    }

    #[test]
    fn ring_keeps_the_last_n_by_absolute_index() {
        let mut r: Ring<u32, 4> = Ring::new(0);
        assert_eq!(r.get(0), None);
        r.push(0);
        r.push(1);
        assert_eq!((r.get(0), r.get(1), r.get(2)), (Some(&0), Some(&1), None));
        assert_eq!(r.get(u64::MAX), None);
        assert!(!r.holds(u64::MAX - 2));
        for v in 2..10 {
            r.push(v);
        }
        assert_eq!(r.oldest(), 6);
        assert_eq!(r.get(5), None);
        assert_eq!(r.get(6), Some(&6));
        assert_eq!(r.get(9), Some(&9));
        assert_eq!(r.get(10), None);
        for k in 6..10 {
            *r.get_mut(k).unwrap() += 100;
            assert_eq!(r.get(k), Some(&(k as u32 + 100)));
        }
    }
}
