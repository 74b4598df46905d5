"""Keyboard controls of the player in a terminal, as ``ros2 bag play``'s (rosbag2's
``keyboard_handler``): SPACE toggles pause, CURSOR_RIGHT plays the next message,
CURSOR_UP / CURSOR_DOWN change the rate by +10 % / -10 %. ROS-free.

:class:`KeyParser` turns the bytes a terminal sends into key names; :class:`KeyboardControls`
puts the terminal in non-canonical, no-echo mode, reads it in a thread and hands every key to
a callback; the terminal settings are restored when it stops (the node's process stops it in a
``finally``: normal end, SIGINT/SIGTERM, errors). What a key does is the node's
(:meth:`arm_rostools.play.node.TracePlayer.handle_key`): the same calls as the services.
"""

from __future__ import annotations

import os
import select
import sys
import termios
import threading
from collections.abc import Callable

__all__ = ["BINDINGS", "DECREASE_RATE_FACTOR", "INCREASE_RATE_FACTOR", "KEY_HELP",
           "KeyParser", "KeyboardControls", "terminal_usable"]

#: key name -> action (rosbag2's default ``PlayOptions`` key bindings)
BINDINGS: dict[str, str] = {
    "space": "toggle_paused",
    "right": "play_next",
    "up": "increase_rate",
    "down": "decrease_rate",
}
#: rosbag2: ``set_rate(get_rate() * 1.1)`` and ``set_rate(get_rate() * 0.9)``
INCREASE_RATE_FACTOR = 1.1
DECREASE_RATE_FACTOR = 0.9
#: The lines the player logs when the controls are on (rosbag2 logs one per binding).
KEY_HELP = ("Press SPACE for Pause/Resume", "Press CURSOR_RIGHT for Play Next Message",
            "Press CURSOR_UP for Increase Rate 10%", "Press CURSOR_DOWN for Decrease Rate 10%")

_ESC = 0x1B
#: final byte of an ESC [ or ESC O sequence -> key (xterm's cursor keys, normal and
#: application mode)
_CURSOR = {ord("A"): "up", ord("B"): "down", ord("C"): "right", ord("D"): "left"}
_SINGLE = {0x20: "space", 0x0A: "enter", 0x0D: "enter", 0x7F: "backspace"}


class KeyParser:
    """Bytes from a terminal -> key names, across reads.

    A read may hold several keys (typed fast, or pasted) or end inside an escape sequence;
    the parser keeps the unfinished part for the next :meth:`feed`. Recognised: ``space``,
    ``enter``, ``backspace``, ``escape``, the cursor keys ``up``/``down``/``right``/``left``
    (``ESC [ A`` and the application-mode ``ESC O A``), and single printable characters as
    themselves. Any other control sequence (a modified cursor key ``ESC [ 1 ; 5 C``, a
    function key) is consumed whole and ignored, so its bytes never count as other keys.
    """

    def __init__(self) -> None:
        self._pending = bytearray()

    def feed(self, data: bytes) -> list[str]:
        """The keys completed by ``data`` (in order)."""
        buf = self._pending
        buf += data
        keys: list[str] = []
        i = 0
        while i < len(buf):
            b = buf[i]
            if b != _ESC:
                name = _SINGLE.get(b)
                if name is None and 0x21 <= b <= 0x7E:
                    name = chr(b)
                if name is not None:
                    keys.append(name)
                i += 1
                continue
            if i + 1 >= len(buf):
                break  # ESC alone so far: the rest of a sequence may come with the next read
            kind = buf[i + 1]
            if kind == ord("O"):  # SS3: ESC O <final>
                if i + 2 >= len(buf):
                    break
                name = _CURSOR.get(buf[i + 2])
                if name is not None:
                    keys.append(name)
                i += 3
            elif kind == ord("["):  # CSI: ESC [ parameters intermediates <final 0x40-0x7E>
                j = i + 2
                while j < len(buf) and not 0x40 <= buf[j] <= 0x7E:
                    j += 1
                if j >= len(buf):
                    break
                name = _CURSOR.get(buf[j]) if j == i + 2 else None  # unmodified only
                if name is not None:
                    keys.append(name)
                i = j + 1
            else:  # ESC then an ordinary byte: the Escape key, then that byte
                keys.append("escape")
                i += 1
        del buf[:i]
        return keys


def _foreground(fd: int) -> bool:
    """Whether this process may read and configure terminal ``fd`` without being stopped:
    it is in the terminal's foreground process group, or the terminal is not its controlling
    terminal (then job control does not apply to it)."""
    try:
        return os.tcgetpgrp(fd) == os.getpgrp()
    except OSError:
        return True


def terminal_usable(fd: int | None) -> bool:
    """Whether ``fd`` is a terminal this process can take keys from (a TTY, and not a
    background job: reading it from the background would stop the process with SIGTTIN)."""
    if fd is None:
        return False
    try:
        return os.isatty(fd) and _foreground(fd)
    except OSError:
        return False


def _stdin_fd() -> int | None:
    try:
        return sys.stdin.fileno() if sys.stdin is not None else None
    except (OSError, ValueError):  # closed, or replaced by an object without a descriptor
        return None


class KeyboardControls:
    """Keys from a terminal to ``on_key(name)``, called from a reader thread.

    :meth:`start` does nothing (returns False) unless ``fd`` (default: stdin) is a usable
    terminal (:func:`terminal_usable`); otherwise it saves the terminal settings, turns off
    canonical mode and echo (signals stay on: Ctrl-C is still SIGINT) and starts the thread.
    :meth:`stop` (also the context manager's exit) ends the thread and restores the saved
    settings. The thread stops reading while the process is a background job (Ctrl-Z then
    ``bg``) and sets the mode again when it is back in the foreground (the shell restores its
    own settings when a job stops). An exception in ``on_key`` or a failing read (the terminal
    hung up) ends the thread, restores the settings and is kept in :attr:`error`.
    """

    #: How often the thread checks for stop and for job-control changes [s].
    POLL_S = 0.1

    def __init__(self, on_key: Callable[[str], object], fd: int | None = None) -> None:
        self._on_key = on_key
        self.fd = _stdin_fd() if fd is None else fd
        self._saved: list | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._wake_r, self._wake_w = -1, -1
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    @property
    def active(self) -> bool:
        """Whether the reader thread is running."""
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> bool:
        """Take keys from the terminal; False (nothing changed) if it is not usable."""
        if self._thread is not None or not terminal_usable(self.fd):
            return False
        try:
            self._saved = termios.tcgetattr(self.fd)
            self._set_mode()
        except termios.error:
            self._saved = None
            return False
        self._wake_r, self._wake_w = os.pipe()
        self._thread = threading.Thread(target=self._run, name="player_keys", daemon=True)
        self._thread.start()
        return True

    def stop(self) -> None:
        """End the reader thread and restore the terminal settings (idempotent)."""
        self._stop.set()
        if self._wake_w >= 0:
            try:
                os.write(self._wake_w, b"x")
            except OSError:
                pass
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(5.0)
        self._restore()
        for fd in (self._wake_r, self._wake_w):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._wake_r = self._wake_w = -1

    def __enter__(self) -> KeyboardControls:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    # ---- terminal modes
    def _set_mode(self) -> None:
        attrs = termios.tcgetattr(self.fd)
        attrs[3] &= ~(termios.ICANON | termios.ECHO)
        attrs[6][termios.VMIN] = 1
        attrs[6][termios.VTIME] = 0
        termios.tcsetattr(self.fd, termios.TCSANOW, attrs)

    def _mode_lost(self) -> bool:
        return bool(termios.tcgetattr(self.fd)[3] & (termios.ICANON | termios.ECHO))

    def _restore(self) -> None:
        with self._lock:
            saved, self._saved = self._saved, None
        # from the background, tcsetattr would stop the process (SIGTTOU); the shell has
        # restored its own settings when the job was stopped anyway
        if saved is not None and _foreground(self.fd):
            try:
                termios.tcsetattr(self.fd, termios.TCSANOW, saved)
            except termios.error:
                pass

    # ---- reader thread
    def _run(self) -> None:
        parser = KeyParser()
        try:
            while not self._stop.is_set():
                if not _foreground(self.fd):
                    self._stop.wait(self.POLL_S)
                    continue
                if self._mode_lost():
                    self._set_mode()
                ready, _, _ = select.select([self.fd, self._wake_r], [], [], self.POLL_S)
                if self._stop.is_set():
                    break
                if self.fd not in ready:
                    continue
                data = os.read(self.fd, 64)
                if not data:
                    break  # end of input: no more keys
                for key in parser.feed(data):
                    self._on_key(key)
        except BaseException as exc:  # noqa: BLE001 - kept for the owner; the terminal is restored
            self.error = exc
        finally:
            self._restore()
