# The policy shipped before (iteration 400 of runs/ppo_objvel60) fine-tuned on
# the suite's cube of solid aluminium (0.926 kg; it was 0.8 kg when that
# policy trained), its recipe otherwise (arm, p_objVel -60, lr 1e-4, a new
# optimiser). runs/ppo_aluminium_cube/README.md.
defaults_from: ppo_grasp_objvel60.yaml
init_from: runs/ppo_objvel60/iteration_00400.pt
collector:
  total_frames: 1200000
logging:
  output_dir: runs/ppo_aluminium_cube
  snapshot_every: 50
