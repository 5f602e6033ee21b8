"""A chunk of Monte Carlo samples at once: their draws, their checks, their scenarios.

Sample ``k`` is the deterministic scenario with its draws written in
(:mod:`airdropsim.scenario.dispersion`); validating each sample's whole scenario dict
with pydantic costs about a millisecond, most of it re-checking the tables no draw
touched.  A :class:`ChunkSampler` is made once per spec and does the same work in
three cheaper steps:

1. the base scenario (without its ``[dispersion]`` table) is validated once;
2. the draws of a chunk (:func:`~airdropsim.scenario.dispersion.draw_chunk`) are checked
   in arrays against each dispersed field's schema bounds (``gt``/``ge``/``lt``/``le``,
   :func:`~airdropsim.scenario.fields.field_bounds`) and for finiteness;
3. a sample within its bounds is built from the base with ``model_copy(update=...)`` on
   the tables on its keys' paths (the others are shared with the base), and the
   schema's own cross-field rules that can see a drawn value are run on it: the
   ``after`` field validators of the dispersed fields (and of a list field whose
   element tables hold one, ``parachute.stages``) and the ``after`` model
   validators of every table on a dispersed key's path, up to the whole scenario
   (found from the models' pydantic decorators, so a rule added to the schema is run
   too).

A sample that breaks a bound or a rule is validated the old way, in full, which gives
it exactly the one-line message it always had (and decides: the fast path only ever
*accepts*).  A spec the fast path cannot follow (a dispersed field with a constraint
other than a bound, a ``before``/``wrap``/``plain`` validator on its path) is validated
in full for every sample.
"""

from __future__ import annotations

import inspect
import typing
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
from pydantic import BaseModel

from airdropsim.scenario.dispersion import (
    Independent,
    _split_key,
    apply_draws,
    draw_chunk,
    draws_of,
    nominal_values,
)
from airdropsim.scenario.errors import ScenarioError
from airdropsim.scenario.fields import INPUT_TYPE_CHECKS, field_bounds
from airdropsim.scenario.load import validate, validate_sample
from airdropsim.scenario.schema import Scenario

__all__ = ["ChunkSampler"]


def _rule(func: Any, info: Any) -> Any:
    """A validator as a one-argument call (``info`` passed if it takes pydantic's).

    ``info`` stands for pydantic's ``ValidationInfo``: its ``field_name`` and the
    base scenario's ``data`` of the table (the schema's rules use the name only).
    """
    if len(inspect.signature(func).parameters) > 1:
        return lambda value: func(value, info)
    return func


@dataclass
class _Table:
    """One table on a dispersed key's path: what a sample writes into it, what it checks."""

    node: BaseModel  # the base scenario's table
    #: field -> [(column, element index or None)] of the draws written there
    columns: dict[str, list[tuple[int, int | None]]] = field(default_factory=dict)
    #: field -> [(list element or None, path)] of the child tables on dispersed keys' paths
    children: dict[str, list[tuple[int | None, tuple]]] = field(default_factory=dict)
    #: field -> its ``after`` field validators (one-argument calls, :func:`_rule`)
    field_rules: dict[str, list[Any]] = field(default_factory=dict)
    model_rules: list[Any] = field(default_factory=list)


class ChunkSampler:
    """The samples of one scenario's dispersion spec, a chunk at a time (module doc).

    Parameters
    ----------
    scenario : Scenario
        A validated scenario with its ``[dispersion]`` spec.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.spec = dict(scenario.dispersion)
        self.keys = list(self.spec)
        self.nominal = nominal_values(scenario)
        data = scenario.to_dict()
        data["dispersion"] = {}
        self.data = data
        self.base = validate(data)
        self.full = False  # every sample through full validation
        self._bounds: list[tuple[int, list[tuple[str, Any, Any]]]] = []
        self._tables: dict[tuple[str, ...], _Table] = {(): self._table(self.base)}
        for j, key in enumerate(self.keys):
            self._add_key(j, key)
        # deepest first: a table is built after the tables inside it
        self._order = sorted(self._tables, key=len, reverse=True)
        self._seed_columns = [
            j for j, d in enumerate(self.spec.values()) if isinstance(d, Independent)
        ]

    # ---------------------------------------------------------------- the spec, once
    def _table(self, node: BaseModel) -> _Table:
        table = _Table(node)
        for name, dec in type(node).__pydantic_decorators__.model_validators.items():
            if name in INPUT_TYPE_CHECKS:
                continue  # a check of the input's types: the draws are floats
            if dec.info.mode != "after":
                self.full = True
            table.model_rules.append(_rule(dec.func, None))
        return table

    def _add_key(self, j: int, key: str) -> None:
        parts, index = _split_key(key)
        node: Any = self.base
        parent: tuple = ()  # the path of the table holding ``node``
        for i, part in enumerate(parts[:-1]):
            path = tuple(parts[: i + 1])
            node = node[part] if isinstance(part, int) else getattr(node, part)
            if not isinstance(node, BaseModel):
                continue  # a list of tables: its element is the next step
            if path not in self._tables:
                self._tables[path] = self._table(node)
                name = path[len(parent)]
                element = part if isinstance(part, int) else None
                self._tables[parent].children.setdefault(name, []).append((element, path))
                if element is not None:  # the list field's own rules see the new element
                    self._add_rules(self._tables[parent], name)
            parent = path
        table = self._tables[parent]
        name = parts[-1]
        table.columns.setdefault(name, []).append((j, index))
        info = type(node).model_fields[name]
        element_constraints = any(
            hasattr(a, "__metadata__") for a in typing.get_args(info.annotation)
        )
        bounds = field_bounds(info) if index is None else ([] if not info.metadata else None)
        if bounds is None or element_constraints:
            self.full = True
        elif bounds:
            self._bounds.append((j, bounds))
        self._add_rules(table, name)

    def _add_rules(self, table: _Table, name: str) -> None:
        """The ``after`` field validators of field ``name`` of ``table``, once."""
        if name in table.field_rules:
            return
        rules = []
        for dec in type(table.node).__pydantic_decorators__.field_validators.values():
            if name in dec.info.fields or "*" in dec.info.fields:
                if dec.info.mode != "after":
                    self.full = True
                info = SimpleNamespace(field_name=name, data=dict(table.node))
                rules.append(_rule(dec.func, info))
        table.field_rules[name] = rules

    # ---------------------------------------------------------------- a chunk
    def draw(self, seed: int, indices: Any) -> np.ndarray:
        """Draws of samples ``indices``, one row each (``dispersion.draw_chunk``)."""
        return draw_chunk(self.spec, self.nominal, seed, indices)

    def within_bounds(self, draws: np.ndarray) -> np.ndarray:
        """Per row: every drawn value finite and within its field's schema bounds."""
        ok = np.isfinite(draws).all(axis=1)
        for j, bounds in self._bounds:
            for _words, holds, bound in bounds:
                ok &= holds(draws[:, j], bound)
        return ok

    def scenarios(self, draws: np.ndarray) -> tuple[list[Scenario | None], list[str]]:
        """Each row's sample scenario, or None with its one-line ``invalid draw`` reason."""
        ok = np.zeros(len(draws), dtype=bool) if self.full else self.within_bounds(draws)
        out: list[Scenario | None] = []
        reasons: list[str] = []
        for row, fast in zip(draws, ok, strict=True):
            sc = None
            if fast:
                try:
                    sc = self._build(row)
                except Exception:  # noqa: BLE001 - full validation decides and words it
                    sc = None
            reason = ""
            if sc is None:
                try:
                    sc = validate_sample(apply_draws(self.data, draws_of(self.spec, row)))
                except ScenarioError as err:
                    reason = str(err)
            out.append(sc)
            reasons.append(reason)
        return out, reasons

    def _build(self, row: np.ndarray) -> Scenario:
        """The sample of ``row`` from the base, its path's rules run (any may raise)."""
        values: list[Any] = row.tolist()
        for j in self._seed_columns:
            values[j] = int(values[j])
        built: dict[tuple[str, ...], BaseModel] = {}
        for path in self._order:
            table = self._tables[path]
            update: dict[str, Any] = {}
            for name, cols in table.columns.items():
                value: Any = getattr(table.node, name)
                if cols[0][1] is None:
                    value = values[cols[0][0]]
                else:
                    seq = list(value)
                    for j, index in cols:
                        seq[index] = values[j]
                    value = tuple(seq)
                for rule in table.field_rules[name]:
                    value = rule(value)
                update[name] = value
            for name, kids in table.children.items():
                if kids[0][0] is None:
                    value = built[kids[0][1]]
                else:  # tables in a list: the list with the rebuilt elements
                    value = list(getattr(table.node, name))
                    for element, child in kids:
                        value[element] = built[child]
                    for rule in table.field_rules[name]:
                        value = rule(value)
                update[name] = value
            model = table.node.model_copy(update=update)
            for rule in table.model_rules:
                model = rule(model)
            built[path] = model
        return built[()]  # type: ignore[return-value]
