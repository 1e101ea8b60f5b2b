"""The version of mountopt, in a leaf module that imports nothing, so that every layer can
read it without importing the package facade (``mountopt/__init__.py``)."""

__version__ = "0.1.0"
