"""Reports: markdown and figures (matplotlib, Agg backend).  Only the CLI imports this package."""

import matplotlib

matplotlib.use("Agg")
