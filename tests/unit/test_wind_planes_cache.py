"""The main descent's altitude-interpolated wind planes are cached off the wind object
(issue 17): a wind pickled into a worker's task carries its data, not the cache, which for a
large grid is up to 2 x 512 MiB (airdrop.descent.PLANES_MAX_BYTES)."""

import gc
import pickle

import numpy as np

import airdrop as ad
from airdrop import descent


def _grid_wind():
    x = np.linspace(-3000.0, 3000.0, 13)
    y = np.linspace(-3000.0, 3000.0, 11)
    h = np.linspace(0.0, 1500.0, 16)
    X, Y, H = np.meshgrid(x, y, h, indexing="ij")
    return ad.GridWind(x, y, h, 2.0 + 1e-3 * H + 1e-4 * Y, -1.0 + 5e-4 * X)


def test_planes_are_cached_but_not_pickled():
    wind = _grid_wind()
    bare = len(pickle.dumps(wind))
    a = ad.descend_main([0.0, 120.0], [0.0, -80.0], 1000.0, wind)
    planes = descent._PLANES_CACHE[wind]            # the descent used (and kept) its planes
    assert len(planes) == 1
    size = sum(p.nbytes for p in planes.values())
    assert size > 0.5 * wind.velocity_ms.nbytes    # big enough to notice if it were pickled
    assert "_planes_cache" not in vars(wind)
    blob = pickle.dumps(wind)
    assert len(blob) < bare + 1000                  # no planes in the pickle
    copy = pickle.loads(blob)
    b = ad.descend_main([0.0, 120.0], [0.0, -80.0], 1000.0, copy)
    np.testing.assert_array_equal(a.impact_xy, b.impact_xy)   # same numbers, rebuilt
    # two level sets per wind, the oldest dropped first
    for start in (900.0, 800.0):
        ad.descend_main([0.0], [0.0], start, wind)
    assert len(descent._PLANES_CACHE[wind]) == 2
    # the entry goes with its wind
    n = len(descent._PLANES_CACHE)
    del wind, copy
    gc.collect()
    assert len(descent._PLANES_CACHE) == n - 2
