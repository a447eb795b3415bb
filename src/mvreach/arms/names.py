"""The arms known by name, listed once: :func:`~mvreach.arms.robots.load_arm`, the command line's ``--arm`` and
the dataset spec's ``[arm] name`` all take these (the factory is :func:`mvreach.arms.factory.build_arm`).

A module of its own, free of the arms' code, so the command line can list the names without loading them.
"""

from __future__ import annotations

#: Arms by name: the built-in :class:`~mvreach.arms.human.HumanArm` and the example-robot-data robots.
ARM_NAMES: tuple[str, ...] = ("human", "panda", "ur5", "human_urdf")
#: Those of :data:`ARM_NAMES` whose models come from example-robot-data (the ``robots`` extra).
ROBOT_ARM_NAMES: tuple[str, ...] = ("panda", "ur5", "human_urdf")
#: The planar chain, which needs its link lengths besides its name (the dataset spec's ``name = "planar"``).
PLANAR_ARM_NAME = "planar"
#: Every name :func:`~mvreach.arms.factory.build_arm` takes, in the order its messages list them.
BUILDABLE_ARM_NAMES: tuple[str, ...] = (ARM_NAMES[0], PLANAR_ARM_NAME, *ARM_NAMES[1:])
