"""Finished rows on disk: one Parquet file per finished chunk in ``DIR/parts/``.

A part is written to a temporary name and renamed, so a part on disk is complete: an
interrupt, a killed process or a lost worker loses only the chunks not yet written, and a
rerun skips every run whose key is in a part.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import numpy as np


class Store:
    """The parts directory of a sweep's output directory."""

    def __init__(self, out_dir: str | Path):
        self.dir = Path(out_dir) / "parts"
        self.dir.mkdir(parents=True, exist_ok=True)

    def parts(self) -> list[Path]:
        return sorted(self.dir.glob("part-*.parquet"))

    def finished_keys(self) -> set[str]:
        import pyarrow.parquet as pq

        keys: set[str] = set()
        for p in self.parts():
            try:
                keys.update(pq.read_table(p, columns=["key"]).column("key").to_pylist())
            except (OSError, ValueError, KeyError):
                p.rename(p.with_suffix(".unreadable"))  # never half-trust a part
        return keys

    def write(self, rows: list[dict]) -> Path:
        """Write one chunk's rows as a new part (atomic rename)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist([flat_row(r) for r in rows])
        first = min(r["index"] for r in rows)
        path = self.dir / f"part-{first:08d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = path.with_name(path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, path)
        return path

    def read(self):
        """Every stored row as one pyarrow Table (None when there is none)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        tables = [pq.read_table(p) for p in self.parts()]
        if not tables:
            return None
        return pa.concat_tables(tables, promote_options="permissive")


def flat_row(row: dict) -> dict:
    """Vector swept values become one column per coordinate: ``key[0]``, ``key[1]``..."""
    out = {}
    for k, v in row.items():
        if isinstance(v, list | tuple | np.ndarray):
            for i, x in enumerate(np.ravel(v)):
                out[f"{k}[{i}]"] = x
        else:
            out[k] = v
    return out
