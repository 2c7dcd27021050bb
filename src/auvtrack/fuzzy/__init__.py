"""Fuzzy inference: membership functions, rule tables as data, Mamdani inference, lookup tables."""
