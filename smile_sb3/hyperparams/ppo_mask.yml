# sb3-contrib MaskablePPO over primitives + SMILe options (rl-zoo3 format; the algo is
# registered as ppo_mask by smile_sb3.zoo). Masks come from OptionsWrapper.action_masks().
# MaskablePPO's advantages discount by gamma per decision, not gamma**k: an approximation with
# options, kept for comparison; smdp_ppo (SMDPPPO, smdp_ppo.yml) bootstraps with gamma**k.
smile_sb3/FourRoom-v0: &fourroom
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  env_wrapper:
    - smile_sb3.zoo.options_wrapper:
        gamma: 0.95
  learning_rate: !!float 3e-4
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  ent_coef: 0.01
  policy_kwargs:
    net_arch: [64, 64]

smile_sb3/FourRoom10x10-v0: *fourroom

smile_sb3/Playworld-v0:
  <<: *fourroom
  n_timesteps: !!float 3e5
  policy_kwargs:
    net_arch: [128, 128]
