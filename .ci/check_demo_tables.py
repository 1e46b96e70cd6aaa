"""Check that ``hexfeat demo`` printed the README's tables, and that docs/ shows its figures.

    hexfeat demo --out OUT | tee OUT/stdout.txt
    python3 .ci/check_demo_tables.py OUT/stdout.txt [--out OUT] [--update]

Compares, between ``<!-- demo-tables:begin -->`` and ``<!-- demo-tables:end -->`` in
README.md, with the demo's standard output:

- the summary table (the lines starting with ``|``),
- the dataset line (``N recordings, N locations, N windows of 2.7 s``), every confusion
  table as printed (a paragraph ending in ``accuracy ... % of N windows``) and the
  course line (``course: N of M windows ...``).

The versions the block states (``mujoco X, numpy Y, scikit-learn Z``) are compared with
the installed ones: a difference is reported (the likely cause of a failure), not an
error by itself. Then ``docs/demo-figures.json`` (the demo's ``figures.json``) must
hold the SHA-256 of the printed results (as ``hexfeat demo`` computes it) and of each
figure in docs/ it lists, so the figures come from a run that printed these tables.

``--update`` rewrites the README's block from this output (and, with ``--out``, copies
the run's figures and ``figures.json`` into docs/) instead of checking.
"""

from __future__ import annotations

import argparse
import difflib
import hashlib
import json
import platform
import re
import shutil
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- demo-tables:begin -->", "<!-- demo-tables:end -->"
VERSIONS = ("mujoco", "numpy", "scikit-learn")
DATASET_LINE = re.compile(r"^\d+ recordings, \d+ locations, \d+ windows of \S+ s$")
TABLE_END = re.compile(r"^accuracy \d+(\.\d+)? % of \d+ windows$")


def paragraphs(text: str) -> list[str]:
    """Blank-line separated paragraphs, without fence lines and trailing spaces."""
    out: list[str] = []
    cur: list[str] = []
    for raw in text.splitlines():
        line = raw.rstrip()
        if line.startswith("```"):
            line = ""
        if line:
            cur.append(line)
        elif cur:
            out.append("\n".join(cur))
            cur = []
    if cur:
        out.append("\n".join(cur))
    return out


def results(text: str) -> dict[str, list[str]]:
    """What is compared: the summary table, the printed tables and the course line."""
    paras = paragraphs(text)
    lines = [ln for p in paras for ln in p.splitlines()]
    return {
        "summary": [ln for ln in lines if ln.startswith("|")],
        "dataset": [ln for ln in lines if DATASET_LINE.match(ln)],
        "tables": [p for p in paras if TABLE_END.match(p.splitlines()[-1])],
        "course": [ln for ln in lines if ln.startswith("course: ")],
    }


def digest(found: dict[str, list[str]]) -> str:
    """The SHA-256 ``hexfeat demo`` writes as ``results_sha256`` (``results_digest``)."""
    parts = [*found["tables"], *found["course"], "\n".join(found["summary"])]
    return hashlib.sha256("\n\n".join(parts).encode("utf-8")).hexdigest()


def installed() -> dict[str, str]:
    found = {}
    for dist in VERSIONS:
        try:
            found[dist] = version(dist)
        except PackageNotFoundError:
            found[dist] = "not installed"
    return found


def readme_block(readme: str) -> tuple[int, int]:
    """Start and end offsets of the text between the markers (exactly one pair)."""
    if readme.count(BEGIN) != 1 or readme.count(END) != 1:
        sys.exit(f"README.md: expected one {BEGIN} and one {END}")
    start = readme.index(BEGIN) + len(BEGIN)
    end = readme.index(END)
    if end < start:
        sys.exit(f"README.md: {END} comes before {BEGIN}")
    return start, end


def render(found: dict[str, list[str]]) -> str:
    """The README's block for this output."""
    v = installed()
    py = ".".join(platform.python_version_tuple()[:2])
    stated = ", ".join(f"{d} {v[d]}" for d in VERSIONS)
    excerpt = "\n\n".join([*found["dataset"], *found["tables"]])
    return (
        "\nWhat `hexfeat demo` printed with "
        f"{stated} (CPython {py}, {platform.machine()}), precision / recall in %; "
        "`.ci/run` checks that a fresh run prints exactly these tables "
        "(`.ci/check_demo_tables.py`):\n\n"
        + "\n".join(found["summary"])
        + "\n\n"
        + found["course"][0]
        + "\n\n<details><summary>The demo's printed tables</summary>\n\n```text\n"
        + excerpt
        + "\n```\n\n</details>\n"
    )


def check_versions(block: str) -> None:
    have = installed()
    for dist in VERSIONS:
        m = re.search(rf"\b{re.escape(dist)} ([0-9][\w.+-]*[0-9a-z])", block)
        if m is None:
            sys.exit(f"README.md: the demo block does not state the {dist} version")
        if m.group(1) != have[dist]:
            print(
                f"note: README states {dist} {m.group(1)}, this run has {have[dist]}",
                file=sys.stderr,
            )


def check_figures(want: str, out: Path | None) -> list[str]:
    problems = []
    manifests = [REPO / "docs" / "demo-figures.json"]
    if out is not None:
        manifests.append(out / "figures.json")
    for path in manifests:
        if not path.is_file():
            problems.append(f"{path}: missing (the demo writes it with its figures)")
            continue
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("results_sha256") != want:
            problems.append(f"{path}: from a run that printed other results")
    doc_manifest = manifests[0]
    if doc_manifest.is_file():
        figures = json.loads(doc_manifest.read_text(encoding="utf-8")).get("figures", {})
        if not figures:
            problems.append(f"{doc_manifest}: lists no figures")
        for name, sha in sorted(figures.items()):
            fig = REPO / "docs" / name
            if not fig.is_file() or hashlib.sha256(fig.read_bytes()).hexdigest() != sha:
                problems.append(f"docs/{name}: not the figure of that run")
    return problems


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stdout", type=Path, help="the demo's standard output")
    ap.add_argument("--out", type=Path, default=None, help="the demo's --out folder")
    ap.add_argument("--update", action="store_true", help="rewrite README's block and docs/")
    args = ap.parse_args()
    found = results(args.stdout.read_text(encoding="utf-8"))
    empty = [k for k, v in found.items() if not v]
    if empty or len(found["tables"]) != 4 or len(found["course"]) != 1:
        sys.exit(f"{args.stdout}: not a complete demo output (missing or odd: {empty or found})")
    readme_path = REPO / "README.md"
    readme = readme_path.read_text(encoding="utf-8")
    start, end = readme_block(readme)
    if args.update:
        readme_path.write_text(readme[:start] + render(found) + readme[end:], encoding="utf-8")
        if args.out is not None:
            manifest = json.loads((args.out / "figures.json").read_text(encoding="utf-8"))
            for name in manifest["figures"]:
                shutil.copyfile(args.out / name, REPO / "docs" / name)
            shutil.copyfile(args.out / "figures.json", REPO / "docs" / "demo-figures.json")
        print("README.md (and docs/) updated from", args.stdout)
        return 0
    block = readme[start:end]
    check_versions(block)
    want = results(block)
    problems = []
    for key in found:
        a, b = "\n".join(want[key]).splitlines(), "\n".join(found[key]).splitlines()
        if a != b:
            diff = difflib.unified_diff(a, b, "README.md", str(args.stdout), lineterm="")
            problems.append(f"{key} differs:\n" + "\n".join(diff))
    problems += check_figures(digest(found), args.out)
    if problems:
        print("hexfeat demo does not reproduce the README:", file=sys.stderr)
        for p in problems:
            print(p, file=sys.stderr)
        print(
            "(if the new output is right: python3 .ci/check_demo_tables.py STDOUT --out OUT "
            "--update, and commit README.md and docs/)",
            file=sys.stderr,
        )
        return 1
    print(f"the demo printed the README's tables ({len(found['tables'])} tables, summary, course)")
    print(f"and docs/ holds the figures of such a run (results {digest(found)[:12]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
