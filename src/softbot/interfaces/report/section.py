"""One section of the report: its title, paragraphs (escaped HTML), images and tables."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Section:
    title: str
    paragraphs: list[str] = field(default_factory=list)  # already-escaped HTML fragments
    images: list[tuple[str, str]] = field(default_factory=list)  # (file name in out_dir, caption)
    tables: list[tuple[list[str], list[list[str]]]] = field(default_factory=list)
