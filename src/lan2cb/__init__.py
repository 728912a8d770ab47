"""lan2cb: Language to Collective Behavior.

Natural-language missions for robot teams become behavior trees and sandboxed control code that run on a
built-in 2D multi-robot simulator.
"""

__version__ = "0.1.0"
