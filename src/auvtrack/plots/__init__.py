"""Figures. Every ``plot_*`` returns a matplotlib Figure and never calls ``show()``."""
