"""The environment a ROS 2 node of mvreach runs in: DDS discovery on this machine only, logs in a folder of its own.

The pip wheels of ROS 2 (the ``ros2`` extra) need three variables besides the ones their bootstrapper sets
(``LD_LIBRARY_PATH``): ``AMENT_PREFIX_PATH`` (for ament_index, the installation prefix), ``ROS_HOME`` /
``ROS_LOG_DIR`` (else rcl writes to ``~/.ros``), and ``ROS_AUTOMATIC_DISCOVERY_RANGE``. mvreach sets the last one
to ``LOCALHOST`` wherever it starts a node and the variable is not set, so that no discovery traffic leaves the
loopback interface unless the user asks for it (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, MutableMapping
from pathlib import Path

__all__ = ["DISCOVERY_VARIABLE", "LOCALHOST", "local_environment", "prepare_environment"]

#: The variable that bounds DDS discovery (ROS 2 Iron and later), and its loopback-only value.
DISCOVERY_VARIABLE, LOCALHOST = "ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"
#: Largest ROS_DOMAIN_ID that maps to valid UDP ports on Linux (the ROS 2 documentation's 0-101).
MAX_DOMAIN_ID = 101


def prepare_environment(environ: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Fill in what a node needs before ``rclpy.init``, without overriding what the user set.

    Sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and ``AMENT_PREFIX_PATH`` (the Python prefix, where the
    wheels install their share/ folder) when they are not set.

    Parameters
    ----------
    environ : mutable mapping of str to str, optional
        The environment to fill in; default ``os.environ`` (what rcl reads).

    Returns
    -------
    dict of str to str
        The variables it set (empty when all were set already).

    Examples
    --------
    >>> prepare_environment({"AMENT_PREFIX_PATH": "/opt/ros"})
    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    """
    target = os.environ if environ is None else environ
    wanted = {DISCOVERY_VARIABLE: LOCALHOST, "AMENT_PREFIX_PATH": sys.prefix}
    added = {name: value for name, value in wanted.items() if not target.get(name)}
    target.update(added)
    return added


def local_environment(domain_id: int, home: str | Path, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """An environment for a ROS 2 process on this machine only: loopback discovery, its own domain and folder.

    For tests, examples and scripts that start nodes in subprocesses.

    Parameters
    ----------
    domain_id : int
        ``ROS_DOMAIN_ID``, 0 to 101; give each test its own, so that tests never see each other's nodes.
    home : str or path-like
        ``ROS_HOME``; logs go to ``home/log`` (``ROS_LOG_DIR``). Use a temporary folder.
    base : mapping of str to str, optional
        The environment to start from; default ``os.environ``.

    Returns
    -------
    dict of str to str
        ``base`` with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, ``ROS_DOMAIN_ID``, ``ROS_HOME``,
        ``ROS_LOG_DIR`` and ``AMENT_PREFIX_PATH`` set (the last one only when ``base`` has none).

    Examples
    --------
    >>> env = local_environment(42, "/tmp/ros-home", base={})
    >>> env["ROS_AUTOMATIC_DISCOVERY_RANGE"], env["ROS_DOMAIN_ID"], env["ROS_LOG_DIR"]
    ('LOCALHOST', '42', '/tmp/ros-home/log')
    """
    if isinstance(domain_id, bool) or not isinstance(domain_id, int):
        raise TypeError(f"domain_id must be an int, got {type(domain_id).__name__}")
    if not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise ValueError(f"domain_id must lie in 0..{MAX_DOMAIN_ID}, got {domain_id}")
    folder = Path(home)
    env = dict(os.environ if base is None else base)
    env.update(
        {
            DISCOVERY_VARIABLE: LOCALHOST,
            "ROS_DOMAIN_ID": str(domain_id),
            "ROS_HOME": str(folder),
            "ROS_LOG_DIR": str(folder / "log"),
        }
    )
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return env
