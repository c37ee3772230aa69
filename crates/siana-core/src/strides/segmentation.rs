//! Cutting the recording into strides at the detected events (SPEC §6.2).

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

#[cfg(feature = "alloc")]
use crate::events::GaitEvents;

/// One stride `[start, end)` in samples, with the events that fall inside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StrideSegment {
    /// D_o(i), sample index of the landing that opens the stride.
    pub start: usize,
    /// D_o(i+1), the next landing (exclusive end).
    pub end: usize,
    /// D_f(i): the first right toe-off inside the stride, if any.
    pub toe_off: Option<usize>,
    /// I_o(i): the first left landing inside the stride, if any.
    pub left_contact: Option<usize>,
}

impl StrideSegment {
    pub fn len(&self) -> usize {
        self.end - self.start
    }
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

#[cfg(feature = "alloc")]
/// Strides between consecutive right landings. The events of stride i are the
/// first of each kind in `(D_o(i), D_o(i+1))`; the seed pairs `D_f(i)` and
/// `I_o(i)` with `D_o(i)` by ordinal position (eq. 39–42), which is the same
/// whenever no event is missed, and stays right when one is.
pub fn segment_strides(events: &GaitEvents) -> Vec<StrideSegment> {
    let first_inside = |list: &[usize], start: usize, end: usize| {
        let i = list.partition_point(|&t| t <= start);
        list.get(i).copied().filter(|&t| t < end)
    };
    events
        .right_initial_contact
        .windows(2)
        .map(|w| StrideSegment {
            start: w[0],
            end: w[1],
            toe_off: first_inside(&events.right_toe_off, w[0], w[1]),
            left_contact: first_inside(&events.left_initial_contact, w[0], w[1]),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    #[test]
    fn strides_pair_events_inside_each_interval() {
        let events = GaitEvents {
            right_initial_contact: vec![100, 400, 700, 1000],
            right_toe_off: vec![200, 520, 820],
            // The left landing of the second stride is missed.
            left_initial_contact: vec![250, 860],
        };
        let s = segment_strides(&events);
        assert_eq!(s.len(), 3);
        assert_eq!(
            (s[0].start, s[0].end, s[0].toe_off, s[0].left_contact),
            (100, 400, Some(200), Some(250))
        );
        assert_eq!((s[1].toe_off, s[1].left_contact), (Some(520), None));
        assert_eq!((s[2].toe_off, s[2].left_contact), (Some(820), Some(860)));
    }

    #[test]
    fn fewer_than_two_landings_make_no_stride() {
        let mut events = GaitEvents::default();
        assert!(segment_strides(&events).is_empty());
        events.right_initial_contact = vec![10];
        assert!(segment_strides(&events).is_empty());
    }
}
