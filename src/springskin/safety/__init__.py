"""The protective separation distance of ISO/TS 15066's speed and separation monitoring."""

from springskin.safety.separation import (
    HUMAN_SPEED,
    ReactionMeasurement,
    SeparationDistance,
    StopMeasurement,
    Term,
    max_point_speed,
    measure_reaction,
    measure_stop,
    reaction_time,
    sensed_range,
    separation_distance,
)

__all__ = [
    "HUMAN_SPEED",
    "ReactionMeasurement",
    "SeparationDistance",
    "StopMeasurement",
    "Term",
    "max_point_speed",
    "measure_reaction",
    "measure_stop",
    "reaction_time",
    "sensed_range",
    "separation_distance",
]
