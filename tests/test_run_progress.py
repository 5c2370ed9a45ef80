"""``hqp run`` shows a tqdm progress bar with an ETA on a terminal, and nothing otherwise."""

from __future__ import annotations

import fcntl
import io
import os
import pty
import struct
import sys
import termios

from hqp.scenarios import cli

from hqp.cli import main


def _terminal():
    """A pseudo-terminal 100 columns wide: (reader fd, writable text stream that is a tty)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
    os.set_blocking(master, False)
    return master, io.TextIOWrapper(os.fdopen(slave, "wb", buffering=0), write_through=True)


def _read(fd: int) -> str:
    chunks = []
    while True:
        try:
            chunk = os.read(fd, 65536)
        except (BlockingIOError, OSError):
            break
        if not chunk:
            break
        chunks.append(chunk)
    return b"".join(chunks).decode(errors="replace")


def test_a_run_on_a_terminal_shows_a_progress_bar_with_eta(tmp_path, monkeypatch):
    master, tty = _terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    monkeypatch.setattr(cli, "PROGRESS_DELAY_S", 0.0)  # the real delay hides runs under 2 s
    assert main(["run", "q3", "--duration", "0.5", "--out", str(tmp_path)]) == 0
    shown = _read(master)
    assert "q3" in shown and "/100" in shown and "step/s" in shown  # 0.5 s = 100 steps
    assert "<" in shown  # tqdm's "elapsed<remaining" ETA


def test_no_progress_bar_off_a_terminal_or_with_no_progress(tmp_path, monkeypatch, capsys):
    assert main(["run", "q3", "--duration", "0.5", "--out", str(tmp_path / "a")]) == 0
    assert capsys.readouterr().err == ""
    master, tty = _terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    monkeypatch.setattr(cli, "PROGRESS_DELAY_S", 0.0)
    argv = ["run", "q3", "--duration", "0.5", "--no-progress", "--out", str(tmp_path / "b")]
    assert main(argv) == 0
    assert "step/s" not in _read(master)
