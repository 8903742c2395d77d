"""Extensions: Hy or Python modules that register functions and predicates with an engine.

An extension file defines `register(engine)`, which calls `engine.register(name, fn)` for
`lisp-fun`/`lisp-pred` callables and `engine.register_predicate(name, arity, fn)` for
predicates. In Hy:

    (defn register [engine]
      (.register engine "double" (fn [x] (* 2 x))))
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys

from rpl.sexp import Span

from reasoning.check import check_extension_file
from reasoning.errors import QueryError


def load_extension(engine, path: str, span: Span | None = None) -> None:
    """Import the Hy or Python file at `path` and call its `register(engine)`.

    Any failure, including `sys.exit()` while importing or registering, is a QueryError at
    `span` (Ctrl-C is not: KeyboardInterrupt passes through).
    """
    check_extension_file(path, span)
    if path.endswith(".hy"):
        import hy  # noqa: F401  (makes .hy files importable)
    digest = hashlib.sha1(os.path.abspath(path).encode()).hexdigest()[:12]
    name = f"rpl_extension_{digest}"
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as e:
        sys.modules.pop(name, None)
        raise QueryError(f"extension {path} failed to load: {_describe(e)}", span) from e
    register = getattr(module, "register", None)
    if not callable(register):
        raise QueryError(f"extension {path} defines no register(engine) function", span)
    try:
        register(engine)
    except (Exception, SystemExit) as e:
        raise QueryError(f"extension {path}: register(engine) failed: {_describe(e)}", span) from e


def _describe(e: BaseException) -> str:
    """An exception as a message: `Type: text`, or what `sys.exit(code)` was called with."""
    if isinstance(e, SystemExit):
        return f"it called sys.exit({e.code!r})"
    return f"{type(e).__name__}: {e}"
