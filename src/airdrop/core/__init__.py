"""Numba kernels on plain float64 SI arrays.

Nothing in this sub-package imports any other part of :mod:`airdrop`; the layers above build the
arrays these kernels take (see :mod:`airdrop.frame` for the frame every array is expressed in).
"""
