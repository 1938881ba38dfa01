"""Build the committed notebooks from their sources and execute them.

Sources are jupytext percent-format scripts (``# %%`` code cells, ``# %% [markdown]``
text cells), so that a change to a notebook reads as a plain diff:

    notebooks/lessons/NAME.py    ->  lessons/NAME.ipynb
    notebooks/solutions/NAME.py  ->  solutions/NAME.ipynb  (instructor, worked solutions)
                                 ->  lessons/NAME.ipynb    (student: solutions stripped,
                                                            see adaptive_audit.exercises.notebooks)

Each notebook is executed top to bottom in a fresh kernel of this environment
(nbclient), from its output folder, and saved with its outputs.  Cell execution
timings are dropped from the metadata so that rebuilding an unchanged notebook
changes nothing but what its code computes.

Usage: python tools/build_notebooks.py [NAME ...]   (default: every notebook)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parent.parent
#: source folder -> output folder
FOLDERS = {ROOT / "notebooks" / "lessons": ROOT / "lessons",
           ROOT / "notebooks" / "solutions": ROOT / "solutions"}
#: solution sources whose student versions are generated into this folder
STUDENT_FOLDER = ROOT / "lessons"
KERNEL = {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"}


def sources() -> list[tuple[Path, Path]]:
    """Every (source, notebook) pair, student versions included, sorted by folder."""
    pairs = []
    for source_dir, out_dir in FOLDERS.items():
        for source in sorted(source_dir.glob("*.py")):
            pairs.append((source, out_dir / f"{source.stem}.ipynb"))
    return pairs + student_pairs()


def student_pairs() -> list[tuple[Path, Path]]:
    """(solution source, generated student notebook) pairs."""
    return [(source, STUDENT_FOLDER / f"{source.stem}.ipynb")
            for source in sorted((ROOT / "notebooks" / "solutions").glob("*.py"))]


def build(source: Path, target: Path) -> nbformat.NotebookNode:
    """The unexecuted notebook ``target`` is built from: a conversion, or a student version."""
    notebook = convert(source)
    if target.parent == STUDENT_FOLDER and source.parent.name == "solutions":
        from adaptive_audit.exercises.notebooks import student_notebook

        notebook = student_notebook(notebook)
    return notebook


def convert(source: Path) -> nbformat.NotebookNode:
    """The notebook of ``source``, unexecuted, with this project's kernel."""
    notebook = jupytext.read(source, fmt="py:percent")
    notebook.metadata.pop("jupytext", None)
    notebook.metadata["kernelspec"] = dict(KERNEL)
    notebook.metadata["language_info"] = {"name": "python"}
    return notebook


def execute(notebook: nbformat.NotebookNode, folder: Path, timeout: int = 600) -> None:
    # The explorers' widgets live only in a running kernel: their state is not stored
    # (the notebook keeps the figure as a PNG, which an exported page shows).
    client = NotebookClient(notebook, timeout=timeout, kernel_name=KERNEL["name"],
                            resources={"metadata": {"path": str(folder)}},
                            store_widget_state=False)
    client.execute()
    notebook.metadata.pop("widgets", None)
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="notebook names (default: all)")
    args = parser.parse_args()
    pairs = sources()
    if args.names:
        known = {source.stem for source, _ in pairs}
        unknown = sorted(set(args.names) - known)
        if unknown:
            print(f"build_notebooks: unknown notebook {unknown[0]!r}; known: "
                  f"{', '.join(sorted(known))}", file=sys.stderr)
            return 2
        pairs = [(s, n) for s, n in pairs if s.stem in args.names]
    for index, (source, target) in enumerate(pairs, start=1):
        start = time.perf_counter()
        print(f"[{index}/{len(pairs)}] {target.relative_to(ROOT)} ...", end=" ", flush=True)
        notebook = build(source, target)
        target.parent.mkdir(parents=True, exist_ok=True)
        execute(notebook, target.parent)
        temporary = target.with_suffix(".ipynb.tmp")
        nbformat.write(notebook, temporary)
        temporary.replace(target)
        print(f"{time.perf_counter() - start:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
