# The shipped policy (iteration 400 of runs/ppo_objvel30_long, p_objVel -30)
# fine-tuned with the object speed weighted -60, its recipe otherwise (arm,
# the cube, lr 1e-4, a new optimiser). A 0.8 M-frame probe of it recovered
# fast under the strict stable-grasp test (stable_break_steps=0) where the
# shipped policy reads 2.44 s; does a longer run keep that and win back the
# dynamic rows? runs/ppo_objvel60/README.md.
defaults_from: ppo_grasp_objvel30_long.yaml
init_from: runs/ppo_objvel30_long/iteration_00400.pt
env:
  task_kwargs:
    reward_weights:
      obj_vel: -60.0
collector:
  total_frames: 2400000
logging:
  output_dir: runs/ppo_objvel60
  snapshot_every: 100
