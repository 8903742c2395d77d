"""Designators: symbolic descriptions of objects, locations and actions, resolved when needed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator

from reasoning.values import to_term
from rpl.poses import Belief, Pose2D
from rpl.sexp import List, Span, Symbol, Term, to_text

QUANTIFIERS = frozenset({Symbol("a"), Symbol("an"), Symbol("the")})
KINDS = frozenset({Symbol("object"), Symbol("location"), Symbol("action")})


@dataclass(eq=False)
class Designator:
    """An object, location or action description such as `(an object (type cup))`.

    Properties are `(key value...)` pairs in written order, kept as (key, values); keys may
    repeat (a location for two pick-ups names two objects). A nested designator is a property
    keyed by its kind. Perception attaches a `belief` to an object designator; resolution
    attaches a `pose` to a location.
    """

    kind: Symbol
    properties: tuple[tuple[Symbol, tuple[Any, ...]], ...]
    quantifier: Symbol = Symbol("a")
    span: Span | None = None
    belief: Belief | None = None
    pose: Pose2D | None = None

    def get(self, key: str, default: Any = None) -> Any:
        """The value of the first property `key` (a List if it was given several values)."""
        return next(self.get_all(key), default)

    def get_all(self, key: str) -> Iterator[Any]:
        """The value of every property `key`, in written order."""
        k = Symbol(key)
        return (
            values[0] if len(values) == 1 else List(values)
            for name, values in self.properties
            if name is k
        )

    @property
    def name(self) -> str | None:
        """The object's name: perceived, or as given by a `(name N)` property."""
        if self.belief is not None:
            return self.belief.name
        given = self.get("name")
        return given.name if isinstance(given, Symbol) else given

    def description(self) -> List:
        """The designator as an s-expression, nested designators described in place."""
        items: list[Term] = [self.quantifier, self.kind]
        for key, values in self.properties:
            if len(values) == 1 and isinstance(values[0], Designator) and values[0].kind is key:
                items.append(values[0].description())
            else:
                items.append(List((key, *map(to_term, values))))
        return List(items, None, self.span)

    def as_term(self) -> List:
        """The designator as a term: its description (see `reasoning.values.to_term`)."""
        return self.description()

    def __str__(self) -> str:
        return to_text(self.description())


def is_designator_form(form: Term) -> bool:
    """True for `(a|an|the KIND ...)`."""
    return (
        isinstance(form, List)
        and len(form) >= 2
        and form[0] in QUANTIFIERS
        and isinstance(form[1], Symbol)
    )
