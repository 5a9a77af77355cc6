"""Swept collision detection, counted as events.

Two drones collide when their centres come closer than the collision
distance at any instant of a step. Motion within a step is linear, so the
closest approach of a pair is found analytically and a fast drone cannot
tunnel through another between two samples. A pair that stays in contact for
many steps is one collision (C, the paper's count); it counts again only
after the pair separated. Beside C: the contact time (pair-steps in contact,
in pair-seconds once multiplied by 1/f), and the re-contacts: onsets of a
pair that was in contact within the last RECONTACT_STEPS steps, the part of
C that a count with hysteresis would not count again. What C is
(`swarm.collision_count`): the onsets, or the pair-steps in contact, as a
simulation that tests every pair's distance at every step counts; the second
is the count fitted to the paper's Table 1 (docs/calibration).
"""

import numpy as np

from stig_interfaces_py.model.choices import CollisionCount
from stig_interfaces_py.model.config import max_step


def closest_approach_sq(
    start: np.ndarray, end: np.ndarray, i: np.ndarray, j: np.ndarray
) -> np.ndarray:
    """Squared minimum distance during the step for the pairs (i, j).

    start, end: (N, D) positions at the beginning and end of the step, D = 2 or 3.
    """
    d0 = start[i] - start[j]
    d1 = end[i] - end[j]
    rel = d1 - d0
    rel2 = np.einsum("ij,ij->i", rel, rel)
    s = np.divide(-np.einsum("ij,ij->i", d0, rel), rel2, out=np.zeros_like(rel2), where=rel2 > 0.0)
    s = np.clip(s, 0.0, 1.0)
    closest = d0 + s[:, None] * rel
    return np.einsum("ij,ij->i", closest, closest)


def _forward_offsets(dims: int) -> np.ndarray:
    """The cell offsets that pair a cell with each neighbour once: (0, ..,
    0) and the half of the others that is lexicographically positive."""
    offsets = np.array(np.meshgrid(*[[-1, 0, 1]] * dims, indexing="ij")).reshape(dims, -1).T
    first = np.argmax(offsets != 0, axis=1)  # the first nonzero coordinate
    positive = offsets[np.arange(len(offsets)), first] > 0
    return offsets[positive | ~offsets.any(axis=1)]


def _near_pairs(points: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (a, b), a < b, of the points closer than `reach`.

    A uniform grid of cells a little wider than `reach`: a pair that near
    lies in one cell or in two neighbouring ones, so the candidates are the
    pairs of each cell and of its forward neighbours, found by a binary
    search among the points sorted by cell, and the work grows with N and
    the pairs that are near, whatever the swarm's shape. The distance test
    decides.
    """
    n, dims = points.shape
    cell = np.floor(points / (reach * (1.0 + 1e-9))).astype(np.int64)
    cell -= cell.min(axis=0) - 1  # every neighbour's coordinate >= 0
    size = cell.max(axis=0) + 2
    strides = np.cumprod(np.concatenate([[1], size[:0:-1]]))[::-1]
    order = np.argsort(cell @ strides, kind="stable")
    keys = (cell @ strides)[order]
    firsts, seconds = [], []
    for offset in _forward_offsets(dims):
        target = keys + int(offset @ strides)
        if not offset.any():  # within the cell: each later point of it
            lo = np.arange(1, n + 1)
        else:
            lo = np.searchsorted(keys, target, side="left")
        hi = np.searchsorted(keys, target, side="right")
        counts = np.maximum(hi - lo, 0)
        first = np.repeat(np.arange(n), counts)
        within = np.arange(len(first)) - np.repeat(np.cumsum(counts) - counts, counts)
        firsts.append(first)
        seconds.append(np.repeat(lo, counts) + within)
    a, b = order[np.concatenate(firsts)], order[np.concatenate(seconds)]
    gap = points[a] - points[b]
    near = np.einsum("ij,ij->i", gap, gap) < reach * reach
    a, b = a[near], b[near]
    return np.minimum(a, b), np.maximum(a, b)


def contact_pairs(
    start: np.ndarray, end: np.ndarray, active: np.ndarray, distance: float, max_step: float
) -> np.ndarray:
    """Sorted pair codes i * N + j (i < j) of active drones in contact during the step.

    max_step bounds how far one drone moves in a step; it prunes pairs that
    cannot meet before the exact swept test runs on the rest.
    """
    n = len(start)
    idx = np.flatnonzero(active)
    if len(idx) < 2:
        return np.empty(0, dtype=np.int64)
    a, b = _near_pairs(start[idx], distance + 2.0 * max_step)
    i, j = idx[a], idx[b]
    touching = closest_approach_sq(start, end, i, j) < distance * distance
    return np.sort(i[touching].astype(np.int64) * n + j[touching])


RECONTACT_STEPS = 5


class CollisionCounter:
    """Counts the onsets of contact between pairs of drones, the steps they
    spend in contact, and the onsets that are re-contacts."""

    def __init__(
        self, distance: float, max_step: float, rule: CollisionCount = CollisionCount.ONSETS
    ):
        self.distance = distance
        self.max_step = max_step
        self.rule = rule
        self.count = 0
        self.contact_steps = 0  # pair-steps in contact
        self.recontacts = 0
        self.step = 0
        self._in_contact = np.empty(0, dtype=np.int64)
        # Pairs in contact within the last RECONTACT_STEPS steps, and the last
        # step each of them was in contact.
        self._recent = np.empty(0, dtype=np.int64)
        self._recent_step = np.empty(0, dtype=np.int64)

    @classmethod
    def from_config(cls, config: dict) -> "CollisionCounter":
        return cls(
            config["swarm"]["collision_distance"], max_step(config), CollisionCount.of(config)
        )

    @property
    def total(self) -> int:
        """C, the run's collisions by the counting rule."""
        return self.count if self.rule is CollisionCount.ONSETS else self.contact_steps

    def update(self, start: np.ndarray, end: np.ndarray, active: np.ndarray) -> int:
        """Registers one step; returns the number of new collisions in it (by the rule)."""
        pairs = contact_pairs(start, end, active, self.distance, self.max_step)
        onsets = pairs[~np.isin(pairs, self._in_contact, assume_unique=True)]
        keep = self._recent_step >= self.step - RECONTACT_STEPS
        self._recent, self._recent_step = self._recent[keep], self._recent_step[keep]
        self.recontacts += int(np.count_nonzero(np.isin(onsets, self._recent, assume_unique=True)))
        older = ~np.isin(self._recent, pairs, assume_unique=True)
        self._recent = np.concatenate([self._recent[older], pairs])
        self._recent_step = np.concatenate(
            [self._recent_step[older], np.full(len(pairs), self.step)]
        )
        self._in_contact = pairs
        self.count += len(onsets)
        self.contact_steps += len(pairs)
        self.step += 1
        return len(onsets) if self.rule is CollisionCount.ONSETS else len(pairs)
