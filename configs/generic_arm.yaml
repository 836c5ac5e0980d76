# A robot-independent scenario: the paper's three modes on any arm ftic can load.
#   ftic run generic_arm --robot ur5        (any name `ftic robots` lists, or a URDF path)
# Everything is relative to the robot: the initial state and the references are its home
# configuration plus offsets in units of each joint's span (a quarter of its range, at most 1 rad or
# 0.1 m), the human force is in units of the robot's weight m·g, and so is the threshold R.
# The interaction frame and the locked joints (gripper, mimic) are the catalogue's defaults.
name: generic_arm
description: AIM -> PIM -> SSM -> AIM with a push that forces a latched stop, on any arm

robot:
  urdf: panda
  nominal:
    perturbation: {random: 0.1}     # a 10 % error in every link's mass, centre and inertia

controller:
  R: {weight: 0.12}                 # the stop is forced when ‖f_h‖ ≥ 0.12 m·g
  convention: compliant             # the arm yields with the human force
  tuning: robot                     # gains left out fit the robot (k = 4, AIM's impedance by weight)
  friction_compensation: implicit   # the URDF damping is known to the controller, on every joint
  phi: {settle: 0.5}                # ϕ's transitions end within 0.5 s: a larger k1 where light
                                    # links make ϕ0 (M0⁻¹ of the torque jump) large

timeline:
  - mode: aim                       # the human pushes the tool around home
    start: 0.0
    end: 3.0
    reference: {around_home: 0.0}
    force:
      weight:
        stack:
          - {sin: {amplitude: 0.03, omega: 2.0}}
          - {sin: {amplitude: 0.03, omega: 2.0, phase: 1.0}}
          - {cos: {amplitude: 0.03, omega: 2.0}}
  - mode: pim                       # the task: a slow sweep of every joint
    start: 3.0
    end: 7.0
    reference:
      around_home: {sin: {amplitude: 0.2, period: 8.0}}
  - mode: ssm                       # a timed stop
    start: 7.0
    end: 8.5
  - mode: aim                       # the human takes hold again and pushes harder: the push
    start: 8.5                      # 0.02 + 0.06 (t - 8.5) m·g crosses R at 10.17 s, forces
    end: 12.0                       # the stop (latched), and fades back to 0.02 m·g after 10.5 s
    reference: {around_home: {sin: {amplitude: 0.2, period: 8.0, phase: 3.14159}}}
    force:
      weight:
        piecewise:
          - until: 10.5
            signal: {poly: {coefficients: [[0.012, 0.0, 0.016], [0.036, 0.0, 0.048]], t0: 8.5}}
          - signal: {exp: {offset: [0.012, 0.0, 0.016], amplitude: [0.072, 0.0, 0.096], rate: -5.0, t0: 10.5}}

initial: {q: home}
sim: {dt: 0.001}
