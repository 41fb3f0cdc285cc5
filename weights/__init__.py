"""Bundled weights (this folder is the package brushbot._weights inside wheels)."""
