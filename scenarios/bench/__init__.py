"""Benchmarks: each module defines BENCHMARKS = {name: fn() -> dict}."""
