"""3-D viewer of motions (viser): a self-contained HTML file or a live local server.

``view(motions, arm, html=PATH)`` writes one HTML file that loads nothing from the network; without
``html`` a live server starts on localhost. Several motions (mvreach, minimum jerk, a recorded trial) stand
side by side on copies of one arm, each with a hand trail, a label with its hand speed, and one curve in a
hand-speed plot over time; viser's player (HTML) or the panel (live) has play / pause and a time slider.

Modules: :mod:`~mvreach.viewer.part_types` (what is drawn), :mod:`~mvreach.viewer.parts` (which parts),
:mod:`~mvreach.viewer.urdf_meshes` (URDF meshes), :mod:`~mvreach.viewer.capsules` (capsules from kinematics),
:mod:`~mvreach.viewer.tracks` (motions as shown), :mod:`~mvreach.viewer.scene` (the scene),
:mod:`~mvreach.viewer.live` (live controls), :mod:`~mvreach.viewer.render_signal` and
:mod:`~mvreach.viewer.seek_pause` (the exported page's inline scripts), :mod:`~mvreach.viewer.api` (:func:`view`).
viser is an optional extra: ``pip install 'mvreach[view]'``.
"""

from __future__ import annotations

from mvreach.viewer.api import view
from mvreach.viewer.parts import ArmParts, Part, arm_parts

__all__ = ["ArmParts", "Part", "arm_parts", "view"]
