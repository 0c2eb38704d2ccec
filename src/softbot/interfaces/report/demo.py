"""``softbot demo``: a report folder (index.html + PNG plots) of every robot softbot models.

Each robot contributes a section module listed in ``SECTIONS``; a section's ``run(out_dir)`` draws
the numbers its study returns into ``out_dir`` and returns a ``Section``. A section that fails is
reported in the index as failed, with the reason, and the others still run.
"""

from __future__ import annotations

import html
import importlib
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from softbot.interfaces.files import atomic_write_text
from softbot.interfaces.report.section import Section
from softbot.results import Flag, dataset_attrs, header

if TYPE_CHECKING:
    import xarray as xr

SECTIONS: list[str] = [
    "softbot.interfaces.report.blocks",
    "softbot.interfaces.report.bristle",
    "softbot.interfaces.report.crawler",
]


@dataclass(frozen=True)
class DemoReport:
    """What ``softbot demo`` made: a ``Result`` whose ``converged`` says, section by section, that the
    section ran (a failed one is in the report with its traceback, and the command exits 1)."""

    index: Path
    sections: tuple[tuple[str, bool, float], ...]  # (title, ran, seconds)

    method = "softbot demo: one report (index.html and PNG plots) of every robot softbot models"
    flags: tuple[Flag, ...] = ()  # each section's own flags are in its part of the report

    @property
    def converged(self) -> tuple[bool, ...]:
        return tuple(ok for _, ok, _ in self.sections)

    def to_json(self) -> dict[str, Any]:
        return {**header(self), "index": str(self.index),
                "sections": [{"title": t, "ran": ok, "seconds": s} for t, ok, s in self.sections]}

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        ds = xr.Dataset({"ran": ("section", list(self.converged)),
                         "seconds": ("section", [s for _, _, s in self.sections])},
                        coords={"section": [t for t, _, _ in self.sections]})
        ds["ran"].attrs["units"] = ""
        ds["seconds"].attrs["units"] = "s"
        ds.coords["section"].attrs["units"] = ""
        ds.attrs.update(dataset_attrs(self), index=str(self.index))
        return ds


def run_demo(out_dir: str | Path) -> DemoReport:
    from rich.console import Console
    from rich.progress import Progress

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sections: list[Section] = []
    summary: list[tuple[str, bool, float]] = []
    # the progress on stderr: stdout is the answer (a transient bar left an empty line at its head)
    with Progress(transient=True, console=Console(stderr=True)) as progress:
        task = progress.add_task("demo", total=len(SECTIONS))
        for name in SECTIONS:
            t = time.perf_counter()
            try:
                sec = importlib.import_module(name).run(out)
                ok = True
            except Exception as exc:  # a broken section must not hide the others
                sec = Section(
                    title=f"{name} (FAILED)",
                    paragraphs=[f"<pre>{html.escape(''.join(traceback.format_exception(exc)))}</pre>"],
                )
                ok = False
            sections.append(sec)
            summary.append((sec.title, ok, time.perf_counter() - t))
            progress.advance(task)
    atomic_write_text(out / "index.html", _render(sections))
    return DemoReport(out / "index.html", tuple(summary))


def _render(sections: list[Section]) -> str:
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>softbot demo</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
        "img{max-width:100%;border:1px solid #ddd}table{border-collapse:collapse;font-size:90%}"
        "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}figure{margin:1em 0}</style>",
        "</head><body><h1>softbot demo report</h1>",
        "<p>To explore these robots with sliders, start the local explorer with <code>softbot serve</code> "
        "(<code>.venv/bin/softbot serve --open</code> in the repository) and open "
        "<a href='http://127.0.0.1:8765/chain'>http://127.0.0.1:8765</a>.</p>",
        "<ul>" + "".join(f"<li><a href='#s{i}'>{html.escape(s.title)}</a></li>" for i, s in enumerate(sections))
        + "</ul>",
    ]
    for i, s in enumerate(sections):
        parts.append(f"<h2 id='s{i}'>{html.escape(s.title)}</h2>")
        parts.extend(f"<p>{p}</p>" for p in s.paragraphs)
        for headers, rows in s.tables:
            parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in headers) + "</tr>")
            for r in rows:
                parts.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
            parts.append("</table>")
        for img, caption in s.images:
            parts.append(
                f"<figure><img src='{html.escape(img)}' alt='{html.escape(caption)}'>"
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts)
