# Nataraj & van den Bogert (2017): the planar 9-DOF walker on its optimal gait under the periodic
# LQR (Q/R = 1, 100 nodes a cycle), 10 gait cycles (11.396 s), starting on the gait with exact
# sensors as the Q/R study does (`./exo sweep qr`). An impulse: 50 N forward for 0.05 s from t =
# 0.1 s (the perturbation node's defaults). Run: ./exo run --scenario walker9_impulse
/**:
  ros__parameters:
    model: walker9
    duration_s: 11.396
    seed: 0
plant:
  ros__parameters:
    initial_offset_std_rad: 0.0
    sensor_noise_std_rad: 0.0
periodic_lqr:
  ros__parameters:
    qr_ratio: 1.0
    cycle_nodes: 100
perturbation:
  ros__parameters:
    kind: impulse
