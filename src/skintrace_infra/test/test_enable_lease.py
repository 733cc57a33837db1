"""The enable lease: enabled only on a fresh beat that says enable (pure)."""

import pytest

from skintrace_infra.enable_lease import Beat, EnableLease

H = 10_000_000_000


def test_no_beat_no_heat():
    lease = EnableLease(H, 3)
    assert lease.enabled(0) == (False, 'no enable from the limiter yet')
    assert not lease.has_beat_for(0)


def test_fresh_enable_then_expiry_after_missed_beats():
    lease = EnableLease(H, 3)
    lease.on_beat(Beat(5 * H, True, 1))
    assert lease.has_beat_for(5 * H) and not lease.has_beat_for(6 * H)
    assert [lease.enabled(k * H)[0] for k in range(5, 10)] == [True, True, True, False, False]
    assert 'expired' in lease.enabled(8 * H)[1]


def test_enable_off_and_older_beats_ignored():
    lease = EnableLease(H, 2)
    lease.on_beat(Beat(3 * H, False, 7, 'tripped: over_limit'))
    assert lease.enabled(3 * H) == (False, 'limiter enable off (tripped: over_limit)')
    assert not lease.on_beat(Beat(2 * H, True, 6))      # out of order: ignored
    assert not lease.enabled(3 * H)[0]


def test_bad_settings():
    with pytest.raises(ValueError):
        EnableLease(H, 0)
    with pytest.raises(ValueError):
        EnableLease(0, 3)
