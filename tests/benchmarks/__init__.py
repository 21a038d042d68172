"""Benchmark scripts (run directly, not collected by pytest); ``tests/conftest.py`` takes the random plants of
``bench_scaling`` from here so that the tests see exactly the benchmark's plants."""
