"""A cold start cut into slices, so that a cyclic task spreads it over cycles.

A cold start (the grid search and the LM refinement of its best candidates) costs
several times a warm solve: run in one 10 ms cycle it can overrun it on a slow machine.
:class:`ColdSearch` holds the search as a generator that pauses after each field-model
call; each :meth:`ColdSearch.advance` runs it for at most a given number of calls.
"""

from __future__ import annotations

from collections.abc import Generator

from function_blocks.magnetics.estimate_result import EstimateResult

_UNLIMITED = 1 << 30
"""A budget no search reaches (offline use: the rest of the search at once)."""


class ColdSearch:
    """A cold start in progress.

    Parameters
    ----------
    steps
        The search: yields the cost of each step in field-model calls and returns the
        result (built by :meth:`LmEstimator.cold_search`).
    """

    def __init__(self, steps: Generator[int, None, EstimateResult] | None) -> None:
        self._steps = steps
        self._result: EstimateResult | None = None
        self.slices = 0
        """Slices run so far."""

    @classmethod
    def finished(cls, result: EstimateResult) -> ColdSearch:
        """A search that ended before it began (the sample was refused)."""
        search = cls(None)
        search._result = result
        return search

    @property
    def result(self) -> EstimateResult | None:
        """The outcome once the search has ended, else None."""
        return self._result

    def advance(self, max_evaluations: int) -> EstimateResult | None:
        """Run the search for at most ``max_evaluations`` field-model calls.

        Parameters
        ----------
        max_evaluations
            Budget of this slice (>= 1).

        Returns
        -------
        EstimateResult or None
            The result when the search ended in this slice (or before), else None.
        """
        if max_evaluations < 1:
            raise ValueError(f"max_evaluations: expected >= 1, found {max_evaluations}")
        if self._result is not None or self._steps is None:
            return self._result
        self.slices += 1
        spent = 0
        while spent < max_evaluations:
            try:
                spent += next(self._steps)
            except StopIteration as done:
                result: EstimateResult = done.value
                self._result = result
                self._steps = None
                return result
        return None

    def run(self) -> EstimateResult:
        """Run the rest of the search at once (offline use)."""
        result = self.advance(_UNLIMITED)
        assert result is not None  # the budget is larger than any search
        return result
