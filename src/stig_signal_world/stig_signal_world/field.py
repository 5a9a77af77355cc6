"""Cumulative signal strength field (paper eq. 4) and its 3x3 stencil samples.

Every airborne drone m emits sigma_m(x) = (r_ref / |x - x_m|)^n, saturating
at 1 inside r_ref; n = 2 (free space, the paper's) unless signal.path_loss_exponent
says otherwise. A drone only ever sees the sum over all emitters, sampled at the
nine points of its stencil: its own position and its eight neighbours at
spacing dx. One call serves one drone or all of them.

The numpy functions here are the definition; sample_stencil, what the
engines call, runs the compiled kernel of field_kernel, which gives their
numbers bit for bit (tested) several times faster.
"""

import numpy as np

# Stencil offsets in units of dx, laid out as the rows of the sample grid:
# row 0 is north (+y), column 0 is west (-x); the centre [1, 1] is the drone.
STENCIL_OFFSETS = np.array(
    [[(dx, dy) for dx in (-1.0, 0.0, 1.0)] for dy in (1.0, 0.0, -1.0)]
)  # shape (3, 3, 2)
_COLUMN_X = STENCIL_OFFSETS[0, :, 0]  # west to east
_ROW_Y = STENCIL_OFFSETS[:, 0, 1]  # north to south

# Elements per block, so that a block's (points x emitters) temporaries stay
# in cache (about 2 MB) instead of being allocated afresh in main memory.
_BLOCK_ELEMENTS = 1 << 18


def _accumulate(dist2: np.ndarray, r_ref: float, exponent: float, out: np.ndarray) -> None:
    """out = sum over the last axis of (r_ref^2 / max(dist2, r_ref^2))^(exponent / 2);
    dist2 is overwritten."""
    r_ref2 = r_ref * r_ref
    # Inside r_ref the quotient is r_ref^2 / r_ref^2, exactly 1.
    np.maximum(dist2, r_ref2, out=dist2)
    np.divide(r_ref2, dist2, out=dist2)
    if exponent != 2.0:
        np.power(dist2, exponent / 2.0, out=dist2)
    dist2.sum(axis=-1, out=out)


def signal_strength(
    points: np.ndarray, emitters: np.ndarray, r_ref: float, exponent: float = 2.0
) -> np.ndarray:
    """Cumulative field at `points` (..., 2) from `emitters` (M, 2).

    Each point's contributions are summed over the emitters in their given
    order with float64 elementwise arithmetic, so the same inputs give
    bit-identical results in every process, however the points are batched.
    """
    flat = points.reshape(-1, 2)
    out = np.empty(len(flat))
    block = max(1, _BLOCK_ELEMENTS // max(1, len(emitters)))
    for start in range(0, len(flat), block):
        chunk = flat[start : start + block]
        dx = chunk[:, 0, None] - emitters[:, 0]  # (block, M)
        dy = chunk[:, 1, None] - emitters[:, 1]
        dist2 = dx * dx
        dist2 += dy * dy
        _accumulate(dist2, r_ref, exponent, out[start : start + block])
    return out.reshape(points.shape[:-1])


def stencil_points(positions: np.ndarray, dx: float) -> np.ndarray:
    """The nine sample points (N, 3, 3, 2) around each drone position (N, 2)."""
    return positions[:, None, None, :] + dx * STENCIL_OFFSETS


def _stencil_lines(positions: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """The x of each drone's three stencil columns and the y of its three
    rows, (N, 3) each, as stencil_points computes them."""
    return positions[:, 0, None] + dx * _COLUMN_X, positions[:, 1, None] + dx * _ROW_Y


def sample_stencil(
    positions: np.ndarray, emitters: np.ndarray, dx: float, r_ref: float, exponent: float = 2.0
) -> np.ndarray:
    """Each drone's locally sampled field: (N, 3, 3) from positions (N, 2),
    equal to sample_stencil_numpy: bit for bit at exponent 2, within a few
    ulp (the two libraries' pow) at others."""
    # Imported at first use: numba takes a second to import, and a world
    # process that imports it before its DDS participant exists is found by
    # the others only at the next periodic announcement, 3 s later.
    from stig_signal_world.field_kernel import stencil_sums

    column_x, row_y = _stencil_lines(positions, dx)
    return stencil_sums(column_x, row_y, emitters, r_ref, exponent)


def load_kernel() -> None:
    """Imports and loads the compiled kernel (field_kernel.load_kernel)."""
    from stig_signal_world import field_kernel

    field_kernel.load_kernel()


def own_stencil(
    positions: np.ndarray, dx: float, r_ref: float, exponent: float = 2.0
) -> np.ndarray:
    """Each drone's own emission at its stencil (N, 3, 3): the term of
    sample_stencil that a drone's own emitter adds."""
    column_x, row_y = _stencil_lines(positions, dx)
    dx2 = (column_x - positions[:, 0, None]) ** 2  # (N, 3)
    dy2 = (row_y - positions[:, 1, None]) ** 2
    own = np.empty((len(positions), 3, 3))
    _accumulate((dx2[:, None, :] + dy2[:, :, None])[..., None], r_ref, exponent, own)
    return own


def sample_stencil_numpy(
    positions: np.ndarray, emitters: np.ndarray, dx: float, r_ref: float, exponent: float = 2.0
) -> np.ndarray:
    """sample_stencil in numpy: the reference the compiled kernel is tested
    against, and the benchmark's baseline.

    The same numbers as signal_strength(stencil_points(positions, dx), ...),
    bit for bit, at a third of the work: a stencil's three columns share
    their x and its three rows their y, so each squared coordinate difference
    is computed once per column or row instead of once per point.
    """
    out = np.empty((len(positions), 3, 3))
    column_x, row_y = _stencil_lines(positions, dx)
    block = max(1, _BLOCK_ELEMENTS // max(1, 9 * len(emitters)))
    for start in range(0, len(positions), block):
        stop = start + block
        dx2 = column_x[start:stop, :, None] - emitters[:, 0]  # (block, 3, M)
        dx2 *= dx2
        dy2 = row_y[start:stop, :, None] - emitters[:, 1]
        dy2 *= dy2
        _accumulate(
            dx2[:, None, :, :] + dy2[:, :, None, :], r_ref, exponent, out[start:stop]
        )  # (block, 3, 3, M)
    return out
