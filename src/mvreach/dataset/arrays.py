"""The arrays of one shard (:class:`ShardArrays`), whatever its file format, and the names of its columns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray

__all__ = ["METRICS", "NOISE", "TRAJECTORIES", "ShardArrays"]

#: The metrics of each motion (:func:`mvreach.metrics.batch_path_metrics`), in order.
METRICS = ("path_area", "max_deviation_ratio", "peak_time_ratio", "peak_to_mean_speed")
#: Per-sample columns, in order.
TRAJECTORIES = ("t", "q", "qd", "qdd", "hand")
#: Monte Carlo columns (with ``[noise]``).
NOISE = ("noise_t", "noise_q", "noise_hand")


@dataclass(frozen=True)
class ShardArrays:
    """The motions of one shard, in motion order, whatever the file format.

    Attributes
    ----------
    columns : dict of str to ndarray
        One value per motion: shape (B,) (``motion``, ``shard``, ``duration``, ``settle``, ``time_scale`` and the
        metrics) or (B, n) (``start``, ``goal``, ``target``, ``sigma``).
    offsets : ndarray, shape (B + 1,)
        Motion i's samples are the rows ``offsets[i]:offsets[i + 1]`` of the trajectories.
    trajectories : dict of str to ndarray
        ``t`` (S,) and ``q``, ``qd``, ``qdd`` (S, n), ``hand`` (S, d): all motions' samples one after the other.
    noise : dict of str to list of ndarray, or None
        Per motion: ``noise_t`` (M_i,), ``noise_q`` (K, M_i, n), ``noise_hand`` (K, M_i, d); None without noise.
    """

    columns: dict[str, np.ndarray]
    offsets: np.ndarray
    trajectories: dict[str, FloatArray]
    noise: dict[str, list[FloatArray]] | None

    @property
    def lengths(self) -> np.ndarray:
        """Samples per motion, (B,)."""
        return np.diff(self.offsets)
