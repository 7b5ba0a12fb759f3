"""Run ``designcalc.cli.main(argv)`` in a forked child of the warm test process, with bounds.

Used by the fuzz tests (``tests/test_fuzz_cli.py``). A fork of the test process starts in a few
milliseconds with every module imported and every numba kernel compiled (see :func:`warm_up`),
where a fresh ``designcalc`` process would spend seconds importing (and compiling after a source
change). Linux only (``os.fork``, ``/proc/self/status``).

The child

* runs in its own process group (the parent kills the whole group: nothing is left behind);
* has a wall-clock bound: ``signal.alarm`` with the default action (it kills the process even
  while a compiled kernel holds the GIL), and the parent sends SIGKILL to the group at the bound
  plus a margin;
* has a memory bound: ``RLIMIT_AS`` = its virtual size at the fork (``VmSize`` of
  ``/proc/self/status``) + 1.5 GiB, so an unbounded allocation fails quickly (``MemoryError``)
  instead of swapping the machine;
* reads stdin from and writes stdout to ``/dev/null``; its stderr goes through a pipe that the
  parent reads while it waits (a child that writes more than a pipe buffer never blocks);
* sees the interpreter as a fresh ``designcalc`` process would: the warning filters and the
  warning display of a plain interpreter (not pytest's, which turn some warnings into errors or
  record them), no pytest logging handlers, no ``DESIGNCALC_DEBUG``, ``TMPDIR`` and the working
  directory set by the caller, and ``main`` called on a fresh thread (a shallow stack, as under
  the console script, so that the recursion limit is met where a user would meet it);
* ends with ``os._exit``: no pytest teardown, no atexit handler, no flush of inherited buffers.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import select
import signal
import sys
import time
from pathlib import Path

try:
    import resource
except ImportError:  # pragma: no cover - not Unix: supported() is False
    resource = None

GIB = 1 << 30
MEMORY_MARGIN = int(1.5 * GIB)
KILL_MARGIN = 5.0  # [s] after the child's own alarm, the parent kills the group
STDERR_KEEP = 1 << 20  # bytes of stderr kept (the rest is read and dropped)

# the warning filters of a plain ``python`` (3.11/3.12) without -W options
_PLAIN_FILTERS = [
    ("default", None, DeprecationWarning, "__main__", 0),
    ("ignore", None, DeprecationWarning, None, 0),
    ("ignore", None, PendingDeprecationWarning, None, 0),
    ("ignore", None, ImportWarning, None, 0),
    ("ignore", None, ResourceWarning, None, 0),
]


def supported() -> bool:
    """True where the harness works: Linux with ``os.fork``."""
    return (sys.platform.startswith("linux") and hasattr(os, "fork") and resource is not None
            and os.path.exists("/proc/self/status"))


class CliRun:
    """The outcome of one run; unpacks as ``(exit_code, stderr_text, seconds, killed_by_timeout)``.

    ``exit_code`` is the child's exit status, or ``-N`` when signal N ended it (SIGALRM: its own
    time bound; SIGKILL at the bound: the parent's). ``max_rss_kib`` is the child's peak resident
    size; ``argv`` the arguments given to ``main``."""

    __slots__ = ("exit_code", "stderr", "seconds", "killed_by_timeout", "max_rss_kib", "argv")

    def __init__(self, exit_code, stderr, seconds, killed_by_timeout, max_rss_kib, argv):
        self.exit_code = exit_code
        self.stderr = stderr
        self.seconds = seconds
        self.killed_by_timeout = killed_by_timeout
        self.max_rss_kib = max_rss_kib
        self.argv = list(argv)

    def __iter__(self):
        return iter((self.exit_code, self.stderr, self.seconds, self.killed_by_timeout))

    def __repr__(self):
        return (f"CliRun(exit_code={self.exit_code}, seconds={self.seconds:.2f}, "
                f"killed_by_timeout={self.killed_by_timeout}, max_rss_kib={self.max_rss_kib}, "
                f"stderr={self.stderr!r})")


def vm_size_bytes() -> int:
    """``VmSize`` of the calling process [bytes]."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize in /proc/self/status")


def _plain_interpreter_io() -> None:
    """In the child: the streams, warnings and logging of a fresh interpreter."""
    import faulthandler
    import logging
    import warnings

    sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False), encoding="utf-8")
    sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), encoding="utf-8", line_buffering=True)
    sys.stderr = io.TextIOWrapper(io.FileIO(2, "w", closefd=False), encoding="utf-8",
                                  errors="backslashreplace", line_buffering=True)
    sys.__stdin__, sys.__stdout__, sys.__stderr__ = sys.stdin, sys.stdout, sys.stderr

    warnings.filters[:] = list(_PLAIN_FILTERS)
    warnings._filters_mutated()  # noqa: SLF001 - invalidate the "already warned" caches

    def show(msg, _warnings=warnings):  # warnings' own display (pytest may have replaced it)
        file = msg.file if msg.file is not None else sys.stderr
        if file is None:
            return
        try:
            file.write(_warnings._formatwarnmsg(msg))  # noqa: SLF001
        except OSError:
            pass

    warnings._showwarnmsg_impl = show  # noqa: SLF001
    warnings.showwarning = warnings._showwarning_orig  # noqa: SLF001

    root = logging.getLogger()
    for h in list(root.handlers):
        root.removeHandler(h)
    root.setLevel(logging.WARNING)

    # a crash (SIGSEGV, SIGABRT, ...) is reported on the child's stderr, not on pytest's
    with contextlib.suppress(Exception):
        faulthandler.disable()
        faulthandler.enable(file=sys.stderr, all_threads=True)


def _child(argv, write_fd: int, seconds: int, memory_margin: int, cwd, tmpdir, env) -> None:
    """Body of the forked child; never returns."""
    code = 70
    try:
        os.setpgid(0, 0)
        for sig in (signal.SIGALRM, signal.SIGINT, signal.SIGTERM, signal.SIGPIPE, signal.SIGCHLD):
            with contextlib.suppress(OSError, ValueError):
                signal.signal(sig, signal.SIG_DFL)
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.alarm(max(1, int(seconds)))

        if memory_margin is not None:
            limit = vm_size_bytes() + int(memory_margin)
            _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
            if hard != resource.RLIM_INFINITY:
                limit = min(limit, hard)
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

        null = os.open(os.devnull, os.O_RDWR)
        os.dup2(null, 0)
        os.dup2(null, 1)
        os.dup2(write_fd, 2)
        os.close(null)
        os.close(write_fd)
        _plain_interpreter_io()

        os.environ.pop("DESIGNCALC_DEBUG", None)
        for k, v in (env or {}).items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        if tmpdir is not None:
            os.environ["TMPDIR"] = str(tmpdir)
            import tempfile

            tempfile.tempdir = None  # recomputed from TMPDIR on first use
        if cwd is not None:
            os.chdir(cwd)

        import threading

        from designcalc.cli import main

        box = {}

        def target():
            try:
                box["code"] = main(list(argv))
            except SystemExit as exc:  # as the console script would: sys.exit(main())
                box["code"] = exc.code
            except BaseException:  # escaped main(): what the interpreter would print, exit 1
                import traceback

                traceback.print_exc()
                box["code"] = 1

        worker = threading.Thread(target=target, name="designcalc-main")
        worker.start()
        worker.join()
        rc = box.get("code", 1)
        if rc is None:
            code = 0
        elif isinstance(rc, bool) or not isinstance(rc, int):
            sys.stderr.write(f"{rc}\n")  # sys.exit("text"): printed, status 1
            code = 1
        else:
            code = rc & 0xFF
    except BaseException:  # the harness itself failed in the child: say so, distinctly
        with contextlib.suppress(BaseException):
            import traceback

            os.write(2, ("fuzz_harness: child setup failed:\n" + traceback.format_exc()).encode())
        code = 70
    finally:
        with contextlib.suppress(BaseException):
            sys.stdout.flush()
        with contextlib.suppress(BaseException):
            sys.stderr.flush()
        os._exit(code)


def run_cli(argv, *, timeout: float = 60.0, memory_margin: int | None = MEMORY_MARGIN,
            cwd: str | os.PathLike | None = None, tmpdir: str | os.PathLike | None = None,
            env: dict | None = None, kill_margin: float = KILL_MARGIN) -> CliRun:
    """Run ``designcalc.cli.main(argv)`` in a forked child with a time and a memory bound.

    Parameters
    ----------
    argv : list of str
        Arguments of ``designcalc`` (the verb first).
    timeout : float
        Wall-clock bound [s]: the child's ``alarm``; the parent kills it ``kill_margin`` later.
    memory_margin : int or None
        ``RLIMIT_AS`` of the child = its ``VmSize`` at the fork + this [bytes]; None: no bound.
    cwd, tmpdir : path, optional
        Working directory and ``TMPDIR`` of the child.
    env : dict, optional
        Environment changes in the child (a value None removes the variable).

    Returns
    -------
    CliRun
        Unpacks as ``(exit_code, stderr_text, seconds, killed_by_timeout)``.
    """
    if not supported():
        raise RuntimeError("fuzz_harness needs Linux and os.fork")
    argv = [str(a) for a in argv]
    sys.stdout.flush()
    sys.stderr.flush()
    subreaper = _set_child_subreaper(True)
    read_fd, write_fd = os.pipe()
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # child
        os.close(read_fd)
        _child(argv, write_fd, int(-(-timeout // 1)), memory_margin, cwd, tmpdir, env)
    os.close(write_fd)
    with contextlib.suppress(OSError):  # the child also does it; whichever comes first
        os.setpgid(pid, pid)
    deadline = t0 + timeout + kill_margin
    chunks, kept = [], 0
    status = rusage = None
    killed = False
    eof = False
    try:
        while True:
            if not eof:
                ready, _, _ = select.select([read_fd], [], [], 0.05)
                if ready:
                    data = os.read(read_fd, 65536)
                    if not data:
                        eof = True
                    elif kept < STDERR_KEEP:
                        chunks.append(data[: STDERR_KEEP - kept])
                        kept += len(chunks[-1])
            else:
                time.sleep(0.01)
            done, st, ru = os.wait4(pid, os.WNOHANG)
            if done == pid:
                status, rusage = st, ru
                break
            if time.monotonic() > deadline:
                _kill_group(pid)
                _, status, rusage = _wait4_retry(pid)
                killed = True
                break
        # what the child wrote last (or what a left-over grandchild still holds open)
        while not eof:
            ready, _, _ = select.select([read_fd], [], [], 0.2)
            if not ready:
                break
            data = os.read(read_fd, 65536)
            if not data:
                break
            if kept < STDERR_KEEP:
                chunks.append(data[: STDERR_KEEP - kept])
                kept += len(chunks[-1])
    except BaseException:  # KeyboardInterrupt, ...: never leave the child running
        _kill_group(pid)
        with contextlib.suppress(ChildProcessError):
            _wait4_retry(pid)
        raise
    finally:
        os.close(read_fd)
        _kill_group(pid)  # grandchildren of the run (worker processes), if any outlived it
        _reap_group(pid)
        if subreaper:
            _set_child_subreaper(False)
    seconds = time.monotonic() - t0
    if os.WIFEXITED(status):
        code = os.WEXITSTATUS(status)
    else:
        code = -os.WTERMSIG(status)
        if os.WTERMSIG(status) == signal.SIGALRM:
            killed = True  # its own time bound
    text = b"".join(chunks).decode("utf-8", errors="backslashreplace")
    return CliRun(code, text, seconds, killed, rusage.ru_maxrss if rusage else None, argv)


def _set_child_subreaper(on: bool) -> bool:
    """prctl(PR_SET_CHILD_SUBREAPER) for this process: while a run lasts, a worker process that
    outlives the child is re-parented here (not to init, which may never reap it) and reaped by
    :func:`_reap_group`. Returns whether the call succeeded."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(36, 1 if on else 0, 0, 0, 0) == 0  # 36 = PR_SET_CHILD_SUBREAPER
    except Exception:  # noqa: BLE001 - best effort
        return False


def _reap_group(pgid: int, wait: float = 2.0) -> None:
    """Reap the killed members of the run's process group that were re-parented here."""
    end = time.monotonic() + wait
    while True:
        try:
            done, _ = os.waitpid(-pgid, os.WNOHANG)
        except ChildProcessError:
            return
        except InterruptedError:
            continue
        if done == 0:
            if time.monotonic() > end:
                return
            time.sleep(0.01)


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def _wait4_retry(pid: int):
    while True:
        try:
            return os.wait4(pid, 0)
        except InterruptedError:
            continue
        except OSError as exc:
            if exc.errno == errno.EINTR:
                continue
            raise


def import_all_designcalc() -> list[str]:
    """Import every module of the package in this process (a child then never reads a source
    file: the sources may be edited while the tests run). Returns the modules that failed."""
    import importlib
    import pkgutil

    import designcalc

    failed = []
    for info in pkgutil.walk_packages(designcalc.__path__, "designcalc.", onerror=lambda name: None):
        if info.name.rsplit(".", 1)[-1] == "__main__":  # runs the command line when imported
            continue
        try:
            importlib.import_module(info.name)
        except Exception as exc:  # noqa: BLE001 - reported, not fatal (optional dependencies)
            failed.append(f"{info.name}: {type(exc).__name__}: {exc}")
    return failed


def run_in_process(argv) -> tuple[int, str]:
    """``main(argv)`` in this process with stdout and stderr captured (used to warm up)."""
    from designcalc.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, err.getvalue()


def warm_up(runs, workdir: str | os.PathLike) -> None:
    """Import the whole package and run each ``argv`` of ``runs`` once in this process, so that
    the numba kernels are compiled before any fork (``--out`` is added, under ``workdir``).

    Raises RuntimeError when a warm-up run does not exit 0: the fuzz test would only find that
    the shipped case itself fails."""
    import_all_designcalc()
    for i, argv in enumerate(runs):
        code, err = run_in_process([*argv, "--out", str(Path(workdir) / f"warm{i}")])
        if code != 0:
            raise RuntimeError(f"warm-up run designcalc {' '.join(map(str, argv))} exited {code}: {err.strip()}")
