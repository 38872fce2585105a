"""Check that every local link of the built site resolves: the file exists, and for links into
the guide and the Python API (not the rustdoc, whose anchors are its own), the #anchor too.

Usage: python docs/check_links.py target/docs
"""

from __future__ import annotations

import html.parser
import pathlib
import sys
import urllib.parse


class _Page(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for key, value in attrs:
            if value is None:
                continue
            if key in ("id", "name"):
                self.ids.add(value)
            if (tag in ("a", "link") and key == "href") or (tag in ("img", "script", "source") and key == "src"):
                self.links.append(value)


def check(site: pathlib.Path) -> list[str]:
    site = site.resolve()
    pages: dict[pathlib.Path, _Page] = {}
    rust = site / "rust"

    def parse(path: pathlib.Path) -> _Page:
        if path not in pages:
            page = _Page()
            page.feed(path.read_text(encoding="utf-8", errors="replace"))
            pages[path] = page
        return pages[path]

    broken: list[str] = []
    guide = [p for p in site.rglob("*.html") if rust not in p.parents]
    rustdoc = [p for p in rust.rglob("*.html")] if rust.exists() else []
    for path in guide + rustdoc:
        in_rust = rust in path.parents
        for link in parse(path).links:
            parts = urllib.parse.urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("mailto:", "javascript:", "data:")):
                continue
            if not parts.path:
                target = path
            else:
                target = (path.parent / urllib.parse.unquote(parts.path)).resolve()
                if target.is_dir():
                    target = target / "index.html"
            if site not in target.parents and target != site:
                broken.append(f"{path.relative_to(site)}: {link} leaves the site")
                continue
            if not target.exists():
                broken.append(f"{path.relative_to(site)}: {link} (no {target.relative_to(site)})")
                continue
            checked = parts.fragment and not in_rust and target.suffix == ".html" and rust not in target.parents
            if checked and urllib.parse.unquote(parts.fragment) not in parse(target).ids:
                broken.append(f"{path.relative_to(site)}: {link} (no anchor #{parts.fragment})")
    return broken


def main() -> int:
    site = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/docs")
    if not (site / "index.html").exists():
        print(f"check_links: {site}/index.html does not exist", file=sys.stderr)
        return 1
    broken = check(site)
    n = sum(1 for _ in site.rglob("*.html"))
    if broken:
        print(f"check_links: {len(broken)} broken local links in {n} pages:", file=sys.stderr)
        for b in broken[:50]:
            print(f"  {b}", file=sys.stderr)
        return 1
    print(f"check_links: every local link of {n} pages resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main())
