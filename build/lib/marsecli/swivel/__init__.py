"""Swivel-angle estimators of chapter 3: the GP model and its two rivals (§3.4)."""
