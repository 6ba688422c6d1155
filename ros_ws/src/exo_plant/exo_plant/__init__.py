"""exo_plant: dynamics models of lower-limb gait and the plant nodes that integrate them.

The models, integrators, references and the plant core are pure Python (numpy, Pinocchio) and
import no rclpy; ``exo_plant.nodes`` holds the thin ROS adapters.
"""

__version__ = "0.1.0"
