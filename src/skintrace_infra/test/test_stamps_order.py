"""StampOrder: late stamps are 'old' (ignored) until TIME_BACK_STAMPS of them come in
a row, which say the sender's time started over ('back')."""

from skintrace_infra.stamps import TIME_BACK_STAMPS, StampOrder


def test_order_by_hand():
    o = StampOrder()
    assert TIME_BACK_STAMPS == 3
    assert o.classify(10) == 'new'
    o.accept(10)
    assert o.classify(10) == 'same' and o.classify(20) == 'new'
    o.accept(20)
    # two late ones, then a normal one: the count starts again
    assert [o.classify(s) for s in (5, 6)] == ['old', 'old']
    assert o.classify(20) == 'same'
    assert [o.classify(s) for s in (5, 6, 7)] == ['old', 'old', 'back']
    o.accept(7)
    assert o.newest == 7 and o.classify(8) == 'new'
    # the same late stamp again and again (a lockstep plant republishing) counts too
    o.accept(100)
    assert [o.classify(50) for _ in range(3)] == ['old', 'old', 'back']


def test_back_after_one():
    o = StampOrder(back_after=1)
    o.accept(10)
    assert o.classify(3) == 'back'
