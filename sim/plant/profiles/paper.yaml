# `paper` profile: Table 1 of the paper as printed (control.md 1.2). Default; every test must pass on it.
# Note Iyy > Ixx + Izz: not a real rigid body (lost decimal marks, see paper_decimal.yaml).
mass_kg: 3.23                       # vehicle mass [kg]
inertia_kg_m2: [0.11, 0.19, 0.013]  # Ixx, Iyy, Izz about FRD x, y, z [kg m^2]
arm_m: 0.23                         # rotor distance from the centre l [m]
c_thrust_n_s2: 3.13e-5              # thrust coefficient c_T: thrust = c_T Omega^2 [N s^2]
c_drag_nm_s2: 7.5e-7                # drag moment coefficient c_d: moment = c_d Omega^2 [N m s^2]
rotor_inertia_kg_m2: 6.0e-5         # rotor inertia J_tp [kg m^2]
tau_motor_s: 0.03                   # first-order motor speed lag tau_m [s]
thrust_to_weight: 2.0               # sets Omega_max = sqrt(T/W) Omega_hover [-]
omega_min_rad_s: 0.0                # lowest rotor speed [rad/s]
drag_n_s_m: 0.3                     # linear translational drag K_d, wind acts through it [N s/m]
radius_m: 0.4                       # collision radius [m]
