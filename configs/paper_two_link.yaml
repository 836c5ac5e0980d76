# Yang & Sun (2022), "Finite-Time Interactive Control of Robots with Multiple Interaction Modes",
# Sensors 22, 3668, Section 4: the two-link arm through AIM [0, 8), PIM [8, 15), SSM [15, 20].
# Every number below is the paper's, except those marked "ours" (the paper gives none).
name: paper_two_link
description: Section 4 of Yang & Sun (2022), two-link arm, AIM -> PIM -> SSM
seed: 0

robot:
  urdf: ../robots/two_link.urdf             # true plant: m1 = 2, m2 = 1.4, l = 0.8, F = 0.3 I
  nominal:
    urdf: ../robots/two_link_nominal.urdf   # theta_10..theta_50 = 0.9962, 0.1225, 0.245, 1.225, 0.35
  interaction_frame: tool                   # the tip of link 2

controller:
  R: 15.0                 # ours: any R in (10, 21.5] lets the force alone trigger SSM at t = 15
  convention: paper       # admittance sign as printed in eq. (6): yields against the force
  phi: {k1: 5.0, k2: 5.0} # ours: continuity term (17); settles in ln(1 + k1|phi0|/k2)/k1
  aim: {k: 2.0, l1: 3.0, l2: 5.0, l3: 8.0, l4: 4.0, M_d: 1.0, B_d: 8.0, K_d: 16.0}
  pim: {k: 2.0, l1: 3.0, l2: 5.0, l3: 8.0, l4: 4.0}
  ssm: {l1: 3.0, l2: 5.0, l3: 8.0, l4: 4.0}

# The arm moves in the x-z plane: the paper's planar force [fx, fy] is [fx, 0, fy] here.
timeline:
  - mode: aim             # q_d = [0.6 + 0.3 cos(pi t/10), 0.6 + 0.3 sin(pi t/10)]
    start: 0.0
    end: 8.0
    reference:
      stack:
        - cos: {offset: 0.6, amplitude: 0.3, period: 20.0}
        - sin: {offset: 0.6, amplitude: 0.3, period: 20.0}
    force:                # [5 sin 0.2t, 0, 5 cos 0.2t]
      stack:
        - sin: {amplitude: 5.0, omega: 0.2}
        - 0.0
        - cos: {amplitude: 5.0, omega: 0.2}
  - mode: pim             # q_bar_r = [0.3 cos(pi t/6), 0.3 sin(pi t/6)]
    start: 8.0
    end: 15.0
    reference:
      stack:
        - cos: {amplitude: 0.3, period: 12.0}
        - sin: {amplitude: 0.3, period: 12.0}
    force:                # [10 sin 0.2t, 0, 10 cos 0.2t]
      stack:
        - sin: {amplitude: 10.0, omega: 0.2}
        - 0.0
        - cos: {amplitude: 10.0, omega: 0.2}
  - mode: ssm
    start: 15.0
    end: 20.0
    force:                # [20 e^(15 - t), 0, 8 e^(15 - t)]
      exp: {amplitude: [20.0, 0.0, 8.0], rate: -1.0, t0: 15.0}

initial: {q: [0.0, 0.0], v: [0.0, 0.0]}

sim:
  dt: 0.001               # control period [s]
  substeps: 1             # plant steps per control tick
  integrator: rk4
