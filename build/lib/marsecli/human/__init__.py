"""The human arm: anthropometry, the swivel angle a person chooses, and natural arm motions."""
