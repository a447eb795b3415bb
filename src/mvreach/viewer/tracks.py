"""The motions a viewer shows, checked and sampled at the viewer's frames.

A motion is anything with ``t`` (N,) [s] and ``q`` (N, n) [rad]: a :class:`~mvreach.Motion`, a
:class:`~mvreach.human.baselines.MinimumJerkMotion` or a recorded :class:`~mvreach.human.dataset.Trial`.
Each becomes a :class:`Track` with a label and a colour; its hand path and hand speed come from the arm's
kinematics as drawn (so every motion is measured the same way), at the motion's own samples.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mvreach._checks import FloatArray, as_float_array, increasing_times
from mvreach.viewer.part_types import ArmParts

#: Colours (RGB, 0-255) of the motions, in order: blue, orange, green, red, purple, brown.
COLOURS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75))
#: Default labels of the first motions when none are given.
DEFAULT_LABELS = ("mvreach", "minimum jerk", "recorded")
#: Most frames a viewer records or scrubs (about 55 minutes at 30 fps; each frame costs about 4 ms and 0.4 kB of
#: HTML for two Panda arms).
MAX_FRAMES = 100_000
#: What ``motions`` may be, for messages.
ACCEPTED_MOTIONS = "a Motion or anything with t and q, a sequence of them, or a mapping label -> motion"


@dataclass(frozen=True)
class Track:
    """One motion as the viewer shows it.

    Attributes
    ----------
    label : str
        Its name in the scene.
    colour : tuple of 3 int
        RGB (0-255) of its arm, trail and speed curve.
    t : ndarray, shape (N,)
        The motion's sample times [s], from 0.
    q : ndarray, shape (N, n)
        Joint angles [rad].
    hand : ndarray, shape (N, 3)
        Hand point [m] in the display frame (from the drawn kinematics).
    speed : ndarray, shape (N,)
        Hand speed [m/s], the norm of the central-difference derivative of ``hand``.
    """

    label: str
    colour: tuple[int, int, int]
    t: FloatArray
    q: FloatArray
    hand: FloatArray
    speed: FloatArray

    @property
    def end(self) -> float:
        """Time of the last sample [s]."""
        return float(self.t[-1])

    def at(self, times: FloatArray) -> FloatArray:
        """Joint angles (M, n) [rad] at ``times`` (M,) [s], linearly interpolated; held after the end."""
        return np.stack([np.interp(times, self.t, column) for column in self.q.T], axis=-1)


def _named(motions: object, labels: Sequence[str] | None) -> list[tuple[str, object]]:
    if isinstance(motions, Mapping):
        if labels is not None:
            raise ValueError("labels must not be given when motions is a mapping of label -> motion")
        if not motions:
            raise ValueError(f"motions must hold at least one motion ({ACCEPTED_MOTIONS}); got an empty mapping")
        return [(str(label), motion) for label, motion in motions.items()]
    if isinstance(motions, str | bytes):
        raise TypeError(f"motions must be {ACCEPTED_MOTIONS}, got a string {motions[:40]!r}")
    items = list(motions) if isinstance(motions, Sequence) and not hasattr(motions, "q") else [motions]
    if not items:
        raise ValueError(
            f"motions must hold at least one motion ({ACCEPTED_MOTIONS}); got an empty {type(motions).__name__}"
        )
    if labels is None:
        labels = [DEFAULT_LABELS[k] if k < len(DEFAULT_LABELS) else f"motion {k + 1}" for k in range(len(items))]
    if isinstance(labels, str | bytes) or not isinstance(labels, Sequence):
        raise TypeError(f"labels must be a sequence of str, one per motion, got {type(labels).__name__} {labels!r:.40}")
    labels = list(labels)
    if len(labels) != len(items):
        raise ValueError(f"labels must hold one label per motion ({len(items)}), got {len(labels)}")
    return list(zip((str(label) for label in labels), items, strict=True))


def make_tracks(motions: object, arm: object, parts: ArmParts, labels: Sequence[str] | None = None) -> list[Track]:
    """Check ``motions`` (one, a sequence, or a mapping label -> motion) and make their tracks.

    Raises
    ------
    TypeError
        If ``motions`` is a string, a motion has no ``t`` and ``q`` or they are not arrays of numbers, or
        ``labels`` is not a sequence.
    ValueError
        If there is no motion; a motion is a batch, its ``q`` is not (N, n) for the arm's n joints, holds NaN
        or inf, its ``t`` has fewer than 2 samples, is not strictly increasing or does not match ``q``, or its
        samples are so close that the hand speed overflows; or the labels do not match the motions.
    """
    n = int(getattr(arm, "n_joints", 0))
    tracks = []
    for k, (label, motion) in enumerate(_named(motions, labels)):
        where = f"motion {label!r}"
        if not (hasattr(motion, "t") and hasattr(motion, "q")):
            raise TypeError(f"{where} must have t (N,) and q (N, n), got {type(motion).__name__}")
        q = as_float_array(f"{where}: q", motion.q)
        if q.ndim == 3:
            raise ValueError(f"{where} is a batch {q.shape}; give its motions one by one (e.g. motion.first())")
        if q.ndim != 2 or q.shape[1] != n:
            raise ValueError(f"{where}: q must have shape (N, {n}) for this arm's {n} joints, got {q.shape}")
        t = increasing_times(f"{where}: t", motion.t)
        if t.shape[0] != q.shape[0]:
            raise ValueError(f"{where}: t has {t.shape[0]} samples but q has {q.shape[0]}")
        t = t - t[0]
        hand = parts.pose(q)[1]
        with np.errstate(over="ignore", invalid="ignore"):
            speed = np.linalg.norm(np.gradient(hand, t, axis=0), axis=-1)
        if not np.isfinite(speed).all():
            raise ValueError(
                f"{where}: the hand speed overflows; its samples are {np.diff(t).min():.3g} s apart at the closest "
                "(t is in seconds)"
            )
        tracks.append(Track(label, COLOURS[k % len(COLOURS)], t, q, hand, speed))
    return tracks


def frame_times(tracks: Sequence[Track], fps: float) -> FloatArray:
    """The viewer's frame times [s]: ``k / fps`` from 0 up to the longest motion's end, which is the last.

    Raises
    ------
    ValueError
        If there are no tracks, or more than :data:`MAX_FRAMES` frames.
    """
    if not tracks:
        raise ValueError("tracks must hold at least one track")
    end = max(track.end for track in tracks)
    if end * fps >= MAX_FRAMES:
        raise ValueError(
            f"motions: the longest lasts {end:.4g} s, {end * fps:.3g} frames at fps {fps:g}, more than MAX_FRAMES = "
            f"{MAX_FRAMES:,}; lower fps or view a shorter motion"
        )
    times = np.arange(int(np.floor(end * fps + 1e-9)) + 1) / fps
    return times if np.isclose(times[-1], end) else np.append(times, end)
