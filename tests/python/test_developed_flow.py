"""The log-law fit behind salto-developed-flow: it recovers the
friction velocity and roughness length of an exact log profile, sees a
lowered zero plane as a larger u*, and refuses a window with too few points."""
import numpy as np
import pytest

from salto_post import common as sp
from salto_post import developed_flow


def log_profile(u_star, z0, crest, h):
    return u_star / sp.KARMAN * np.log((h - crest) / z0)


def test_exact_log_profile():
    crest = 10.9e-3
    h = crest + np.arange(0.3, 6.0, 0.2) * 1e-3
    u_star, z0, rms, n = sp.log_law_fit(h, log_profile(0.06, 1e-4, crest, h), crest, 0.2e-3, 5e-3)
    assert u_star == pytest.approx(0.06, rel=1e-10)
    assert z0 == pytest.approx(1e-4, rel=1e-8)
    assert rms < 1e-12
    assert n == 24


def test_zero_plane_below_the_profiles_raises_u_star():
    crest = 10.9e-3
    h = crest + np.arange(0.3, 6.0, 0.2) * 1e-3
    u = log_profile(0.06, 1e-4, crest, h)
    lowered, *_ = sp.log_law_fit(h, u, crest - 0.3e-3, 0.6e-3, 5.3e-3)
    assert lowered > 0.066


def test_nan_and_out_of_window_points_are_left_out():
    crest = 0.0
    h = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 50.0]) * 1e-3
    u = log_profile(0.05, 2e-4, crest, h)
    u[1] = np.nan
    u[-1] = 99.0
    u_star, _, _, n = sp.log_law_fit(h, u, crest, 0.4e-3, 10e-3)
    assert n == 4
    assert u_star == pytest.approx(0.05, rel=1e-10)


def test_too_few_points_in_the_window():
    h = np.array([1.0, 2.0, 3.0]) * 1e-3
    with pytest.raises(ValueError, match="3 points"):
        sp.log_law_fit(h, np.ones(3), 0.0, 1.5e-3, 10e-3)


def test_blocking_finds_the_error_of_correlated_batches():
    """Batches that drift in pairs (each value twice) understate the error of
    their mean; blocks of two are independent and give it."""
    import random
    rng = random.Random(7)
    pairs = [rng.gauss(3.0, 0.1) for _ in range(16)]
    batches = [v for v in pairs for _ in range(2)]
    rows = developed_flow.blocking(batches)
    assert [r["blocks"] for r in rows] == [32, 16, 8]
    mean = sum(pairs) / 16
    independent = (sum((v - mean) ** 2 for v in pairs) / 15 / 16) ** 0.5
    assert abs(rows[1]["error"] - independent) < 1e-12
    assert rows[0]["error"] < 0.8 * independent and rows[0]["lag1"] > 0.4
    assert developed_flow.blocking([None, 1.0, 2.0]) == []


def test_blocking_weights_a_short_last_batch():
    """Seven batches of 1 Pa and a last of 5 Pa a hundredth as long (the
    window does not split evenly): weighted by length the last barely moves
    the mean, and the error is that of salto's weighted batch means; equal
    lengths give the plain batch means' error."""
    batches = [1.0, 1.2, 0.8, 1.1, 0.9, 1.0, 1.0, 5.0]
    lengths = [0.1] * 7 + [0.001]
    conduit = {"bed_shear_batches": batches + [None] * 24, "bed_shear_batch_seconds": 0.1,
               "bed_average_from": 1.5}
    assert developed_flow.batch_lengths(conduit, 2.201) == pytest.approx(lengths)
    assert developed_flow.batch_lengths({"bed_shear_batches": batches}, 2.201) is None
    rows = developed_flow.blocking(batches, lengths)
    assert [r["blocks"] for r in rows] == [8]
    total = sum(lengths)
    mean = sum(w * v for w, v in zip(lengths, batches)) / total
    assert mean == pytest.approx(1.0057, abs=1e-4)
    weighted = (sum((w / total * (v - mean)) ** 2 for w, v in zip(lengths, batches)) * 8 / 7) ** 0.5
    assert rows[0]["error"] == pytest.approx(weighted, rel=1e-12)
    assert rows[0]["error"] < 0.05
    plain = developed_flow.blocking(batches)[0]["error"]
    assert plain > 0.4
    assert developed_flow.blocking(batches, [0.1] * 8)[0]["error"] == pytest.approx(plain, rel=1e-12)
    with pytest.raises(ValueError, match="7 batch lengths for 8"):
        developed_flow.blocking(batches, lengths[:7])
