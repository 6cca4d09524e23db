"""The streaming Collector of the per-point pipeline: what it keeps, and its reductions.

A sweep feeds each of its points one column of a block's records (a view of an array of every point); a
Collector that kept views of those columns held every block's whole array for as long as the point recorded
(dozens of blocks): one frequency diagram of the study peaked about 160 MiB higher. These tests feed it views
and check that nothing it keeps shares memory with them, and that its samples and statistics are those computed
by hand from the whole record with NumPy.
"""

import numpy as np

from herringbone.analysis.pipeline import Collector

SPP = 4  # samples per period


def _blocks(rng, n_blocks=3, periods=2, K=2, P=5):
    """Records (N, K, P) of several blocks and their phases."""
    N = periods * SPP
    return [(np.arange(b * N, (b + 1) * N) * 0.1, rng.normal(size=(N, K, P))) for b in range(n_blocks)]


def test_kept_samples_do_not_hold_the_fed_arrays():
    rng = np.random.default_rng(1)
    col = Collector(lambda psi, Y: Y, SPP, ("a", "b"), spectrum_of=("a",), spectrum_periods=3)
    fed = []
    for psi, block in _blocks(rng):
        values = block[:, :, 2:3]  # one point's column: a view, as a sweep passes it
        col.feed(psi, ["a", "b"], values, {"a": block[:, 0, 2:3]})
        fed.append(block)
    kept = list(col.strobe_k) + list(col.tail.values())
    assert not any(np.shares_memory(k, b) for k in kept for b in fed)


def test_samples_and_statistics_equal_those_of_the_whole_record():
    rng = np.random.default_rng(2)
    blocks = _blocks(rng)
    col = Collector(lambda psi, Y: Y, SPP, ("a", "b"), spectrum_of=("b",), spectrum_periods=3)
    for psi, block in blocks:
        col.feed(psi, ["a", "b"], block[:, :, 1:2], {"b": block[:, 1, 1:2]})
    whole = np.concatenate([b[:, :, 1] for _, b in blocks])  # (N_total, K) of point 1, by hand
    pc, st = col.poincare(), col.stats()
    # the Poincaré sample is the last of every period
    np.testing.assert_array_equal(pc["a"][0], whole[SPP - 1::SPP, 0])
    np.testing.assert_array_equal(pc["b"][0], whole[SPP - 1::SPP, 1])
    for j, k in enumerate("ab"):
        np.testing.assert_array_equal(st[k]["min"][0], whole[:, j].min())
        np.testing.assert_array_equal(st[k]["max"][0], whole[:, j].max())
        np.testing.assert_allclose(st[k]["mean"][0], whole[:, j].mean(), rtol=1e-14)
        np.testing.assert_allclose(st[k]["rms"][0], whole[:, j].std(), rtol=1e-12)
    # the spectrum's tail: the last 3 periods of b
    np.testing.assert_array_equal(col.tail["b"][:, 0], whole[-3 * SPP:, 1])
