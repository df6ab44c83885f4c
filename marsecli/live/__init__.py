"""Live sessions over Lab Streaming Layer: the mirror loop on armband streams, and recorded
sessions replayed as streams (docs/live.md)."""
