"""Node processes of one graph run: start, watch, keep their last output, stop by PID.

Each node runs as ``sys.executable -m <module> --ros-args ...`` with stdout and stderr merged
into one pipe; a reader thread keeps the whole log in ``<log_dir>/<name>.log`` and the last
lines in memory (shown when the node dies) and hands every line to an optional callback (the
sim's progress lines). Stopping escalates per PID: SIGINT, then SIGTERM, then SIGKILL.

A node that ends by SIGKILL (the last stage, or killed from outside) cannot release a Fast
DDS shared-memory segment in /dev/shm. The project's profile uses none, but a profile of
the caller's own (run with LOCALHOST discovery, which adds rmw_fastrtps's shared-memory
transport) does: :func:`stop_all` then runs Fast DDS's own ``fastdds shm clean``, which
removes the segments and ports whose owner process is gone and leaves those of live processes
alone.
"""
from __future__ import annotations

import collections
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from .domain import runs_project_profile

LAST_LINES = 20
SIGINT_TIMEOUT_S = 2.0
SIGTERM_TIMEOUT_S = 1.5


class NodeProcess:
    """One node process (``name`` is the ROS node name, used in every message)."""

    def __init__(self, name: str, module: str, ros_args: list[str], *, env: dict[str, str],
                 log_dir: Path, on_line: Callable[[str, str], None] | None = None,
                 args: list[str] = ()) -> None:
        self.name = name
        self.command = [sys.executable, "-m", module, *args, "--ros-args", *ros_args]
        self.shared_memory = not runs_project_profile(env)
        self.last_lines: collections.deque[str] = collections.deque(maxlen=LAST_LINES)
        self._on_line = on_line
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "w")
        self.popen = subprocess.Popen(self.command, env=env, stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                      text=True, bufsize=1, start_new_session=True)
        self.pid = self.popen.pid
        self._reader = threading.Thread(target=self._read, name=f"{name}-output", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            line = line.rstrip("\n")
            self._log.write(line + "\n")
            self._log.flush()
            self.last_lines.append(line)
            if self._on_line is not None:
                self._on_line(self.name, line)

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def alive(self) -> bool:
        return self.popen.poll() is None

    def send(self, signum: int) -> None:
        """Signal this process by PID (never by name)."""
        if self.alive():
            try:
                self.popen.send_signal(signum)
            except ProcessLookupError:
                pass

    def wait(self, timeout_s: float) -> bool:
        try:
            self.popen.wait(timeout=timeout_s)
            return True
        except subprocess.TimeoutExpired:
            return False

    def close(self) -> None:
        """Wait for the output reader and close the log (the process must have exited)."""
        self._reader.join(timeout=2.0)
        self._log.close()

    def output_tail(self) -> str:
        return "\n".join(f"  | {line}" for line in self.last_lines) or "  | (no output)"


def stop_all(processes: list[NodeProcess], *, sigint_timeout_s: float = SIGINT_TIMEOUT_S,
             sigterm_timeout_s: float = SIGTERM_TIMEOUT_S) -> None:
    """SIGINT every live process, then SIGTERM, then SIGKILL those that outlive each timeout.

    The order of ``processes`` is the order of the SIGINTs (the recorder last, so that it
    still takes what the others sent before they stopped).
    """
    for stage, timeout_s in ((signal.SIGINT, sigint_timeout_s), (signal.SIGTERM, sigterm_timeout_s),
                             (signal.SIGKILL, 5.0)):
        live = [p for p in processes if p.alive()]
        if not live:
            break
        for p in live:
            p.send(stage)
        deadline = time.monotonic() + timeout_s
        for p in live:
            p.wait(max(0.0, deadline - time.monotonic()))
    for p in processes:
        p.close()
    if any(p.returncode == -signal.SIGKILL and p.shared_memory for p in processes):
        ok, report = clean_shm_zombies()
        if not ok:
            print(f"could not remove the shared memory of a SIGKILLed node: {report}",
                  file=sys.stderr, flush=True)


def clean_shm_zombies() -> tuple[bool, str]:
    """Run ``fastdds shm clean`` (Fast DDS's CLI; the ros-fastdds wheel installs it under
    ``<venv>/tools/fastdds``, a ROS 2 install puts ``fastdds`` on PATH); (succeeded, what it
    printed or why it could not run)."""
    wheel_tool = Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py"
    if wheel_tool.is_file():  # its own launcher runs whatever python3 is on PATH
        command = [sys.executable, str(wheel_tool), "shm", "clean"]
    elif shutil.which("fastdds"):
        command = ["fastdds", "shm", "clean"]
    else:
        return False, f"no fastdds CLI ({wheel_tool} or fastdds on PATH)"
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"{' '.join(command)}: {exc}"
    report = (done.stdout + done.stderr).strip()
    return done.returncode == 0 and "zombie segments cleaned" in report, report
