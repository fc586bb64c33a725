# Benchmarks compare with the reference in the same run (see docs/BENCHMARKS.md).
