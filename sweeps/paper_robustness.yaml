# How robust is the paper's controller to model error? The paper's Section 4 with the nominal
# model the true one, perturbed: each link's mass, centre of mass and inertia multiplied by a
# factor drawn in [1 - r, 1 + r], r itself drawn in [0, 0.4) (0 to 40 % model error), each
# point with its own perturbation seed. Run: ftic sweep paper_robustness
description: Section 4 of Yang & Sun (2022) under 0-40 % random nominal-model error, 64 draws
base: paper_two_link
set:
  robot.nominal.urdf: null      # no second URDF: the perturbation below makes the nominal model
random:
  samples: 64
  seed: 0
  draw:
    robot.nominal.perturbation.random: {uniform: [0.0, 0.4]}
    robot.nominal.perturbation.seed: {integers: [0, 1000000]}
