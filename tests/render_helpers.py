"""Shared helpers for the writer tests: a recording backend and PDF text per page."""

from __future__ import annotations

import io

import numpy as np
from pypdf import PdfReader

from papertemplates.drawing import Batches


class RecordingBackend(Batches):
    """A Backend that remembers every call, for checking what the front end draws."""

    def __init__(self):
        self.calls: list[tuple] = []
        self.pages = 0

    def begin_page(self, width, height, title):
        self.calls.append(("begin", width, height, title))

    def polyline(self, points, closed, role, style):
        self.calls.append(("polyline", np.asarray(points), closed, role, style))

    def polygon(self, points, role, fill, edge):
        self.calls.append(("polygon", np.asarray(points), role, fill, edge))

    def text(self, text, x, y, size, angle, role, anchor="middle"):
        self.calls.append(("text", text, x, y, size, angle, role, anchor))

    def end_page(self):
        self.calls.append(("end",))
        self.pages += 1

    def finish(self):
        return b""


def pdf_page_texts(data: bytes) -> list[list[str]]:
    """Every text string shown on each page, one entry per text-showing operation."""
    reader = PdfReader(io.BytesIO(data))
    pages = []
    for page in reader.pages:
        parts: list[str] = []
        page.extract_text(visitor_text=lambda text, cm, tm, font, size: parts.append(text) if text.strip() else None)
        pages.append([p.strip() for p in parts])
    return pages


def pdf_reader(data: bytes) -> PdfReader:
    return PdfReader(io.BytesIO(data))
