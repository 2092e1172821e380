"""The benchmark suite (``python -m benchmarks``); not part of the tests."""
