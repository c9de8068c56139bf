"""Optimisers and their operators."""
