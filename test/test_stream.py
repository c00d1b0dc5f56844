"""Drop accounting of the stream loop: gaps in one publisher's publication sequence numbers."""

import pytest

pytestmark = pytest.mark.ros


class _Publishers:
    def __init__(self, n):
        self.n, self.asked = n, 0

    def __call__(self):
        self.asked += 1
        return self.n


def _gaps(n_publishers):
    from dh_kinematics.ros.stream import SequenceGaps
    count = _Publishers(n_publishers)
    return SequenceGaps(count), count


def test_one_publisher_gaps_are_counted_exactly():
    gaps, count = _gaps(1)
    assert [gaps.missing(s) for s in (1, 2, 3, 7, 8, 10)] == [0, 0, 0, 3, 0, 1]
    assert count.asked == 2                # asked on the irregular numbers only


def test_a_late_start_and_a_restarted_publisher_are_not_drops():
    gaps, count = _gaps(1)
    assert [gaps.missing(s) for s in (5000, 5001, 1, 2, 4)] == [0, 0, 0, 0, 1]
    assert [gaps.missing(s) for s in (None, 9, 10)] == [0, 0, 0]  # no number, then a new start


def test_several_publishers_are_not_counted_and_asked_once_a_second(monkeypatch):
    from dh_kinematics.ros import stream
    now = [100.0]
    monkeypatch.setattr(stream.time, 'monotonic', lambda: now[0])
    gaps, count = _gaps(2)
    interleaved = [s for k in range(1, 50) for s in (k, k + 1000)]
    assert sum(gaps.missing(s) for s in interleaved) == 0
    assert count.asked == 1 and not gaps.single_publisher()
    now[0] += stream.SequenceGaps.RECHECK
    count.n = 1                             # one publisher left: counted again
    assert gaps.missing(1050) == 0 and gaps.missing(1052) == 1 and count.asked == 2
