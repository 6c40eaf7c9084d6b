"""The package's version, written into snapshots' /Code and run-folder markers."""

__version__ = "0.1.0"
