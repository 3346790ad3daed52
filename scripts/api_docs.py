"""Write docs/api.md, the API reference, from the docstrings of ``redundancy.__all__``.

    python scripts/api_docs.py           # write docs/api.md
    python scripts/api_docs.py --check   # exit 1 when docs/api.md is out of date

Classes list their public methods and properties; the modules in ``__all__``
(``geometry``, ``robots``) list their public functions and classes. Output is
deterministic (names sorted as in ``__all__``), so a test can compare it with the file.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import re
import sys
from pathlib import Path
from types import ModuleType

OUT = Path(__file__).resolve().parent.parent / "docs" / "api.md"
# Modules outside __all__ documented too: loading arms from URDF/SRDF, pairs, the home.
EXTRA = ("model.urdf", "model.srdf", "model.pairs", "model.home")


def _doc(obj: object) -> str:
    return inspect.cleandoc(inspect.getdoc(obj) or "(no docstring)")


def _sig(obj: object) -> str:
    try:
        text = str(inspect.signature(obj))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return ""
    return re.sub(r"ForwardRef\('([^']*)'\)", r"'\1'", text)


def _members(cls: type) -> list[str]:
    out = []
    for name, member in sorted(vars(cls).items()):
        if name.startswith("_"):
            continue
        if isinstance(member, property):
            out.append(f"* `{name}` (property): {_doc(member).splitlines()[0]}")
        elif isinstance(member, classmethod | staticmethod):
            f = member.__func__
            out.append(f"* `{name}{_sig(f)}`: {_indent(_doc(f))}")
        elif inspect.isfunction(member):
            out.append(f"* `{name}{_sig(member)}`: {_indent(_doc(member))}")
    return out


def _indent(text: str) -> str:
    return text.replace("\n", "\n  ")


def _entry(qual: str, obj: object, level: str = "###") -> list[str]:
    if inspect.isclass(obj):
        lines = [f"{level} class `{qual}{_sig(obj)}`", "", _doc(obj), ""]
        members = _members(obj)
        if members:
            lines += ["Members:", "", *members, ""]
        return lines
    if callable(obj):
        return [f"{level} `{qual}{_sig(obj)}`", "", _doc(obj), ""]
    return [f"{level} `{qual}`", "", f"`{obj!r}`", ""]


def _module(name: str, mod: ModuleType) -> list[str]:
    lines = [f"### module `redundancy.{name}`", "", _doc(mod), ""]
    short = name.rsplit(".", 1)[-1]
    names = getattr(mod, "__all__", None) or sorted(
        n for n, v in vars(mod).items()
        if not n.startswith("_") and getattr(v, "__module__", "").startswith(mod.__name__)
        and (inspect.isfunction(v) or inspect.isclass(v))
    )
    for n in names:
        lines += _entry(f"{short}.{n}", getattr(mod, n), "####")
    return lines


def render() -> str:
    import redundancy

    lines = [
        "# API reference",
        "",
        "Generated from the docstrings by `python scripts/api_docs.py` (do not edit by hand;"
        " `tests/test_api_docs.py` checks it is up to date). Every public name of"
        " `redundancy.__all__`, then the modules " + ", ".join(f"`redundancy.{m}`" for m in EXTRA)
        + "; units are SI (m, rad, s) throughout.",
        "",
    ]
    for name in redundancy.__all__:
        obj = getattr(redundancy, name)
        if isinstance(obj, ModuleType):
            lines += _module(name, obj)
        else:
            lines += _entry(name, obj)
    for m in EXTRA:
        lines += _module(m, importlib.import_module(f"redundancy.{m}"))
    return "\n".join(lines).rstrip() + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args()
    text = render()
    if args.check:
        same = OUT.is_file() and OUT.read_text() == text
        print(f"{OUT}: {'up to date' if same else 'out of date: run scripts/api_docs.py'}")
        return 0 if same else 1
    OUT.write_text(text)
    print(f"wrote {OUT} ({len(text.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
