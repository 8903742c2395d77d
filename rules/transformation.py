"""A rule's `:transformation`: Hy code that computes more bindings from the matched ones.

The expression is written in the rule file as an s-expression and evaluated as Hy with each
bound variable under its own name (`?object-1`), `engine` (the reasoning engine on the trace)
and `trace` at hand. It returns a dict of new bindings, keys naming variables (`:?merged` or
"?merged"), values terms or Python values (numbers, strings, lists); or None or False to reject
the match. Any error, a call of sys.exit included, is a RuleError naming the rule's
transformation.
"""

from __future__ import annotations

from typing import Any

from reasoning.values import to_term
from rpl.sexp import InputError, Term, to_text


class RuleError(InputError):
    """A rule that cannot be applied: its transformation failed or returned nonsense."""


def run_transformation(expr: Term, bindings: dict[str, Term], engine: Any) -> dict[str, Term] | None:
    """The bindings the transformation adds, or None if it rejects the match."""
    import hy

    namespace: dict[str, Any] = {hy.mangle(name): value for name, value in bindings.items()}
    namespace.update(engine=engine, trace=engine.trace)
    span = getattr(expr, "span", None)
    try:
        result = hy.eval(hy.read(to_text(expr)), namespace)
    except SystemExit as e:  # sys.exit() in a rule would end the program without a word
        raise RuleError(f"the transformation called sys.exit({e.code!r})", span) from None
    except Exception as e:  # noqa: BLE001 (user code: any failure is the rule's)
        first = next((line for line in str(e).splitlines() if line.strip()), "")
        raise RuleError(f"the transformation failed: {type(e).__name__}: {first}".rstrip(": "),
                        span) from None
    if result is None or result is False:
        return None
    if not isinstance(result, dict):
        raise RuleError(f"the transformation returned {type(result).__name__}, not a dict of bindings", span)
    out = {}
    for key, value in result.items():
        name = hy.unmangle(str(key))
        name = name if name.startswith("?") else "?" + name
        try:
            out[name] = to_term(value)
        except TypeError as e:
            raise RuleError(f"the transformation's value for {name} is not a term: {e}", span) from None
    return out
