# Gupta et al. (the LQR-weights paper): the 4-DOF single-support model under gain-scheduled
# LQR with Q = I and R = I, one single-support phase of Winter's gait, seed 0. The default run
# (`./exo run` with no flags is this scenario).
#   ./exo run --scenario ssp4_lqr
#   ros2 run exo_plant plant --ros-args --params-file ssp4_lqr.yaml   (and exo_controllers lqr)
/**:
  ros__parameters:
    model: ssp4
    seed: 0
lqr:
  ros__parameters:
    nodes: 50
