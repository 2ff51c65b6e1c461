"""Rerun recordings and matplotlib figures (see the visualisation issue)."""
