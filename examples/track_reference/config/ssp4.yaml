# Gains of `track` for ssp4 (stance leg, thigh, shank, foot), N m/rad and N m s/rad: the values
# exostack's own pd uses (of the order of its LQR's with Q = I, R = I).
track:
  ros__parameters:
    kp: [1500.0, 300.0, 100.0, 20.0]
    kd: [300.0, 40.0, 10.0, 2.0]
