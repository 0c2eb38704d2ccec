"""The long commands of the paper pages, run another way than tests/test_docs_site.py runs the others
(docs/hooks/not_run.toml lists them, each with its reason; an entry with ``checked`` is run here):

- ``checked = "session"`` (``softbot reproduce NAME``): the command as written, in-process, through the
  CLI's entry point; its rows are the test session's one reproduction (tests/conftest.py's shared Memo,
  computed once for the reproduction's own tests, which run in the same xdist group), so what is new here
  is the command's own reading and printing, at no cost of computation.
- ``checked = "python"`` (a ``python -c CODE`` line): CODE run as written, in-process.
- ``checked = "sequence"`` (the elastomers page's fit, predict and creeping block): the block's such
  commands as written, computed in full, in order in one folder, since a line reads the files the lines
  before it write.
- ``checked = "dry"`` (walks, sweeps, designs, the demo): the command as written,
  in-process, through the CLI's entry point, with the one analysis it ends in replaced by a stop: the
  arguments are parsed, the robot file and the data files read, ``--set`` applied, every range, output
  path and input validated, exactly as a person's run does them; the minutes of computation are not
  done. The stop must be reached (an input refused before it fails here with the CLI's one line).
  The same commands are also computed in full, as written, by ``make test-long`` (``SOFTBOT_LONG_DOCS=1``;
  CI runs it after the test command): tens of minutes on 2 cores, so the README's test command skips
  them, saying so.
- ``checked = "benchmark"`` (``python benchmarks/run.py NAME``): run as written from the repository's root
  by ``make test-long`` only.

An option group in square brackets (``[--plot gait.png]``: optional, as the page writes it) is given.
"""

from __future__ import annotations

import glob
import json
import os
import shlex
import shutil
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
try:
    import test_docs_site as site
finally:
    sys.path.remove(str(ROOT / "tests"))


class Reached(BaseException):  # noqa: N818 - not an error: the command got as far as its computation
    """Raised by the stop in place of a command's analysis (a BaseException: no handler of the CLI takes it)."""


# the analysis each command ends in, by its first words: (module, name) replaced by the stop
STOPS = {
    ("walk",): ("softbot.studies.kinds.walk_answers", "walk"),
    ("sweep",): ("softbot.studies.engines.sweep", "run_sweep"),
    ("demo",): ("softbot.interfaces.report.demo", "run_demo"),
    ("design", "chain"): ("softbot.analyses.design.design_chain", "design_chain"),
    ("design", "gripper"): ("softbot.analyses.design.design_gripper", "design_gripper"),
    ("design",): ("softbot.studies.engines.design_robot", "design"),
    ("material", "fit"): ("softbot.studies.materials.material_fit", "fit"),
}

# the reproductions' rows, by study: the session fixture (tests/conftest.py) and the xdist group whose
# worker computes them for the reproduction's own tests
SESSION = {"bristle-robot": ("bristle_rows", "bristle-robot", "softbot.studies.papers.reproduce.bristle_robot"),
           "piezo-crawler": ("crawler_rows", "test_crawler_reproduce",
                             "softbot.studies.papers.reproduce.piezo_crawler")}


def _entry(block: Any, command: str) -> dict[str, str] | None:
    if block.page not in site.TOP:
        return None
    for prefix, entry in site.NOT_RUN.get(block.page.name, {}).items():
        if command.startswith(prefix):
            return entry if isinstance(entry, dict) else None
    return None


def _cases(checked: str) -> list[Any]:
    out = []
    for b in site.BLOCKS:
        if b.lang not in site.SHELL:
            continue
        for i, (cmd, code) in enumerate(site.commands(b.body)):
            entry = _entry(b, cmd)
            if entry is None or entry["checked"] != checked:
                continue
            marks = []
            if checked == "session":
                name = shlex.split(cmd, comments=True)[2]
                marks.append(pytest.mark.xdist_group(SESSION[name][1]))
            out.append(pytest.param(b, cmd, code, id=f"{b.name}#{i + 1}", marks=marks))
    return out


DRY = _cases("dry")
RUN = _cases("session")
PYTHON = _cases("python")
BENCHMARKS = _cases("benchmark")


def _sequences() -> list[Any]:
    """One case per block that holds ``checked = "sequence"`` commands: (block, its commands in order)."""
    by_block: dict[str, tuple[Any, list[tuple[str, int]]]] = {}
    for p in _cases("sequence"):
        b, cmd, code = p.values
        by_block.setdefault(b.name, (b, []))[1].append((cmd, code))
    return [pytest.param(b, cmds, id=name) for name, (b, cmds) in by_block.items()]


SEQUENCES = _sequences()


def argv_of(command: str) -> list[str]:
    """The command's words after ``softbot``, optional groups given, globs expanded as a shell would."""
    argv = shlex.split(command.replace("[", " ").replace("]", " "), comments=True)
    assert argv[0] == "softbot", command
    out: list[str] = []
    for a in argv[1:]:
        hits = sorted(glob.glob(a)) if any(c in a for c in "*?") else []
        out += hits or [a]
    return out


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder with the repository's examples/ (copied) and src/ (its data files, linked), as the pages'
    commands are run from the repository's root."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    (tmp_path / "src").symlink_to(ROOT / "src", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_long_commands_are_checked_here() -> None:
    """What not_run.toml says is checked here is collected here, and few commands are left unchecked."""
    assert len(DRY) >= 15 and len(RUN) == 2 and len(PYTHON) == 1 and len(SEQUENCES) == 1 and len(BENCHMARKS) == 1
    unchecked = [(b.name, c) for b in site.BLOCKS if b.lang in site.SHELL for c, _ in site.commands(b.body)
                 if site._not_run(b, c) is not None and _entry(b, c) is None]
    assert unchecked == [], unchecked


@pytest.mark.parametrize("block,command,code", DRY)
def test_long_command_parses_reads_and_validates(block: Any, command: str, code: int, workdir: Path,
                                                 monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    import importlib

    from softbot.interfaces.cli.main import main

    argv = argv_of(command)
    key = next(k for k in STOPS if tuple(argv[:len(k)]) == k)
    module, name = STOPS[key]
    got: dict[str, Any] = {}

    def stop(*args: Any, **kwargs: Any) -> Any:
        got["args"], got["kwargs"] = args, kwargs
        raise Reached

    monkeypatch.setattr(importlib.import_module(module), name, stop)
    if key == ("design",):  # the exploration's executor (--workers: local Dask processes) is not started
        from contextlib import nullcontext

        import softbot.interfaces.dask_sweep as ds
        monkeypatch.setattr(ds, "cluster", lambda *a, **k: nullcontext(None))
    try:
        code_got = main(argv)
    except Reached:
        code_got = None
    except SystemExit as exc:
        code_got = int(exc.code or 0)
    err = capsys.readouterr().err
    assert code_got is None, f"{block.name}: {command!r} stopped with exit {code_got} before its computation:\n{err}"
    assert got, "the analysis was not asked"


LONG = os.environ.get("SOFTBOT_LONG_DOCS") == "1"


def _answered_the_one_way(block: Any, command: str, argv: list[str], stdout: str) -> None:
    """Every command prints its answer one way: method, converged and flags first (print_result), or those
    three keys in its --json."""
    if "--json" in argv:
        answer = json.loads(stdout)
        assert {"method", "converged", "flags"} <= set(answer), f"{block.name}: {command!r}: {sorted(answer)}"
    else:
        assert stdout.startswith("method: ") and "\nflags: " in stdout, f"{block.name}: {command!r}\n{stdout}"


@pytest.mark.skipif(not LONG, reason="computed in full only by `make test-long` (SOFTBOT_LONG_DOCS=1, CI runs it): "
                                     "the walks, sweeps, designs and demo take about 26 min together on 2 cores")
@pytest.mark.timeout(2700)  # the longest, the crawler's design over four spike angles, took 749-802 s (2 cores)
@pytest.mark.parametrize("block,command,code", DRY)
def test_long_command_computes_and_answers(block: Any, command: str, code: int, workdir: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """The command as written, computed in full: its exit code is the page's, it answers the one way every
    command does (method, converged, flags: print_result, or the same three keys in --json), and every file
    it says it writes is there."""
    from softbot.interfaces.cli.main import main

    argv = argv_of(command)
    got = main(argv)
    out = capsys.readouterr()
    assert got == code, f"{block.name}: {command!r} exited {got}, expected {code}\n{out.err[-2000:]}"
    _answered_the_one_way(block, command, argv, out.out)
    for flag in ("--out", "--plot", "--animate"):
        if flag in argv:
            written = workdir / argv[argv.index(flag) + 1]
            assert written.exists(), f"{block.name}: {command!r} wrote no {written.name}"
    if argv[0] == "demo":
        assert (workdir / "report" / "index.html").is_file()


@pytest.mark.skipif(not LONG, reason="run only by `make test-long` (SOFTBOT_LONG_DOCS=1, CI runs it): a benchmark "
                                     "takes minutes and times the machine")
@pytest.mark.timeout(1800)
@pytest.mark.parametrize("block,command,code", BENCHMARKS)
def test_benchmark_command_runs_and_reports(block: Any, command: str, code: int) -> None:
    """The page's benchmark as written, from the repository's root: it exits as the page says and ends each
    benchmark's output with its JSON record, every case with softbot's rate, the baseline's and their ratio."""
    import subprocess

    argv = shlex.split(command, comments=True)
    assert argv[0] == "python", command
    done = subprocess.run([sys.executable, *argv[1:]], cwd=ROOT, capture_output=True, text=True, timeout=1700)
    assert done.returncode == code, f"{block.name}: {command!r} exited {done.returncode}\n{done.stderr[-2000:]}"
    records = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert records, done.stdout[-2000:]
    for record in records:
        for case in record["cases"]:
            assert {"softbot", "baseline", "ratio"} <= set(case), case


@pytest.mark.parametrize("block,commands", SEQUENCES)
def test_a_block_s_commands_run_in_order_in_one_folder(block: Any, commands: list[tuple[str, int]], workdir: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    for command, code in commands:
        argv = argv_of(command)
        got = main(argv)
        out = capsys.readouterr()
        assert got == code, f"{block.name}: {command!r} exited {got}, expected {code}\n{out.err}"
        _answered_the_one_way(block, command, argv, out.out)
        for flag in ("--out", "--plot"):  # every file a line says it writes is there for the lines after it
            if flag in argv:
                assert (workdir / argv[argv.index(flag) + 1]).is_file(), f"{block.name}: {command!r} wrote none"


def _walk_options(got: dict[str, Any]) -> Any:
    return got["args"][1]


@pytest.mark.parametrize("block,command,code", RUN)
def test_reproduce_command_prints_the_sessions_rows(block: Any, command: str, code: int, workdir: Path,
                                                    request: pytest.FixtureRequest,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    import importlib

    from softbot.interfaces.cli.main import main

    argv = argv_of(command)
    fixture, _group, module = SESSION[argv[1]]
    rows = request.getfixturevalue(fixture)
    monkeypatch.setattr(importlib.import_module(module), "run", lambda: list(rows.values()))
    assert main(argv) == code == 0
    out = capsys.readouterr().out
    assert f"reproduction: {argv[1]}" in out
    for quantity in rows:  # each row printed (the table may wrap a long name: its first words)
        assert " ".join(quantity.split()[:2]) in out


@pytest.mark.parametrize("block,command,code", PYTHON)
def test_python_one_liner_runs(block: Any, command: str, code: int, workdir: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    argv = shlex.split(command, comments=True)
    assert argv[:2] == ["python", "-c"] and len(argv) == 3, command
    exec(compile(argv[2], block.name, "exec"), {"__name__": "__main__"})
    assert "L_BD_mm" in capsys.readouterr().out  # what the page says it prints: L_BD and B-D's angle
