"""A seek on the exported player's time slider pauses playback first, so the player lands on the time clicked.

viser's player (its client's ``FilePlayback``) advances the time from a 120 Hz interval by the wall-clock
time since the interval's previous tick, and a click on the time slider (``updateCurrentTime``) sets the
time and asks React to pause. The slider reports the click from an animation-frame callback (Mantine's
``useMove``), so the pause is rendered in a later task; when a frame takes long to draw (software WebGL on
a busy machine: 1-4 s a frame), the overdue interval tick can run first and add the whole frame time to the
clicked time: the player shows a later time, or, past the end, wraps to 0 s while the arms stay at the
last frame (seen in the browser test on 2 busy cores: a click at 0.02 s left the slider at 0 s and the
arms at the end of the motion).

The script (inline, the page stays offline) pauses playback, with viser's own pause button, when a pointer
goes down on the playback bar's slider while the player plays. A click is a discrete event, so React
renders the pause and stops the interval before the slider's frame callback seeks. It changes nothing
else: viser's seek pauses anyway. Without the button (another viser layout) the script does nothing.
"""

from __future__ import annotations

SEEK_PAUSE_SCRIPT = (
    "<script>/* mvreach: a seek on the time slider pauses playback first, see mvreach.viewer.seek_pause */"
    'window.addEventListener("pointerdown", (event) => {'
    'const slider = event.target instanceof Element ? event.target.closest(".mantine-Slider-root") : null;'
    "const bar = slider ? slider.parentElement : null;"
    'const playing = bar ? bar.querySelector(":scope > button .tabler-icon-player-pause-filled") : null;'
    'if (playing) playing.closest("button").click();'
    "}, true);</script>"
)
