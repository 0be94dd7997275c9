"""POMDP core, solvers and domains. ``planning.core`` knows nothing of domains or perception."""
