"""Command-line tools as real child processes, forked from a warm interpreter.

A fresh ``dexteleop-record`` (or stock ``lerobot-record``) spends about 8 s of CPU
importing LeRobot, torch, MuJoCo and pinocchio before it reads a flag, and the tests start
many such commands. So they fork them from one ``multiprocessing`` forkserver that
imported those third-party libraries once. Each command is still a process of its own
(own pid, signals, exit status and working files; stdout and stderr redirected at the file
descriptor level, so C libraries' output is caught too) that runs the console script's
entry point (``module:function``) with the given flags. Nothing of dexteleop is imported
before the fork: a stock LeRobot command still has to find the dexteleop plugins by their
distribution names, as in a fresh interpreter, and ``PYTHONPATH`` in ``env`` is put in
front of the child's ``sys.path`` as an interpreter would at start-up.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import resource
import signal
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

# Imported once by the forkserver: the heavy third-party libraries of the commands.
_PRELOAD = [
    "torch",
    "mujoco",
    "pinocchio",
    "rerun",
    "scipy.optimize",
    "scipy.stats",
    "av",
    "mcap.writer",
    "draccus",
    "lerobot.datasets.lerobot_dataset",
    "lerobot.robots",
    "lerobot.teleoperators",
    "lerobot.scripts.lerobot_record",
]
_CONTEXT: multiprocessing.context.ForkServerContext | None = None


def _context() -> multiprocessing.context.ForkServerContext:
    global _CONTEXT
    if _CONTEXT is None:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        _CONTEXT = ctx
    return _CONTEXT


def entry_point(command: str) -> str:
    """``"module:function"`` of an installed console script (``dexteleop-record``, ...)."""
    found = list(entry_points(group="console_scripts", name=command))
    if not found:
        raise LookupError(f"no console script {command!r} is installed")
    return found[0].value


def _child(
    target: str,
    argv: list[str],
    env: dict[str, str],
    imports: list[str],
    out_path: str,
    err_path: str,
    file_size_limit: int | None,
) -> None:
    os.environ.clear()
    os.environ.update(env)
    extra = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    sys.path[:0] = [p for p in extra if p not in sys.path]
    for fd, path in ((1, out_path), (2, err_path)):
        opened = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(opened, fd)
        os.close(opened)
    sys.stdout = open(1, "w", buffering=1, closefd=False)  # noqa: SIM115
    sys.stderr = open(2, "w", buffering=1, closefd=False)  # noqa: SIM115
    # Ctrl-C as in a terminal: a shell that starts the test run in the background sets
    # SIGINT to "ignore", and every process below it inherits that.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if file_size_limit is not None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_size_limit, file_size_limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails (EFBIG)
    module, _, function = target.partition(":")
    sys.argv = [module, *argv]
    code = 0
    try:
        for name in imports:
            importlib.import_module(name)
        returned = getattr(importlib.import_module(module), function or "main")()
        code = returned if isinstance(returned, int) else 0
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        if code and not isinstance(e.code, int):
            print(e.code, file=sys.stderr)
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
    os._exit(code)


@dataclass
class CliResult:
    """What a finished command left: exit status and its whole output."""

    returncode: int
    stdout: str
    stderr: str


class CliProcess:
    """A running command.

    Args:
        target: ``"module:function"`` (``"module"`` means its ``main``), e.g.
            ``"dexteleop.cli.record"`` or :func:`entry_point` of a console script.
        argv: the flags.
        env: extra environment (over this one; ``HF_HUB_OFFLINE=1``, ``MUJOCO_GL=egl``).
        imports: modules the child imports before the command (test doubles that register
            themselves, e.g. ``playback_teleop``).
        file_size_limit: ``RLIMIT_FSIZE`` of the child [B] (a disk that fills up).
    """

    def __init__(
        self,
        target: str,
        argv: list[str],
        env: dict[str, str] | None = None,
        imports: list[str] | None = None,
        file_size_limit: int | None = None,
    ) -> None:
        full_env = {**os.environ, **(env or {}), "HF_HUB_OFFLINE": "1", "MUJOCO_GL": "egl"}
        self._dir = tempfile.TemporaryDirectory(prefix="cli_")
        self.stdout_path = Path(self._dir.name) / "stdout"
        self.stderr_path = Path(self._dir.name) / "stderr"
        self._proc = _context().Process(
            target=_child,
            args=(
                target,
                list(argv),
                full_env,
                list(imports or []),
                str(self.stdout_path),
                str(self.stderr_path),
                file_size_limit,
            ),
        )
        self._proc.start()

    @property
    def pid(self) -> int:
        assert self._proc.pid is not None
        return self._proc.pid

    def send_signal(self, sig: int) -> None:
        os.kill(self.pid, sig)

    def poll(self) -> int | None:
        """The exit status, or None while it runs (``-N``: killed by signal ``N``)."""
        return self._proc.exitcode

    def output(self) -> tuple[str, str]:
        """Stdout and stderr so far."""

        def read(path: Path) -> str:
            return path.read_text(errors="replace") if path.exists() else ""

        return read(self.stdout_path), read(self.stderr_path)

    def wait(self, timeout: float = 300.0) -> CliResult:
        """Wait for the exit (killing it after ``timeout`` s) and return its result."""
        self._proc.join(timeout)
        if self._proc.exitcode is None:
            self._proc.kill()
            self._proc.join(10)
            raise TimeoutError(f"still running after {timeout} s:\n{self.output()[1][-3000:]}")
        out, err = self.output()
        self._dir.cleanup()
        return CliResult(int(self._proc.exitcode), out, err)

    def wait_for(
        self, condition: Callable[[], bool], timeout: float = 240.0, what: str = "it"
    ) -> None:
        """Poll ``condition()`` every 0.05 s while the command runs; fail if it exits first."""
        deadline = time.monotonic() + timeout
        while not condition():
            if self.poll() is not None:
                raise AssertionError(
                    f"command exited ({self.poll()}) before {what}:\n{self.output()[1][-3000:]}"
                )
            if time.monotonic() > deadline:
                raise AssertionError(f"{what} did not happen within {timeout} s")
            time.sleep(0.05)


def run_cli(
    target: str,
    argv: list[str],
    timeout: float = 300.0,
    env: dict[str, str] | None = None,
    imports: list[str] | None = None,
    file_size_limit: int | None = None,
) -> CliResult:
    """Run a command to its end (see :class:`CliProcess`)."""
    return CliProcess(target, argv, env, imports, file_size_limit).wait(timeout)
