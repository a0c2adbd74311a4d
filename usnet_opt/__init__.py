"""usnet-opt: resilient UAV swarm networks (system model, algorithms, simulator, campaigns).

The core package. It never imports ``solvers``, ``validation`` or ``reports`` at import time.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
