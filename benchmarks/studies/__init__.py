"""One-off studies that chose a default or tuned a knob; see benchmarks/README.md, "Studies"."""
