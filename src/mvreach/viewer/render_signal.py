"""A rendered-state signal in the exported HTML: how far the page has drawn its scene, on ``window``.

The HTML that :func:`mvreach.viewer.view` writes plays a viser recording; when the scene is on screen
depends on the machine (a busy one renders later). The page therefore keeps ``window.mvreachView`` up to
date, so that a test or an embedding page can poll it instead of waiting a fixed time:

``frames``
    Frames the viewer's WebGL renderer has drawn (three.js ``renderer.info.render.frame``).
``steadySince``
    The frame since which the scene has been steady: no scene message pending in viser's message queue
    and the same draw calls, triangles, lines and points in every frame drawn since.
``pending``
    Whether scene messages were waiting at the last frame.

The scene is drawn and at rest once ``frames - steadySince`` reaches a few frames. The script is inline
(the page stays offline) and reads the hooks that viser's client sets on ``window`` for its own end-to-end
tests (``__viserMutable``, ``__viserTestpoints``); before they exist, ``frames`` stays 0.
"""

from __future__ import annotations

#: Name of the signal's object on ``window``.
SIGNAL_NAME = "mvreachView"

RENDER_SIGNAL_SCRIPT = (
    "<script>/* mvreach: rendered-state signal, see mvreach.viewer.render_signal */"
    "(() => {"
    f"const state = {{frames: 0, steadySince: 0, pending: true}}; window.{SIGNAL_NAME} = state;"
    'let drawnBefore = "";'
    "const tick = () => {"
    "const mutable = window.__viserMutable, testpoints = window.__viserTestpoints;"
    "const info = testpoints && testpoints.rendererInfo;"
    "if (mutable && info && info.render.frame !== state.frames) {"
    'const pending = mutable.messageQueue.length > 0 || mutable.getRenderRequestState !== "ready";'
    "const r = info.render, drawn = [r.calls, r.triangles, r.lines, r.points].join();"
    "if (pending || drawn !== drawnBefore) state.steadySince = r.frame;"
    "drawnBefore = drawn; state.frames = r.frame; state.pending = pending;"
    "}"
    "requestAnimationFrame(tick);"
    "};"
    "requestAnimationFrame(tick);"
    "})();</script>"
)
