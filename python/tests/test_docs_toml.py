"""The TOML reference page (docs/reference/toml.md) against the parser, so that the two cannot
drift: every documented example is accepted by ``stinv.parse_config`` in the minimal file shown
above its table, and every key of the Rust parser's serde structs is documented."""

from __future__ import annotations

import pathlib
import re

import pytest

import stinv

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "reference" / "toml.md"
CORE = ROOT / "crates" / "core" / "src"


# ---------------------------------------------------------------------------------------------
# The page: tables of `| key | type | default | example | meaning |`, each under a heading that
# names its section (`[solver]`; "Top level" for the top-level keys), each with the minimal file
# of the last ```toml block under that heading.
# ---------------------------------------------------------------------------------------------


def _rows() -> list[dict]:
    rows = []
    section = None
    base = ""
    in_code = False
    code: list[str] = []
    header: list[str] | None = None
    for line in PAGE.read_text(encoding="utf-8").splitlines():
        if in_code:
            if line.startswith("```"):
                in_code = False
                base = "\n".join(code) + "\n"
            else:
                code.append(line)
            continue
        if line.startswith("```toml"):
            in_code, code = True, []
            continue
        if line.startswith("#"):
            m = re.search(r"\[(\w+)\]", line)
            section = m.group(1) if m else ("" if "top level" in line.lower() else None)
            base = ""
            header = None
            continue
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells and cells[0] == "key":
                header = cells
                continue
            if header is None or set(line.replace("|", "").strip()) <= {"-"}:
                continue
            row = dict(zip(header, cells))
            row.update(section=section, base=base, line=line)
            rows.append(row)
        else:
            header = None if not line.strip() else header
    return rows


ROWS = _rows()


def _code(cell: str) -> str:
    m = re.fullmatch(r"`(.*)`", cell)
    assert m, f"not one code span: {cell!r}"
    return m.group(1)


def _with_example(base: str, section: str, example: str) -> str:
    """The minimal file with the example line put into ``section`` (replacing the same key)."""
    key = example.split("=")[0].strip()
    lines = base.splitlines()
    if section == "":
        start, end = 0, next((i for i, ln in enumerate(lines) if ln.startswith("[")), len(lines))
    else:
        try:
            start = lines.index(f"[{section}]") + 1
        except ValueError:
            return base + f"\n[{section}]\n{example}\n"
        end = next((i for i in range(start, len(lines)) if lines[i].startswith("[")), len(lines))
    body = [ln for ln in lines[start:end] if ln.split("=")[0].strip() != key]
    return "\n".join(lines[:start] + [example] + body + lines[end:]) + "\n"


def test_page_has_tables_for_every_section():
    sections = {r["section"] for r in ROWS}
    assert {"", "system", "trajectory", "solver", "controller", "plant", "simulation"} <= sections
    assert len(ROWS) >= 60


@pytest.mark.parametrize("row", ROWS, ids=[f"[{r['section']}] {r['key']}" for r in ROWS])
def test_documented_example_is_accepted(row, tmp_path):
    for column in ("key", "type", "example", "meaning"):
        assert row.get(column), f"empty {column} in {row['line']}"
    assert "default" in row, row["line"]
    key = _code(row["key"])
    example = _code(row["example"])
    assert example.split("=")[0].strip() == key.split(".")[0], f"example {example!r} does not set {key}"
    text = _with_example(row["base"], row["section"], example)
    if key == "file":
        # A file of samples is read beside the configuration file (and replaces `values`).
        text = "\n".join(ln for ln in text.splitlines() if not ln.startswith("values")) + "\n"
        name = example.split("=")[1].strip().strip('"')
        (tmp_path / name).write_text("y\n0.0\n0.5\n1.0\n")
        (tmp_path / "c.toml").write_text(text)
        stinv.load_config(str(tmp_path / "c.toml"))
        return
    stinv.parse_config(text)  # raises ConfigError naming the problem


def test_an_undocumented_example_would_fail():
    """The check can fail: a key the parser does not know, in the same kind of file, is refused."""
    with pytest.raises(stinv.ConfigError):
        stinv.parse_config(_with_example("", "solver", "tolerance = 1e-8"))
    with pytest.raises(stinv.ConfigError):
        stinv.parse_config(_with_example('[system]\nkind = "cart-pole"\n', "system", "num = [1.0]"))


# ---------------------------------------------------------------------------------------------
# The Rust parser: the serde structs of the sections.
# ---------------------------------------------------------------------------------------------


def _sources() -> str:
    return "\n".join(p.read_text(encoding="utf-8") for p in sorted(CORE.rglob("*.rs")))


def _body(src: str, kind: str, name: str) -> str | None:
    m = re.search(rf"pub {kind} {name}\b[^{{;(]*\{{", src)
    if not m:
        return None
    depth, i = 1, m.end()
    while depth and i < len(src):
        depth += {"{": 1, "}": -1}.get(src[i], 0)
        i += 1
    return src[m.end() : i - 1]


def _fields(body: str) -> list[tuple[str, str]]:
    """(key as written in TOML, Rust type) of each `pub` field of a struct body."""
    out = []
    rename = None
    skip = False
    for line in body.splitlines():
        s = line.strip()
        if s.startswith("#[serde("):
            m = re.search(r'rename\s*=\s*"([^"]+)"', s)
            rename = m.group(1) if m else rename
            skip = skip or bool(re.search(r"\bskip\b(?!_)", s)) or "skip_deserializing" in s
            continue
        m = re.match(r"pub (\w+)\s*:\s*(.+?),?$", s)
        if m:
            if not skip:
                out.append((rename or m.group(1), m.group(2)))
            rename, skip = None, False
    return out


def _keys_of(src: str, type_name: str, prefix: str = "") -> set[str]:
    """The TOML keys of a section's type: a struct's fields (nested structs dotted), or for an
    enum (e.g. one tagged by ``kind``) the tag and the fields of every variant."""
    body = _body(src, "struct", type_name)
    keys: set[str] = set()
    if body is not None:
        for key, rust_type in _fields(body):
            inner = re.sub(r"^Option<(.*)>$", r"\1", rust_type.strip())
            if re.fullmatch(r"\w+", inner) and _body(src, "struct", inner) is not None and inner.endswith("Spec"):
                keys |= _keys_of(src, inner, f"{prefix}{key}.")
            else:
                keys.add(prefix + key)
        return keys
    body = _body(src, "enum", type_name)
    assert body is not None, f"no struct or enum {type_name} in crates/core/src"
    tag = re.search(r'tag\s*=\s*"(\w+)"', src[: src.find(f"enum {type_name}")][-400:])
    keys.add(prefix + (tag.group(1) if tag else "kind"))
    variants = re.findall(r"\w+\s*\(\s*(\w+)\s*\)", body)
    if "$" in body:
        # An enum generated by a registry macro: its `Variant = "name" => Section,` lines.
        variants += re.findall(r'^\s*\w+\s*=\s*"[^"]+"\s*=>\s*(\w+)\s*,', src, re.M)
    for variant in variants:
        if _body(src, "struct", variant) is not None:
            keys |= _keys_of(src, variant, prefix)
    for inner in re.findall(r"\w+\s*\{([^}]*)\}", body):
        keys |= {prefix + k for k, _ in _fields(inner)}
    return keys


def _parser_keys() -> dict[str, set[str]]:
    src = _sources()
    config = _body(src, "struct", "Config")
    assert config is not None, "no struct Config in crates/core/src"
    sections: dict[str, set[str]] = {"": set()}
    for key, rust_type in _fields(config):
        inner = re.sub(r"^Option<(.*)>$", r"\1", rust_type.strip())
        if (
            re.fullmatch(r"\w+", inner)
            and (_body(src, "struct", inner) or _body(src, "enum", inner))
            and inner not in ("Variant",)
        ):
            sections[key] = _keys_of(src, inner)
        else:
            sections[""].add(key)
    return sections


def test_every_parser_key_is_documented():
    documented: dict[str, set[str]] = {}
    for row in ROWS:
        documented.setdefault(row["section"], set()).add(_code(row["key"]))
    parser = _parser_keys()
    assert set(parser) == {"", "system", "trajectory", "solver", "controller", "plant", "simulation"}, parser.keys()
    for section, keys in parser.items():
        missing = keys - documented.get(section, set())
        where = section or "top level"
        assert not missing, f"keys of [{where}] the parser accepts but docs/reference/toml.md lacks: {sorted(missing)}"
        extra = documented.get(section, set()) - keys
        assert not extra, f"keys of [{section or 'top level'}] documented but unknown to the parser: {sorted(extra)}"


# ---------------------------------------------------------------------------------------------
# The Python API pages (docs/generate.py) cover stinv.__all__ and refuse an undocumented name.
# ---------------------------------------------------------------------------------------------


def _generator():
    pytest.importorskip("sphinx")  # docs/requirements.txt; scripts/docs.sh installs it
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_api_pages_cover_every_public_name(tmp_path):
    names = _generator().generate_api(tmp_path)
    assert names == list(stinv.__all__)
    for name in ("stable_inverse", "LinearSystem", "MechanicalSystem", "simulate"):
        assert (tmp_path / "api" / f"stinv.{name}.rst").exists()
    index = (tmp_path / "api" / "index.rst").read_text(encoding="utf-8")
    assert all(f"stinv.{n}" in index for n in stinv.__all__)


def test_an_undocumented_public_name_fails_the_build(tmp_path, monkeypatch):
    generate = _generator()

    def undocumented():
        pass

    class Undocumented:
        pass

    for obj in (undocumented, Undocumented, 42):
        monkeypatch.setattr(stinv, "Undocumented_", obj, raising=False)
        monkeypatch.setattr(stinv, "__all__", [*stinv.__all__, "Undocumented_"])
        with pytest.raises(generate.DocsError, match="Undocumented_"):
            generate.generate_api(tmp_path)
