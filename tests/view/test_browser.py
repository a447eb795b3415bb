"""The exported HTML in headless Chromium with the network disabled: the arm is drawn, the slider moves it.

Needs Debian's ``chromium`` (installed by the project's test set-up) and websocket-client; skipped without
them, and with ``SKIP_CHROMIUM=1`` in the environment (``make test SKIP_CHROMIUM=1``). The page is opened from
a file; request interception fails every request that is not file:, data: or blob: (none may be made). The
slider is moved with real mouse clicks on viser's playback bar (which pauses playback at the time clicked); the
first click comes while the player plays, as a user's would, and each click must leave the slider at the time
under the pointer: on a busy machine a click during playback used to land one slow frame later, or wrap to 0 s
with the arms left at the end (why, and the page's fix: mvreach.viewer.seek_pause).
Nothing waits a fixed time: the page reports how far it has drawn on ``window.mvreachView``
(mvreach.viewer.render_signal), and each screenshot waits, with a generous deadline, for the scene to be drawn
and at rest after the click.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser")
pytest.importorskip("websocket")
pytest.importorskip("PIL")

from view.chromium import Browser, chromium_path  # noqa: E402

import mvreach as mr  # noqa: E402
from mvreach.arms import load_arm  # noqa: E402
from mvreach.human.baselines import minimum_jerk_joint  # noqa: E402
from mvreach.viewer import view  # noqa: E402

#: ``make test SKIP_CHROMIUM=1`` (the Makefile exports it) installs no chromium and skips this test.
SKIP_CHROMIUM = os.environ.get("SKIP_CHROMIUM", "") not in ("", "0")
pytestmark = [
    pytest.mark.skipif(SKIP_CHROMIUM, reason="SKIP_CHROMIUM is set (make test SKIP_CHROMIUM=1): browser test skipped"),
    pytest.mark.skipif(chromium_path() is None, reason="needs Debian's chromium (apt-get install chromium)"),
]

START = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
GOAL = np.array([0.6, 0.2, 0.0, -1.2, 0.0, 1.8, 0.8])
#: The first motion's colour (mvreach.viewer.tracks.COLOURS[0], blue) as lit: blue well above red.
BLUE_MARGIN = 60
#: Share of the scene's pixels that the blue Panda covers at least (measured at 1280 x 760: 1.8 %; with the
#: arms' meshes hidden, the blue speed curve and trail alone cover 0.23 %).
MIN_ARM_SHARE = 0.007
#: Share of the scene's pixels that change between t = 2 % and 60 % of the slider at least (measured: 8.2 %;
#: 0.25 % with the arms' meshes hidden: the cursor, labels and trails).
MIN_CHANGED_SHARE = 0.015
SLIDER = "document.querySelector('.mantine-Slider-root')"
#: The part of the slider whose width spans the recording (Mantine's track container, inside the root's margins).
TRACK = "document.querySelector('.mantine-Slider-trackContainer')"
#: The slider's value [s] and its end, the recording's duration [s] (its thumb is hidden but keeps the ARIA values).
THUMB = "document.querySelector('.mantine-Slider-thumb')"
#: viser's play / pause button while the player plays.
PLAYING = "document.querySelector('.tabler-icon-player-pause-filled') !== null"
#: How far [px of the track] the slider's value may lie from the pointer (Mantine rounds to its 1e-4 s step).
SLIDER_PX = 2.0
#: Frames the renderer draws at rest (no scene message pending, the same draw calls) before a screenshot.
STEADY_FRAMES = 8
SIGNAL = "window.mvreachView"
#: JavaScript for an element's box [left, top, width, height] [CSS px]; format with the element's expression.
_RECT = "(e => {{const r = e.getBoundingClientRect(); return [r.left, r.top, r.width, r.height];}})({})"


def _frames(browser: Browser) -> int:
    """Frames the page's renderer has drawn so far."""
    return int(browser.evaluate(f"{SIGNAL} ? {SIGNAL}.frames : 0"))


def _wait_until_drawn_at_rest(browser: Browser, after: int) -> None:
    """Wait until the scene changed after renderer frame ``after`` and then stayed at rest for STEADY_FRAMES."""
    browser.wait_for(
        f"(s => s !== undefined && s.steadySince > {after} && s.frames - s.steadySince >= {STEADY_FRAMES})({SIGNAL})",
        report=f"JSON.stringify({SIGNAL})",
    )


def _scene(image: np.ndarray, canvas: list[float]) -> np.ndarray:
    left, top, width, height = (int(round(value)) for value in canvas)
    return image[top : top + height, left : left + width].astype(int)


def _click_slider(browser: Browser, fraction: float) -> float:
    """Click the time slider at ``fraction`` of its length; the time [s] the player then shows.

    Fails unless the slider then holds the time under the pointer (within SLIDER_PX pixels).
    """
    left, top, width, height = browser.evaluate(_RECT.format(SLIDER))
    track_left, _, track_width, _ = browser.evaluate(_RECT.format(TRACK))
    duration = float(browser.evaluate(f"{THUMB}.getAttribute('aria-valuemax')"))
    x = left + fraction * width
    before = _frames(browser)
    browser.click(x, top + height / 2.0)
    _wait_until_drawn_at_rest(browser, before)
    clicked = float(np.clip((x - track_left) / track_width, 0.0, 1.0)) * duration
    held = float(browser.evaluate(f"{THUMB}.getAttribute('aria-valuenow')"))
    tolerance = SLIDER_PX / track_width * duration
    assert abs(held - clicked) <= tolerance, (
        f"a click at {clicked:.4f} s of {duration:.2f} s left the slider at {held:.4f} s (the player went on playing)"
    )
    return float(browser.evaluate("document.querySelector('.mantine-NumberInput-input').value"))


def test_exported_panda_is_drawn_offline_and_the_slider_moves_it(tmp_path):
    arm = load_arm("panda")
    motion = mr.reach(START, GOAL, 0.8, arm=arm)
    path = view([motion, minimum_jerk_joint(START, GOAL, motion.t)], arm, html=tmp_path / "panda.html")
    shots = Path(os.environ.get("MVREACH_VIEW_SHOTS", tmp_path))
    with Browser() as browser:
        browser.open(path)
        browser.wait_for(f"document.querySelector('canvas') !== null && {SLIDER} !== null")
        canvas = browser.evaluate(_RECT.format("document.querySelector('canvas')"))
        browser.wait_for(f"{SIGNAL} !== undefined && {SIGNAL}.frames >= {STEADY_FRAMES}")  # the player has drawn
        assert browser.evaluate(PLAYING), "the player does not play when the page opens"
        early = _click_slider(browser, 0.02)  # during playback
        assert not browser.evaluate(PLAYING), "a click on the slider did not pause the player"
        before = _scene(browser.screenshot(shots / "viewer_early.png"), canvas)
        late = _click_slider(browser, 0.6)
        after = _scene(browser.screenshot(shots / "viewer_late.png"), canvas)
        assert browser.blocked == [], f"the page asked the network for {browser.blocked}"
        assert all(url.startswith(("file:", "data:", "blob:")) for url in browser.requested)
    assert early < 0.1 < late
    blue = (before[..., 2] - before[..., 0] > BLUE_MARGIN) & (before[..., 2] > 120)
    assert blue.mean() > MIN_ARM_SHARE, f"the arm covers {blue.mean():.2%} of the scene"
    changed = np.abs(after - before).sum(axis=-1) > 30
    assert changed.mean() > MIN_CHANGED_SHARE, f"moving the slider changed {changed.mean():.2%} of the scene"
