"""``python -m stinv``: reproduce the paper (as the command ``stinv reproduce``)."""

from __future__ import annotations

import argparse
import pathlib
import sys


def main(argv: list[str] | None = None) -> int:
    """Run the reproduction and print its tables; returns the exit status."""
    from . import errors
    from .simulate import reproduce

    parser = argparse.ArgumentParser(prog="python -m stinv", description=__doc__)
    parser.add_argument("--out-dir", default="stinv-out", help="output directory (default: stinv-out)")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    args = parser.parse_args(argv)
    try:
        summary = reproduce(args.out_dir, no_figures=args.no_figures)
    except (errors.StinvError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return _exit_status(e)
    out = pathlib.Path(args.out_dir)
    for name, title in (("table2.md", "Table 2"), ("inversion.md", "Stable inversion"), ("comparison.md", "Closed loop")):
        print(f"# {title}\n\n{(out / name).read_text()}")
    print("Wrote:")
    for f in summary["files"]:
        print(f"  {f}")
    return 0


def _exit_status(e: BaseException) -> int:
    """The command line's exit status of a failure (``_core.EXIT_STATUS`` by exception class:
    3 no stable inverse, 4 no convergence, 5 numerical), 2 for anything else (I/O)."""
    from . import _core

    for cls in type(e).__mro__:
        status = _core.EXIT_STATUS.get(cls.__name__)
        if status is not None:
            return int(status)
    return 2


if __name__ == "__main__":
    sys.exit(main())
