"""The row a trial returns: the store's result columns (no imports, so that the trial side of the
engine, which the configuration names by string, does not import the store or the configuration)."""

#: Columns of ``results`` after the key, in order (what a trial function returns per method).
COLUMNS = (
    "status",
    "error",
    "k",
    "n_visible",
    "pdop",
    "adop",
    "gdop",
    "value",
    "seconds",
    "lower_bound",
    "gap",
    "nodes",
    "search_status",
    "indices",
    "tx",
    "ty",
    "tz",
    "phi",
    "theta",
    "psi",
    "extra",
)
