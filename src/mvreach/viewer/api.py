"""``view``: look at motions on an arm in 3-D, as one self-contained HTML file or on a live local server."""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mvreach._checks import file_path, has_attributes, real_scalar
from mvreach._extras import require
from mvreach.viewer.live import add_controls
from mvreach.viewer.parts import arm_parts
from mvreach.viewer.render_signal import RENDER_SIGNAL_SCRIPT
from mvreach.viewer.scene import Stage, build_stage
from mvreach.viewer.seek_pause import SEEK_PAUSE_SCRIPT
from mvreach.viewer.tracks import frame_times, make_tracks

#: Host the live server listens on unless told otherwise: this machine only.
LOCAL_HOST = "127.0.0.1"


def _viser() -> Any:
    return require("viser", "view", "the 3-D viewer (mvreach.viewer)")


def _check_options(arm: object, fps: object, hold: object, html: object) -> tuple[float, float, Path | None]:
    """The checked ``fps`` [1/s], ``hold`` [s] and HTML path (None for the live server); raise naming the option."""
    has_attributes("arm", arm, ("n_joints", "fk"), "an Arm (PlanarArm, HumanArm, UrdfArm, mvreach.arms.load_arm(...))")
    rate, seconds = real_scalar("fps", fps), real_scalar("hold", hold)  # TypeError for bools, strings, ...
    if not 1.0 <= rate <= 240.0:
        raise ValueError(f"fps must be a number of frames per second in [1, 240], got {fps!r}")
    if not 0.0 <= seconds <= 60.0:
        raise ValueError(f"hold must be a time [s] in [0, 60], got {hold!r}")
    if html is None:
        return rate, seconds, None
    path = file_path("html", html)
    if path.is_dir():
        raise ValueError(f"html must name a file to write, got the folder {path} (e.g. {path / 'view.html'})")
    if not path.parent.is_dir():
        raise ValueError(f"html: cannot write {path}: folder {path.parent} does not exist")
    return rate, seconds, path


def view(
    motions: object,
    arm: object,
    *,
    labels: Sequence[str] | None = None,
    html: str | os.PathLike[str] | None = None,
    fps: float = 30.0,
    hold: float = 0.5,
    detail: str = "visual",
    host: str = LOCAL_HOST,
    port: int = 8080,
    block: bool = False,
) -> Any:
    """Show motions on an arm in 3-D with viser: side by side, with hand trails and hand speed over time.

    Parameters
    ----------
    motions : Motion, sequence of motions, or mapping label -> motion
        Anything with ``t`` (N,) [s] and ``q`` (N, n) [rad] for the arm's n joints: :class:`mvreach.Motion`,
        :func:`mvreach.human.baselines.minimum_jerk_joint`'s result, a recorded
        :class:`~mvreach.human.dataset.Trial`. Each is drawn on its own copy of the arm, side by side.
    arm : Arm
        The arm: a URDF arm is drawn with its meshes when they are found (``package://`` paths resolved),
        other arms with capsules along their joints (:mod:`mvreach.viewer.parts`).
    labels : sequence of str, optional
        One label per motion; default ``"mvreach"``, ``"minimum jerk"``, ``"recorded"``, ``"motion 4"``, ...
        (not with a mapping, whose keys are the labels).
    html : path-like, optional
        Write one self-contained HTML file here (it loads nothing from the network) and return its path.
        It plays the motions in real time with viser's player: play / pause, a time slider, the speed.
        Without it, a live server starts on ``host:port`` (its address is printed).
    fps : float
        Frames per second [1, 240] sampled from the motions (linear interpolation of q).
    hold : float
        Time [s] the HTML player holds the last frame before it loops.
    detail : {"visual", "collision"}
        Which URDF meshes to prefer; collision meshes are coarser and give smaller files.
    host, port : str, int
        Where the live server listens (default this machine only; the next free port from ``port``).
    block : bool
        Live server only: serve until interrupted (Ctrl-C), then stop the server and return None.

    Returns
    -------
    pathlib.Path or viser.ViserServer or None
        The HTML file written; else the running live server (call its ``stop()``), or None after ``block``.

    Raises
    ------
    mvreach.MissingExtraError
        If viser is not installed (``pip install 'mvreach[view]'``).
    ValueError, TypeError
        For no motions, motions that do not fit the arm (see :func:`mvreach.viewer.tracks.make_tracks`), more
        than :data:`~mvreach.viewer.tracks.MAX_FRAMES` frames, an ``arm`` that is not an arm, or bad options.
    """
    fps, hold, path = _check_options(arm, fps, hold, html)
    viser = _viser()
    parts = arm_parts(arm, detail)
    tracks = make_tracks(motions, arm, parts, labels)
    times = frame_times(tracks, fps)
    if path is not None:
        return write_html(viser, parts, tracks, times, path, hold)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    stage = build_stage(server, parts, tracks, times)
    add_controls(stage, fps)
    print(f"mvreach view: serving on http://{host}:{server.get_port()} (Ctrl-C stops it)", flush=True)
    if not block:
        return server
    try:
        server.sleep_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return None


def write_html(viser: Any, parts: Any, tracks: Any, times: Any, path: Path, hold: float) -> Path:
    """Record the scene frame by frame (one frame per entry of ``times``) and write it as one HTML file.

    A viser server is needed to build the scene: it listens on an ephemeral port of 127.0.0.1 while the
    scene is recorded and is stopped before returning. Two inline scripts go at the end of the page's
    ``<head>``: the page reports how far it has drawn on ``window.mvreachView``
    (:mod:`mvreach.viewer.render_signal`), and a seek on the time slider pauses playback first, so that the
    player lands on the time clicked also when frames are slow to draw (:mod:`mvreach.viewer.seek_pause`).
    """
    with contextlib.redirect_stdout(io.StringIO()):  # viser prints its address and "Server stopped"
        server = viser.ViserServer(host=LOCAL_HOST, port=0, verbose=False)
        try:
            stage: Stage = build_stage(server, parts, tracks, times)
            serializer = server.get_scene_serializer()
            for k in range(1, times.shape[0]):
                serializer.insert_sleep(float(times[k] - times[k - 1]))
                stage.show(k, grow_trail=True)
            serializer.insert_sleep(max(float(hold), 1e-3))
            text = _add_to_head(serializer.as_html(), (RENDER_SIGNAL_SCRIPT, SEEK_PAUSE_SCRIPT))
        finally:
            server.stop()
    path.write_text(text, encoding="utf-8")
    return path


def _add_to_head(html: str, scripts: Sequence[str]) -> str:
    """``html`` (a viser page with a ``</head>`` tag) with ``scripts`` inserted, in order, before ``</head>``."""
    head_end = html.index("</head>")
    return html[:head_end] + "".join(scripts) + html[head_end:]
