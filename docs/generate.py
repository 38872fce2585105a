"""Generate the parts of the documentation site that come from the code, into docs/_generated/.

Run by ``scripts/docs.sh`` before Sphinx, with the project's virtual environment (``stinv``
installed) and the release binary ``stinv``:

* ``api/``: one page per name of ``stinv.__all__`` (never a hand list), and an index table. A
  public class or function without a docstring, or a constant without a ``#:`` comment in the
  module that defines it, is an error: the build fails naming it.
* ``cli.md``: ``stinv --help`` and ``stinv <command> --help`` for every command it lists.
* ``exit_status.md``: the exit status of every error category, from ``stinv._core.EXIT_STATUS``.
* ``gallery.md`` and ``gallery/``: every ``examples/*.py`` run with ``--out-dir``, its output and
  its figures; every ``examples/*.toml`` with the commands that run it and ``stinv eig``'s output.
* ``reproduce/`` and ``reproduce_tables.md``: ``stinv reproduce``'s figures and tables;
* the quickstarts checked: every Python block of the README and of the guide runs, so does
  every ``stinv`` command of their shell blocks, and every line of the README's Rust block is
  a line of a doctest of ``crates/core/src/lib.rs`` (run by ``cargo test``).

Usage: python docs/generate.py --stinv target/release/stinv [--skip-gallery]
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import pathlib
import pkgutil
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
OUT = DOCS / "_generated"


class DocsError(Exception):
    """A check of the documentation failed."""


# --------------------------------------------------------------------------------------------
# The Python API, from stinv.__all__
# --------------------------------------------------------------------------------------------


def _attribute_docs() -> dict[str, tuple[str, str]]:
    """The ``#:`` comments of every stinv module: name -> (module, text)."""
    from sphinx.pycode import ModuleAnalyzer

    import stinv

    found: dict[str, tuple[str, str]] = {}
    modules = ["stinv"] + [
        f"stinv.{m.name}" for m in pkgutil.iter_modules(stinv.__path__) if not m.name.startswith("_")
    ]
    for modname in modules:
        try:
            docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
        except Exception:  # noqa: BLE001, S112 - a module without source (an extension) has none
            continue
        for (scope, name), lines in docs.items():
            if scope == "" and name not in found:
                found[name] = (modname, " ".join(line.strip() for line in lines if line.strip()))
    return found


def _summary(obj: object) -> str:
    doc = inspect.getdoc(obj) or ""
    first = doc.strip().split("\n\n")[0].replace("\n", " ").strip()
    return first


def generate_api(out: pathlib.Path) -> list[str]:
    """Write ``api/index.rst`` and one page per public name; return the names."""
    import stinv

    api = out / "api"
    if api.exists():
        shutil.rmtree(api)  # no page of a name that is gone
    api.mkdir(parents=True)
    attr_docs = _attribute_docs()
    names = list(stinv.__all__)
    missing = [n for n in names if not hasattr(stinv, n)]
    if missing:
        raise DocsError(f"stinv.__all__ names that stinv does not have: {missing}")
    undocumented: list[str] = []
    rows: list[tuple[str, str, str]] = []
    for name in names:
        obj = getattr(stinv, name)
        page = api / f"stinv.{name}.rst"
        title = f"stinv.{name}"
        header = f"{title}\n{'=' * len(title)}\n\n.. currentmodule:: stinv\n\n"
        if inspect.ismodule(obj):
            kind = "module"
            if not (obj.__doc__ or "").strip():
                undocumented.append(name)
            body = f".. automodule:: {obj.__name__}\n   :members:\n   :show-inheritance:\n"
            summary = _summary(obj)
        elif inspect.isclass(obj):
            kind = "exception" if issubclass(obj, BaseException) else "class"
            if not (obj.__doc__ or "").strip():
                undocumented.append(name)
            directive = "autoexception" if kind == "exception" else "autoclass"
            body = f".. {directive}:: {name}\n   :members:\n   :show-inheritance:\n"
            if kind == "class":
                body += "   :special-members: __call__\n"
            summary = _summary(obj)
        elif callable(obj):
            kind = "function"
            if not (obj.__doc__ or "").strip():
                undocumented.append(name)
            body = f".. autofunction:: {name}\n"
            summary = _summary(obj)
        else:
            kind = "data"
            if name == "__version__":
                text = "The version of the package (the Rust crates' version)."
            elif name in attr_docs:
                text = attr_docs[name][1]
            else:
                undocumented.append(name)
                text = ""
            body = f".. py:data:: {name}\n   :value: {obj!r}\n\n   {text}\n"
            summary = text.split(". ")[0]
        page.write_text(header + body, encoding="utf-8")
        rows.append((name, kind, summary))
    if undocumented:
        raise DocsError(
            "public names of stinv without documentation (a docstring, or a '#:' comment for a "
            f"constant): {undocumented}"
        )
    lines = [
        "Every public name",
        "=================",
        "",
        "Every public name of ``stinv`` (``stinv.__all__``), generated when the site is built.",
        "",
        ".. currentmodule:: stinv",
        "",
        ".. list-table::",
        "   :header-rows: 1",
        "   :widths: 30 12 58",
        "",
        "   * - name",
        "     - kind",
        "     - summary",
    ]
    for name, kind, summary in rows:
        ref = f":doc:`stinv.{name} <stinv.{name}>`"
        lines += [f"   * - {ref}", f"     - {kind}", f"     - {_rst_inline(summary)}"]
    lines += ["", ".. toctree::", "   :hidden:", ""] + [f"   stinv.{n}" for n in names]
    (api / "index.rst").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return names


def _rst_inline(text: str) -> str:
    """A summary safe inside a list-table cell (roles kept; stray markup neutralised)."""
    text = text.replace("\n", " ")
    # An odd number of single backticks outside roles would break the line: drop them.
    if text.count("`") % 2:
        text = text.replace("`", "")
    return text or "(see the page)"


# --------------------------------------------------------------------------------------------
# The command line, from --help
# --------------------------------------------------------------------------------------------


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=False, capture_output=True, text=True, **kw)


def generate_cli(out: pathlib.Path, stinv: str) -> list[str]:
    """Write ``cli.md`` from ``stinv --help`` and each command's ``--help``."""
    top = _run([stinv, "--help"])
    if top.returncode != 0:
        raise DocsError(f"`stinv --help` failed ({top.returncode}): {top.stderr}")
    commands: list[str] = []
    in_commands = False
    for line in top.stdout.splitlines():
        if line.strip() == "Commands:":
            in_commands = True
            continue
        if in_commands:
            m = re.match(r"^\s{2}(\S+)\s", line + " ")
            if not line.strip() or not line.startswith("  "):
                in_commands = False
                continue
            if m and m.group(1) != "help":
                commands.append(m.group(1))
    if not commands:
        raise DocsError("`stinv --help` lists no commands")
    version = _run([stinv, "--version"]).stdout.strip()
    parts = [
        "<!-- generated by docs/generate.py from the binary's --help: do not edit -->",
        "",
        f"Generated from `{version}` when the site was built.",
        "",
        "## `stinv`",
        "",
        "```text",
        top.stdout.rstrip(),
        "```",
        "",
    ]
    for cmd in commands:
        res = _run([stinv, cmd, "--help"])
        if res.returncode != 0:
            raise DocsError(f"`stinv {cmd} --help` failed ({res.returncode}): {res.stderr}")
        parts += [f"## `stinv {cmd}`", "", "```text", res.stdout.rstrip(), "```", ""]
    (out / "cli.md").write_text("\n".join(parts), encoding="utf-8")
    return commands


def generate_exit_status(out: pathlib.Path) -> None:
    """Write ``exit_status.md``: category -> Python exception -> exit status, from the core."""
    import stinv
    from stinv import _core

    table = getattr(_core, "EXIT_STATUS", None)
    if not isinstance(table, dict) or not table:
        raise DocsError("stinv._core.EXIT_STATUS is missing: the exit-status table cannot be generated")
    lines = [
        "| Python exception | exit status (CLI, `python -m stinv`) | category (`stinv::diagnostic::Category`) |",
        "|---|---|---|",
    ]
    category = {
        "ParameterError": "Parameter",
        "TrajectoryError": "Trajectory",
        "OptionError": "Option",
        "ConfigError": "Config",
        "HyperbolicityError": "Hyperbolicity",
        "DivergenceError": "Divergence",
        "IterationCapError": "IterationCap",
        "IntegrationError": "Numerical",
    }
    for exc, status in table.items():
        if not hasattr(stinv, exc) or exc not in category:
            raise DocsError(f"stinv._core.EXIT_STATUS names {exc!r}, unknown to docs/generate.py: update it")
        lines.append(f"| {{class}}`stinv.{exc}` | {status} | `{category[exc]}` |")
    (out / "exit_status.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


# --------------------------------------------------------------------------------------------
# The gallery: every example runs
# --------------------------------------------------------------------------------------------


def _docstring_of(path: pathlib.Path) -> str:
    import ast

    return ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""


def generate_gallery(out: pathlib.Path, stinv: str) -> None:
    """Run every example, collect its figures, write ``gallery.md``."""
    gallery = out / "gallery"
    if gallery.exists():
        shutil.rmtree(gallery)
    gallery.mkdir(parents=True)
    env = dict(os.environ, MPLBACKEND="Agg")
    parts = [
        "<!-- generated by docs/generate.py: every example runs when the site is built -->",
        "",
    ]
    for script in sorted((ROOT / "examples").glob("*.py")):
        stem = script.stem
        fig_dir = gallery / stem
        fig_dir.mkdir()
        start = time.perf_counter()
        res = _run([sys.executable, str(script), "--out-dir", str(fig_dir)], cwd=ROOT, env=env)
        seconds = time.perf_counter() - start
        if res.returncode != 0:
            raise DocsError(f"examples/{script.name} failed ({res.returncode}):\n{res.stdout}\n{res.stderr}")
        figures = sorted(p for p in fig_dir.rglob("*.png"))
        if not figures:
            raise DocsError(f"examples/{script.name} wrote no figure (.png) into --out-dir")
        doc = _docstring_of(script)
        title, _, body = doc.partition("\n")
        parts += [
            f"## {title.strip().rstrip('.')}",
            "",
            f"`examples/{script.name}` (ran in {seconds:.1f} s when this page was built):",
            "",
            "```sh",
            f"python examples/{script.name} --out-dir out/",
            "```",
            "",
            body.strip(),
            "",
        ]
        for fig in figures:
            rel = "/_generated/" + fig.relative_to(out).as_posix()  # from the source root
            parts += [f"```{{image}} {rel}", f":alt: {fig.stem}", ":width: 100%", "```", ""]
        shown = res.stdout.replace(str(fig_dir), "out").rstrip()
        parts += ["Its output:", "", "```text", shown or "(nothing printed)", "```", ""]
        parts += [
            "```{literalinclude} " + f"/../examples/{script.name}",
            ":language: python",
            f":caption: examples/{script.name}",
            "```",
            "",
        ]
    parts += [
        "## Configuration files",
        "",
        "Each file runs with the command line (see {doc}`/reference/toml` for every key).",
    ]
    for config in sorted((ROOT / "examples").glob("*.toml")):
        rel = f"examples/{config.name}"
        res = _run([stinv, "eig", "--config", rel], cwd=ROOT)
        if res.returncode != 0:
            raise DocsError(f"stinv eig --config {rel} failed ({res.returncode}): {res.stderr}")
        first = next(
            (ln.lstrip("# ").strip() for ln in config.read_text(encoding="utf-8").splitlines() if ln.startswith("#")),
            "",
        )
        parts += [
            "",
            f"### `{rel}`",
            "",
            first,
            "",
            "```sh",
            f"stinv eig --config {rel}",
            f"stinv invert --config {rel} --out u_d.csv",
            f"stinv simulate --config {rel}",
            "```",
            "",
            "```text",
            f"$ stinv eig --config {rel}",
            res.stdout.rstrip(),
            "```",
            "",
            "```{literalinclude} " + f"/../{rel}",
            ":language: toml",
            f":caption: {rel}",
            "```",
        ]
    (out / "gallery.md").write_text("\n".join(parts) + "\n", encoding="utf-8")


# --------------------------------------------------------------------------------------------
# The README's quickstarts really run
# --------------------------------------------------------------------------------------------


def _code_blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", text, flags=re.DOTALL | re.MULTILINE)


def _guide_pages() -> list[pathlib.Path]:
    return sorted(p for p in DOCS.rglob("*.md") if OUT not in p.parents)


def check_quickstarts(stinv: str) -> int:
    """Run every Python block of the README and of the guide, and every ``stinv`` command of
    their shell blocks; every line of the README's (and the getting-started page's) Rust block
    must be a line of a doctest of ``crates/core/src/lib.rs``, which ``cargo test`` runs."""
    checked = 0
    sources = [ROOT / "README.md"] + _guide_pages()
    with tempfile.TemporaryDirectory() as tmp:
        (pathlib.Path(tmp) / "examples").symlink_to(ROOT / "examples")
        for source in sources:
            text = source.read_text(encoding="utf-8")
            where = source.relative_to(ROOT)
            for i, block in enumerate(_code_blocks(text, "python")):
                res = _run([sys.executable, "-c", block], cwd=tmp, env=dict(os.environ, MPLBACKEND="Agg"))
                if res.returncode != 0:
                    raise DocsError(f"{where}: python block {i + 1} failed:\n{block}\n{res.stderr}")
                checked += 1
            for block in _code_blocks(text, "sh"):
                for line in block.splitlines():
                    cmd = line.split("#")[0].strip()
                    if not cmd.startswith("stinv "):
                        continue
                    res = _run(["bash", "-c", f'"{stinv}" {cmd[len("stinv ") :]}'], cwd=tmp)
                    if res.returncode != 0:
                        raise DocsError(f"{where}: command failed ({res.returncode}): {cmd}\n{res.stderr}")
                    checked += 1
    lib = (ROOT / "crates/core/src/lib.rs").read_text(encoding="utf-8")
    doc_lines = {_norm(line[3:]) for line in lib.splitlines() if line.startswith("//!")}
    for source in (ROOT / "README.md", DOCS / "getting-started.md"):
        for block in _code_blocks(source.read_text(encoding="utf-8"), "rust"):
            for line in block.splitlines():
                n = _norm(line)
                if n and n not in doc_lines:
                    raise DocsError(
                        f"{source.relative_to(ROOT)}: Rust line not in a doctest of crates/core/src/lib.rs "
                        f"(so not tested): {line.strip()!r}"
                    )
            checked += 1
    return checked


def check_readme_links() -> int:
    """Every relative link and image of the README names a file of the repository."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)\s]+)\)", readme)
    for link in links:
        path = link.split("#")[0]
        if re.match(r"^[a-z]+:", link) or not path:
            continue
        if not (ROOT / path).exists():
            raise DocsError(f"README.md links {link}, which does not exist")
    return len(links)


def _norm(line: str) -> str:
    """A code line without its comment and spacing."""
    line = re.sub(r"//.*$", "", line)
    return re.sub(r"\s+", "", line)


def generate_reproduction(out: pathlib.Path, stinv: str) -> None:
    """Run ``stinv reproduce`` into ``reproduce/``; its tables into ``reproduce_tables.md``."""
    target = out / "reproduce"
    if target.exists():
        shutil.rmtree(target)
    res = _run([stinv, "reproduce", "--out-dir", str(target)], cwd=ROOT)
    if res.returncode != 0:
        raise DocsError(f"stinv reproduce failed ({res.returncode}): {res.stderr}")
    for figure in ("figure2.png", "figure3.png"):
        if not (target / figure).exists():
            raise DocsError(f"stinv reproduce wrote no {figure}")
    parts = []
    captions = {
        "table2.md": "Table 2: the linearised zero dynamics at the origin",
        "inversion.md": "Both inversions on the paper's window [0, 3] s (times of this build's machine)",
        "comparison.md": "The closed loop (25) and the comparison controllers, from t = 0.5 s at rest",
    }
    for table, caption in captions.items():
        parts.append(f"**{caption}** (`{table}`)\n")
        path = target / table
        if not path.exists():
            raise DocsError(f"stinv reproduce wrote no {table}")
        # Its headings become bold lines: the page has its own.
        text = re.sub(r"^#+\s*(.*)$", r"**\1**", path.read_text(encoding="utf-8"), flags=re.MULTILINE)
        parts.append(f"{text.strip()}\n")
    (out / "reproduce_tables.md").write_text("\n".join(parts), encoding="utf-8")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stinv", default=str(ROOT / "target/release/stinv"), help="the stinv binary")
    parser.add_argument("--skip-gallery", action="store_true", help="do not run the examples")
    args = parser.parse_args()
    stinv = str(pathlib.Path(args.stinv).resolve())
    OUT.mkdir(exist_ok=True)
    try:
        t = time.perf_counter()
        names = generate_api(OUT)
        commands = generate_cli(OUT, stinv)
        generate_exit_status(OUT)
        print(f"docs: {len(names)} public Python names, {len(commands)} CLI commands ({time.perf_counter() - t:.1f} s)")
        if not args.skip_gallery:
            t = time.perf_counter()
            generate_gallery(OUT, stinv)
            generate_reproduction(OUT, stinv)
            print(f"docs: gallery and reproduction ({time.perf_counter() - t:.1f} s)")
        t = time.perf_counter()
        n = check_quickstarts(stinv) + check_readme_links()
        print(f"docs: {n} code blocks, commands and README links checked ({time.perf_counter() - t:.1f} s)")
    except DocsError as e:
        print(f"docs: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    importlib.invalidate_caches()
    sys.exit(main())
