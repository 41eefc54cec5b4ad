"""Unit conversions at the edge: everything inside is SI; the dissertation states many lengths in feet."""

FT = 0.3048
"""Metres per (international) foot: ``x_m = x_ft * FT``."""
