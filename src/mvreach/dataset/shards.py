"""One shard of a dataset: its motions planned, measured and (optionally) sampled with noise, written atomically.

The parameters come from the shard's own seed (:mod:`mvreach.dataset.draws`), so a shard's bytes depend on the
spec alone. A shard file is written to a temporary name in the same folder and renamed (``os.replace``) into
place: a reader never sees half a shard. The arrays of a shard (:class:`ShardArrays`) are written as Parquet
(:mod:`mvreach.dataset.parquet`, one row per motion) or Zarr (:mod:`mvreach.dataset.zarr_store`, dense
(motion, time, joint) arrays).

What a shard holds, per motion: ``motion`` (global index), ``shard``, ``duration`` [s], ``settle`` [s] (the
motion's own: within limits without a duration, the stretched ones), ``time_scale`` (its
:attr:`~mvreach.core.motion.Motion.time_scale` k, 1.0 with a duration);
``start``, ``goal``, ``target`` [rad] and ``sigma`` (n each); the metrics of
:func:`mvreach.metrics.batch_path_metrics` of the hand path; the samples ``t`` [s], ``q`` [rad], ``qd`` [rad/s],
``qdd`` [rad/s^2] (N x n) and ``hand`` [m] (N x d); with ``[noise]``, ``noise_t`` [s] (M), ``noise_q`` [rad]
(K x M x n) and ``noise_hand`` [m] (K x M x d): K Monte Carlo paths of the noisy law over [0, t_f]. The samples
are in the spec's ``dtype``, the per-motion values in float64.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach.arms.protocols import Arm
from mvreach.core.heap import HEAP_SETTINGS, tune_heap
from mvreach.core.threads import serial
from mvreach.dataset.arrays import METRICS, NOISE, TRAJECTORIES, ShardArrays
from mvreach.dataset.draws import draw_parameters
from mvreach.dataset.motions import plan_motions
from mvreach.dataset.parquet import write_parquet
from mvreach.dataset.spec import DatasetSpec, build_arm
from mvreach.dataset.storage import SUFFIXES, sha256, shard_name, write_atomic
from mvreach.dataset.zarr_store import write_zarr
from mvreach.metrics import batch_path_metrics
from mvreach.stochastic.simulate import simulate

__all__ = [
    "HEAP_SETTINGS",
    "METRICS",
    "NOISE",
    "SUFFIXES",
    "TRAJECTORIES",
    "ShardArrays",
    "generate_shard",
    "plan_motions",
    "shard_arrays",
    "shard_name",
    "tune_heap",
    "write_atomic",
]


def _noise_paths(
    spec: DatasetSpec, arm: Arm, motion: Any, rows: np.ndarray, drawn: dict[str, Any]
) -> tuple[list[FloatArray], list[FloatArray], list[FloatArray]]:
    """``spec.noise_samples`` Monte Carlo paths (eq. 39, :func:`mvreach.simulate`) of every motion of a duration
    group over [0, t_f], at the sample period: times (M,), joint paths (K, M, n) [rad] and hand paths (K, M, d)."""
    times, joints, hands = [], [], []
    for j, row in enumerate(rows):
        ensemble = simulate(
            drawn["start"][row],
            motion.target[j],
            motion.duration,
            motion.sigma[j],
            n_samples=spec.noise_samples,
            seed=drawn["rng"],
            dt=1.0 / spec.rate,
            weights=motion.weights[j],
            save_every=1,
            lag=motion.lag[j],
        )
        times.append(ensemble.t.astype(spec.dtype))
        joints.append(ensemble.q.astype(spec.dtype))
        hands.append(np.asarray(arm.fk(ensemble.q), dtype=spec.dtype))
    return times, joints, hands


def _samples(planned: list[tuple[np.ndarray, Any]], offsets: np.ndarray, dtype: str) -> dict[str, FloatArray]:
    """The :data:`TRAJECTORIES` of all motions in ``dtype``, one after the other in motion order (``offsets``,
    (B + 1,)): views of the batch's own arrays where every motion has the same duration and dtype, copies
    otherwise."""
    if len(planned) == 1:  # one batch, rows 0..B-1: (B, N, w) read as (B N, w)
        motion = planned[0][1]
        batch = {name: getattr(motion, name) for name in TRAJECTORIES[1:]}
        return {
            "t": np.tile(motion.t.astype(dtype), motion.q.shape[0]),
            **{name: values.reshape(-1, values.shape[-1]).astype(dtype, copy=False) for name, values in batch.items()},
        }
    first = planned[0][1]
    trajectories = {"t": np.empty(int(offsets[-1]), dtype=dtype)}
    for name in TRAJECTORIES[1:]:
        trajectories[name] = np.empty((int(offsets[-1]), getattr(first, name).shape[-1]), dtype=dtype)
    for rows, motion in planned:
        where = offsets[rows][:, None] + np.arange(motion.t.shape[0])  # (G, N) rows of the flat samples
        trajectories["t"][where] = motion.t
        for name in TRAJECTORIES[1:]:
            trajectories[name][where] = getattr(motion, name)
    return trajectories


def shard_arrays(spec: DatasetSpec, k: int) -> ShardArrays:
    """Generate shard ``k``: plan its motions (a batch per duration, :func:`mvreach.reach`), measure them in one
    vectorized pass (:func:`mvreach.metrics.batch_path_metrics`) and, with ``[noise]``, sample their noisy law.

    Warnings of the planner (joint limits left on the way, sigma-table ranges) are silenced: the dataset keeps
    every motion as planned.
    """
    arm = build_arm(spec.arm)
    drawn = draw_parameters(spec, arm, k)
    size = spec.shard_count(k)
    planned = plan_motions(spec, arm, drawn)
    lengths = np.empty(size, dtype=np.int64)
    for rows, motion in planned:
        lengths[rows] = motion.t.shape[0]
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    n = int(arm.n_joints)
    first = k * spec.shard_size
    columns: dict[str, np.ndarray] = {
        "motion": np.arange(first, first + size, dtype=np.int64),
        "shard": np.full(size, k, dtype=np.int32),
        **{name: np.empty(size) for name in ("duration", "settle", "time_scale", *METRICS)},
        "start": drawn["start"],
        "goal": drawn["goal"],
        "target": np.empty((size, n)),
        "sigma": np.empty((size, n)),
    }
    for rows, motion in planned:
        assert motion.hand is not None
        columns["target"][rows], columns["sigma"][rows] = motion.target, motion.sigma
        columns["duration"][rows], columns["settle"][rows] = motion.duration, motion.settle
        columns["time_scale"][rows] = motion.time_scale
        for name, values in batch_path_metrics(motion.t, motion.hand, motion.duration).items():
            columns[name][rows] = values
    trajectories = _samples(planned, offsets, spec.dtype)
    noise = None
    if spec.noise_samples:  # after every motion is planned: the noise draws follow the parameter draws
        noise = {name: [np.empty(0)] * size for name in NOISE}
        for rows, motion in planned:
            for name, paths in zip(NOISE, _noise_paths(spec, arm, motion, rows, drawn), strict=True):
                for row, path in zip(rows, paths, strict=True):
                    noise[name][row] = path
    return ShardArrays(columns, offsets, trajectories, noise)


def generate_shard(spec: DatasetSpec, k: int, folder: str) -> tuple[int, str]:
    """Generate shard ``k`` into ``folder`` (the ``shards`` folder) and return ``(k, sha256)`` of its file.

    The shard is computed on the calling thread only (:func:`mvreach.core.threads.serial`): Dask runs one such
    task per worker thread, one per core, and mvreach's own thread pool would share those cores. The first call
    in a process tunes its heap (:func:`tune_heap`).
    """
    tune_heap()
    with serial():
        arrays = shard_arrays(spec, k)
    path = Path(folder) / shard_name(k, spec.format)
    if spec.format == "zarr":
        write_atomic(lambda tmp: write_zarr(arrays, tmp), path)
        return k, sha256(path)
    return k, write_atomic(lambda tmp: write_parquet(arrays, tmp), path)
