# A 7-DOF Panda from example-robot-data, fingers locked, with a nominal model whose link masses,
# centres of mass and inertias are off by up to 20 % (seeded), and the compliant admittance
# convention (the arm yields with the human force). AIM, then PIM along a sine, then a stop.
name: panda_compliant
description: Panda (example-robot-data), 20 % perturbed nominal model, compliant AIM -> PIM -> SSM
seed: 7

robot:
  urdf: panda
  locked_joints: {panda_finger_joint1: 0.0, panda_finger_joint2: 0.0}
  interaction_frame: panda_hand_tcp
  nominal:
    perturbation: {random: 0.2}

controller:
  R: 30.0
  convention: compliant
  aim: {M_d: 1.0, B_d: 8.0, K_d: 16.0}

timeline:
  - mode: aim
    start: 0.0
    end: 3.0
    reference: [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]
    force: {sin: {amplitude: [4.0, 0.0, 2.0], omega: 1.0}}
  - mode: pim
    start: 3.0
    end: 6.0
    reference:
      sum:
        - [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]
        - sin: {amplitude: 0.2, omega: 1.5}
  - mode: ssm
    start: 6.0
    end: 8.0

initial: {q: [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]}
