"""The version of the compacta package (a campaign's run identity records it)."""
__version__ = "0.1.0"
