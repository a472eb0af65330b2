"""The package version, in a module of its own: the layers that record it
(a sweep store's attributes) sit below the package namespace that exports it."""
__version__ = "0.1.0"
