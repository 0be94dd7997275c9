"""Online POMDP solvers. Solvers import only ``planning.core``: they see the generative interface alone."""
