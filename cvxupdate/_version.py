"""The package version, in one place (the CLI, the result file and ``cvxupdate.__version__`` read it)."""

__version__ = "0.1.0"
