"""What ``fsenav bench`` measures; figures go to BENCHMARKS.md with the command that made them."""
