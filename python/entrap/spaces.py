"""The environments' spaces: gymnasium's Box when gymnasium is importable,
else a Box of our own with the same interface (shape, dtype, low, high,
seed, sample, contains), so that learning code written for Gymnasium runs
either way."""

import numpy as np

__all__ = ["Box", "has_gymnasium"]

try:  # gymnasium is optional (not in Debian): the same interface without it
    from gymnasium.spaces import Box as _GymBox
except ImportError:  # pragma: no cover - depends on the machine
    _GymBox = None


def has_gymnasium():
    """Whether the spaces are gymnasium's own."""
    return _GymBox is not None


class _Box:
    """A box in R^shape: every coordinate in [low, high]."""

    def __init__(self, low, high, shape=None, dtype=np.float64, seed=None):
        self.dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.shape(low)
        self.shape = shape
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low above high")
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        """Reseeds sample(); the same seed gives the same samples."""
        self._rng = np.random.default_rng(seed)
        return [seed]

    @property
    def np_random(self):
        return self._rng

    def sample(self):
        """A point drawn uniformly from the box (finite bounds), or from a
        normal distribution along unbounded coordinates."""
        lo, hi = self.low, self.high
        out = np.where(np.isfinite(lo) & np.isfinite(hi), self._rng.uniform(np.where(np.isfinite(lo), lo, 0), np.where(np.isfinite(hi), hi, 1)),
                       self._rng.normal(size=self.shape))
        return out.astype(self.dtype)

    def contains(self, x):
        """Whether x has the box's shape and lies within its bounds."""
        try:
            a = np.asarray(x, dtype=self.dtype)
        except (TypeError, ValueError):
            return False
        return a.shape == self.shape and bool(np.all(a >= self.low) and np.all(a <= self.high))

    def __contains__(self, x):
        return self.contains(x)

    def __eq__(self, other):
        return (isinstance(other, _Box) and self.shape == other.shape and self.dtype == other.dtype and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    def __repr__(self):
        return "Box(%s, %s, %s, %s)" % (self.low.min(), self.high.max(), self.shape, self.dtype)


def Box(low, high, shape=None, dtype=np.float64, seed=None):
    """A Box space: gymnasium.spaces.Box when importable, else ours."""
    if _GymBox is not None:
        return _GymBox(low=np.asarray(low, dtype=dtype), high=np.asarray(high, dtype=dtype), shape=shape, dtype=dtype, seed=seed)
    return _Box(low, high, shape, dtype, seed)
