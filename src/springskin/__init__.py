"""springskin: reactive whole-body obstacle avoidance from distributed proximity sensing.

Virtual springs around sensor points on a robot's links, null-space-based behavioural (NSB)
control, and a continuous task combination function. See the README for the layout.
"""

from springskin.errors import SpringskinError

__all__ = ["SpringskinError", "__version__"]
__version__ = "0.1.0"
