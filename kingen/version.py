"""The kingen version, one place for every layer (banners, `--version`)."""

__version__ = "0.1.0"
