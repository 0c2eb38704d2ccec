"""The robot-level answers' one base: an answer wraps an analysis's result (its ``inner``) with the inputs
it was solved for and the flags the answer rests on; ``method``, ``converged`` and the dataset pass
through to the inner result, the dataset carrying the answer's ``model`` (when it has one).

A subclass is a frozen dataclass that names its inner field (``inner = "bend"``) and writes its own
``to_json`` (the command's JSON names and units); ``flags`` is its own field, or the inner result's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:
    import xarray as xr


class Answer:
    """A ``softbot.results.Result`` made of an inner result: ``inner`` names the field that holds it."""

    inner: ClassVar[str]

    @property
    def result(self) -> Any:
        """The analysis's result this answer wraps."""
        return getattr(self, self.inner)

    @property
    def method(self) -> str:
        return str(self.result.method)

    @property
    def converged(self) -> Any:
        return self.result.converged

    def to_dataset(self) -> xr.Dataset:
        ds = self.result.to_dataset()
        model = getattr(self, "model", None)
        if model is not None:
            ds.attrs["model"] = model
        return ds


__all__ = ["Answer"]
