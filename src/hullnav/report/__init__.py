"""Figures (matplotlib, Agg backend). The numeric modules never import this package."""

import matplotlib

matplotlib.use("Agg")
