"""Flaws, transformation rules and the transformational planner (not built yet).

Will hold `def-flaw` and `def-tr-rule` definitions, the matching of input schemas against
execution traces, the rewriting of plan code by task path, and the project-criticize-repair loop.
"""
