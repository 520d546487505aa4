"""Bridges to foreign frameworks; the only modules that may import them."""
