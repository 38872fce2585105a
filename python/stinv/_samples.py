"""Result arrays sampled from the Rust solution when first read."""

from __future__ import annotations

import threading
from typing import Any


class LazySamples:
    """Mixin of the inverse results: the arrays named in ``_ARRAYS`` and ``u_max`` are sampled
    from the Rust solution (at ``t = k dt`` over ``sample_range``, by default the output
    window) on the first read of any of them, all in one pass, and kept as plain attributes
    from then on.

    An inversion thus costs only the solve; a caller who reads only :meth:`evaluate` on their
    own grid never pays for the default samples. The class needs ``dt`` and
    ``_ensure_handle()``; pickling samples first (the arrays travel, the handle does not).
    """

    _ARRAYS: tuple[str, ...] = ()

    def _ensure_handle(self) -> Any:  # pragma: no cover - every result class defines it
        raise NotImplementedError

    def _check_samples(self, handle: Any, dt: float) -> None:
        """Check ``dt`` now (a bad one, or too many samples, is an OptionError of the call that
        made the result, not of a later read)."""
        handle.sample_count(dt, self.__dict__.get("sample_range"))

    def _fill_samples(self) -> None:
        # One thread samples; others reading at the same time wait for its arrays.
        lock = self.__dict__.setdefault("_samples_lock", threading.Lock())
        with lock:
            if "u_max" in self.__dict__:
                return
            handle = self._ensure_handle()
            samples = handle.sample(self.dt, self.__dict__.get("sample_range"))  # type: ignore[attr-defined]
            for name in self._ARRAYS:
                self.__dict__[name] = samples[name]
            # On the check grid the samples above already gave u_max (no second pass).
            self.__dict__["u_max"] = handle.u_max

    def __getattr__(self, name: str) -> Any:
        # Only called when the normal lookup fails: an array not sampled yet.
        if name == "u_max" or name in type(self)._ARRAYS:
            self._fill_samples()
            return self.__dict__[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __getstate__(self) -> dict[str, Any]:
        if "u_max" not in self.__dict__:
            self._fill_samples()
        state = dict(self.__dict__)
        state["_handle"] = None
        state.pop("_samples_lock", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
