"""Benchmarks that print numbers: ``python -m embedrl.bench {sim,embed,evolve}``."""
