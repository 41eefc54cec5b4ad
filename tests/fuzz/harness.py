"""Running a command on a fuzzed input and classifying what it did.

:func:`run_bounded` runs the CLI in-process (via :func:`tests.conftest.run_cli`) under a wall-clock
alarm; :func:`run_subprocess` runs it in a child process (for inputs whose decoder could crash the
interpreter). Both return an :class:`Outcome`; :func:`check` asserts the contract of issue 12: either
exit 0 with valid (strict) JSON output, or exit 2 with exactly one stderr line -- never a traceback, a
crash signal or a hang. :data:`TALLY` counts the outcomes of a run (printed by ``conftest.py``).
"""

from __future__ import annotations

import collections
import json
import os
import re
import signal
import subprocess
import sys
import traceback
from dataclasses import dataclass

from tests.conftest import REPO, run_cli

TIMEOUT_S = float(os.environ.get("DEPTHFUSION_FUZZ_TIMEOUT_S", "30"))
"""Bound on one command's wall time (s); beyond it the case counts as a hang."""

SURVEY = os.environ.get("DEPTHFUSION_FUZZ_SURVEY")
"""With this set to a file name, failures are appended to it as JSON lines instead of failing the test (a
survey of a large run)."""

TALLY: collections.Counter = collections.Counter()
"""Outcome counts of this test session: tried, error, ok, traceback, crash, hang, silent."""


@dataclass
class Outcome:
    kind: str  # "ok" | "error" | "traceback" | "crash" | "hang" | "bad-output"
    status: int | None
    out: str
    err: str


_ERROR_LINE = re.compile(r"^depthfusion( [\w-]+)*: error: .+")
_ALLOWED_BEFORE = re.compile(r"^(usage: |\s+\S|depthfusion: warning: )")


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


def _strict_json(text: str):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def _classify(status, out: str, err: str, want_json: bool) -> str:
    if status == 0:
        if want_json:
            try:
                _strict_json(out)
            except ValueError:
                return "bad-output"
        return "ok"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if status == 2 and lines and _ERROR_LINE.match(lines[-1]) and "Traceback" not in err and all(
            _ALLOWED_BEFORE.match(ln) for ln in lines[:-1]):
        # the error itself is one line; IR-fault warnings may precede it, and argparse's usage line precedes
        # its usage errors (a flag's value is not a file's content)
        return "error"
    return "traceback"


def run_bounded(argv, capsys, timeout_s: float = TIMEOUT_S) -> Outcome:
    """Run ``depthfusion ARGV`` in-process with a wall-clock bound."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        status, out, err = run_cli(argv, capsys)
    except _Hang:
        capsys.readouterr()
        return Outcome("hang", None, "", "")
    except BaseException:  # noqa: BLE001 -- any escaping exception is the traceback we are looking for
        cap = capsys.readouterr()
        return Outcome("traceback", None, cap.out, cap.err + traceback.format_exc())
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return Outcome(_classify(status, out, err, "--json" in map(str, argv)), status, out, err)


def run_subprocess(argv, timeout_s: float = TIMEOUT_S, mem_limit_bytes: int = 4 << 30) -> Outcome:
    """Run ``depthfusion ARGV`` in a child process (address space capped at ``mem_limit_bytes``), so a crash
    signal or a hang is caught."""
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (%d, %d)); "
            "from scenarios.cli import main; sys.exit(main(sys.argv[1:]))" % (mem_limit_bytes, mem_limit_bytes))
    try:
        p = subprocess.run([sys.executable, "-c", code, *map(str, argv)], cwd=REPO, capture_output=True, text=True,
                           timeout=timeout_s, env={**os.environ, "PYTHONFAULTHANDLER": ""})
    except subprocess.TimeoutExpired:
        return Outcome("hang", None, "", "")
    if p.returncode < 0:
        return Outcome("crash", p.returncode, p.stdout, p.stderr)
    return Outcome(_classify(p.returncode, p.stdout, p.stderr, "--json" in map(str, argv)), p.returncode,
                   p.stdout, p.stderr)


def check(outcome: Outcome, what: str, must_fail: bool = False) -> Outcome:
    """Assert the contract on ``outcome``; ``must_fail``: the input is invalid, so success is a silent wrong
    result. Counts the outcome in :data:`TALLY`."""
    TALLY["tried"] += 1
    kind = outcome.kind
    if kind == "ok" and must_fail:
        kind = "silent"
    TALLY[kind] += 1
    if SURVEY and kind not in ("ok", "error"):
        with open(SURVEY, "a") as fh:
            fh.write(json.dumps({"case": what, "kind": kind, "err": outcome.err[-1500:]}) + "\n")
        return outcome
    assert kind in ("ok", "error"), f"{what}: {kind} (status {outcome.status})\n{outcome.err[-3000:]}"
    return outcome
