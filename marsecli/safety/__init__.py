"""Safety: the supervisor around every controller (protective stop, safe limits)."""
