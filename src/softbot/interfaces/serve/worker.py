"""A design search in its own process, so that a cancel ends it at once: ``softbot design``'s search is one
call that never asks whether to stop (its heaviest step is one compiled solve of every chain), and a thread
cannot be stopped from outside. The job's thread runs ``python -m softbot.interfaces.serve.worker KIND``
and a cancel kills that process.

The protocol, one JSON object a line: the server writes the fields on the worker's stdin and keeps it open
(the worker exits when it closes: a stopped server leaves no search running); the worker answers on stdout
``{"progress": F, "text": T}`` while it runs, then one of ``{"result": ...}``, ``{"input_error": {"field",
"message"}}`` or ``{"failed": LINE}``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from softbot.errors import InputError

# the answers a worker may compute: answers.py's functions of (fields, progress), named so that a request
# never picks what the worker runs
KINDS = ("design_chain", "design_gripper")


class Search:
    """One search in a worker process: ``run`` is a job's work, ``stop`` its cancel (both from jobs.Jobs)."""

    def __init__(self, kind: str, fields: dict[str, Any]) -> None:
        if kind not in KINDS:
            raise ValueError(f"no worker answer {kind!r}")
        self.kind, self.fields = kind, fields
        self.process: subprocess.Popen[str] | None = None
        self.stopped = False

    def stop(self) -> None:
        self.stopped = True
        if self.process is not None:
            self.process.kill()

    def run(self, tell: Callable[[float, str], None], cancelled: Callable[[], bool]) -> dict[str, Any]:
        from softbot.interfaces.serve.answers import Cancelled, Failed

        if self.stopped:
            raise Cancelled()
        # the worker imports this very softbot (a source checkout's, not another installed one)
        here = str(Path(__file__).resolve().parents[3])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p)}
        last: dict[str, Any] = {}
        with tempfile.TemporaryFile("w+") as err:  # a file, not a pipe: a chatty worker never blocks on it
            proc = subprocess.Popen([sys.executable, "-m", __name__, self.kind], stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, stderr=err, text=True, env=env)
            self.process = proc
            if self.stopped:  # a cancel that came before the process was there to kill
                proc.kill()
            assert proc.stdin is not None and proc.stdout is not None
            try:
                proc.stdin.write(json.dumps(self.fields) + "\n")
                proc.stdin.flush()
            except OSError:  # killed already
                pass
            for line in proc.stdout:
                try:
                    msg = json.loads(line)
                except ValueError:  # a line cut by the kill
                    continue
                if "progress" in msg:
                    tell(msg["progress"], msg["text"])
                else:
                    last = msg
            proc.stdin.close()
            code = proc.wait()
            if self.stopped or cancelled():
                raise Cancelled()
            if "result" in last:
                return dict(last["result"])
            if "input_error" in last:
                raise InputError(last["input_error"]["field"], last["input_error"]["message"])
            if "failed" in last:
                raise Failed(last["failed"])
            err.seek(0)
            tail = [ln for ln in err.read().splitlines() if ln.strip()][-1:]
            raise Failed(f"the search's process ended with code {code}{': ' + tail[0] if tail else ''}")


def _orphaned() -> None:
    sys.stdin.read()  # EOF: the server closed the pipe (it stopped, or the answer is sent)
    os._exit(1)


def main(argv: list[str] | None = None) -> int:
    kind = (sys.argv[1:] if argv is None else argv)[0]
    # the protocol keeps stdout's descriptor to itself: anything else printed (a library's C code too) goes to
    # stderr, never into an answer line
    out: IO[str] = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr

    def send(**msg: Any) -> None:
        out.write(json.dumps(msg) + "\n")
        out.flush()

    fields = json.loads(sys.stdin.readline())
    threading.Thread(target=_orphaned, daemon=True).start()
    import softbot
    from softbot.interfaces.serve import answers

    softbot.configure()  # float64 and the compile cache, as the softbot command
    try:
        send(result=getattr(answers, kind)(fields, lambda f, t: send(progress=f, text=t)))
    except InputError as exc:
        send(input_error={"field": exc.field, "message": exc.message})
    except Exception as exc:  # shown on the page as the job's error line
        send(failed=f"{type(exc).__name__}: {exc}")
    out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
