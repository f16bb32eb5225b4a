"""Generators of recordings with known truth, for tests, benchmarks and notebooks (``insoles``: Tekscan insoles)."""
