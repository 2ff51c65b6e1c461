"""Rerun recordings (`recording`) and matplotlib figures (`figures`) of the study."""
