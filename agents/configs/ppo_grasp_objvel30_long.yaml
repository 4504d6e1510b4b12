# The shipped policy (iteration 200 of runs/ppo_objvel30, p_objVel -30)
# trained on for 2.0 M frames more with the same recipe (arm, the cube,
# lr 1e-4, a new optimiser). That run stopped at 0.8 M frames while its
# evaluations still rose; does the policy go on learning to settle on an
# object it holds (the mustard-bottle mesh), and does Table I hold?
# runs/ppo_objvel30_long/README.md.
defaults_from: ppo_grasp_objvel30.yaml
init_from: runs/ppo_objvel30/checkpoint.pt
collector:
  total_frames: 2000000
logging:
  output_dir: runs/ppo_objvel30_long
  snapshot_every: 100
