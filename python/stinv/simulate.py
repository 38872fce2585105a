"""Closed-loop simulation with the tracking controller (25) of the paper.

.. note::

   **Reserved.** The Rust core's ``stinv::simulate`` module is being written; its Python
   binding (``_core`` functions, see the marked section of ``_core.pyi``) and the facade
   (``stinv.simulate(...)`` with a result object like :class:`stinv.StableInverse`) go here,
   and are re-exported from ``stinv/__init__.py`` at the marked place.
"""

from __future__ import annotations

__all__: list[str] = []
