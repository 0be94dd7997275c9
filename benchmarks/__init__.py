"""Speed benchmarks (scripts that print one JSON line); see benchmarks/README.md."""
