"""The robot: its description (:mod:`.arm`), kinematics, human-like IK and Pinocchio model."""
