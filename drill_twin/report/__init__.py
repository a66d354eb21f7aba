"""Figures and reports (matplotlib is imported lazily inside each function)."""
