"""A tracker in a process of its own, seen from the harness: the Tracker protocol's ``uses``,
``reset`` and ``step``, each a message to ``python -m trackers.worker`` (docs/PROTOCOL.md
"Process model").

The process gets its command line, a scratch working directory, the environment variables of
:data:`KEPT_ENVIRONMENT` and a few set here (scratch cache folders, glibc's malloc thresholds);
what a tracker may see travels in the messages, one frame each. It dies with the process that
started it (Linux: a parent-death signal). With ``sandbox`` it also runs
in its own user, mount, PID, IPC and network namespaces (``unshare``): it cannot see the
harness's processes (their command lines name the store), read the store or the results folder
(covered by an empty file system, locked: see :data:`_SANDBOX_MOUNTS`), write anywhere but its
scratch folder and a /dev/shm of its own, nor reach the network.
"""

from __future__ import annotations

import atexit
import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from infra.executors import die_with_parent
from infra.memory import MALLOC_ENV
from trackers.methods import process_host
from trackers.protocol import PRIVILEGED_INPUTS, InitInfo, Observation, PartEstimates
from trackers.wire import WireError, receive, send

KEPT_ENVIRONMENT = (
    "PATH",
    "HOME",
    "LANG",
    "LC_ALL",
    "PYTHONPATH",
    "VIRTUAL_ENV",
    "CUDA_VISIBLE_DEVICES",
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)
"""The only environment variables a tracker's process inherits."""

_NOT_FOR_ANOTHER_ENVIRONMENT = tuple(
    k for k in KEPT_ENVIRONMENT if k not in ("PYTHONPATH", "VIRTUAL_ENV")
)


class TrackerFailed(RuntimeError):
    """The tracker raised, answered out of protocol or its process ended; one sentence."""


@functools.cache
def sandbox_available() -> tuple[bool, str]:
    """Whether ``unshare`` can give a process its own namespaces here, and if not, why."""
    if sys.platform != "linux" or shutil.which("unshare") is None:
        return False, "the sandbox needs Linux and the unshare command"
    try:
        nested = ("unshare", "--user", "--map-root-user", "--mount", "true")
        subprocess.run([*_SANDBOX_PREFIX, *nested], check=True, capture_output=True, timeout=10)
    except (subprocess.SubprocessError, OSError) as exc:
        return False, f"unshare cannot create namespaces here ({type(exc).__name__})"
    return True, ""


_SANDBOX_PREFIX = (
    "unshare",
    "--kill-child",
    "--user",
    "--map-root-user",
    "--mount",
    "--pid",
    "--fork",
    "--mount-proc",
    "--ipc",
    "--net",
)

_SANDBOX_MOUNTS = r"""
scratch="$1"; shift
for d in /*; do
  case "$d" in /proc|/sys) continue ;; esac
  if [ -d "$d" ] && [ ! -L "$d" ]; then
    mount --rbind "$d" "$d" 2>/dev/null && mount -o remount,bind,ro "$d" 2>/dev/null || true
  fi
done
fail() { echo "ppfbench sandbox: cannot $1; the tracker is not started" >&2; exit 97; }
for hidden in "$@"; do
  if [ -d "$hidden" ]; then mount -t tmpfs -o ro,size=4k tmpfs "$hidden" || fail "cover $hidden"
  elif [ -e "$hidden" ]; then mount --bind /dev/null "$hidden" || fail "cover $hidden"; fi
done
if [ -d /dev/shm ]; then mount -t tmpfs -o size=256m tmpfs /dev/shm || fail "cover /dev/shm"; fi
mount --bind "$scratch" "$scratch" && mount -o remount,bind,rw "$scratch" || fail "mount $scratch"
exec unshare --user --map-root-user --mount "$PYTHON" -m trackers.worker
"""
"""Run inside the namespaces before the worker starts: every top-level folder read-only (/dev too:
its device nodes still work, but no file can be left there), the hidden paths (the store, the
results folder) covered by an empty file system (a file by /dev/null), a /dev/shm of its own
(the machine's is shared by every process), the scratch folder writable. Then the worker
replaces the shell (so no process holds these arguments) in a user and mount namespace nested in
these: there every mount above is locked, so the tracker, root of its own user namespace, can
neither unmount a cover nor make a folder writable. A cover that cannot be mounted stops the
worker from starting (exit status 97, the reason on stderr): never a run that shows the store."""


SCRATCH_PREFIX = "ppfbench-tracker-"
"""A tracker process's scratch folder is ``SCRATCH_PREFIX<pid>-<random>`` in the temporary
folder, ``pid`` the process that made it (the harness's worker)."""


def remove_stale_scratch(folder: str | None = None) -> list[str]:
    """Remove the scratch folders whose maker is gone; returns them.

    A worker that ends normally removes its tracker processes' scratch folders (:meth:`close`,
    :func:`close_idle`), but one that is killed cannot: a killed run, or a Ray worker, which
    ``ray.shutdown`` ends without its exit handlers. So each new tracker process first removes
    the folders left by makers that no longer run (a live process's folders stay; a folder not
    named with a maker is not touched).
    """
    folder = folder or tempfile.gettempdir()
    removed = []
    for path in Path(folder).glob(f"{SCRATCH_PREFIX}*-*"):
        pid = path.name[len(SCRATCH_PREFIX) :].split("-", 1)[0]
        if not pid.isdigit() or not path.is_dir() or _alive(int(pid)):
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(str(path))
    return removed


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (one of another user counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class TrackerProcess:
    """A process that hosts one tracker at a time; :meth:`make` starts a fresh one in it.

    Args:
        sandbox: run it in its own namespaces (see :func:`sandbox_available`).
        hide: local paths the sandboxed process must not see (the store, the results folder).
        python: the interpreter of another environment (an external method); default: this
            one. That environment's own ``PYTHONPATH`` and ``VIRTUAL_ENV`` are not passed on.
    """

    def __init__(
        self, sandbox: bool = False, hide: tuple[str, ...] = (), python: str | None = None
    ) -> None:
        self.method: str | None = None
        self.uses: frozenset[str] = frozenset()
        remove_stale_scratch()
        self._scratch = tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-")
        kept = KEPT_ENVIRONMENT if python is None else _NOT_FOR_ANOTHER_ENVIRONMENT
        env = {k: os.environ[k] for k in kept if k in os.environ}
        python = python or sys.executable
        env.update(TMPDIR=self._scratch, XDG_CACHE_HOME=self._scratch, MPLCONFIGDIR=self._scratch)
        env.update(MALLOC_ENV)  # each frame's arrays reuse the last frame's memory (infra.memory)
        command = [python, "-m", "trackers.worker"]
        if sandbox:
            env["PYTHON"] = python
            script = ["sh", "-c", _SANDBOX_MOUNTS, "sh", self._scratch, *hide]
            command = [*_SANDBOX_PREFIX, *script]
        self._proc = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=None,  # a tracker's prints and warnings reach the terminal
            cwd=self._scratch,
            env=env,
            close_fds=True,
            preexec_fn=die_with_parent,  # runs in the child between fork and exec
        )
        self.broken = False
        self._asked = False
        self.seen: frozenset[str] = frozenset()
        """Every privileged input declared by a tracker this process reset (and so was handed
        it)."""

    def make(self, method: str, options: dict[str, Any] | None = None) -> TrackerProcess:
        """Make a fresh tracker of ``method`` in the process (the previous one is dropped).

        Raises:
            TrackerFailed: the tracker cannot be made (the message is the tracker's error), or
                its ``uses`` are not known names.
        """
        self.method = method
        fields, _ = self._call("make", {"method": method, "options": options or {}}, "ready")
        uses = fields.get("uses")
        if not isinstance(uses, list) or not set(uses) <= PRIVILEGED_INPUTS:
            self.broken = True
            known = sorted(PRIVILEGED_INPUTS)
            raise TrackerFailed(f"{method} declared uses {uses!r}; known: {known}")
        self.uses = frozenset(uses)
        return self

    @property
    def alive(self) -> bool:
        return not self.broken and self._proc.poll() is None

    def _call(self, kind: str, fields: dict | None, expect: str, **arrays) -> tuple[dict, dict]:
        try:
            send(self._proc.stdin, kind, fields, **arrays)
            answer, got, out = receive(self._proc.stdout)
        except (EOFError, BrokenPipeError, OSError) as exc:
            self.broken = True
            try:
                code = self._proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                code = None
            end = f"exit status {code}" if code is not None else type(exc).__name__
            raise TrackerFailed(f"the tracker's process ended ({end})") from None
        except WireError as exc:
            self.broken = True
            raise TrackerFailed(f"the tracker's process broke the protocol: {exc}") from None
        if answer == "error":
            raise TrackerFailed(str(got.get("message", "the tracker failed")))
        if answer != expect:
            self.broken = True
            raise TrackerFailed(f"the tracker's process answered {answer!r} to {kind!r}")
        return got, out

    @staticmethod
    def _frame(obs: Observation) -> tuple[dict, dict[str, np.ndarray]]:
        arrays = {"points": obs.points, "depth": obs.depth, "mask": obs.mask}
        for name in ("part_labels", "keyframe_poses"):
            value = getattr(obs, name, None)
            if value is not None:
                arrays[name] = value
        return {"frame": obs.frame, "timestamp": obs.timestamp}, arrays

    def reset(self, init: InitInfo) -> None:
        self.seen |= self.uses  # from here on the harness hands the tracker what it declared
        fields, arrays = self._frame(init.observation)
        fields.update(
            dataset=init.dataset,
            category=init.category,
            part_names=list(init.part_names),
            joints=[
                {"name": j.name, "type": j.type, "parent": j.parent, "child": j.child}
                for j in init.joints
            ],
            intrinsics=init.intrinsics.to_dict(),
        )
        self._call(
            "reset",
            fields,
            "ok",
            **arrays,
            part_poses=init.part_poses,
            part_extents=init.part_extents,
            axis_directions=np.array([j.axis_direction for j in init.joints]).reshape(-1, 3),
            axis_points=np.array([j.axis_point for j in init.joints]).reshape(-1, 3),
            **{
                f"canonical_{k}": points
                for k, points in enumerate(getattr(init, "canonical_parts", None) or ())
            },
        )

    def step(self, obs: Observation) -> PartEstimates:
        fields, arrays = self._frame(obs)
        _, out = self._call("step", fields, "estimate", **arrays)
        if "poses" not in out or "extents" not in out:
            raise TrackerFailed("the tracker's process sent an estimate without poses or extents")
        return PartEstimates(out["poses"], out["extents"], out.get("joint_states"))

    def ask_to_close(self) -> None:
        """Tell the process to end, without waiting for it (:meth:`close` then waits)."""
        if self._proc.poll() is None and not self._asked:
            try:
                send(self._proc.stdin, "close")
                self._asked = True
            except (OSError, ValueError):
                self._proc.kill()

    def close(self) -> None:
        """End the process (politely, then for good) and remove its scratch folder."""
        self.ask_to_close()
        if self._proc.poll() is None:
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        shutil.rmtree(self._scratch, ignore_errors=True)

    def __enter__(self) -> TrackerProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def outermost(paths: Iterable[str]) -> tuple[str, ...]:
    """The absolute paths a sandbox covers, sorted, without any that lies inside another (it is
    covered with it): the same set however the runs that share it name their parts."""
    unique = sorted(set(paths))
    return tuple(p for p in unique if not any(p != q and Path(p).is_relative_to(q) for q in unique))


_IDLE: dict[tuple, list[TrackerProcess]] = {}
"""This worker's idle tracker processes by slot (:func:`_slot`)."""
_USES: dict[str, frozenset[str]] = {}
"""The privileged inputs each method's tracker declared when this worker last made one."""


def _slot(method, options, sandbox, hide, python) -> tuple:
    """The idle processes a method may take: our rows of one adapter class share a slot
    (:func:`trackers.methods.process_host`); a method of another environment has its own."""
    host = process_host(method) if python is None else method
    return (host, json.dumps(options, sort_keys=True), sandbox, hide, python)


def _candidates(idle: list[TrackerProcess], method: str) -> list[TrackerProcess]:
    """The (live) idle processes that may host ``method``, best first: the one that hosted it last
    (its checkpoint is loaded), then those handed exactly the inputs ``method`` declared when
    this worker last made it (so that a process handed none stays for honest rows), then the
    others. Where ``method``'s inputs are known, a process handed one it is not handed is no
    candidate."""
    known = _USES.get(method)
    fits = [p for p in idle if known is None or p.seen <= known]
    return sorted(fits, key=lambda p: (p.method != method, p.seen != (known or frozenset())))


def tracker_for(
    method: str,
    options: dict[str, Any],
    sandbox: bool,
    hide: tuple[str, ...] = (),
    python: str | None = None,
) -> TrackerProcess:
    """A fresh tracker of ``method`` in a process of its own: an idle process of this worker
    that hosted the same method (or another of our rows of its adapter class,
    :func:`trackers.methods.process_host`), for the same store, before (its imports paid
    once), else a new one. Give it back with :func:`release`.

    A process that was handed a privileged input (a tracker's ``uses``) only ever hosts
    trackers that are handed it too: one that served ground-truth part labels never hosts an
    honest tracker afterwards. A tracker made in a process that does not qualify is dropped
    before it is handed anything, and the process kept for rows that qualify.
    """
    idle = _IDLE.setdefault(_slot(method, options, sandbox, hide, python), [])
    for dead in [p for p in idle if not p.alive]:
        idle.remove(dead)
        dead.close()
    for proc in _candidates(idle, method):
        idle.remove(proc)
        if _made(proc, method, options).seen <= proc.uses:
            return proc
        idle.append(proc)
    return _made(TrackerProcess(sandbox, hide, python), method, options)


def _made(proc: TrackerProcess, method: str, options: dict[str, Any]) -> TrackerProcess:
    """``proc`` with a fresh tracker of ``method`` made in it (its ``uses`` noted); a process
    that cannot make it is ended.

    Raises:
        TrackerFailed: the tracker cannot be made.
    """
    try:
        proc.make(method, options)
    except TrackerFailed:
        proc.close()
        raise
    _USES[method] = proc.uses
    return proc


def release(
    proc: TrackerProcess,
    options: dict[str, Any],
    sandbox: bool,
    hide: tuple[str, ...] = (),
    python: str | None = None,
) -> None:
    """Keep a healthy process for the next video of its slot; end a broken one."""
    if proc.alive:
        _IDLE.setdefault(_slot(proc.method, options, sandbox, hide, python), []).append(proc)
    else:
        proc.close()


@atexit.register
def close_idle() -> None:
    """End every idle tracker process of this process (all told first: they end together)."""
    idle = [proc for procs in _IDLE.values() for proc in procs]
    _IDLE.clear()
    for proc in idle:
        proc.ask_to_close()
    for proc in idle:
        proc.close()
