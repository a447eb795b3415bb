"""One shard of a dataset: its motions drawn from the shard's own seed, written atomically as Parquet.

Shard k draws from ``np.random.SeedSequence(spec.seed).spawn(spec.n_shards)[k]`` only, so its bytes depend on
the spec alone, not on the workers nor on the order shards finish in. A shard file is written to a temporary
name in the same folder and renamed (``os.replace``) into place: a reader never sees half a shard.

Columns (one row per motion): ``motion`` (global index), ``shard``, ``duration`` [s], ``settle`` [s],
``start``, ``goal``, ``target`` [rad] and ``sigma`` (lists of n), the metrics of
:func:`mvreach.metrics.path_metrics` of the hand path, ``t`` [s] (list of N), and ``q`` [rad], ``qd``
[rad/s], ``qdd`` [rad/s^2] (lists of N lists of n) and ``hand`` [m] (lists of N lists of d).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from mvreach._checks import FloatArray
from mvreach._extras import require
from mvreach.dataset.spec import IK_DRAWS, DatasetSpec, SpecError, build_arm

__all__ = ["METRICS", "draw_hand_goal", "generate_shard", "shard_name", "shard_table", "write_shard"]

METRICS = ("path_area", "max_deviation_ratio", "peak_time_ratio", "peak_to_mean_speed")
#: Parquet encoding of the shards: byte-stream-split floats under zstd level 1 (measured on 2,000 motions of the
#: human arm, 53.9 MB raw: 42.6 MB in 0.18 s, against 49.3 MB in 0.26 s for plain zstd and 0.16 s uncompressed).
PARQUET_OPTIONS: dict[str, Any] = {
    "compression": "zstd",
    "compression_level": 1,
    "use_byte_stream_split": True,
    "use_dictionary": False,
}


def shard_name(k: int) -> str:
    """File name of shard ``k`` inside ``DIR/shards``."""
    return f"shard-{k:05d}.parquet"


def draw_hand_goal(
    arm: Any, spec: DatasetSpec, start: FloatArray, rng: np.random.Generator, draws: int = IK_DRAWS
) -> FloatArray:
    """Goal posture [rad] for a hand target [m] drawn from the spec's hand box, by IK from ``start``.

    Up to ``draws`` targets are drawn; ``SpecError`` naming ``goal.hand_low`` / ``goal.hand_high`` if none is
    reachable within the joint limits.
    """
    from mvreach.arms.ik import solve_ik

    assert spec.hand_low is not None and spec.hand_high is not None
    target = spec.hand_low
    for _ in range(draws):
        target = rng.uniform(spec.hand_low, spec.hand_high)
        try:
            return solve_ik(arm, target, start, restarts=3)
        except ValueError:
            continue
    raise SpecError(
        f"goal.hand_low / goal.hand_high: hand target {np.round(target, 4).tolist()} m is unreachable by the arm "
        "within its joint limits; shrink the hand box to the workspace"
    )


def _draw(spec: DatasetSpec, arm: Any, k: int) -> dict[str, Any]:
    """Start, goal, duration and sigma of every motion of shard ``k``, from the shard's own seed, plus the
    generator (its later draws are the shard's noise)."""
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed).spawn(spec.n_shards)[k])
    size = spec.shard_count(k)
    n = int(arm.n_joints)
    start = rng.uniform(spec.start_low, spec.start_high, size=(size, n))
    if spec.goal_low is not None and spec.goal_high is not None:
        goal = rng.uniform(spec.goal_low, spec.goal_high, size=(size, n))
    else:
        goal = np.stack([draw_hand_goal(arm, spec, start[i], rng) for i in range(size)])
    duration = spec.durations.draw(rng, size)
    sigma: Any = spec.sigma
    if isinstance(spec.sigma, tuple):
        sigma = rng.uniform(spec.sigma[0], spec.sigma[1], size=(size, n))
    elif isinstance(spec.sigma, np.ndarray | float):
        sigma = np.broadcast_to(spec.sigma, (size, n)).copy()
    return {"start": start, "goal": goal, "duration": duration, "sigma": sigma, "rng": rng}


def _fixed(array: FloatArray, pa: Any) -> Any:
    """fixed_size_list<double, width> of an array (rows, width)."""
    flat = np.ascontiguousarray(array, dtype=np.float64).reshape(-1)
    return pa.FixedSizeListArray.from_arrays(pa.array(flat, type=pa.float64()), array.shape[-1])


def _listed(offsets: FloatArray, values: Any, pa: Any) -> Any:
    return pa.ListArray.from_arrays(pa.array(offsets, type=pa.int32()), values)


class _RaggedColumn:
    """The values of one trajectory column of a shard, rows of different lengths, filled a duration group at a time.

    ``offsets`` (rows + 1,) are the first sample of each row in the flat buffer (N_i samples in row i).
    """

    def __init__(self, offsets: np.ndarray, width: int | None) -> None:
        self.offsets = offsets
        self.width = width
        self.flat = np.empty((int(offsets[-1]),) if width is None else (int(offsets[-1]), width))

    def fill(self, rows: np.ndarray, values: FloatArray) -> None:
        """Rows ``rows`` (G,) get ``values`` (G, N) or (G, N, width), N their common length."""
        where = self.offsets[rows][:, None] + np.arange(values.shape[1])
        self.flat[where] = values

    def arrow(self, pa: Any) -> Any:
        """list<double> or list<fixed_size_list<double, width>>."""
        values = pa.array(self.flat, type=pa.float64()) if self.width is None else _fixed(self.flat, pa)
        return _listed(self.offsets, values, pa)


def _noise_column(samples: list[FloatArray], pa: Any) -> Any:
    """list<list<fixed_size_list<double, width>>> of per-motion arrays (K, M_i, width): K sample paths each."""
    per_path = np.concatenate([[0], np.cumsum([m for array in samples for m in [array.shape[1]] * array.shape[0]])])
    per_motion = np.concatenate([[0], np.cumsum([array.shape[0] for array in samples])])
    flat = np.concatenate([array.reshape(-1, array.shape[2]) for array in samples])
    return _listed(per_motion, _listed(per_path, _fixed(flat, pa), pa), pa)


def _noise_paths(
    spec: DatasetSpec, arm: Any, motion: Any, rows: np.ndarray, drawn: dict[str, Any]
) -> tuple[list[FloatArray], list[FloatArray], list[FloatArray]]:
    """``spec.noise_samples`` Monte Carlo paths (eq. 39, :func:`mvreach.simulate`) of every motion of a duration
    group over [0, t_f], at the sample period: times (M,), joint paths (K, M, n) [rad] and hand paths (K, M, d)."""
    from mvreach.stochastic.simulate import simulate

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
        times.append(ensemble.t)
        joints.append(ensemble.q)
        hands.append(np.asarray(arm.fk(ensemble.q)))
    return times, joints, hands


def shard_table(spec: DatasetSpec, k: int) -> Any:
    """Generate shard ``k`` and return it as a ``pyarrow.Table`` (rows in motion order).

    Motions of the same duration are planned as one batch (:func:`mvreach.reach`) and measured as one
    (:func:`mvreach.metrics.batch_path_metrics`). Warnings of the planner (joint limits left on the way,
    sigma-table ranges) are silenced: the dataset keeps every motion as planned.
    """
    pa = require("pyarrow", "dataset", "mvreach datasets")
    from mvreach.metrics import batch_path_metrics
    from mvreach.planning.reach import reach

    arm = build_arm(spec.arm)
    drawn = _draw(spec, arm, k)
    size = spec.shard_count(k)
    groups, group_of = np.unique(drawn["duration"], return_inverse=True)
    # the settling time of a preset scales with t_f: the sample count of a group is known only once it is planned
    motions = []
    for index, duration in enumerate(groups):
        rows = np.flatnonzero(group_of == index)
        options: dict[str, Any] = {"arm": arm, "rate": spec.rate}
        if spec.preset is not None:
            options["preset"] = spec.preset
        sigma = drawn["sigma"]
        if sigma is not None:
            options["sigma"] = sigma if isinstance(sigma, str) else sigma[rows]
        for name in ("settle", "lag", "weights"):
            if getattr(spec, name) is not None:
                options[name] = getattr(spec, name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            motions.append((rows, reach(drawn["start"][rows], drawn["goal"][rows], float(duration), **options)))
    lengths = np.empty(size, dtype=np.int64)
    for rows, motion in motions:
        lengths[rows] = motion.t.shape[0]
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32)
    n, d = int(arm.n_joints), int(arm.hand_dim)
    columns = {name: _RaggedColumn(offsets, width) for name, width in (("t", None), ("q", n), ("qd", n),
                                                                        ("qdd", n), ("hand", d))}  # fmt: skip
    target, sigma_used = np.empty((size, n)), np.empty((size, n))
    durations, settles = np.empty(size), np.empty(size)
    metrics = {name: np.empty(size) for name in METRICS}
    noise: dict[str, list[Any]] = {name: [None] * size for name in ("noise_t", "noise_q", "noise_hand")}
    for rows, motion in motions:
        assert motion.hand is not None
        columns["t"].fill(rows, np.broadcast_to(motion.t, (rows.size, motion.t.shape[0])))
        for name in ("q", "qd", "qdd", "hand"):
            columns[name].fill(rows, getattr(motion, name))
        target[rows], sigma_used[rows] = motion.target, motion.sigma
        durations[rows], settles[rows] = motion.duration, motion.settle
        for name, values in batch_path_metrics(motion.t, motion.hand, motion.duration).items():
            metrics[name][rows] = values
    if spec.noise_samples:  # after every motion is planned: the noise draws follow the parameter draws
        for rows, motion in motions:
            for name, paths in zip(noise, _noise_paths(spec, arm, motion, rows, drawn), strict=True):
                for row, path in zip(rows, paths, strict=True):
                    noise[name][row] = path
    first = k * spec.shard_size
    data = {
        "motion": pa.array(np.arange(first, first + size, dtype=np.int64)),
        "shard": pa.array(np.full(size, k, dtype=np.int32)),
        "duration": pa.array(durations),
        "settle": pa.array(settles),
        "start": _fixed(drawn["start"], pa),
        "goal": _fixed(drawn["goal"], pa),
        "target": _fixed(target, pa),
        "sigma": _fixed(sigma_used, pa),
        **{name: pa.array(metrics[name]) for name in METRICS},
        **{name: column.arrow(pa) for name, column in columns.items()},
    }
    if spec.noise_samples:
        time_offsets = np.concatenate([[0], np.cumsum([times.shape[0] for times in noise["noise_t"]])])
        data["noise_t"] = _listed(time_offsets, pa.array(np.concatenate(noise["noise_t"])), pa)
        data["noise_q"] = _noise_column(noise["noise_q"], pa)
        data["noise_hand"] = _noise_column(noise["noise_hand"], pa)
    return pa.table(data)


def write_shard(table: Any, path: Path) -> None:
    """Write ``table`` to ``path`` atomically: a temporary file in the same folder, then ``os.replace``."""
    pq = require("pyarrow.parquet", "dataset", "mvreach datasets")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp, **PARQUET_OPTIONS)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def generate_shard(spec: DatasetSpec, k: int, folder: str) -> tuple[int, str]:
    """Generate shard ``k`` into ``folder`` (the ``shards`` folder) and return ``(k, sha256)`` of its file."""
    from mvreach.dataset.manifest import sha256

    path = Path(folder) / shard_name(k)
    write_shard(shard_table(spec, k), path)
    return k, sha256(path)
