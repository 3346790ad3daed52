"""SRDF files (MoveIt's semantic robot description): the parts this library uses.

Only two elements are read; everything else (groups, end effectors, virtual joints) is
ignored:

* ``<disable_collisions link1=... link2=... reason=.../>``: link pairs never checked for
  self collision;
* ``<group_state name=... group=...><joint name=... value=.../></group_state>``: named
  configurations (rad), used as a start (``robot.home``) when they cover the chain.

An SRDF is given as a path, as its text (anything starting with ``<``) or as a file object.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from ..exceptions import ModelError


@dataclass(frozen=True)
class Srdf:
    """What an SRDF says about collisions and named states.

    Attributes:
        name: the ``<robot name>``.
        disabled: ``(link1, link2, reason)`` of every ``<disable_collisions>``.
        group_states: ``{state name: {joint name: value (rad)}}`` in file order.
    """

    name: str = ""
    disabled: tuple[tuple[str, str, str], ...] = ()
    group_states: dict[str, dict[str, float]] = field(default_factory=dict)


def read_srdf(
    source: str | os.PathLike[str] | IO[str] | IO[bytes], where: str = "srdf"
) -> Srdf:
    """Parse an SRDF (path, text or file object); a problem is a one-line ModelError."""
    from lxml import etree

    try:
        if hasattr(source, "read"):
            text = source.read()  # type: ignore[union-attr]
            label = str(getattr(source, "name", "<file object>"))
        elif isinstance(source, str) and source.lstrip().startswith("<"):
            text, label = source, "<srdf string>"
        else:
            p = Path(source)  # type: ignore[arg-type]
            if not p.is_file():
                raise ModelError(f"{where}: SRDF file not found: {p}")
            text, label = p.read_bytes(), p.name
        data = text.encode() if isinstance(text, str) else text
        root = etree.fromstring(data, etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else "syntax error"
        raise ModelError(f"{where}: {label}: not valid XML ({msg})") from None
    except OSError as exc:
        raise ModelError(f"{where}: cannot read SRDF: {exc.strerror or exc}") from None
    if root.tag != "robot":
        raise ModelError(f"{where}: {label}: root element is <{root.tag}>, not <robot>")
    disabled = []
    for k, e in enumerate(root.iter("disable_collisions")):
        a, b = e.get("link1"), e.get("link2")
        if not a or not b:
            raise ModelError(f"{where}: {label}: disable_collisions[{k}] needs link1 and link2")
        disabled.append((a, b, e.get("reason", "") or ""))
    states: dict[str, dict[str, float]] = {}
    for k, gs in enumerate(root.iter("group_state")):
        name = gs.get("name") or f"group_state[{k}]"
        vals: dict[str, float] = {}
        for j in gs.iter("joint"):
            try:
                vals[str(j.get("name"))] = float(j.get("value", "nan"))
            except ValueError:  # a multi-DOF joint ("0 0 1 0 0 0 1"): not a chain joint
                continue
        states[name] = vals
    return Srdf(root.get("name", ""), tuple(disabled), states)
