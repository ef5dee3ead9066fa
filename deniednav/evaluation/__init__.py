"""Evaluating policies on fixed, seeded episode sets."""
