"""Controllers: feedback linearisation (3.55)–(3.60) and the virtual controls built on it."""
