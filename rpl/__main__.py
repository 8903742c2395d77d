"""`python -m rpl`: the `rpl` command."""

from rpl.cli import entry

entry()
