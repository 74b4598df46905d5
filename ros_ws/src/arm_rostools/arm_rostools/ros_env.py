"""ROS 2 environment for the processes we start: isolated discovery and an exclusive domain.

Every graph this project starts (``arm run``, the test harness, CI) uses localhost-only
discovery (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and a ``ROS_DOMAIN_ID`` that no other
run on the machine holds at the same time. Exclusivity comes from an advisory lock file per
domain id (``flock``), held for as long as the :class:`DomainLease` is open; the kernel drops
the lock when the holder dies, so a crashed run never leaks its domain.
"""

from __future__ import annotations

import fcntl
import os
import sys
import tempfile
from pathlib import Path

#: Domain ids handed out. Fast DDS maps domain d to UDP ports 7400 + 250 d; ids above 101
#: collide with the Linux ephemeral port range (ROS 2 "Domain ID" concept page).
DOMAIN_RANGE = range(1, 102)
LOCK_DIR = Path(tempfile.gettempdir()) / "arm_ros_domains"


class DomainExhaustedError(RuntimeError):
    """Every domain id of :data:`DOMAIN_RANGE` is held by another live run."""


class DomainLease:
    """An exclusive ROS domain id, held until :meth:`release` (or process exit).

    Use as a context manager::

        with DomainLease() as lease:
            env = ros_environment(lease.domain_id)
    """

    def __init__(self, preferred: int | None = None) -> None:
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        order = list(DOMAIN_RANGE)
        start = preferred if preferred in DOMAIN_RANGE else (os.getpid() % len(order)) + 1
        order = order[order.index(start):] + order[:order.index(start)]
        for domain in order:
            fd = os.open(LOCK_DIR / f"{domain}.lock", os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            self.domain_id = domain
            self._fd: int | None = fd
            return
        raise DomainExhaustedError(f"all ROS domain ids {DOMAIN_RANGE.start}-"
                                   f"{DOMAIN_RANGE.stop - 1} are in use on this machine")

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def ros_environment(domain_id: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for a child ROS process: localhost discovery, ``domain_id``, and the venv
    as ament prefix (the PyPI wheels do not set ``AMENT_PREFIX_PATH`` themselves)."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    prefix = sys.prefix
    current = env.get("AMENT_PREFIX_PATH", "")
    if prefix not in current.split(os.pathsep):
        env["AMENT_PREFIX_PATH"] = os.pathsep.join(p for p in (prefix, current) if p)
    env["PYTHONUNBUFFERED"] = "1"
    return env
