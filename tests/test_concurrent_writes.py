"""Two processes writing one output never leave a corrupt or mixed file (issue 10, item 3).

Every output goes through ``interfaces.files.atomic_write``: written beside under a unique name,
then renamed over the target, so the target is at every moment one whole result. Checked with two
raw writers hammering one file, and with two ``softbot table --out`` runs of different inputs.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

WRITER = textwrap.dedent("""
    import sys
    from softbot.interfaces.files import atomic_write_text
    path, mark, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    text = (mark * 4096 + "\\n") * 64  # 256 kB: many write() calls, so a torn write would show
    for _ in range(n):
        atomic_write_text(path, text)
""")


def test_two_writers_leave_one_whole_file(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(target), m, "40"]) for m in "ab"]
    seen = set()
    while any(p.poll() is None for p in procs):
        if target.exists():
            text = target.read_text()
            seen.add(text[0])
            assert set(text) - {"\n"} in ({"a"}, {"b"}) and len(text) == 64 * 4097, "a mixed or torn file"
    assert all(p.returncode == 0 for p in procs)
    assert target.read_text() in (("a" * 4096 + "\n") * 64, ("b" * 4096 + "\n") * 64)
    assert not list(tmp_path.glob("*.part")), "a temporary file was left behind"


def test_two_table_runs_to_one_csv(tmp_path: Path) -> None:
    out = tmp_path / "table.csv"

    def cmd(path: Path, v: str) -> list[str]:
        return [sys.executable, "-m", "softbot.interfaces.cli.main", "table", "--out", str(path), "--load", "0g",
                "--voltage", v]

    volts = ("0,1kV", "0,2kV")
    procs = [subprocess.Popen(cmd(out, v), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for v in volts]
    for p in procs:
        assert p.wait(timeout=600) == 0, p.stderr.read() if p.stderr else ""
    both = out.read_text()
    # each input's whole result, by main() in this process: the code those processes ran, without two more
    # Python and JAX start-ups (issue 17); only the runs that race for one file need processes of their own
    from softbot.interfaces.cli.main import main

    alone = {}
    for v in volts:
        single = tmp_path / f"alone-{v.replace(',', '_')}.csv"
        assert main(cmd(single, v)[3:]) == 0
        alone[v] = single.read_text()
    assert alone["0,1kV"] != alone["0,2kV"]
    assert both in alone.values(), "the file is neither run's whole result"
