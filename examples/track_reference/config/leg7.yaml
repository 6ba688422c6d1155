# Gains of `track` for leg7 (hip abduction, flexion, rotation, knee flexion, rotation, ankle
# dorsiflexion, pronation): exostack's pd defaults for leg7, kp reaching the peak nominal torque
# at 0.02 rad, kd = 2 sqrt(kp M_ii) (damping ratio 1 on the joint alone).
track:
  ros__parameters:
    kp: [350.0, 820.0, 150.0, 180.0, 17.0, 62.0, 3.1]
    kd: [40.0, 79.0, 4.5, 17.0, 1.3, 2.1, 0.17]
