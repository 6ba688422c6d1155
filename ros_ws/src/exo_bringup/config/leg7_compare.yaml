# Hasan & Dhingra (2022), Table 5: the 7-DOF leg with the paper's joint friction (eqs 44-46)
# under FL-LQR, PID, CTC and SMC, each starting on the reference with exact sensors (as the
# paper's comparison does). One section per controller: choose one with --controller, or run
# them all with `./exo compare --scenario leg7_compare`.
#   ./exo run --scenario leg7_compare --controller fl_lqr
# The reference is the paper_load movement: its frictionless peak torques are Table 5's
# (exo_plant.references.leg7; `--gait out_and_back` gives the raised cosines instead, whose peaks
# are about 8 times smaller). The PID's default gains follow the reference (exo_controllers.sizing).
/**:
  ros__parameters:
    model: leg7
    seed: 0
    gait: paper_load
plant:
  ros__parameters:
    friction: true
    initial_offset_std_rad: 0.0
    sensor_noise_std_rad: 0.0
fl_lqr:
  ros__parameters: {}
pid:
  ros__parameters: {}
ctc:
  ros__parameters: {}
smc:
  ros__parameters: {}
