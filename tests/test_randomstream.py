"""flightopt.randomstream.Stream makes numpy's draws, value for value and state for state."""

import numpy as np
import pytest

from flightopt.randomstream import CHUNK, Stream


def _calls(seed: int, n: int) -> list:
    """A mixed script of the calls the optimisers make, and the edge cases: ranges of one value, ranges near
    2**32 (where Lemire's method rejects draws), past it (numpy's own), sizes, choice with and without
    replacement, permutation."""
    r = np.random.default_rng(seed + 1000)
    out = []
    for _ in range(n):
        c = int(r.integers(0, 12))
        if c < 4:
            out.append(("integers", 0, int(r.integers(1, 60))))
        elif c == 4:
            lo = int(r.integers(-5000, 5000))
            out.append(("integers", lo, lo + int(r.integers(1, 3))))
        elif c == 5:
            out.append(("integers", 0, int(r.integers(2**31, 2**32 + 2))))
        elif c == 6:
            out.append(("random",))
        elif c == 7:
            out.append(("random_k", int(r.integers(0, 5))))
        elif c == 8:
            m = int(r.integers(1, 40))
            out.append(("choice", m, int(r.integers(1, min(m, 5) + 1))))
        elif c == 9:
            out.append(("choice", 20_000, int(r.integers(1, 3))))
        elif c == 10:
            out.append(("integers_size", int(r.integers(1, 9)), 3))
        else:
            out.append(("other", int(r.integers(2, 6))))
    return out


def _play(g, calls) -> list:
    got = []
    for c in calls:
        if c[0] == "integers":
            got.append(int(g.integers(c[1], c[2])))
        elif c[0] == "random":
            got.append(float(g.random()))
        elif c[0] == "random_k":
            v = g.random(c[1])
            assert v.dtype == np.float64 and v.shape == (c[1],)
            got.extend(v.tolist())
        elif c[0] == "choice":
            v = g.choice(c[1], c[2], replace=False)
            assert v.dtype == np.int64
            got.extend(v.tolist())
        elif c[0] == "integers_size":
            got.extend(g.integers(0, c[1], size=c[2]).tolist())
        else:
            got.extend(g.permutation(c[1]).tolist())
            got.append(int(g.choice(c[1])))
    return got


@pytest.mark.parametrize("seed", [0, 1, 7, 2**40 + 3])
def test_the_stream_is_numpys_draw_for_draw_and_state_for_state(seed):
    calls = _calls(seed, 12_000)                     # well over CHUNK raw outputs: the refills are crossed
    ref, fast = np.random.default_rng(seed), Stream(np.random.default_rng(seed))
    assert _play(fast, calls) == _play(ref, calls)
    assert fast.state == ref.bit_generator.state


def test_a_state_taken_and_set_midway_goes_on_as_numpy():
    ref, fast = np.random.default_rng(3), Stream(np.random.default_rng(3))
    for _ in range(CHUNK + 77):
        assert fast.integers(0, 9) == ref.integers(0, 9)
    fast.random()                                    # an odd count of 32-bit draws, then a 64-bit one: the
    ref.random()                                     # upper half of a raw output is still buffered
    st = fast.state
    assert st == ref.bit_generator.state and st["has_uint32"] == 1
    again = Stream(np.random.default_rng(99))
    again.state = st                                 # a checkpoint's resume
    assert [again.integers(0, 1000) for _ in range(50)] == [int(ref.integers(0, 1000)) for _ in range(50)]


def test_refusals_and_the_generators_own_errors():
    with pytest.raises(TypeError):
        Stream(np.random.Generator(np.random.MT19937(1)))
    s = Stream(np.random.default_rng(1))
    with pytest.raises(ValueError):
        s.integers(5, 5)                             # numpy's "low >= high"
    with pytest.raises(AttributeError):
        s.bit_generator                              # its state is Stream.state: no stale copies
    assert s.integers(4, 5) == 4 and s.state == np.random.default_rng(1).bit_generator.state   # no draw
