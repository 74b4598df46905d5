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
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import RosToolsError

#: Domain ids handed out. Fast DDS maps domain d to UDP ports 7400 + 250 d; ids above 101
#: collide with the Linux ephemeral port range (ROS 2 "Domain ID" concept page).
DOMAIN_RANGE = range(1, 102)
LOCK_DIR = Path(tempfile.gettempdir()) / "arm_ros_domains"


#: Every ROS domain id a user may name (Fast DDS's ports allow 0-232).
VALID_DOMAINS = range(0, 233)


class DomainExhaustedError(RuntimeError):
    """Every domain id of :data:`DOMAIN_RANGE` is held by another live run."""


class DomainInUseError(RosToolsError):
    """The domain id asked for is held by another run or test on this machine, or is not a
    valid id."""


def requested_domain(option: int | None, environ: dict[str, str] | None = None) -> int | None:
    """The domain a user asked for, as ros2 tools read it: ``option`` (e.g. ``--domain-id``)
    when given, else ``$ROS_DOMAIN_ID`` when set and not empty; None when neither (then a free
    one is leased).

    Raises:
        DomainInUseError: ``$ROS_DOMAIN_ID`` or ``option`` is not an id in 0-232.
    """
    if option is None:
        text = (os.environ if environ is None else environ).get("ROS_DOMAIN_ID", "").strip()
        if not text:
            return None
        try:
            option = int(text)
        except ValueError:
            raise DomainInUseError(f"ROS_DOMAIN_ID={text!r} is not an integer") from None
        where = f"ROS_DOMAIN_ID={text}"
    else:
        where = f"domain id {option}"
    if option not in VALID_DOMAINS:
        raise DomainInUseError(f"{where}: a ROS domain id lies in 0-232")
    return option


class DomainLease:
    """An exclusive ROS domain id, held until :meth:`release` (or process exit).

    Use as a context manager::

        with DomainLease() as lease:
            env = ros_environment(lease.domain_id)
    """

    def __init__(self, preferred: int | None = None, *, exact: bool = False) -> None:
        """``preferred``: the id tried first; with ``exact``, the only one (any id of
        :data:`VALID_DOMAINS`, e.g. one the user named).

        Raises:
            DomainExhaustedError: Every id of :data:`DOMAIN_RANGE` is held.
            DomainInUseError: ``exact`` and ``preferred`` is held, or not a valid id.
        """
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        if exact:
            if preferred not in VALID_DOMAINS:
                raise DomainInUseError(f"domain id {preferred}: a ROS domain id lies in 0-232")
            if not self._lock(preferred):
                raise DomainInUseError(f"ROS domain {preferred} is in use by another arm run "
                                       "or test on this machine: choose another id (or leave "
                                       "ROS_DOMAIN_ID unset for a free one)")
            return
        order = list(DOMAIN_RANGE)
        start = preferred if preferred in DOMAIN_RANGE else (os.getpid() % len(order)) + 1
        order = order[order.index(start):] + order[:order.index(start)]
        for domain in order:
            if self._lock(domain):
                return
        raise DomainExhaustedError(f"all ROS domain ids {DOMAIN_RANGE.start}-"
                                   f"{DOMAIN_RANGE.stop - 1} are in use on this machine")

    def _lock(self, domain: int) -> bool:
        """Hold ``domain``'s lock file (True), or leave it to its holder (False)."""
        fd = os.open(LOCK_DIR / f"{domain}.lock", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return False
        self.domain_id = domain
        self._fd: int | None = fd
        return True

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


@contextmanager
def in_domain(domain_id: int) -> Iterator[None]:
    """This process's ROS variables set as :func:`ros_environment` sets a child's (for nodes
    made in this process, e.g. with ``rclpy.init``), restored on exit."""
    wanted = {k: v for k, v in ros_environment(domain_id).items()
              if k.startswith("ROS_") or k == "RMW_IMPLEMENTATION"}
    keys = set(wanted) | {k for k in os.environ if k.startswith("ROS_")}
    saved = {k: os.environ.get(k) for k in keys}
    try:
        for key in keys:
            if key in wanted:
                os.environ[key] = wanted[key]
            else:
                os.environ.pop(key, None)  # e.g. ROS_STATIC_PEERS, which a child drops too
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
