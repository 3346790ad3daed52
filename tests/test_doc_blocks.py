"""Every ```python block of README.md and docs/*.md runs, and mypy accepts it.

The convention (docs/testing.md, "Doc blocks"):

* The python blocks of one file are one program, run top to bottom in one namespace, as a
  reader goes down the page: a block may use what an earlier block of the same file defined.
  Each file starts afresh, in an empty temporary working directory, in its own process,
  within ``BUDGET`` seconds.
* The same program, every block included, is what mypy checks (our package from this
  checkout, with its own annotations; errors inside the package are not this test's: the
  doc's code is).
* ```` ```python no-run ```` marks a block that must not run here (it blocks or needs a
  display); it is still part of the program mypy checks, so it must be valid code using
  names the earlier blocks define. Any other word after ``python`` is an error, so that a
  typo does not silently skip a block.
* The program keeps the file's line numbers (every line outside a python block is blank), so
  a traceback or a mypy error names the line of the Markdown file.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import redundancy

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SRC = Path(redundancy.__file__).resolve().parents[1]  # the package under test
BUDGET = 120.0  # s per file, warm numba cache; the slowest (docs/viewer.md) takes about 9 s
NO_RUN = "no-run"
# run the program with the doc's file name in its tracebacks
RUNNER = (
    "import sys; p, name = sys.argv[1:]; "
    "exec(compile(open(p, encoding='utf-8').read(), name, 'exec'), {'__name__': '__main__'})"
)
# blocks that load an arm of example-robot-data (a test extra) are skipped without it
NEEDS_ERD = re.compile(r"robots\.arm\(|example_robot_data|example-robot-data")


@dataclass(frozen=True)
class Block:
    line: int  # 1-based line of the block's first code line in the Markdown file
    code: str
    run: bool  # False: ```python no-run


def python_blocks(text: str, name: str) -> list[Block]:
    """The ```python blocks of Markdown ``text`` (other fences are passed over)."""
    blocks: list[Block] = []
    lines = text.splitlines()
    k = 0
    while k < len(lines):
        m = re.match(r"^```(\S*)\s*(.*)$", lines[k])
        if not m:
            k += 1
            continue
        lang, rest = m.group(1), m.group(2).strip()
        start = k + 1
        k = start
        while k < len(lines) and lines[k].strip() != "```":
            k += 1
        if k == len(lines):
            raise ValueError(f"{name}:{start}: fence not closed")
        if lang in ("py", "py3", "python3"):  # would be passed over unseen
            raise ValueError(f"{name}:{start}: fence ```{lang}: write ```python")
        if lang == "python":
            if rest not in ("", NO_RUN):
                raise ValueError(f"{name}:{start}: unknown word {rest!r} after ```python "
                                 f"(only {NO_RUN!r} is known)")  # fmt: skip
            blocks.append(Block(start + 1, "\n".join(lines[start:k]), rest != NO_RUN))
        k += 1
    return blocks


def program(text: str, blocks: list[Block], *, everything: bool) -> str:
    """The blocks as one Python program on the Markdown file's line numbers: the runnable
    blocks, or (``everything``) also the no-run ones."""
    out = [""] * len(text.splitlines())
    for b in blocks:
        if b.run or everything:
            for i, line in enumerate(b.code.splitlines()):
                out[b.line - 1 + i] = line
    return "\n".join(out) + "\n"


def run_program(source: str, name: str, tmp: Path, budget: float) -> tuple[bool, str]:
    """Run ``source`` (tracebacks naming file ``name``) in a fresh process in the empty folder
    ``tmp/work``: (ok, output). Not ok on an exception, a non-zero exit or when it takes
    longer than ``budget`` s."""
    work = tmp / "work"
    work.mkdir()
    path = tmp / "doc_program.py"
    path.write_text(source, encoding="utf-8")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["REDUNDANCY_FIRST_RUN"] = "compile"  # the kernels are cached already (warm_kernels)
    env["MPLBACKEND"] = "Agg"
    try:
        res = subprocess.run([sys.executable, "-c", RUNNER, str(path), name], cwd=work, env=env,
                             capture_output=True, text=True, timeout=budget)  # fmt: skip
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else exc.stdout or ""
        return False, f"{name}: over the time budget of {budget:g} s\n{out[-2000:]}"
    return res.returncode == 0, res.stdout[-2000:] + res.stderr[-4000:]


def mypy_programs(sources: dict[str, str], tmp: Path) -> dict[str, list[str]]:
    """mypy's errors for each program (by name), all checked in one run."""
    api = pytest.importorskip("mypy.api")
    files = {}
    for i, (name, source) in enumerate(sources.items()):
        f = tmp / f"doc_{i}_{re.sub(r'[^A-Za-z0-9]', '_', Path(name).stem)}.py"
        f.write_text(source, encoding="utf-8")
        files[f.name] = name
    args = [*(str(tmp / f) for f in files), "--config-file", str(ROOT / "pyproject.toml"),
            "--cache-dir", str(ROOT / ".mypy_cache" / "doc_blocks"),
            # the package's types are used, its own internal errors are not reported here
            "--follow-imports=silent", "--no-error-summary", "--show-error-codes"]  # fmt: skip
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MYPYPATH", str(SRC))  # this checkout's package, not an installed one
        out, err, code = api.run(args)
    errors: dict[str, list[str]] = {name: [] for name in sources}
    for line in out.splitlines():
        path, _, rest = line.partition(":")
        if Path(path).name in files:  # named by the doc: its line numbers are the doc's
            errors[files[Path(path).name]].append(f"{files[Path(path).name]}:{rest}")
        elif line.strip():
            errors.setdefault("(mypy)", []).append(line)
    # exit 2 with errors in the files: a syntax error, reported by its file above
    if err.strip() or (code not in (0, 1) and not any(errors.values())):
        errors.setdefault("(mypy)", []).append(f"mypy exit {code}: {err}")
    return errors


def _rel(doc: Path) -> str:
    return doc.relative_to(ROOT).as_posix()


DOC_BLOCKS = {_rel(d): python_blocks(d.read_text(encoding="utf-8"), _rel(d)) for d in DOCS}
WITH_BLOCKS = [name for name, blocks in DOC_BLOCKS.items() if blocks]


def _skip_without_erd(source: str) -> None:
    if NEEDS_ERD.search(source):
        from redundancy.exceptions import ModelError
        from redundancy.model.urdf import example_robot_data_dir

        try:
            example_robot_data_dir()
        except ModelError:
            pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")


@pytest.fixture(scope="session")
def warm_kernels() -> None:
    """A cold numba cache is filled here, before any block runs against its budget."""
    from redundancy.compiled import warmup

    if warmup.cache_is_cold():
        warmup.compile_all()


# ------------------------------------------------------------------ synthetic docs
# Each must fail in its own way: the self-tests below hold the checks to that.
GOOD = """# a page

```bash
echo not python
```

```python
import numpy as np
x = np.zeros(3)
```

Text between blocks.

```python
y = x + 1.0            # x from the block above
assert y.sum() == 3.0
```

```python no-run
while True:            # not run here: it would never end
    y = y + 1.0
```
"""
RAISES = "x\n\n```python\na = 1\nraise RuntimeError('stale example')\n```\n"
HANGS = "```python\nimport time\nwhile True:\n    time.sleep(0.1)\n```\n"
MISTYPED = """```python
import redundancy as rd

robot: int = rd.robots.panda()          # a Robot is no int: mypy must see our types
```

```python no-run
rd.Controller(robot, [], solver=3)      # checked though not run
```
"""
SYNTHETIC = {"synthetic/good.md": GOOD, "synthetic/mistyped.md": MISTYPED}


@pytest.fixture(scope="session")
def mypy_errors(tmp_path_factory) -> dict[str, list[str]]:
    """One mypy run over every doc's program and the synthetic ones."""
    tmp = tmp_path_factory.mktemp("doc_mypy")
    sources = {}
    for name in WITH_BLOCKS:
        text = (ROOT / name).read_text(encoding="utf-8")
        sources[name] = program(text, DOC_BLOCKS[name], everything=True)
    for name, text in SYNTHETIC.items():
        sources[name] = program(text, python_blocks(text, name), everything=True)
    return mypy_programs(sources, tmp)


# ------------------------------------------------------------------ the docs
def test_the_docs_have_python_blocks():
    """The extractor finds the README's examples (an empty list would pass everything)."""
    assert "README.md" in WITH_BLOCKS and len(DOC_BLOCKS["README.md"]) >= 3, DOC_BLOCKS
    assert "docs/geometry.md" in WITH_BLOCKS


@pytest.mark.parametrize("name", WITH_BLOCKS)
def test_doc_blocks_run(name, tmp_path, warm_kernels):
    text = (ROOT / name).read_text(encoding="utf-8")
    source = program(text, DOC_BLOCKS[name], everything=False)
    _skip_without_erd(source)
    ok, out = run_program(source, str(ROOT / name), tmp_path, BUDGET)  # tracebacks quote the doc
    assert ok, f"{name} (line numbers are the file's):\n{out}"


@pytest.mark.parametrize("name", WITH_BLOCKS)
def test_doc_blocks_pass_mypy(name, mypy_errors):
    assert not mypy_errors.get("(mypy)"), mypy_errors["(mypy)"]
    assert mypy_errors[name] == [], "\n".join(mypy_errors[name])


# ------------------------------------------------------------------ the checks can fail
def test_blocks_keep_their_line_numbers_and_markers():
    blocks = python_blocks(GOOD, "good.md")
    assert [(b.line, b.run) for b in blocks] == [(8, True), (15, True), (20, False)]
    src = program(GOOD, blocks, everything=False).splitlines()
    assert len(src) == len(GOOD.splitlines())
    assert src[7] == "import numpy as np" and src[14].startswith("y = x + 1.0")
    assert "while True" not in "\n".join(src) and "echo" not in "\n".join(src)
    assert "while True:" in program(GOOD, blocks, everything=True)


@pytest.mark.parametrize("fence", ["```python norun", "```python skip", "```python no-run x"])
def test_an_unknown_word_after_python_is_refused(fence):
    with pytest.raises(ValueError, match="unknown word"):
        python_blocks(f"{fence}\npass\n```\n", "typo.md")


@pytest.mark.parametrize("lang", ["py", "python3"])
def test_another_spelling_of_python_is_refused(lang):
    with pytest.raises(ValueError, match="write ```python"):
        python_blocks(f"```{lang}\npass\n```\n", "spelling.md")


def test_an_unclosed_fence_is_refused():
    with pytest.raises(ValueError, match="not closed"):
        python_blocks("```python\npass\n", "open.md")


def test_later_blocks_see_earlier_ones_and_no_run_blocks_do_not_run(tmp_path):
    src = program(GOOD, python_blocks(GOOD, "good.md"), everything=False)
    ok, out = run_program(src, "good.md", tmp_path, 60.0)
    assert ok, out


def test_a_block_that_raises_fails_naming_its_line(tmp_path):
    src = program(RAISES, python_blocks(RAISES, "raises.md"), everything=False)
    ok, out = run_program(src, "raises.md", tmp_path, 60.0)
    assert not ok
    assert 'File "raises.md", line 5' in out and "stale example" in out, out


def test_a_block_over_its_budget_fails(tmp_path):
    src = program(HANGS, python_blocks(HANGS, "hangs.md"), everything=False)
    ok, out = run_program(src, "hangs.md", tmp_path, 3.0)
    assert not ok and "over the time budget of 3 s" in out, out


def test_mypy_sees_our_types_in_run_and_no_run_blocks(mypy_errors):
    assert mypy_errors["synthetic/good.md"] == []
    errs = mypy_errors["synthetic/mistyped.md"]
    assert any(e.startswith("synthetic/mistyped.md:4: error") and '"Robot"' in e
               for e in errs), errs  # fmt: skip
    assert any(e.startswith("synthetic/mistyped.md:8: error") and "solver" in e
               for e in errs), errs  # fmt: skip
