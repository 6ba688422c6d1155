# Khademi et al. (2018): the 3-DOF prosthesis test robot (hip, thigh, regenerative knee with
# its ultracapacitor) walking on the treadmill for 10 s under the passivity-based impedance
# controller, the `low` preset (the time-varying impedance the spline
# search chose, which charges the capacitor). The model's own policy runs it at 20 kHz with exact
# sensors, starting on the reference (exo_plant.policy).
/**:
  ros__parameters:
    model: prosthesis3
    duration_s: 10.0
    seed: 0
impedance:
  ros__parameters:
    impedance_preset: low
